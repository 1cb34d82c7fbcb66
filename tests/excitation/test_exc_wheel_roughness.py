"""Wheel roughness: CNOSSOS-EU band levels per wheel, exact periodicity in 2 pi R, independent wheels."""

import numpy as np
import pytest
from pydantic import ValidationError

import metrovib
from metrovib.errors import CaseError
from metrovib.excitation import WheelRoughnessParams, build_source, irregularity_matrix, wheel_profile
from metrovib.excitation.roughness_tables import WHEEL_ROUGHNESS_DB, wheel_table

R = 0.43
C = 2 * np.pi * R


def source(wheel_radius=R, **kw):
    raw = {"model": "wheel_roughness", "spectrum": "cast_iron", **kw}
    return build_source(WheelRoughnessParams.model_validate(raw), wheel_radius=wheel_radius)


def band_levels(r, revolutions, exact_centres):
    """Band levels [dB re 1 um] of a profile sampled over whole revolutions, from its periodogram.

    Harmonic n of the circumference falls on bin ``revolutions * n``: no leakage, no cross terms."""
    m = r.size
    power = np.abs(np.fft.rfft(r)) ** 2 / m**2
    power[1:] *= 2.0
    om = np.arange(power.size) / (revolutions * R)                  # bin k: k / (revolutions R) rad/m
    out = []
    for lam in exact_centres:
        oc = 2 * np.pi / lam
        ms = power[(om >= oc * 10**-0.05) & (om < oc * 10**0.05)].sum()
        out.append(10 * np.log10(ms / 1e-12) if ms > 0 else -np.inf)
    return np.array(out)


@pytest.mark.parametrize("spectrum", sorted(WHEEL_ROUGHNESS_DB))
def test_every_wheel_has_the_table_levels_in_every_band(spectrum):
    """Three wheels (own realisations), the full table 0.8 mm-2 m, +4 dB: each band's level within
    0.01 dB of the table through the periodic spline a run evaluates (measured < 1e-12 dB: the
    harmonics carry each band's mean square exactly). The 0.8 mm band keeps the part of its cell
    above 0.8 mm (46.9 % of its log width: -3.29 dB); the bands that hold no wavelength 2 pi R / n
    (2 m, 1.6 m, 0.8 m for R = 0.43 m) are empty (but for the spline's residue, < -60 dB) and listed."""
    src = source(spectrum=spectrum, wavelength_min=0.0008, wavelength_max=2.0, offset_db=4.0, seed=7)
    lam, lev = wheel_table(spectrum)
    exact = 10.0 ** (np.round(10 * np.log10(lam)) / 10)
    expected = lev + 4.0
    expected[0] += 10 * np.log10(np.log(exact[0] * 10**0.05 / 0.0008) / np.log(10**0.1))
    revs, m = 3, 3 * 8192
    s = C * revs * np.arange(m) / m
    for j in (0, 1, 5):
        got = band_levels(wheel_profile(src, j)(s), revs, exact)
        empty = got < expected - 60.0                       # the spline's residue only
        assert sorted(np.round(exact[empty], 4)) == sorted(np.round(src.empty_bands, 4)) == [0.7943, 1.5849, 1.9953]
        assert np.max(np.abs(got[~empty] - expected[~empty])) < 0.01, np.round(got - expected, 3)


def test_levels_from_a_file_of_band_levels(tmp_path):
    """spectrum = "file" reads the roughness_file CSV (reader and checks shared) and holds its levels."""
    rows = [(0.2, 6.0), (0.16, 5.0), (0.125, 8.0), (0.1, 9.5), (0.08, 7.0), (0.063, 4.0), (0.05, 1.0)]
    (tmp_path / "wheel.csv").write_text("wavelength_m,level_db\n" + "\n".join(f"{a},{b}" for a, b in rows) + "\n")
    p = WheelRoughnessParams.model_validate({"model": "wheel_roughness", "spectrum": "file", "file": "wheel.csv"})
    src = build_source(p, wheel_radius=R, base_dir=tmp_path)
    exact = 10.0 ** (np.round(10 * np.log10([r[0] for r in rows])) / 10)
    s = C * np.arange(4096) / 4096
    got = band_levels(src.exact(s, 2), 1, exact)
    assert np.max(np.abs(got - [r[1] for r in rows])) < 1e-9
    assert src.wavelength_range[0] >= 0.05 / 10**0.05 and src.wavelength_range[1] <= 0.2 * 10**0.05
    with pytest.raises(CaseError, match=r"irregularity\.file: bad\.csv: line 3: 0\.3 m is not a one-third-octave"):
        (tmp_path / "bad.csv").write_text("wavelength_m,level_db\n0.4,1\n0.3,1\n")
        build_source(p.model_copy(update={"file": "bad.csv"}), wheel_radius=R, base_dir=tmp_path)


def test_profile_is_exactly_periodic_in_the_circumference_and_the_spline_holds_the_sum():
    src = source(wavelength_min=0.002)
    assert src.period == pytest.approx(C, rel=1e-15)
    assert np.all(src.orders >= 1) and np.issubdtype(src.orders.dtype, np.integer)   # wavelengths C / n
    s = np.linspace(0.0, 3.0, 4001)
    fast, ref = wheel_profile(src, 1), src.exact(s, 1)
    scale = np.max(np.abs(ref))
    for k in (1, 2, 9):
        assert np.max(np.abs(src.exact(s + k * C, 1) - ref)) < 1e-9 * scale            # rounding of n s / R
        assert np.max(np.abs(fast(s + k * C) - fast(s))) < 1e-9 * scale
    assert np.max(np.abs(fast(s) - ref)) < 1e-5 * np.std(ref)
    assert src(s, wheel=1) == pytest.approx(fast(s), abs=0.0)


def test_wheels_are_independent_realisations():
    """Correlation of wheel pairs over a revolution: rho = sum p_n cos(dphi_n) / sum p_n with
    p_n = a_n^2/2 has the std sqrt(sum p_n^2 / 2) / sum p_n = 0.024 for independent phases (the
    band 1-20 mm, 2566 harmonics); equal phases would give rho = 1. All 28 pairs of 8 wheels within
    4 std (measured max 2.5 std), their mean within 4 std / sqrt(28) of 0 (measured -0.0007)."""
    src = source(wavelength_min=0.001, wavelength_max=0.02, seed=11)
    p = src.amplitudes**2 / 2
    sigma = np.sqrt(np.sum(p**2) / 2) / np.sum(p)
    s = C * np.arange(8192) / 8192                  # harmonics 135..2702 < 4096: orthogonal on this grid
    r = np.array([src.exact(s, j) for j in range(8)])
    rho = np.corrcoef(r)[np.triu_indices(8, 1)]
    assert sigma < 0.03
    assert np.max(np.abs(rho)) < 4 * sigma and abs(np.mean(rho)) < 4 * sigma / np.sqrt(28), (rho, sigma)
    dphi = src.phases(0) - src.phases(1)
    assert abs(np.mean(np.exp(1j * dphi))) < 4 / np.sqrt(dphi.size)
    # deterministic: the same seed and wheel index give the same wheel, whatever 'wheels' selects
    other = source(wavelength_min=0.001, wavelength_max=0.02, seed=11, wheels=[3, 5])
    assert np.array_equal(wheel_profile(other, 5)(s), wheel_profile(src, 5)(s))
    assert not np.allclose(source(wavelength_min=0.001, wavelength_max=0.02, seed=12).exact(s, 0), r[0])


def test_selected_wheels_only_and_the_sum_with_a_rail_source():
    src = source(wheels=[1, 3])
    t = np.arange(0.0, 0.2, 1e-4)
    x = np.stack([12.0 - d + 20.0 * t for d in (0.0, 2.5, 15.0, 17.5)], axis=1)
    r = irregularity_matrix([src], x)
    assert np.all(r[:, [0, 2]] == 0.0) and np.std(r[:, 1]) > 0 and np.std(r[:, 3]) > 0
    np.testing.assert_allclose(r[:, 3], src.exact(x[:, 3] - x[0, 3], 3), atol=1e-5 * np.std(r[:, 3]))
    assert src.wheels(4) == (1, 3)
    with pytest.raises(CaseError, match=r"irregularity\.wheels: wheel 3 does not exist"):
        src.wheels(2)


@pytest.mark.parametrize("raw,key", [({"spectrum": "file"}, "file"), ({"file": "w.csv"}, "file"),
                                     ({"wheels": []}, "wheels"), ({"wheels": [1, 1]}, "wheels"),
                                     ({"wavelength_max": 2.5}, "wavelength_max"),
                                     ({"wavelength_min": 1e-4}, "wavelength_min")])
def test_schema_errors_name_the_key(raw, key):
    with pytest.raises(ValidationError, match=f"@{key}:"):
        WheelRoughnessParams.model_validate({"model": "wheel_roughness", "spectrum": "cast_iron", **raw})


def test_a_case_asking_for_wavelengths_beyond_the_table_is_told_the_range():
    data = {"track": {"model": "beam", "length": 20.0, "element_length": 0.5,
                      "rail": {"E": 2.1e11, "I": 3.2e-5, "mass_per_length": 60.0},
                      "foundation": {"stiffness": 1e8, "damping": 4e4}},
            "vehicle": {"model": "quarter_car", "car_body_mass": 5975.0, "bogie_mass": 1240.0, "wheel_mass": 900.0,
                        "secondary_stiffness": 1.6e5, "secondary_damping": 1.5e4, "primary_stiffness": 1.3e6,
                        "primary_damping": 1.5e4},
            "contact": {"model": "hertz", "wheel_radius": R},
            "irregularity": [{"model": "fra"}, {"model": "wheel_roughness", "spectrum": "disc", "wavelength_max": 2.7}],
            "run": {"speed": 10.0, "dt": 1e-4, "x_start": 5.0, "x_end": 6.0}}
    with pytest.raises(CaseError) as info:
        metrovib.case_from_dict(data)
    (msg,) = info.value.messages
    assert msg.startswith("irregularity[1].wavelength_max: 2.7 m is outside the table; allowed: 0.0008 <= "
                          "wavelength_max <= 2 m") and "model = 'fra'" in msg
