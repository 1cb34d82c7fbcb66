"""docs/tutorial.md: every command it shows exists, with its flags, on the files it names.

The tutorial's shell commands stand in ```console blocks, each after a ``$ `` prompt, followed by
the output of a real run. Running them all takes minutes (a whole train passage and the tunnel-soil
transfer functions), so the test checks what can break silently, in under a second:

- each command is ``metrovib SUBCOMMAND``, the subcommand exists and ``--help`` parses;
- every flag is an option of that subcommand, and takes a value exactly when the option does;
- every case or ground file named exists in the repository and validates; every result file read
  was written (``-o``) by an earlier command of the tutorial;
- the ```python blocks compile, and the criteria the tutorial quotes are metrovib's tables.
"""

from __future__ import annotations

import ast
import re
import shlex
from pathlib import Path

import pytest
import typer.main
from typer.testing import CliRunner

from metrovib.cli import app

ROOT = Path(__file__).resolve().parents[1]
TUTORIAL = ROOT / "docs" / "tutorial.md"
CLI = typer.main.get_command(app)


def _blocks(lang: str) -> list[str]:
    return re.findall(rf"^```{lang}\n(.*?)^```", TUTORIAL.read_text(encoding="utf-8"), flags=re.S | re.M)


def _commands() -> list[list[str]]:
    return [shlex.split(line[2:]) for block in _blocks("console") for line in block.splitlines()
            if line.startswith("$ ")]


COMMANDS = _commands()


def _parse(argv):
    """``(subcommand, {flag: value or None}, [positional arguments])`` against the click command."""
    assert argv[0] == "metrovib", argv
    sub = CLI.commands.get(argv[1])
    assert sub is not None, f"{argv[1]!r} is not a metrovib subcommand; allowed: {', '.join(CLI.commands)}"
    options = {o: p for p in sub.params if p.param_type_name == "option" for o in p.opts + p.secondary_opts}
    flags, positional, rest = {}, [], list(argv[2:])
    while rest:
        tok = rest.pop(0)
        if tok.startswith("-"):
            p = options.get(tok)
            assert p is not None, f"metrovib {argv[1]}: no option {tok}; allowed: {', '.join(sorted(options))}"
            flags[tok] = None if p.is_flag else rest.pop(0)
        else:
            positional.append(tok)
    n_args = sum(p.param_type_name == "argument" for p in sub.params)
    assert len(positional) == n_args, f"metrovib {argv[1]} takes {n_args} arguments, got {positional}"
    return argv[1], flags, positional


def test_the_tutorial_shows_the_path_from_a_case_to_the_criteria():
    subs = [argv[1] for argv in COMMANDS]
    for needed in ("check", "run", "spectra", "report", "propagate"):
        assert needed in subs, f"the tutorial runs no `metrovib {needed}`"


@pytest.mark.parametrize("sub", sorted({argv[1] for argv in COMMANDS}))
def test_tutorial_subcommand_help_parses(sub):
    res = CliRunner().invoke(app, [sub, "--help"])
    assert res.exit_code == 0, res.output


def test_tutorial_commands_use_existing_flags_and_files():
    from metrovib import load_case
    from metrovib.propagation import load_ground

    written = set()
    for argv in COMMANDS:
        sub, flags, positional = _parse(argv)
        for arg in positional:
            if arg.endswith(".toml"):
                path = ROOT / arg
                assert path.is_file(), f"{' '.join(argv)}: {arg} is not in the repository"
                (load_ground if sub == "propagate" and arg == positional[-1] else load_case)(path)
            elif arg.endswith(".nc"):
                assert arg in written, f"{' '.join(argv)}: {arg} is read before a command writes it"
        out = flags.get("-o") or flags.get("--output")
        if out:
            written.add(out)
            if "--seeds" in flags:
                written |= {out.replace(".nc", f"_seed{s}.nc") for s in flags["--seeds"].split(",")}


def test_tutorial_python_blocks_compile_and_quote_metrovibs_criteria():
    from metrovib.assess import FTA_CRITERIA_VDB, GB10070_LIMITS_DB

    blocks = _blocks("python")
    assert blocks
    for code in blocks:
        ast.parse(code)
    day, night = GB10070_LIMITS_DB["residential_cultural_educational"]
    line = (f"criteria: FTA category 2 {FTA_CRITERIA_VDB[2]['frequent']:g} VdB; GB 10070 residential VLz "
            f"{day:g} dB day, {night:g} dB night")
    assert line in TUTORIAL.read_text(encoding="utf-8")
