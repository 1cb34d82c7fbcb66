"""Fixtures shared by the test modules: what several tests compute alike is computed once per session.

The suite runs on one worker process per core, at most 4 (pytest-xdist, ``-n auto`` in
``pyproject.toml``; ``-n 0`` runs it in one process); a session fixture is computed once per worker.

- ``transfer_cache``: one transfer-function cache folder for the whole session, shared by the
  workers. ``METROVIB_CACHE`` points there from the start (autouse), so a command that falls back
  on the default cache (``metrovib run``/``propagate`` without ``--cache``, sweeps and reports with
  receivers) neither reads nor writes the user's ``~/.cache/metrovib/ground``, and starts cold in every session.
  Tests that compute the same tables (same tunnel, soil, frequencies, wavenumbers and track) pass
  it as ``cache_dir``/``--cache`` and share them; a test of the cache itself (cold, then warm)
  passes its own empty folder (``tmp_path``) or ``--no-cache``.
- ``dask_scheduler``: the address of a local Dask cluster (2 single-threaded worker processes)
  started once, for the tests that hand work to Dask workers through an address or a
  ``distributed.Client``; the ``"local"`` cluster that ``--dask local`` / ``DaskBackend("local")``
  start themselves is tested by ``test_sweep.py`` and ``test_plugins.py``.
- ``delhi_band_quick``, ``mitigation_quick``: ``examples/delhi_band.py`` and
  ``examples/mitigation_fst.py`` in their quick modes, each run once for the tests that check them.

One BLAS thread per process (``OPENBLAS_NUM_THREADS=1`` unless set; set here, before numpy is
imported, and inherited by the worker processes the tests start): many tests run two worker
processes or a Dask cluster on a 2-core machine, and threaded BLAS then oversubscribes the cores
(a half-space test took 48 s instead of 14 s on a loaded machine), as in
``benchmarks/bench_halfspace_tunnel.py``.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import contextlib  # noqa: E402
import importlib.util  # noqa: E402
import io  # noqa: E402
from pathlib import Path  # noqa: E402

import pytest  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture(scope="session", autouse=True)
def transfer_cache(tmp_path_factory, worker_id):
    """The session's transfer-function cache folder (also ``$METROVIB_CACHE``), one for all workers.

    Under pytest-xdist every worker has its own base folder inside the run's; the cache sits in the
    run's folder, so a table one worker computed is read by the other (the cache writes each entry
    to a temporary file and renames it: a reader never sees a partial entry).
    """
    if worker_id == "master":
        path = tmp_path_factory.mktemp("transfer-cache")
    else:
        path = tmp_path_factory.getbasetemp().parent / "transfer-cache"
        path.mkdir(exist_ok=True)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("METROVIB_CACHE", str(path))
        yield path


@pytest.fixture(scope="session")
def dask_scheduler():
    """Scheduler address of a local Dask cluster shared by the session (its workers stay warm)."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        yield cluster.scheduler_address


def _load_script(path: Path):
    """An example script as a module (its ``main`` not run)."""
    spec = importlib.util.spec_from_file_location(path.stem, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="session")
def delhi_band_quick():
    """``examples/delhi_band.py``: the module, ``main(quick=True)``'s results and its printout."""
    mod = _load_script(EXAMPLES / "delhi_band.py")
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        results = mod.main(quick=True)
    return mod, results, out.getvalue()


@pytest.fixture(scope="session")
def mitigation_quick():
    """``examples/mitigation_fst.py``: ``main(quick=True, figure=False)`` (band centres, levels, IL)."""
    mod = _load_script(EXAMPLES / "mitigation_fst.py")
    with contextlib.redirect_stdout(io.StringIO()):
        return mod.main(quick=True, figure=False)
