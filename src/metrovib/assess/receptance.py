"""Track receptance in the frequency domain (the coupled resonance: :mod:`metrovib.assess.resonance`).

Everything here comes from the same assembled, constrained matrices the time loop uses
(:class:`metrovib.track.track_system.TrackSystem`), without time stepping. For a harmonic force
``F e^{i w t}`` (``e^{+i w t}`` convention, downward positive, docs/model.md §1) the steady state
``u e^{i w t}`` solves

    D(w) u = f F,        D(w) = K - w^2 M + i w C                                   (1)

with ``f`` the consistent (Hermite) load vector of a unit point force on layer ``a`` at ``x``.
The receptance (dynamic compliance) of layer ``b`` at ``x'`` is

    H_ba(x', x; w) = n_b(x')^T D(w)^-1 f_a(x)     [m/N]                            (2)

with ``n_b`` the Hermite interpolation of layer ``b`` at ``x'`` (the same vector as ``f_b``, so
``H`` is reciprocal: ``H_ba(x', x) = H_ab(x, x')``). It is the *point* receptance when
``(b, x') = (a, x)`` and a *transfer* receptance otherwise; ``|H|`` and ``angle(H)`` (phase of
displacement relative to force, 0 quasi-static, -pi/2 at a lightly damped resonance) give
magnitude and phase. ``D(w)`` is complex symmetric and banded (the DOFs are numbered node by
node): each frequency is one banded LU solve (LAPACK ``gbsv`` through
:func:`scipy.linalg.solve_banded`); ``method="splu"`` is the plain sparse-LU twin used in tests.

Validity: the mesh sets the upper frequency. With Hermite cubics the bending wave must span
several elements; on the paper's track (0.6 m elements, one per fastener bay) the free-rail
bending wavelength is 2.0 m at 500 Hz and 1.0 m at 2 kHz, so the receptance above ~500 Hz (the
pinned-pinned region) is a coarse-mesh estimate. The ends are simply supported: evaluate away from
them (the response decays over a few rail "characteristic lengths", ~1-3 m for the rail).
"""

from __future__ import annotations

import numbers

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..engine.banded import half_bandwidth, lapack_band
from ..track.track_system import TrackSystem

__all__ = ["receptance", "receptances", "dynamic_receptance_at", "wheel_receptance", "static_stiffness"]


# ---------------------------------------------------------------- assembly helpers
def _vectors(track: TrackSystem, layer: str, xs) -> np.ndarray:
    """Consistent unit-force vectors (= interpolation vectors) as columns, shape (n_dof, len(xs))."""
    return np.column_stack([track.load_vector(layer, float(x)) for x in np.atleast_1d(xs)])


def _check_freqs(freqs):
    f = np.asarray(freqs, dtype=float)
    if f.ndim > 1 or not np.all(np.isfinite(f)) or np.any(f < 0):
        raise ValueError("freqs: expected a 1-D array of finite frequencies >= 0 [Hz]")
    return np.atleast_1d(f)


class _DynamicStiffness:
    """``K + s C + s^2 M`` for complex ``s`` (``s = i w`` on the frequency axis), solved by band LU."""

    def __init__(self, track: TrackSystem, method: str = "banded"):
        if method not in ("banded", "splu"):
            raise ValueError(f"method: {method!r} is not known; allowed: 'banded', 'splu'")
        self.method = method
        self.M, self.C, self.K = track.M, track.C, track.K
        self.kd = half_bandwidth(self.M, self.C, self.K)
        if method == "banded":
            self.bands = [lapack_band(m, self.kd) for m in (self.K, self.C, self.M)]

    def solve(self, s: complex, rhs: np.ndarray) -> np.ndarray:
        """``(K + s C + s^2 M)^-1 rhs`` for ``rhs`` of shape (n,) or (n, r)."""
        if self.method == "banded":
            bk, bc, bm = self.bands
            ab = bk + s * bc + s * s * bm
            return sla.solve_banded((self.kd, self.kd), ab, rhs.astype(complex),
                                    overwrite_ab=True, check_finite=False)
        lu = spla.splu(sp.csc_matrix(self.K + s * self.C + s * s * self.M, dtype=complex))
        return lu.solve(rhs.astype(complex))


# ---------------------------------------------------------------- receptance
def receptance(track: TrackSystem, layer: str, x: float, freqs, response_layer: str | None = None,
               response_x=None, *, method: str = "banded") -> np.ndarray:
    """Point or transfer receptance ``H(f)`` [m/N] of the track, Eq. (2) of the module docstring.

    Parameters
    ----------
    track : TrackSystem
        The assembled track (``metrovib.build_model(case).track`` or ``track.build_track``).
    layer : str
        Layer loaded by the unit harmonic force (e.g. ``"rail"``).
    x : float
        Position of the force [m].
    freqs : array_like, shape (n_f,)
        Frequencies [Hz], >= 0 (0 gives the static compliance ``n^T K^-1 f``).
    response_layer : str, optional
        Layer whose displacement is returned; default ``layer``.
    response_x : float or array_like of shape (n_r,), optional
        Response position(s) [m]; default ``x`` (point receptance).
    method : {"banded", "splu"}
        Band LU (default, fast) or scipy sparse LU (reference).

    Returns
    -------
    H : ndarray of complex, shape (n_f,) or (n_f, n_r) for an array ``response_x``
        Displacement (+ down) per unit downward force; ``np.abs(H)`` [m/N], ``np.angle(H)`` [rad].
    """
    rl = layer if response_layer is None else response_layer
    rx = x if response_x is None else response_x
    out = receptances(track, layer, x, freqs, [(rl, float(r)) for r in np.atleast_1d(rx)], method=method)
    return out if np.ndim(rx) else out[:, 0]


def receptances(track: TrackSystem, layer: str, x: float, freqs, responses, *,
                method: str = "banded") -> np.ndarray:
    """Receptances to several response points from one solve per frequency.

    ``responses`` is a sequence of ``(layer, x)`` pairs; returns complex ``H`` of shape
    (n_f, len(responses)) [m/N], column j for response j (see :func:`receptance`).

    Parameters
    ----------
    track : TrackSystem
        The assembled track (``metrovib.build_model(case).track`` or ``track.build_track``).
    layer : str
        Layer loaded by the unit harmonic force (e.g. ``"rail"``).
    x : float
        Position of the force [m].
    freqs : array_like, shape (n_f,)
        Frequencies [Hz], >= 0.
    responses : sequence of (str, float)
        ``(layer, x)`` of each response point: layer name and position [m].
    method : {"banded", "splu"}
        Band LU (default, fast) or scipy sparse LU (reference).
    """
    f = _check_freqs(freqs)
    load = track.load_vector(layer, float(x))
    probe = np.column_stack([track.load_vector(lay, float(xr)) for lay, xr in responses])
    dyn = _DynamicStiffness(track, method)
    out = np.empty((f.size, probe.shape[1]), dtype=complex)
    for k, fk in enumerate(f):
        out[k] = probe.T @ dyn.solve(2j * np.pi * fk, load)
    return out


def dynamic_receptance_at(track: TrackSystem, layer: str, x: float, s, *, method="banded"):
    """Point receptance at complex Laplace variables ``s`` [1/s] (``s = 2 pi i f`` on the axis).

    The analytic continuation of :func:`receptance` used to locate coupled poles.

    Parameters
    ----------
    track : TrackSystem
        The assembled track (``metrovib.build_model(case).track`` or ``track.build_track``).
    layer : str
        Layer loaded and observed (e.g. ``"rail"``).
    x : float
        Position of the force and the response [m].
    s : complex or array_like of complex, shape (n_s,)
        Laplace variable(s) [1/s]; ``s = 2j * pi * f`` gives :func:`receptance` at f [Hz].
    method : {"banded", "splu"}
        Band LU (default, fast) or scipy sparse LU (reference).

    Returns
    -------
    ndarray of complex, shape (n_s,)
        ``f^T (K + s C + s^2 M)^-1 f`` [m/N].
    """
    load = track.load_vector(layer, float(x))
    dyn = _DynamicStiffness(track, method)
    s = np.atleast_1d(np.asarray(s, dtype=complex))
    return np.array([load @ dyn.solve(sk, load) for sk in s])


def static_stiffness(track: TrackSystem, layer: str = "rail", x: float | None = None) -> float:
    """Static point stiffness ``1 / (f^T K^-1 f)`` [N/m] of ``layer`` at ``x`` (default mid-track).

    Parameters
    ----------
    track : TrackSystem
        The assembled track (``metrovib.build_model(case).track`` or ``track.build_track``).
    layer : str
        Loaded layer (default ``"rail"``).
    x : float, optional
        Position of the force [m]; default ``0.5 * track.length``.
    """
    x = 0.5 * track.length if x is None else x
    f = track.load_vector(layer, float(x))
    return float(1.0 / (f @ spla.spsolve(sp.csc_matrix(track.K), f)))


# ---------------------------------------------------------------- coupled wheel-track resonance
def wheel_receptance(vehicle_or_wheel_mass, s) -> np.ndarray:
    """Receptance of the wheel [m/N] at Laplace variables ``s``: response of the wheel DOF to a
    downward unit force on it.

    A number is an unsprung mass ``m_w`` [kg] alone (``1 / (m_w s^2)``, i.e. ``-1/(m_w w^2)`` on the
    frequency axis: above the primary-suspension resonance the wheel is a free mass). A
    :class:`metrovib.vehicle.quarter_car.VehicleSystem` gives ``e_w^T (K_v + s C_v + s^2 M_v)^-1 e_w`` of its
    leading wheel (car body, bogie and suspensions included).

    Parameters
    ----------
    vehicle_or_wheel_mass : VehicleSystem or float
        The vehicle (its leading wheel is used) or an unsprung mass per wheel [kg], > 0.
    s : complex or array_like of complex, shape (n_s,)
        Laplace variable(s) [1/s]; ``s = 2j * pi * f`` on the frequency axis, f [Hz].

    Returns
    -------
    ndarray of complex, shape (n_s,)
        Wheel receptance [m/N].
    """
    s = np.atleast_1d(np.asarray(s, dtype=complex))
    if isinstance(vehicle_or_wheel_mass, numbers.Real):
        m = float(vehicle_or_wheel_mass)
        if not m > 0:
            raise ValueError(f"wheel mass: must be > 0 [kg], got {m}")
        return 1.0 / (m * s * s)
    veh = vehicle_or_wheel_mass
    w = int(veh.wheel_dofs[0])
    if w < 0:
        raise ValueError("vehicle: a moving-force vehicle has no wheel mass; give the mass in kg")
    e = np.zeros(veh.n_dof)
    e[w] = 1.0
    return np.array([np.linalg.solve(veh.K + sk * veh.C + sk * sk * veh.M, e)[w] for sk in s])


def _unsprung_mass(vehicle_or_wheel_mass) -> float:
    if isinstance(vehicle_or_wheel_mass, numbers.Real):
        return float(vehicle_or_wheel_mass)
    veh = vehicle_or_wheel_mass
    return float(veh.M[veh.wheel_dofs[0], veh.wheel_dofs[0]])
