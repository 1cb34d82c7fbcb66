"""The format version of result files: written by every result file, checked by the reader.

A result file (``metrovib run``, :meth:`metrovib.Result.save`, ``metrovib propagate``) carries the
global attribute ``metrovib_format_version`` (an integer, ``docs/case-format.md``). It is raised
only when a change would make older readers misread a file (a variable renamed, a sign or unit
changed), not for added variables or attributes. A file without the attribute was written before
it existed and is version 1. :func:`check_result_format` refuses a newer file with a message
saying what the file has, what this metrovib reads and what to do.
"""

from __future__ import annotations

from .errors import ResultFormatError

__all__ = ["RESULT_FORMAT_VERSION", "FORMAT_ATTRIBUTE", "result_format_version", "check_result_format"]

#: the result file format this metrovib writes, and the newest it reads
RESULT_FORMAT_VERSION = 1
#: the global attribute that carries it
FORMAT_ATTRIBUTE = "metrovib_format_version"


def result_format_version(attrs) -> int:
    """The format version of a result file from its global attributes.

    Parameters
    ----------
    attrs : mapping
        The file's global attributes [-]; without ``metrovib_format_version`` the file is version 1.

    Returns
    -------
    int
        The format version [-].

    Raises
    ------
    ResultFormatError
        The attribute is not an integer >= 1.
    """
    raw = attrs.get(FORMAT_ATTRIBUTE, 1)
    try:
        version = int(raw)
    except (TypeError, ValueError):
        version = 0
    if version < 1 or version != raw:
        raise ResultFormatError(f"{FORMAT_ATTRIBUTE}: {raw!r} is not a format version "
                                f"(allowed: an integer >= 1)", key=FORMAT_ATTRIBUTE)
    return version


def check_result_format(attrs, path="") -> int:
    """Refuse a result file written in a newer format than this metrovib reads.

    Parameters
    ----------
    attrs : mapping
        The file's global attributes [-].
    path : str or pathlib.Path
        The file, for the message [-].

    Returns
    -------
    int
        The file's format version [-] (<= :data:`RESULT_FORMAT_VERSION`).

    Raises
    ------
    ResultFormatError
        The file's version is newer (or not a version at all).
    """
    version = result_format_version(attrs)
    if version > RESULT_FORMAT_VERSION:
        from . import __version__

        writer = attrs.get("metrovib_version", "a newer metrovib")
        raise ResultFormatError(
            f"{path}: {FORMAT_ATTRIBUTE} = {version}: the file was written by metrovib {writer} in result "
            f"format {version}; this metrovib ({__version__}) reads formats up to {RESULT_FORMAT_VERSION}. "
            f"Upgrade metrovib (pip install --upgrade metrovib) to read it.", key=FORMAT_ATTRIBUTE)
    return version
