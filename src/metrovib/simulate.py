"""The driver: assemble a case, start from static equilibrium, step in time, collect a Result.

Two engines run the same algorithm (see :mod:`metrovib.engine`) on the model's
:class:`~metrovib.engine.records.KernelInput`:

- ``"compiled"``: banded Cholesky factored once, numba time loop (the default);
- ``"reference"``: plain scipy (sparse LU, a fresh solve for the contact compliance every step,
  brentq for the contact equation) — slow and obviously correct; tests compare the two.
"""

from __future__ import annotations

import logging
import time as _time
from typing import Callable

import numpy as np

from .case.config import Case
from .case.params import ENGINE_NAMES
from .engine import EngineFailure, Series, run_compiled, run_reference
from .engine.failure import GROWTH_FACTOR
from .errors import SimulationError
from .model.builder import Model, build_model
from .model.diagnosis import dof_location, likely_cause
from .results.result import Result

__all__ = ["simulate", "run_model", "initial_outputs", "make_result", "engine_error", "ENGINES"]

#: the engines by name (the names a case's ``run.engine`` allows, :data:`metrovib.case.params.ENGINE_NAMES`)
ENGINES = {"compiled": run_compiled, "reference": run_reference}

log = logging.getLogger(__name__)


def simulate(case: Case, *, engine: str | None = None,
             progress: Callable[[int, int], None] | None = None) -> Result:
    """Run a case and return its :class:`Result`.

    Parameters
    ----------
    case : Case
        A validated case (:func:`metrovib.load_case`), all values in SI units.
    engine : {"compiled", "reference"}, optional
        Overrides ``case.run.engine``.
    progress : callable, optional
        ``progress(steps_done, n_steps)``, called between chunks of steps (counts of time
        steps [-]).

    Raises
    ------
    SimulationError
        On a non-finite state, a state that grows without bound (checked every
        :data:`~metrovib.engine.driver.CHUNK` steps) or a contact iteration that does not converge;
        the message names the time, the leading wheel's position, where the state was largest and
        the likely cause.
    """
    t0 = _time.perf_counter()
    model = build_model(case)
    return run_model(model, engine=engine or case.run.engine, progress=progress, t_start=t0)


def initial_outputs(model: Model) -> Series:
    """Output arrays of ``model`` (kept steps x ...) with row 0 holding the static state."""
    n_out = model.n_steps // model.case.output.every + 1
    nw, nq, nv = model.vehicle.n_wheels, len(model.probe_weights), model.vehicle.n_dof
    z = np.zeros
    out = Series(z((n_out, nw)), z((n_out, nw)), z((n_out, nq)), z((n_out, nq)), z((n_out, nq)),
                 z((n_out, nv)), z((n_out, nv)), z((n_out, nv)), z((n_out, model.observers.n)))
    st = model.static
    zeros_p = np.zeros(nq)
    disp0 = np.sum(model.probe_weights * st.track[model.probe_dofs], axis=1) if zeros_p.size else zeros_p
    zr0 = [model.track.contact_load_vector(x) @ st.track for x in model.x0]
    for arr, val in zip(out, (st.contact_force, zr0, disp0, zeros_p, zeros_p, st.vehicle, 0 * st.vehicle,
                              0 * st.vehicle, model.observers.K @ st.track)):
        arr[0] = val
    return out


def engine_error(model: Model, exc: EngineFailure) -> SimulationError:
    """The user-facing error for an engine that stopped (names the case keys to change)."""
    step, dt = exc.step, model.dt
    where = "" if exc.realisation < 0 else f" (realisation {exc.realisation})"
    if exc.not_positive_definite:
        return SimulationError(
            "the effective matrix K + a0 M + a1 C of the track or the vehicle is not positive definite "
            "(a stiffness, damping or mass that is zero or negative in effect, an unsupported track, or "
            f"run.newmark beta = {model.coefficients.beta} too small): check the track and vehicle values")
    if exc.nonfinite:
        return SimulationError(
            f"the state became non-finite at step {step} (t = {step * dt:.6g} s, leading wheel at x = "
            f"{_leading_wheel(model, step):.4g} m){where}; the time step run.dt = {dt} s may be too large or a "
            f"parameter unphysical (run `metrovib check`); likely cause: {likely_cause(model)}")
    if exc.diverged:
        return SimulationError(
            f"the state diverged (grew without bound) by step {step} (t = {step * dt:.6g} s, leading wheel at "
            f"x = {_leading_wheel(model, step):.4g} m){where}: {_largest(model, exc)}, beyond the bound "
            f"{exc.bound:.4g} ({GROWTH_FACTOR:g} x the largest static displacement plus the largest irregularity "
            f"[m]); likely cause: {likely_cause(model)}")
    c = model.case.contact
    return SimulationError(
        f"contact.solver = 'fixed_point' did not converge to tolerance {c.tolerance} within "
        f"{c.max_iterations} iterations at step {step} (t = {step * dt:.6g} s){where}; lower "
        f"contact.relaxation, raise contact.max_iterations, or use solver = 'exact'")


def _leading_wheel(model: Model, step: int) -> float:
    """Position [m] of the leading wheel at ``step``."""
    return float(np.max(model.wheel_positions([step])))


def _largest(model: Model, exc: EngineFailure) -> str:
    """The DOF of a diverged state's largest value, in words (layer or vehicle DOF name, x)."""
    if exc.body == "vehicle":
        names = model.vehicle.dof_names
        name = names[exc.dof] if 0 <= exc.dof < len(names) else f"DOF {exc.dof}"
        return f"the vehicle's {name!r} displacement = {exc.value:.4g} m"
    layer, kind, x = dof_location(model.track, exc.dof)
    return f"the {layer} {kind} at x = {x:.4g} m = {exc.value:.4g} {'rad' if kind == 'rotation' else 'm'}"


def run_model(model: Model, engine: str = "compiled", progress=None, t_start=None) -> Result:
    """Time-step an assembled :class:`Model` with the chosen engine (``"compiled"`` or ``"reference"``).

    Raises
    ------
    SimulationError
        When the engine stops (non-finite or diverged state, no contact convergence).
    """
    t_start = _time.perf_counter() if t_start is None else t_start
    out = initial_outputs(model)
    if engine not in ENGINES:
        raise ValueError(f"engine {engine!r} is not known; allowed: {', '.join(map(repr, ENGINES))}")
    try:
        counters = ENGINES[engine](model.kernel, out, progress)
    except EngineFailure as exc:
        raise engine_error(model, exc) from None
    counters["wall_time_s"] = _time.perf_counter() - t_start
    return make_result(model, out, counters)


def make_result(model: Model, out: Series, counters: dict) -> Result:
    every = model.case.output.every
    steps = np.arange(out.p.shape[0]) * every
    series = {
        "wheel_position": model.wheel_positions(steps),
        "contact_force": out.p,
        "irregularity_at_wheel": model.r_wheels[steps],
        "rail_displacement_at_wheel": out.zr,
        "displacement": out.pd, "velocity": out.pv, "acceleration": out.pa,
        "vehicle_displacement": out.vd, "vehicle_velocity": out.vv, "vehicle_acceleration": out.va,
        **model.observers.split(out.obs),
    }
    if model.r_parts is not None:
        series["irregularity_by_source"] = np.ascontiguousarray(np.transpose(model.r_parts[:, steps], (1, 2, 0)))
    for name, arr in series.items():
        if not np.all(np.isfinite(arr)):
            raise SimulationError(f"result {name} contains non-finite values; nothing was written")
    counters["liftoff_fraction"] = counters["liftoff_wheel_steps"] / max(1, model.n_steps * model.vehicle.n_wheels) \
        if model.law is not None else 0.0
    counters["static_contact_force"] = float(np.mean(model.static.contact_force))
    return Result(time=steps * model.dt, series=series,
                  probe_layer=[p.layer for p in model.case.output.probes],
                  probe_x=np.array([p.x for p in model.case.output.probes], dtype=float),
                  vehicle_dofs=model.vehicle.dof_names, case_toml=model.case.to_toml(),
                  name=model.case.name, counters=counters,
                  coords={"x_node": model.track.x_nodes} if "blocked_invert_force_per_metre" in series else {},
                  source_names=_source_names(model) if model.r_parts is not None else [])


def _source_names(model) -> list:
    from .case.config import source_keys

    return [f"{k}: {p.model}" for k, p in zip(source_keys(model.case), model.case.irregularities)]
