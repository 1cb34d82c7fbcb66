"""Compiled results do not depend on what the process ran before: the same case gives the same bits
in this process, in a fresh process whose loops come from the kernel cache and in one that called
the banded kernels directly first (as a process that compiles the kernels does, or a test or
benchmark calling them).

The banded kernels are ``fastmath``. When the loops called them through a symbol, numba linked a
re-optimised copy of each into every loop and the JIT bound the loop's call to a definition of the
symbol loaded earlier in the process if there was one: a process that had compiled the kernels
(a clean install's first run, the test process of a fresh clone) or called them from Python ran
other machine code than a sweep worker loading the loops from the cache, and contact forces
differed in the last bits (6.7e-14 relative) between a serial sweep and its process-pool and Dask
workers. The kernels are now inlined into the loops (``forceinline``).
"""

from __future__ import annotations

import ast
import hashlib
import importlib
import inspect
import multiprocessing
import pkgutil
import textwrap
import tomllib
from concurrent.futures import ProcessPoolExecutor

import numpy as np

import metrovib
from metrovib.engine import banded

SEEDS = list(range(1, 13))          # metrovib.ensemble.MIN_MULTI: the multi-right-hand-side kernel

# A quarter car on a rail on a Winkler foundation (half bandwidth 3; the sweep test's user case
# with built-in models), 500 steps: here the two bindings differed in the contact force.
CASE = """
name = "winkler-quarter-car"
[track]
model = "beam"
length = 30.0
element_length = 0.5
[track.rail]
E = 2.059e11
I = 3.217e-5
mass_per_length = 60.64
[track.foundation]
stiffness = 5.0e7
damping = 5.0e4
[vehicle]
model = "quarter_car"
car_body_mass = 5975.0
bogie_mass = 1240.0
wheel_mass = 1000.0
secondary_stiffness = 1.6e5
secondary_damping = 1.5e4
primary_stiffness = 1.3e6
primary_damping = 1.5e4
[irregularity]
model = "fra"
grade = 6
seed = 1
wavelength_min = 1.524
wavelength_max = 30.0
[run]
speed = 20.0
dt = 2.0e-4
x_start = 5.0
x_end = 7.0
[output]
probes = [ { layer = "rail", x = 15.0 } ]
"""


def _case():
    return metrovib.case_from_dict(tomllib.loads(CASE))


def _call_kernels_from_python() -> None:
    """Run each banded kernel once on a tiny system, from Python (loads its own definition)."""
    n, kd = 4, 1
    rows, cols, d2 = np.zeros((n, kd + 1)), np.zeros((n, kd + 1)), np.ones(n)
    table, index = np.zeros((1, 2 * (2 * kd + 1))), np.zeros(n, dtype=np.int64)
    x1, x2 = np.ones(n + 2 * kd), np.ones((n + 2 * kd, 2))
    banded.band_solve(rows, cols, d2, x1)
    banded.band_solve_multi(rows, cols, d2, x2)
    banded.band_matvec2(table, index, x1.copy(), x1.copy(), x1, kd)
    u = np.ones((n, 2))
    banded.newmark_solve_multi(table, index, rows, cols, d2, np.ones(8), u, u.copy(), u.copy(), np.zeros_like(x2))


def _results(call_kernels_first: bool) -> dict:
    """SHA-256 of the contact force, probe acceleration and displacement of :data:`CASE`: one run and
    a 12-seed ensemble."""
    if call_kernels_first:
        _call_kernels_from_python()
    case = _case()
    single = metrovib.simulate(case)
    members = metrovib.simulate_ensemble(case, SEEDS)
    out = {}
    for label, r in [("single", single), *((f"seed {s}", m) for s, m in zip(SEEDS, members))]:
        for name in ("contact_force", "acceleration", "displacement"):
            out[f"{label} {name}"] = hashlib.sha256(r[name].tobytes()).hexdigest()
    return out


def _in_fresh_process(call_kernels_first: bool) -> dict:
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        return pool.submit(_results, call_kernels_first).result()


def _differing(a: dict, b: dict) -> list:
    return [k for k in a if a[k] != b[k]]


def test_compiled_results_are_the_same_bits_whatever_the_process_ran_before():
    primed = _in_fresh_process(True)       # first: on an empty cache it compiles and fills it
    cached = _in_fresh_process(False)      # kernels and loops from the cache only
    assert not _differing(primed, cached)
    here = _results(call_kernels_first=True)   # this process, after whatever tests ran here
    assert not _differing(here, cached)


def _dispatchers() -> dict:
    """The numba functions defined in the modules of :mod:`metrovib.engine`, by name."""
    import metrovib.engine as engine

    out = {}
    for info in pkgutil.iter_modules(engine.__path__):
        mod = importlib.import_module(f"metrovib.engine.{info.name}")
        for name, obj in vars(mod).items():
            if hasattr(obj, "targetoptions") and hasattr(obj, "py_func") and obj.__module__ == mod.__name__:
                out[name] = obj
    return out


def test_fastmath_arithmetic_is_inlined_into_the_compiled_loops():
    """A compiled function called by another one and holding fastmath arithmetic (its own or
    inlined from its callees) is ``forceinline``: a copy of it behind a symbol could be bound to
    another definition of that symbol, which may round otherwise. Functions only called from
    Python (the loops) keep their own machine code."""
    jitted = _dispatchers()
    calls = {name: {n.func.id for n in ast.walk(ast.parse(textwrap.dedent(inspect.getsource(f.py_func))))
                    if isinstance(n, ast.Call) and isinstance(n.func, ast.Name) and n.func.id in jitted}
             for name, f in jitted.items()}

    def holds_fastmath(name, seen=()):
        return bool(jitted[name].targetoptions.get("fastmath")) or any(
            holds_fastmath(c, seen + (name,)) for c in calls[name] - {name} if c not in seen)

    assert {"band_matvec2", "band_solve", "time_loop", "ensemble_loop", "floor_loop"} <= set(jitted)
    called = set().union(*calls.values())
    behind_a_symbol = sorted(n for n in called
                             if holds_fastmath(n) and not jitted[n].targetoptions.get("forceinline"))
    assert not behind_a_symbol
    assert all(holds_fastmath(n) for n in ("time_loop", "ensemble_loop", "floor_loop"))
