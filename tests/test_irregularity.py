"""Rail irregularity: the FRA PSD law, its variance, generated samples, fade-in and CSV profiles.

Targets (docs/model.md §6, reference-values §1.1–1.3): S(Omega) = k A_v Omega_c^2 /
(Omega^2 (Omega^2 + Omega_c^2)) one-sided in m^2/(rad/m), sigma^2 = ∫ S dOmega; samples
a_k = sqrt(2 S dOmega). The pitfalls these tests catch: sqrt(4 S dOmega) (variance x2), cm^2 vs m^2
(x1e4), the formula evaluated in cycles/m, a missing k = 0.25.
"""

from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.signal import welch

import metrovib
from metrovib.excitation.irregularity import (FadedProfile, HarmonicProfile, build_irregularity, fra_psd,
                                              fra_sample, fra_variance)
from metrovib.excitation.irregularity_params import FRAParams

# FRA vertical profile roughness, cm^2 rad/m (docs/model.md §6), and Omega_c [rad/m]
AV_CM2 = {1: 1.2107, 2: 1.0181, 3: 0.6816, 4: 0.5376, 5: 0.2095, 6: 0.0339}
OMEGA_C = 0.8245
LAM_MIN, LAM_MAX = 1.524, 120.0
N_HARM = 2000                     # the default of FRAParams.n_harmonics
EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def psd_by_hand(omega, grade):
    return 0.25 * AV_CM2[grade] * 1e-4 * OMEGA_C**2 / (omega**2 * (omega**2 + OMEGA_C**2))


# ---------------------------------------------------------------- the law
def test_psd_formula_and_units():
    om = np.array([0.03, 0.2, OMEGA_C, 1.0, 4.0])
    for g in range(1, 7):
        np.testing.assert_allclose(fra_psd(om, g), psd_by_hand(om, g), rtol=1e-12)
    # at Omega = Omega_c: k A_v / (2 Omega_c^2); class 6 -> 6.23e-7 m^2/(rad/m)
    assert fra_psd(OMEGA_C, 6) == pytest.approx(0.25 * 0.0339e-4 / (2 * OMEGA_C**2), rel=1e-12)
    assert FRAParams().n_harmonics == N_HARM


def test_variance_closed_form_and_reference_rms():
    """fra_variance = ∫ S dOmega over the band; the reference RMS values of docs/model.md §6 and
    reference-values §1.1: class 6 over 1.524-120 m: 3.83 mm, class 5: 9.51 mm; over 1.524-304.8 m:
    classes 1..6 = 37.6, 34.5, 28.2, 25.0, 15.6, 6.29 mm."""
    for g in (1, 4, 6):
        lo, hi = 2 * np.pi / LAM_MAX, 2 * np.pi / LAM_MIN
        num, _ = quad(fra_psd, lo, hi, args=(g,), epsabs=0, epsrel=1e-12, limit=200)
        assert fra_variance(g, LAM_MIN, LAM_MAX) == pytest.approx(num, rel=1e-10)
    assert np.sqrt(fra_variance(6, LAM_MIN, LAM_MAX)) == pytest.approx(3.83e-3, abs=0.005e-3)
    assert np.sqrt(fra_variance(5, LAM_MIN, LAM_MAX)) == pytest.approx(9.51e-3, abs=0.005e-3)
    rms_long = [37.6, 34.5, 28.2, 25.0, 15.6, 6.29]
    for g, rms in zip(range(1, 7), rms_long):
        tol = 0.05 if g < 6 else 0.005           # the table's last digit
        assert 1e3 * np.sqrt(fra_variance(g, LAM_MIN, 304.8)) == pytest.approx(rms, abs=tol)


def test_sample_amplitudes_are_one_sided():
    """a_k = sqrt(2 S(Omega_k) dOmega) at the mid-points of equal bands over the wavelength range,
    so sum a_k^2 / 2 is the midpoint rule of ∫ S dOmega."""
    s = fra_sample(4, 3, LAM_MIN, LAM_MAX, N_HARM)
    lo, hi = 2 * np.pi / LAM_MAX, 2 * np.pi / LAM_MIN
    d_om = (hi - lo) / N_HARM
    np.testing.assert_allclose(s.wavenumbers, lo + (np.arange(N_HARM) + 0.5) * d_om, rtol=1e-13)
    np.testing.assert_allclose(s.amplitudes, np.sqrt(2 * psd_by_hand(s.wavenumbers, 4) * d_om), rtol=1e-12)
    assert np.all((s.phases >= 0) & (s.phases < 2 * np.pi))
    assert np.sum(s.amplitudes**2) / 2 == pytest.approx(fra_variance(4, LAM_MIN, LAM_MAX), rel=2e-3)


# ---------------------------------------------------------------- samples
def full_period_record(grade, seed, dx=0.5):
    """One full period 2 pi / dOmega (3087 m) of the default sample, sampled every dx.

    The harmonic sum is periodic in x with that period (up to a common carrier), so its mean
    square over one period is exactly sum a_k^2/2 for any phases: cross terms integrate to zero.
    dx = 0.5 m < lambda_min / 2 keeps the grid mean free of aliasing.
    """
    s = fra_sample(grade, seed, LAM_MIN, LAM_MAX, N_HARM)
    d_om = (s.wavenumbers[1] - s.wavenumbers[0])
    x = np.arange(0.0, 2 * np.pi / d_om, dx)
    return x, s(x)


@pytest.fixture(scope="module")
def records():
    return {(g, seed): full_period_record(g, seed) for g, seed in [(1, 1), (4, 2), (6, 3)]}


@pytest.mark.parametrize("grade, seed", [(1, 1), (4, 2), (6, 3)])
def test_sample_variance_matches_fra_variance(records, grade, seed):
    """Mean square over a full period within 1 % of fra_variance (measured |error| <= 4e-4).

    Why 1 %: over a full period the phase-dependent (sampling) part of the mean square vanishes
    up to the sum-frequency terms (~1e-4); what is left is the midpoint rule of sum a_k^2 / 2 vs
    the closed-form integral (3e-4 for 2000 harmonics). A doubled variance (sqrt(4 S dOmega)),
    m^2 vs cm^2, or a missing k = 0.25 are off by 100 % or more.
    """
    _, r = records[grade, seed]
    target = fra_variance(grade, LAM_MIN, LAM_MAX)
    assert np.mean(r**2) == pytest.approx(target, rel=1e-2)
    assert abs(np.mean(r)) < 1e-2 * np.sqrt(target)


def test_sample_psd_matches_fra_psd(records):
    """Welch PSD of the full-period record (512 m segments, Hann), converted to rad/m by
    S(Omega) = G(f) / (2 pi) at Omega = 2 pi f, averaged over half-octave bands from 100 m to 1.7 m
    wavelength: every band within [0.75, 1.33] of fra_psd (measured 0.91-1.16). S spans 7 decades
    over this range, so a law evaluated in cycles/m or a wrong slope fails in most bands."""
    x, r = records[6, 3]
    dx = x[1] - x[0]
    f, g = welch(r, fs=1 / dx, nperseg=1024)
    s_num, om = g / (2 * np.pi), 2 * np.pi * f
    edges = 2.0 ** np.arange(np.log2(1 / 100), np.log2(1 / 1.7), 0.5)
    ratios = []
    for a, b in zip(edges[:-1], edges[1:]):
        band = (f >= a) & (f < b)
        assert band.sum() >= 2
        ratios.append(np.mean(s_num[band]) / np.mean(fra_psd(om[band], 6)))
    ratios = np.array(ratios)
    assert len(ratios) >= 10
    assert np.all((ratios > 0.75) & (ratios < 1.33)), ratios
    assert np.mean(ratios) == pytest.approx(1.0, abs=0.06)


def test_seed_determines_the_profile():
    x = np.linspace(0.0, 120.0, 801)
    a1 = fra_sample(6, 11, LAM_MIN, LAM_MAX)(x)
    a2 = fra_sample(6, 11, LAM_MIN, LAM_MAX)(x)
    b = fra_sample(6, 12, LAM_MIN, LAM_MAX)(x)
    np.testing.assert_array_equal(a1, a2)
    assert np.max(np.abs(a1 - b)) > 0.5 * np.std(a1)
    # the class only scales: same seed, other class -> proportional profile
    c = fra_sample(1, 11, LAM_MIN, LAM_MAX)(x)
    np.testing.assert_allclose(c, a1 * np.sqrt(AV_CM2[1] / AV_CM2[6]), rtol=1e-9, atol=1e-15)


def test_harmonic_sampled_copy_is_accurate():
    """The cubic-spline copy used by the time loop matches the exact sum to 1e-6 of the RMS for
    FRA samples (run-sized and almost a full period of the sum, 3000 m)."""
    s = fra_sample(6, 5, LAM_MIN, LAM_MAX)
    rms = np.sqrt(np.sum(s.amplitudes**2) / 2)
    for lo, hi in [(3.0, 118.0), (0.0, 3000.0)]:
        x = np.random.default_rng(2).uniform(lo, hi, 2000)
        assert np.max(np.abs(s.sampled(lo, hi)(x) - s(x))) < 1e-6 * rms
    # short waves only (lambda = 0.3 m, 0.47 m): the spline error at 64 points per wavelength is
    # 5/384 (Omega h)^4 ~ 1.2e-6 of the shortest wave's amplitude
    short = HarmonicProfile(np.array([5e-5, 1e-4]), np.array([2 * np.pi / 0.47, 2 * np.pi / 0.3]),
                            np.array([1.9, 0.3]))
    x = np.random.default_rng(3).uniform(0.0, 10.0, 3000)
    assert np.max(np.abs(short.sampled(0.0, 10.0)(x) - short(x))) < 2e-6 * short.amplitudes.sum()


def test_harmonic_sampled_copy_does_not_depend_on_harmonic_order():
    """The sum does not depend on the order of its terms; neither should its sampled copy."""
    up = HarmonicProfile(np.array([5e-5, 1e-4]), np.array([2 * np.pi / 0.47, 2 * np.pi / 0.3]),
                         np.array([1.9, 0.3]))
    down = HarmonicProfile(up.amplitudes[::-1].copy(), up.wavenumbers[::-1].copy(), up.phases[::-1].copy())
    x = np.linspace(0.0, 10.0, 500)
    np.testing.assert_allclose(down(x), up(x), rtol=1e-12, atol=1e-16)
    np.testing.assert_allclose(down.sampled(0.0, 10.0)(x), up(x), rtol=0, atol=1e-10)


# ---------------------------------------------------------------- fade-in
def test_fade_in_window():
    p = FRAParams(grade=5, seed=4, fade_in=5.0)
    x_start = 7.0
    prof = build_irregularity(p, x_start)
    raw = fra_sample(5, 4, p.wavelength_min, p.wavelength_max, p.n_harmonics)
    assert isinstance(prof, FadedProfile)
    assert prof(np.array([x_start]))[0] == 0.0
    x = np.linspace(x_start, x_start + 5.0, 101)
    w = prof.window(x)
    assert w[0] == 0.0 and w[-1] == 1.0
    assert np.all(np.diff(w) >= 0)
    np.testing.assert_allclose(prof.window(np.array([x_start - 1.0, x_start + 2.5, x_start + 9.0])),
                               [0.0, 0.5, 1.0], atol=1e-15)
    after = np.linspace(x_start + 5.0, x_start + 60.0, 500)
    np.testing.assert_array_equal(prof(after), raw(after))
    np.testing.assert_allclose(prof(x), w * raw(x), rtol=1e-15, atol=1e-18)
    # the sampled copy keeps the fade
    fast = prof.sampled(x_start, x_start + 60.0)
    assert fast(np.array([x_start]))[0] == 0.0


def test_fade_in_through_a_case():
    """The paper case starts on a faded profile: r = 0 under the wheel at t = 0."""
    case = metrovib.load_case(EXAMPLES / "paper_40ms.toml").updated(
        {"run.x_end": 20.0, "irregularity.grade": 5})
    model = metrovib.build_model(case)
    assert model.r_wheels[0, 0] == 0.0
    x = model.wheel_positions(np.arange(model.n_steps + 1))[:, 0]
    raw = fra_sample(5, case.irregularity.seed, LAM_MIN, LAM_MAX, case.irregularity.n_harmonics)
    after = x >= case.run.x_start + case.irregularity.fade_in
    rms = np.sqrt(fra_variance(5, LAM_MIN, LAM_MAX))
    np.testing.assert_allclose(model.r_wheels[after, 0], raw(x[after]), rtol=0, atol=1e-6 * rms)


# ---------------------------------------------------------------- profiles from file
def _profile_case(tmp_path, rows, fade_in=None):
    csv = tmp_path / "profile.csv"
    csv.write_text("x,r\n" + "".join(f"{x},{r}\n" for x, r in rows))
    irr = {"model": "profile", "file": "profile.csv"}
    if fade_in is not None:
        irr["fade_in"] = fade_in
    return metrovib.case_from_dict({
        "track": {"model": "beam", "length": 20.0, "element_length": 0.5,
                  "rail": {"E": 2.059e11, "I": 3.217e-5, "mass_per_length": 60.64},
                  "foundation": {"stiffness": 1e8}},
        "vehicle": {"model": "moving_force", "force": 1e5},
        "irregularity": irr,
        "run": {"speed": 10.0, "dt": 1e-3, "x_start": 2.0, "x_end": 18.0},
    }, tmp_path)


def test_profile_file_interpolates_linearly(tmp_path):
    rows = [(0.0, 0.0), (5.0, 1e-3), (7.5, -5e-4), (12.0, 2e-4), (20.0, 0.0)]
    case = _profile_case(tmp_path, rows)
    prof = build_irregularity(case.irregularity, case.run.x_start, case.base_dir)
    xs, rs = np.array(rows).T
    np.testing.assert_allclose(prof(xs), rs, rtol=0, atol=1e-18)       # no fade by default
    mid = 0.5 * (xs[:-1] + xs[1:])
    np.testing.assert_allclose(prof(mid), 0.5 * (rs[:-1] + rs[1:]), rtol=1e-14, atol=1e-18)
    np.testing.assert_allclose(prof(np.array([6.0])), [1e-3 + (1.0 / 2.5) * (-1.5e-3)], rtol=1e-14)
    # the model samples it under the wheel at every step
    model = metrovib.build_model(case)
    x = model.wheel_positions(np.arange(model.n_steps + 1))[:, 0]
    np.testing.assert_allclose(model.r_wheels[:, 0], np.interp(x, xs, rs), rtol=1e-13, atol=1e-18)


def test_profile_file_with_fade_and_cover(tmp_path):
    rows = [(0.0, 1e-3), (20.0, 1e-3)]
    case = _profile_case(tmp_path, rows, fade_in=2.0)
    prof = build_irregularity(case.irregularity, case.run.x_start, case.base_dir)
    np.testing.assert_allclose(prof(np.array([2.0, 3.0, 4.0, 10.0])), [0.0, 5e-4, 1e-3, 1e-3], atol=1e-18)
    short = tmp_path / "sub"
    short.mkdir()
    with pytest.raises(metrovib.CaseError, match="irregularity.file"):
        _profile_case(short, [(3.0, 0.0), (10.0, 0.0)])
