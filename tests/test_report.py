"""The assessment report and the band table: contents, physics of the levels, and a real browser."""

import base64
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import typer
from typer.testing import CliRunner

import metrovib
from metrovib import assess
from metrovib.excitation import roughness
from metrovib.assess import assessment as report
from metrovib.assess.metrics import record_band_levels
from metrovib.cli import assess_commands as cli_assess
from metrovib.excitation.irregularity import build_irregularity, fra_psd

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
CONTRACT = ["probe", "band_centre_hz", "acceleration_level_db", "vlz_weighted_db"]
N_BANDS = 25                                     # 1 ... 250 Hz
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="module")
def app():
    a = typer.Typer()
    a.command()(cli_assess.report)
    a.command()(cli_assess.spectra)
    return a


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """examples/paper_40ms.toml with the wheel stopped at 70 m: 1.6 s, the probes at 60 m passed."""
    case = metrovib.load_case(EXAMPLES / "paper_40ms.toml").updated({"run.x_end": 70.0})
    path = tmp_path_factory.mktemp("run") / "short.nc"
    metrovib.simulate(case).save(path)
    return path


@pytest.fixture(scope="module")
def html_file(app, short_run):
    out = short_run.with_name("report.html")
    res = CliRunner().invoke(app, ["report", str(short_run), "-o", str(out)])
    assert res.exit_code == 0, res.output
    return out


def _images(text):
    return re.findall(r'<img alt="Figure (\d+)" src="data:image/png;base64,([^"]+)"', text)


def test_report_is_self_contained_with_every_figure(html_file):
    text = html_file.read_text(encoding="utf-8")
    imgs = _images(text)
    assert [int(n) for n, _ in imgs] == list(range(1, 9))     # irregularity ... forces
    for _, b64 in imgs:
        png = base64.b64decode(b64)
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    assert text.count("<img") == len(imgs)
    assert not re.search(r'(src|href)="(https?:|//|file:)', text)  # nothing fetched from outside
    assert "<script" not in text and "<link" not in text
    for heading in ("Summary", "Case", "Excitation", "Response at the probes", "Vibration levels",
                    "receptance and resonances", "Forces into the structure", "Method and references"):
        assert heading in text
    for key in ("VLz,max", "FTA", "GB 10070", "P2", "One-third-octave acceleration levels"):
        assert key in text


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (apt-get install -y chromium)")
def test_report_opens_in_headless_chromium(html_file, tmp_path):
    """Every figure decodes in a real browser; a screenshot is taken of the whole page."""
    probe = ("<script>window.onload=function(){var im=[...document.images];"
             "var ok=im.filter(i=>i.complete&&i.naturalWidth>300).length;"
             "document.title='IMAGES '+ok+'/'+im.length;};</script>")
    checked = tmp_path / "checked.html"
    checked.write_text(html_file.read_text(encoding="utf-8").replace("</body>", probe + "</body>"),
                       encoding="utf-8")
    flags = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
             "--no-first-run", "--disable-background-networking", "--disable-component-update",
             "--disable-sync", f"--user-data-dir={tempfile.mkdtemp(dir=tmp_path)}"]
    dom = subprocess.run(flags + ["--virtual-time-budget=5000", "--dump-dom", checked.as_uri()],
                         capture_output=True, text=True, timeout=120)
    assert dom.returncode == 0, dom.stderr[-2000:]
    assert "<title>IMAGES 8/8</title>" in dom.stdout
    assert "Uncaught" not in dom.stderr
    shot = tmp_path / "report.png"
    run = subprocess.run(flags + ["--hide-scrollbars", f"--screenshot={shot}", "--window-size=1200,6000",
                                  html_file.as_uri()], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0 and shot.stat().st_size > 50_000, run.stderr[-2000:]


def test_spectra_csv_has_the_contract_columns(app, short_run, tmp_path):
    out = tmp_path / "bands.csv"
    res = CliRunner().invoke(app, ["spectra", str(short_run), "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert "VLz,max" in res.output and "1.25" in res.output
    df = pd.read_csv(out)
    assert list(df.columns) == CONTRACT
    assert len(df) == 3 * N_BANDS and sorted(df["probe"].unique()) == [0, 1, 2]
    ds = metrovib.open_result(short_run)
    for i in range(3):
        rows = df[df.probe == i]
        lev = record_band_levels(ds["acceleration"].values[:, i], 1e4)
        np.testing.assert_allclose(rows["acceleration_level_db"], lev.level_db, atol=2e-3)
        np.testing.assert_allclose(rows["band_centre_hz"], lev.centres_nominal)
        z = rows[rows.band_centre_hz <= 80]
        np.testing.assert_allclose(z["vlz_weighted_db"] - z["acceleration_level_db"],
                                   assess.z_weighting_db(z["band_centre_hz"].values), atol=2e-3)
        assert rows[rows.band_centre_hz > 80]["vlz_weighted_db"].isna().all()


def test_report_of_a_case_file_is_one_command(app, tmp_path):
    case = metrovib.load_case(EXAMPLES / "paper_40ms.toml").updated(
        {"run.x_end": 30.0, "output.probes": [{"layer": "slab", "x": 20.0}]})
    toml = tmp_path / "short.toml"
    toml.write_text(case.to_toml(), encoding="utf-8")
    out = tmp_path / "r.html"
    res = CliRunner().invoke(app, ["report", str(toml), "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert len(_images(out.read_text(encoding="utf-8"))) == 8


def test_cli_rejects_bad_input(app, tmp_path, short_run):
    res = CliRunner().invoke(app, ["report", str(tmp_path / "missing.nc")])
    assert res.exit_code == 2 and "does not exist" in res.output
    res = CliRunner().invoke(app, ["spectra", str(short_run), "-o", str(tmp_path / "x.txt")])
    assert res.exit_code == 2 and ".csv" in res.output


# ---------------------------------------------------------------- physics of the levels
FS = 2000.0


def test_short_record_levels_keep_parseval_and_put_a_tone_in_its_band():
    """1.5 s is shorter than the 4.3 s the 1 Hz band needs: the record (continued evenly, no leakage of
    its ends) is continued further and rescaled. The kinks of the sines at the joins of the even
    extension put 0.1 % of the energy outside the 1-250 Hz bands."""
    t = np.arange(int(1.5 * FS)) / FS
    x = 0.3 * np.sin(2 * np.pi * 38.0 * t) + 0.1 * np.sin(2 * np.pi * 6.0 * t)
    res = record_band_levels(x, FS)
    assert np.sum(res.rms ** 2) == pytest.approx(np.mean(x ** 2), rel=2e-3)
    k40 = list(res.centres_nominal).index(40.0)
    assert res.level_db[k40] == pytest.approx(20 * np.log10(0.3 / np.sqrt(2) / 1e-6), abs=0.15)
    assert int(np.argmax(res.level_db)) == k40


def test_probe_levels_agree_with_the_spectra_module_on_long_records():
    rng = np.random.default_rng(7)
    n = int(6 * FS)
    x = np.convolve(rng.standard_normal(n), np.ones(5) / 5, mode="same")
    ref = assess.third_octave_levels(x, FS, extension="even")
    res = record_band_levels(x, FS)
    np.testing.assert_allclose(res.level_db, ref.level_db, atol=1e-9)   # no padding needed


# ---------------------------------------------------------------- irregularity PSD
def test_profile_psd_of_a_long_fra_sample_matches_the_target():
    case = metrovib.load_case(EXAMPLES / "paper_40ms.toml")
    prof = build_irregularity(case.irregularity, -1e9)          # no fade on this stretch
    x = np.arange(0.0, 1600.0, 0.1)
    om, s = report.profile_psd(x, prof(x), nperseg=4096)
    edges = [0.3, 0.6, 1.2, 2.4, 4.0]                  # ~octaves inside the FRA band [rad/m]
    for lo, hi in zip(edges[:-1], edges[1:]):
        b = (om >= lo) & (om < hi)
        ratio = np.sum(s[b]) / np.sum(fra_psd(om[b], 6))  # band variance, sample / target
        assert ratio == pytest.approx(1.0, abs=0.3), (lo, hi, ratio)
    wrong = s / (2 * np.pi)                            # the cycles/m pitfall would be caught
    b = (om >= 0.3) & (om < 2.4)
    assert abs(np.sum(wrong[b]) / np.sum(fra_psd(om[b], 6)) - 1) > 0.5


def test_report_psd_of_the_profile_under_the_wheel_matches_the_target(short_run):
    a = report.assess(metrovib.open_result(short_run))
    pr = a.profile
    band = (pr["omega"] > 0.6) & (pr["omega"] < 3.8)            # resolved by the short record
    log_ratio = np.log(pr["psd"][band] / pr["target"][band])
    assert abs(np.mean(log_ratio)) < np.log(1.6)
    assert np.all(np.isnan(pr["target"][pr["omega"] > 2 * np.pi / 1.524 * 1.01]))


def test_the_target_of_a_table_roughness_is_its_band_and_the_report_of_such_a_run_is_written(app, tmp_path):
    """The report's target PSD of a CNOSSOS-EU roughness with FRA above: the table within its
    wavelength band, FRA within its own, NaN elsewhere (the table holds 0.0008-2 m only: the report
    must not ask it for wavelengths outside; it raised for the 0.04-1.524 m band of the Delhi
    examples). A 0.3 s run of such a case with wheel roughness gives its HTML report."""
    from metrovib.assess.assessment import target_psd
    from metrovib.excitation.roughness import roughness_psd

    case = metrovib.load_case(EXAMPLES / "paper_40ms.toml").to_dict()
    case["irregularity"] = [
        {"model": "roughness", "spectrum": "cnossos_average_network", "wavelength_min": 0.04,
         "wavelength_max": 1.524, "fra_grade": 6, "seed": 1},
        {"model": "wheel_roughness", "spectrum": "cast_iron", "seed": 2, "wavelength_min": 0.04}]
    case = metrovib.case_from_dict(case)
    om = np.geomspace(0.01, 1e4, 400)                         # 0.6 mm to 630 m
    t = target_psd(case.irregularities[0], om)
    rough = (om > 2 * np.pi / 1.524) & (om <= 2 * np.pi / 0.04)
    np.testing.assert_allclose(t[rough], roughness_psd(om[rough], "cnossos_average_network", 0.0))
    fra = (om >= 2 * np.pi / 120.0) & (om < 2 * np.pi / 1.524)
    np.testing.assert_allclose(t[fra], fra_psd(om[fra], 6))
    assert np.all(np.isnan(t[om > 2 * np.pi / 0.04])) and np.all(np.isnan(t[om < 2 * np.pi / 120.0]))
    short = case.updated({"run.x_end": case.run.x_start + 0.3 * case.run.speed})
    path = tmp_path / "rough.nc"
    metrovib.simulate(short).save(path)
    res = CliRunner().invoke(app, ["report", str(path), "-o", str(tmp_path / "rough.html")])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "rough.html").stat().st_size > 10_000


def test_roughness_model_reproduces_its_band_levels():
    """A sample of the ``roughness`` model has the ISO 3095 limit levels (+ offset) in its bands."""
    p = roughness.RoughnessParams(offset_db=5.0, fra_grade=0, fade_in=0.0, wavelength_min=0.02,
                                  n_harmonics=1500)
    prof = build_irregularity(p, 0.0)
    dx = 0.004
    x = np.arange(0.0, 120.0, dx)
    lev = assess.third_octave_levels(prof(x), 1 / dx, fmin=3.15, fmax=25.0, ref=1e-6)
    wavelengths = 1 / lev.centres_exact
    expected = np.interp(np.log(wavelengths), np.log(sorted(roughness.ISO3095_LIMIT_DB)),
                         [roughness.ISO3095_LIMIT_DB[k] for k in sorted(roughness.ISO3095_LIMIT_DB)]) + 5.0
    np.testing.assert_allclose(lev.level_db, expected, atol=1.0)
    assert "roughness" in metrovib.IRREGULARITIES


def test_case_table_shows_train_car_lists():
    """A train's list of cars is summarised in the case table (it used to crash the report)."""
    from metrovib.report.html import _value

    cars = [{"count": 6, "length": 22.42, "car": {"model": "full_car"}}]
    assert _value(cars) == "6 × full_car (22.42 m)"
    assert _value(1.25e6) == "1.25e+06"
