"""What every command of the command line shares: the consoles, the way it fails, safe output.

Exit status of every command: 0 success, 1 the run failed or an output file could not be written
(disk full, file size limit, device error), 2 bad input (including an output path that cannot be
used: a read-only or unwritable folder, a part of the path that is a file), 130 interrupted
(Ctrl-C / SIGINT). On 1 (output), 2 (output) and 130 no partial or temporary file is left.
"""

from __future__ import annotations

from pathlib import Path

import typer
from rich.console import Console
from typer.core import TyperCommand, TyperGroup

from ..errors import OutputError

__all__ = ["console", "err", "fail", "interrupted", "check_output", "write_outputs", "Command", "Group"]

console = Console()
err = Console(stderr=True)


def fail(exc, code: int, what: str = "run failed"):
    """Print ``exc`` (an exception or a message) for people and exit with ``code``.

    Code 2 is invalid input (the message names the key and the allowed values); any other code is
    reported as ``what`` (e.g. "run failed", "sweep failed").
    """
    title = "invalid input" if code == 2 else what
    err.print(f"[bold red]metrovib: {title}[/]")
    for line in str(exc).splitlines():
        err.print(f"  {line}", markup=False, highlight=False)
    raise typer.Exit(code)


def load_or_fail(path: Path):
    """The validated case of ``path``, or exit 2 with every problem of the case listed."""
    from ..case.config import load_case
    from ..errors import CaseError

    try:
        return load_case(path)
    except CaseError as exc:
        fail(exc, 2)


def interrupted(note: str = "no output file was written"):
    """Report a Ctrl-C (SIGINT) and exit with status 130."""
    err.print(f"[bold yellow]metrovib: interrupted[/]: {note}", highlight=False)
    raise typer.Exit(130)


def check_output(*paths) -> None:
    """Exit at once (status 2 or 1) if a file cannot be created at one of ``paths``."""
    from ..results.safe_output import check_output_folder

    for p in paths:
        try:
            check_output_folder(p)
        except OutputError as exc:
            fail(exc, exc.exit_code, "cannot write the output")


def write_outputs(writes) -> list:
    """Call ``writes`` (each writes one file atomically and returns its path): all or none.

    If one fails (:class:`~metrovib.errors.OutputError`) or Ctrl-C arrives, the files already
    written by this call are removed and the command exits with the status of the failure (2 bad
    path, 1 I/O failure) or 130.
    """
    done = []
    try:
        for w in writes:
            done.append(Path(w()))
    except (OutputError, KeyboardInterrupt) as exc:
        for p in done:
            p.unlink(missing_ok=True)
        if isinstance(exc, KeyboardInterrupt):
            interrupted("no output file was written" + (" (removed the ones already written)" if done else ""))
        fail(exc, exc.exit_code, "cannot write the output")
    return done


def _no_flag_metavar(params):
    """On/off flags take no value: show none in the help (typer shows ``<bool>``)."""
    for p in params:
        if getattr(p, "is_flag", False) and p.metavar is None:
            p.metavar = ""
    return params


class Command(TyperCommand):
    """A command whose help shows no value for on/off flags."""

    def get_params(self, ctx):
        return _no_flag_metavar(super().get_params(ctx))


class Group(TyperGroup):
    """The command group (``metrovib``) whose help shows no value for on/off flags."""

    def get_params(self, ctx):
        return _no_flag_metavar(super().get_params(ctx))
