"""The command line (run / check / plot) and the result files it writes: the public contract of
``docs/case-format.md`` (variables, dimensions, units, attributes), exit statuses, and that
a failed or bad run leaves no file behind."""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

import metrovib
from metrovib.cli import app

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
METROVIB = Path(sys.executable).with_name("metrovib")
DT = 1e-4
N_STEPS = 100                                   # 5.0 .. 5.4 m at 40 m/s
P0 = (5975.0 + 875.0 + 900.0) * 9.81

#: the contract's table: variable -> (dims, units)
CONTRACT = {
    "time": (("time",), "s"),
    "wheel_position": (("time", "wheel"), "m"),
    "contact_force": (("time", "wheel"), "N"),
    "irregularity_at_wheel": (("time", "wheel"), "m"),
    "displacement": (("time", "probe"), "m"),
    "velocity": (("time", "probe"), "m/s"),
    "acceleration": (("time", "probe"), "m/s^2"),
    "probe_layer": (("probe",), None),
    "probe_x": (("probe",), "m"),
    "vehicle_displacement": (("time", "vehicle_dof"), "m"),
    "vehicle_acceleration": (("time", "vehicle_dof"), "m/s^2"),
}
PAPER_FIGURES = ["irregularity.png", "contact_force.png", "rail_deflection.png", "rail_acceleration.png"]
PROBES = [{"layer": "rail", "x": 5.2}, {"layer": "slab", "x": 5.2}, {"layer": "base", "x": 5.2}]


def flat(text: str) -> str:
    """Console text with rich's line wrapping (at spaces) undone."""
    return " ".join(text.split())


def nows(text: str) -> str:
    """Console text without any whitespace (rich also breaks long paths mid-name)."""
    return "".join(text.split())


def write_case(path: Path, changes: dict | None = None) -> Path:
    """A 100-step variant of the 40 m/s paper case, written as a case file."""
    case = metrovib.load_case(EXAMPLES / "paper_40ms.toml").updated(
        {"run.x_end": 5.0 + N_STEPS * 40.0 * DT, "output.probes": PROBES, **(changes or {})})
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(case.to_toml(), encoding="utf-8")
    return path


def invoke(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    """One CLI run of the small case: (case file, output folder, CliRunner result)."""
    d = tmp_path_factory.mktemp("run")
    case_file = write_case(d / "case.toml")
    out = d / "out"
    res = invoke("run", case_file, "-o", out / "small.nc", "-q")
    return case_file, out, res


# ------------------------------------------------------------------ run: files and contract
def test_run_succeeds_and_writes_exactly_nc_and_csv(small_run):
    _, out, res = small_run
    assert res.exit_code == 0, res.output
    assert sorted(p.name for p in out.iterdir()) == ["small.csv", "small.nc"]      # no temp files


def test_result_file_has_the_contract_variables_dims_and_units(small_run):
    case_file, out, _ = small_run
    ds = metrovib.open_result(out / "small.nc")
    for name, (dims, units) in CONTRACT.items():
        assert name in ds.variables, name
        assert ds[name].dims == dims, name
        if units is not None:
            assert ds[name].attrs["units"] == units, name
    for name in list(ds.data_vars) + ["time"]:
        assert ds[name].attrs.get("units") is not None, name
        assert ds[name].attrs.get("long_name"), name
    assert ds.sizes == {"time": N_STEPS + 1, "wheel": 1, "probe": 3, "vehicle_dof": 3}
    np.testing.assert_allclose(ds["time"].values, np.arange(N_STEPS + 1) * DT, rtol=1e-12, atol=0)
    np.testing.assert_allclose(ds["wheel_position"].values[:, 0], 5.0 + 40.0 * ds["time"].values, rtol=1e-12)
    assert [str(s) for s in ds["probe_layer"].values] == ["rail", "slab", "base"]
    np.testing.assert_array_equal(ds["probe_x"].values, [5.2, 5.2, 5.2])
    assert ds["contact_force"].values[0, 0] == pytest.approx(P0, rel=1e-9)
    assert np.all(ds["contact_force"].values > 0.9 * P0)
    assert np.all(ds["displacement"].values[:, 0] > 0)                         # rail under load, + down


def test_result_file_attributes_hold_the_version_counters_and_resolved_case(small_run):
    case_file, out, _ = small_run
    ds = metrovib.open_result(out / "small.nc")
    assert ds.attrs["metrovib_version"] == metrovib.__version__
    case = metrovib.load_case(case_file)
    assert metrovib.case_from_dict(tomllib.loads(ds.attrs["case"]), case_file.parent) == case
    assert ds.attrs["counter_n_steps"] == N_STEPS
    assert ds.attrs["counter_contact_iterations"] > 0
    assert ds.attrs["counter_liftoff_wheel_steps"] == 0
    assert ds.attrs["counter_contact_force_max"] == pytest.approx(ds["contact_force"].values.max(), rel=1e-12)


def test_index_coordinates_have_units_too(small_run):
    ds = metrovib.open_result(small_run[1] / "small.nc")
    for name in ds.variables:
        assert "units" in ds[name].attrs and "long_name" in ds[name].attrs, name


def test_csv_holds_the_same_series(small_run):
    _, out, _ = small_run
    ds = metrovib.open_result(out / "small.nc")
    df = pd.read_csv(out / "small.csv")
    assert len(df) == N_STEPS + 1
    for name, (dims, _) in CONTRACT.items():
        if dims[0] != "time":
            continue
        if name == "time":
            np.testing.assert_allclose(df["time"], ds["time"].values, rtol=1e-8)
            continue
        cols = [c for c in df.columns if c.startswith(name + "_")]
        assert len(cols) == ds.sizes[dims[1]], (name, cols)
        np.testing.assert_allclose(df[cols].to_numpy(), ds[name].values, rtol=1e-8, atol=1e-300)


def test_run_prints_a_summary(small_run):
    _, out, res = small_run
    text = flat(res.stdout)
    assert "static wheel load" in text and f"{P0 / 1e3:.3f} kN" in text              # 76.028 kN
    assert "peak contact force" in text and "minimum contact force" in text
    assert "rail @ 5.2 m: peak displacement" in text
    assert "wrote" in text and "small.nc" in nows(res.stdout) and "small.csv" in nows(res.stdout)


def test_run_with_csv_output_or_without_csv(tmp_path):
    case_file = write_case(tmp_path / "case.toml")
    res = invoke("run", case_file, "-o", tmp_path / "a" / "only.csv", "-q")
    assert res.exit_code == 0, res.output
    assert [p.name for p in (tmp_path / "a").iterdir()] == ["only.csv"]
    res = invoke("run", case_file, "-o", tmp_path / "b" / "only.nc", "--no-csv", "-q")
    assert res.exit_code == 0, res.output
    assert [p.name for p in (tmp_path / "b").iterdir()] == ["only.nc"]


def test_run_as_a_real_subprocess(tmp_path):
    case_file = write_case(tmp_path / "case.toml")
    out = tmp_path / "out" / "r.nc"
    proc = subprocess.run([str(METROVIB), "run", str(case_file), "-o", str(out), "-q"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert out.is_file() and out.with_suffix(".csv").is_file()
    assert "wrote" in proc.stdout
    ds = metrovib.open_result(out)
    assert ds.sizes["time"] == N_STEPS + 1
    proc = subprocess.run([str(METROVIB), "check", str(tmp_path / "missing.toml")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "does not exist" in flat(proc.stderr)


def test_every_keeps_every_nth_step(tmp_path):
    every_1 = metrovib.simulate(metrovib.load_case(write_case(tmp_path / "c1.toml", {"run.x_end": 5.42})))
    case_file = write_case(tmp_path / "c10.toml", {"run.x_end": 5.42, "output.every": 10})   # 105 steps
    res = invoke("run", case_file, "-o", tmp_path / "out" / "e.nc", "-q")
    assert res.exit_code == 0, res.output
    ds = metrovib.open_result(tmp_path / "out" / "e.nc")
    assert every_1.counters["n_steps"] == 105
    assert ds.sizes["time"] == 11                                              # steps 0, 10, ..., 100
    np.testing.assert_allclose(ds["time"].values, np.arange(11) * 10 * DT, rtol=1e-12)
    for name in ("contact_force", "displacement", "acceleration", "vehicle_acceleration", "wheel_position"):
        np.testing.assert_array_equal(ds[name].values, every_1[name][::10][:11], err_msg=name)
    assert ds.attrs["counter_n_steps"] == 105
    assert len(pd.read_csv(tmp_path / "out" / "e.csv")) == 11


# ------------------------------------------------------------------ check
def test_check_prints_the_resolved_case_and_model_size(tmp_path):
    case_file = write_case(tmp_path / "case.toml")
    res = invoke("check", case_file)
    assert res.exit_code == 0, res.output
    text = res.stdout
    assert "valid" in text
    # the resolved case, defaults included, parses back to the same case
    lines = text.splitlines()
    start = next(i for i, ln in enumerate(lines) if "resolved case" in ln and "─" in ln)
    stop = next(i for i, ln in enumerate(lines) if i > start and "model" in ln and "─" in ln)
    printed = tomllib.loads("\n".join(lines[start + 1:stop]))
    assert metrovib.case_from_dict(printed, tmp_path) == metrovib.load_case(case_file)
    assert printed["run"]["gravity"] == 9.81 and printed["contact"]["max_iterations"] == 200
    flat_text = flat(text)
    assert "track DOFs (free) │ 1200" in flat_text                          # 201 nodes x 3 layers x 2 - 6
    assert "200 x 0.6 m" in flat_text and "half bandwidth │ 9" in flat_text
    assert "3 / 1" in flat_text and f"{N_STEPS} of 0.0001 s" in flat_text
    assert "76.028 kN" in flat_text and "186.7 Hz" in flat_text                 # sqrt(k_H / m_w) / 2 pi
    assert "fewer than 20 steps per period" not in flat_text                   # 54 steps per period
    assert "one element per fastener bay" in flat_text                         # the track check (issue 10)


def test_check_warns_when_dt_is_too_large_for_the_contact_resonance(tmp_path):
    case_file = write_case(tmp_path / "case.toml", {"run.dt": 1e-3, "run.x_end": 9.0})
    res = invoke("check", case_file)
    assert res.exit_code == 0, res.output
    text = flat(res.stdout)
    assert "warning" in text and "fewer than 20 steps per period" in text
    assert "186.7 Hz" in text and "dt <= 0.000268 s" in text


# ------------------------------------------------------------------ plot
def test_plot_writes_the_paper_figures(small_run, tmp_path):
    _, out, _ = small_run
    figs = tmp_path / "figs"
    res = invoke("plot", out / "small.nc", "-o", figs)
    assert res.exit_code == 0, res.output
    for name in PAPER_FIGURES:
        data = (figs / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n", name
        assert len(data) > 5000, name                                            # not an empty canvas
        assert name in nows(res.stdout)


@pytest.mark.parametrize("content", [None, b"not a netcdf file"], ids=["missing", "garbage"])
def test_plot_of_a_bad_result_file_is_bad_input(tmp_path, content):
    path = tmp_path / "r.nc"
    if content is not None:
        path.write_bytes(content)
    res = invoke("plot", path, "-o", tmp_path / "figs")
    assert res.exit_code == 2
    assert "r.nc" in nows(res.stderr)
    assert not (tmp_path / "figs").exists() or not any((tmp_path / "figs").iterdir())


# ------------------------------------------------------------------ bad input: status 2, no file
BAD_CASES = {
    "negative-dt": ({"run.dt": -1e-4}, "run.dt"),
    "unknown-key": ({"run.sped": 1.0}, "run.sped"),
    "unknown-model": ({"vehicle.model": "hovercraft"}, "vehicle.model"),
    "probe-outside": ({"output.probes": [{"layer": "rail", "x": 130.0}]}, "output.probes"),
    "x-end-beyond": ({"run.x_end": 125.0}, "run.x_end"),
}


def write_raw_case(path: Path, changes: dict) -> Path:
    """Like write_case, but without validation (so the file may be invalid)."""
    import tomli_w

    from metrovib.case.config import set_dotted

    data = tomllib.loads(write_case(path).read_text())
    for k, v in changes.items():
        set_dotted(data, k, v)
    path.write_text(tomli_w.dumps(data))
    return path


@pytest.mark.parametrize("label", list(BAD_CASES))
def test_bad_case_exits_2_naming_the_key_and_writes_nothing(tmp_path, label):
    changes, key = BAD_CASES[label]
    case_file = write_raw_case(tmp_path / "case.toml", changes)
    out = tmp_path / "out"
    out.mkdir()
    res = invoke("run", case_file, "-o", out / "r.nc", "-q")
    assert res.exit_code == 2, res.output
    assert isinstance(res.exception, SystemExit)                    # handled, not a traceback
    err = flat(res.stderr)
    assert "invalid input" in err and key in err
    assert list(out.iterdir()) == []                                 # no result, no temp files
    check = invoke("check", case_file)
    assert check.exit_code == 2 and key in flat(check.stderr)


def test_invalid_toml_and_missing_case_file_exit_2(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[run\nspeed = 40\n")
    out = tmp_path / "out"
    out.mkdir()
    for case_file, words in ((bad, "not valid TOML"), (tmp_path / "nope.toml", "does not exist")):
        res = invoke("run", case_file, "-o", out / "r.nc", "-q")
        assert res.exit_code == 2 and words in flat(res.stderr)
    assert list(out.iterdir()) == []


@pytest.mark.parametrize("args, key", [(["-o", "{out}/r.txt"], "--output"),
                                       (["-o", "{out}/r.nc", "--engine", "gpu"], "--engine")])
def test_bad_options_exit_2(tmp_path, args, key):
    case_file = write_case(tmp_path / "case.toml")
    out = tmp_path / "out"
    out.mkdir()
    res = invoke("run", case_file, *[a.format(out=out) for a in args], "-q")
    assert res.exit_code == 2 and key in flat(res.stderr)
    assert list(out.iterdir()) == []


def test_bad_input_leaves_an_existing_result_unchanged(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "r.nc").write_bytes(b"previous result")
    case_file = write_raw_case(tmp_path / "case.toml", {"run.dt": 0.0})
    res = invoke("run", case_file, "-o", out / "r.nc", "-q")
    assert res.exit_code == 2
    assert (out / "r.nc").read_bytes() == b"previous result"
    assert sorted(p.name for p in out.iterdir()) == ["r.nc"]


# ------------------------------------------------------------------ failed run: status 1, no file
#: beta = 0.01 (nearly explicit): the rail's ~25,000 rad/s bending modes exceed the stability limit
#: omega dt < 1/sqrt(gamma/2 - beta) ~ 2.04 at dt = 1e-4 s and blow up by ~1e0.8 per step; the
#: state overflows at step 382 (x = 6.53 m).
UNSTABLE = {"run.newmark": {"beta": 0.01, "gamma": 0.5}, "run.x_end": 6.6}


def test_unstable_newmark_really_blows_up():
    case = metrovib.load_case(EXAMPLES / "paper_40ms.toml").updated({**UNSTABLE, "output.probes": PROBES})
    with pytest.raises(metrovib.SimulationError, match="non-finite at step 3[0-9][0-9]"):
        metrovib.simulate(case)
    # the same case with the average-acceleration rule is fine
    stable = metrovib.simulate(case.updated({"run.newmark": {"beta": 0.25, "gamma": 0.5}}))
    assert np.max(stable["contact_force"]) < 1.2 * P0


def run_unstable(tmp_path, *extra):
    case_file = write_case(tmp_path / "case.toml", UNSTABLE)
    out = tmp_path / "out"
    out.mkdir()
    (out / "old.nc").write_bytes(b"old")
    res = invoke("run", case_file, "-o", out / "r.nc", "-q", *extra)
    return res, out


def assert_failed_cleanly(res, out):
    assert res.exit_code == 1, res.output
    assert isinstance(res.exception, SystemExit), repr(res.exception)
    err = flat(res.stderr)
    assert "run failed" in err and "non-finite" in err and "dt" in err
    assert sorted(p.name for p in out.iterdir()) == ["old.nc"]           # nothing new, nothing touched
    assert (out / "old.nc").read_bytes() == b"old"


def test_non_finite_run_exits_1_and_writes_no_file(tmp_path):
    assert_failed_cleanly(*run_unstable(tmp_path))


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_non_finite_run_with_the_reference_engine_exits_1(tmp_path):
    assert_failed_cleanly(*run_unstable(tmp_path, "--engine", "reference"))


# ------------------------------------------------------------------ Result.save
@pytest.fixture(scope="module")
def small_result():
    case = metrovib.load_case(EXAMPLES / "paper_40ms.toml").updated({"run.x_end": 5.04, "output.probes": PROBES})
    return metrovib.simulate(case)


def test_save_and_open_round_trip(small_result, tmp_path):
    path = small_result.save(tmp_path / "r.nc")
    ds = metrovib.open_result(path)
    for name in ("contact_force", "displacement", "velocity", "acceleration", "vehicle_displacement"):
        np.testing.assert_array_equal(ds[name].values, small_result[name])
    np.testing.assert_array_equal(ds["time"].values, small_result.time)


def failing_writer(exc):
    def write(path, *args, **kwargs):
        Path(path).write_bytes(b"partial")                            # something, then the failure
        raise exc
    return write


@pytest.mark.parametrize("suffix, target", [(".nc", "metrovib.results.result.write_netcdf"),
                                            (".csv", "metrovib.results.result.write_csv")])
@pytest.mark.parametrize("exc", [OSError("disk full"), KeyboardInterrupt()], ids=["oserror", "interrupt"])
def test_save_is_atomic(small_result, tmp_path, monkeypatch, suffix, target, exc):
    monkeypatch.setattr(target, failing_writer(exc))
    path = tmp_path / f"r{suffix}"
    with pytest.raises(type(exc)):
        small_result.save(path)
    assert list(tmp_path.iterdir()) == []                             # target absent, no temp file
    path.write_bytes(b"previous")
    with pytest.raises(type(exc)):
        small_result.save(path)
    assert path.read_bytes() == b"previous"                            # target unchanged
    assert list(tmp_path.iterdir()) == [path]
    monkeypatch.undo()
    small_result.save(path)                                            # and a normal save replaces it
    assert path.read_bytes() != b"previous"


def test_save_rejects_an_unknown_suffix(small_result, tmp_path):
    with pytest.raises(ValueError, match=r"\.nc, \.csv"):
        small_result.save(tmp_path / "r.txt")
    assert list(tmp_path.iterdir()) == []


def test_saved_file_permissions_follow_the_umask(small_result, tmp_path):
    old = os.umask(0o022)
    try:
        path = small_result.save(tmp_path / "r.csv")
    finally:
        os.umask(old)
    assert path.stat().st_mode & 0o777 == 0o644
