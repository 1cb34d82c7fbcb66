"""Sweeps under faults: Dask workers killed mid-case, a case that always kills its worker, and
resuming a folder written by another sweep file or metrovib version.

The killing model is the test-only plugin ``tests/plugin_pkg/mv_killplug.py`` (installed on the
path as in ``test_plugins.py``); the cases are 500-step reference-engine runs of a quarter car on
a Winkler beam, on one LocalCluster of 2 single-threaded workers shared by the Dask tests. The
Dask tests are marked ``slowci`` (deselected by default; ``pytest -m slowci``).
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

import metrovib
from metrovib import sweep as ms
from metrovib.errors import CaseError
from metrovib.cli.sweep_commands import app as sweep_app
from metrovib.sweep.resume import sweep_record

PLUGINS = Path(__file__).parent / "plugin_pkg"

# The plugin test's case (tests/test_plugins.py) with the irregularity that kills its worker, on
# the reference engine.
CASE = ((PLUGINS / "user_case.toml").read_text().replace('modules = ["mv_userplug"]', 'modules = ["mv_killplug"]')
        .replace('model = "user_sine"', 'model = "kill_sine"').replace('name = "user-models"', 'name = "killable"')
        .replace('x_end = 7.0\n', 'x_end = 7.0\nengine = "reference"\n'))


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """The plugins on sys.path and PYTHONPATH, and the folder of the kill rules (``MV_KILL_DIR``)."""
    root = tmp_path_factory.mktemp("faults")
    (root / "site").mkdir()
    (root / "kills").mkdir()
    for name in ("mv_userplug.py", "mv_killplug.py"):
        shutil.copy(PLUGINS / name, root / "site" / name)
    (root / "case.toml").write_text(CASE)
    with pytest.MonkeyPatch.context() as mp:
        mp.syspath_prepend(str(root / "site"))
        mp.setenv("PYTHONPATH", os.pathsep.join([str(root / "site"), os.environ.get("PYTHONPATH", "")]))
        mp.setenv("MV_KILL_DIR", str(root / "kills"))      # read by the workers (also when restarted:
        mp.setenv("MV_KILL_SPARE_PID", str(os.getpid()))   # their nannies live here); never kills this one
        yield root


def rules(site, **by_seed):
    (site / "kills").mkdir(exist_ok=True)
    (site / "kills" / "rules.json").write_text(json.dumps({k.lstrip("s"): v for k, v in by_seed.items()}))


def kills(site, seed) -> int:
    log = site / "kills" / f"kills-{seed}"
    return len(log.read_text().splitlines()) if log.exists() else 0


def sweep_file(site, seeds="1..4", name="sweep.toml", extra=""):
    path = site / name
    path.write_text(f'base = "case.toml"\n{extra}[axes]\n"irregularity.seed" = "{seeds}"\n')
    return path


@pytest.fixture(scope="module")
def client(site):
    """One LocalCluster (2 workers, 1 thread each, with nannies) as ``DaskBackend("local")`` starts it."""
    with contextlib.ExitStack() as stack:
        yield ms.DaskBackend("local", 2).connect(stack)


@pytest.fixture(scope="module")
def clean(site):
    """The sweep run in this process, without faults."""
    rules(site)
    ms.run_sweep(ms.load_sweep(sweep_file(site)), site / "clean", ms.SerialBackend())
    return site / "clean"


@pytest.mark.slowci                     # a LocalCluster, a worker death and restart: ~10-40 s
def test_a_worker_killed_mid_case_is_replaced_and_the_case_retried(site, client, clean):
    rules(site, s2="once")
    rep = ms.run_sweep(ms.load_sweep(sweep_file(site)), site / "once", ms.DaskBackend(client))
    assert kills(site, 2) == 1                                 # the worker running seed 2 died once
    assert rep.n_ok == 4 and rep.n_failed == 0 and rep.n_run == 4
    assert (site / "once" / "summary.csv").read_bytes() == (clean / "summary.csv").read_bytes()


@pytest.mark.slowci                     # three worker deaths and restarts: ~15-80 s
def test_a_case_that_always_kills_its_worker_fails_after_the_bound_and_the_rest_complete(site, client, clean):
    rules(site, s3="always")
    sw = ms.load_sweep(sweep_file(site))
    rep = ms.run_sweep(sw, site / "always", ms.DaskBackend(client))
    assert kills(site, 3) == ms.MAX_ATTEMPTS == 3, rep.failures
    assert rep.n_ok == 3 and rep.n_failed == 1
    (index, key, message), = rep.failures
    assert index == 2 and key == sw.cases[2].key
    assert message.startswith("WorkerLost: the Dask worker running this case died 3 times (killed, out of memory "
                              "or crashed; KilledWorker: ")
    got, want = (pd.read_csv(d / "summary.csv") for d in (site / "always", clean))
    assert list(got["status"]) == ["ok", "ok", "failed", "ok"]
    ok = got["status"] == "ok"
    pd.testing.assert_frame_equal(got[ok].drop(columns=["error"]), want[ok].drop(columns=["error"]))


# ---------------------------------------------------------------- resuming another sweep
def test_resuming_with_an_edited_sweep_file_says_what_changed_and_what_to_do(site, clean):
    rules(site)
    out = site / "edited"
    shutil.copytree(clean, out)
    edited = ms.load_sweep(sweep_file(site, seeds="1..5", extra='[set]\n"run.x_end" = 6.5\n'))
    with pytest.raises(CaseError) as info:
        ms.run_sweep(edited, out, ms.SerialBackend())
    assert info.value.messages[1:] == [
        "  base case: run.x_end: 7.0 -> 6.5",
        "  set.run.x_end: (not set) -> 6.5",
        "  axes.irregularity.seed: [1, 2, 3, 4] -> [1, 2, 3, 4, 5]",
        "  cases: 4 -> 5 (5 case keys new, 4 no longer in the sweep)",
        "to go on: write to a new folder (-o NEW_DIR), or resume here with the changes accepted (--accept-changes; "
        "from Python run_sweep(..., accept_changes=True)): finished cases whose resolved case is unchanged are "
        "kept, the others run"]
    assert info.value.messages[0].startswith(f"sweep folder {out} holds another sweep than the one given")
    assert json.loads((out / "sweep.json").read_text())["axes"] == {"irregularity.seed": [1, 2, 3, 4]}  # untouched
    more = ms.load_sweep(sweep_file(site, seeds="1..5"))             # one seed added, accepted
    rep = ms.run_sweep(more, out, ms.SerialBackend(), accept_changes=True)
    assert rep.n_skipped == 4 and rep.n_run == 1 and rep.n_ok == 5
    assert ms.check_resume(ms.Store(out), more) == []               # sweep.json now holds the new sweep


def test_resuming_a_folder_of_another_metrovib_version_is_refused_by_the_command_line(site, clean):
    out = site / "oldversion"
    shutil.copytree(clean, out)
    record = json.loads((out / "sweep.json").read_text())
    now = sweep_record(ms.load_sweep(sweep_file(site)))["metrovib_version"]
    assert record["metrovib_version"] == now == metrovib.__version__
    record["metrovib_version"] = "0.0.1"
    (out / "sweep.json").write_text(json.dumps(record))
    before = {p.name: p.stat().st_mtime_ns for p in (out / "cases").iterdir()}
    args = ["sweep", str(sweep_file(site)), "-o", str(out), "-w", "1", "-q"]
    res = CliRunner().invoke(sweep_app, args + ["--dry-run"])
    text = " ".join(res.output.split())
    assert res.exit_code == 2 and "(written by metrovib 0.0.1); what changed: metrovib version: 0.0.1 -> " in text
    assert f"0.0.1 -> {now} to go on: write to a new folder (-o NEW_DIR), or resume here" in text
    res = CliRunner().invoke(sweep_app, args + ["--accept-changes"])
    assert res.exit_code == 0, res.output
    assert f"accepted change: metrovib version: 0.0.1 -> {now}" in " ".join(res.output.split())
    assert {p.name: p.stat().st_mtime_ns for p in (out / "cases").iterdir()} == before   # nothing re-run
    assert json.loads((out / "sweep.json").read_text())["metrovib_version"] == now


def test_a_sweep_folder_that_cannot_be_created_exits_2(site, tmp_path):
    (tmp_path / "file").write_text("x")
    res = CliRunner().invoke(sweep_app, ["sweep", str(sweep_file(site)), "-o", str(tmp_path / "file" / "out"),
                                         "-w", "1", "-q"])
    assert res.exit_code == 2
    # the console wraps a long path wherever it likes (also before the colon): compare without whitespace
    expected = f"cannot write {tmp_path / 'file' / 'out'}: Not a directory"
    assert "".join(expected.split()) in "".join(res.output.split())
