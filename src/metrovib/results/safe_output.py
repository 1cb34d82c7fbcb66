"""Safe output files: atomic, durable writes and one clear error when a file cannot be written.

:func:`atomic_write` writes through a temporary file in the target folder, fsyncs it, renames it
into place and fsyncs the folder, so an output file is either complete or absent (also when two
processes write the same path at once: the last rename wins, whole). When the write fails, for
whatever reason (a read-only folder, a full disk, a file-size limit, a path through a file,
Ctrl-C), the temporary file and any folder the call created are removed, and an I/O failure is
raised as one :class:`~metrovib.errors.OutputError` naming the path and the reason.

:func:`check_output_folder` makes the same checks before a long run, so a bad ``-o`` fails at once.
"""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
import uuid
from pathlib import Path

from ..errors import OutputError

__all__ = ["atomic_write", "check_output_folder", "OutputError"]

#: hints added to the operating system's reason, by errno
_HINTS = {
    errno.EACCES: "the folder is not writable by this user",
    errno.EPERM: "the folder is not writable by this user",
    errno.EROFS: "the folder is on a read-only file system",
    errno.ENOTDIR: "a part of the path is a file, not a folder",
    errno.EISDIR: "the path is a folder; give a file name",
    errno.ENOENT: "the folder does not exist and cannot be created",
}


def atomic_write(path, write) -> None:
    """Call ``write(tmp_path)``, make it durable, then rename it to ``path``.

    Parameters
    ----------
    path : str or pathlib.Path
        The file to write [-]; missing parent folders are created (and removed again if the
        write fails).
    write : callable
        ``write(tmp_path)`` writes the whole file to ``tmp_path`` (a str) [-].

    Raises
    ------
    OutputError
        The file could not be written (an :class:`OSError` of the folder, the write, the fsync or
        the rename, or a NetCDF library error): names the path and the reason. Other exceptions
        of ``write`` (and KeyboardInterrupt) are re-raised unchanged. Either way nothing is left
        behind: no temporary file, and an existing ``path`` is kept as it was.

    Notes
    -----
    The temporary file lives in the target folder (so the rename is atomic) and is created with
    mode 0666 filtered by the process umask (the kernel applies it; the umask is never changed,
    so this is safe with threads). After ``write`` the file and, after the rename, the folder are
    fsynced, so a crash leaves either the old file or the complete new one.
    """
    path = Path(path)
    created = _make_folders(path)
    tmp = path.parent / f".{path.name}.{uuid.uuid4().hex[:12]}.part"
    try:
        try:
            fd = os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666)
        except OSError as exc:
            raise _output_error(path, exc) from None
        os.close(fd)
        try:
            write(str(tmp))
            _fsync(tmp)
            os.replace(tmp, path)
        except OSError as exc:
            raise _output_error(path, exc, tmp) from exc
        except RuntimeError as exc:
            if not str(exc).startswith("NetCDF:"):     # netCDF4 reports its I/O failures so
                raise
            raise _output_error(path, exc, tmp) from exc
    except BaseException:
        with contextlib.suppress(OSError):
            os.remove(tmp)
        _remove_folders(created)
        raise
    _fsync_dir(path.parent)


def check_output_folder(path) -> None:
    """Check that a file can be created at ``path`` (before a long run), without leaving one.

    Parameters
    ----------
    path : str or pathlib.Path
        The output file to be written later [-]. Its missing folders are created, a temporary
        file is created in the folder, and both are removed again: nothing is left.

    Raises
    ------
    OutputError
        As :func:`atomic_write` would (the path is a folder, the folder cannot be created or is
        not writable).
    """
    path = Path(path)
    if path.is_dir():
        raise OutputError(path, _HINTS[errno.EISDIR], errno.EISDIR)
    created = _make_folders(path)
    probe = path.parent / f".{path.name}.{uuid.uuid4().hex[:12]}.part"
    try:
        os.close(os.open(probe, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))
    except OSError as exc:
        _remove_folders(created)
        raise _output_error(path, exc) from None
    os.remove(probe)
    _remove_folders(created)


def _make_folders(path: Path) -> list:
    """Create the missing parents of ``path``; returns the ones created, deepest first."""
    missing = []
    folder = path.parent
    while not folder.exists() and folder != folder.parent:
        missing.append(folder)
        folder = folder.parent
    made = []
    for f in reversed(missing):                        # shallowest first
        try:
            f.mkdir()
        except FileExistsError:
            continue
        except OSError as exc:
            _remove_folders(made[::-1])
            raise _output_error(path, exc) from None
        made.append(f)
    return made[::-1]


def _remove_folders(folders: list) -> None:
    for f in folders:                 # deepest first; only if still empty
        with contextlib.suppress(OSError):
            f.rmdir()


def _output_error(path: Path, exc: BaseException, tmp: Path | None = None) -> OutputError:
    """The :class:`OutputError` of ``exc`` raised while writing ``path``."""
    code = getattr(exc, "errno", None)
    reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
    extra = _HINTS.get(code, "")
    if code in (errno.ENOSPC, errno.EDQUOT, errno.EFBIG) or code is None:
        extra = "; ".join(s for s in (_space(path, tmp), _size_limit()) if s)
    return OutputError(path, f"{reason} ({extra})" if extra else reason, code)


def _space(path: Path, tmp: Path | None) -> str:
    parts = []
    if tmp is not None and tmp.exists():
        parts.append(f"{tmp.stat().st_size} bytes written before the failure")
    with contextlib.suppress(OSError):
        parts.append(f"{shutil.disk_usage(path.parent).free} bytes free in {path.parent}")
    return ", ".join(parts)


def _size_limit() -> str:
    try:
        import resource
    except ImportError:  # pragma: no cover  (Windows)
        return ""
    soft = resource.getrlimit(resource.RLIMIT_FSIZE)[0]
    return "" if soft == resource.RLIM_INFINITY else f"file size limit of this process: {soft} bytes"


def _fsync(path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_dir(folder) -> None:
    """fsync a folder so a rename in it is durable (a no-op where folders cannot be opened)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
