"""Synthesis over ring modes and axial wavenumber with convergence control (ground notes §1.5, §5).

For one angular frequency, the soil displacement at receivers (r, theta, x) is
``u = (1/pi) int_0^inf sum_n u_n(xi; r) [cos n theta | sin n theta] cos(xi x) dxi``
(u_r, u_theta even in xi). Nothing is a fixed count:

* ring modes: start at ``ceil(Re k_s a) + 4`` and add modes until the estimated remainder of the
  series (:func:`mode_remainder`) is below ``tol`` times the receiver's level (notes §5:
  n_max ~ k_s a + 3 for receivers beyond 10 m, >= 40 at the driving point);
* wavenumbers: panels with breakpoints at 0, Re k_p, Re k_s (branch points, refined around them),
  then adaptive bisection of every interval whose linear-interpolation error bound exceeds its share
  ``tol/2 * level * max(h / xi_max, h |f| / int |f|)`` (by length, or by its weight in the
  integral, so the shares sum to at most 2); the integral uses Filon weights (:mod:`.quadrature`), exact for the
  interpolant whatever x;
  (intervals narrower than ``1e-7 xi_max`` are not split: rounding noise of the integrand at
  quasi-static frequencies, ``(k a)^2 ~ eps``, must not be chased);
* range: ``xi_max`` starts at ``1.5 Re k_s + 40 / (r_min - a)`` and grows by 1.5 until the estimated
  tail beyond it is below ``tol / 2`` of the level.

The counts used are returned (``n_modes``, ``n_xi``, ``xi_max``) with a ``converged`` flag.
"""

from __future__ import annotations

import math

import numpy as np

from .coupled import interface_displacement, soil_field
from .wavenumber_quadrature import filon_cos_weights, interpolation_error

__all__ = ["modal_integrand", "synthesize", "mode_remainder", "MAX_MODES", "MAX_NODES"]

MAX_MODES = 120          # ring modes 0..119 at most
MAX_NODES = 40000        # wavenumber samples at most
_CHUNK = 1024            # wavenumbers per batched solve (memory)
_N0 = 16                 # initial intervals per panel
H_MIN = 1e-7             # narrowest interval refined, relative to xi_max


def modal_integrand(system, n_max, xi, omega, r_g, th_g, component="vertical"):
    """Per-mode integrand of the receiver displacement per unit downward invert force.

    Parameters
    ----------
    system : System
    n_max : int
        Ring modes 0..n_max.
    xi : ndarray, shape (M,)
        Axial wavenumbers [1/m].
    omega : float
        Angular frequency [rad/s].
    r_g, th_g : ndarray, shape (G,)
        Receiver radii [m] (>= the soil radius) and angles from the invert [rad].
    component : {'vertical', 'horizontal'}
        'vertical': positive downward; 'horizontal': along +y (theta increasing from the invert).

    Returns
    -------
    ndarray of complex, shape (n_max + 1, M, G)
        Mode-n contribution to the wavenumber-domain displacement u~(xi) [m^2/N] (the transform
        over x of the displacement per unit force).
    """
    xi = np.asarray(xi, dtype=float)
    out = np.empty((n_max + 1, xi.size, len(r_g)), dtype=complex)
    n = np.arange(n_max + 1)[:, None]
    radii, inv = np.unique(np.asarray(r_g, dtype=float), return_inverse=True)
    for s in range(0, xi.size, _CHUNK):
        sl = slice(s, s + _CHUNK)
        ua = interface_displacement(system, n_max, xi[sl], omega)
        fld = soil_field(system, ua, xi[sl], omega, radii)          # (R, N, M, 2)
        for g, (ir, th) in enumerate(zip(inv, th_g)):
            ut, ur = fld[ir, ..., 0], fld[ir, ..., 1]
            cr, st = ur * np.cos(n * th), ut * np.sin(n * th)
            if component == "vertical":
                out[:, sl, g] = np.cos(th) * cr - np.sin(th) * st
            else:
                out[:, sl, g] = np.sin(th) * cr + np.cos(th) * st
    return out


def _initial_nodes(system, omega, r_min):
    soil = system.soil
    kp = abs(np.sqrt(soil.kp2(omega) + 0j).real)
    ks = abs(np.sqrt(soil.ks2(omega) + 0j).real)
    eta = max(abs(soil.mu.imag / soil.mu.real), 0.01)
    d = r_min - system.a_soil
    xi_max = 1.5 * ks + 40.0 / max(d, 0.25 * system.a_soil)
    breaks = {0.0, xi_max}
    for k in (kp, ks):
        for f in (1 - 3 * eta, 1.0, 1 + 3 * eta):
            if 0 < f * k < xi_max:
                breaks.add(f * k)
    breaks = np.array(sorted(breaks))
    nodes = np.concatenate([np.linspace(a, b, _N0, endpoint=False) for a, b in zip(breaks[:-1], breaks[1:])]
                           + [breaks[-1:]])
    return nodes, xi_max


class _Integrator:
    """Samples of the per-mode integrand on a growing, sorted node set, and their integrals."""

    def __init__(self, system, omega, r_g, th_g, x, gidx, component):
        self.args = (system, omega, np.asarray(r_g), np.asarray(th_g))
        self.component = component
        self.x, self.gidx = np.asarray(x, dtype=float), np.asarray(gidx)
        self.nodes = np.empty(0)
        self.f = None                     # (N, P, G)
        self.n_max = -1

    def sample(self, xi, n_max=None):
        system, omega, r_g, th_g = self.args
        return modal_integrand(system, self.n_max if n_max is None else n_max, xi, omega, r_g, th_g,
                               self.component)

    def set_modes(self, n_max):
        self.n_max = n_max
        self.f = self.sample(self.nodes)

    def insert(self, xi, f_new):
        nodes = np.concatenate([self.nodes, xi])
        order = np.argsort(nodes, kind="stable")
        self.nodes = nodes[order]
        self.f = np.concatenate([self.f, f_new], axis=1)[:, order] if self.f is not None else f_new
        return np.argsort(order)          # new position of every old/new node

    def evaluate(self, x, gidx, chunk=2048):
        """Mode-summed integrals at arbitrary receivers (x, group), shape (X,)."""
        f_sum = self.f.sum(0)
        out = np.empty(len(x), dtype=complex)
        for s in range(0, len(x), chunk):
            W = filon_cos_weights(self.nodes, x[s:s + chunk]) / np.pi
            out[s:s + chunk] = np.einsum("xp,px->x", W, f_sum[:, gidx[s:s + chunk]])
        return out

    def per_mode(self):
        """Integrals (1/pi) int f_n cos(xi x) dxi per mode and receiver, shape (N, X)."""
        W = filon_cos_weights(self.nodes, self.x) / np.pi          # (X, P)
        return np.einsum("xp,npx->nx", W, self.f[:, :, self.gidx])


def _levels(values, gidx, scale):
    """Reference level per receiver: its own |u| ('each') or the peak of its group ('peak')."""
    mag = np.abs(values)
    if scale == "peak":
        peak = np.zeros(gidx.max() + 1)
        np.maximum.at(peak, gidx, mag)
        return peak[gidx]
    return mag


def synthesize(system, omega, r_g, th_g, x, gidx, tol=1e-3, scale="each", component="vertical",
               control=None):
    """Receiver displacement per unit downward invert force at one frequency, converged to ``tol``.

    Parameters
    ----------
    system : System
    omega : float
        Angular frequency [rad/s], > 0.
    r_g, th_g : ndarray, shape (G,)
        Distinct receiver positions in the cross-section: radius [m] and angle from the invert [rad].
    x : ndarray, shape (X,)
        Axial distance of each receiver from the load [m].
    gidx : ndarray of int, shape (X,)
        Cross-section group of each receiver.
    tol : float
        Relative tolerance on every receiver's level.
    scale : {'each', 'peak'}
        Level the tolerance refers to: each receiver's own |u|, or the largest |u| among the
        receivers of the same cross-section (use 'peak' for tables over many separations x).
    component : {'vertical', 'horizontal'}
    control : (ndarray, ndarray), optional
        (x, gidx) of the receivers that steer the convergence control (default: all); the
        result is still returned at every receiver. With ``scale='peak'`` a few short
        separations per cross-section suffice: the error bound does not depend on x.

    Returns
    -------
    u : ndarray of complex, shape (X,)
        Displacement [m/N] (vertical: + downward).
    info : dict
        ``n_modes``, ``n_xi``, ``xi_max`` [1/m], ``converged`` (bool).
    """
    x, gidx = np.asarray(x, dtype=float), np.asarray(gidx)
    cx, cg = (x, gidx) if control is None else control
    integ = _Integrator(system, omega, r_g, th_g, cx, cg, component)
    r_min = float(np.min(r_g))
    nodes, xi_max = _initial_nodes(system, omega, r_min)
    integ.insert(nodes, np.empty((0, nodes.size, len(r_g))))
    ks_a = abs(np.sqrt(system.soil.ks2(omega) + 0j).real) * system.a_soil
    n_max = min(math.ceil(ks_a) + 4, MAX_MODES - 1)
    integ.set_modes(n_max)
    n_ok = _converge_modes(integ, tol, scale)
    xi_ok = _refine(integ, tol, scale, np.arange(integ.nodes.size - 1))
    tail_ok = True
    for _ in range(12):                        # xi_max * 1.5^12 ~ 130 xi_max at most
        tail_ok, new = _extend_tail(integ, tol, scale, r_min, system.a_soil)
        if new is None:
            break
        xi_ok = _refine(integ, tol, scale, new) and xi_ok
    else:
        tail_ok = False
    if not _modes_ok(integ, tol, scale):       # modes added on the final grid: check it once more
        n_ok = _converge_modes(integ, tol, scale)
        xi_ok = _refine(integ, tol, scale, np.arange(integ.nodes.size - 1))
    converged = bool(n_ok and xi_ok and tail_ok and _modes_ok(integ, tol, scale))
    u = integ.per_mode().sum(0) if control is None else integ.evaluate(x, gidx)
    return u, {"n_modes": integ.n_max + 1, "n_xi": int(integ.nodes.size),
               "xi_max": float(integ.nodes[-1]), "converged": bool(converged)}


def mode_remainder(c):
    """Estimated magnitude of the ring-mode terms beyond the last, per receiver.

    Parameters
    ----------
    c : ndarray, shape (N, X)
        Contribution of each mode n = 0..N-1.

    Returns
    -------
    ndarray, shape (X,)
        ``|c_N-1| rho / (1 - rho)`` (geometric tail), with the per-mode decay ratio rho taken from
        pairs of the last four modes (pairs absorb the sign alternation of cos n theta), plus
        ``|c_N-1|`` itself; infinite if the terms do not decay. Slowly converging series (the
        driving point, rho -> 1) thus need many more modes than 'last term < tol' would give.
    """
    m = np.abs(c)
    if m.shape[0] < 4:
        return np.full(m.shape[1], np.inf)
    a, b = m[-1] + m[-2], m[-3] + m[-4]
    with np.errstate(divide="ignore", invalid="ignore"):
        rho = np.sqrt(np.where(b > 0, a / b, 0.0))
        tail = np.where(rho < 1, m[-1] * rho / (1 - rho), np.inf)
    return np.where(a == 0, 0.0, tail + m[-1])


def _modes_ok(integ, tol, scale):
    I = integ.per_mode()
    level = _levels(I.sum(0), integ.gidx, scale)
    return bool(np.all(mode_remainder(I) <= tol * level))


def _converge_modes(integ, tol, scale):
    while not _modes_ok(integ, tol, scale):
        if integ.n_max >= MAX_MODES - 1:
            return False
        integ.set_modes(min(integ.n_max + max(3, integ.n_max // 2), MAX_MODES - 1))
    return True


def _group_levels(integ, scale):
    level = _levels(integ.per_mode().sum(0), integ.gidx, scale)
    g_level = np.full(integ.f.shape[2], np.inf)
    np.minimum.at(g_level, integ.gidx, level)
    return g_level


def _refine(integ, tol, scale, active):
    """Bisect the ``active`` intervals (indices into the sorted nodes) until each passes."""
    while active.size:
        if integ.nodes.size + active.size > MAX_NODES:
            return False
        g_level = _group_levels(integ, scale)
        nodes = integ.nodes
        mids = 0.5 * (nodes[active] + nodes[active + 1])
        f_mid = integ.sample(mids)
        f_sum, fm_sum = integ.f.sum(0), f_mid.sum(0)
        err = interpolation_error(nodes, f_sum, active, fm_sum) / np.pi              # (Q, G)
        h = (nodes[active + 1] - nodes[active])[:, None]
        # share of the error budget: by length, or by the interval's weight in int |f| (so a
        # narrow peak may carry its proportional error; the shares sum to <= 2 over the range)
        mag = np.abs(f_sum)
        area = np.sum(0.5 * (mag[1:] + mag[:-1]) * np.diff(nodes)[:, None], axis=0)   # (G,)
        local = np.maximum(np.maximum(mag[active], mag[active + 1]), np.abs(fm_sum))
        share = np.maximum(h / nodes[-1], h * local / np.where(area > 0, area, np.inf))
        # intervals narrower than H_MIN * xi_max are accepted: they carry < 1e-7 of the range,
        # and below that the integrand's own rounding noise (quasi-static corner) would be chased
        bad = np.any(err > 0.5 * tol * g_level * share, axis=1) & (h[:, 0] > H_MIN * nodes[-1])
        pos = integ.insert(mids, f_mid)
        # a refined interval [i, i+1] is now [pos(i), pos(mid)] and [pos(mid), pos(i+1)]
        left = pos[active[bad]]
        mid_pos = pos[nodes.size + np.flatnonzero(bad)]
        active = np.sort(np.concatenate([left, mid_pos]))
    return True


def _extend_tail(integ, tol, scale, r_min, a):
    """Grow xi_max by 1.5 if the estimated tail exceeds tol/2; returns (ok, new interval indices)."""
    g_level = _group_levels(integ, scale)
    xi_max = integ.nodes[-1]
    f_end = np.abs(integ.f[:, -1, :].sum(0)) / np.pi
    d = r_min - a
    tail = f_end * (min(xi_max, 1.0 / d) if d > 0 else xi_max)
    if np.all(tail <= 0.5 * tol * g_level):
        return True, None
    if integ.nodes.size + _N0 > MAX_NODES:
        return False, None
    new = np.linspace(xi_max, 1.5 * xi_max, _N0 + 1)[1:]
    integ.insert(new, integ.sample(new))
    return True, np.arange(integ.nodes.size - 1 - _N0, integ.nodes.size - 1)
