"""User models from a user package reach every process: the CLI, --workers N and Dask workers.

The package (``tests/plugin_pkg/mv_userplug.py``) is "installed" into a temporary folder on the
Python path, once as a plain module named by ``[plugins] modules`` and once as a distribution
with a ``metrovib.models`` entry point (a ``.dist-info`` folder, as pip would write it).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import metrovib
from metrovib import sweep as ms

PLUGIN = Path(__file__).parent / "plugin_pkg" / "mv_userplug.py"

# A case of the plugin's models (also the base of tests/test_sweep_faults.py's case).
CASE = (Path(__file__).parent / "plugin_pkg" / "user_case.toml").read_text()


@pytest.fixture()
def installed(tmp_path, monkeypatch):
    """The plugin on sys.path and PYTHONPATH (spawned workers inherit both)."""
    site = tmp_path / "site"
    site.mkdir()
    shutil.copy(PLUGIN, site / "mv_userplug.py")
    monkeypatch.syspath_prepend(str(site))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")]))
    return site


def test_a_case_with_plugins_runs_and_keeps_them_in_its_resolved_toml(installed, tmp_path):
    path = tmp_path / "case.toml"
    path.write_text(CASE)
    case = metrovib.load_case(path)
    assert case.plugins == ("mv_userplug",) and 'modules = [\n    "mv_userplug",\n]' in case.to_toml()
    res = metrovib.simulate(case)
    # a moving quarter car on the Winkler beam: the static load is the weight, the force oscillates
    p0 = 9.81 * (5975.0 + 1240.0 + 1000.0)
    assert res.counters["static_contact_force"] == pytest.approx(p0, rel=1e-9)
    p = res["contact_force"][:, 0]
    assert p.std() > 1e-3 * p0 and abs(p.mean() - p0) < 0.05 * p0
    again = metrovib.case_from_dict(case.to_dict())
    assert again == case


def test_a_plugin_module_that_does_not_import_names_the_key(tmp_path):
    data = {"plugins": {"modules": ["no_such_module_xyz"]}}
    with pytest.raises(metrovib.CaseError, match=r"plugins.modules\[0\]: module 'no_such_module_xyz'"):
        metrovib.case_from_dict(data)


@pytest.mark.parametrize("backend", ["processes", "dask"])
def test_a_sweep_over_a_user_model_runs_on_workers(installed, tmp_path, backend):
    (tmp_path / "case.toml").write_text(CASE)
    (tmp_path / "sweep.toml").write_text('base = "case.toml"\n[axes]\n"irregularity.seed" = [1, 2, 3]\n'
                                         '"run.speed" = [15.0, 20.0]\n')
    sw = ms.load_sweep(tmp_path / "sweep.toml")
    b = ms.ProcessBackend(2) if backend == "processes" else ms.DaskBackend("local", 2)
    rep = ms.run_sweep(sw, tmp_path / backend, b)
    assert rep.n_failed == 0 and rep.n_run == 6
    serial = ms.run_sweep(sw, tmp_path / "serial", ms.SerialBackend())
    assert serial.n_failed == 0
    a, s = (pd.read_csv(tmp_path / d / "summary.csv") for d in (backend, "serial"))
    np.testing.assert_array_equal(a["contact_force_max"].to_numpy(), s["contact_force_max"].to_numpy())
    assert a["contact_force_max"].nunique() == 6          # the seeds and speeds reached the user models


def test_an_entry_point_plugin_is_seen_by_the_command_line(installed, tmp_path):
    dist = installed / "mv_userplug-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: mv-userplug\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[metrovib.models]\nuserplug = mv_userplug:register\n")
    case = tmp_path / "case.toml"
    case.write_text(CASE.replace('[plugins]\nmodules = ["mv_userplug"]\n', ""))    # entry point only
    out = tmp_path / "out.nc"
    res = subprocess.run([sys.executable, "-m", "metrovib.cli.main", "run", str(case), "-o", str(out)],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    assert metrovib.open_result(out)["contact_force"].shape[1] == 1
