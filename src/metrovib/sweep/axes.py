"""Sweep-file tables and axes: dotted-key tables flattened, axis values from lists and ranges.

Helpers of :mod:`metrovib.sweep.spec`; problems are appended to the caller's ``errors`` as
``dotted.key: what is wrong; allowed: ...``.
"""

from __future__ import annotations

import json
import math
import re

_INT_RANGE = re.compile(r"^\s*(-?\d+)\s*\.\.\s*(-?\d+)\s*$")
_RANGE_KEYS = frozenset({"start", "stop", "num", "step"})


def _is_range(value) -> bool:
    return isinstance(value, dict) and {"start", "stop"} <= set(value) and set(value) <= _RANGE_KEYS


def _table(raw, prefix: str, errors: list, ranges: bool) -> dict:
    """Flatten a (possibly nested) TOML table to ``dotted.key -> value``."""
    if not isinstance(raw, dict):
        errors.append(f"{prefix}: must be a table of dotted case keys (got {raw!r})")
        return {}
    out: dict = {}

    def walk(table, path):
        for k, v in table.items():
            key = f"{path}.{k}" if path else k
            if isinstance(v, dict) and v and not (ranges and _is_range(v)):
                walk(v, key)
            elif key in out:
                errors.append(f"{prefix}.{key}: given twice")
            else:
                out[key] = v
    walk(raw, "")
    return out


def _axis_values(key: str, raw, errors: list) -> tuple:
    """Values of one axis: a list, an inclusive integer range "a..b", or {start, stop, num|step}."""
    where = f"axes.{key}"
    if isinstance(raw, list):
        values = list(raw)
    elif isinstance(raw, str) and _INT_RANGE.match(raw):
        a, b = (int(g) for g in _INT_RANGE.match(raw).groups())
        values = list(range(a, b + 1))
        if not values:
            errors.append(f"{where}: range {raw!r} is empty; allowed: \"a..b\" with a <= b")
    elif _is_range(raw):
        values = _numeric_range(where, raw, errors)
    else:
        errors.append(f"{where}: {raw!r} is not an axis; allowed: a list of values, an inclusive "
                      "integer range \"a..b\", or a table {start, stop, num} / {start, stop, step}")
        return ()
    if isinstance(raw, list) and not values:
        errors.append(f"{where}: empty list; allowed: at least one value")
    seen = set()
    for v in values:
        tag = json.dumps(v, sort_keys=True)
        if tag in seen:
            errors.append(f"{where}: value {v!r} appears twice")
        seen.add(tag)
    return tuple(values)


def _numeric_range(where: str, raw: dict, errors: list) -> list:
    start, stop, num, step = (raw.get(k) for k in ("start", "stop", "num", "step"))
    numbers = all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in (start, stop))
    if not numbers or (num is None) == (step is None):
        errors.append(f"{where}: a range table needs numbers start, stop and exactly one of num, step")
        return []
    if num is not None:
        if not isinstance(num, int) or isinstance(num, bool) or num < 1:
            errors.append(f"{where}.num: must be an integer >= 1 (got {num!r})")
            return []
        if num == 1:
            return [start]
        return [_tidy(start + (stop - start) * i / (num - 1)) for i in range(num)]
    if not isinstance(step, (int, float)) or isinstance(step, bool) or step == 0 or \
            (stop - start) * step < 0:
        errors.append(f"{where}.step: must be a non-zero number leading from start to stop (got {step!r})")
        return []
    n = int(math.floor((stop - start) / step + 1e-9)) + 1
    if all(isinstance(x, int) for x in (start, step)):
        return [start + i * step for i in range(n)]
    return [_tidy(start + i * step) for i in range(n)]


def _tidy(x: float) -> float:
    """Round a computed range value to 12 significant digits (0.1 * 3 -> 0.3)."""
    return float(f"{x:.12g}")
