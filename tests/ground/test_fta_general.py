"""FTA 2018 general vibration assessment (metrovib.ground.fta_general): the base curves and speed term
against the manual's numbers (Tables 6-10, 6-11), the adjustment tables, the track-model mapping, the
sum of terms, vectorisation and the error messages."""

from __future__ import annotations

import numpy as np
import pytest

import metrovib.ground.fta as fta
from metrovib.case.registry import TRACKS
from metrovib.errors import CaseError
from metrovib.ground import fta_general as G
from metrovib.ground.buildings import BUILDINGS

FT = 0.3048
MPH = 0.44704


def test_units_and_tables_are_the_manuals():
    assert G.FOOT == FT and G.MPH == MPH
    assert G.BASE_CURVES["rapid_transit"] == (85.88, -1.06, -2.32, -0.87, 50 * MPH)
    assert G.BASE_CURVES["locomotive"] == (92.28, 14.81, -14.17, 1.65, 50 * MPH)
    assert G.BASE_CURVES["rubber_tyred"] == (66.08, 34.28, -30.25, 5.40, 30 * MPH)
    assert dict(G.STRUCTURE_ADJUSTMENT) == {"bored_tunnel_soil": 0, "station": -5, "cut_and_cover": -3, "rock": -15}
    assert G.EFFICIENT_PROPAGATION == 10
    assert dict(G.TRACK_TREATMENT_ADJUSTMENT) == {"floating_slab": -15, "ballast_mat": -10,
                                                  "high_resilience_fasteners": -5, "resilient_ties": -10}
    assert G.BASE_CURVE_RANGE == pytest.approx((3.048, 91.44))
    with pytest.raises(TypeError):
        G.BASE_CURVES["rapid_transit"] = (0, 0, 0, 0, 1)        # the tables are read-only


def test_rapid_transit_base_curve_at_the_manuals_distances():
    feet = np.array([10, 25, 50, 100, 200])
    levels = G.base_curve(feet * FT)
    np.testing.assert_array_equal(np.round(levels, 1), [81.6, 77.5, 73.1, 67.5, 60.6])
    assert isinstance(G.base_curve(50 * FT), float)
    assert levels.shape == (5,)
    grid = G.base_curve(np.full((2, 3), 100 * FT))
    assert grid.shape == (2, 3) and np.allclose(grid, levels[3])


def test_each_curve_is_its_cubic_in_log10_feet():
    for name, (a0, a1, a2, a3, _) in G.BASE_CURVES.items():
        for d_ft in (10.0, 37.0, 300.0):
            x = np.log10(d_ft)
            assert G.base_curve(d_ft * FT, name) == pytest.approx(a0 + a1 * x + a2 * x ** 2 + a3 * x ** 3, abs=1e-9)
    # the curves fall with distance over their range
    d = np.geomspace(*G.BASE_CURVE_RANGE, 50)
    for name in G.BASE_CURVES:
        assert np.all(np.diff(G.base_curve(d, name)) < 0), name


def test_distance_outside_the_fitted_range_is_refused_unless_extrapolating():
    with pytest.raises(CaseError, match=r"distance: 2 m is outside the 3\.05-91\.4 m \(10-300 ft\)"):
        G.base_curve(2.0)
    with pytest.raises(CaseError, match=r"distance: 120 m is outside .*extrapolate=True"):
        G.base_curve([10.0, 120.0])
    x = np.log10(120 / FT)
    assert G.base_curve(120.0, extrapolate=True) == pytest.approx(85.88 - 1.06 * x - 2.32 * x ** 2 - 0.87 * x ** 3)
    for bad in (0.0, -5.0, np.nan, np.inf):
        with pytest.raises(CaseError, match="distance: must be finite and > 0 m"):
            G.base_curve(bad, extrapolate=True)


def test_speed_adjustment_is_table_6_11():
    mph = np.array([60, 50, 40, 30, 20])
    np.testing.assert_array_equal(np.round(G.speed_adjustment(mph * MPH), 1), [1.6, 0.0, -1.9, -4.4, -8.0])
    assert G.speed_adjustment(30 * MPH, "rubber_tyred") == pytest.approx(0.0, abs=1e-12)
    assert G.speed_adjustment(60 * MPH, "rubber_tyred") == pytest.approx(20 * np.log10(2))
    assert isinstance(G.speed_adjustment(20.0), float)
    for bad in (0.0, -1.0, np.nan):
        with pytest.raises(CaseError, match="speed: must be finite and > 0 m/s"):
            G.speed_adjustment(bad)


def test_unknown_curve_lists_the_curves():
    with pytest.raises(CaseError, match="curve: unknown value 'tram'; allowed: rapid_transit, locomotive, "
                                        "rubber_tyred"):
        G.base_curve(10.0, "tram")
    with pytest.raises(CaseError, match="curve: unknown value 'tram'"):
        G.speed_adjustment(10.0, "tram")


def test_base_curve_and_speed_are_reexported_from_fta():
    assert fta.base_curve is G.base_curve and fta.speed_adjustment is G.speed_adjustment
    assert {"base_curve", "speed_adjustment"} <= set(fta.__all__)


def test_track_models_map_to_treatments():
    assert G.track_treatment_for("floating_slab") == ("floating_slab", -15.0)
    for model in ("slab3", "beam", "ballasted", "someone_elses_track"):
        assert G.track_treatment_for(model) == (None, 0.0)
    builtin = {n for n in TRACKS.names() if TRACKS.get(n).builtin}
    assert builtin == set(G.TRACK_MODEL_TREATMENTS), "a new built-in track model needs its FTA treatment decided"


def test_general_assessment_adds_its_terms():
    d, v = 50 * FT, 40 * MPH
    r = G.general_assessment(d, v, structure="station", track_treatment="floating_slab", efficient_propagation=True,
                             building="large_masonry_on_piles", floors_above_grade=2)
    assert r.base_vdb == pytest.approx(G.base_curve(d)) and round(r.base_vdb, 1) == 73.1
    assert r.speed_db == pytest.approx(G.speed_adjustment(v))
    assert (r.structure_db, r.track_db, r.propagation_db) == (-5.0, -15.0, 10.0)
    assert r.free_field_vdb == pytest.approx(r.base_vdb + r.speed_db - 5 - 15 + 10)
    assert r.building_db == -10 - 4 + 6                          # coupling, 2 floors, resonance
    assert r.floor_vdb == pytest.approx(r.free_field_vdb - 8)
    assert r.track_treatment == "floating_slab" and "Table 6-10" in r.source
    with pytest.raises(AttributeError):
        r.floor_vdb = 0.0                                         # frozen


def test_general_building_term_is_the_buildings_modules():
    for name, coupling in BUILDINGS.items():
        for floors, fl in ((0, 0), (1, -2), (5, -10), (8, -13)):
            r = G.general_assessment(20.0, 20.0, building=name, floors_above_grade=floors)
            assert r.building_db == coupling + fl + 6.0, (name, floors)


def test_defaults_are_a_bored_tunnel_in_soil_without_building():
    r = G.general_assessment(15.0, 22.35)
    assert (r.structure_db, r.track_db, r.propagation_db, r.building_db) == (0.0, 0.0, 0.0, 0.0)
    assert r.floor_vdb is None and r.track_treatment is None
    assert r.free_field_vdb == pytest.approx(G.base_curve(15.0) + G.speed_adjustment(22.35))


def test_only_the_largest_track_treatment_applies():
    r = G.general_assessment(20.0, 20.0, track_treatment=["high_resilience_fasteners", "ballast_mat"])
    assert (r.track_treatment, r.track_db) == ("ballast_mat", -10.0)
    r = G.general_assessment(20.0, 20.0, track_treatment=("resilient_ties", "floating_slab", "ballast_mat"))
    assert (r.track_treatment, r.track_db) == ("floating_slab", -15.0)


def test_general_assessment_vectorises_over_distance_and_speed():
    d = np.array([[5.0], [10.0], [40.0]])
    v = np.array([10.0, 20.0])
    r = G.general_assessment(d, v, structure="cut_and_cover", building="wood_frame_house")
    assert r.free_field_vdb.shape == (3, 2) and r.floor_vdb.shape == (3, 2)
    np.testing.assert_allclose(r.free_field_vdb, G.base_curve(d) + G.speed_adjustment(v) - 3)
    np.testing.assert_allclose(r.floor_vdb, r.free_field_vdb - 5 + 6)


def test_general_assessment_rejects_bad_names_with_the_allowed_ones():
    with pytest.raises(CaseError, match="structure: unknown value 'elevated'; allowed: bored_tunnel_soil, station"):
        G.general_assessment(20.0, 20.0, structure="elevated")
    with pytest.raises(CaseError, match="track_treatment: unknown value 'mat'; allowed: floating_slab, ballast_mat"):
        G.general_assessment(20.0, 20.0, track_treatment=["ballast_mat", "mat"])
    with pytest.raises(CaseError, match="track_treatment: give None, a name or a list of names"):
        G.general_assessment(20.0, 20.0, track_treatment=[])
    with pytest.raises(CaseError, match="building: unknown type 'hut'; allowed: wood_frame_house"):
        G.general_assessment(20.0, 20.0, building="hut")
    with pytest.raises(CaseError, match="floors_above_grade: 3 needs a building type"):
        G.general_assessment(20.0, 20.0, floors_above_grade=3)
    with pytest.raises(CaseError, match="floors_above_grade: must be an integer 0..10"):
        G.general_assessment(20.0, 20.0, building="wood_frame_house", floors_above_grade=11)
    with pytest.raises(CaseError, match="efficient_propagation: must be true or false"):
        G.general_assessment(20.0, 20.0, efficient_propagation="yes")
    with pytest.raises(CaseError, match="distance: 1 m is outside"):
        G.general_assessment(1.0, 20.0)
    assert G.general_assessment(1.0, 20.0, extrapolate=True).base_vdb == pytest.approx(
        G.base_curve(1.0, extrapolate=True))


def test_slant_distance():
    assert G.slant_distance(3.0, 4.0) == 5.0 and isinstance(G.slant_distance(3.0, 4.0), float)
    np.testing.assert_allclose(G.slant_distance([0.0, 6.0, -6.0], 8.0), [8.0, 10.0, 10.0])
    # a receiver 20 m above the axis and 15 m aside reads the curve at 25 m
    assert G.base_curve(G.slant_distance(15.0, 20.0)) == pytest.approx(G.base_curve(25.0))
    with pytest.raises(CaseError, match="dy, dz: offsets must be finite"):
        G.slant_distance(np.nan, 1.0)
