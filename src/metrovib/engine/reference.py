"""The plain reference engine: the same step as the compiled kernel, written with scipy.

Sparse LU of the effective matrix, a fresh solve for the rail compliance at every step (no
column cache), the contact equation by brentq (or the numpy fixed-point iteration). It is slow;
it exists so that every fast kernel has an obviously correct twin to be tested against. Like the
compiled engine it reads only a :class:`~metrovib.engine.records.KernelInput`.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..fem.elements import hermite_shape, timoshenko_shape
from .contact_solvers import law_force, solve_exact_reference, solve_fixed_point_reference
from .driver import CHUNK
from .failure import EngineFailure, check_growth, growth_bounds
from .kernel import STATUS_NO_CONVERGENCE, STATUS_NONFINITE
from .newmark import NewmarkCoefficients, NewmarkSolver, newmark_update
from .records import SOLVER_EXACT, ContactLayer, KernelInput, Series, validate

__all__ = ["run_reference", "layer_load_vector"]


def layer_load_vector(layer: ContactLayer, x: float, n_dof: int) -> np.ndarray:
    """Consistent nodal load vector (n_dof,) of a unit downward point force at ``x`` [m] on ``layer``."""
    xn = layer.x_nodes
    n_el = xn.size - 1
    if layer.uniform_length > 0:
        l = layer.uniform_length
        e = min(max(int(np.floor((x - xn[0]) / l)), 0), n_el - 1)
        xi = (x - xn[0]) / l - e
    else:
        e = min(max(int(np.searchsorted(xn, x, side="right")) - 1, 0), n_el - 1)
        l = xn[e + 1] - xn[e]
        xi = (x - xn[e]) / l
    dofs = layer.dofs[e:e + 2, :].reshape(4)
    s = layer.shear_flexibility
    w = (timoshenko_shape(xi, l, s / (l * l)) if s > 0 else hermite_shape(xi, l)) * (dofs >= 0)
    f = np.zeros(n_dof)
    ok = dofs >= 0
    f[dofs[ok]] = w[ok]
    return f


def run_reference(k: KernelInput, out: Series, progress=None) -> dict:
    """Step ``k`` with scipy, writing kept steps into ``out``; returns counters.

    Raises
    ------
    EngineFailure
        On a non-finite state, a fixed-point contact iteration that does not converge, or a state
        grown beyond :func:`~metrovib.engine.failure.growth_bounds` (checked every
        :data:`~metrovib.engine.driver.CHUNK` steps, as the compiled driver does).
    """
    validate(k)
    tr, veh, wh, sol = k.track, k.vehicle, k.wheels, k.solver
    co = NewmarkCoefficients(k.beta, k.gamma, wh.dt)
    n, nv, nw = tr.M.shape[0], veh.M.shape[0], wh.x0.size
    track = NewmarkSolver(tr.M, tr.C, tr.K, co)
    vehicle = NewmarkSolver(veh.M, veh.C, veh.K, co) if nv else None
    wd = veh.wheel_dofs
    E = np.zeros((nv, nw))
    if nv:
        E[wd, np.arange(nw)] = 1.0
    hv = vehicle.solve(E) if vehicle else np.zeros((0, nw))
    cv = E.T @ hv
    fg = veh.gravity_force
    st = k.initial
    u, v, a = st.track.copy(), np.zeros(n), np.zeros(n)
    uv, vv, av = st.vehicle.copy(), np.zeros(nv), np.zeros(nv)
    p = st.contact_force.astype(float).copy()
    iters, iters_max, lift, pmax, pmin = 0, 0, 0, -np.inf, np.inf
    every = k.output.every
    pw, pdofs = k.output.probe_weights, k.output.probe_dofs
    bounds = growth_bounds(k)
    for step in range(1, k.n_steps + 1):
        xw = wh.x0 + wh.speed * (float(step) * wh.dt)
        N = sp.csc_matrix(np.column_stack([layer_load_vector(k.layer, x, n) for x in xw]))
        u_star = track.solve(track.history(u, v, a))
        h = track.solve(N.toarray())                         # rail response to unit wheel forces
        uv_star = vehicle.solve(fg + vehicle.history(uv, vv, av)) if vehicle else np.zeros(0)
        zw = uv_star[wd] if vehicle else np.zeros(nw)
        d0 = zw - N.T @ u_star + wh.r[step]
        cm = N.T @ h + cv
        if not (np.all(np.isfinite(d0)) and np.all(np.isfinite(law_force(d0, wh.coefficient, wh.exponent)))):
            raise EngineFailure(STATUS_NONFINITE, step)
        if wh.prescribed:
            p = wh.force.astype(float).copy()
        elif sol.method == SOLVER_EXACT:
            p = solve_exact_reference(d0, cm, wh.coefficient, wh.exponent, guess=p)
        else:
            p, it = solve_fixed_point_reference(d0, cm, wh.coefficient, wh.exponent, p, sol.tolerance,
                                                sol.max_iterations, sol.relaxation, sol.force_scale)
            if it < 0:
                raise EngineFailure(STATUS_NO_CONVERGENCE, step)
            iters += it
            iters_max = max(iters_max, it)
        u_new = u_star + h @ p
        uv_new = uv_star - hv @ p
        v, a = newmark_update(u_new, u, v, a, co)
        u = u_new
        if vehicle:
            vv, av = newmark_update(uv_new, uv, vv, av, co)
            uv = uv_new
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(u))):
            raise EngineFailure(STATUS_NONFINITE, step)
        lift += int(np.sum(p <= 0)) if not wh.prescribed else 0
        pmax, pmin = max(pmax, p.max()), min(pmin, p.min())
        if step % every == 0:
            row = step // every
            values = (p, N.T @ u, np.sum(pw * u[pdofs], axis=1), np.sum(pw * v[pdofs], axis=1),
                      np.sum(pw * a[pdofs], axis=1), uv, vv, av, k.observers_K @ u + k.observers_C @ v)
            for dst, val in zip(out, values):
                dst[row] = val
        if step % CHUNK == 0 or step == k.n_steps:               # the compiled driver's chunk ends
            check_growth(u, uv, bounds, step)
        if progress is not None and step % CHUNK == 0:
            progress(step, k.n_steps)
    if progress is not None:
        progress(k.n_steps, k.n_steps)
    return {"contact_iterations": iters, "contact_iterations_max": iters_max, "liftoff_wheel_steps": lift,
            "column_solves": k.n_steps * nw, "contact_force_max": float(pmax),
            "contact_force_min": float(pmin), "n_steps": int(k.n_steps), "engine": "reference"}
