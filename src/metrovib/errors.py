"""Exceptions raised by metrovib for users (bad input, failed runs)."""

from __future__ import annotations

import re

__all__ = ["CaseError", "SimulationError", "key_text"]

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
