"""The compiled time loop of an ensemble: R irregularity realisations of one case advanced at once.

The same step as :func:`metrovib.engine.kernel.time_loop` (docs/model.md §7) with the track state
``[n, R]``: one factorisation, R right-hand sides per solve; wheel positions, cached columns and
compliances are shared by all realisations, contact problems and Newmark updates are per
realisation. Uses the per-wheel helpers of :mod:`metrovib.engine.kernel`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .banded import band_solve_multi, newmark_solve_multi
from .kernel import (STATUS_NO_CONVERGENCE, STATUS_NONFINITE, STATUS_OK, _compliance, _contact, _record_track,
                     _record_wheels, _vehicle_predict, _vehicle_update, _wheel_geometry)

__all__ = ["ensemble_loop"]


@njit(cache=True)
def ensemble_loop(band, layer, veh, wheels, solver, om, co, resolve, state, out, counters, pext, step0, step1):
    """:func:`time_loop` for R realisations at once.

    Track state ``u, v, a`` is ``[n, R]``; vehicle state ``[R, nv]``; ``p`` and ``pext`` ``[R, ...]``;
    ``wheels.r`` is ``[R, n_steps + 1, nw]``; outputs and ``counters`` carry a leading R axis (column
    solves, shared by all, are counted in ``counters[0, 3]``). Wheel positions, columns and
    compliances are shared by all realisations. Returns (status, step, realisation).
    """
    u, v, a, uv, vv, av, p, cols, col_elem = state
    mv, cv, kvinv, hv, cvw, fg, wheel_dofs = veh
    br, bc, bd = band.rows, band.cols, band.d2
    r_w = wheels.r
    speed, dt, every = wheels.speed, wheels.dt, om.every
    n, R = u.shape
    nv = uv.shape[1]
    nw = wheels.x0.size
    a0, a2, a3, a6, a7 = co[0], co[2], co[3], co[6], co[7]
    kd = br.shape[1] - 1
    us = np.zeros((n + 2 * kd, R))   # padded work arrays; their padding stays zero
    fx = np.zeros((n + 2 * kd, R))
    acc = np.empty(R)
    work = np.zeros(n + 2 * kd)
    rv = np.empty(nv)
    uvs = np.empty((R, nv))
    w = np.empty((nw, 4))
    dofs = np.empty((nw, 4), dtype=np.int64)
    cm = np.empty((nw, nw))
    d0 = np.empty((R, nw))
    cvec = np.empty((nw, 4, R))
    for step in range(step0 + 1, step1 + 1):
        newmark_solve_multi(band.table, band.index, br, bc, bd, co, u, v, a, us)
        counters[0, 3] += _wheel_geometry(wheels, speed * step * dt, layer, band, cols, col_elem, w, dofs, work)
        _compliance(w, dofs, cols, cvw, cm)
        for r in range(R):
            _vehicle_predict(mv, cv, kvinv, fg, co, uv[r], vv[r], av[r], rv, uvs[r])
            check = 0.0
            for i in range(nw):
                zr = 0.0
                for k in range(4):
                    zr += w[i, k] * us[kd + dofs[i, k], r]
                zw = uvs[r, wheel_dofs[i]] if nv > 0 else 0.0
                d0[r, i] = zw - zr + r_w[r, step, i]
                check += d0[r, i]
            if not np.isfinite(check):
                return STATUS_NONFINITE, step, r
            if not _contact(d0[r], cm, p[r], wheels, solver, counters[r], pext[r]):
                return STATUS_NO_CONVERGENCE, step, r
        if resolve:                       # add K_hat^-1 (contact loads) by one more solve
            for i in range(nw):
                for k in range(4):
                    for r in range(R):
                        fx[kd + dofs[i, k], r] += p[r, i] * w[i, k]
            band_solve_multi(br, bc, bd, fx)
            for j in range(kd + n, n + 2 * kd):
                for r in range(R):
                    fx[j, r] = 0.0
        for i in range(nw):
            for k in range(4):
                for r in range(R):
                    cvec[i, k, r] = 0.0 if resolve else p[r, i] * w[i, k]
        for j in range(n):
            if resolve:
                for r in range(R):
                    acc[r] = us[kd + j, r] + fx[kd + j, r]
                    fx[kd + j, r] = 0.0
            else:
                for r in range(R):
                    acc[r] = us[kd + j, r]
                for i in range(nw):
                    for k in range(4):
                        cj = cols[i, k, j]
                        for r in range(R):
                            acc[r] += cj * cvec[i, k, r]
            for r in range(R):
                an = a0 * (acc[r] - u[j, r]) - a2 * v[j, r] - a3 * a[j, r]
                v[j, r] += a6 * a[j, r] + a7 * an
                a[j, r] = an
                u[j, r] = acc[r]
        for j in range(kd):
            for r in range(R):
                fx[j, r] = 0.0
        for r in range(R):
            _vehicle_update(hv, p[r], co, uvs[r], uv[r], vv[r], av[r])
        if step % every == 0:
            row = step // every
            for r in range(R):
                _record_wheels(row, p[r], w, dofs, u, r, uv[r], vv[r], av[r], out.p[r], out.zr[r], out.vd[r],
                               out.vv[r], out.va[r])
                _record_track(row, u, v, a, r, om, out.pd[r], out.pv[r], out.pa[r], out.obs[r])
    return STATUS_OK, step1, -1
