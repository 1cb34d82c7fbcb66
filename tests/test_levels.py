"""Levels you can sign: band levels without leakage, overall levels over the assessment's bands,
fmax from the assessment, the FTA force density per train length (metrovib.assess.record_levels,
metrovib.propagation.receiver_metrics, metrovib.ground.force_density)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import metrovib
from metrovib.assess import (band_limited, fta_velocity_level, record_awk, record_fta_level, running_rms,
                             third_octave_centres, third_octave_levels, velocity_level_db)
from metrovib.case.params import AssessmentParams
from metrovib.errors import CaseError
from metrovib.ground import force_density
from metrovib.ground.ground_params import SoilParams, TunnelParams
from metrovib.propagation import GroundSpec, PropagationParams, ReceiverParams, propagate
from metrovib.propagation.receiver_metrics import level_bands, receiver_levels, resolved_fmax, vibration_range

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
FS = 1000.0
NOMINAL, EXACT = third_octave_centres(4.0, 80.0)
EMPTY = [6.3, 8.0, 10.0, 12.5, 16.0, 20.0]


def _passage_force(fall_s=2.0, t_fall=4.0, T=10.0):
    """80 kN standing on the track, falling smoothly (half cosine over ``fall_s``) to 0 as the train
    leaves, plus 100 N rms at 40 Hz: the record of one node of a passage [N]."""
    t = np.arange(int(T * FS)) / FS
    s = np.clip((t - t_fall) / fall_s, 0.0, 1.0)
    return t, 80e3 * 0.5 * (1 + np.cos(np.pi * s)), 100.0 * np.sqrt(2) * np.sin(2 * np.pi * 40.0 * t + 0.3)


# ---------------------------------------------------------------- leakage-free spectra
def test_force_density_of_a_passage_reads_its_40hz_band_without_a_leakage_floor():
    """Measured: 40 Hz band -0.02 dB from the true 100 N rms; 6.3-20 Hz bands 36.9-40.7 dB below it.
    The plain periodogram of the same record (what force_density did) reads the 40 Hz band +13.2 dB
    high and the empty bands 2.6-7.6 dB above it: the jump between the record's ends leaks."""
    _, qs, tone = _passage_force()
    length = 134.52
    fd = force_density((qs + tone)[:, None], 1 / FS, length, EXACT)
    true = 10 * np.log10(100.0 ** 2 / length)
    i40 = list(NOMINAL).index(40.0)
    assert fd[i40] == pytest.approx(true, abs=1.5)
    empty = fd[[list(NOMINAL).index(b) for b in EMPTY]]
    assert np.all(empty <= fd[i40] - 25.0), empty - fd[i40]
    plain = third_octave_levels(qs + tone - (qs + tone).mean(), FS, 4.0, 80.0, ref=1.0, extension="periodic")
    assert plain.level_db[i40] - 20 * np.log10(100.0) > 10.0                       # the old estimate
    assert np.all(plain.level_db[[list(NOMINAL).index(b) for b in EMPTY]] > plain.level_db[i40])


def test_what_is_left_in_the_low_bands_is_the_fall_itself():
    """A 1 s fall has content of its own up to ~20 Hz: the even extension reads the band energies of
    the fall on an unbounded record (an oracle: the fall's derivative has compact support) within
    0.5 dB from 4 to 20 Hz (measured <= 0.1 dB)."""
    t, qs, _ = _passage_force(fall_s=1.0, t_fall=6.0)
    est = third_octave_levels(qs, FS, 4.0, 20.0, ref=1.0, extension="even").level_db
    g = np.gradient(qs, 1 / FS)
    n = 64 * t.size
    f = np.fft.rfftfreq(n, 1 / FS)
    with np.errstate(divide="ignore", invalid="ignore"):
        energy = 2 * np.abs(np.fft.rfft(g, n) / FS) ** 2 / (2 * np.pi * f) ** 2     # one-sided [N^2 s / Hz]
    centres = third_octave_centres(4.0, 20.0)[1]
    oracle = [10 * np.log10(np.sum(energy[(f >= c / 10 ** 0.05) & (f < c * 10 ** 0.05)]) * f[1] / t[-1])
              for c in centres]
    np.testing.assert_allclose(est, oracle, atol=0.5)


# ---------------------------------------------------------------- overall levels over the bands
def test_a_pure_40hz_tone_reads_as_before():
    """Band-limiting to 4-80 Hz keeps a tone inside the range: the FTA level of a 40 Hz tone is the
    1 Hz high-passed periodic one of before within 0.1 dB (measured 0.006 dB), in receiver_levels too."""
    t = np.arange(int(5.3 * FS)) / FS
    v = 1e-4 * np.sin(2 * np.pi * 40.0 * t + 0.3)
    before = fta_velocity_level(v=v, fs=FS)
    assert record_fta_level(v, FS) == pytest.approx(before, abs=0.1)
    assert before == pytest.approx(velocity_level_db(1e-4 / np.sqrt(2)), abs=0.1)
    ground = _ground([dict(name="r", x=0.0, y=0.0, z=12.0)])
    nominal, exact = level_bands(t.size, 1 / FS, 300.0)
    out = receiver_levels(v[:, None], 1 / FS, ground, exact, vibration_range(exact))
    assert out["receiver_fta_vdb"][0] == pytest.approx(before, abs=0.1)
    assert out["floor_vdb_max"][0] == pytest.approx(before, abs=0.1)


def _ground(receivers, **prop):
    tunnel = TunnelParams(model="pip_thin", radius=3.0, thickness=0.25, E=50e9, poisson=0.3, density=2500.0)
    soil = SoilParams(model="full_space", shear_wave_speed=250.0, compression_wave_speed=700.0, density=1900.0,
                      loss_factor=0.1)
    return GroundSpec(tunnel, soil, tuple(ReceiverParams(**r) for r in receivers), PropagationParams(**prop))


@pytest.fixture(scope="module")
def quasi_static_passage():
    """A slow constant moving force, quasi-static only: 200 kN spread over the invert as a track spreads
    it (Gaussian, sigma 1.5 m), moving at 4 m/s from x = 20 to 60 m (10 s), propagated to receivers
    12 m above and 10 m beside x = 40 m (rigid coupling; noise bands up to 80 Hz keep fmax at 90 Hz)."""
    case = metrovib.load_case(EXAMPLES / "paper_40ms.toml").updated({"track.length": 81.0, "run.x_start": 20.0,
                                                                   "run.x_end": 60.0})
    track = metrovib.track.build_track(case.track)
    x = track.x_nodes
    t = np.arange(10001) / FS
    centre = 20.0 + 4.0 * t
    f = 2e5 / (np.sqrt(2 * np.pi) * 1.5) * np.exp(-0.5 * ((x[None, :] - centre[:, None]) / 1.5) ** 2)
    ground = _ground([dict(name="above", x=40.0, y=0.0, z=12.0, building="2-4_story_masonry"),
                      dict(name="side", x=40.0, y=10.0, z=12.0, building="2-4_story_masonry",
                           building_method="detailed")], coupling="rigid", track_factor=1.0, freq_step=2.0, tol=1e-2)
    assessment = AssessmentParams(noise_bands=[16.0, 80.0])
    new, coords, attrs = propagate({"blocked_invert_force_per_metre": f}, t, track, ground, assessment=assessment,
                                   train_length=(1.0, "one moving force"), speed=4.0)
    return t, new, coords, attrs


def test_a_quasi_static_passage_is_far_below_its_unfiltered_motion(quasi_static_passage):
    """The quasi-static passage never enters a level compared with a criterion. Measured: the FTA level
    (4-80 Hz) is 45.2 and 43.0 dB below the maximum 1 s running rms of the unfiltered motion (30.4 and
    28.1 VdB), the floor levels 49.2 and 40.5 dB; the 1 Hz high-passed periodic level of before was
    only 11.6 and 12.0 dB below it. (Without the steady continuation of the force record before and
    after the run, propagation.chain.rolled, the abrupt start reads 17 dB below.)"""
    t, new, _, _ = quasi_static_passage
    v = new["receiver_velocity"]
    for i in range(v.shape[1]):
        raw = velocity_level_db(running_rms(v[:, i], FS, 1.0)[1].max())
        assert new["receiver_fta_vdb"][i] <= raw - 30.0, (raw, new["receiver_fta_vdb"][i])
        assert new["floor_fta_vdb"][i] <= raw - 30.0
        assert fta_velocity_level(v=v[:, i], fs=FS) > raw - 15.0                     # the old level
    assert np.all(new["floor_vdb_max"] <= new["receiver_fta_vdb"].max() + 6.0)


def test_the_result_says_which_bands_each_level_used(quasi_static_passage):
    t, new, coords, attrs = quasi_static_passage
    assert attrs["vibration_bands"] == ("band 4-80 Hz one-third-octave centres, edges 3.548-89.13 Hz (FFT lines "
                                        "outside zeroed, record evenly extended)")
    assert attrs["vibration_band_lower_hz"] == pytest.approx(10 ** 0.55)
    assert attrs["vibration_band_upper_hz"] == pytest.approx(10 ** 1.95)
    assert "1-80 Hz" in attrs["vlz_bands"] and "16-80 Hz" in attrs["noise_bands"]
    assert attrs["fmax"] == pytest.approx(10 ** 1.95 + 10.0 / t[-1])                   # edge + 10 / T
    assert attrs["force_density_length_m"] == 1.0
    assert list(coords["band"]) == list(NOMINAL)


def test_record_levels_of_a_probe_are_band_limited():
    """Probe levels (metrovib.assess): a 1 Hz swell of 1 m/s^2 (the passage) beside a 0.1 m/s^2 rms
    40 Hz tone: a_w and the FTA level read the tone alone."""
    t = np.arange(int(6.0 * FS)) / FS
    tone = 0.1 * np.sqrt(2) * np.sin(2 * np.pi * 40.0 * t)
    swell = np.sin(np.pi * t / t[-1]) ** 2
    from metrovib.assess import wk_response

    assert record_awk(swell + tone, FS) == pytest.approx(0.1 * abs(wk_response(40.0)), rel=0.02)
    v_tone = record_fta_level(tone, FS, acceleration=True)
    assert record_fta_level(swell + tone, FS, acceleration=True) == pytest.approx(v_tone, abs=0.1)
    low = band_limited(swell, FS, *AssessmentParams().edges())
    assert np.sqrt(np.mean(low ** 2)) < 1e-3 * np.sqrt(np.mean(swell ** 2))


# ---------------------------------------------------------------- the assessment's bands and fmax
def test_the_assessment_section_validates_and_round_trips():
    case = metrovib.load_case(EXAMPLES / "delhi_receivers.toml")
    assert case.assessment == AssessmentParams()
    assert case.to_dict()["assessment"] == {"vibration_bands": [4.0, 80.0], "noise_bands": [16.0, 250.0]}
    again = case.updated({"assessment.vibration_bands": [5.0, 63.0]})
    assert again.assessment.edges() == pytest.approx((10 ** 0.65, 10 ** 1.85))
    for bad, key in (([4.0, 7.0], "assessment.vibration_bands"), ([80.0, 4.0], "assessment.vibration_bands"),
                     ([4.0], "assessment.vibration_bands")):
        with pytest.raises(CaseError) as exc:
            case.updated({"assessment.vibration_bands": bad})
        assert exc.value.key == key


def test_an_fmax_that_cuts_the_vibration_bands_is_a_case_error():
    case = metrovib.load_case(EXAMPLES / "delhi_receivers.toml")
    with pytest.raises(CaseError) as exc:
        case.updated({"propagation.fmax": 63.0})
    assert exc.value.key == "propagation.fmax" and "89.13 Hz" in str(exc.value)
    ok = case.updated({"propagation.fmax": 63.0, "assessment.vibration_bands": [4.0, 50.0]})
    assert ok.ground.propagation.fmax == 63.0
    with pytest.raises(CaseError) as exc:                     # 1e-4 s x 60: Nyquist 83 Hz < 89.1 Hz
        case.updated({"output.every": 60})
    assert exc.value.key == "output.every" and "output.every <= 56" in str(exc.value)
    # a GROUND.toml is checked against the run's [assessment] when it is propagated
    nominal, exact = level_bands(1000, 1e-3, 63.0)
    with pytest.raises(CaseError, match="cuts assessment.vibration_bands"):
        vibration_range(exact, fmax=63.0)


def test_the_default_fmax_covers_the_noise_bands_and_the_margin_of_the_check():
    from metrovib.propagation.resolution_checks import propagation_warnings

    data = metrovib.load_case(EXAMPLES / "delhi_receivers.toml").to_dict()
    assert data["propagation"].pop("fmax") == 100.0           # the example's: the vibration bands only
    case = metrovib.case_from_dict(data)
    assert case.ground.propagation.fmax is None
    r = case.run
    T, dt = (r.x_end - r.x_start) / r.speed, r.dt * case.output.every
    n = int(round(T / dt)) + 1
    fmax = resolved_fmax(None, case.assessment, n, dt)
    assert fmax == pytest.approx(10 ** 2.45 + 10.0 / T)                               # 281.8 Hz + 10 / T
    assert list(level_bands(n, dt, fmax)[0]) == list(third_octave_centres(4.0, 250.0)[0])
    assert propagation_warnings(case.ground, T, dt, case.assessment) == []
    low = case.updated({"propagation.fmax": 100.0}).ground
    assert any("noise_bands" in w for w in propagation_warnings(low, T, dt, case.assessment))


def test_the_force_density_divides_by_the_train_length():
    from metrovib.vehicle import train_length

    case = metrovib.load_case(EXAMPLES / "delhi_receivers.toml")
    assert train_length(case.vehicle) == (pytest.approx(6 * 22.42), "train length over couplers (vehicle.cars)")
    full = metrovib.load_case(EXAMPLES / "crh3_full_car.toml")
    assert train_length(full.vehicle)[0] == pytest.approx(19.875)
    f = np.random.default_rng(3).standard_normal((4000, 5))
    assert force_density(f, 1e-3, 10.0, [40.0])[0] - force_density(f, 1e-3, 40.0, [40.0])[0] == pytest.approx(
        10 * np.log10(4.0))
