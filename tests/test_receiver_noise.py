"""Ground-borne noise and the FTA general assessment of the receivers (metrovib.propagation.receiver_noise)."""

from __future__ import annotations

import numpy as np
import pytest

from metrovib.assess.noise import a_weight, velocity_to_pressure_db
from metrovib.case.params import AssessmentParams
from metrovib.ground.fta_general import base_curve, speed_adjustment
from metrovib.ground.ground_params import SoilParams, TunnelParams
from metrovib.propagation import GroundSpec, PropagationParams, ReceiverParams
from metrovib.propagation.receiver_metrics import level_bands, receiver_levels, vibration_range
from metrovib.propagation.receiver_noise import general_assessment_levels, noise_range, receiver_noise

TUNNEL = TunnelParams(model="pip_thin", radius=3.0, thickness=0.25, E=50e9, poisson=0.3, density=2500.0)
SOIL = SoilParams(model="full_space", shear_wave_speed=250.0, compression_wave_speed=700.0, density=1900.0)
DT = 1e-3
V_REF = 25.4e-9


def _ground(*receivers):
    return GroundSpec(TUNNEL, SOIL, tuple(ReceiverParams(**r) for r in receivers), PropagationParams())


def _tone(f=40.0, vdb=60.0, seconds=6.0):
    """A tone of the given rms velocity level, faded in and out over 1 s (a passage)."""
    t = np.arange(0.0, seconds, DT)
    env = np.clip(np.minimum(t, seconds - t), 0.0, 1.0)
    env = np.where(env < 1.0, np.sin(0.5 * np.pi * env) ** 2, 1.0)
    return np.sqrt(2) * V_REF * 10 ** (vdb / 20) * np.sin(2 * np.pi * f * t) * env


def _levels(v, ground, assessment=AssessmentParams()):
    nominal, exact = level_bands(v.shape[0], DT, 300.0, assessment)
    lev = receiver_levels(v, DT, ground, exact, vibration_range(exact, assessment))
    return nominal, exact, lev, receiver_noise(v, DT, ground, exact, lev, noise_range(exact, assessment))


def test_a_floor_tone_gives_the_room_level_the_a_weighted_level_and_the_fta_conversion():
    ground = _ground(dict(name="a", x=0.0, y=0.0, z=12.0, building="wood_frame_house"),
                     dict(name="b", x=0.0, y=5.0, z=12.0, building="wood_frame_house",
                          room=dict(radiating_area=16.0, absorption_area=8.0, radiation_efficiency=0.5)),
                     dict(name="c", x=0.0, y=10.0, z=12.0))
    v = np.stack([_tone()] * 3, axis=1)
    nominal, exact, lev, noise = _levels(v, ground)
    k = list(np.round(nominal, 1)).index(40.0)
    floor = lev["floor_vdb"][k]
    # per band: L_p = L_v - 5.6 dB (FTA rule), + 10 lg 0.5 + 10 lg(64 / 8) for the room of b
    assert noise["floor_noise_db"][k, 0] == pytest.approx(floor[0] + velocity_to_pressure_db(), abs=1e-9)
    room = 10 * np.log10(0.5 * 4 * 16 / 8)
    assert noise["floor_noise_db"][k, 1] == pytest.approx(floor[1] + velocity_to_pressure_db() + room, abs=1e-9)
    # the noise bands only (16-250 Hz); no building, no room
    assert np.all(np.isnan(noise["floor_noise_db"][nominal < 16.0, :2]))
    assert not np.any(np.isnan(noise["floor_noise_db"][nominal >= 16.0, :2]))          # (-inf: an empty band)
    assert np.all(np.isnan(noise["floor_noise_db"][:, 2])) and np.isnan(noise["floor_gbn_dba"][2])
    # a steady tone: the A-weighted level is its floor level - 5.6 dB + A(40 Hz) = -34.6 dB
    expected = 60.0 + lev["building_adjustment"][k, 0] + velocity_to_pressure_db() + float(a_weight(40.0))
    assert noise["floor_gbn_dba"][0] == pytest.approx(expected, abs=0.1)
    assert noise["floor_gbn_dba"][1] - noise["floor_gbn_dba"][0] == pytest.approx(10 * np.log10(4.0), abs=0.01)
    # FTA: the spectrum peaks at 40 Hz (30-60 Hz): K = -35 dB on the overall floor level
    assert noise["floor_gbn_fta_dba"][0] == pytest.approx(lev["floor_fta_vdb"][0] - 35.0, abs=1e-9)


def test_a_detailed_building_radiates_through_its_per_band_adjustment():
    rec = dict(name="a", x=0.0, y=0.0, z=12.0, building="large_masonry_on_spread_footings")
    for f, band in ((25.0, 25.0), (63.0, 63.0)):
        v = _tone(f)[:, None]
        out = {}
        for method in ("general", "detailed"):
            nominal, _, lev, noise = _levels(v, _ground(dict(rec, building_method=method)))
            k = list(np.round(nominal, 1)).index(band)
            out[method] = (noise["floor_gbn_dba"][0], lev["building_adjustment"][k, 0])
        # a tone: the A-weighted level moves with the adjustment of its own band
        assert out["detailed"][0] - out["general"][0] == pytest.approx(out["detailed"][1] - out["general"][1],
                                                                      abs=0.15)


def test_noise_bands_the_record_does_not_carry_are_said():
    a = AssessmentParams()
    _, exact = level_bands(6000, DT, 100.0, a)
    mask, edges, complete = noise_range(exact, a)
    assert not complete and edges[1] == pytest.approx(89.13, abs=0.01) and edges[0] == pytest.approx(14.13, abs=0.01)
    _, exact = level_bands(6000, DT, 300.0, a)
    assert noise_range(exact, a)[2]


def test_the_general_assessment_at_the_receivers():
    ground = _ground(dict(name="a", x=0.0, y=10.0, z=12.0, building="1-2_story_commercial"),
                     dict(name="b", x=0.0, y=0.0, z=12.0),
                     dict(name="far", x=0.0, y=120.0, z=12.0))
    out, attrs = general_assessment_levels(ground, 12.5, "slab3")
    d = np.hypot(10.0, 15.0)                                    # from the invert, 3 m below the axis
    assert out["receiver_fta_general_distance"][0] == pytest.approx(d)
    free = base_curve(d) + speed_adjustment(12.5)
    assert out["receiver_fta_general_vdb"][0] == pytest.approx(free, abs=1e-9)
    assert out["floor_fta_general_vdb"][0] == pytest.approx(free - 7.0 + 6.0, abs=1e-9)     # coupling -7, +6 dB
    assert out["floor_fta_general_vdb"][1] == out["receiver_fta_general_vdb"][1]             # no building
    assert np.isnan(out["receiver_fta_general_vdb"][2])                                      # beyond 300 ft
    assert "none that maps" in attrs["fta_general"]
    fst, attrs = general_assessment_levels(ground, 12.5, "floating_slab")
    assert fst["receiver_fta_general_vdb"][0] == pytest.approx(free - 15.0, abs=1e-9)
    assert "floating_slab (-15 dB)" in attrs["fta_general"]
    assert np.all(np.isnan(general_assessment_levels(ground, None)[0]["receiver_fta_general_vdb"]))


def test_a_room_needs_a_building_and_both_areas():
    with pytest.raises(ValueError, match="room needs the receiver's building"):
        ReceiverParams(name="a", x=0.0, y=0.0, z=1.0, room=dict(radiation_efficiency=0.5))
    with pytest.raises(ValueError, match="radiating_area and absorption_area together"):
        ReceiverParams(name="a", x=0.0, y=0.0, z=1.0, building="wood_frame_house", room=dict(radiating_area=10.0))
