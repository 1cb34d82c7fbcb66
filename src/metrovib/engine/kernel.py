"""The compiled time loop: linear track + linear vehicle + non-linear contact, one solve per step.

Per step (docs/model.md §7), with the effective track matrix factored once (banded Cholesky):

1. history load of track and vehicle, one banded mat-vec and one banded solve give the response
   ``u*`` with all contact forces zero;
2. the rail response to a unit contact force at each wheel is taken from cached columns of
   ``K_hat^{-1}`` at the DOFs of the wheel's element (recomputed only when a wheel enters a new
   element), so the compression is affine in the contact forces: ``delta = d0 - C P``;
3. the contact problem is solved (:mod:`metrovib.engine.contact_solvers`), the forces are added to ``u*`` (from
   the cached columns, or — with many wheels, where that is cheaper — by a second solve), and the
   Newmark update gives velocity and acceleration.

Nothing is allocated per step and no Python runs inside a chunk of steps. :func:`time_loop` runs
one realisation; :func:`~metrovib.engine.ensemble_kernel.ensemble_loop` runs many irregularity realisations of the same case at once
(state arrays ``[n, R]``, one factorisation, many right-hand sides); they share the per-wheel
helpers below. Both take the records of :mod:`metrovib.engine.records` and the compiled-side
records defined here, never a case or a schema; the wheels may run on any contiguous layer with
uniform or non-uniform elements, and every wheel carries its own contact law and irregularity.

The helpers that run the banded ``fastmath`` kernels (``_column``, ``_update_columns``,
``_wheel_geometry``) are ``forceinline`` like the kernels, so that all ``fastmath`` arithmetic
is inlined into the loops' own machine code and results do not depend on which process compiled
the loops (see :mod:`metrovib.engine.banded`); the other helpers are plain IEEE arithmetic.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .banded import band_matvec2, band_solve
from .contact_solvers import solve_exact, solve_fixed_point
from .records import SOLVER_EXACT, Band, Series, State, VehicleStep

__all__ = ["time_loop", "use_second_solve",
           "STATUS_OK", "STATUS_NONFINITE", "STATUS_NO_CONVERGENCE", "STATUS_NOT_POSITIVE_DEFINITE"]

STATUS_OK, STATUS_NONFINITE, STATUS_NO_CONVERGENCE, STATUS_NOT_POSITIVE_DEFINITE = 0, 1, 2, 3


@njit(cache=True)
def _shape(x, layer, w):
    """Element index of ``x`` on the contact ``layer`` and its Hermite weights in ``w`` (4,)."""
    xn = layer.x_nodes
    n_el = xn.size - 1
    lu = layer.uniform_length
    if lu > 0.0:
        e = int(np.floor((x - xn[0]) / lu))
        e = min(max(e, 0), n_el - 1)
        xi = (x - xn[0]) / lu - e
        l = lu
    else:
        e = int(np.searchsorted(xn, x, side="right")) - 1
        e = min(max(e, 0), n_el - 1)
        l = xn[e + 1] - xn[e]
        xi = (x - xn[e]) / l
    xi2 = xi * xi
    xi3 = xi2 * xi
    s = layer.shear_flexibility
    if s > 0.0:                                   # Timoshenko: interdependent interpolation
        phi = s / (l * l)
        d = 1.0 + phi
        w[0] = (1.0 - 3.0 * xi2 + 2.0 * xi3 + phi * (1.0 - xi)) / d
        w[1] = l * (xi - 2.0 * xi2 + xi3 + 0.5 * phi * (xi - xi2)) / d
        w[2] = (3.0 * xi2 - 2.0 * xi3 + phi * xi) / d
        w[3] = l * (xi3 - xi2 - 0.5 * phi * (xi - xi2)) / d
        return e
    w[0] = 1.0 - 3.0 * xi2 + 2.0 * xi3
    w[1] = l * (xi - 2.0 * xi2 + xi3)
    w[2] = 3.0 * xi2 - 2.0 * xi3
    w[3] = l * (xi3 - xi2)
    return e


@njit(cache=True, forceinline=True)
def _column(band, dof, col, work):
    """``col = K_hat^{-1} e_dof`` (zero for a constrained DOF); ``work`` is a padded scratch."""
    n = col.size
    kd = (work.size - n) // 2
    if dof < 0:
        col[:] = 0.0
        return 0
    work[:] = 0.0
    work[kd + dof] = 1.0
    band_solve(band.rows, band.cols, band.d2, work)
    col[:] = work[kd:kd + n]
    return 1


@njit(cache=True, forceinline=True)
def _update_columns(band, layer_dofs, e, old_e, cols, work):
    """Columns of the 4 DOFs of element ``e``, reusing the shared node when moving forward."""
    solves = 0
    if old_e >= 0 and e == old_e + 1:
        cols[0, :] = cols[2, :]
        cols[1, :] = cols[3, :]
        k0 = 2
    else:
        k0 = 0
    for k in range(k0, 4):
        solves += _column(band, layer_dofs[e + k // 2, k % 2], cols[k], work)
    return solves


@njit(cache=True)
def _vehicle_predict(mv, cv, kvinv, fg, co, uv, vv, av, rv, uvs):
    """Vehicle response ``uvs`` to gravity and its history with all contact forces zero."""
    nv = uv.size
    for i in range(nv):
        s = fg[i]
        for j in range(nv):
            s += mv[i, j] * (co[0] * uv[j] + co[2] * vv[j] + co[3] * av[j])
            s += cv[i, j] * (co[1] * uv[j] + co[4] * vv[j] + co[5] * av[j])
        rv[i] = s
    for i in range(nv):
        s = 0.0
        for j in range(nv):
            s += kvinv[i, j] * rv[j]
        uvs[i] = s


@njit(cache=True)
def _vehicle_update(hv, p, co, uvs, uv, vv, av):
    """Add the wheel forces (upward on the wheels) and do the vehicle's Newmark update."""
    for i in range(uv.size):
        s = uvs[i]
        for j in range(p.size):
            s -= hv[i, j] * p[j]
        an = co[0] * (s - uv[i]) - co[2] * vv[i] - co[3] * av[i]
        vv[i] += co[6] * av[i] + co[7] * an
        av[i] = an
        uv[i] = s


@njit(cache=True, forceinline=True)
def _wheel_geometry(wheels, x_shift, layer, band, cols, col_elem, w, dofs, work):
    """Hermite weights ``w`` and layer DOFs ``dofs`` of every wheel; refresh columns; returns solves."""
    solves = 0
    ld = layer.dofs
    for i in range(wheels.x0.size):
        e = _shape(wheels.x0[i] + x_shift, layer, w[i])
        if e != col_elem[i]:
            solves += _update_columns(band, ld, e, col_elem[i], cols[i], work)
            col_elem[i] = e
        for k in range(4):
            d = ld[e + k // 2, k % 2]
            if d < 0:
                w[i, k] = 0.0
                d = 0
            dofs[i, k] = d
    return solves


@njit(cache=True)
def _compliance(w, dofs, cols, cvw, cm):
    """Coupled compliance ``cm[i, j]`` = rail at wheel i under a unit force at wheel j + vehicle."""
    nw = w.shape[0]
    for i in range(nw):
        for j in range(nw):
            s = 0.0
            for k in range(4):
                for m in range(4):
                    s += w[i, k] * w[j, m] * cols[j, m, dofs[i, k]]
            cm[i, j] = s + cvw[i, j]


@njit(cache=True)
def _contact(d0, cm, p, wheels, solver, counters, pext):
    """Solve the step's contact forces in place; returns False if the fixed point failed."""
    nw = p.size
    prescribed = wheels.prescribed
    if prescribed:
        for i in range(nw):
            p[i] = wheels.force[i]
    elif solver.method == SOLVER_EXACT:
        it = abs(solve_exact(d0, cm, wheels.coefficient, wheels.exponent, p))
        counters[0] += it
        counters[1] = max(counters[1], it)
    else:
        it = solve_fixed_point(d0, cm, wheels.coefficient, wheels.exponent, p, solver.tolerance,
                               solver.max_iterations, solver.relaxation, solver.force_scale)
        if it < 0:
            return False
        counters[0] += it
        counters[1] = max(counters[1], it)
    for i in range(nw):
        if p[i] <= 0.0 and not prescribed:
            counters[2] += 1
        pext[i] = max(pext[i], p[i])
        pext[nw + i] = min(pext[nw + i], p[i])
    return True


def use_second_solve(nw, kd):
    """True when adding the contact forces by a second solve is cheaper than 4 axpys per wheel."""
    return 4 * nw > 2 * (kd + 1)


@njit(cache=True)
def _record_track(row, u, v, a, r, om, out_pd, out_pv, out_pa, out_obs):
    """Probe values and observed forces of realisation ``r`` (column of ``[n, R]`` states)."""
    probe_dofs, probe_w = om.probe_dofs, om.probe_weights
    for q in range(probe_w.shape[0]):
        sd = 0.0
        sv = 0.0
        sa = 0.0
        for k in range(4):
            d = probe_dofs[q, k]
            sd += probe_w[q, k] * u[d, r]
            sv += probe_w[q, k] * v[d, r]
            sa += probe_w[q, k] * a[d, r]
        out_pd[row, q] = sd
        out_pv[row, q] = sv
        out_pa[row, q] = sa
    obs_ptr, obs_idx, obs_k, obs_c = om.obs_ptr, om.obs_idx, om.obs_k, om.obs_c
    for q in range(obs_ptr.size - 1):
        s = 0.0
        for j in range(obs_ptr[q], obs_ptr[q + 1]):
            s += obs_k[j] * u[obs_idx[j], r] + obs_c[j] * v[obs_idx[j], r]
        out_obs[row, q] = s


@njit(cache=True)
def _record_wheels(row, p, w, dofs, u, r, uv, vv, av, out_p, out_zr, out_vd, out_vv, out_va):
    """Contact forces, rail displacement under the wheels and vehicle state into output ``row``."""
    for i in range(p.size):
        out_p[row, i] = p[i]
        zr = 0.0
        for k in range(4):
            zr += w[i, k] * u[dofs[i, k], r]
        out_zr[row, i] = zr
    for i in range(uv.size):
        out_vd[row, i] = uv[i]
        out_vv[row, i] = vv[i]
        out_va[row, i] = av[i]


@njit(cache=True)
def time_loop(band, layer, veh, wheels, solver, om, co, resolve, state, out, counters, pext, step0, step1):
    """Advance one realisation over steps ``step0 + 1 .. step1`` in place.

    Parameters
    ----------
    band : Band
    layer : metrovib.engine.records.ContactLayer
    veh : VehicleStep
    wheels : metrovib.engine.records.WheelInput
    solver : metrovib.engine.records.ContactSolver
    om : metrovib.engine.records.OutputMap
    co : ndarray, shape (8,)
        Newmark constants a0..a7.
    resolve : bool
        Add the contact forces by a second solve instead of from the cached columns.
    state : State
        1-D track and vehicle state, updated in place.
    out : Series
        Outputs, written at steps that are multiples of ``om.every`` into row ``step // every``.
    counters : ndarray of int64, shape (4,)
        [contact iterations, max per step, lift-off wheel-steps, column solves].
    pext : ndarray, shape (2 n_wheel,)
        [max P per wheel..., min P per wheel...] [N].
    step0, step1 : int
        Steps already done and the last step of this call.

    Returns
    -------
    (status, step) : (int, int)
        ``STATUS_OK`` and ``step1``, or the failure status and the step it happened at.
    """
    u, v, a, uv, vv, av, p, cols, col_elem = state
    mv, cv, kvinv, hv, cvw, fg, wheel_dofs = veh
    br, bc, bd = band.rows, band.cols, band.d2
    r_w = wheels.r
    speed, dt, every = wheels.speed, wheels.dt, om.every
    n = u.size
    nv = uv.size
    nw = wheels.x0.size
    a0, a1, a2, a3, a4, a5, a6, a7 = co[0], co[1], co[2], co[3], co[4], co[5], co[6], co[7]
    kd = br.shape[1] - 1
    pv = np.zeros(n + 2 * kd)        # padded work vectors (see metrovib.engine.banded)
    qv = np.zeros(n + 2 * kd)
    us = np.zeros(n + 2 * kd)
    rhs = np.zeros(n + 2 * kd)
    work = np.zeros(n + 2 * kd)
    rv = np.empty(nv)
    uvs = np.empty(nv)
    w = np.empty((nw, 4))
    dofs = np.empty((nw, 4), dtype=np.int64)
    cm = np.empty((nw, nw))
    d0 = np.empty(nw)
    u2, v2, a2d = u.reshape((n, 1)), v.reshape((n, 1)), a.reshape((n, 1))
    for step in range(step0 + 1, step1 + 1):
        for i in range(n):
            pv[kd + i] = a0 * u[i] + a2 * v[i] + a3 * a[i]
            qv[kd + i] = a1 * u[i] + a4 * v[i] + a5 * a[i]
        band_matvec2(band.table, band.index, pv, qv, us, kd)
        if resolve:
            rhs[:] = us
        band_solve(br, bc, bd, us)
        _vehicle_predict(mv, cv, kvinv, fg, co, uv, vv, av, rv, uvs)
        counters[3] += _wheel_geometry(wheels, speed * step * dt, layer, band, cols, col_elem, w, dofs, work)
        check = 0.0
        for i in range(nw):
            zr = 0.0
            for k in range(4):
                zr += w[i, k] * us[kd + dofs[i, k]]
            zw = uvs[wheel_dofs[i]] if nv > 0 else 0.0
            d0[i] = zw - zr + r_w[step, i]
            check += d0[i]
        if not np.isfinite(check):
            return STATUS_NONFINITE, step
        _compliance(w, dofs, cols, cvw, cm)
        if not _contact(d0, cm, p, wheels, solver, counters, pext):
            return STATUS_NO_CONVERGENCE, step
        if resolve:
            for i in range(nw):
                for k in range(4):
                    rhs[kd + dofs[i, k]] += p[i] * w[i, k]
            us[:] = rhs
            band_solve(br, bc, bd, us)
        else:
            for i in range(nw):
                for k in range(4):
                    c = p[i] * w[i, k]
                    if c != 0.0:
                        for j in range(n):
                            us[kd + j] += c * cols[i, k, j]
        for i in range(n):
            an = a0 * (us[kd + i] - u[i]) - a2 * v[i] - a3 * a[i]
            v[i] += a6 * a[i] + a7 * an
            a[i] = an
            u[i] = us[kd + i]
        _vehicle_update(hv, p, co, uvs, uv, vv, av)
        if step % every == 0:
            row = step // every
            _record_wheels(row, p, w, dofs, u2, 0, uv, vv, av, out.p, out.zr, out.vd, out.vv, out.va)
            _record_track(row, u2, v2, a2d, 0, om, out.pd, out.pv, out.pa, out.obs)
    return STATUS_OK, step1
