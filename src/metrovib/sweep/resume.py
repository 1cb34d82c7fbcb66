"""Resuming a sweep folder: is it the same sweep, written by the same metrovib?

``DIR/sweep.json`` records the expanded sweep and the metrovib version that wrote it. Before a
run writes to an existing folder, :func:`check_resume` compares it with the sweep about to run and
refuses (a :class:`~metrovib.errors.CaseError`: the command line exits with status 2) if the
sweep was edited (base case, ``[set]``, axes, explicit cases, statistics, ensemble size, name),
if its cases resolve to other keys, or if another metrovib version or store format wrote it. The
message lists what changed (key: old -> new) and what to do: another folder, or accept the changes
(``--accept-changes``, ``run_sweep(..., accept_changes=True)``). Accepted, the finished cases whose
resolved case is unchanged are kept (they are stored by case key), the others run, and
``sweep.json`` is replaced. A ``sweep.json`` from before versions were recorded is compared
without the version. The file's ``source`` (where the sweep file was) is not compared.
"""

from __future__ import annotations

import json
import tomllib
from typing import Any, Mapping

from ..errors import CaseError
from .store import Store, _json_safe

__all__ = ["sweep_record", "sweep_changes", "check_resume"]

#: the fields of sweep.json compared on resume (the others are derived from them or labels)
COMPARED = ("name", "set", "axes", "variants", "statistics", "execution")
_MAX_LINES = 12


def sweep_record(sweep) -> dict:
    """What ``DIR/sweep.json`` holds for ``sweep``: :meth:`Sweep.to_dict` and the metrovib version."""
    from .._version import __version__

    return json.loads(json.dumps(_json_safe({**sweep.to_dict(), "metrovib_version": __version__})))


def sweep_changes(old: Mapping[str, Any], new: Mapping[str, Any]) -> list:
    """Lines ``what: old -> new`` for every difference between two sweep records that matters."""
    lines = []
    if old.get("format") != new.get("format"):
        lines.append(f"store format: {old.get('format')} -> {new.get('format')}")
    if "metrovib_version" in old and old["metrovib_version"] != new.get("metrovib_version"):
        lines.append(f"metrovib version: {old['metrovib_version']} -> {new.get('metrovib_version')}")
    lines += _dict_changes("base case: ", _flat(_toml(old.get("base_case", ""))),
                           _flat(_toml(new.get("base_case", ""))))
    for field in COMPARED:
        a, b = old.get(field), new.get(field)
        if isinstance(a, Mapping) and isinstance(b, Mapping):
            lines += _dict_changes(f"{field}.", _flat(a, dotted=field in ("statistics", "execution")),
                                   _flat(b, dotted=field in ("statistics", "execution")))
        elif a != b:
            lines.append(f"{field}: {_show(a)} -> {_show(b)}")
    a_keys = [c["key"] for c in old.get("cases", [])]
    b_keys = [c["key"] for c in new.get("cases", [])]
    if a_keys != b_keys:
        added, removed = len(set(b_keys) - set(a_keys)), len(set(a_keys) - set(b_keys))
        lines.append(f"cases: {len(a_keys)} -> {len(b_keys)} ({added} case keys new, {removed} no longer in "
                     "the sweep)")
    return lines


def check_resume(store: Store, sweep, accept_changes: bool = False) -> list:
    """Compare ``store``'s ``sweep.json`` with ``sweep``; refuse a different one unless accepted.

    Parameters
    ----------
    store : Store
        The sweep folder [-] (nothing to check if it has no ``sweep.json``).
    sweep : Sweep
        The sweep about to run (with the ensemble size it will run with) [-].
    accept_changes : bool
        Go on despite differences (returned, for the caller to report) [-].

    Returns
    -------
    list of str
        The differences (empty when the folder holds the same sweep or is new).

    Raises
    ------
    CaseError
        The folder holds another sweep, or one written by another metrovib version or store
        format, and ``accept_changes`` is False; the message says what changed and what to do.
    """
    path = store.root / "sweep.json"
    if not path.is_file():
        return []
    try:
        old = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        old, changes = {}, [f"{path.name}: not readable ({exc})"]
    else:
        changes = sweep_changes(old, sweep_record(sweep))
    if changes and not accept_changes:
        shown = changes[:_MAX_LINES] + ([f"... and {len(changes) - _MAX_LINES} more"]
                                        if len(changes) > _MAX_LINES else [])
        raise CaseError([f"sweep folder {store.root} holds another sweep than the one given "
                         f"(written by metrovib {old.get('metrovib_version', '(version not recorded)')}); "
                         "what changed:"] + [f"  {c}" for c in shown] +
                        ["to go on: write to a new folder (-o NEW_DIR), or resume here with the changes "
                         "accepted (--accept-changes; from Python run_sweep(..., accept_changes=True)): "
                         "finished cases whose resolved case is unchanged are kept, the others run"],
                        key="sweep.json")
    return changes


def _toml(text: str) -> dict:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        return {"(base case)": text}


def _flat(d: Mapping, prefix: str = "", dotted: bool = True) -> dict:
    """Dotted keys of nested tables (``dotted=False``: the top-level keys are dotted case keys)."""
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if dotted and isinstance(v, Mapping) and v:
            out.update(_flat(v, key + "."))
        else:
            out[key] = v
    return out


def _dict_changes(head: str, a: Mapping, b: Mapping) -> list:
    lines = []
    for k in dict.fromkeys([*a, *b]):
        if k not in b:
            lines.append(f"{head}{k}: {_show(a[k])} -> (removed)")
        elif k not in a:
            lines.append(f"{head}{k}: (not set) -> {_show(b[k])}")
        elif a[k] != b[k]:
            lines.append(f"{head}{k}: {_show(a[k])} -> {_show(b[k])}")
    return lines


def _show(v) -> str:
    text = json.dumps(v) if not isinstance(v, str) else repr(v)
    return text if len(text) <= 80 else text[:77] + "..."
