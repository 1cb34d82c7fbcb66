"""The gallery (``examples/gallery``): every script runs, draws figures and gives its number.

The scripts are run as sphinx-gallery runs them: each as ``__main__`` from the gallery folder,
in one Python process (a subprocess here, with the ``Agg`` backend), the figures closed between
scripts. Each must finish, leave at least one pyplot figure open and set the module-level numbers
that :data:`CHECKS` asserts (the physics the script is about). Running them all takes about half a
minute: the scripts of :data:`QUICK` (a few seconds) are part of the default run, the others are
``slow`` too (the documentation build runs every script as well). They carry the ``gallery`` marker
to run alone:

    python -m pytest -q -m gallery tests/test_gallery.py

The format checks (a reST title and paragraph in the docstring, ``# %%`` cells, a check for every
script) are cheap and run by default.
"""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

GALLERY = Path(__file__).resolve().parents[1] / "examples" / "gallery"
SCRIPTS = sorted(GALLERY.glob("plot_*.py"))

#: script -> assertions on its module-level numbers (a dict name -> value)
CHECKS = {
    # the paper's static wheel load; the faster run swings further above it
    "plot_paper_cases.py": lambda g: (g["static_load"] == pytest.approx(76028.0, abs=1.0)
                                      and g["peak_force"]["40.0"] > g["peak_force"]["10.0"] > g["static_load"]),
    # Newmark average acceleration: second order in dt; the mesh changes the peak force < 1 %
    "plot_convergence.py": lambda g: 1.8 < g["observed_order"] < 2.2 and g["mesh_change"] < 0.01,
    # P2 of the paper's and of resilient pads (delhi_band.py), the force loudest in the 40 Hz band
    "plot_delhi_band.py": lambda g: (g["p2_paper"] == pytest.approx(55.6, abs=0.2)
                                     and g["p2_resilient"] == pytest.approx(37.8, abs=0.2)
                                     and g["loudest_band"] == 40.0),
    # the wheels carry the train exactly at t = 0 and on average over the run; 8 report figures
    "plot_train_report.py": lambda g: (g["weight_error"] < 1e-9 and g["mean_load_error"] < 2e-3
                                       and g["n_report_figures"] == 8),
    # one static state for every seed; ordered percentiles of the peak force above it
    "plot_monte_carlo.py": lambda g: (g["static_spread"] < 1e-6
                                      and 76028.0 < g["peak_p5"] < g["peak_p50"] < g["peak_p95"] < 1.2 * 76028.0),
    # both floating slabs isolate in the 63 Hz band (their f0: 7.3 and 15.1 Hz)
    "plot_mitigation.py": lambda g: (g["il_63"]["FST steel springs"] > 5.0
                                     and g["il_63"]["FST elastomer mat"] > 10.0),
    # the user track reproduces the Winkler beam's static deflection under the wheel
    "plot_user_track.py": lambda g: g["deflection_ratio"] == pytest.approx(1.0, abs=5e-3),
}

#: scripts run by the default selection (about 2 s together); the others (5-10 s each) are slow
QUICK = {"plot_mitigation.py", "plot_user_track.py"}

_DRIVER = r"""
import json, os, runpy, sys, time, traceback
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

def plain(v):
    if isinstance(v, (bool, np.bool_)):
        return None
    if isinstance(v, (int, float, np.integer, np.floating)):
        return float(v)
    if isinstance(v, dict):
        out = {str(k): plain(x) for k, x in v.items()}
        return out if all(x is not None for x in out.values()) else None
    return None

report = {}
for path in sys.argv[2:]:
    os.chdir(os.path.dirname(path))
    plt.close("all")
    t0, c0 = time.perf_counter(), time.process_time()
    error, values = None, {}
    try:
        g = runpy.run_path(path, run_name="__main__")
        values = {k: plain(v) for k, v in g.items() if not k.startswith("_")}
        values = {k: v for k, v in values.items() if v is not None}
    except BaseException:
        error = traceback.format_exc()
    report[os.path.basename(path)] = {"error": error, "figures": len(plt.get_fignums()), "values": values,
                                      "wall_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0}
with open(sys.argv[1], "w") as f:
    json.dump(report, f)
"""


def _docstring(path: Path) -> str:
    return ast.get_docstring(ast.parse(path.read_text(encoding="utf-8")), clean=False) or ""


def test_every_gallery_script_has_a_check_and_the_gallery_a_readme():
    assert SCRIPTS, "no gallery scripts"
    assert {p.name for p in SCRIPTS} == set(CHECKS)
    readme = (GALLERY / "README.rst").read_text(encoding="utf-8").splitlines()
    assert readme[1] == "=" * len(readme[0]) and any(line.strip() for line in readme[2:])


@pytest.mark.parametrize("path", SCRIPTS, ids=lambda p: p.stem)
def test_gallery_script_has_a_title_a_paragraph_and_cells(path):
    """sphinx-gallery format: a docstring opening with a title underlined with '=' and a paragraph,
    then code cells separated by '# %%' comment blocks."""
    lines = _docstring(path).strip("\n").splitlines()
    title, underline = lines[0].strip(), lines[1].strip()
    assert title and set(underline) == {"="} and len(underline) >= len(title), (path.name, title)
    assert lines[2].strip() == "" and lines[3].strip(), f"{path.name}: no paragraph after the title"
    text = path.read_text(encoding="utf-8")
    assert text.count("\n# %%\n") >= 2, f"{path.name}: fewer than two '# %%' cells"


def _run_gallery(tmp_path_factory, scripts):
    out = tmp_path_factory.mktemp("gallery") / "report.json"
    env = dict(os.environ, MPLBACKEND="Agg", TMPDIR=str(out.parent))        # the report goes there too
    proc = subprocess.run([sys.executable, "-c", _DRIVER, str(out), *map(str, scripts)], env=env,
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-4000:]
    report = json.loads(out.read_text())
    print("\n" + "\n".join(f"{name:26s} {r['wall_s']:6.1f} s wall {r['cpu_s']:6.1f} s cpu  {r['figures']} figures"
                           for name, r in report.items()))
    return report


@pytest.fixture(scope="module")
def gallery_run_quick(tmp_path_factory):
    return _run_gallery(tmp_path_factory, [p for p in SCRIPTS if p.name in QUICK])


@pytest.fixture(scope="module")
def gallery_run_slow(tmp_path_factory):
    return _run_gallery(tmp_path_factory, [p for p in SCRIPTS if p.name not in QUICK])


@pytest.mark.gallery
@pytest.mark.parametrize("path", [p if p.name in QUICK else pytest.param(p, marks=pytest.mark.slow)
                                  for p in SCRIPTS], ids=lambda p: p.stem)
def test_gallery_script_runs_draws_and_gives_its_number(request, path):
    r = request.getfixturevalue("gallery_run_quick" if path.name in QUICK else "gallery_run_slow")[path.name]
    assert r["error"] is None, r["error"]
    assert r["figures"] >= 1
    try:
        ok = CHECKS[path.name](r["values"])
    except KeyError as exc:
        pytest.fail(f"{path.name} sets no module-level number {exc}")
    assert ok, {k: v for k, v in r["values"].items() if not isinstance(v, dict) or len(v) < 10}
