"""Disk cache of transfer functions: one .npz per call, keyed by a hash of everything it depends on.

The key is the SHA-256 of a canonical JSON of the inputs (schemas dumped to dicts, receivers,
frequencies, tolerance, options, the cache format version). Files are written atomically: to a
temporary file in the same directory, then ``os.replace``; a reader never sees a partial file,
and concurrent writers of the same key both leave a complete file.

:func:`in_memory` adds a cache in the process for the duration of a ``with`` block, with or
without a cache directory: an ensemble computes each transfer-function table once and reuses it
for every seed (the tables do not depend on the train or the irregularity).
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import os
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["cache_key", "load", "save", "in_memory", "default_cache_dir", "CACHE_VERSION"]

CACHE_VERSION = 1

_memory: dict | None = None          # (kind, key) -> arrays, inside ``with in_memory():``


@contextlib.contextmanager
def in_memory():
    """Keep every table loaded or saved inside the block in memory (nested blocks share one store).

    :func:`load` looks there first, :func:`save` stores there too (and on disk if a cache directory
    is given); copies are handed out, so a caller's changes do not reach the store.
    """
    global _memory
    outer = _memory
    if outer is None:
        _memory = {}
    try:
        yield
    finally:
        if outer is None:
            _memory = None


def _canon(obj):
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return _canon({"__class__": type(obj).__name__, **dataclasses.asdict(obj)})
    if isinstance(obj, (complex, np.complexfloating)):
        return [float(obj.real).hex(), float(obj.imag).hex()]
    if hasattr(obj, "model_dump"):
        return _canon(obj.model_dump())
    if isinstance(obj, dict):
        return {str(k): _canon(v) for k, v in sorted(obj.items())}
    if isinstance(obj, (list, tuple)):
        return [_canon(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [_canon(v) for v in obj.tolist()]
    if isinstance(obj, (float, np.floating)):
        return float(obj).hex()                     # exact
    if isinstance(obj, (np.integer,)):
        return int(obj)
    return obj


def cache_key(kind, **inputs):
    """Hex SHA-256 of ``kind`` and the inputs (canonical JSON, floats exact)."""
    payload = json.dumps({"kind": kind, "version": CACHE_VERSION, "inputs": _canon(inputs)},
                         sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(payload.encode()).hexdigest()


def _path(cache_dir, kind, key):
    return Path(cache_dir) / f"{kind}-{key[:32]}.npz"


def load(cache_dir, kind, key):
    """The cached arrays as a dict, or None (no cache dir, no file, or unreadable file)."""
    if _memory is not None and (kind, key) in _memory:
        return {k: v.copy() for k, v in _memory[(kind, key)].items()}
    if cache_dir is None:
        return None
    path = _path(cache_dir, kind, key)
    try:
        with np.load(path, allow_pickle=False) as data:
            if str(data["key"]) != key:
                return None
            out = {k: data[k] for k in data.files if k != "key"}
    except (OSError, KeyError, ValueError):
        return None
    if _memory is not None:
        _memory[(kind, key)] = {k: v.copy() for k, v in out.items()}
    return out


def save(cache_dir, kind, key, **arrays):
    """Write arrays atomically under the key; returns the path (or None without cache dir)."""
    if _memory is not None:
        _memory[(kind, key)] = {k: np.array(v, copy=True) for k, v in arrays.items()}
    if cache_dir is None:
        return None
    cache_dir = Path(cache_dir)
    cache_dir.mkdir(parents=True, exist_ok=True)
    path = _path(cache_dir, kind, key)
    fd, tmp = tempfile.mkstemp(dir=cache_dir, prefix=f".{path.stem}-", suffix=".npz")
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, key=np.array(key), **arrays)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def default_cache_dir() -> Path:
    """``$METROVIB_CACHE`` or ``$XDG_CACHE_HOME/metrovib/ground`` (``~/.cache/metrovib/ground``)."""
    env = os.environ.get("METROVIB_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "metrovib" / "ground"
