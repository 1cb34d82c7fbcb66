"""Building adjustments: the general (flat) and detailed (per-band) methods, their band rule, errors,
and the floor levels of receivers (metrovib.ground.buildings, metrovib.propagation.receiver_metrics)."""

from __future__ import annotations

import numpy as np
import pytest

from metrovib.errors import CaseError
from metrovib.ground import BUILDINGS, building_adjustment
from metrovib.ground.buildings import (DETAILED_BANDS, DETAILED_COUPLING_LOSS, DETAILED_FLOOR_AMPLIFICATION,
                                       SOURCES, band_values)
from metrovib.ground.ground_params import SoilParams, TunnelParams
from metrovib.propagation.receiver_metrics import receiver_levels, receiver_vlz
from metrovib.propagation.ground_keys import GroundSpec, PropagationParams, ReceiverParams

EXACT = 10.0 ** (np.arange(7, 26) / 10)          # exact base-10 centres of the 5-315 Hz bands
ANC = [10, 10, 10, 10, 10, 10, 10, 11, 11, 11, 10, 9, 9, 0, 0, 0, 0, 0, 0]


def test_detailed_tables_are_the_tabulated_values_and_are_applied_exactly_per_band():
    assert DETAILED_BANDS == (5, 6.3, 8, 10, 12.5, 16, 20, 25, 31.5, 40, 50, 63, 80, 100, 125, 160, 200, 250, 315)
    assert DETAILED_COUPLING_LOSS["2-4_story_masonry"] == (5, 6, 6, 7, 9, 11, 11, 12, 13, 13, 13, 13, 13, 12, 12,
                                                             11, 10, 9, 8)
    assert list(DETAILED_FLOOR_AMPLIFICATION) == ANC
    assert set(DETAILED_COUPLING_LOSS) == set(BUILDINGS)
    for name, loss in DETAILED_COUPLING_LOSS.items():
        assert len(loss) == 19
        for bands in (EXACT, np.array(DETAILED_BANDS)):           # exact and nominal centres alike
            for floors, fl in ((0, 0.0), (3, -6.0), (7, -12.0), (10, -15.0)):
                a = building_adjustment(name, bands, method="detailed", floors_above_grade=floors)
                np.testing.assert_array_equal(a.coupling, -np.array(loss, dtype=float))
                np.testing.assert_array_equal(a.amplification, np.array(ANC, dtype=float))
                np.testing.assert_array_equal(a.floor_attenuation, fl)
                np.testing.assert_array_equal(a.total, -np.array(loss) + fl + np.array(ANC))
                assert a.method == "detailed" and a.source == SOURCES["detailed"]
    a = building_adjustment("large_masonry_on_piles", EXACT, method="detailed", resonance=False)
    np.testing.assert_array_equal(a.total, -np.array(DETAILED_COUPLING_LOSS["large_masonry_on_piles"], float))


def test_general_method_is_flat_and_unchanged():
    for name, c in BUILDINGS.items():
        a = building_adjustment(name, EXACT, floors_above_grade=2)
        np.testing.assert_array_equal(a.total, c - 4.0 + 6.0)
        assert a.method == "general" and "FTA Report No. 0123" in a.source
    assert BUILDINGS == {"wood_frame_house": -5.0, "1-2_story_commercial": -7.0, "2-4_story_masonry": -10.0,
                         "large_masonry_on_piles": -10.0, "large_masonry_on_spread_footings": -13.0,
                         "foundation_in_rock": 0.0}


# detailed minus general at 40 Hz: (-loss_40 + 11) - (C_general + 6), written out by hand
@pytest.mark.parametrize("name, expected", [
    ("wood_frame_house", (-6 + 11) - (-5 + 6)),                        # 4 dB
    ("1-2_story_commercial", (-9 + 11) - (-7 + 6)),                    # 3 dB
    ("2-4_story_masonry", (-13 + 11) - (-10 + 6)),                     # 2 dB
    ("large_masonry_on_piles", (-10 + 11) - (-10 + 6)),                # 5 dB
    ("large_masonry_on_spread_footings", (-15 + 11) - (-13 + 6)),      # 3 dB
    ("foundation_in_rock", (0 + 11) - (0 + 6)),                        # 5 dB
])
def test_general_and_detailed_differ_by_the_tabulated_amount_at_40_hz(name, expected):
    for f in (40.0, 10 ** 1.6):
        g = building_adjustment(name, [f]).total[0]
        d = building_adjustment(name, [f], method="detailed").total[0]
        assert d - g == expected


def test_band_rule_takes_the_containing_band_and_holds_the_end_values():
    masonry = DETAILED_COUPLING_LOSS["2-4_story_masonry"]
    # the 31.5 Hz band spans 28.18-35.48 Hz, the 40 Hz band 35.48-44.67 Hz
    f = np.array([28.3, 31.5, 35.4, 35.6, 44.6, 44.8])
    np.testing.assert_array_equal(band_values(np.arange(19), f), [8, 8, 8, 9, 9, 10])
    # below 5 Hz the 5 Hz value, above 315 Hz the 315 Hz value (no extrapolation)
    low_high = np.array([0.5, 1.0, 4.0, 4.4, 355.0, 1000.0])
    np.testing.assert_array_equal(band_values(masonry, low_high), [5, 5, 5, 5, 8, 8])
    np.testing.assert_array_equal(band_values(ANC, low_high), [10, 10, 10, 10, 0, 0])
    a = building_adjustment("2-4_story_masonry", [4.0, 90.0, 400.0], method="detailed")
    np.testing.assert_array_equal(a.total, [-5 + 10, -12 + 0, -8 + 0])      # 90 Hz is in the 100 Hz band


def test_bad_building_or_method_is_a_case_error_listing_the_allowed_values():
    with pytest.raises(CaseError) as exc:
        building_adjustment("castle", EXACT)
    assert exc.value.key == "building" and ", ".join(BUILDINGS) in str(exc.value)
    with pytest.raises(CaseError) as exc:
        building_adjustment("wood_frame_house", EXACT, method="precise")
    assert str(exc.value) == "building_method: unknown method 'precise'; allowed: general, detailed"
    assert exc.value.key == "building_method"


def test_bad_method_in_a_ground_file_is_a_case_error_naming_the_receiver_key(tmp_path):
    from metrovib.propagation import load_ground

    (tmp_path / "g.toml").write_text("""
[tunnel]
model = "pip_thin"
radius = 3.0
thickness = 0.25
E = 5e10
poisson = 0.3
density = 2500.0
[soil]
model = "full_space"
shear_wave_speed = 250.0
compression_wave_speed = 700.0
density = 1900.0
[[receivers]]
name = "a"
x = 0.0
y = 0.0
z = 12.0
building = "wood_frame_house"
building_method = "precise"
""")
    with pytest.raises(CaseError) as exc:
        load_ground(tmp_path / "g.toml")
    assert exc.value.key == "receivers[0].building_method"
    assert "receivers[0].building_method: unknown method 'precise'; allowed: general, detailed" in str(exc.value)
    text = (tmp_path / "g.toml").read_text().replace('"precise"', '"detailed"')
    (tmp_path / "g.toml").write_text(text)
    assert load_ground(tmp_path / "g.toml").receivers[0].building_method == "detailed"


# ---------------------------------------------------------------- floor levels of receivers
def _ground(*receivers):
    tunnel = TunnelParams(model="pip_thin", radius=3.0, thickness=0.25, E=50e9, poisson=0.3, density=2500.0)
    soil = SoilParams(model="full_space", shear_wave_speed=250.0, compression_wave_speed=700.0, density=1900.0)
    return GroundSpec(tunnel, soil, tuple(ReceiverParams(name=f"r{i}", x=0.0, y=0.0, z=12.0, **r)
                                          for i, r in enumerate(receivers)), PropagationParams())


def _sines(fs=1000.0, T=5.0, freqs=(8.0, 40.0)):
    t = np.arange(int(T * fs)) / fs
    return t, sum(1e-4 * np.sin(2 * np.pi * f * t) for f in freqs)


def test_floor_levels_add_the_per_band_adjustment_and_the_record_quantities_follow_it():
    from metrovib.assess import third_octave_centres

    t, v = _sines()
    dt = t[1] - t[0]
    rec = [dict(building="2-4_story_masonry", building_method="detailed", floors_above_grade=1),
           dict(building="2-4_story_masonry"), {}]
    g = _ground(*rec)
    _, bands = third_octave_centres(4.0, 100.0)
    V = np.column_stack([v, v, v])
    out = receiver_levels(V, dt, g, bands)
    det = building_adjustment("2-4_story_masonry", bands, method="detailed", floors_above_grade=1).total
    np.testing.assert_array_equal(out["building_adjustment"][:, 0], det)
    np.testing.assert_array_equal(out["building_adjustment"][:, 1], -4.0)
    np.testing.assert_array_equal(out["building_adjustment"][:, 2], 0.0)
    np.testing.assert_array_equal(out["floor_vdb"], out["receiver_vdb"] + out["building_adjustment"])
    assert list(out["receiver_building_method"]) == ["detailed", "general", ""]
    # general: the flat value on the FTA level; detailed: the history through the band gains
    # (8 Hz: -6 - 2 + 10 = +2 dB; 40 Hz: -13 - 2 + 11 = -4 dB): two equal sines, so the floor's
    # running mean square is the mean of the two gains' energies
    fta = out["receiver_fta_vdb"]
    assert out["floor_fta_vdb"][1] == fta[1] - 4.0 and out["floor_fta_vdb"][2] == fta[2]
    expected = fta[0] + 10 * np.log10((10 ** (2 / 10) + 10 ** (-4 / 10)) / 2)
    assert out["floor_fta_vdb"][0] == pytest.approx(expected, abs=0.05)
    # VLz of the acceleration: flat (general) or per band (detailed: the Z-weighted band energies
    # each raised by their band's adjustment)
    a = np.gradient(V, dt, axis=0)
    from metrovib.assess.metrics import record_band_levels
    from metrovib.assess.weighting import z_weighting_db

    z = receiver_vlz(a, dt, out["building_adjustment"], g)
    assert z["floor_vlz_db"][1] == z["receiver_vlz_db"][1] - 4.0
    res = record_band_levels(a[:, 0] - a[:, 0].mean(), 1 / dt)
    keep = res.centres_nominal <= 80
    ms = 10 ** (z_weighting_db(res.centres_nominal[keep]) / 10) * res.rms[keep] ** 2
    gain = building_adjustment("2-4_story_masonry", res.centres_exact[keep], method="detailed",
                               floors_above_grade=1).total
    expected = 10 * np.log10(np.sum(ms * 10 ** (gain / 10)) / np.sum(ms))
    assert z["floor_vlz_db"][0] - z["receiver_vlz_db"][0] == pytest.approx(expected, abs=1e-9)
