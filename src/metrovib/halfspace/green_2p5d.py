"""The layered soil's 2.5D (Cartesian) transfer: the 3x3 displacement transfer at fixed xi_x.

:func:`transfer_xy` gives the transfer at wavenumbers ``(xi_x, xi_y)``; :func:`transfer_2p5d`
integrates it over xi_y to the lateral offset ``y`` (the route the tunnel in the half-space uses).
When source and receiver share a depth the static limit ``C / sqrt(k^2 + kappa^2)`` and its
rotations are subtracted before integration and added back in closed form (their xi_y transforms
are K0, K1 and exp terms); the wavenumber range and its break points are those of
:mod:`metrovib.halfspace.green`.
"""

from __future__ import annotations

import numpy as np
from scipy.special import k0, k1

from .green import _characteristic_k, _check_damping, _edges, _same_depth_cap
from .adaptive_quadrature import integrate_to_infinity
from .kernels import cartesian_transfer, static_asymptote
from .layered_params import LayeredSoilParams
from .stiffness import discretise

__all__ = ["transfer_xy", "transfer_2p5d"]


def transfer_xy(soil: LayeredSoilParams, xi_x, xi_y, freq: float, source_depth: float,
                receiver_depth: float):
    """Cartesian wavenumber-domain transfer ``G(xi_x, xi_y, omega; z_s, z_r)``, shape (n, 3, 3).

    ``G = ∫∫ u exp(-i (xi_x x + xi_y y)) dx dy`` of the displacement at depth z_r due to a unit
    point force at (0, 0, z_s); ``G[..., a, b]`` is displacement a per force b, components
    (x, y, z down) [m^3/N].
    Damping may be zero here (no integration), but undamped kernels are singular at the poles.

    Parameters
    ----------
    soil : LayeredSoilParams
        Layered profile.
    xi_x, xi_y : array_like
        Wavenumbers along x and y [1/m]; broadcast to shape (n,), not both zero.
    freq : float
        Frequency [Hz], > 0.
    source_depth : float
        Source depth z_s below the surface [m].
    receiver_depth : float
        Receiver depth z_r below the surface [m].

    Returns
    -------
    G : ndarray of complex, shape (n, 3, 3)
        Transfer matrices [m^3/N], components (x, y, z down).
    """
    profile = discretise(soil, [source_depth, receiver_depth])
    omega = 2.0 * np.pi * freq
    return cartesian_transfer(profile, omega, xi_x, xi_y, profile.node(source_depth),
                              [profile.node(receiver_depth)])[:, 0]


# Entries of the 3x3 transfer that are odd in xi_y (the others are even).
_ODD_Y = np.array([[0, 1, 0], [1, 0, 1], [0, 1, 0]], dtype=bool)


def _asymptote_xy(c, xx, eta, kappa):
    """Regularised static asymptote of the Cartesian transfer, shape (n, 3, 3).

    The large-k limit ``C / k`` of :func:`.kernels.static_asymptote` rotated to (xi_x, xi_y), with
    ``k`` replaced by ``K = sqrt(xi_x^2 + xi_y^2 + kappa^2)`` so that it stays integrable at xi = 0.
    """
    kk2 = xx * xx + eta * eta + kappa * kappa
    k1, k2, k3 = np.sqrt(kk2), kk2, kk2 * np.sqrt(kk2)
    g = np.empty(eta.shape + (3, 3), dtype=complex)
    g[:, 2, 2] = c["zz"] / k1
    g[:, 0, 0] = (c["L"] * xx * xx + c["T"] * eta * eta) / k3
    g[:, 1, 1] = (c["L"] * eta * eta + c["T"] * xx * xx) / k3
    g[:, 0, 1] = g[:, 1, 0] = (c["L"] - c["T"]) * xx * eta / k3
    g[:, 0, 2], g[:, 1, 2] = c["xz"] * xx / k2, c["xz"] * eta / k2
    g[:, 2, 0], g[:, 2, 1] = c["zx"] * xx / k2, c["zx"] * eta / k2
    return g


def _asymptote_2p5d(c, xx, ay, kappa):
    """``1/(2 pi) ∫ _asymptote_xy exp(i xi_y y) dxi_y`` in closed form for y = ay > 0, (n_y, 3, 3).

    With ``a = sqrt(xi_x^2 + kappa^2)``, ``b = |y|``: ``1/K -> K0(ab)/pi``,
    ``xi_x^2/K^3 -> xi_x^2 b K1(ab)/(pi a)``, ``xi_y^2/K^3 -> (K0 - ab K1)/pi``,
    ``xi_x xi_y/K^3 -> i xi_x b K0/pi``, ``xi_x/K^2 -> xi_x e^{-ab}/(2a)``,
    ``xi_y/K^2 -> i e^{-ab}/2`` (odd entries for y > 0; the caller applies sign(y)).
    """
    a = np.sqrt(xx * xx + kappa * kappa)
    ab = a * ay
    kz0, kz1, ex = k0(ab), k1(ab), np.exp(-ab)
    t1 = kz0 / np.pi
    txx = xx * xx * ay * kz1 / (np.pi * a)
    tyy = (kz0 - ab * kz1) / np.pi
    txy = 1j * xx * ay * kz0 / np.pi
    tx, ty = xx * ex / (2.0 * a), 0.5j * ex
    g = np.empty(ay.shape + (3, 3), dtype=complex)
    g[:, 2, 2] = c["zz"] * t1
    g[:, 0, 0] = c["L"] * txx + c["T"] * tyy
    g[:, 1, 1] = c["L"] * tyy + c["T"] * txx
    g[:, 0, 1] = g[:, 1, 0] = (c["L"] - c["T"]) * txy
    g[:, 0, 2], g[:, 1, 2] = c["xz"] * tx, c["xz"] * ty
    g[:, 2, 0], g[:, 2, 1] = c["zx"] * tx, c["zx"] * ty
    return g


def _xi_y_integral(profile, omega, kc, xx, ay, s_nodes, r_node, tol, max_evals):
    """One xi_y integral at xi_x = xx for offsets ``ay`` >= 0, shape (n_src, n_y, 3, 3).

    Either several source nodes, none at the receiver depth, or a single source node at the
    receiver depth (then the regularised static asymptote is subtracted and added back).
    """
    same = len(s_nodes) == 1 and s_nodes[0] == r_node
    dz = min(abs(profile.depths[r_node] - profile.depths[n]) for n in s_nodes)
    kappa = kc.max()
    c = static_asymptote(profile, r_node, omega) if same else None
    cap = _same_depth_cap(profile, r_node, kappa, tol) if same else np.inf
    kcy = np.sqrt(np.maximum(kc ** 2 - xx ** 2, 0.0))
    kcy = kcy[kcy > 0]
    n_src = len(s_nodes)

    def integrand(eta):
        g = cartesian_transfer(profile, omega, xx, eta, list(s_nodes), [r_node])[:, 0]
        if same:                                                 # g: (n, n_src, 3, 3)
            g = g - _asymptote_xy(c, xx, eta, kappa)[:, None]
        arg = eta[:, None] * ay[None, :]
        phase = np.where(_ODD_Y, 1j * np.sin(arg)[..., None, None],
                         np.cos(arg)[..., None, None]) / np.pi          # (n, n_y, 3, 3)
        return (g[:, :, None] * phase[:, None]).reshape(eta.size, -1)

    static = _asymptote_2p5d(c, xx, ay, kappa)[None] if same else None
    edges, tail = _edges(kcy, kappa, dz, ay.max(), tol)
    vals, info = integrate_to_infinity(
        integrand, edges, tol, tail, max_evals=max_evals, cap=cap,
        ref=None if static is None else static.reshape(-1))
    vals = vals.reshape(n_src, ay.size, 3, 3)
    return (vals + static if same else vals), info


def transfer_2p5d(soil: LayeredSoilParams, xi_x, y, freq: float, source_depth,
                  receiver_depth: float, tol: float = 1e-4, max_evals: int = 400_000):
    """2.5D transfer ``G(xi_x, y, omega; z_s, z_r)``: the xi_y integral of the Cartesian transfer.

    ``G(xi_x, y) = 1/(2 pi) ∫ G(xi_x, xi_y) exp(+i xi_y y) dxi_y``, i.e. the forward transform along
    x, ``∫ u(x, y) exp(-i xi_x x) dx``, of the displacement at (x, y, z_r) due to a unit point force
    at (0, 0, z_s). A force distribution ``f(x)`` acting at (x, 0, z_s) then gives
    ``u(x, y) = 1/(2 pi) ∫ G(xi_x, y) F(xi_x) exp(+i xi_x x) dxi_x`` with ``F = ∫ f exp(-i xi_x x) dx``.

    Parity: entries (x, x), (y, y), (z, z), (y, z), (z, y) are even in xi_x, (x, y), (y, x),
    (x, z), (z, x) odd; (x, y), (y, x), (y, z), (z, y) are odd in y, the others even.

    Parameters
    ----------
    soil : LayeredSoilParams
        Layered profile; every loss factor must be > 0.
    xi_x : array_like, shape (n_xi,)
        Wavenumbers along the tunnel [1/m].
    y : array_like, shape (n_y,)
        Horizontal offsets of the receivers from the source [m]; y != 0 when the depths are equal
        (the 2.5D response is log-singular at the source line).
    freq : float
        Frequency [Hz], > 0.
    source_depth : float or array_like, shape (n_src,)
        Source depth(s) below the surface [m]. Several depths share every stiffness solve (one
        factorisation, several right-hand sides); those at the receiver depth are integrated
        separately, with the regularised static asymptote (:func:`_asymptote_xy`) subtracted and
        added back in closed form.
    receiver_depth : float
        Receiver depth below the surface [m].
    tol : float
        Relative tolerance of each xi_y integral (per entry, floored at 1e-3 of the largest).
    max_evals : int
        Maximum number of integrand evaluations [-] per xi_y integral.

    Returns
    -------
    G : ndarray of complex, shape (n_xi, n_y, 3, 3), or (n_xi, n_src, n_y, 3, 3)
        ``G[..., a, b]``: displacement a per unit force b, components (x, y, z) with z **down**
        [m/N x m, i.e. m^2/N per unit of xi_x]. For z up (tunnel axes) flip the signs of the
        (x, z), (y, z), (z, x), (z, y) entries: ``S G S`` with ``S = diag(1, 1, -1)``.
    info : list of QuadInfo
        One per xi_x and integral (the batched depths, then each same-depth source).
    """
    _check_damping(soil)
    single = np.ndim(source_depth) == 0
    zs = np.atleast_1d(np.asarray(source_depth, dtype=float))
    xi_x = np.atleast_1d(np.asarray(xi_x, dtype=float))
    y = np.atleast_1d(np.asarray(y, dtype=float))
    omega = 2.0 * np.pi * freq
    profile = discretise(soil, [*zs, receiver_depth])
    s_nodes = [profile.node(z) for z in zs]
    r_node = profile.node(receiver_depth)
    if r_node in s_nodes and np.any(y == 0):
        raise ValueError("same source and receiver depth: y = 0 is the (log-singular) source line")
    groups = [[j for j, n in enumerate(s_nodes) if n != r_node]]
    groups = [g for g in groups if g] + [[j] for j, n in enumerate(s_nodes) if n == r_node]
    kc = _characteristic_k(soil, omega)
    out = np.zeros((xi_x.size, zs.size, y.size, 3, 3), dtype=complex)
    infos = []
    ay = np.abs(y)
    for i, xx in enumerate(xi_x):
        for grp in groups:
            vals, info = _xi_y_integral(profile, omega, kc, xx, ay, [s_nodes[j] for j in grp],
                                        r_node, tol, max_evals)
            out[i, grp] = vals
            infos.append(info)
    out[..., _ODD_Y] *= np.sign(y)[None, None, :, None]
    return (out[:, 0] if single else out), infos
