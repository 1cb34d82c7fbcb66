"""Units of work of a sweep: what a worker runs, and how cases are grouped into ensembles.

A :class:`Task` is one case as plain, picklable data. A :class:`Unit` is what a backend hands to a
worker: one task, or a chunk of tasks that differ only in ``irregularity.seed``, run together by
:func:`metrovib.simulate_ensemble` (one factorisation, one multi-RHS compiled pass).
:func:`run_unit` returns one record per member still to run; a failure is a record, never an
exception.

Grouping rule (:func:`plan_units`; deterministic and independent of what is already done): cases
whose resolved cases are equal but for the seed (:func:`group_key`: compiled engine, a seeded
irregularity) form a group; its members are sorted by seed and cut into consecutive chunks of
``ensemble_size`` (the last one may be smaller; a chunk of one is a single run). A chunk with any
member still to run is run whole, and only the members still to run are recorded. A member is so
always computed in the same ensemble: a resumed sweep equals a clean one bit for bit, whatever the
executor. If the ensemble raises, the members still to run are run one by one, so each gets its
own success or failure record.
"""

from __future__ import annotations

import hashlib
import logging
import os
import socket
import time
import tomllib
import traceback
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Mapping

import tomli_w

from ..case.config import Case, case_from_dict, case_key
from .store import STORE_FORMAT

__all__ = ["Task", "Unit", "group_key", "plan_units", "run_task", "run_unit", "failure_fields",
           "lost_records", "as_unit"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Task:
    """What a worker needs to run one case: plain, picklable data."""

    key: str
    index: int
    case_toml: str
    base_dir: str
    values: Mapping[str, Any] = field(default_factory=dict)
    keep_history: bool = False

    @classmethod
    def of(cls, sc, keep_history: bool = False) -> "Task":
        """The task of a :class:`~metrovib.sweep_spec.SweepCase`."""
        return cls(key=sc.key, index=sc.index, case_toml=sc.case.to_toml(),
                   base_dir=str(sc.case.base_dir), values=dict(sc.values), keep_history=keep_history)


@dataclass(frozen=True)
class Unit:
    """One unit of work: ``tasks`` (one case, or an ensemble chunk in ascending seed order) and
    ``todo``, the keys of the members to return records for."""

    tasks: tuple
    todo: frozenset

    @property
    def key(self) -> str:
        """The case key of a single task; ``ens-<hash of the member keys>`` for a chunk."""
        if len(self.tasks) == 1:
            return self.tasks[0].key
        joined = ",".join(t.key for t in self.tasks)
        return "ens-" + hashlib.sha256(joined.encode("ascii")).hexdigest()[:20]

    @property
    def index(self) -> int:
        """Expansion index of the first member still to run."""
        return min(t.index for t in self.wanted)

    @property
    def wanted(self) -> list:
        """The members to return records for, in chunk order."""
        return [t for t in self.tasks if t.key in self.todo]

    def task(self, key: str) -> Task:
        return next(t for t in self.tasks if t.key == key)


def as_unit(item) -> Unit:
    """``item`` if it is a :class:`Unit`; a one-task unit for a :class:`Task`."""
    return item if isinstance(item, Unit) else Unit((item,), frozenset({item.key}))


def group_key(case: Case) -> str | None:
    """Hash of the resolved case without its name and ``irregularity.seed``; None if the case
    cannot run in an ensemble (not the compiled engine, or an irregularity without a seed)."""
    if case.run.engine != "compiled" or "seed" not in type(case.irregularity).model_fields:
        return None
    return case_key(case, ignore=("name", "irregularity.seed"))


def plan_units(cases: Iterable, todo: Iterable[str], ensemble_size: int,
               keep_history: bool = False) -> list:
    """The units that run the cases ``todo`` (keys) of ``cases`` (all the sweep's SweepCases).

    See the module docstring for the rule. Units come in the expansion order of their first
    member; ``ensemble_size = 1`` gives one unit per case.
    """
    todo = set(todo)
    groups: dict = {}
    for c in cases:
        g = group_key(c.case) if ensemble_size > 1 else None
        groups.setdefault(c.key if g is None else f"group-{g}", []).append(c)
    units = []
    for members in groups.values():
        members = sorted(members, key=lambda c: c.case.irregularity.seed) if len(members) > 1 else members
        for start in range(0, len(members), ensemble_size):
            chunk = members[start:start + ensemble_size]
            wanted = frozenset(c.key for c in chunk if c.key in todo)
            if wanted:
                units.append(Unit(tuple(Task.of(c, keep_history) for c in chunk), wanted))
    return units


# ============================================================================ in the worker
def run_task(task: Task) -> dict:
    """Run one case and return its record; a failure is returned as a record, never raised.

    The case is rebuilt from its resolved TOML in every backend (also in-process), so all
    backends run exactly the same input. With ``task.keep_history`` the :class:`Result` is
    returned under ``"result"`` (the coordinator saves it).
    """
    from ..simulate import simulate

    def run():
        case = _case(task)
        return _with_receivers(case, [simulate(case)])[0]

    return _record(task, run, ensemble_size=1)


def run_unit(unit) -> list:
    """Run a :class:`Unit` (or a :class:`Task`); one record per member in ``unit.todo``."""
    unit = as_unit(unit)
    if len(unit.tasks) == 1:
        return [run_task(unit.tasks[0])]
    try:
        return _run_ensemble(unit)
    except Exception as exc:  # noqa: BLE001  (one failing member: run the chunk one by one)
        note = f"{type(exc).__name__}: {exc}"
        log.info("ensemble of %d (first case %d) failed (%s); running its cases one by one",
                 len(unit.tasks), unit.tasks[0].index, note)
        return [dict(run_task(t), ensemble_error=note) for t in unit.wanted]


def _case(task: Task) -> Case:
    return case_from_dict(tomllib.loads(task.case_toml), task.base_dir)


def _run_ensemble(unit: Unit) -> list:
    from ..ensemble import simulate_ensemble

    t0 = time.perf_counter()
    cases = [_case(t) for t in unit.tasks]
    groups = {group_key(c) for c in cases}
    if len(groups) != 1 or None in groups:
        raise ValueError("the cases of an ensemble must differ only in irregularity.seed")
    results = _with_receivers(cases[0], simulate_ensemble(cases[0], [c.irregularity.seed for c in cases]))
    share = (time.perf_counter() - t0) / len(cases)
    return [_record(t, lambda r=r: r, ensemble_size=len(cases), extra_wall=share)
            for t, r in zip(unit.tasks, results) if t.key in unit.todo]


def _with_receivers(case: Case, results: list) -> list:
    """The results with their receivers when the case has ``[tunnel]`` and ``[soil]``, as ``metrovib
    run`` computes them (:func:`metrovib.ensemble.ensemble_receivers`; transfer functions from the
    disk cache :func:`metrovib.ground.cache.default_cache_dir`, shared by an ensemble's seeds)."""
    if case.ground is None:
        return results
    from ..ensemble import ensemble_receivers
    from ..ground.cache import default_cache_dir

    return ensemble_receivers(case, results, cache_dir=default_cache_dir())


def _record(task: Task, get_result: Callable, ensemble_size: int, extra_wall: float = 0.0) -> dict:
    """The record of one member: ``get_result()`` (a Result) and its metrics, or the failure."""
    from ..assess.metrics import case_metrics

    t0 = time.perf_counter()
    rec: dict = {"format": STORE_FORMAT, "key": task.key, "index": task.index,
                 "values": dict(task.values)}
    try:
        result = get_result()
        rec.update(status="ok", metrics=case_metrics(result), counters=_plain(result.counters))
        if task.keep_history:
            rec["result"] = result
    except Exception as exc:  # noqa: BLE001  (any failure of one case is recorded, the sweep goes on)
        rec.update(failure_fields(exc, traceback.format_exc()))
    rec.update(ensemble_size=ensemble_size, wall_time_s=time.perf_counter() - t0 + extra_wall,
               host=socket.gethostname(), pid=os.getpid())
    return rec


def failure_fields(exc: BaseException, tb: str = "") -> dict:
    """The fields of a failure record for ``exc``."""
    return {"status": "failed", "error_type": type(exc).__name__, "message": str(exc), "traceback": tb}


def lost_records(unit, message: str) -> list:
    """``WorkerLost`` failure records for the members of a unit whose result never came back."""
    unit = as_unit(unit)
    out = []
    for t in unit.wanted:
        rec = {"format": STORE_FORMAT, "key": t.key, "index": t.index, "values": dict(t.values)}
        rec.update(status="failed", error_type="WorkerLost", message=message, traceback="",
                   ensemble_size=len(unit.tasks))
        out.append(rec)
    return out


def _plain(d: Mapping) -> dict:
    return {k: (v if isinstance(v, (str, bool, int)) or v is None else float(v)) for k, v in d.items()}
