"""Sphinx directive ``metrovib-cli``: the ``--help`` of every ``metrovib`` command, rendered at build time.

The text is what ``metrovib --help`` and ``metrovib COMMAND --help`` print (typer's rich layout,
without colour, 100 columns), so the page cannot drift from the commands.
"""

from __future__ import annotations

import click
import typer.main
from docutils.parsers.rst import Directive
from docutils.statemachine import StringList
from typer.testing import CliRunner

WIDTH = 100


def command_help(args: list[str]) -> str:
    """The help text of ``metrovib *args --help``, trailing blanks and blank edges removed."""
    from metrovib.cli import app

    res = CliRunner().invoke(app, [*args, "--help"], prog_name="metrovib",
                             env={"COLUMNS": str(WIDTH), "NO_COLOR": "1", "TERM": "dumb"})
    if res.exit_code != 0:
        raise RuntimeError(f"metrovib {' '.join(args)} --help exited with {res.exit_code}: {res.output}")
    lines = [line.rstrip() for line in res.output.splitlines()]
    while lines and not lines[0]:
        lines.pop(0)
    while lines and not lines[-1]:
        lines.pop()
    return "\n".join(lines)


def commands(group: click.Group, prefix: tuple[str, ...] = ()) -> list[tuple[tuple[str, ...], click.Command]]:
    """Every command below ``group`` (depth first, in registration order), with its name path."""
    out = []
    for name, cmd in group.commands.items():
        if cmd.hidden:
            continue
        out.append((prefix + (name,), cmd))
        if isinstance(cmd, click.Group):
            out.extend(commands(cmd, prefix + (name,)))
    return out


def rst_lines() -> list[str]:
    """reST for the whole command line: the top-level help, then one section per command."""
    from metrovib.cli import app

    def block(text):
        return ["", ".. code-block:: text", ""] + [f"   {line}" if line else "" for line in text.splitlines()] + [""]

    lines = [".. _cli-metrovib:", ""] + block(command_help([]))
    for path, cmd in commands(typer.main.get_command(app)):
        title = "metrovib " + " ".join(path)
        anchor = "cli-" + "-".join(path)
        summary = (cmd.help or "").strip().splitlines()[0] if cmd.help else ""
        lines += [f".. _{anchor}:", "", f"``{title}``", "-" * (len(title) + 4), ""]
        if summary:
            lines += [summary.replace("\\[", "["), ""]
        lines += block(command_help(list(path)))
    return lines


class MetrovibCli(Directive):
    """Insert the command-line reference (sections may follow, so the text is fed back to the parser)."""

    has_content = False

    def run(self):
        source = self.state_machine.input_lines.source(self.lineno - self.state_machine.input_offset - 1)
        self.state_machine.insert_input(StringList(rst_lines(), source=source), source)
        return []


def setup(app):
    app.add_directive("metrovib-cli", MetrovibCli)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
