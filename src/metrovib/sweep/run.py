"""Parameter studies: expand a sweep file into validated cases, run them anywhere, keep every result.

:func:`load_sweep` expands and validates every case of a sweep file before anything runs
(:mod:`metrovib.sweep_spec`). :func:`run_sweep` runs the cases not yet done and commits each one
atomically to a store folder (:mod:`metrovib.sweep_store`), in units of work
(:mod:`metrovib.sweep_work`: single cases, or ensembles of the seeds of one otherwise identical
case) on a backend (:mod:`metrovib.sweep_exec`: this process, a local process pool or a
dask.distributed cluster). This module is the orchestrator and the public API; the names of the
four modules above are re-exported here.

Each case draws its random numbers from its own seed and each ensemble chunk is fixed by the sweep
alone, so the results depend neither on the executor, nor on the worker count, nor on what was
already done. Only the coordinating process writes to the store: workers need no shared file
system (except for profile files named by the cases).
"""

from __future__ import annotations

import dataclasses
import logging
import time
from dataclasses import dataclass, field
from typing import Callable, Mapping

from ..case.config import case_key
from ..errors import CaseError
from .backends import MAX_ATTEMPTS, DaskBackend, ProcessBackend, SerialBackend, default_workers, make_backend
from .resume import check_resume, sweep_record
from .spec import DEFAULT_ENSEMBLE_SIZE, Sweep, SweepCase, load_sweep, sweep_from_dict
from .store import STORE_FORMAT, Store, write_json
from .tables import rebuild_summary
from .work import Task, Unit, failure_fields, group_key, plan_units, run_task, run_unit

__all__ = ["Sweep", "SweepCase", "SweepReport", "Task", "Unit", "Store", "load_sweep",
           "sweep_from_dict", "case_key", "group_key", "plan_units", "run_task", "run_unit",
           "run_sweep", "SerialBackend", "ProcessBackend", "DaskBackend", "make_backend",
           "default_workers", "pending_cases", "rebuild_summary", "write_json", "failure_fields",
           "STORE_FORMAT", "DEFAULT_ENSEMBLE_SIZE", "check_resume", "MAX_ATTEMPTS"]

log = logging.getLogger(__name__)


@dataclass
class SweepReport:
    """What a :func:`run_sweep` call did (``n_units``: units of work run, ``n_ensembles`` of
    them ensembles of up to ``ensemble_size`` seeds)."""

    n_cases: int
    n_skipped: int = 0
    n_run: int = 0
    n_failed: int = 0
    failures: list = field(default_factory=list)
    n_missing: int = 0
    wall_time_s: float = 0.0
    backend: str = ""
    written: list = field(default_factory=list)
    ensemble_size: int = 1
    n_units: int = 0
    n_ensembles: int = 0

    @property
    def n_ok(self) -> int:
        return self.n_cases - self.n_failed - self.n_missing


def pending_cases(sweep: Sweep, store: Store, keep_histories=False, retry_failed=True) -> list:
    """The cases of ``sweep`` still to run."""
    def todo(c):
        if store.is_done(c.key, keep_histories):
            return False
        return retry_failed or store.state(c.key) != "failed"
    return [c for c in sweep.cases if todo(c)]


def run_sweep(sweep: Sweep, out_dir, backend=None, *, keep_histories: bool = False,
              retry_failed: bool = True, ensemble_size: int | None = None,
              progress: Callable[[int, int, int], None] | None = None,
              accept_changes: bool = False) -> SweepReport:
    """Run the cases of ``sweep`` not yet in ``out_dir``, committing each as it finishes.

    Parameters
    ----------
    sweep : Sweep
    out_dir : path
        The store (created if needed); re-running with the same store skips finished cases.
    backend : SerialBackend, ProcessBackend or DaskBackend, optional
        Default: a process pool over all cores.
    keep_histories : bool
        Also save each full result to ``histories/<key>.nc`` (a done case without one is re-run).
    retry_failed : bool
        Re-run cases recorded as failed (default); False keeps their failure records.
    ensemble_size : int, optional
        Seeds per ensemble chunk (:func:`plan_units`); default ``sweep.ensemble_size``; 1: none.
        Keep it when resuming: a chunk's members are bit-identical only with the same chunks.
    progress : callable, optional
        ``progress(done, total, failed)`` after every committed case (and once at the start).
    accept_changes : bool
        Resume in a folder whose ``sweep.json`` differs from ``sweep`` (an edited sweep, another
        metrovib version; :func:`~metrovib.sweep.resume.check_resume`); default: refuse.

    Returns
    -------
    SweepReport
        The summary files are rebuilt at the end, also when interrupted (KeyboardInterrupt is
        re-raised after that).

    Raises
    ------
    CaseError
        ``out_dir`` holds another sweep (or one of another metrovib version) and not
        ``accept_changes``; or another sweep is running in it.
    """
    t0 = time.perf_counter()
    sweep = _with_ensemble_size(sweep, ensemble_size)
    backend = backend or make_backend()
    store = Store(out_dir)
    report = SweepReport(n_cases=len(sweep.cases), backend=backend.name,
                         ensemble_size=sweep.ensemble_size)
    with store.locked():
        check_resume(store, sweep, accept_changes)
        store.clean_partial()
        write_json(store.root / "sweep.json", sweep_record(sweep))
        todo = pending_cases(sweep, store, keep_histories, retry_failed)
        report.n_skipped = len(sweep.cases) - len(todo)
        units = plan_units(sweep.cases, [c.key for c in todo], sweep.ensemble_size, keep_histories)
        report.n_units, report.n_ensembles = len(units), sum(len(u.tasks) > 1 for u in units)
        failed = sum(store.state(c.key) == "failed" for c in sweep.cases) if not retry_failed else 0
        on_record = _committer(store, report, failed, progress)
        try:
            if units:
                backend.run(units, on_record)
        finally:
            records, report.written = rebuild_summary(store, sweep)
            _tally(sweep, records, report)
            report.wall_time_s = time.perf_counter() - t0
    return report


def _with_ensemble_size(sweep: Sweep, ensemble_size: int | None) -> Sweep:
    if ensemble_size is None or ensemble_size == sweep.ensemble_size:
        return sweep
    if isinstance(ensemble_size, bool) or not isinstance(ensemble_size, int) or ensemble_size < 1:
        raise ValueError(f"ensemble_size: must be an integer >= 1 (got {ensemble_size!r}; 1: no ensembles)")
    return dataclasses.replace(sweep, ensemble_size=ensemble_size)


def _committer(store: Store, report: SweepReport, failed_before: int, progress):
    """The ``on_record`` of a run: commit the record, count it, report progress."""
    counts = {"done": report.n_skipped, "failed": failed_before}
    if progress:
        progress(counts["done"], report.n_cases, counts["failed"])

    def on_record(task: Task, record: dict) -> None:
        result = record.pop("result", None)
        record["case"] = task.case_toml
        store.commit(record, result)
        counts["done"] += 1
        counts["failed"] += record["status"] != "ok"
        report.n_run += 1
        if record["status"] != "ok":
            log.info("case %d (%s) failed: %s", task.index, task.key, record["message"])
        if progress:
            progress(counts["done"], report.n_cases, counts["failed"])
    return on_record


def _tally(sweep: Sweep, records: Mapping, report: SweepReport) -> None:
    """Count missing and failed cases of the final records into ``report``."""
    for c in sweep.cases:
        rec = records[c.key]
        if rec is None:
            report.n_missing += 1
        elif rec["status"] != "ok":
            report.failures.append((c.index, c.key, f"{rec['error_type']}: {rec['message']}"))
    report.n_failed = len(report.failures)
