"""A fresh install's first ``metrovib run`` says that it compiles the kernels and how long that took;
the next run (kernels from the cache) says nothing of the kind, and a run up to its written files
imports neither pandas nor xarray (they cost ~75 MB and are only needed to read results back).

One pair of subprocesses with their own empty numba cache folder (the compile takes ~10 s; slow);
by default the second run alone, on the usual cache.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import metrovib
from metrovib.engine.jit import COMPILE_MESSAGE

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
METROVIB = Path(sys.executable).with_name("metrovib")

#: runs the command line in this process, then reports which heavy packages were imported
IN_PROCESS = """
import json, sys
from metrovib.cli import app
code = 0
try:
    app(sys.argv[1:])
except SystemExit as exc:
    code = exc.code
heavy = ("pandas", "xarray", "matplotlib", "dask", "distributed", "pyarrow", "netCDF4", "numba")
print(json.dumps({"code": code, "loaded": sorted(m for m in heavy if m in sys.modules)}), file=sys.stderr)
"""


def _case_file(tmp_path):
    case = metrovib.load_case(EXAMPLES / "paper_40ms.toml").updated({"run.x_end": 5.02})
    case_file = tmp_path / "case.toml"
    case_file.write_text(case.to_toml(), encoding="utf-8")
    return case, case_file


@pytest.mark.slow
def test_first_run_announces_the_compile_and_runs_need_neither_pandas_nor_xarray(tmp_path):
    case, case_file = _case_file(tmp_path)
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba-cache")}

    first = subprocess.run([str(METROVIB), "run", str(case_file), "-o", str(tmp_path / "a.nc"), "-q"],
                           capture_output=True, text=True, timeout=600, env=env)
    assert first.returncode == 0, first.stderr
    found = re.findall(rf"{re.escape(COMPILE_MESSAGE)}… done in (\d+\.\d) s", first.stderr)
    assert len(found) == 1 and float(found[0]) > 0.0, first.stderr
    assert any((tmp_path / "numba-cache").rglob("*.nbi"))                  # the cache was filled
    _second_run_announces_nothing_and_needs_neither_pandas_nor_xarray(case, case_file, tmp_path, env)


def test_a_run_on_cached_kernels_announces_nothing_and_needs_neither_pandas_nor_xarray(tmp_path):
    """The second run of the test above (slow: its first run compiles the kernels into an empty
    numba cache, ~10-20 s), on the kernels of the usual cache, filled first by a run in this process."""
    case, case_file = _case_file(tmp_path)
    metrovib.simulate(case)
    _second_run_announces_nothing_and_needs_neither_pandas_nor_xarray(case, case_file, tmp_path, dict(os.environ))


def _second_run_announces_nothing_and_needs_neither_pandas_nor_xarray(case, case_file, tmp_path, env):
    second = subprocess.run([sys.executable, "-c", IN_PROCESS, "run", str(case_file), "-o",
                             str(tmp_path / "b.nc"), "-q"], capture_output=True, text=True, timeout=600, env=env)
    report = json.loads(second.stderr.strip().splitlines()[-1])
    assert report["code"] in (0, None), second.stderr
    assert "compiling" not in second.stderr
    assert report["loaded"] == ["netCDF4", "numba"]                       # no pandas, no xarray
    assert (tmp_path / "b.nc").is_file() and (tmp_path / "b.csv").is_file()
    ds = metrovib.open_result(tmp_path / "b.nc")
    assert ds.sizes["time"] == 6 and ds.attrs["name"] == case.name
