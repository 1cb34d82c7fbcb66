"""Release metadata agrees with itself: version, CLI, citation file, changelog, license."""

from __future__ import annotations

import re
import tomllib
from importlib.metadata import version
from pathlib import Path

from typer.testing import CliRunner

import metrovib
from metrovib.cli import app

ROOT = Path(__file__).resolve().parents[1]
PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]


def _cff_scalars(text: str) -> dict[str, str]:
    """Top-level ``key: value`` pairs of a CFF (YAML) file, quotes stripped; nested blocks skipped."""
    out = {}
    for line in text.splitlines():
        m = re.match(r"^([a-z][a-z-]*):\s*(.*?)\s*$", line)
        if m:
            out[m.group(1)] = m.group(2).strip("\"'")
    return out


def test_version_option_prints_the_installed_distribution_version():
    res = CliRunner().invoke(app, ["--version"])
    assert res.exit_code == 0
    assert res.output == f"metrovib {PROJECT['version']}\n"
    assert metrovib.__version__ == version("metrovib") == PROJECT["version"]


def test_version_option_leaves_the_commands_alone():
    res = CliRunner().invoke(app, ["--version", "presets"])
    assert (res.exit_code, res.output) == (0, f"metrovib {PROJECT['version']}\n")
    assert CliRunner().invoke(app, ["check", "--help"]).exit_code == 0


def test_citation_file_is_cff_1_2_0_for_this_version():
    text = (ROOT / "CITATION.cff").read_text(encoding="utf-8")
    top = _cff_scalars(text)
    assert top["cff-version"] == "1.2.0"
    assert top["version"] == PROJECT["version"]
    assert top["license"] == PROJECT["license"] == "MIT"
    assert re.fullmatch(r"\d{4}-\d{2}-\d{2}", top["date-released"])
    assert top["title"].startswith("metrovib")
    assert {"message", "authors", "abstract", "keywords", "references"} <= set(top)
    assert re.search(r"^  - name: \"metrovib developers\"$", text, re.M)
    assert "Mathematical Modeling of Metro Train-Induced Vibrations Using Finite Element Method" in text
    assert "\t" not in text  # YAML forbids tabs for indentation


def test_changelog_has_a_dated_entry_for_this_version():
    text = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    cff = _cff_scalars((ROOT / "CITATION.cff").read_text(encoding="utf-8"))
    entries = re.findall(r"^## \[(\d+\.\d+\.\d+)\] - (\d{4}-\d{2}-\d{2})$", text, re.M)
    assert entries, "no '## [X.Y.Z] - YYYY-MM-DD' entry"
    assert entries[0] == (PROJECT["version"], cff["date-released"])  # newest first


def test_license_file_is_the_declared_license():
    assert PROJECT["license-files"] == ["LICENSE"]
    assert (ROOT / "LICENSE").read_text(encoding="utf-8").startswith("MIT License\n")
