"""Wavenumber quadrature: Filon weights for piecewise-linear integrands times cos(xi x).

For samples f_j at nodes xi_0 < ... < xi_P, the integral of the piecewise-linear interpolant times
cos(xi x) is exact, whatever x (no aliasing of the oscillation, so one set of samples serves
every separation x along the tunnel). Per interval [a, b], h = b - a, m = (a + b)/2:
``w_a += -a sinc(a x) + m sinc(m x) sinc(h x / 2)``, ``w_b += b sinc(b x) - m sinc(m x) sinc(h x / 2)``
with sinc(t) = sin t / t; at x = 0 this is the trapezoidal rule.
"""

from __future__ import annotations

import numpy as np

__all__ = ["filon_cos_weights", "interpolation_error"]


def _sinc(t):
    return np.sinc(t / np.pi)


def filon_cos_weights(nodes, x):
    """Weights W with ``integral_{xi_0}^{xi_P} f(xi) cos(xi x) dxi ~= W @ f``.

    Parameters
    ----------
    nodes : ndarray, shape (P + 1,)
        Strictly increasing wavenumbers [1/m].
    x : ndarray, shape (X,)
        Axial distances [m].

    Returns
    -------
    ndarray, shape (X, P + 1)
        Weights [1/m].
    """
    nodes = np.asarray(nodes, dtype=float)
    x = np.asarray(x, dtype=float)[:, None]
    a, b = nodes[:-1], nodes[1:]
    m, h = 0.5 * (a + b), b - a
    common = m * _sinc(m * x) * _sinc(0.5 * h * x)
    W = np.zeros((x.shape[0], nodes.size))
    W[:, :-1] += -a * _sinc(a * x) + common
    W[:, 1:] += b * _sinc(b * x) - common
    return W


def interpolation_error(nodes, f, mid, fmid):
    """Local error indicator of linear interpolation on each interval.

    Parameters
    ----------
    nodes : ndarray, shape (P + 1,)
        Sorted nodes.
    f : ndarray, shape (P + 1, G)
        Samples at the nodes.
    mid : ndarray of int, shape (Q,)
        Indices i of the intervals [xi_i, xi_{i+1}] whose midpoint was sampled.
    fmid : ndarray, shape (Q, G)
        Samples at those midpoints.

    Returns
    -------
    ndarray, shape (Q, G)
        ``|f_mid - (f_i + f_{i+1})/2| h``: a bound (to first order) on the integral of
        |f - linear interpolant| over the interval before the midpoint is added.
    """
    h = (nodes[mid + 1] - nodes[mid])[:, None]
    return np.abs(fmid - 0.5 * (f[mid] + f[mid + 1])) * h
