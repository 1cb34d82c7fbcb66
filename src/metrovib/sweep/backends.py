"""Where the units of a sweep run: this process, a local process pool, or a dask.distributed cluster.

A backend takes :class:`~metrovib.sweep_work.Unit` objects (a bare :class:`~metrovib.sweep_work.Task`
is taken as a unit of one), runs each with :func:`~metrovib.sweep_work.run_unit` somewhere, and
calls ``on_record(task, record)`` in the coordinating process for every record that comes back,
in completion order. Backends never write files and never decide what is computed: the results
are the same whatever backend and worker count run them. A unit whose worker process dies
(killed, out of memory, a crash in compiled code) is retried, up to :data:`MAX_ATTEMPTS` attempts
in all (the ``max_attempts`` of the process pool and Dask backends), then recorded as failed
(``WorkerLost``) while the other units go on.
"""

from __future__ import annotations

import contextlib
import os
from collections import deque
from concurrent.futures import FIRST_COMPLETED, wait
from typing import Callable, Mapping

from ..errors import CaseError
from .work import Task, as_unit, lost_records, run_unit

__all__ = ["SerialBackend", "ProcessBackend", "DaskBackend", "make_backend", "default_workers",
           "OnRecord", "MAX_ATTEMPTS"]

#: attempts of a unit whose worker process dies before it is recorded as failed (``WorkerLost``)
MAX_ATTEMPTS = 3

#: ``on_record(task, record)``, called in the coordinating process for each record
OnRecord = Callable[[Task, dict], None]


def deliver(unit, out, on_record: OnRecord) -> None:
    """Hand the record(s) ``out`` of ``unit`` (a list, or one record) to ``on_record``."""
    unit = as_unit(unit)
    for rec in ([out] if isinstance(out, Mapping) else out):
        on_record(unit.task(rec["key"]), rec)


class SerialBackend:
    """Run the units one after the other in this process."""

    name = "serial"

    def __init__(self, fn: Callable = run_unit):
        self.fn = fn

    def run(self, units, on_record: OnRecord) -> None:
        for u in units:
            deliver(u, self.fn(as_unit(u)), on_record)


class ProcessBackend:
    """A local :class:`concurrent.futures.ProcessPoolExecutor` (spawn context, safe with numba).

    A worker process that dies (killed, out of memory) breaks the pool: it is restarted and the
    units in flight are retried; a unit in flight during ``max_attempts`` breaks is recorded as
    failed. ``fn`` is the function run per unit (a top-level function, for pickling).
    """

    name = "processes"

    def __init__(self, workers: int, max_attempts: int = MAX_ATTEMPTS, fn: Callable = run_unit):
        self.workers = int(workers)
        self.max_attempts = max_attempts
        self.fn = fn

    def run(self, units, on_record: OnRecord) -> None:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        queue, attempts = deque(as_unit(u) for u in units), {}
        while queue:
            pool = ProcessPoolExecutor(self.workers, mp_context=multiprocessing.get_context("spawn"))
            try:
                self._drain(pool, queue, attempts, on_record)
            except BaseException:
                pool.shutdown(wait=False, cancel_futures=True)
                raise
            pool.shutdown(wait=True)

    def _drain(self, pool, queue: deque, attempts: dict, on_record: OnRecord) -> None:
        from concurrent.futures.process import BrokenProcessPool

        pending: dict = {}
        broken = False
        while (queue and not broken) or pending:
            while queue and not broken and len(pending) < 2 * self.workers:
                u = queue.popleft()
                try:
                    pending[pool.submit(self.fn, u)] = u
                except BrokenProcessPool:
                    queue.appendleft(u)
                    broken = True
            if not pending:
                break
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                u = pending.pop(fut)
                try:
                    out = fut.result()
                except BrokenProcessPool:
                    broken = True
                    self._retry(u, queue, attempts, on_record)
                    continue
                except Exception as exc:  # noqa: BLE001  (e.g. a result that cannot be pickled)
                    out = lost_records(u, f"{type(exc).__name__}: {exc}")
                deliver(u, out, on_record)

    def _retry(self, u, queue: deque, attempts: dict, on_record: OnRecord) -> None:
        attempts[u.key] = attempts.get(u.key, 0) + 1
        if attempts[u.key] >= self.max_attempts:
            deliver(u, lost_records(u, f"the worker process died {attempts[u.key]} times while "
                                       "this case was running (killed or out of memory?)"), on_record)
        else:
            queue.appendleft(u)


class DaskBackend:
    """A dask.distributed cluster: ``address`` of a running scheduler, ``"local"`` for a
    :class:`distributed.LocalCluster` of ``workers`` single-threaded processes, or a
    :class:`distributed.Client` (left open).

    Units are submitted in a window of twice the cluster's threads (re-read as workers join, so
    adaptive clusters fill up). A unit whose worker dies (``KilledWorker``) is submitted again, up
    to ``max_attempts`` attempts in all, then recorded as failed (``WorkerLost``); a unit whose
    result cannot be fetched is recorded as failed at once. The local cluster's scheduler is
    started with ``allowed-failures`` 0 and ``worker-saturation`` 1.0, so every worker death is
    one attempt of the one unit that was running there; an external scheduler applies its own
    ``distributed.scheduler.allowed-failures`` (default 3) within each attempt.
    """

    name = "dask"

    def __init__(self, address, workers: int | None = None, fn: Callable = run_unit,
                 max_attempts: int = MAX_ATTEMPTS):
        self.address = address
        self.workers = workers
        self.fn = fn
        self.max_attempts = max_attempts

    def connect(self, stack: contextlib.ExitStack):
        """A :class:`distributed.Client` of this backend, closed with ``stack``."""
        import dask
        from distributed import Client, LocalCluster

        if not isinstance(self.address, str):  # a distributed.Client given by the caller
            return self.address
        if self.address == "local":
            with dask.config.set({"distributed.scheduler.allowed-failures": 0,
                                  "distributed.scheduler.worker-saturation": 1.0}):
                cluster = stack.enter_context(LocalCluster(
                    n_workers=self.workers or default_workers(), threads_per_worker=1, processes=True,
                    dashboard_address=None))
            return stack.enter_context(Client(cluster))
        try:
            return stack.enter_context(Client(self.address, timeout="30s"))
        except (OSError, TimeoutError) as exc:
            raise CaseError(f"dask: cannot connect to a scheduler at {self.address!r} ({exc}); "
                            "allowed: the address of a running dask scheduler (tcp://host:8786) "
                            "or 'local'") from None

    def run(self, units, on_record: OnRecord) -> None:
        from distributed import KilledWorker, as_completed

        queue = deque(as_unit(u) for u in units)
        attempts: dict = {}
        with contextlib.ExitStack() as stack:
            client = self.connect(stack)
            futures = as_completed()
            pending: dict = {}

            def submit(u):
                n = attempts.get(u.key, 0)
                fut = client.submit(self.fn, u, key=f"metrovib-{u.key}" + (f"-attempt{n + 1}" if n else ""),
                                    pure=False)
                pending[fut.key] = u
                futures.add(fut)

            def fill():
                window = max(8, 2 * sum(client.nthreads().values()))
                while queue and len(pending) < window:
                    submit(queue.popleft())
            fill()
            for fut in futures:
                u = pending.pop(fut.key)
                try:
                    out = fut.result()
                except KilledWorker as exc:
                    fut.release()
                    attempts[u.key] = attempts.get(u.key, 0) + 1
                    if attempts[u.key] < self.max_attempts:
                        submit(u)
                        continue
                    out = lost_records(u, f"the Dask worker running this case died {attempts[u.key]} times "
                                          f"(killed, out of memory or crashed; KilledWorker: {exc})")
                except Exception as exc:  # noqa: BLE001  (lost data, a result that cannot be unpickled, ...)
                    out = lost_records(u, f"{type(exc).__name__}: {exc}")
                fut.release()
                deliver(u, out, on_record)
                fill()


def default_workers() -> int:
    """The cores this process may use (its CPU affinity where the OS tells it)."""
    try:
        return len(os.sched_getaffinity(0)) or 1
    except AttributeError:  # pragma: no cover  (macOS, Windows)
        return os.cpu_count() or 1


def make_backend(workers: int | None = None, dask: str | None = None, max_attempts: int = MAX_ATTEMPTS):
    """The backend for ``--workers N`` / ``--dask ADDRESS|local`` (``workers=1``: serial)."""
    if dask:
        return DaskBackend(dask, workers, max_attempts=max_attempts)
    n = workers or default_workers()
    return SerialBackend() if n == 1 else ProcessBackend(n, max_attempts=max_attempts)
