"""Sweep files: parsing, axes and ranges, expansion into cases, validation before anything runs.

A sweep file (TOML, ``docs/sweeps.md``) names a base case and axes of dotted case keys; the
cases are the Cartesian product of the axes (times an optional explicit list ``[[cases]]``).
:func:`load_sweep` expands and validates every case and returns a frozen :class:`Sweep`; nothing
here runs a case or touches a store (:mod:`metrovib.sweep` does).
"""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from ..case.config import Case, case_key, load_case, read_toml
from ..errors import CaseError, key_text
from .axes import _axis_values, _table
from .store import STORE_FORMAT

__all__ = ["Sweep", "SweepCase", "load_sweep", "sweep_from_dict", "DEFAULT_ENSEMBLE_SIZE"]

SWEEP_KEYS = ("base", "name", "plugins", "set", "axes", "cases", "statistics", "execution")
STATISTICS_KEYS = ("over", "percentiles")
EXECUTION_KEYS = ("ensemble_size",)
DEFAULT_OVER = "irregularity.seed"
DEFAULT_PERCENTILES = (5.0, 50.0, 95.0)
#: seeds of one otherwise identical case run together as one ensemble (1: no ensembles)
DEFAULT_ENSEMBLE_SIZE = 16
_MAX_MESSAGES = 30


@dataclass(frozen=True)
class SweepCase:
    """One expanded, validated case of a sweep.

    Attributes
    ----------
    index : int
        Position in expansion order (explicit cases outermost, then the axes, last axis fastest).
    key : str
        Store key: :func:`case_key` of ``case``.
    grid : tuple of int
        Index along each of :attr:`Sweep.dims`.
    values : dict
        Column name -> value: ``"variant"`` (explicit case number), explicit keys, axis keys.
    case : Case
        The validated case.
    """

    index: int
    key: str
    grid: tuple
    values: Mapping[str, Any]
    case: Case


@dataclass(frozen=True)
class Sweep:
    """A validated sweep: the base case, its axes and every expanded case.

    Attributes
    ----------
    base : Case
        The base case with ``[set]`` applied.
    axes : dict of str -> tuple
        Dotted case key -> values, in file order.
    variants : tuple of dict
        The explicit ``[[cases]]`` (dotted key -> value); empty if none were given.
    over : str or None
        The axis that statistics are taken over (by default ``irregularity.seed`` if it is an axis).
    percentiles : tuple of float
        Percentiles [%] of the statistics.
    cases : tuple of SweepCase
    source : str
        The sweep file, if read from one.
    ensemble_size : int
        ``[execution] ensemble_size``: seeds of an otherwise identical case run together as one
        ensemble, at most this many (1: every case on its own).
    """

    name: str
    base: Case
    axes: Mapping[str, tuple]
    variants: tuple
    fixed: Mapping[str, Any]
    over: str | None
    percentiles: tuple
    cases: tuple
    source: str = ""
    ensemble_size: int = DEFAULT_ENSEMBLE_SIZE

    @property
    def dims(self) -> tuple:
        """Grid dimensions: ``"variant"`` (with explicit cases, or when there are no axes), axes."""
        return (("variant",) if self.variants or not self.axes else ()) + tuple(self.axes)

    @property
    def variant_keys(self) -> tuple:
        """Dotted keys set by the explicit cases (first-seen order)."""
        return tuple(dict.fromkeys(k for v in self.variants for k in v))

    @property
    def columns(self) -> tuple:
        """Summary columns that identify a case (before the metrics)."""
        lead = ("variant",) if "variant" in self.dims else ()
        return lead + self.variant_keys + tuple(self.axes)

    def coords(self) -> dict:
        """Dimension -> coordinate values."""
        n_var = max(1, len(self.variants))
        return {d: (list(range(n_var)) if d == "variant" else list(self.axes[d])) for d in self.dims}

    def to_dict(self) -> dict:
        """Plain data for ``DIR/sweep.json``."""
        return {"format": STORE_FORMAT, "name": self.name, "source": self.source,
                "base_case": self.base.to_toml(), "set": dict(self.fixed),
                "axes": {k: list(v) for k, v in self.axes.items()},
                "variants": [dict(v) for v in self.variants], "dims": list(self.dims),
                "columns": list(self.columns),
                "statistics": {"over": self.over, "percentiles": list(self.percentiles)},
                "execution": {"ensemble_size": self.ensemble_size},
                "cases": [{"index": c.index, "key": c.key, "values": dict(c.values)} for c in self.cases]}


def load_sweep(path) -> Sweep:
    """Read a sweep file, expand it and validate every case.

    Raises
    ------
    CaseError
        Listing every problem as ``dotted.key: what is wrong``; a problem of expanded cases names
        how many cases have it and the first one.
    """
    path = Path(path)
    return sweep_from_dict(read_toml(path, "sweep file"), path.parent, source=str(path))


def sweep_from_dict(data: Mapping[str, Any], base_dir=".", source: str = "") -> Sweep:
    """Expand and validate a sweep given as parsed TOML (see :func:`load_sweep`)."""
    base_dir = Path(base_dir)
    errors = [f"{key_text(k)}: unknown key; allowed: {', '.join(SWEEP_KEYS)}" for k in data if k not in SWEEP_KEYS]
    plugins = base = None
    try:
        plugins = _plugins(data.get("plugins"))
    except CaseError as exc:
        errors.extend(exc.messages)
    try:
        base = _base_case(data.get("base"), base_dir)
    except CaseError as exc:
        errors.extend(exc.messages)
    if plugins and base is not None:
        base = dataclasses.replace(base, plugins=tuple(dict.fromkeys(base.plugins + plugins)))
    name = data.get("name", base.name if base is not None else "")
    if not isinstance(name, str):
        errors.append(f"name: must be a string (got {name!r})")
    n0 = len(errors)
    fixed = _table(data.get("set", {}), "set", errors, ranges=False)
    set_ok = len(errors) == n0
    axes = {k: v for k, v in _table(data.get("axes", {}), "axes", errors, ranges=True).items()}
    axes = {k: _axis_values(k, v, errors) for k, v in axes.items()}
    variants = _variants(data.get("cases"), errors)
    for k in axes:
        if k in fixed:
            errors.append(f"{k}: given both in [axes] and in [set]; allowed: one of them")
        if any(k in v for v in variants):
            errors.append(f"{k}: given both in [axes] and in [[cases]]; allowed: one of them")
    grid_ok = len(errors) == n0
    over, percentiles = _statistics(data.get("statistics", {}), axes, errors)
    ensemble_size = _execution(data.get("execution", {}), errors)
    if base is not None and set_ok:
        try:
            base = base.updated(fixed)
        except CaseError as exc:
            errors.extend(f"set: {m}" for m in exc.messages)
            base = None
    cases = ()
    if base is not None and grid_ok:                 # the cases can be expanded and checked
        try:
            cases = _expand(base, axes, variants)
        except CaseError as exc:
            errors.extend(exc.messages)
    if errors:
        raise CaseError(errors, key=_key_of(errors[0]))
    return Sweep(name=name, base=base, axes=axes, variants=tuple(variants), fixed=fixed, over=over,
                 percentiles=percentiles, cases=cases, source=source, ensemble_size=ensemble_size)


def _plugins(raw) -> tuple:
    """Import the sweep file's ``[plugins] modules``; every case of the sweep carries them."""
    from ..case.plugins import load_modules

    if raw is None:
        return ()
    if not isinstance(raw, dict) or set(raw) - {"modules"}:
        raise CaseError(f"plugins: must be a table with the one key 'modules' (got {raw!r})", key="plugins")
    load_modules(raw.get("modules", []))
    return tuple(raw.get("modules", []))


def _key_of(message: str) -> str:
    key = message.split(":")[0].strip()
    if key.startswith("base ("):                 # a problem of the base case file
        return "base"
    if key == "set" and message.count(":") > 1:  # a problem of the base case with [set] applied
        return _key_of(message.split(":", 1)[1])
    return key


def _base_case(raw, base_dir: Path) -> Case:
    if not isinstance(raw, str):
        raise CaseError("base: required key missing or not a string; allowed: the path of a case "
                        "file, relative to the sweep file", key="base")
    try:
        return load_case(base_dir / raw)
    except CaseError as exc:
        raise CaseError([f"base ({raw}): {m}" for m in exc.messages], key="base") from None


def _variants(raw, errors: list) -> list:
    if raw is None:
        return []
    if not isinstance(raw, list) or not raw:
        errors.append("cases: must be a non-empty array of tables ([[cases]]) of dotted case keys")
        return []
    out = []
    for i, entry in enumerate(raw):
        if not isinstance(entry, dict):
            errors.append(f"cases[{i}]: must be a table of dotted case keys (got {entry!r})")
            continue
        out.append(_table(entry, f"cases[{i}]", errors, ranges=False))
    return out


def _statistics(raw, axes: Mapping, errors: list):
    if not isinstance(raw, dict):
        errors.append(f"statistics: must be a table (got {raw!r}); allowed keys: over, percentiles")
        return None, DEFAULT_PERCENTILES
    errors += [f"statistics.{key_text(k)}: unknown key; allowed: {', '.join(STATISTICS_KEYS)}"
               for k in raw if k not in STATISTICS_KEYS]
    over = raw.get("over", DEFAULT_OVER if DEFAULT_OVER in axes else "")
    if not isinstance(over, str) or (over and over not in axes):
        errors.append(f"statistics.over: {over!r} is not an axis; allowed: "
                      + ", ".join(repr(k) for k in axes) + " or \"\" (no statistics)")
        over = ""
    pct = raw.get("percentiles", list(DEFAULT_PERCENTILES))
    ok = isinstance(pct, list) and all(isinstance(q, (int, float)) and not isinstance(q, bool)
                                       and 0 <= q <= 100 for q in pct)
    if not ok:
        errors.append(f"statistics.percentiles: {pct!r}; allowed: a list of numbers in [0, 100]")
        pct = list(DEFAULT_PERCENTILES)
    return (over or None), tuple(float(q) for q in pct)


def _execution(raw, errors: list) -> int:
    if not isinstance(raw, dict):
        errors.append(f"execution: must be a table (got {raw!r}); allowed keys: "
                      + ", ".join(EXECUTION_KEYS))
        return DEFAULT_ENSEMBLE_SIZE
    errors += [f"execution.{key_text(k)}: unknown key; allowed: {', '.join(EXECUTION_KEYS)}"
               for k in raw if k not in EXECUTION_KEYS]
    size = raw.get("ensemble_size", DEFAULT_ENSEMBLE_SIZE)
    if not isinstance(size, int) or isinstance(size, bool) or size < 1:
        errors.append(f"execution.ensemble_size: {size!r}; allowed: an integer >= 1 "
                      "(1: no ensembles)")
        return DEFAULT_ENSEMBLE_SIZE
    return size


def _get_dotted(data: Mapping, key: str):
    node: Any = data
    for part in key.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return None
        node = node[part]
    return node


def _expand(base: Case, axes: Mapping[str, tuple], variants: list) -> tuple:
    """Every case of the sweep, validated; raises one CaseError for all problems."""
    keys = list(axes)
    vkeys = list(dict.fromkeys(k for v in variants for k in v))
    with_variant = bool(variants) or not axes
    problems: dict[str, list[int]] = {}
    described: dict[int, str] = {}
    seen: dict[str, int] = {}
    out = []
    grids = itertools.product(range(max(1, len(variants))), *(range(len(axes[k])) for k in keys))
    for index, grid in enumerate(grids):
        variant = variants[grid[0]] if variants else {}
        changes = dict(variant)
        changes.update({k: axes[k][j] for k, j in zip(keys, grid[1:])})
        values = {"variant": grid[0]} if with_variant else {}
        described[index] = _describe(index, changes)
        try:
            case = base.updated(changes)
        except CaseError as exc:
            for m in exc.messages:
                problems.setdefault(m, []).append(index)
            continue
        resolved = case.to_dict()
        values.update({k: variant[k] if k in variant else _get_dotted(resolved, k) for k in vkeys})
        values.update({k: axes[k][j] for k, j in zip(keys, grid[1:])})
        key = case_key(case)
        if key in seen:
            problems.setdefault(f"cases: {described[seen[key]]} and {described[index]} are the same "
                                "resolved case; allowed: distinct cases", []).append(index)
            continue
        seen[key] = index
        out.append(SweepCase(index=index, key=key, grid=grid if with_variant else grid[1:],
                             values=values, case=case))
    if problems:
        raise CaseError(_problem_lines(problems, described), key=_key_of(next(iter(problems))))
    return tuple(out)


def _describe(index: int, changes: Mapping) -> str:
    shown = ", ".join(f"{k}={v!r}" for k, v in changes.items())
    return f"case {index} ({shown})" if shown else f"case {index}"


def _problem_lines(problems: Mapping[str, list], described: Mapping[int, str]) -> list:
    lines = []
    for message, idx in list(problems.items())[:_MAX_MESSAGES]:
        where = described[idx[0]] if len(idx) == 1 else f"{len(idx)} cases, first {described[idx[0]]}"
        lines.append(f"{message} [{where}]")
    if len(problems) > _MAX_MESSAGES:
        lines.append(f"... and {len(problems) - _MAX_MESSAGES} more distinct problems")
    return lines

