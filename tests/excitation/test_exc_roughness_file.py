"""Measured roughness from a CSV of one-third-octave band levels."""

import numpy as np
import pytest
from scipy.integrate import quad

from metrovib.errors import CaseError
from metrovib.excitation import RoughnessFileParams, build_source, read_roughness_table, table_psd
from metrovib.excitation.roughness_file import table_sample
from metrovib.excitation.roughness import ISO3095_LIMIT_DB, band_level_psd

# 0.4 m ... 0.01 m: 17 bands of the ISO 3095 limit, + 10 dB (an in-service rail)
BANDS = sorted((lam, lev + 10.0) for lam, lev in ISO3095_LIMIT_DB.items() if 0.01 <= lam <= 0.4)[::-1]


def write_csv(tmp_path, rows, header="wavelength_m,level_db", name="rough.csv"):
    path = tmp_path / name
    lines = ["# measured on track 2", header] + [",".join(str(v) for v in r) for r in rows]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def source(tmp_path, rows=BANDS, **kw):
    path = write_csv(tmp_path, rows)
    p = RoughnessFileParams.model_validate({"model": "roughness_file", "file": path.name, **kw})
    return build_source(p, base_dir=tmp_path)


def third_octave_levels(r, h, centres):
    """Band levels [dB re 1 um] of a sampled profile from its periodogram (one-sided, rad/m)."""
    n = r.size
    spec = np.fft.rfft(r)
    om = 2 * np.pi * np.fft.rfftfreq(n, h)
    power = 2 * np.abs(spec) ** 2 / n**2          # mean square per bin (one-sided)
    power[0] = 0.0
    out = []
    for lam in centres:
        oc = 2 * np.pi / 10 ** (np.round(10 * np.log10(lam)) / 10)      # exact base-10 band centre
        band = (om >= oc * 10**-0.05) & (om < oc * 10**0.05)
        out.append(10 * np.log10(power[band].sum() / 1e-12))
    return np.array(out)


def test_band_rms_of_samples_matches_the_file_levels(tmp_path):
    path = write_csv(tmp_path, BANDS)
    h, length = 0.003, 80.0                          # Nyquist wavelength 6 mm < 10 mm / 10^0.05
    x = np.arange(0.0, length, h)
    centres = np.array([b[0] for b in BANDS])
    levels = np.array([b[1] for b in BANDS])
    got = np.mean([third_octave_levels(build_source(RoughnessFileParams.model_validate(
        {"model": "roughness_file", "file": str(path), "seed": s, "n_harmonics": 340}))(x), h, centres)
        for s in range(3)], axis=0)
    # The harmonics carry each band's mean square exactly (test below); what is left is the finite
    # 80 m record: periodogram leakage across band edges and cross terms between harmonics closer
    # than a bin (0.079 rad/m), largest in the 0.4 m band (~45 bins). Measured max 0.10 dB; tolerance 0.2 dB, mean of 3 seeds.
    assert np.max(np.abs(got - levels)) < 0.2, np.round(got - levels, 2)


def test_source_kind_and_feature_length(tmp_path):
    write_csv(tmp_path, BANDS)
    src = build_source(RoughnessFileParams.model_validate({"model": "roughness_file", "file": "rough.csv"}),
                       base_dir=tmp_path)
    assert src.kind == "track" and src.feature_length == pytest.approx(0.01 / 10**0.05)


def test_psd_reproduces_each_band_mean_square(tmp_path):
    table = read_roughness_table(write_csv(tmp_path, BANDS))
    for lam, lev in BANDS:
        oc = 2 * np.pi / 10 ** (np.round(10 * np.log10(lam)) / 10)      # nominal 0.315 m -> 10^-0.5 m
        ms = quad(lambda w: table_psd(w, table), oc * 10**-0.05 * (1 + 1e-9), oc * 10**0.05 * (1 - 1e-9))[0]
        assert 10 * np.log10(ms / 1e-12) == pytest.approx(lev, abs=1e-6)
        # same dB convention as metrovib.excitation.roughness: at the centre S = band_level_psd * 0.2316/ln(10^0.1)
        assert table_psd(oc, table) == pytest.approx(band_level_psd(2 * np.pi / oc, lev) * 0.2316 / np.log(10**0.1), rel=1e-3)
    assert table_psd(2 * np.pi / 0.5, table) == 0.0         # beyond the longest band's edge (0.449 m)


def test_sample_mean_square_per_band_is_exact(tmp_path):
    table = read_roughness_table(write_csv(tmp_path, BANDS))
    prof = table_sample(table, 3, *table.span)
    for lam, lev in zip(table.wavelength, table.level_db):
        band = (prof.wavenumbers > 2 * np.pi / lam / 10**0.05) & (prof.wavenumbers < 2 * np.pi / lam * 10**0.05)
        assert power_in(prof, band) == pytest.approx((1e-6 * 10 ** (lev / 20)) ** 2, rel=1e-4)


def power_in(prof, band):
    return np.sum(0.5 * prof.amplitudes[band] ** 2)


def test_nominal_centres_snap_to_exact_third_octaves_and_gaps_are_rejected(tmp_path):
    table = read_roughness_table(write_csv(tmp_path, [(0.4, 1.0), (0.315, 2.0), (0.25, 3.0)]))
    assert np.allclose(table.wavelength, [10**-0.6, 10**-0.5, 10**-0.4])
    with pytest.raises(CaseError, match=r"line 4: band 0.25 m is not the one-third-octave band next to 0.4 m"):
        read_roughness_table(write_csv(tmp_path, [(0.4, 1.0), (0.25, 3.0)]))
    with pytest.raises(CaseError, match=r"line 3: 0.35 m is not a one-third-octave band centre"):
        read_roughness_table(write_csv(tmp_path, [(0.35, 1.0), (0.25, 3.0)]))


@pytest.mark.parametrize("rows,header,match", [
    ([(0.4, 17.1), (0.2, 11.0), (0.315, 15.0)], "wavelength_m,level_db", r"line 5: .*sorted"),
    ([(0.4, 17.1), (0.315, 15.0), (0.315, 14.0)], "wavelength_m,level_db", r"line 5: duplicate"),
    ([(0.4, 17.1), (0.315, "nan")], "wavelength_m,level_db", r"line 4: non-finite"),
    ([(0.4, 17.1), (0.315, "abc")], "wavelength_m,level_db", r"line 4: needs numbers"),
    ([(0.4, 17.1), (0.315, 15.0)], "wavelength,level_db", r"line 2: header lacks column\(s\) wavelength_m"),
    ([(0.4, 17.1), (0.315, 15.0)], "wavelength_m,L", r"line 2: header lacks column\(s\) level_db"),
    ([(-0.4, 17.1), (0.315, 15.0)], "wavelength_m,level_db", r"line 3: wavelength_m = -0.4"),
])
def test_bad_files_name_the_key_and_line(tmp_path, rows, header, match):
    write_csv(tmp_path, rows, header=header)
    p = RoughnessFileParams.model_validate({"model": "roughness_file", "file": "rough.csv"})
    with pytest.raises(CaseError, match=r"^irregularity\.file: rough\.csv: " + match) as e:
        build_source(p, base_dir=tmp_path)
    assert e.value.key == "irregularity.file"


def test_missing_file_and_custom_prefix(tmp_path):
    p = RoughnessFileParams.model_validate({"model": "roughness_file", "file": "nope.csv"})
    with pytest.raises(CaseError, match=r"excitation\[1\]\.file: .*does not exist"):
        build_source(p, base_dir=tmp_path, prefix="excitation[1]")
