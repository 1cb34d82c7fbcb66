"""The store of a sweep: atomic commits of case and error records, the lock (no aggregation).

A store is a folder written only by the coordinating process::

    DIR/sweep.json              the expanded sweep (base case, axes, case keys in order)
    DIR/cases/<key>.json        a finished case: metrics, counters, resolved case TOML, status "ok"
    DIR/cases/<key>.error.json  a failed case: error type, message, traceback, resolved case
    DIR/histories/<key>.nc      the full result (only with ``keep_histories``)
    DIR/summary.csv|.parquet|.nc, DIR/statistics.csv|.parquet   rebuilt from the case files

``<key>`` (:func:`metrovib.case.config.case_key`) is a hash of the resolved case, its name excluded, so a case is found
again whatever sweep, executor or order produced it. Every write is atomic (temporary file,
fsync, rename): a case file is complete or absent.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
from pathlib import Path
from typing import Mapping

from ..errors import CaseError, OutputError
from ..results.safe_output import atomic_write

__all__ = ["Store", "write_json", "STORE_FORMAT"]

STORE_FORMAT = 1


class Store:
    """The output folder of a sweep; every write is atomic (temporary file, fsync, rename)."""

    def __init__(self, root):
        self.root = Path(root)
        self.cases_dir = self.root / "cases"
        self.histories_dir = self.root / "histories"

    def case_path(self, key: str) -> Path:
        return self.cases_dir / f"{key}.json"

    def error_path(self, key: str) -> Path:
        return self.cases_dir / f"{key}.error.json"

    def history_path(self, key: str) -> Path:
        return self.histories_dir / f"{key}.nc"

    @contextlib.contextmanager
    def locked(self):
        """Hold ``DIR/.lock`` (released by the OS even if the process is killed)."""
        try:
            self.root.mkdir(parents=True, exist_ok=True)
            fh = open(self.root / ".lock", "a+")
        except OSError as exc:
            raise OutputError(self.root, exc.strerror or str(exc), exc.errno) from None
        try:
            import fcntl
        except ImportError:  # pragma: no cover  (Windows: no lock)
            with fh:
                yield
            return
        with fh:
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                raise CaseError(f"sweep folder {self.root} is in use by another running sweep") from None
            try:
                yield
            finally:
                fcntl.flock(fh, fcntl.LOCK_UN)

    def clean_partial(self) -> int:
        """Remove temporary files left by an interrupted write; returns how many."""
        n = 0
        for d in (self.root, self.cases_dir, self.histories_dir):
            for p in d.glob(".*.part") if d.is_dir() else ():
                p.unlink(missing_ok=True)
                n += 1
        return n

    def state(self, key: str) -> str | None:
        """``"ok"``, ``"failed"`` or None (not run yet)."""
        if self.case_path(key).is_file():
            return "ok"
        return "failed" if self.error_path(key).is_file() else None

    def is_done(self, key: str, keep_histories: bool = False) -> bool:
        ok = self.case_path(key).is_file()
        return ok and (not keep_histories or self.history_path(key).is_file())

    def load(self, key: str) -> dict | None:
        """The record of a case (success preferred over a stale failure), or None."""
        for path in (self.case_path(key), self.error_path(key)):
            if path.is_file():
                return json.loads(path.read_text(encoding="utf-8"))
        return None

    def commit(self, record: Mapping, result=None) -> None:
        """Write a case record; with ``result``, its history first (the record is the commit)."""
        key = record["key"]
        if record["status"] == "ok":
            if result is not None:
                result.save(self.history_path(key))
            write_json(self.case_path(key), record)
            self.error_path(key).unlink(missing_ok=True)
        else:
            write_json(self.error_path(key), record)


def write_json(path: Path, obj) -> None:
    """Write JSON atomically; NaN and inf are written as null."""
    text = json.dumps(_json_safe(obj), indent=1, allow_nan=False) + "\n"

    def writer(tmp):
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
    atomic_write(path, writer)


def _json_safe(obj):
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, Mapping):
        return {str(k): _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_safe(v) for v in obj]
    return obj
