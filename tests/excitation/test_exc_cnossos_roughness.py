"""Rail roughness from the CNOSSOS-EU table: the data as printed, band levels of samples, the range."""

import numpy as np
import pytest

import metrovib
from metrovib import assess
from metrovib.errors import CaseError
from metrovib.excitation import roughness_tables as T
from metrovib.excitation.irregularity import build_irregularity
from metrovib.excitation.roughness import RoughnessParams

RAIL_SPECTRA = ["iso3095_limit", "cnossos_average_network"]


def test_tables_hold_the_printed_rows():
    """A few entries against the CNOSSOS-EU table as the assessment notes give it (35 bands each)."""
    assert len(T.CNOSSOS_WAVELENGTHS_MM) == 35 and T.CNOSSOS_WAVELENGTHS_MM[0] == 2000.0
    assert T.CNOSSOS_WAVELENGTHS_MM[7] == 400.0 and T.CNOSSOS_WAVELENGTHS_MM[-1] == 0.8
    assert T.WAVELENGTH_RANGE == (0.0008, 2.0)
    for rows in (T.RAIL_ROUGHNESS_DB, T.WHEEL_ROUGHNESS_DB):
        assert all(len(v) == 35 for v in rows.values())
    iso = T.RAIL_ROUGHNESS_DB["iso3095_limit"]
    assert iso[:8] == (17.1,) * 8 and iso[8:11] == (15.0, 13.0, 11.0) and iso[-2:] == (-14.0, -14.0)
    avg = T.RAIL_ROUGHNESS_DB["cnossos_average_network"]
    assert avg[:3] == (35.0, 31.0, 28.0) and avg[15] == 0.1 and avg[-3:] == (-19.0,) * 3
    cast, comp, disc = (T.WHEEL_ROUGHNESS_DB[k] for k in ("cast_iron", "composite", "disc"))
    assert cast[:11] == (2.2,) * 11 and cast[16] == 11.1 and cast[-5:] == (3.1,) * 5
    assert comp[:14] == (-4.0,) * 14 and comp[27] == -3.7 and comp[-5:] == (-2.5,) * 5
    assert disc[:9] == (-5.9,) * 9 and disc[9] == 2.3 and disc[-7:] == (-9.5,) * 7
    lam, lev = T.rail_table("cnossos_average_network")
    assert np.all(np.diff(lam) > 0) and lev[0] == -19.0 and lev[-1] == 35.0
    assert "2015/996" in T.SOURCE and "RailwayCnossosEU_2020.json" in T.SOURCE
    assert T.FTA_CONDITION_DB == {"worn or corrugated track": 10.0, "worn wheels or wheel flats": 10.0}


def _sample_levels(spectrum, wmin, wmax, dx, length, seeds, offset_db=0.0):
    """Mean over seeds of the sample's band levels [dB re 1 um] and the table's, in the bands strictly
    inside [wmin, wmax] (exact base-10 one-third octaves of the wavenumber in cycles/m)."""
    got = []
    for seed in seeds:
        p = RoughnessParams(spectrum=spectrum, fra_grade=0, fade_in=0.0, wavelength_min=wmin, wavelength_max=wmax,
                            n_harmonics=600, seed=seed, offset_db=offset_db)
        x = np.arange(0.0, length, dx)
        lev = assess.third_octave_levels(build_irregularity(p, 0.0)(x), 1 / dx, fmin=1.02 / wmax, fmax=0.98 / wmin,
                                         ref=1e-6)
        got.append(lev.level_db)
    k = np.round(-10 * np.log10(lev.centres_exact)).astype(int)           # band: centre 10^(k/10) m
    lam, table = T.rail_table(spectrum)
    expected = table[np.searchsorted(np.round(10 * np.log10(lam)).astype(int), k)] + offset_db
    inner = (lev.upper < 1 / wmin) & (lev.lower > 1 / wmax)
    return np.mean(got, axis=0)[inner], expected[inner]


@pytest.mark.parametrize("spectrum", RAIL_SPECTRA)
@pytest.mark.parametrize("wmin,wmax,dx,length", [(0.05, 2.0, 0.01, 300.0), (0.0008, 0.063, 2.5e-4, 4.0)],
                         ids=["2m-50mm", "63mm-0.8mm"])
def test_rail_samples_have_the_table_levels_in_every_band(spectrum, wmin, wmax, dx, length):
    """Band levels of long samples (mean of 3 seeds) within 0.6 dB of the table in every band inside the range.

    What is left: the log-log interpolation of the PSD between band centres, which misses a band's
    mean square by up to 0.27 dB where the table's slope changes (quadrature of the PSD), and the
    finite record (cross terms of harmonics closer than a bin, leakage across band edges).
    Measured max: iso3095_limit 0.30 / 0.29 dB, cnossos_average_network 0.29 / 0.38 dB (2 m-50 mm / 63-0.8 mm).
    """
    got, expected = _sample_levels(spectrum, wmin, wmax, dx, length, seeds=(1, 2, 3), offset_db=3.0)
    assert got.size >= 12
    assert np.max(np.abs(got - expected)) < 0.6, np.round(got - expected, 2)


@pytest.mark.parametrize("spectrum", RAIL_SPECTRA)
@pytest.mark.parametrize("key,value", [("wavelength_max", 3.0), ("wavelength_min", 5e-4)])
def test_a_band_outside_the_table_is_a_case_error_naming_the_key_and_the_range(spectrum, key, value):
    data = {"track": {"model": "beam", "length": 20.0, "element_length": 0.5,
                      "rail": {"E": 2.1e11, "I": 3.2e-5, "mass_per_length": 60.0},
                      "foundation": {"stiffness": 1e8, "damping": 4e4}},
            "vehicle": {"model": "moving_force", "force": 1e5}, "contact": {"model": "hertz", "wheel_radius": 0.43},
            "irregularity": {"model": "roughness", "spectrum": spectrum, key: value},
            "run": {"speed": 10.0, "dt": 1e-4, "x_start": 5.0, "x_end": 6.0}}
    with pytest.raises(CaseError) as info:
        metrovib.case_from_dict(data)
    assert len(info.value.messages) == 1
    text = str(info.value)
    assert f"irregularity.{key}: {value:g} m is outside the table" in text
    assert f"allowed: 0.0008 <= {key} <= 2 m" in text
    if key == "wavelength_max":
        assert "FRA" in text and "[[irregularity]]" in text


@pytest.mark.parametrize("spectrum", RAIL_SPECTRA)
def test_the_psd_is_not_extrapolated_beyond_the_table(spectrum):
    from metrovib.excitation.roughness import ISO3095_LIMIT_DB, band_level_psd, roughness_psd

    inside = roughness_psd(np.array([2 * np.pi / 1.9, 2 * np.pi / 0.001]), spectrum)
    assert np.all(np.isfinite(inside)) and np.all(inside > 0)
    for lam in (2.5, 5e-4):
        with pytest.raises(ValueError, match="outside"):
            roughness_psd(np.array([2 * np.pi / lam]), spectrum)
    # the ISO 3095 row is flat at 17.1 dB from 2 m to 0.4 m (no guessed slope beyond 0.4 m)
    lam = np.array([2.0, 1.524, 1.0, 0.63, 0.4])
    flat = roughness_psd(2 * np.pi / lam, "iso3095_limit") / band_level_psd(lam, 17.1)
    assert np.allclose(flat, 1.0, rtol=1e-12) and len(ISO3095_LIMIT_DB) == 35
