"""Rayleigh waves: the closed-form speed of a homogeneous half-space and layered dispersion curves.

The layered curves are the zeros, in phase velocity c = omega / k, of the determinant of the
undamped global P-SV stiffness (free surface, no load): a non-trivial motion without any applied
traction. For real k and c below the half-space shear speed every term of that determinant is real
(the layer stiffness is even in the vertical wavenumbers; the half-space's are real there).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from .layered_params import LayeredSoilParams
from .stiffness import discretise, global_stiffness

__all__ = ["rayleigh_speed", "rayleigh_dispersion", "stiffness_determinant"]


def rayleigh_speed(poisson, cs):
    """Rayleigh wave speed of a homogeneous elastic half-space [m/s] (closed form).

    Cardano's solution of the Rayleigh cubic in ``x = (c_R / c_s)^2``,
    ``x^3 - 8 x^2 + (24 - 16 kappa) x - 16 (1 - kappa) = 0`` with
    ``kappa = (c_s / c_p)^2 = (1 - 2 nu) / (2 (1 - nu))``; its single root in (0, 1) is taken.

    Parameters
    ----------
    poisson : float
        Poisson's ratio [-], in (-1, 0.5).
    cs : float or complex
        Shear wave speed [m/s]; a complex (damped) ``c_s sqrt(1 + i eta)`` gives the damped
        Rayleigh speed (the ratio c_R / c_s depends on nu only).
    """
    nu = float(poisson)
    if not -1.0 < nu < 0.5:
        raise ValueError(f"poisson = {nu} must lie in (-1, 0.5)")
    kap = (1.0 - 2.0 * nu) / (2.0 * (1.0 - nu))
    a, b, c = -8.0, 24.0 - 16.0 * kap, -16.0 * (1.0 - kap)
    p = b - a * a / 3.0
    q = 2.0 * a ** 3 / 27.0 - a * b / 3.0 + c
    disc = q * q / 4.0 + p ** 3 / 27.0
    if disc > 0:                                   # one real root
        s = np.sqrt(disc)
        roots = [np.cbrt(-q / 2.0 + s) + np.cbrt(-q / 2.0 - s)]
    else:                                          # three real roots (p < 0)
        m = 2.0 * np.sqrt(-p / 3.0)
        phi = np.arccos(np.clip(3.0 * q / (p * m), -1.0, 1.0)) / 3.0
        roots = [m * np.cos(phi - 2.0 * np.pi * j / 3.0) for j in range(3)]
    xs = [t - a / 3.0 for t in roots]
    x = min((v for v in xs if 0.0 < v < 1.0), key=lambda v: abs(v - 0.9))
    return np.sqrt(x) * cs


def stiffness_determinant(profile, omega, c):
    """Sign-preserving, tamed determinant of the undamped P-SV global stiffness at phase speeds c.

    Returns ``Re(sign det K) |det K|^(1/n)`` (n = matrix size), shape (m,), for ``k = omega / c``.
    The n-th root keeps the value in a range brentq handles; zeros and sign changes are unchanged.

    Parameters
    ----------
    profile : Profile
        Discretised layered soil.
    omega : float
        Angular frequency [rad/s].
    c : array_like, shape (m,)
        Phase speeds [m/s], > 0.
    """
    c = np.atleast_1d(np.asarray(c, dtype=float))
    kg = global_stiffness(profile, omega / c, omega, "psv")
    sign, logabs = np.linalg.slogdet(kg)
    return np.real(sign) * np.exp(logabs / kg.shape[-1])


def _speed_window(soil):
    cr = [rayleigh_speed(la.nu, la.cs) for la in soil.layers]
    lo = 0.8 * min(cr)
    hi = soil.layers[-1].cs if not soil.bedrock else max(la.cp for la in soil.layers)
    return lo, hi


def rayleigh_dispersion(soil: LayeredSoilParams, freqs, n_modes: int = 1, c_range=None,
                        n_scan: int = 400):
    """Phase velocities of the Rayleigh (P-SV) modes of the undamped layered soil [m/s].

    Parameters
    ----------
    soil : LayeredSoilParams
        Layered profile (loss factors are ignored).
    freqs : array_like, shape (n_f,)
        Frequencies [Hz], > 0.
    n_modes : int
        Number of modes, fundamental first (slowest).
    c_range : (float, float), optional
        Phase-speed search window [m/s]. Default: 0.8 x the smallest layer Rayleigh speed up to
        the half-space shear speed (modes faster than that leak and are not real roots), or up to
        the largest c_p on bedrock.
    n_scan : int
        Points of the bracketing scan (uniform in c); roots closer than one step can be missed.

    Returns
    -------
    ndarray, shape (n_f, n_modes)
        Phase velocity [m/s]; NaN where the mode is not found (below its cut-off).
    """
    freqs = np.atleast_1d(np.asarray(freqs, dtype=float))
    profile = discretise(soil, damping=False)
    lo, hi = c_range if c_range is not None else _speed_window(soil)
    grid = np.linspace(lo, hi * (1.0 - 1e-9), n_scan)
    out = np.full((freqs.size, n_modes), np.nan)
    for i, f in enumerate(freqs):
        omega = 2.0 * np.pi * f
        vals = stiffness_determinant(profile, omega, grid)
        roots = []
        for j in np.nonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) < 0)[0]:
            g = lambda c: stiffness_determinant(profile, omega, c)[0]   # noqa: E731
            r = brentq(g, grid[j], grid[j + 1], xtol=1e-12 * grid[j], rtol=1e-13)
            if abs(g(r)) <= min(abs(vals[j]), abs(vals[j + 1])):     # a zero, not a pole
                roots.append(r)
            if len(roots) == n_modes:
                break
        out[i, :len(roots)] = roots
    return out
