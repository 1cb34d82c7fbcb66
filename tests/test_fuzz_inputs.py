"""Bad input, generated: mutations of every example case and sweep file and of profile CSV files.

Property: a mutated file either loads (and, for the small cases, passes the model check of
``metrovib check`` or runs a short window with finite results) or raises one :class:`CaseError`
whose messages are non-empty and whose key is named; never any other exception. On the command
line a bad case exits with status 2, prints no traceback and writes no result file.

The default run is small and deterministic (``derandomize``); ``pytest -m fuzz`` runs the same
properties with many more examples (:data:`LONG`).
"""

from __future__ import annotations

import math
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest
import tomli_w
from hypothesis import HealthCheck, assume, given, settings, strategies as st
from typer.testing import CliRunner

from fuzz_mutations import mutated, profile_text, truncated
from metrovib import CaseError, SimulationError, case_from_dict, load_case, simulate
from metrovib import sweep as ms
from metrovib.cli import app
from metrovib.excitation.irregularity import build_irregularity
from metrovib.model import build_model

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
CASES = sorted(p.name for p in EXAMPLES.glob("*.toml") if not p.name.startswith("sweep_"))
SWEEPS = sorted(p.name for p in EXAMPLES.glob("sweep_*.toml"))
PARSED = {n: tomllib.loads((EXAMPLES / n).read_text(encoding="utf-8")) for n in CASES + SWEEPS}
#: cases whose model builds in ~0.1 s: every loaded mutation also gets the model check
CHECKED = ["bench_fryba.toml", "bench_winkler_moving.toml", "bench_winkler_static.toml", "crh3_full_car.toml",
           "fst_transition.toml", "paper_40ms.toml"]
#: small cases whose loaded mutations run a short window
RUN = ["bench_winkler_static.toml", "bench_fryba.toml"]
RUN_STEPS = 40
PROFILE_ROWS = [(0.0, 0.0), (30.0, 1e-3), (60.0, -5e-4), (90.0, 2e-4), (120.0, 0.0)]

#: (default examples, ``-m fuzz`` examples) per property and file
SIZES = {"load": (12, 600), "sweep": (5, 150), "check": (6, 200), "run": (3, 60), "truncate": (4, 200),
         "profile": (25, 1500), "cli": (3, 40)}
_BASE = dict(deadline=None, derandomize=True, database=None,
             suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much,
                                    HealthCheck.data_too_large, HealthCheck.function_scoped_fixture])
COUNTS: dict = {}


def _fuzz(prop: str, names=None):
    """Two tests of one property (over the files ``names``): the default (small) one and a
    ``fuzz``-marked long one."""
    def deco(body):
        tests = []
        for n in SIZES[prop]:
            t = settings(max_examples=n, **_BASE)(given(data=st.data())(body))
            if names is not None:
                t = pytest.mark.parametrize("name", names)(t)
            tests.append(t)
        return tests[0], pytest.mark.fuzz(tests[1])
    return deco


def case_error_ok(exc: CaseError) -> None:
    """A CaseError as users see it: every message a non-empty line, the first naming its key."""
    assert exc.messages and all(m.strip() for m in exc.messages), exc.messages
    assert exc.key, (exc.key, exc.messages)
    assert str(exc).startswith(exc.messages[0])


def loaded(load):
    """``load()`` or None when it raises a (well-formed) CaseError; anything else fails the test."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return load()
    except CaseError as exc:
        case_error_ok(exc)
        return None


def model_checked(case) -> None:
    """What ``metrovib check`` does after loading: assemble the model, its static state, the checks."""
    from metrovib.track.mesh_checks import end_reflection_rows, mesh_warnings

    try:
        model = build_model(case)
    except CaseError as exc:
        return case_error_ok(exc)
    except SimulationError as exc:          # e.g. no static equilibrium: `check` reports it (exit 2)
        assert str(exc).strip()
        return
    assert np.all(np.isfinite(model.static.contact_force))
    rows, _ = end_reflection_rows(case, model.track, model.vehicle)
    mesh_warnings(case, model.track)
    assert all(math.isfinite(ld) or ld == math.inf for _, ld, _, _ in rows)


def short(case):
    r = case.run
    return case.updated({"run.x_end": min(r.x_end, r.x_start + RUN_STEPS * r.speed * r.dt)})


# ------------------------------------------------------------------ mutated case dicts
@_fuzz("load", CASES)
def _load(name, data):
    mutant, _ = data.draw(mutated(PARSED[name]), label="mutation")
    loaded(lambda: case_from_dict(mutant, EXAMPLES))


test_mutated_cases_load_or_raise_one_case_error, test_long_mutated_cases = _load


@_fuzz("check", CHECKED)
def _check(name, data):
    mutant, _ = data.draw(mutated(PARSED[name]), label="mutation")
    case = loaded(lambda: case_from_dict(mutant, EXAMPLES))
    if case is not None:
        model_checked(case)


test_mutated_cases_pass_the_model_check_or_raise_one_case_error, test_long_model_check = _check


@_fuzz("run", RUN)
def _run(name, data):
    mutant, _ = data.draw(mutated(PARSED[name], max_mutations=2), label="mutation")
    case = loaded(lambda: short(case_from_dict(mutant, EXAMPLES)))
    assume(case is not None)
    try:
        res = simulate(case)
    except CaseError as exc:                # found while assembling (values whose products overflow)
        return case_error_ok(exc)
    except SimulationError as exc:          # a clean failure of the run (CLI exit 1)
        assert str(exc).strip()
        return
    for k in ("contact_force", "displacement", "acceleration"):
        assert np.all(np.isfinite(res[k])), k


test_mutated_small_cases_run_with_finite_results, test_long_runs = _run


@_fuzz("sweep", SWEEPS)
def _sweep(name, data):
    mutant, _ = data.draw(mutated(PARSED[name]), label="mutation")
    loaded(lambda: ms.sweep_from_dict(mutant, EXAMPLES))


test_mutated_sweeps_load_or_raise_one_case_error, test_long_sweeps = _sweep


# ------------------------------------------------------------------ files cut at a random byte
@_fuzz("truncate", CASES + SWEEPS)
def _truncate(name, data, tmp_path_factory):
    text = (EXAMPLES / name).read_bytes()
    cut = data.draw(truncated(text), label="truncated")
    folder = tmp_path_factory.mktemp("cut")
    path = folder / name
    path.write_bytes(cut)
    if name.startswith("sweep_"):           # the base case next to it, intact
        base = tomllib.loads(text.decode()).get("base", "")
        (folder / base).write_bytes((EXAMPLES / base).read_bytes())
        loaded(lambda: ms.load_sweep(path))
    else:
        loaded(lambda: load_case(path))


test_truncated_files_load_or_raise_one_case_error, test_long_truncated = _truncate


# ------------------------------------------------------------------ profile CSV files
def _profile_case(file):
    data = {k: v for k, v in PARSED["paper_40ms.toml"].items()}
    data["irregularity"] = {"model": "profile", "file": file}
    return data


@_fuzz("profile")
def _profile(data, tmp_path_factory):
    text = data.draw(profile_text(PROFILE_ROWS), label="csv")
    folder = tmp_path_factory.mktemp("prof")
    (folder / "p.csv").write_bytes(text)
    case = loaded(lambda: case_from_dict(_profile_case("p.csv"), folder))
    if case is not None:
        prof = loaded(lambda: build_irregularity(case.irregularity, case.run.x_start, folder))
        assert np.all(np.isfinite(prof(np.linspace(case.run.x_start, case.run.x_end, 50))))
        model_checked(short(case))


test_mutated_profiles_load_or_raise_one_case_error, test_long_profiles = _profile


# ------------------------------------------------------------------ the command line
@_fuzz("cli", ["paper_40ms.toml", "bench_winkler_static.toml"])
def _cli(name, data, tmp_path_factory):
    mutant, _ = data.draw(mutated(PARSED[name]), label="mutation")
    assume(loaded(lambda: case_from_dict(mutant, EXAMPLES)) is None)         # a bad case
    folder = tmp_path_factory.mktemp("cli")
    path = folder / "case.toml"
    path.write_text(tomli_w.dumps(mutant), encoding="utf-8")
    for args in (["run", str(path), "-o", str(folder / "out.nc"), "-q"], ["check", str(path)]):
        res = CliRunner().invoke(app, args)
        assert res.exit_code == 2, (res.output, res.exception)
        assert "Traceback" not in res.output and "invalid input" in res.output
    assert sorted(p.name for p in folder.iterdir()) == ["case.toml"]        # no result file


test_bad_cases_on_the_command_line_exit_2, test_long_cli = _cli
