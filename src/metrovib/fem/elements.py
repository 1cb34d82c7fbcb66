"""Euler–Bernoulli beam element physics: Hermite shape functions and element matrices.

Pure functions, no state. Conventions (docs/model.md §1–2): the transverse displacement ``v`` is
positive downward and the nodal rotation is ``theta = dv/dx``. The element DOF order is
``[v_i, theta_i, v_j, theta_j]``; with ``xi = x / l``

    N = [1 - 3 xi^2 + 2 xi^3,  l (xi - 2 xi^2 + xi^3),  3 xi^2 - 2 xi^3,  l (xi^3 - xi^2)]

These replace the paper's inconsistent Eqs. (2)–(11).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "hermite_shape",
    "hermite_shape_dx",
    "beam_stiffness",
    "beam_mass",
    "layer_matrix",
    "shear_parameter",
    "timoshenko_shape",
    "timoshenko_shape_dx",
    "timoshenko_stiffness",
    "timoshenko_mass",
]

_CONSISTENT = np.array(
    [
        [156.0, 22.0, 54.0, -13.0],
        [22.0, 4.0, 13.0, -3.0],
        [54.0, 13.0, 156.0, -22.0],
        [-13.0, -3.0, -22.0, 4.0],
    ]
)


def _length_scaling(l: float) -> np.ndarray:
    """Matrix of powers of ``l`` that multiply the rotation rows/columns."""
    s = np.array([1.0, l, 1.0, l])
    return np.outer(s, s)


def hermite_shape(xi, l: float) -> np.ndarray:
    """Cubic Hermite shape functions at local coordinates ``xi = x / l`` in [0, 1].

    Parameters
    ----------
    xi : float or array_like
        Local coordinate(s), dimensionless.
    l : float
        Element length [m].

    Returns
    -------
    ndarray, shape (..., 4)
        ``N`` such that ``v(x) = N @ [v_i, theta_i, v_j, theta_j]`` [-, m, -, m].
    """
    xi = np.asarray(xi, dtype=float)
    xi2 = xi * xi
    xi3 = xi2 * xi
    return np.stack(
        [1.0 - 3.0 * xi2 + 2.0 * xi3, l * (xi - 2.0 * xi2 + xi3), 3.0 * xi2 - 2.0 * xi3, l * (xi3 - xi2)],
        axis=-1,
    )


def hermite_shape_dx(xi, l: float) -> np.ndarray:
    """First derivative ``dN/dx`` of the Hermite shape functions [1/m, -, 1/m, -].

    Parameters
    ----------
    xi : float or array_like
        Local coordinate(s) ``xi = x / l``, dimensionless, in [0, 1].
    l : float
        Element length [m].

    Returns
    -------
    ndarray, shape (..., 4)
        ``dN/dx`` such that ``theta(x) = dv/dx = dN/dx @ [v_i, theta_i, v_j, theta_j]``.
    """
    xi = np.asarray(xi, dtype=float)
    xi2 = xi * xi
    return np.stack(
        [(-6.0 * xi + 6.0 * xi2) / l, 1.0 - 4.0 * xi + 3.0 * xi2, (6.0 * xi - 6.0 * xi2) / l, 3.0 * xi2 - 2.0 * xi],
        axis=-1,
    )


def beam_stiffness(EI: float, l: float) -> np.ndarray:
    """Element bending stiffness matrix ``EI/l^3 [[12, 6l, -12, 6l], ...]`` [N/m, N, N m].

    Parameters
    ----------
    EI : float
        Bending stiffness [N m^2].
    l : float
        Element length [m].
    """
    k = np.array(
        [
            [12.0, 6.0, -12.0, 6.0],
            [6.0, 4.0, -6.0, 2.0],
            [-12.0, -6.0, 12.0, -6.0],
            [6.0, 2.0, -6.0, 4.0],
        ]
    )
    scale = np.array([1.0, l, 1.0, l])
    return EI / l**3 * k * np.outer(scale, scale)


def beam_mass(rho_a: float, l: float) -> np.ndarray:
    """Consistent element mass matrix ``rhoA l/420 [[156, 22l, 54, -13l], ...]`` [kg, kg m, kg m^2].

    Parameters
    ----------
    rho_a : float
        Mass per unit length [kg/m].
    l : float
        Element length [m].
    """
    return rho_a * l / 420.0 * _CONSISTENT * _length_scaling(l)


def layer_matrix(k: float, l: float) -> np.ndarray:
    """Consistent element matrix of a continuous elastic (or viscous) layer under a beam.

    The energy ``1/2 ∫ k v^2 dx`` over the element gives the same pattern as the mass matrix with
    ``rhoA`` replaced by ``k`` (docs/model.md §2; the paper's Eq. 10 mislabels it with rho).

    Parameters
    ----------
    k : float
        Layer stiffness per unit length [N/m^2] (or damping per unit length [N s/m^2]).
    l : float
        Element length [m].
    """
    return beam_mass(k, l)


# --------------------------------------------------------------------------- Timoshenko
def shear_parameter(EI: float, kGA: float, l: float) -> float:
    """``phi = 12 EI / (kappa G A l^2)`` [-] of a Timoshenko element of length ``l`` [m].

    Parameters
    ----------
    EI : float
        Bending stiffness [N m^2].
    kGA : float
        Shear stiffness kappa G A [N].
    l : float
        Element length [m].
    """
    return 12.0 * EI / (kGA * l * l)


def timoshenko_shape(xi, l: float, phi: float) -> np.ndarray:
    """Interdependent-interpolation (IIE) shape functions of the transverse displacement of a
    Timoshenko element (Friedman & Kosmatka 1993); ``phi = 0`` gives :func:`hermite_shape`.

    Parameters
    ----------
    xi : float or array_like
        Local coordinate(s) x / l, dimensionless.
    l : float
        Element length [m].
    phi : float
        Shear parameter 12 EI / (kappa G A l^2) [-].
    """
    xi = np.asarray(xi, dtype=float)
    xi2 = xi * xi
    xi3 = xi2 * xi
    d = 1.0 + phi
    return np.stack(
        [(1.0 - 3.0 * xi2 + 2.0 * xi3 + phi * (1.0 - xi)) / d,
         l * (xi - 2.0 * xi2 + xi3 + 0.5 * phi * (xi - xi2)) / d,
         (3.0 * xi2 - 2.0 * xi3 + phi * xi) / d,
         l * (xi3 - xi2 - 0.5 * phi * (xi - xi2)) / d], axis=-1)


def timoshenko_shape_dx(xi, l: float, phi: float) -> np.ndarray:
    """``dN/dx`` of :func:`timoshenko_shape` [1/m, -, 1/m, -].

    Parameters
    ----------
    xi : float or array_like
        Local coordinate(s) x / l, dimensionless.
    l : float
        Element length [m].
    phi : float
        Shear parameter [-].
    """
    xi = np.asarray(xi, dtype=float)
    xi2 = xi * xi
    d = 1.0 + phi
    return np.stack(
        [(-6.0 * xi + 6.0 * xi2 - phi) / (l * d),
         (1.0 - 4.0 * xi + 3.0 * xi2 + 0.5 * phi * (1.0 - 2.0 * xi)) / d,
         (6.0 * xi - 6.0 * xi2 + phi) / (l * d),
         (3.0 * xi2 - 2.0 * xi - 0.5 * phi * (1.0 - 2.0 * xi)) / d], axis=-1)


def timoshenko_stiffness(EI: float, kGA: float, l: float) -> np.ndarray:
    """Timoshenko element stiffness (bending + shear, exact for the IIE element) [N/m, N, N m].

    Parameters
    ----------
    EI : float
        Bending stiffness [N m^2].
    kGA : float
        Shear stiffness kappa G A [N].
    l : float
        Element length [m].
    """
    p = shear_parameter(EI, kGA, l)
    k = np.array([[12.0, 6.0, -12.0, 6.0],
                  [6.0, 4.0 + p, -6.0, 2.0 - p],
                  [-12.0, -6.0, 12.0, -6.0],
                  [6.0, 2.0 - p, -6.0, 4.0 + p]])
    return EI / ((1.0 + p) * l ** 3) * k * _length_scaling(l)


def timoshenko_mass(rho_a: float, rho_i: float, phi: float, l: float) -> np.ndarray:
    """Consistent Timoshenko element mass: translation (rhoA) + rotary inertia (rhoI) [kg, kg m, kg m^2].

    Parameters
    ----------
    rho_a : float
        Mass per unit length [kg/m].
    rho_i : float
        Rotary inertia per unit length rho I [kg m].
    phi : float
        Shear parameter [-].
    l : float
        Element length [m].
    """
    p, p2 = phi, phi * phi
    a = 13 / 35 + 7 * p / 10 + p2 / 3
    b = 11 / 210 + 11 * p / 120 + p2 / 24
    c = 9 / 70 + 3 * p / 10 + p2 / 6
    d = 13 / 420 + 3 * p / 40 + p2 / 24
    e = 1 / 105 + p / 60 + p2 / 120
    f = 1 / 140 + p / 60 + p2 / 120
    mt = np.array([[a, b, c, -d], [b, e, d, -f], [c, d, a, -b], [-d, -f, -b, e]])
    g = 6 / 5
    h = 1 / 10 - p / 2
    i = 2 / 15 + p / 6 + p2 / 3
    j = -1 / 30 - p / 6 + p2 / 6
    mr = np.array([[g, h, -g, h], [h, i, -h, j], [-g, -h, g, -h], [h, j, -h, i]])
    s = _length_scaling(l)
    return (rho_a * l * mt * s + rho_i / l * mr * s) / (1.0 + p) ** 2
