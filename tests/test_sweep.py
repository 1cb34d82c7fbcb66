"""Sweeps: expansion and up-front validation, executor independence, kill and resume, failures,
statistics over seeds, plots (metrovib.sweep, metrovib.summary, metrovib.sweep_plot, cli_sweep)."""

import json
import os
import signal
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import typer
import xarray as xr
from typer.testing import CliRunner

import metrovib
from metrovib import ensemble as ensemble_module
from metrovib import sweep as ms
from metrovib.cli.sweep_commands import sweep as sweep_cmd, sweep_plot as sweep_plot_cmd
from metrovib.errors import CaseError
from metrovib.assess.metrics import case_metrics
from metrovib.sweep.tables import seed_statistics

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
BASE = (EXAMPLES / "paper_40ms.toml").as_posix()
# 1 m runs of the paper case with the irregularity at full amplitude from the start
SHORT = f'''base = "{BASE}"
[set]
"run.x_end" = 6.0
"irregularity.fade_in" = 0.0
"output.probes" = [ {{ layer = "rail", x = 5.5 }}, {{ layer = "slab", x = 5.5 }} ]
'''


#: an ensemble chunk that runs the multi-RHS kernel (simulate_ensemble runs smaller blocks with the
#: single-run kernel)
ENS = max(4, getattr(ensemble_module, "MIN_MULTI", 0))
#: one group of ENS + 2 seeds: a full chunk (the multi-RHS kernel) and a chunk of 2
SEEDS = SHORT + f'[axes]\n"irregularity.seed" = "1..{ENS + 2}"\n'


def write(tmp_path, text, name="sweep.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def cli():
    app = typer.Typer()
    app.command("sweep")(sweep_cmd)
    app.command("sweep-plot")(sweep_plot_cmd)
    return app


def case_files(out):
    return sorted(p.name for p in (Path(out) / "cases").iterdir())


# ---------------------------------------------------------------- expansion and validation
def test_ranges_product_order_and_case_values(tmp_path):
    sw = ms.load_sweep(write(tmp_path, SHORT + '''[axes]
"run.speed" = { start = 10.0, stop = 40.0, num = 4 }
"irregularity.grade" = [5, 6]
"irregularity.seed" = "1..200"
'''))
    assert sw.axes["run.speed"] == (10.0, 20.0, 30.0, 40.0)
    assert sw.axes["irregularity.seed"] == tuple(range(1, 201))
    assert len(sw.cases) == 4 * 2 * 200 and sw.dims == ("run.speed", "irregularity.grade", "irregularity.seed")
    c = sw.cases[200 * 2 * 2 + 200 + 6]          # last axis fastest
    assert c.values == {"run.speed": 30.0, "irregularity.grade": 6, "irregularity.seed": 7}
    assert c.grid == (2, 1, 6)
    assert (c.case.run.speed, c.case.irregularity.grade, c.case.irregularity.seed) == (30.0, 6, 7)
    assert c.case.run.x_end == 6.0 and c.case.irregularity.fade_in == 0.0      # [set] applied
    assert len({c.key for c in sw.cases}) == len(sw.cases)
    assert sw.over == "irregularity.seed" and sw.percentiles == (5.0, 50.0, 95.0)


def test_step_ranges_nested_keys_and_explicit_cases(tmp_path):
    sw = ms.load_sweep(write(tmp_path, SHORT + '''[axes]
track.pad.stiffness = { start = 3.0e7, stop = 9.0e7, step = 3.0e7 }
"run.dt" = { start = 0.1e-4, stop = 0.3e-4, step = 0.1e-4 }
[[cases]]
[[cases]]
"vehicle.primary_stiffness" = 8.0e5
"run.x_end" = 5.8
'''))
    assert sw.axes["track.pad.stiffness"] == (3.0e7, 6.0e7, 9.0e7)
    assert sw.axes["run.dt"] == (1e-5, 2e-5, 3e-5)          # tidied: no 3.0000000000000004e-05
    assert sw.dims == ("variant", "track.pad.stiffness", "run.dt") and len(sw.cases) == 18
    assert sw.columns == ("variant", "vehicle.primary_stiffness", "run.x_end", "track.pad.stiffness", "run.dt")
    first, last = sw.cases[0], sw.cases[-1]
    assert first.values["vehicle.primary_stiffness"] == 1.2e6 and first.values["run.x_end"] == 6.0  # resolved
    assert last.case.vehicle.primary_stiffness == 8.0e5 and last.case.run.x_end == 5.8   # overrides [set]
    assert last.grid == (1, 2, 2) and sw.over is None


def test_the_examples_expand():
    paper = ms.load_sweep(EXAMPLES / "sweep_paper.toml")
    assert len(paper.cases) == 400 and paper.over == "irregularity.seed"
    assert paper.axes["run.speed"] == (10.0, 20.0, 30.0, 40.0) and paper.axes["irregularity.grade"] == (5, 6)
    small = ms.load_sweep(EXAMPLES / "sweep_small.toml")
    assert len(small.cases) == 8 and all(c.case.run.x_end == 8.0 for c in small.cases)


@pytest.mark.parametrize("text, key, words", [
    ('[axes]\n"run.sped" = [10.0, 20.0]\n', "run.sped", ["unknown key", "speed", "2 cases"]),
    ('[axes]\n"run.speed" = [10.0, -5.0]\n', "run.speed", ["greater than 0", "-5.0", "case 1"]),
    ('[axes]\n"track.length" = [120.0, 5.4]\n', "run.x_end", ["beyond the track end", "case 1", "output.probes[0].x"]),
    ('[axes]\n"irregularity.seed" = "9..3"\n', "axes.irregularity.seed", ["empty"]),
    ('[axes]\n"irregularity.seed" = "1-3"\n', "axes.irregularity.seed", ["not an axis", "a..b"]),
    ('[axes]\n"run.speed" = []\n', "axes.run.speed", ["empty list"]),
    ('[axes]\n"run.speed" = [10.0, 10.0]\n', "axes.run.speed", ["appears twice"]),
    ('[axes]\n"run.speed" = [10, 10.0]\n', "cases", ["same resolved case"]),
    ('[axes]\n"run.x_end" = [5.5]\n', "run.x_end", ["both in [axes] and in [set]"]),
    ('bogus = 1\n', "bogus", ["unknown key", "axes"]),
    ('[statistics]\nover = "run.speed"\n', "statistics.over", ["not an axis"]),
    ('[axes]\n"run.speed.x" = [1]\n', "run.speed.x", ["is a value, not a table"]),
    ('[execution]\nensemble_size = 0\n', "execution.ensemble_size", ["integer >= 1"]),
    ('[execution]\nensembles = 4\n', "execution.ensembles", ["unknown key", "ensemble_size"]),
])
def test_invalid_sweeps_are_rejected_naming_the_key_before_anything_runs(tmp_path, text, key, words):
    path = write(tmp_path, SHORT + text if text.startswith("[") else text + SHORT)  # top-level keys first
    with pytest.raises(CaseError) as info:
        ms.load_sweep(path)
    assert info.value.key == key
    for w in words:
        assert w in str(info.value)
    res = CliRunner().invoke(cli(), ["sweep", str(path), "-o", str(tmp_path / "out"), "-w", "1"])
    assert res.exit_code == 2 and key in res.output
    assert not (tmp_path / "out").exists()


def test_a_bad_base_case_is_named(tmp_path):
    with pytest.raises(CaseError, match="base"):
        ms.load_sweep(write(tmp_path, 'base = "missing.toml"\n'))


# ---------------------------------------------------------------- executors
@pytest.fixture(scope="module")
def serial_small(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    rep = ms.run_sweep(ms.load_sweep(EXAMPLES / "sweep_small.toml"), out, ms.SerialBackend())
    assert rep.n_ok == 8 and rep.n_failed == 0 and rep.n_run == 8
    return out


def _same_sweep_output(a, b):
    for name in ("summary.csv", "statistics.csv"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    pd.testing.assert_frame_equal(pd.read_parquet(a / "summary.parquet"), pd.read_parquet(b / "summary.parquet"),
                                  check_exact=True)
    with xr.open_dataset(a / "summary.nc") as da, xr.open_dataset(b / "summary.nc") as db:
        xr.testing.assert_identical(da.load(), db.load())


@pytest.mark.parametrize("backend", ["processes", "dask"])
def test_process_pool_and_dask_give_the_serial_summary_bit_for_bit(serial_small, tmp_path, backend):
    b = ms.ProcessBackend(2) if backend == "processes" else ms.DaskBackend("local", 2)
    rep = ms.run_sweep(ms.load_sweep(EXAMPLES / "sweep_small.toml"), tmp_path, b)
    assert rep.n_ok == 8 and rep.n_run == 8 and rep.n_ensembles == 4     # ensembles on (the default)
    _same_sweep_output(serial_small, tmp_path)
    assert (pd.read_csv(tmp_path / "summary.csv")["ensemble_size"] == 2).all()


@pytest.fixture(scope="module")
def serial_ens(tmp_path_factory):
    root = tmp_path_factory.mktemp("ens")
    out = root / "out"
    rep = ms.run_sweep(ms.load_sweep(write(root, SEEDS)), out, ms.SerialBackend(), ensemble_size=ENS)
    assert rep.n_ok == ENS + 2 and rep.n_ensembles == 2
    return out        # its sweep file is out/../sweep.toml (the same source for every executor)


@pytest.mark.parametrize("backend", ["processes", "dask"])
def test_with_multi_rhs_ensembles_process_pool_and_dask_give_the_serial_summary_bit_for_bit(
        serial_ens, tmp_path, backend, request):
    # dask: the scheduler address of the session's cluster (tests/conftest.py; "local" is tested above)
    b = ms.ProcessBackend(2) if backend == "processes" else ms.DaskBackend(request.getfixturevalue("dask_scheduler"))
    rep = ms.run_sweep(ms.load_sweep(serial_ens.parent / "sweep.toml"), tmp_path / "out", b, ensemble_size=ENS)
    assert rep.n_ok == ENS + 2 and rep.n_units == 2
    _same_sweep_output(serial_ens, tmp_path / "out")
    assert list(pd.read_csv(tmp_path / "out" / "summary.csv")["ensemble_size"]) == [ENS] * ENS + [2, 2]


def test_summary_contents_are_physical(serial_small):
    df = pd.read_csv(serial_small / "summary.csv")
    assert len(df) == 8 and (df["status"] == "ok").all() and df["key"].is_unique
    for col in ("contact_force_max", "contact_force_min", "contact_force_std", "liftoff_fraction",
                "probe0_displacement_absmax", "probe1_acceleration_absmax", "run.speed", "irregularity.seed"):
        assert col in df.columns
    static = df["contact_force_static"]
    assert np.allclose(df["contact_force_mean"], static, rtol=0.05)         # dynamic part about averages out
    assert (df["contact_force_min"] < static).all() and (static < df["contact_force_max"]).all()
    assert df["probe0_vlz_max_db"].isna().all()          # 3 m runs: too short for the 1 Hz band (documented)
    assert df["probe0_vlz_db"].between(60.0, 160.0).all()   # ... but the whole-record level is there
    # the rougher class (FRA 5) and the higher speed give the larger dynamic force
    std = df.groupby(["run.speed", "irregularity.grade"])["contact_force_std"].mean()
    assert std[(40.0, 5)] > std[(40.0, 6)] and std[(40.0, 5)] > std[(20.0, 5)]
    with xr.open_dataset(serial_small / "summary.nc") as ds:
        assert ds["contact_force_max"].dims == ("run.speed", "irregularity.grade", "irregularity.seed")
        assert ds["contact_force_max"].attrs["units"] == "N"
        row = df.iloc[6]
        sel = {"run.speed": row["run.speed"], "irregularity.grade": row["irregularity.grade"],
               "irregularity.seed": row["irregularity.seed"]}
        assert float(ds["contact_force_max"].sel(sel)) == row["contact_force_max"]
        assert ds["contact_force_max_percentile"].dims == ("run.speed", "irregularity.grade", "percentile")


def test_a_done_sweep_is_skipped_and_keep_histories_fills_in(serial_small, tmp_path):
    import shutil

    out = tmp_path / "copy"
    shutil.copytree(serial_small, out)
    before = {p: p.stat().st_mtime_ns for p in (out / "cases").iterdir()}
    sw = ms.load_sweep(EXAMPLES / "sweep_small.toml")
    rep = ms.run_sweep(sw, out, ms.SerialBackend())
    assert rep.n_run == 0 and rep.n_skipped == 8
    assert {p: p.stat().st_mtime_ns for p in (out / "cases").iterdir()} == before
    small = ms.sweep_from_dict({"base": BASE, "set": {"run.x_end": 5.5}, "axes": {"irregularity.seed": [1, 2]}})
    ms.run_sweep(small, out, ms.SerialBackend(), accept_changes=True)         # another sweep, same folder
    rep = ms.run_sweep(small, out, ms.SerialBackend(), keep_histories=True)  # no histories yet: re-run
    assert rep.n_run == 2
    key = small.cases[1].key
    ds = metrovib.open_result(out / "histories" / f"{key}.nc")
    rec = json.loads((out / "cases" / f"{key}.json").read_text())
    assert float(ds["contact_force"].max()) <= rec["metrics"]["contact_force_max"]
    assert rec["metrics"]["probe0_acceleration_absmax"] == float(np.abs(ds["acceleration"][:, 0]).max())


# ---------------------------------------------------------------- kill and resume
def _killed_sweep_resumes_to_every_case_exactly_once(tmp_path, ensemble, workers):
    """A sweep in a subprocess with ``workers`` processes (1: in that process), chunks of
    ``ensemble`` seeds, killed with SIGKILL once 2 cases are done: nothing summarised yet.
    Returns the command's arguments (after ``python -m metrovib.cli.sweep_commands``), the sweep file and
    the output folder."""
    n = 3 * ENS if ensemble == ENS else 16
    text = SHORT.replace('"run.x_end" = 6.0', '"run.x_end" = 7.0') + \
        f'[axes]\n"run.speed" = [20.0]\n"irregularity.seed" = "1..{n}"\n'
    path = write(tmp_path, text)
    out = tmp_path / "killed"
    args = ["sweep", str(path), "-o", str(out), "-w", str(workers), "-q", "--ensemble", str(ensemble)]
    proc = subprocess.Popen([sys.executable, "-m", "metrovib.cli.sweep_commands", *args], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline and proc.poll() is None:
            done = list((out / "cases").glob("*.json")) if (out / "cases").is_dir() else []
            if len(done) >= 2:
                break
            time.sleep(0.02)
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)        # the sweep and its worker processes
        except ProcessLookupError:
            pass
        proc.wait()
    n_killed = len(list((out / "cases").glob("*.json")))
    assert 2 <= n_killed < n, "the sweep was not killed part way"
    assert not (out / "summary.csv").exists()
    return args, path, out


def _resumed_sweep_equals_a_clean_one(tmp_path, path, out, ensemble):
    sw = ms.load_sweep(path)
    assert case_files(out) == sorted(f"{c.key}.json" for c in sw.cases)    # every case once, no failures
    assert not list(out.rglob("*.part"))
    clean = tmp_path / "clean"
    ms.run_sweep(sw, clean, ms.SerialBackend(), ensemble_size=ensemble)
    assert set(pd.read_csv(clean / "summary.csv")["ensemble_size"]) == {ensemble}
    _same_sweep_output(clean, out)
    for c in sw.cases:
        a, b = (json.loads((d / "cases" / f"{c.key}.json").read_text()) for d in (out, clean))
        assert a["metrics"] == b["metrics"]


@pytest.mark.slow
@pytest.mark.parametrize("ensemble", [1, ENS])
def test_a_sweep_killed_with_sigkill_resumes_to_every_case_exactly_once(tmp_path, ensemble):
    """With ensembles (3 chunks of ENS seeds) the resumed sweep equals a clean serial one bit for
    bit too: every chunk is the same whatever was done before the kill."""
    args, path, out = _killed_sweep_resumes_to_every_case_exactly_once(tmp_path, ensemble, workers=2)
    res = subprocess.run([sys.executable, "-m", "metrovib.cli.sweep_commands", *args], capture_output=True, text=True,
                         timeout=300)
    assert res.returncode == 0, res.stderr
    _resumed_sweep_equals_a_clean_one(tmp_path, path, out, ensemble)


def test_a_sweep_in_one_process_killed_with_sigkill_resumes_to_every_case_exactly_once(tmp_path):
    """As above (slow: 2 worker processes, 1 and ENS seeds per chunk) with the sweep run in the
    killed process itself, in chunks of 2 seeds, and resumed by the same command in this process."""
    args, path, out = _killed_sweep_resumes_to_every_case_exactly_once(tmp_path, 2, workers=1)
    res = CliRunner().invoke(cli(), args)
    assert res.exit_code == 0, res.output
    _resumed_sweep_equals_a_clean_one(tmp_path, path, out, 2)


def _die_once(unit):
    """Top-level (picklable) unit function: the worker running case 1 kills itself, once."""
    flag = Path(os.environ["METROVIB_TEST_FLAG"])
    if any(t.index == 1 for t in unit.tasks) and not flag.exists():
        flag.write_text("died")
        os._exit(9)
    return ms.run_unit(unit)


@pytest.mark.parametrize("ensemble", [1, pytest.param(2, marks=pytest.mark.slow)])
def test_a_killed_worker_process_is_replaced_and_its_case_retried(tmp_path, monkeypatch, ensemble):
    monkeypatch.setenv("METROVIB_TEST_FLAG", str(tmp_path / "died.flag"))
    sw = ms.load_sweep(write(tmp_path, SHORT + '[axes]\n"irregularity.seed" = "1..4"\n'))
    rep = ms.run_sweep(sw, tmp_path / "out", ms.ProcessBackend(2, fn=_die_once), ensemble_size=ensemble)
    assert (tmp_path / "died.flag").exists()
    assert rep.n_ok == 4 and rep.n_failed == 0
    assert case_files(tmp_path / "out") == sorted(f"{c.key}.json" for c in sw.cases)


# ---------------------------------------------------------------- ensembles inside sweeps
def test_grouping_rule_sorts_seeds_and_cuts_fixed_chunks_whatever_is_done(tmp_path):
    sw = ms.load_sweep(write(tmp_path, SHORT + '[axes]\n"run.speed" = [20.0, 40.0]\n'
                                              '"irregularity.seed" = [5, 3, 9, 1, 7]\n'))
    def seeds(units):
        return [[t.values["irregularity.seed"] for t in u.tasks] for u in units]
    all_keys = [c.key for c in sw.cases]
    units = ms.plan_units(sw.cases, all_keys, 2)
    assert seeds(units) == [[1, 3], [5, 7], [9]] * 2                     # per speed: sorted, cut in 2s
    assert all(u.todo == {t.key for t in u.tasks} for u in units)
    assert {u.tasks[0].values["run.speed"] for u in units[:3]} == {20.0}
    # with some cases done the chunks stay the same; only the members to run are asked for
    by_seed = {(c.values["run.speed"], c.values["irregularity.seed"]): c.key for c in sw.cases}
    partial = ms.plan_units(sw.cases, [by_seed[20.0, 3], by_seed[40.0, 9]], 2)
    assert seeds(partial) == [[1, 3], [9]] and [u.todo for u in partial] == [{by_seed[20.0, 3]}, {by_seed[40.0, 9]}]
    assert seeds(ms.plan_units(sw.cases, all_keys, 1)) == [[c.values["irregularity.seed"]] for c in sw.cases]
    ref = ms.sweep_from_dict({"base": BASE, "set": {"run.x_end": 5.5, "run.engine": "reference"},
                              "axes": {"irregularity.seed": [1, 2]}})
    assert ms.group_key(ref.cases[0].case) is None and len(ms.plan_units(ref.cases, [c.key for c in ref.cases], 16)) == 2


def test_ensemble_sweep_metrics_equal_single_run_sweep_metrics_to_1e_9(serial_ens, tmp_path):
    """Not bit for bit: an ensemble member equals its single run only to rounding (~1e-11 here)."""
    sw = ms.load_sweep(serial_ens.parent / "sweep.toml")
    rep = ms.run_sweep(sw, tmp_path / "out", ms.SerialBackend(), ensemble_size=1)
    assert rep.n_ensembles == 0 and rep.n_units == ENS + 2
    single, ens = pd.read_csv(tmp_path / "out" / "summary.csv"), pd.read_csv(serial_ens / "summary.csv")
    assert (single["ensemble_size"] == 1).all() and (ens["ensemble_size"] > 1).all()
    metrics = single.columns[list(single.columns).index("error") + 1:]
    assert list(metrics) == list(ens.columns[list(ens.columns).index("error") + 1:]) and len(metrics) > 20
    for e, s in zip(ens[metrics].to_dict("records"), single[metrics].to_dict("records")):
        _close_to_single_run(e, s)
    rec = json.loads((serial_ens / "cases" / f"{sw.cases[0].key}.json").read_text())
    assert rec["ensemble_size"] == ENS and rec["counters"]["ensemble_size"] == ENS


@pytest.mark.slow
def test_a_partly_committed_chunk_is_rerun_whole_and_gives_the_same_values(tmp_path):
    """Resume after a kill between the commits of one chunk: the chunk runs again, its committed
    members are not rewritten and the missing ones come out bit for bit as in the clean run."""
    _partly_committed_chunks_rerun_whole(tmp_path, ms.ProcessBackend(2))


def test_a_partly_committed_chunk_is_rerun_whole_in_this_process(tmp_path):
    """As above (slow: resumed on 2 worker processes) with the resume in this process."""
    _partly_committed_chunks_rerun_whole(tmp_path, ms.SerialBackend())


def _partly_committed_chunks_rerun_whole(tmp_path, backend):
    import shutil

    sw = ms.load_sweep(write(tmp_path, SHORT + f'[axes]\n"irregularity.seed" = "1..{2 * ENS}"\n'))
    clean, resumed = tmp_path / "clean", tmp_path / "resumed"
    ms.run_sweep(sw, clean, ms.SerialBackend(), ensemble_size=ENS)
    shutil.copytree(clean, resumed)
    gone = [sw.cases[1].key, sw.cases[ENS + 3].key]                      # one member of each chunk
    for key in gone:
        (resumed / "cases" / f"{key}.json").unlink()
    (resumed / "summary.csv").unlink()
    kept = {p: p.stat().st_mtime_ns for p in (resumed / "cases").iterdir()}
    rep = ms.run_sweep(sw, resumed, backend, ensemble_size=ENS)
    assert rep.n_run == 2 and rep.n_units == 2 and rep.n_ensembles == 2
    assert {p: p.stat().st_mtime_ns for p in kept} == kept                 # not rewritten
    for key in gone:
        a, b = (json.loads((d / "cases" / f"{key}.json").read_text()) for d in (clean, resumed))
        assert a["metrics"] == b["metrics"] and b["ensemble_size"] == ENS
    _same_sweep_output(clean, resumed)


# relaxed fixed-point contact iterations limited to 30: some seeds need 31 at some step (1, 9, 12
# of 1..12 on this machine), the others 29; the test finds out which by single runs
STIFF = SHORT.replace('"run.x_end" = 6.0', '"run.x_end" = 8.0').replace('x = 5.5', 'x = 6.5') + '''
"run.speed" = 60.0
"irregularity.grade" = 1
"irregularity.wavelength_min" = 0.5
"contact.solver" = "fixed_point"
"contact.relaxation" = 0.5
"contact.tolerance" = 1e-10
"contact.max_iterations" = 30
[axes]
"irregularity.seed" = "1..{n}"
'''


def _single_or_error(case):
    try:
        return case_metrics(metrovib.simulate(case))
    except metrovib.SimulationError as exc:
        return exc


@pytest.mark.slow
def test_a_failing_member_is_recorded_and_the_others_complete(tmp_path):
    _a_failing_member_is_recorded(tmp_path, ms.ProcessBackend(2))


def test_a_failing_member_is_recorded_and_the_others_complete_retried_in_this_process(tmp_path):
    """As above (slow: the retry on 2 worker processes) with the retry in this process."""
    _a_failing_member_is_recorded(tmp_path, ms.SerialBackend())


def _a_failing_member_is_recorded(tmp_path, retry_backend):
    sw = ms.load_sweep(write(tmp_path, STIFF.replace("{n}", str(ENS))))
    singles = [_single_or_error(c.case) for c in sw.cases]
    failing = [isinstance(s, Exception) for s in singles]
    assert 0 < sum(failing) < ENS, "the premise: some seeds fail on their own, not all"
    out = tmp_path / "out"
    rep = ms.run_sweep(sw, out, ms.SerialBackend(), ensemble_size=ENS)
    assert rep.n_ensembles == 1 and rep.n_failed == sum(failing) and rep.n_ok == ENS - sum(failing)
    df = pd.read_csv(out / "summary.csv")
    assert list(df["status"]) == ["failed" if f else "ok" for f in failing]
    assert df.loc[failing, "error"].str.contains("did not converge").all()
    assert (df["ensemble_size"] == 1).all()                               # run one by one
    for c, single in zip(sw.cases, singles):  # each its own record; the fallback runs are the single runs
        if isinstance(single, Exception):
            err = json.loads((out / "cases" / f"{c.key}.error.json").read_text())
            assert err["error_type"] == "SimulationError" and "did not converge" in err["ensemble_error"]
        else:
            rec = json.loads((out / "cases" / f"{c.key}.json").read_text())
            assert _nan(rec["metrics"]) == pytest.approx(single, rel=0, abs=0, nan_ok=True)
    stamps = {p: p.stat().st_mtime_ns for p in (out / "cases").glob("*[0-9a-f].json")}
    rep = ms.run_sweep(sw, out, retry_backend, ensemble_size=ENS)             # retry: only the failed
    assert rep.n_run == sum(failing) and rep.n_failed == sum(failing)
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps
    assert pd.read_csv(out / "summary.csv").equals(df)


def test_the_ensemble_option_of_the_command_line(tmp_path):
    path = write(tmp_path, SHORT + '[axes]\n"irregularity.seed" = "1..3"\n[execution]\nensemble_size = 2\n')
    assert ms.load_sweep(path).ensemble_size == 2
    res = CliRunner().invoke(cli(), ["sweep", str(path), "-o", str(tmp_path / "out"), "-w", "1", "--dry-run"])
    assert res.exit_code == 0 and "in 2 units (1 ensembles of up to 2 seeds)" in " ".join(res.output.split())
    res = CliRunner().invoke(cli(), ["sweep", str(path), "-o", str(tmp_path / "out"), "--ensemble", "0"])
    assert res.exit_code == 2 and "--ensemble" in res.output
    res = CliRunner().invoke(cli(), ["sweep", str(path), "-o", str(tmp_path / "out"), "-w", "1", "-q",
                                     "--ensemble", "3"])
    assert res.exit_code == 0, res.output
    assert (pd.read_csv(tmp_path / "out" / "summary.csv")["ensemble_size"] == 3).all()
    assert json.loads((tmp_path / "out" / "sweep.json").read_text())["execution"] == {"ensemble_size": 3}


# ---------------------------------------------------------------- failures
FAILING = SHORT + '''[axes]
"irregularity.seed" = [1, 2]
[[cases]]
[[cases]]                        # valid input, but the run fails at the first step
"contact.solver" = "fixed_point"
"contact.max_iterations" = 1
"contact.tolerance" = 1e-12
'''


def test_a_failing_case_is_recorded_the_others_complete_and_the_exit_status_says_so(tmp_path):
    path, out = write(tmp_path, FAILING), tmp_path / "out"
    res = CliRunner().invoke(cli(), ["sweep", str(path), "-o", str(out), "-w", "1", "-q"])
    assert res.exit_code == 1
    assert "2 of 4 cases failed" in res.output
    df = pd.read_csv(out / "summary.csv")
    assert list(df["status"]) == ["ok", "ok", "failed", "failed"]
    assert df.loc[df.status == "failed", "error"].str.contains("SimulationError: contact.solver").all()
    assert df.loc[df.status == "ok", "contact_force_max"].notna().all()
    assert df.loc[df.status == "failed", "contact_force_max"].isna().all()
    sw = ms.load_sweep(path)
    err = json.loads((out / "cases" / f"{sw.cases[3].key}.error.json").read_text())
    assert err["error_type"] == "SimulationError" and "Traceback" in err["traceback"]
    assert "fixed_point" in err["case"]
    stamps = {p: p.stat().st_mtime_ns for p in (out / "cases").iterdir()}
    res = CliRunner().invoke(cli(), ["sweep", str(path), "-o", str(out), "-w", "1", "-q", "--skip-failed"])
    assert res.exit_code == 1 and "2 of 4 cases failed" in res.output
    assert {p: p.stat().st_mtime_ns for p in (out / "cases").iterdir()} == stamps   # nothing re-run


# ---------------------------------------------------------------- statistics over seeds
def _statistics_over_seeds_agree_with_the_single_runs(tmp_path, n, backend, checked):
    """A sweep over seeds 1..n of FRA class 6; ``checked``: cases compared with their single runs."""
    text = SHORT.replace('"run.x_end" = 6.0', '"run.x_end" = 5.25') + \
        '"track.length" = 30.0\n"irregularity.wavelength_max" = 30.0\n' + \
        f'[axes]\n"irregularity.grade" = [6]\n"irregularity.seed" = "1..{n}"\n' + \
        '[statistics]\npercentiles = [10, 90]\n'
    sw = ms.load_sweep(write(tmp_path, text))
    out = tmp_path / "out"
    ms.run_sweep(sw, out, backend)
    stats = pd.read_csv(out / "statistics.csv")
    assert len(stats) == 1 and stats["contact_force_max_n"][0] == n
    i10, f10 = divmod(0.1 * (n - 1), 1.0)                # the 10th percentile between sorted values
    i10 = int(i10)
    for metric in ("contact_force_max", "contact_force_std", "probe0_acceleration_absmax"):
        singles = [json.loads((out / "cases" / f"{c.key}.json").read_text())["metrics"][metric] for c in sw.cases]
        assert stats[f"{metric}_mean"][0] == pytest.approx(statistics.fmean(singles), rel=1e-12)
        assert stats[f"{metric}_std"][0] == pytest.approx(statistics.stdev(singles), rel=1e-9)
        s = sorted(singles)
        assert stats[f"{metric}_p10"][0] == pytest.approx(s[i10] + f10 * (s[i10 + 1] - s[i10]), rel=1e-12)
        assert stats[f"{metric}_min"][0] == s[0] and stats[f"{metric}_max"][0] == s[-1]
        assert stats[f"{metric}_std"][0] > 0
    for c in (sw.cases[i] for i in checked):   # ensembles of 16 seeds: the single runs to rounding
        direct = case_metrics(metrovib.simulate(c.case))
        rec = json.loads((out / "cases" / f"{c.key}.json").read_text())
        assert rec["ensemble_size"] == 16
        _close_to_single_run(_nan(rec["metrics"]), direct)
    # random tracks of one class: the mean force over the run stays at the static load (over 200
    # seeds to 0.2 %; over fewer, within 3 standard errors of the mean over the seeds)
    mean, static = stats["contact_force_mean_mean"][0], stats["contact_force_static_mean"][0]
    if n >= 200:
        assert mean == pytest.approx(static, rel=2e-3)
    else:
        assert abs(mean - static) < 3 * stats["contact_force_mean_std"][0] / np.sqrt(n)
    with xr.open_dataset(out / "summary.nc") as ds:
        assert float(ds["contact_force_max_std"].sel({"irregularity.grade": 6})) == stats["contact_force_max_std"][0]


@pytest.mark.slow
def test_statistics_over_200_seeds_of_fra_class_6_agree_with_the_single_runs(tmp_path):
    _statistics_over_seeds_agree_with_the_single_runs(tmp_path, 200, ms.ProcessBackend(2), (0, 137))


def test_statistics_over_40_seeds_of_fra_class_6_agree_with_the_single_runs(tmp_path):
    """As over 200 seeds (slow), with 40 seeds in this process: ensembles of 16, 16 and 8 seeds.
    The mean force of a seed's 0.25 m run scatters by 10 % of the static load, the mean over 40
    seeds by 1.4 % (+1.6 % from the static load here, +0.17 % over the 200 seeds)."""
    _statistics_over_seeds_agree_with_the_single_runs(tmp_path, 40, ms.SerialBackend(), (0, 21))


def _close_to_single_run(ens: dict, single: dict):
    """Ensemble metrics against single-run metrics: 1e-9 relative; the standard deviation of the
    force and the load reduction (small differences of the static load, ~2e-9 relative to
    themselves) to 1e-9 of the static load."""
    assert ens.keys() == single.keys()
    static = single["contact_force_static"]
    for k, v in single.items():
        if k == "contact_force_std":
            assert abs(ens[k] - v) <= 1e-9 * static, k
        elif k == "load_reduction_max":
            assert abs(ens[k] - v) <= 1e-9, k
        else:
            assert ens[k] == pytest.approx(v, rel=1e-9, nan_ok=True), k


def _nan(metrics):
    """Metrics of a case file with NaN for null."""
    return {k: np.nan if v is None else v for k, v in metrics.items()}


def test_the_whole_record_vlz_is_the_reports_and_is_there_for_short_records():
    from metrovib import assess
    from metrovib.assess.assessment import probe_levels
    from metrovib.assess.metrics import record_vlz

    result = metrovib.simulate(metrovib.load_case(EXAMPLES / "paper_40ms.toml"))   # the paper's 40 m/s case
    assert result.time[-1] == pytest.approx(2.75)        # shorter than the 4.33 s of the 1 Hz band
    m, ds = case_metrics(result), result.to_xarray()
    for i in range(3):
        assert np.isnan(m[f"probe{i}_vlz_max_db"])
        assert m[f"probe{i}_vlz_db"] == probe_levels(ds, i).vlz           # the HTML report's VLz
    assert m["probe0_vlz_db"] > m["probe1_vlz_db"] > m["probe2_vlz_db"]    # rail > slab > base
    fs, amp = 1000.0, 0.01                               # a 5 Hz tone: Z weight 0 dB in 4-8 Hz
    tone = amp * np.sin(2 * np.pi * 5.0 * np.arange(int(2 * fs)) / fs)
    expected = 20 * np.log10(amp / np.sqrt(2) / 1e-6)
    assert record_vlz(tone, fs) == pytest.approx(expected, abs=0.1)      # 2 s: padded, rescaled
    long = np.tile(tone, 3)                                                # 6 s: no padding needed
    # the record's levels continue it evenly (no jump between its ends); a pure tone's slope kink at
    # the joins leaks 0.03 dB against the periodic periodogram of whole cycles (assess.vlz)
    assert record_vlz(long, fs) == pytest.approx(assess.vlz(long, fs), abs=0.05)
    assert record_vlz(long, fs) == pytest.approx(expected, abs=0.05)


def test_seed_statistics_leave_out_failed_runs():
    s = seed_statistics([1.0, np.nan, 3.0, 2.0], [50])
    assert s == {"n": 3.0, "mean": 2.0, "std": 1.0, "min": 1.0, "max": 3.0, "p50": 2.0}
    assert np.isnan(seed_statistics([np.nan], [50])["mean"])


# ---------------------------------------------------------------- plots
def test_sweep_plot_writes_a_figure_per_metric(serial_small, tmp_path):
    res = CliRunner().invoke(cli(), ["sweep-plot", str(serial_small), "-o", str(tmp_path), "-m", "contact_force_max",
                                     "-m", "probe{i}_acceleration_absmax"])
    assert res.exit_code == 0, res.output
    names = sorted(p.name for p in tmp_path.glob("*.png"))
    assert names == ["contact_force_max.png", "probe0_acceleration_absmax.png", "probe1_acceleration_absmax.png"]
    assert all(p.stat().st_size > 10_000 for p in tmp_path.glob("*.png"))
    res = CliRunner().invoke(cli(), ["sweep-plot", str(serial_small), "-m", "bogus"])
    assert res.exit_code == 2 and "bogus" in res.output


def test_problems_of_the_base_case_and_of_the_sweep_file_come_in_one_error(tmp_path):
    text = (EXAMPLES / "paper_40ms.toml").read_text().replace("dt = 1.0e-4", "dt = -1.0e-4")
    (tmp_path / "base.toml").write_text(text)
    (tmp_path / "sw.toml").write_text('base = "base.toml"\n[axes]\n"run.speed" = []\n'
                                      '[execution]\nensemble_size = 0\n')
    with pytest.raises(CaseError) as info:
        ms.load_sweep(tmp_path / "sw.toml")
    keys = [m.split(":")[0] for m in info.value.messages]
    assert keys == ["base (base.toml)", "axes.run.speed", "execution.ensemble_size"], info.value.messages
    assert info.value.key == "base" and "run.dt" in info.value.messages[0]
