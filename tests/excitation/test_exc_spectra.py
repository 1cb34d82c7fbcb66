"""German, Chinese and SNCF spectra: units, band variance and PSD of samples over many seeds."""

import numpy as np
import pytest
from pydantic import ValidationError
from scipy.integrate import quad
from scipy.signal import welch

from metrovib.excitation import build_source
from metrovib.excitation.irregularity_spectra import (BANDS, CHINESE, ChineseParams, GermanParams, SNCFParams,
                                                      chinese_psd, spectrum_psd, spectrum_variance)

CASES = [("german", "low"), ("german", "high"), ("chinese", None), ("sncf", "good"), ("sncf", "poor")]
SCHEMA = {"german": GermanParams, "chinese": ChineseParams, "sncf": SNCFParams}


def params(model, level, **kw):
    raw = {"model": model, **kw}
    if level:
        raw["level"] = level
    return SCHEMA[model].model_validate(raw)


@pytest.mark.parametrize("model,level", CASES)
def test_closed_form_variance_equals_integral_of_psd(model, level):
    lo, hi = BANDS[model]
    brk = [2 * np.pi * f for f in CHINESE["breaks"]] if model == "chinese" else None
    num = quad(lambda w: spectrum_psd(model, w, level), 2 * np.pi / hi, 2 * np.pi / lo, points=brk, limit=200)[0]
    assert spectrum_variance(model, lo, hi, level) == pytest.approx(num, rel=1e-7)


def test_chinese_conversion_from_the_standard_units():
    # TB/T 3352 in its own units: S_f = A/f^n [mm^2/(1/m)], f [1/m]. Variance in mm^2 over 2-200 m.
    def s_f(f):
        i = int(np.searchsorted(CHINESE["breaks"], f, side="right"))
        return CHINESE["A"][i] / f ** CHINESE["n"][i]
    var_mm2 = quad(s_f, 0.005, 0.5, points=CHINESE["breaks"], limit=200)[0]
    assert spectrum_variance("chinese", 2.0, 200.0) == pytest.approx(var_mm2 * 1e-6, rel=1e-7)
    # pointwise: S(Omega) dOmega = S_f df with Omega = 2 pi f
    f = 0.1
    assert chinese_psd(2 * np.pi * f) * 2 * np.pi == pytest.approx(1e-6 * s_f(f), rel=1e-12)


def test_chinese_branches_meet_at_the_breaks():
    for f in CHINESE["breaks"]:
        below, above = chinese_psd(2 * np.pi * f * (1 - 1e-9)), chinese_psd(2 * np.pi * f * (1 + 1e-9))
        assert above == pytest.approx(below, rel=0.005)


def test_sncf_conversion_from_cycles_per_metre():
    A, n0 = 0.509 * 308e-6, 0.0489                     # m^2/(1/m), 1/m (TTB-2D)
    var = quad(lambda n: A / (1 + n / n0) ** 3, 1 / 40, 1 / 2)[0]
    assert spectrum_variance("sncf", 2.0, 40.0, "good") == pytest.approx(var, rel=1e-9)
    assert np.sqrt(var) == pytest.approx(1.284e-3, rel=1e-3)


def test_german_psd_form_and_constants():
    # S = A_v wc^2/((w^2+wr^2)(w^2+wc^2)): at w = wc, S = A_v/(2 (wc^2 + wr^2))
    wc, wr = 0.8246, 0.0206
    assert spectrum_psd("german", wc, "low") == pytest.approx(4.032e-7 / (2 * (wc**2 + wr**2)), rel=1e-12)
    assert spectrum_psd("german", wc, "high") / spectrum_psd("german", wc, "low") == pytest.approx(1.080 / 0.4032)


def _samples(p, n_seeds, length, h):
    x = np.arange(0.0, length, h)
    for seed in range(n_seeds):
        prof = p.model_copy(update={"seed": seed}).sample()
        yield prof.sampled(0.0, length, points_per_wavelength=8)(x)


@pytest.mark.parametrize("model,level", CASES)
def test_sample_band_variance_and_welch_psd_over_200_seeds(model, level):
    p = params(model, level, n_harmonics=1024)
    lam_min, lam_max = p.wavelength_min, p.wavelength_max
    length, h = 8 * lam_max, lam_min / 4
    target = p.variance()
    ms, psds = [], []
    for r in _samples(p, 200, length, h):
        ms.append(np.mean(r**2))
        f, s = welch(r, fs=1 / h, nperseg=int(2 * lam_max / h), detrend=False)
        psds.append(s)
    ms = np.array(ms)
    # mean square over 200 seeds against integral S dOmega (sampling error: std/sqrt(200) ~ 1 %)
    assert ms.mean() == pytest.approx(target, rel=0.03)
    assert abs(ms.mean() - target) < 4 * ms.std() / np.sqrt(ms.size) + 0.002 * target
    # Welch PSD (one-sided, per cycle/m) -> per rad/m, compared in the band's interior
    s_om = np.mean(psds, axis=0) / (2 * np.pi)
    om = 2 * np.pi * f
    inner = (f > 2 / lam_max) & (f < 0.7 / lam_min)
    ratio = s_om[inner] / p.psd(om[inner])
    assert np.median(ratio) == pytest.approx(1.0, abs=0.05)
    assert np.all(np.abs(ratio - 1) < 0.25)


@pytest.mark.parametrize("model,key,value", [("german", "wavelength_min", 0.4), ("german", "wavelength_max", 300.0),
                                             ("chinese", "wavelength_min", 1.5), ("chinese", "wavelength_max", 250.0),
                                             ("sncf", "wavelength_min", 1.0), ("sncf", "wavelength_max", 50.0)])
def test_band_outside_the_valid_range_names_the_key(model, key, value):
    with pytest.raises(ValidationError, match=f"@{key}:.*valid band"):
        SCHEMA[model].model_validate({"model": model, key: value})


def test_bad_level_and_unknown_key_rejected():
    with pytest.raises(ValidationError, match="level"):
        GermanParams.model_validate({"model": "german", "level": "medium"})
    with pytest.raises(ValidationError, match="grade"):
        SNCFParams.model_validate({"model": "sncf", "grade": 3})


def test_seed_reproducible_and_source_is_a_track_source():
    p = params("german", "low", seed=7)
    a, b = build_source(p), build_source(p)
    x = np.linspace(0, 100, 11)
    assert a.kind == "track" and np.array_equal(a(x), b(x))
    assert not np.array_equal(a(x), build_source(p.model_copy(update={"seed": 8}))(x))
    faded = build_source(p, x_start=10.0)                    # 5 m half-cosine fade from x_start
    assert faded(np.array([5.0, 10.0])).tolist() == [0.0, 0.0]
    assert np.array_equal(faded(x[2:]), a(x[2:]))               # x >= 20 m: past the fade
    fast = a.sampled(0.0, 100.0)
    assert np.allclose(fast(x), a(x), atol=1e-4 * np.sqrt(p.variance()))


@pytest.mark.parametrize("model,level", CASES)
def test_harmonic_powers_sum_to_the_band_variance(model, level):
    # the mean square over one full period of the sum (2 pi/dOmega) is sum a_k^2/2: the midpoint rule
    p = params(model, level)
    prof = p.sample()
    assert np.sum(prof.amplitudes**2) / 2 == pytest.approx(p.variance(), rel=0.005)
    assert prof.wavenumbers.min() > 2 * np.pi / p.wavelength_max and prof.wavenumbers.max() < 2 * np.pi / p.wavelength_min
