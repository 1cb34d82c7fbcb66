"""Wavenumber side of the half-space tunnel: the (xi, eta) grid, kernel tables, projections.

The vertical displacement at receiver depth z_r due to point-line forces F_j(xi) at (y_j, z_j)
on the tunnel circle is, in the (xi, eta) domain (eta the transform variable of y),
``u(xi, eta) = sum_j [zz F_z + zx (c F_x + s F_y)]_j exp(-i eta y_j)``, ``k = |(xi, eta)|``,
``c = xi / k``, ``s = eta / k``, with the kernels zz, zx of :func:`metrovib.halfspace.kernels`
(direct stiffness method; or the closed-form full space of :mod:`.fictitious`; or their
difference, the reflected part, for receivers near the tunnel: :mod:`.hs_split`). The kernels
depend on k only: they are tabulated in k and interpolated to the product grid by cubic splines.
The mirrored pair of circle points (+-y_j, same depth) gives ``2 cos(eta y_j)`` for F_x, F_z and
``-2 i sin(eta y_j)`` for F_y, so u is even in eta (and in xi), and
``u(x, y) = (1/pi^2) int_0^inf int_0^inf u cos(xi x) cos(eta y) dxi deta`` by Filon weights
(:mod:`.quadrature`) on the grid and its nested subgrids (every 2nd and 4th node).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import CubicSpline

from ..halfspace import discretise, kernels, rayleigh_speed
from .fictitious import fullspace_kernels
from .wavenumber_quadrature import filon_cos_weights

__all__ = ["grid", "depth_gap", "KernelTable", "projections", "synthesize_receivers", "STEPS"]

_CHUNK = 24000           # (xi, eta) points per batched evaluation


# ------------------------------------------------------------------------------------------ grid

def _wave_numbers(soil, omega):
    """Largest wavenumber of the profile (slowest Rayleigh speed) and the smallest (fastest P)."""
    k_hi = max(omega / rayleigh_speed(la.nu, la.cs) for la in soil.layers)
    k_lo = min(omega / la.cp for la in soil.layers)
    eta = min(la.loss_factor for la in soil.layers)
    return k_hi, k_lo, eta


def grid(case, omega, tol, refine, line=False):
    """Wavenumber nodes [1/m] shared by xi and eta: fine up to 1.3 k_hi, coarse beyond."""
    k_hi, k_lo, eta = _wave_numbers(case.soil, omega)
    a = case.system.a_soil
    span = (0.0 if line else np.max(np.abs(case.x))) + np.max(np.abs(case.y)) + a
    # spacing: the field must not alias within a damping length of the slowest-decaying wave
    length = max(2.0 * math.log(1.0 / tol) / (eta * k_lo), 4.0 * span)
    h_f = min(2 * np.pi / length, 0.5 / a) / refine
    k_f = 1.3 * k_hi
    n_f = 4 * math.ceil(k_f / h_f / 4)             # multiples of 4: nodes[::2], nodes[::4] nest
    dz = depth_gap(case)
    k_cut = k_f + (math.log(1.0 / tol) + 3.0) / dz
    h_c = min(0.3 / max(a, dz), 0.5 * k_f) / refine
    n_c = 4 * math.ceil((k_cut - k_f) / h_c / 4)
    nodes = np.concatenate([np.linspace(0.0, k_f, n_f + 1), np.linspace(k_f, k_cut, n_c + 1)[1:]])
    return nodes


def depth_gap(case):
    """Smallest depth difference between a receiver and the soil circle [m] (for the reflected
    kernels: the case's ``gap``, the shortest reflected depth path)."""
    if getattr(case, "gap", None) is not None:
        return case.gap
    d, a = case.soil.axis_depth, case.system.a_soil
    gaps = np.where(case.depth < d, d - a - case.depth, case.depth - d - a)
    return float(max(np.min(gaps), 1e-3 * a))


# -------------------------------------------------------------------------------------- kernels

def _k_table(nodes):
    """1-D table of |k| for the kernels: a quarter of the local grid spacing, up to sqrt(2) xi_max."""
    h = np.diff(nodes)
    k_end = math.sqrt(2.0) * nodes[-1]
    parts = []
    # spacing of the product grid near |k|: the finest spacing at or below it (monotone pieces)
    for k_lo, k_hi, step in ((0.0, nodes[-1], None), (nodes[-1], k_end, h[-1])):
        if step is None:
            edges = np.flatnonzero(np.diff(h) > 1e-12 * h.max())
            cuts = [0.0] + [nodes[e + 1] for e in edges] + [nodes[-1]]
            for c0, c1 in zip(cuts[:-1], cuts[1:]):
                hh = h[np.searchsorted(nodes, c0)] / 4.0
                n = max(2, math.ceil((c1 - c0) / hh))
                parts.append(np.linspace(c0, c1, n + 1)[:-1])
        else:
            n = max(2, math.ceil((k_hi - k_lo) / (step / 4.0)))
            parts.append(np.linspace(k_lo, k_hi, n + 1))
    return np.concatenate(parts)


def _kernel_values(case, omega, k, src_depth, rec_depths):
    """zz, zx at wavenumbers k (shape (K,)), shape (K, n_rd, S) each."""
    n_rd, S = len(rec_depths), len(src_depth)
    k_eval = np.maximum(k, 1e-9 * max(k.max(), 1e-12))
    if case.green == "full_space":
        dz = np.asarray(rec_depths)[:, None] - np.asarray(src_depth)[None, :]
        a, b = fullspace_kernels(case.system.soil, omega, k_eval, dz.ravel())
        return a.reshape(-1, n_rd, S), b.reshape(-1, n_rd, S)
    zz, zx = _layered_values(case, omega, k_eval, src_depth, rec_depths)
    if case.green == "reflected":
        dz = np.asarray(rec_depths)[:, None] - np.asarray(src_depth)[None, :]
        a, b = fullspace_kernels(case.system.soil, omega, k_eval, dz.ravel())
        zz -= a.reshape(-1, n_rd, S)
        zx -= b.reshape(-1, n_rd, S)
    return zz, zx


def _layered_values(case, omega, k_eval, src_depth, rec_depths):
    """Direct-stiffness kernels zz, zx, shape (K, n_rd, S) each."""
    n_rd, S, k = len(rec_depths), len(src_depth), k_eval
    profile = discretise(case.soil, [*src_depth, *rec_depths])
    sn = [profile.node(z) for z in src_depth]
    rn = [profile.node(z) for z in rec_depths]
    zz = np.empty((k.size, n_rd, S), dtype=complex)
    zx = np.empty_like(zz)
    step = max(1, _CHUNK // max(n_rd, 1))
    for s in range(0, k.size, step):
        sl = slice(s, s + step)
        kern = kernels(profile, omega, k_eval[sl], sn, rn)
        zz[sl], zx[sl] = kern["zz"], kern["zx"]
    return zz, zx


class KernelTable:
    """zz, zx of every (receiver depth, source depth) on a 1-D |k| table, cubic splines in k.

    The kernels depend on |k| only: they are computed on a table of a quarter of the grid
    spacing and interpolated to the (xi, eta) nodes row by row (the 2-D tables are never stored).
    """

    def __init__(self, case, omega, nodes, src_depth, rec_depths, line):
        self.nodes, self.line = nodes, line
        k_tab = nodes if line else _k_table(nodes)
        zz, zx = _kernel_values(case, omega, k_tab, src_depth, rec_depths)
        if line:
            self.zz, self.zx = zz, zx
        else:
            self.zz, self.zx = CubicSpline(k_tab, zz, axis=0), CubicSpline(k_tab, zx, axis=0)

    def rows(self, xi_rows):
        """(zz, zx c, zx s) at (xi_rows x nodes), each of shape (m, M, n_rd, S)."""
        eta = self.nodes
        XI, ETA = np.meshgrid(xi_rows, eta, indexing="ij")
        if self.line:
            zz, zx = self.zz[None], self.zx[None]
        else:
            k = np.hypot(XI, ETA)
            zz, zx = self.zz(k), self.zx(k)
        kk = np.hypot(XI, ETA)
        kk = np.where(kk > 0, kk, np.inf)
        c, s = (XI / kk)[..., None, None], (ETA / kk)[..., None, None]
        return zz, zx * c, zx * s


STEPS = (1, 2, 4)        # the grid and its nested subgrids (every 2nd, every 4th node)


def projections(table, y_src, paired, nodes, xi, y_rec, rd_index):
    """Kernels times source phases, integrated over eta at every receiver: Q per grid step.

    ``Q[r, i, k] = sum_e Wy[r, e] T[i, e, d(r), k]`` with ``T = [zz C, zx c C, zx s S']`` per
    source depth (C, S' the cos / sin phases of the mirrored pair of circle points) and Wy the
    Filon weights of cos(eta y_r); it does not depend on the forces, so the ring-mode loop
    reuses it. Returns {step: ndarray (R, M_xi_step, 3 S)}.
    """
    C = np.where(paired, 2.0, 1.0)[None, :] * np.cos(nodes[:, None] * y_src[None, :])   # (M, S)
    Sn = -2j * paired.astype(float)[None, :] * np.sin(nodes[:, None] * y_src[None, :])
    S, M = y_src.size, nodes.size
    line = xi.size == 1
    Wy = {st: filon_cos_weights(nodes[::st], y_rec) for st in STEPS}
    groups = [np.flatnonzero(rd_index == d) for d in range(rd_index.max() + 1)]
    Q = {st: np.zeros((y_rec.size, 1 if line else nodes[::st].size, 3 * S), dtype=complex)
         for st in STEPS}
    step = max(1, _CHUNK // max(M, 1))
    for i0 in range(0, xi.size, step):
        idx = np.arange(i0, min(i0 + step, xi.size))
        zz, zxc, zxs = table.rows(xi[idx])                             # (m, M, Rd, S)
        T = np.concatenate([zz * C[None, :, None, :], zxc * C[None, :, None, :],
                            zxs * Sn[None, :, None, :]], axis=-1)       # (m, M, Rd, 3S)
        for st in STEPS:
            keep = (idx % st == 0) if not line else np.ones(1, bool)
            if not keep.any():
                continue
            rows = idx[keep] // (1 if line else st)
            Ts = T[keep][:, ::st]                                       # (m_s, M_s, Rd, 3S)
            m_s, M_s = Ts.shape[:2]
            for d, members in enumerate(groups):
                if members.size == 0:
                    continue
                Te = np.ascontiguousarray(np.transpose(Ts[:, :, d, :], (1, 0, 2))).reshape(M_s, -1)
                Q[st][members[:, None], rows[None, :]] = (Wy[st][members] @ Te).reshape(
                    members.size, m_s, 3 * S)
    return Q


def synthesize_receivers(Q, forces, nodes, x, line):
    """Receiver values per force version and grid step: {step: ndarray (V, R)}."""
    A = np.concatenate([forces[..., 2], forces[..., 0], forces[..., 1]], axis=-1)   # (V, M_xi, 3S)
    out = {}
    for st in STEPS:
        if line:
            out[st] = np.einsum("vk,rk->vr", A[:, 0], Q[st][:, 0]) / np.pi
        else:
            Wx = filon_cos_weights(nodes[::st], x)
            out[st] = np.einsum("ri,vik,rik->vr", Wx, A[:, ::st], Q[st]) / np.pi ** 2
    return out
