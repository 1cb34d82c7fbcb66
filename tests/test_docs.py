"""The documentation lists every case key the code accepts."""

from pathlib import Path

from metrovib.report.key_table import keys_table

DOC = Path(__file__).resolve().parents[1] / "docs" / "case-format.md"


def test_case_format_doc_carries_the_generated_key_table():
    text = DOC.read_text(encoding="utf-8")
    missing = [line for line in keys_table().splitlines() if line not in text]
    assert not missing, "docs/case-format.md is out of date; regenerate with python -m metrovib.report.key_table:\n" \
        + "\n".join(missing[:10])


def test_extending_guide_carries_the_plugin_that_the_tests_run():
    """docs/extending.md shows tests/plugin_pkg/mv_userplug.py verbatim (run by test_plugins.py)."""
    guide = (DOC.parent / "extending.md").read_text(encoding="utf-8")
    plugin = (Path(__file__).parent / "plugin_pkg" / "mv_userplug.py").read_text(encoding="utf-8")
    assert plugin in guide
    assert len(plugin.splitlines()) < 100


def test_assessment_page_lists_the_criteria_the_code_applies():
    """docs/assessment.md shows the FTA criteria, GB 10070 limits and FTA building losses of the code."""
    import re

    from metrovib.assess import FTA_CRITERIA_VDB, GB10070_LIMITS_DB
    from metrovib.ground import BUILDINGS

    page = (DOC.parent / "assessment.md").read_text(encoding="utf-8").replace("\u2212", "-")
    for category, level in FTA_CRITERIA_VDB.items():
        row = re.search(rf"^\| {category}: [^|]+\| (\S+) \| (\S+) \| (\S+) \|$", page, re.M)
        assert row, f"FTA category {category} missing"
        assert (float(row[1]), float(row[2]), float(row[3])) == (level["frequent"], level["occasional"],
                                                                  level["infrequent"])
    for zone, (day, night) in GB10070_LIMITS_DB.items():
        assert re.search(rf"\| `{zone}` \| {day:g} \| {night:g} \|$", page, re.M), zone
    for building, loss in BUILDINGS.items():
        assert f"| `{building}` | {loss:g} |" in page, building
    assert len(re.findall(r"^\| `[a-z0-9_-]+` \| -?\d+ \|$", page, re.M)) == len(BUILDINGS)
