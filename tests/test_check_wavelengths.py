"""metrovib check: the wavelengths lambda = v / f that feed the assessment bands, and the bands no spectrum covers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import metrovib
from metrovib.assess.bands import third_octave_centres
from metrovib.cli import app
from metrovib.excitation import SCHEMAS, build_source
from metrovib.excitation.coverage import band_coverage, source_wavelengths
from metrovib.excitation.roughness import RoughnessParams
from metrovib.excitation.irregularity_params import FRAParams, NoIrregularityParams

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
ROUGH = {"roughness": ((1.524, 120.0), (0.05, 1.524))}


def test_each_band_is_fed_by_the_wavelengths_v_over_f_between_its_edges():
    nominal, exact = third_octave_centres(4.0, 250.0)
    assert nominal[0] == 4.0 and nominal[-1] == 250.0 and nominal.size == 19
    rows = band_coverage(12.5, nominal, exact, ROUGH)
    for r, fc in zip(rows, exact):
        assert r.shortest == pytest.approx(12.5 / (fc * 10**0.05), rel=1e-12)
        assert r.longest == pytest.approx(12.5 / (fc / 10**0.05), rel=1e-12)
    r40 = rows[list(nominal).index(40.0)]
    assert (round(r40.shortest, 4), round(r40.longest, 4)) == (0.2798, 0.3523)   # 45 km/h: 0.28-0.35 m
    assert [r.covered for r in rows[:-1]] == ["yes"] * 18 and rows[-1].covered == "partly"
    (gap,) = rows[-1].missing                                        # 250 Hz needs 0.0444-0.0561 m
    assert gap == pytest.approx((12.5 / (exact[-1] * 10**0.05), 0.05))
    assert rows[list(nominal).index(8.0)].keys == ("roughness",)
    twice = band_coverage(25.0, nominal, exact, ROUGH)               # twice the speed, twice the wavelengths
    assert np.allclose([r.shortest for r in twice], [2 * r.shortest for r in rows])


def test_gaps_between_sources_and_bands_no_source_reaches():
    nominal, exact = third_octave_centres(4.0, 250.0)
    rows = band_coverage(12.5, nominal, exact, {"a": ((0.1, 0.3),), "b": ((0.32, 2.0),)})
    r40 = rows[list(nominal).index(40.0)]
    assert r40.covered == "partly" and r40.keys == ("a", "b") and r40.missing == ((0.3, 0.32),)
    low, high = rows[0], rows[-1]                                     # 4 Hz: 2.8-3.5 m; 250 Hz: 0.044-0.056 m
    assert low.covered == high.covered == "no" and low.keys == () and low.missing == ((low.shortest, low.longest),)


def test_wavelength_ranges_of_the_sources(tmp_path):
    assert source_wavelengths(RoughnessParams()) == ((1.524, 120.0), (0.05, 1.524))
    assert source_wavelengths(RoughnessParams(fra_grade=0, wavelength_max=0.4)) == ((0.05, 0.4),)
    assert source_wavelengths(FRAParams(wavelength_max=30.0)) == ((1.524, 30.0),)
    assert source_wavelengths(NoIrregularityParams()) == ()
    joint = SCHEMAS["dipped_joint"].model_validate({"model": "dipped_joint", "x": 5.0, "depth": 2e-3, "length": 1.0})
    assert source_wavelengths(joint, build_source(joint)) is None                # broadband: not a range
    wheel = SCHEMAS["wheel_roughness"].model_validate({"model": "wheel_roughness", "spectrum": "disc"})
    src = build_source(wheel, wheel_radius=0.43)
    c = 2 * np.pi * 0.43                                             # carried: C / n for n = 2 .. 54
    ((lo, hi),) = source_wavelengths(wheel, src)
    assert (lo, hi) == pytest.approx((c / 54, c / 2))
    (tmp_path / "r.csv").write_text("wavelength_m,level_db\n0.1,3.0\n0.08,1.0\n")
    rf = SCHEMAS["roughness_file"].model_validate({"model": "roughness_file", "file": "r.csv"})
    ((lo, hi),) = source_wavelengths(rf, base_dir=tmp_path)          # the table's span, exact band edges
    assert (lo, hi) == pytest.approx((10 ** -1.1 / 10**0.05, 10 ** -1.0 * 10**0.05))


def _check(tmp_path, changes):
    case = metrovib.load_case(EXAMPLES / "paper_40ms.toml").updated({"run.x_end": 5.4, **changes})
    path = tmp_path / "case.toml"
    path.write_text(case.to_toml(), encoding="utf-8")
    res = CliRunner().invoke(app, ["check", str(path)])
    assert res.exit_code == 0, res.output
    return " ".join(res.stdout.split())


def test_check_prints_the_wavelength_table_and_warns_where_no_spectrum_reaches(tmp_path):
    """The paper case at 40 m/s has FRA only (1.524-120 m): it feeds the bands below 40 / 1.524 =
    26 Hz; the 25 Hz band partly, 31.5-250 Hz not at all. FRA + roughness (0.05-1.524 m) covers them."""
    text = _check(tmp_path, {})
    assert "wavelengths feeding the assessment bands at 40 m/s (lambda = v / f)" in text
    assert "40 35.5-44.7 0.895-1.13 no -" in text and "4 3.55-4.47 8.95-11.3 yes fra" in text
    assert "warning: at 40 m/s 11 assessment band(s) need wavelengths outside every excitation spectrum's range" in text
    assert "25 Hz: 1.42-1.52 m; 31.5 Hz: 1.13-1.42 m" in text and "250 Hz: 0.142-0.179 m)" in text
    text = _check(tmp_path, {"irregularity": {"model": "roughness", "fra_grade": 6}})
    assert "40 35.5-44.7 0.895-1.13 yes roughness" in text
    assert "assessment band(s) need wavelengths" not in text


def test_a_random_wheel_roughness_is_not_held_to_the_rail_elements_of_a_local_defect():
    """A cast-iron wheel roughness down to 0.04 m (312 Hz at 12.5 m/s) asks no finer rail mesh (a
    random spectrum, like the rail roughness: the rail's bending waves at that frequency, metres
    long, are what the mesh resolves), but it still asks 20 time steps per shortest wavelength."""
    from metrovib.excitation import defect_resolution
    from metrovib.excitation.wheel_roughness import WheelRoughnessParams

    src = build_source(WheelRoughnessParams(model="wheel_roughness", spectrum="cast_iron", wavelength_min=0.04),
                       wheel_radius=0.43)
    assert src.feature_length == pytest.approx(0.04, rel=0.02) and src.random_spectrum
    assert defect_resolution(src, 12.5, 1e-4, 0.3) == []
    coarse = defect_resolution(src, 12.5, 4e-4, 0.3)             # 0.04 m in 8 steps of 5 mm
    assert [w.what for w in coarse] == ["dt"]
