"""Ground-borne noise (metrovib.assess.noise): the velocity-to-pressure term, IEC 61672-1 A-weights,
room levels, A-weighted sums, the FTA conversion K (Table 6-14) and criteria, and the maximum running
A-weighted level of a floor record against tones of known level."""

from __future__ import annotations

from types import MappingProxyType

import numpy as np
import pytest

from metrovib.assess import noise as N
from metrovib.assess.weighting import FTA_CRITERIA_VDB
from metrovib.errors import CaseError

#: IEC 61672-1 nominal A-weights of the ground-borne noise bands, as printed (16-250 Hz)
PRINTED = {16: -56.7, 20: -50.5, 25: -44.7, 31.5: -39.4, 40: -34.6, 50: -30.2, 63: -26.2, 80: -22.5, 100: -19.1,
           125: -16.1, 160: -13.4, 200: -10.9, 250: -8.6}
GBN_EXACT = 10.0 ** (np.arange(12, 25) / 10)          # exact base-10 centres of the 16-250 Hz bands
FS = 2000.0


def _a_formula(f, poles=(20.6, 107.7, 737.9, 12194.0)):
    """The IEC 61672-1 formula A(f) = 20 lg R_A(f) + 2.00 dB, written out (poles f1..f4 [Hz])."""
    f1, f2, f3, f4 = poles
    s = np.asarray(f, dtype=float) ** 2
    ra = f4 ** 2 * s ** 2 / ((s + f1 ** 2) * np.sqrt((s + f2 ** 2) * (s + f3 ** 2)) * (s + f4 ** 2))
    return 20 * np.log10(ra) + 2.00


#: the poles unrounded (IEC 61672-1 Annex E: f1, f4 from f_L = 10^1.5, f_H = 10^3.9 Hz; f2, f3 = (3 -+ sqrt 5)/2 f_A)
UNROUNDED = (20.598997, 107.65265, 737.86223, 12194.217)


def _tone(f, amplitude, duration=10.0, ramp=1.0, phase=0.3):
    """A tone [m/s] starting and ending quiet (raised-cosine ramps of ``ramp`` s), as a passage does."""
    t = np.arange(0, duration, 1 / FS)
    env = np.clip(np.minimum(t, duration - t) / ramp, 0, 1)
    return amplitude * np.sin(2 * np.pi * f * t + phase) * (0.5 - 0.5 * np.cos(np.pi * env))


def _tone_level(f, amplitude):
    """Expected level [dB(A)] of a steady tone: 20 lg(v_rms / 1 micro-inch/s) - 5.6 dB + A(f)."""
    return 20 * np.log10(amplitude / np.sqrt(2) / 25.4e-9) + N.velocity_to_pressure_db() + N.a_weight(f)


def test_constants_and_the_velocity_to_pressure_term():
    assert (N.RHO0_C0, N.P_REF, N.V_REF_VDB) == (415.0, 20e-6, 25.4e-9)
    assert round(N.velocity_to_pressure_db(), 1) == -5.6
    assert round(N.velocity_to_pressure_db(1e-9), 1) == -33.7
    assert N.velocity_to_pressure_db() == pytest.approx(20 * np.log10(415 * 25.4e-9 / 20e-6))
    # changing the reference by a factor shifts the term by 20 lg of it
    assert N.velocity_to_pressure_db(2.54e-8) - N.velocity_to_pressure_db(1e-9) == pytest.approx(20 * np.log10(25.4))
    with pytest.raises(ValueError, match="v_ref: must be a finite number > 0"):
        N.velocity_to_pressure_db(0.0)
    assert N.NOISE_EDGES == pytest.approx((15.849 / 10 ** 0.05, 251.19 * 10 ** 0.05), rel=1e-4)
    assert N.NOISE_EDGES == pytest.approx((14.125, 281.84), abs=0.005)


def test_the_iec_formula_rounds_to_the_printed_table():
    for nominal, exact in zip(PRINTED, GBN_EXACT, strict=True):
        assert round(float(_a_formula(exact)), 1) == PRINTED[nominal], nominal
        assert N.A_WEIGHTS[nominal] == PRINTED[nominal]
        assert N.a_weight(exact) == pytest.approx(PRINTED[nominal], abs=0.05)
    # the module's table from 10 Hz to 20 kHz is the formula at the exact centres, rounded
    exact = 10.0 ** (np.arange(10, 44) / 10)
    np.testing.assert_array_equal(np.round(N.a_weight(exact), 1) + 0.0, list(N.A_WEIGHTS.values()))
    # the formula written out; the unrounded poles agree to 0.01 dB; 0 dB at 1 kHz
    f = np.geomspace(10, 20000, 200)
    np.testing.assert_allclose(N.a_weight(f), _a_formula(f), atol=1e-9)
    np.testing.assert_allclose(N.a_weight(f), _a_formula(f, UNROUNDED), atol=0.01)
    assert N.a_weight(1000.0) == pytest.approx(0.0, abs=1e-3)


def test_a_weight_vectorises_and_checks_its_input():
    assert isinstance(N.a_weight(40.0), float)
    assert N.a_weight(np.full((2, 3), 100.0)).shape == (2, 3)
    for bad in (0.0, -10.0, np.nan):
        with pytest.raises(CaseError, match="freqs: frequencies must be finite and > 0 Hz"):
            N.a_weight(bad)


def test_band_weights_take_nominal_and_exact_centres_alike():
    nominal = np.array(list(PRINTED))
    np.testing.assert_array_equal(N.band_a_weights(nominal), N.band_a_weights(GBN_EXACT))
    np.testing.assert_allclose(N.band_a_weights(nominal), N.a_weight(GBN_EXACT))
    with pytest.raises(CaseError, match=r"centres: \[45.\] Hz are not one-third-octave centres"):
        N.band_a_weights([40.0, 45.0])


def test_room_pressure_levels():
    lv = np.array([60.0, 65.0, 70.0])
    np.testing.assert_allclose(N.room_pressure_levels(lv), lv - 5.563, atol=1e-3)
    np.testing.assert_allclose(N.room_pressure_levels(lv, 0.5) - N.room_pressure_levels(lv), -3.0103, atol=1e-4)
    sigma = np.array([0.1, 1.0, 2.0])
    np.testing.assert_allclose(N.room_pressure_levels(lv, sigma) - N.room_pressure_levels(lv), 10 * np.log10(sigma))
    room = N.room_pressure_levels(lv, radiating_area=20.0, absorption_area=10.0) - N.room_pressure_levels(lv)
    np.testing.assert_allclose(room, 10 * np.log10(8.0))
    np.testing.assert_allclose(N.room_pressure_levels(lv, radiating_area=5.0, absorption_area=20.0),
                               N.room_pressure_levels(lv))                 # 4 S / A = 1: the FTA rule
    assert N.room_pressure_levels(np.tile(lv, (4, 1)), sigma).shape == (4, 3)


def test_room_pressure_levels_refuse_bad_rooms():
    with pytest.raises(CaseError, match="radiating_area, absorption_area: give both"):
        N.room_pressure_levels([60.0], radiating_area=10.0)
    with pytest.raises(CaseError, match="radiating_area, absorption_area: give both"):
        N.room_pressure_levels([60.0], absorption_area=10.0)
    with pytest.raises(CaseError, match=r"absorption_area: must be a finite number > 0 m\^2 \(got 0.0\)"):
        N.room_pressure_levels([60.0], radiating_area=10.0, absorption_area=0.0)
    with pytest.raises(CaseError, match="radiation_efficiency: must be finite and > 0"):
        N.room_pressure_levels([60.0, 61.0], [1.0, -0.1])


def test_a_weighted_level_is_the_energy_sum_of_weighted_bands():
    lp = np.array([60.0, 55.0, 50.0])
    hand = 10 * np.log10(10 ** ((60 - 39.444) / 10) + 10 ** ((55 - 26.197) / 10) + 10 ** ((50 - 16.100) / 10))
    assert N.a_weighted_level(lp, [31.5, 63, 125]) == pytest.approx(hand, abs=0.005)
    assert N.a_weighted_level([70.0], [40]) == pytest.approx(70 + N.a_weight(10 ** 1.6))
    assert N.a_weighted_level([70.0, -np.inf], [40, 50]) == pytest.approx(70 + N.a_weight(10 ** 1.6))
    two = N.a_weighted_level(np.array([[60.0, 60.0], [50.0, 50.0]]), [100, 100])   # two equal bands: +3 dB
    np.testing.assert_allclose(two, np.array([60.0, 50.0]) + N.a_weight(100.0) + 10 * np.log10(2))
    with pytest.raises(CaseError, match="band_levels: last axis has"):
        N.a_weighted_level([60.0, 61.0], [31.5, 40, 50])


def test_fta_conversion_k_classes():
    """Peak band 16-25 Hz (< 30 Hz): -50; 31.5-50 Hz (30-60 Hz): -35; 63-250 Hz (> 60 Hz): -20."""
    nominal = list(PRINTED)
    expect = {16: -50, 20: -50, 25: -50, 31.5: -35, 40: -35, 50: -35, 63: -20, 80: -20, 250: -20}
    for peak, k in expect.items():
        lv = np.full(len(nominal), 50.0)
        lv[nominal.index(peak)] = 60.0
        assert N.fta_conversion_k(lv, nominal) == k, peak
        assert N.fta_conversion_k(lv, GBN_EXACT) == k, peak
    assert N.fta_conversion_k([5.0, 60.0, 40.0], [10, 12.5, 16]) == -50     # bands below 16 Hz are low too
    assert N.fta_conversion_k([60.0, 60.0], [25, 31.5]) == -50              # a tie: the lower band
    assert N.fta_conversion_k([-np.inf, 40.0], [25, 63]) == -20
    assert dict(N.FTA_K_DB) == {"low": -50, "typical": -35, "high": -20}


def test_fta_noise_dba_and_its_errors():
    assert N.fta_noise_dba(70.0, [60.0, 65.0, 62.0], [31.5, 40, 50]) == 35.0
    assert N.fta_noise_dba(64.0, [60.0, 55.0], [20, 100]) == 14.0
    with pytest.raises(CaseError, match="floor_vdb_bands: need one level per band centre"):
        N.fta_conversion_k([60.0], [31.5, 40])
    with pytest.raises(CaseError, match="floor_vdb_bands: need one level per band centre"):
        N.fta_conversion_k([np.nan, 60.0], [31.5, 40])
    with pytest.raises(CaseError, match="floor_vdb_bands: need one level per band centre"):
        N.fta_conversion_k([-np.inf, -np.inf], [31.5, 40])


def test_noise_criteria_mirror_the_vibration_criteria():
    c = N.FTA_NOISE_CRITERIA_DBA
    assert isinstance(c, MappingProxyType) and isinstance(FTA_CRITERIA_VDB, MappingProxyType)
    assert set(FTA_CRITERIA_VDB) <= set(c)
    assert N.EVENT_CLASSES == ("frequent", "occasional", "infrequent")
    table = {1: (None, None, None), 2: (35, 38, 43), 3: (40, 43, 48), "concert_hall": (25, 25, 25),
             "tv_studio": (25, 25, 25), "recording_studio": (25, 25, 25), "auditorium": (30, 38, 38),
             "theatre": (35, 43, 43)}
    assert set(c) == set(table)
    for key, values in table.items():
        assert isinstance(c[key], MappingProxyType)
        assert tuple(c[key][e] for e in N.EVENT_CLASSES) == values, key
    with pytest.raises(TypeError):
        c[2]["frequent"] = 50.0


def test_running_a_level_of_a_tone_is_its_velocity_level_minus_5_6_db_plus_a():
    for f in (40.0, 31.6, 100.0, 200.0):
        level = N.max_running_a_weighted_level(_tone(f, 1e-4), 1 / FS)
        assert level == pytest.approx(_tone_level(f, 1e-4), abs=0.02), f
    # the room terms shift it as in room_pressure_levels
    base = N.max_running_a_weighted_level(_tone(40.0, 1e-4), 1 / FS)
    room = N.max_running_a_weighted_level(_tone(40.0, 1e-4), 1 / FS, radiation_efficiency=0.5,
                                          radiating_area=20.0, absorption_area=10.0)
    assert room - base == pytest.approx(10 * np.log10(0.5 * 8.0), abs=1e-9)
    # 20 dB per decade of amplitude
    assert N.max_running_a_weighted_level(_tone(40.0, 1e-3), 1 / FS) - base == pytest.approx(20.0, abs=1e-9)


def test_tones_outside_the_noise_bands_are_removed():
    inside = _tone_level(40.0, 1e-4)
    assert N.max_running_a_weighted_level(_tone(5.0, 1e-4), 1 / FS) < inside - 40
    assert N.max_running_a_weighted_level(_tone(320.0, 1e-4), 1 / FS) < inside - 40
    # a 15 Hz tone is inside the 16 Hz band (from 14.13 Hz), and gone when the range starts at 17 Hz
    hi = N.NOISE_EDGES[1]
    low_tone, expect = _tone(15.0, 1e-4), _tone_level(15.0, 1e-4)
    assert N.max_running_a_weighted_level(low_tone, 1 / FS) == pytest.approx(expect, abs=0.05)
    assert N.max_running_a_weighted_level(low_tone, 1 / FS, edges=(17.0, hi)) < expect - 40


def test_running_level_agrees_with_the_band_route_for_several_tones():
    """Tones at three band centres: the time-domain level equals A-weighted room levels of their bands."""
    centres, amps = GBN_EXACT[[3, 6, 9]], np.array([2e-4, 1e-4, 5e-5])
    v = sum(_tone(f, a, phase=i) for i, (f, a) in enumerate(zip(centres, amps, strict=True)))
    lv = 20 * np.log10(amps / np.sqrt(2) / 25.4e-9)
    band = N.a_weighted_level(N.room_pressure_levels(lv), centres)
    assert N.max_running_a_weighted_level(v, 1 / FS) == pytest.approx(band, abs=0.05)


def test_a_record_cut_through_a_tone_reads_at_most_a_little_high():
    t = np.arange(0, 10, 1 / FS)
    cut = N.max_running_a_weighted_level(1e-4 * np.sin(2 * np.pi * 40 * t), 1 / FS) - _tone_level(40.0, 1e-4)
    assert 0 <= cut < 0.15


def test_running_level_checks_its_input():
    v = _tone(40.0, 1e-4, duration=2.0)
    with pytest.raises(CaseError, match="radiating_area, absorption_area: give both"):
        N.max_running_a_weighted_level(v, 1 / FS, absorption_area=3.0)
    with pytest.raises(ValueError, match="dt: must be a finite number > 0"):
        N.max_running_a_weighted_level(v, 0.0)
    with pytest.raises(ValueError, match="v: contains NaN"):
        N.max_running_a_weighted_level(np.r_[v, np.nan], 1 / FS)
    with pytest.raises(ValueError, match="window: 5.0 s is 10000 samples"):
        N.max_running_a_weighted_level(v, 1 / FS, window=5.0)
    with pytest.raises(CaseError, match="edges: need 0 <= lower < upper"):
        N.max_running_a_weighted_level(v, 1 / FS, edges=(100.0, 50.0))
    with pytest.raises(ValueError, match="kind: unknown value 'slow'"):
        N.max_running_a_weighted_level(v, 1 / FS, kind="slow")
