"""A run that blows up but stays finite is stopped after the chunk it passes the growth bound in:
both engines, the ensemble driver, the user-facing message and the CLI (exit 1, no file)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import metrovib
from metrovib.cli import app
from metrovib.model.diagnosis import dof_location, likely_cause, newmark_limit
from metrovib.engine import EngineFailure, run_compiled
from metrovib.engine.failure import (GROWTH_FACTOR, STATUS_DIVERGED, check_growth, growth_bounds, mid_deflection,
                                     total_load)
from metrovib.model import build_model
from metrovib.simulate import initial_outputs, run_model

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
#: beta = 0.2 < gamma/2: stable for omega dt < 1/sqrt(0.05) = 4.47; the rail's 7.3 kHz element
#: bending (omega dt = 4.61 at dt = 1e-4 s) grows slowly: after 400 steps (5.0 .. 6.6 m) its rotation
#: is ~20 rad, finite but far beyond the bound (1000 x (0.59 mm static + 0.05 mm irregularity)).
SLOW_BLOW_UP = {"run.newmark": {"beta": 0.2, "gamma": 0.5}, "run.x_end": 6.6,
                "output.probes": [{"layer": "rail", "x": 6.0}]}


def slow_case():
    return metrovib.load_case(EXAMPLES / "paper_40ms.toml").updated(SLOW_BLOW_UP)


def test_growth_bounds_and_check():
    model = build_model(slow_case())
    k = model.kernel
    p0 = float(np.sum(model.static.contact_force))
    mid = mid_deflection(k, p0)             # 76 kN at mid-track (no Hertz spring): 0.59 mm, 0.56 mm at 5 m
    assert mid == pytest.approx(np.max(np.abs(model.static.track)), rel=0.1) and total_load(k) == p0
    bt, bv = growth_bounds(k)
    d = max(mid, np.max(np.abs(model.static.track))) + np.max(np.abs(model.r_wheels))
    assert bt == pytest.approx(GROWTH_FACTOR * d) and bv == pytest.approx(GROWTH_FACTOR * (np.max(model.static.vehicle) + d))
    check_growth(np.array([0.99 * bt, -0.99 * bt]), np.array([0.99 * bv]), (bt, bv), 10)     # within: no error
    with pytest.raises(EngineFailure) as info:
        check_growth(np.array([0.5 * bt, -1.01 * bt]), np.array([0.0]), (bt, bv), 10, 3)
    e = info.value
    assert (e.status, e.diverged, e.body, e.dof, e.value, e.step, e.realisation) == \
        (STATUS_DIVERGED, True, "track", 1, -1.01 * bt, 10, 3)
    with pytest.raises(EngineFailure, match="status 4") as info:
        check_growth(np.array([0.0]), np.array([0.0, 1.01 * bv]), (bt, bv), 10)
    assert (info.value.body, info.value.dof) == ("vehicle", 1)


def test_a_load_entering_over_a_support_is_not_a_divergence():
    """The moving force starts on the beam's support (no static deflection at t = 0): the bound
    comes from the deflection under the load at mid-span (P L^3 / (48 EI) = 1.667 mm, Fryba)."""
    case = metrovib.load_case(EXAMPLES / "bench_fryba.toml")
    k = build_model(case).kernel
    assert np.max(np.abs(k.initial.track)) < 1e-12
    assert mid_deflection(k, total_load(k)) == pytest.approx(1e5 * 20.0 ** 3 / (48 * 1e10), rel=1e-6)
    res = metrovib.simulate(case)
    assert np.max(res["displacement"]) < 0.01 * growth_bounds(k)[0]


def test_newmark_limits():
    assert newmark_limit(0.25, 0.5) == np.inf and newmark_limit(0.3, 0.4) == 0.0
    assert newmark_limit(0.2, 0.5) == pytest.approx(1 / np.sqrt(0.05))


def test_compiled_engine_stops_a_finite_blow_up():
    model = build_model(slow_case())
    with pytest.raises(EngineFailure) as info:
        run_compiled(model.kernel, initial_outputs(model))
    e = info.value
    assert e.diverged and e.step == 400 and e.body == "track"
    assert np.isfinite(e.value) and abs(e.value) > e.bound
    assert e.bound == growth_bounds(model.kernel)[0]
    assert dof_location(model.track, e.dof)[0] == "rail"


@pytest.mark.parametrize("engine", ["compiled", "reference"])
def test_simulation_error_names_time_wheel_place_and_cause(engine):
    with pytest.raises(metrovib.SimulationError) as info:
        metrovib.simulate(slow_case(), engine=engine)
    msg = str(info.value)
    assert "diverged" in msg and "by step 400 (t = 0.04 s, leading wheel at x = 6.6 m)" in msg
    assert "the rail rotation at x = " in msg
    assert "run.newmark beta = 0.2 < gamma/2 = 0.25 is only conditionally stable (omega dt < 4.47)" in msg
    assert "highest track resonance 73" in msg and "use beta >= gamma/2" in msg


def test_gamma_below_one_half_is_named():
    """gamma < 1/2 (not allowed in a case file, so set on the kernel): an undamped Winkler beam's
    modes grow every step; stopped after the 200 steps with a finite state."""
    case = metrovib.load_case(EXAMPLES / "bench_winkler_moving.toml").updated({"run.x_end": 12.0})
    model = build_model(case)
    model = dataclasses.replace(model, kernel=model.kernel._replace(gamma=0.4))
    with pytest.raises(metrovib.SimulationError) as info:
        run_model(model)
    msg = " ".join(str(info.value).split())
    assert "diverged" in msg and "(t = 0.04 s, leading wheel at x = 12 m)" in msg and "the rail " in msg
    assert "run.newmark gamma = 0.4 < 1/2 makes the Newmark rule amplify every mode" in msg


def test_ensemble_driver_names_the_realisation():
    from metrovib.engine import run_compiled_ensemble

    base = build_model(slow_case())
    models = [base, build_model(slow_case().updated({"irregularity.seed": 2}), base=base)]
    with pytest.raises(EngineFailure) as info:
        run_compiled_ensemble([m.kernel for m in models], [initial_outputs(m) for m in models])
    e = info.value
    assert e.diverged and e.step == 400 and e.realisation in (0, 1) and np.isfinite(e.value)


def test_cli_run_exits_1_with_the_message_and_no_file(tmp_path):
    case_file = tmp_path / "case.toml"
    case_file.write_text(slow_case().to_toml(), encoding="utf-8")
    out = tmp_path / "out"
    out.mkdir()
    res = CliRunner().invoke(app, ["run", str(case_file), "-o", str(out / "r.nc"), "-q"])
    assert res.exit_code == 1, res.output
    err = " ".join(res.stderr.split())
    assert "diverged" in err and "leading wheel at x = 6.6 m" in err and "conditionally stable" in err
    assert list(out.iterdir()) == []


def test_locations_and_the_cause_with_stable_parameters():
    model = build_model(metrovib.load_case(EXAMPLES / "paper_40ms.toml"))
    tr = model.track
    assert dof_location(tr, int(tr.dof_map[10, 1, 0])) == ("slab", "displacement", pytest.approx(6.0))
    assert dof_location(tr, int(tr.dof_map[100, 2, 1])) == ("base", "rotation", pytest.approx(60.0))
    cause = likely_cause(model)
    assert cause.startswith("the Newmark parameters (beta = 0.25, gamma = 0.5) are unconditionally stable")
    assert "the wheel on the contact spring (186.7 Hz) has 53.6 steps per period" in cause
