"""The command line's help: on/off flags show no value; ``metrovib presets`` lists track presets."""

from __future__ import annotations

import pytest
from typer.testing import CliRunner

from metrovib.case.presets import TRACK_PRESETS
from metrovib.cli import app

COMMANDS = ["run", "propagate", "compare-ground", "check", "plot", "report", "spectra", "presets", "sweep",
            "sweep-plot"]


@pytest.mark.parametrize("command", [None, *COMMANDS])
def test_flags_show_no_value_in_the_help(command):
    args = [command, "--help"] if command else ["--help"]
    out = CliRunner().invoke(app, args, env={"COLUMNS": "200"})
    assert out.exit_code == 0, out.output
    assert "--help" in out.output and "<bool>" not in out.output
    if command == "run":                                   # value options keep their metavar
        assert "<path>" in out.output and "--no-csv" in out.output


def test_presets_lists_the_track_presets_and_shows_one_in_full():
    out = CliRunner().invoke(app, ["presets"], env={"COLUMNS": "200"})
    assert out.exit_code == 0, out.output
    assert "track presets" in out.output and all(name in out.output for name in TRACK_PRESETS)
    one = CliRunner().invoke(app, ["presets", "fst_steel_spring"], env={"COLUMNS": "200"})
    assert one.exit_code == 0, one.output
    assert "floating_slab" in one.output and "element_length" in one.output and "GERB" in one.output
    bad = CliRunner().invoke(app, ["presets", "nope"], env={"COLUMNS": "200"})
    assert bad.exit_code == 2 and "fst_steel_spring" in bad.output
