"""Criteria at the receivers: built-in tables and the case's own [[criteria]] (metrovib.assess.criteria)."""

from __future__ import annotations

import numpy as np
import pytest

import metrovib
from metrovib.assess.criteria import CriterionParams, builtin_criteria, evaluate
from metrovib.assess.noise import FTA_NOISE_CRITERIA_DBA
from metrovib.assess.weighting import FTA_CRITERIA_VDB, GB10070_LIMITS_DB
from metrovib.errors import CaseError

LEVELS = {"floor_fta_vdb": np.array([70.0, 74.0]), "floor_gbn_dba": np.array([36.0, np.nan]),
          "floor_vdb": np.array([[50.0, 55.0], [62.0, 61.0], [58.0, 70.0]])}
BANDS = np.array([25.0, 31.62, 39.81])         # exact centres: matched to the nominal 25, 31.5, 40 Hz
NAMES, BUILDINGS = ["a", "b"], ["2-4_story_masonry", ""]


def test_an_overall_limit_gives_the_margin_and_the_verdict_per_receiver():
    c = CriterionParams(name="spec", quantity="floor_fta_vdb", limit=72.0, source="spec 4.2")
    v = evaluate([c], LEVELS, NAMES, BUILDINGS)
    assert [(x.receiver, x.margin, x.meets) for x in v] == [("a", 2.0, True), ("b", -2.0, False)]
    assert v[0].source == "spec 4.2" and v[0].band is None


def test_a_band_table_finds_the_governing_band():
    c = CriterionParams(name="bands", quantity="floor_vdb", limit={"31.5": 60.0, "40.0": 60.0}, source="s")
    v = evaluate([c], LEVELS, NAMES, BUILDINGS, BANDS)
    assert (v[0].band, v[0].level, v[0].margin) == (31.5, 62.0, -2.0)       # 31.5 Hz: 62 against 60
    assert (v[1].band, v[1].level, v[1].margin) == (40.0, 70.0, -10.0)
    flat = evaluate([c.model_copy(update={"limit": 65.0})], LEVELS, NAMES, BUILDINGS, BANDS)
    assert flat[1].band == 40.0 and flat[0].meets


def test_receivers_buildings_and_missing_levels_select_the_verdicts():
    c = CriterionParams(name="n", quantity="floor_gbn_dba", limit=35.0, source="s")
    assert [x.receiver for x in evaluate([c], LEVELS, NAMES, BUILDINGS)] == ["a"]      # b: no building, NaN
    only_b = CriterionParams(name="o", quantity="floor_fta_vdb", limit=72.0, receivers=["b"], source="s")
    assert [x.receiver for x in evaluate([only_b], LEVELS, NAMES, BUILDINGS)] == ["b"]
    masonry = CriterionParams(name="m", quantity="floor_fta_vdb", limit=72.0, buildings=["2-4_story_masonry"],
                              source="s")
    assert [x.receiver for x in evaluate([masonry], LEVELS, NAMES, BUILDINGS)] == ["a"]
    vlz = CriterionParams(name="v", quantity="floor_vlz_db", limit=67.0, source="s")
    assert evaluate([vlz], LEVELS, NAMES, BUILDINGS) == []                              # no such level


def test_the_built_in_tables_are_criteria_like_the_users():
    built = {c.name: c for c in builtin_criteria()}
    assert built["FTA vibration category 2, frequent"].limit == FTA_CRITERIA_VDB[2]["frequent"] == 72.0
    assert built["FTA vibration category 2, occasional"].limit == 75.0                  # FTA 2018 Table 6-3
    assert built["FTA noise category 2, frequent"].limit == FTA_NOISE_CRITERIA_DBA[2]["frequent"] == 35.0
    assert "FTA noise category 1, frequent" not in built                                # n/a for noise
    day, night = GB10070_LIMITS_DB["residential_cultural_educational"]
    assert built["GB 10070 residential cultural educational, night"].limit == night == 67.0
    assert built["GB 10070 residential cultural educational, day"].period == "day" and day == 70.0
    assert all(c.source for c in built.values())
    v = evaluate(builtin_criteria(), LEVELS, NAMES, BUILDINGS)
    assert {x.quantity for x in v} == {"floor_fta_vdb", "floor_gbn_dba"}


@pytest.mark.parametrize("bad, match", [
    (dict(quantity="floor_fta_vdb", limit={"40": 60.0}), "needs a per-band quantity"),
    (dict(quantity="floor_vdb", limit={"forty": 60.0}), "not a nominal band centre"),
    (dict(quantity="floor_fta_vdb", limit=70.0, source="  "), "say where the limit comes from"),
    (dict(quantity="floor_speed", limit=70.0), "floor_fta_vdb"),
])
def test_a_bad_criterion_says_what_is_wrong(bad, match):
    with pytest.raises(ValueError, match=match):
        CriterionParams(**{"name": "x", "source": "s", **bad})


def test_a_case_carries_its_criteria_and_checks_their_receivers():
    data = metrovib.load_case("examples/delhi_receivers.toml").to_dict()
    data["criteria"] = [dict(name="spec", quantity="floor_fta_vdb", limit=70.0, receivers=["y10"], source="s")]
    case = metrovib.case_from_dict(data)
    assert case.ground.criteria[0].name == "spec"
    again = metrovib.case_from_dict(case.to_dict())
    assert again.ground.criteria == case.ground.criteria
    data["criteria"][0]["receivers"] = ["y99"]
    data["criteria"].append(dict(name="spec", quantity="floor_vdb", limit=60.0, source="s", buildings=["hut"]))
    with pytest.raises(CaseError) as err:
        metrovib.case_from_dict(data)
    text = str(err.value)
    assert "criteria[0].receivers: no receiver is named 'y99'" in text
    assert "is used by more than one criterion" in text and "criteria[1].buildings: unknown building type 'hut'" in text


def test_the_command_line_table_shows_each_verdict_with_its_source():
    from rich.console import Console

    from metrovib.cli.verdicts import verdict_table

    crit = [CriterionParams(name="spec night", quantity="floor_fta_vdb", limit=72.0, period="night", source="spec 4.2"),
            CriterionParams(name="bands", quantity="floor_vdb", limit={"40": 60.0}, source="spec 4.3")]
    con = Console(record=True, width=200)
    con.print(verdict_table(crit, LEVELS, NAMES, BUILDINGS, BANDS))
    text = con.export_text()
    assert "spec night [night]" in text and "+2.0 dB" in text and "EXCEEDS" in text and "spec 4.2" in text
    assert "floor_vdb (40 Hz band)" in text and "-10.0 dB" in text
    assert verdict_table((), LEVELS, NAMES, BUILDINGS, BANDS) is None
