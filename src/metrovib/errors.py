"""Exceptions raised by metrovib for users (bad input, failed runs)."""

from __future__ import annotations

import errno
import re

__all__ = ["CaseError", "SimulationError", "OutputError", "ResultFormatError", "key_text"]

_PLAIN = re.compile(r"[A-Za-z0-9_\-]+(\[\d+\])*(\.[A-Za-z0-9_\-]+(\[\d+\])*)*")


def key_text(name) -> str:
    """A (dotted) key as messages show it: plain names as they are, any other text quoted
    (``repr``), so that a message always starts with a readable key before its ``:``.

    Parameters
    ----------
    name : str
        The key as given in the input file (no unit).
    """
    name = str(name)
    return name if _PLAIN.fullmatch(name) else repr(name).replace(":", "\\x3a")


class CaseError(ValueError):
    """A case (or sweep) file is invalid.

    Parameters
    ----------
    messages : str or list of str
        One line per problem, each starting with the dotted key it concerns.
    key : str, optional
        The dotted key of the first problem (for programmatic use).
    """

    def __init__(self, messages, key: str | None = None):
        if isinstance(messages, str):
            messages = [messages]
        self.messages = list(messages)
        self.key = key
        super().__init__("\n".join(self.messages))


class SimulationError(RuntimeError):
    """A run could not be completed (non-finite state, contact solver failure, ...)."""


class OutputError(OSError):
    """An output file could not be written (nothing partial is left behind).

    Parameters
    ----------
    path : str or pathlib.Path
        The file that was to be written.
    reason : str
        Why not (the operating system's reason and a hint).
    code : int, optional
        The ``errno`` of the failure, if any.

    Attributes
    ----------
    bad_path : bool
        True when the path itself is unusable (no permission, read-only file system, a part of it
        is a file, the folder cannot be created): the command line exits with status 2 for these,
        1 for other I/O failures (disk full, file size limit, device errors).
    """

    BAD_PATH_ERRNOS = frozenset({errno.EACCES, errno.EPERM, errno.EROFS, errno.ENOTDIR, errno.EISDIR,
                                 errno.ENOENT, errno.ENAMETOOLONG, errno.ELOOP})

    def __init__(self, path, reason: str, code: int | None = None):
        super().__init__(code, f"cannot write {path}: {reason}")
        self.path = str(path)
        self.reason = reason

    def __str__(self) -> str:
        return self.strerror

    def __reduce__(self):                     # picklable (Dask, process pools) with its fields
        return type(self), (self.path, self.reason, self.errno)

    @property
    def bad_path(self) -> bool:
        return self.errno in self.BAD_PATH_ERRNOS

    @property
    def exit_code(self) -> int:
        """The command line's exit status for this failure: 2 bad path, 1 I/O failure."""
        return 2 if self.bad_path else 1


class ResultFormatError(CaseError):
    """A result file has a format this metrovib cannot read (written by a newer metrovib)."""
