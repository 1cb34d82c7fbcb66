"""Hypothesis strategies for bad input: mutations of parsed TOML files and of profile CSV files.

A mutation of a parsed file (nested dicts and lists) picks a place in it and removes the key,
renames it, gives it a value of another type (str, int, float, bool, list, table), an extreme
number (negative, zero, NaN, inf, huge, tiny) or turns a table into a list; one to three of them
are applied. File-level mutations truncate the text at a random byte. Profile CSV mutations
shuffle, duplicate or drop rows, put text or non-finite numbers in a cell or cut the file.
"""

from __future__ import annotations

import copy
import math

from hypothesis import strategies as st

__all__ = ["mutated", "truncated", "profile_text", "EXTREMES", "places"]

#: numbers that break naive validation
EXTREMES = (-1.0, -1, 0, 0.0, -0.0, math.nan, math.inf, -math.inf, 1e308, -1e308, 1e-308, 2 ** 63,
            2 ** 70, -(2 ** 70), 1e30, -1e-12)

_SCALARS = st.one_of(
    st.text(max_size=6),
    st.integers(min_value=-(2 ** 70), max_value=2 ** 70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(),
    st.sampled_from(EXTREMES),
)
_VALUES = st.one_of(
    _SCALARS,
    st.lists(_SCALARS, max_size=3),
    st.dictionaries(st.text(min_size=1, max_size=5), _SCALARS, max_size=2),
)


def places(node, prefix=()):
    """Every path (tuple of keys and list indices) into ``node`` (not the root itself)."""
    out = []
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for k, v in items:
        out.append(prefix + (k,))
        out.extend(places(v, prefix + (k,)))
    return out


def _parent(data, path):
    node = data
    for p in path[:-1]:
        node = node[p]
    return node


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


@st.composite
def _one(draw, data):
    """Apply one mutation to ``data`` in place; returns its description."""
    paths = places(data)
    if not paths:
        return "nothing"
    numeric = [p for p in paths if _is_number(_parent(data, p)[p[-1]])]
    tables = [p for p in paths if isinstance(_parent(data, p)[p[-1]], dict)]
    kinds = ["remove", "rename", "retype"] + ["extreme"] * bool(numeric) + ["table_to_list"] * bool(tables)
    kind = draw(st.sampled_from(kinds))
    path = draw(st.sampled_from({"extreme": numeric, "table_to_list": tables}.get(kind, paths)))
    parent, last = _parent(data, path), path[-1]
    if kind == "remove":
        del parent[last]
    elif kind == "rename" and isinstance(parent, dict):
        new = draw(st.one_of(st.text(min_size=1, max_size=8),
                             st.sampled_from([str(last)[:-1] or "x", str(last) + "_", str(last).upper()])))
        value = parent.pop(last)
        parent[new] = value
    elif kind == "extreme":
        old = parent[last]
        parent[last] = draw(st.sampled_from(EXTREMES + (-old, old * 1e12, old * 1e-12)))
    elif kind == "table_to_list":
        table = parent[last]
        parent[last] = draw(st.sampled_from([[table], list(table.values()), [], [table, table]]))
    else:                                           # retype (also a rename inside a list)
        parent[last] = draw(_VALUES)
    return f"{kind} {'.'.join(map(str, path))}"


@st.composite
def mutated(draw, base: dict, max_mutations: int = 3):
    """A deep copy of ``base`` with one to ``max_mutations`` mutations; returns (data, descriptions)."""
    data = copy.deepcopy(base)
    done = [draw(_one(data)) for _ in range(draw(st.integers(1, max_mutations)))]
    return data, done


def truncated(text: bytes):
    """``text`` cut at a random byte (possibly inside a UTF-8 sequence or a token)."""
    return st.integers(0, max(len(text) - 1, 0)).map(lambda n: text[:n])


_CELLS = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr),
                   st.sampled_from(["", "nan", "inf", "-inf", "abc", "1e999", "0x10", " ", "1,2", "--1"]),
                   st.text(max_size=4))


@st.composite
def profile_text(draw, rows, header: str = "x,r"):
    """CSV text of a profile made from ``rows`` [(x [m], r [m])] with one to three faults: rows
    swapped (unsorted), duplicated or dropped, a cell replaced, the header removed, a column
    dropped, the text truncated at a random byte."""
    rows = [list(map(repr, r)) for r in rows]
    head, cut = [header], False
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(["swap", "duplicate", "drop", "cell", "no_header", "column", "truncate"]))
        if kind == "swap" and len(rows) > 1:
            i, j = draw(st.integers(0, len(rows) - 1)), draw(st.integers(0, len(rows) - 1))
            rows[i], rows[j] = rows[j], rows[i]
        elif kind == "duplicate" and rows:
            i = draw(st.integers(0, len(rows) - 1))
            rows.insert(i, list(rows[i]))
        elif kind == "drop" and rows:
            del rows[draw(st.integers(0, len(rows) - 1))]
        elif kind == "cell" and rows:
            i = draw(st.integers(0, len(rows) - 1))
            rows[i][draw(st.integers(0, len(rows[i]) - 1))] = draw(_CELLS)
        elif kind == "no_header":
            head = []
        elif kind == "column" and rows:
            i = draw(st.integers(0, len(rows) - 1))
            rows[i] = rows[i][:1]
        elif kind == "truncate":
            cut = True
    data = ("\n".join(head + [",".join(r) for r in rows]) + "\n").encode("utf-8", errors="surrogatepass")
    return data[: draw(st.integers(0, len(data)))] if cut else data
