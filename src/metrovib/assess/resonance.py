"""The coupled wheel-track (P2-type) resonance and the track's own resonances.

From the receptance of the assembled track (:mod:`metrovib.assess.receptance`): the wheel on its
contact spring couples to the rail receptance ``H(s)``; the coupled resonance is the root of
``1 + (H(s) + 1/k_c) / H_w(s) = 0`` near the peak of ``|H + 1/k_c + H_w|^-1``
(:func:`wheel_track_resonance`); the track's own resonances are the peaks of its point receptance
(:func:`track_resonances`, :func:`resonance_peaks`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..track.track_system import TrackSystem
from .receptance import _unsprung_mass, dynamic_receptance_at, receptance, static_stiffness, wheel_receptance

__all__ = ["WheelTrackResonance", "wheel_track_resonance", "track_resonances", "resonance_peaks"]


@dataclass(frozen=True)
class WheelTrackResonance:
    """The coupled wheel-on-track resonance (P2-type) of one wheel at one position.

    Attributes
    ----------
    frequency : float
        Undamped natural frequency ``|s*| / 2 pi`` of the coupled pole [Hz].
    damped_frequency : float
        ``Im(s*) / 2 pi`` [Hz].
    damping_ratio : float
        ``-Re(s*) / |s*|`` [-].
    peak_frequency : float
        Frequency of the local maximum of ``|P / r|`` nearest the pole [Hz] (NaN if overdamped).
    peak_force_per_roughness : float
        ``max |P / r|`` [N/m]: contact force per unit roughness amplitude at the peak.
    lumped_frequency : float
        Textbook estimate ``sqrt(k_eq / m_w) / 2 pi`` with ``k_eq`` the static track stiffness in
        series with the contact spring [Hz] (track mass ignored; an upper bound).
    freqs, force_per_roughness : ndarray
        Frequency grid [Hz] and the complex transfer ``P / r`` [N/m] on it, for plots.
    x : float
        Wheel position [m].
    """

    frequency: float
    damped_frequency: float
    damping_ratio: float
    peak_frequency: float
    peak_force_per_roughness: float
    lumped_frequency: float
    freqs: np.ndarray
    force_per_roughness: np.ndarray
    x: float


def _characteristic(track, vehicle_or_wheel_mass, k_c, x, s, method):
    """``D(s) = a_W(s) + 1/k_c + a_R(s)``: zero at a pole of the coupled system."""
    return (wheel_receptance(vehicle_or_wheel_mass, s) + 1.0 / k_c
            + dynamic_receptance_at(track, track.contact_layer, x, s, method=method))


def wheel_track_resonance(track: TrackSystem, vehicle_or_wheel_mass, contact_stiffness: float,
                          x: float, fmin: float = 5.0, fmax: float = 500.0, n: int = 400,
                          *, method: str = "banded") -> WheelTrackResonance:
    """The P2-type resonance: unsprung mass on the linearised contact spring on the rail.

    Linearise the contact about the static load, ``P = k_c delta`` with
    ``delta = z_w - z_r + r`` (docs/model.md §1, §5). A wheel with receptance ``a_W`` (force on the
    wheel is ``-P``, so ``z_w = -a_W P``), a rail with point receptance ``a_R`` (``z_r = a_R P``) and
    a roughness ``r e^{i w t}`` give

        P / r = 1 / (a_W + 1/k_c + a_R),     a_W = 1/(m_w s^2) for a free unsprung mass,   (3)

    which peaks where the wheel's negative (mass-like) receptance cancels the positive
    (spring-like) contact and rail compliances. The coupled pole ``s*`` solves

        D(s) = a_W(s) + 1/k_c + a_R(s) = 0                                                   (4)

    in the complex plane (``a_R`` from :func:`dynamic_receptance_at`, the analytic continuation of
    the FE receptance), found by the secant method from the peak of ``|P/r|``. Then
    ``f_n = |s*| / 2 pi`` and ``zeta = -Re s* / |s*|``. The lumped textbook estimate
    ``f = sqrt(k_eq / m_w) / 2 pi``, ``1/k_eq = 1/k_c + 1/K_static`` is returned beside it
    (cf. Jenkins' ``f_P2 = sqrt(K_t / (M_u + M_t)) / 2 pi``, reference-values.md §5.2c).

    Parameters
    ----------
    track : TrackSystem
    vehicle_or_wheel_mass : VehicleSystem or float
        The vehicle (its leading wheel is used) or an unsprung mass per wheel [kg].
    contact_stiffness : float
        Linearised contact stiffness [N/m], e.g. Hertz ``1.5 P0^(1/3) / G`` (~1.2e9 N/m at 70 kN).
    x : float
        Wheel position [m] (over a pad, mid-bay, ...).
    fmin, fmax, n : float, float, int
        Log-spaced search grid [Hz] for the peak of ``|P/r|``.
    method : {"banded", "splu"}
        Solver of the track receptance: band LU (default, fast) or scipy sparse LU (reference).

    Returns
    -------
    WheelTrackResonance
    """
    k_c = float(contact_stiffness)
    if not k_c > 0:
        raise ValueError(f"contact_stiffness: must be > 0 [N/m], got {contact_stiffness}")
    k_eq = 1.0 / (1.0 / k_c + 1.0 / static_stiffness(track, track.contact_layer, x))
    f_lumped = float(np.sqrt(k_eq / _unsprung_mass(vehicle_or_wheel_mass)) / (2 * np.pi))

    def char(s):
        return _characteristic(track, vehicle_or_wheel_mass, k_c, x, s, method)

    s_star = _secant_root(lambda s: char(np.array([s]))[0], 2j * np.pi * f_lumped)
    freqs = np.geomspace(fmin, fmax, n)
    transfer = 1.0 / char(2j * np.pi * freqs)
    f_peak, peak = _refine_peak(char, freqs, np.abs(transfer), abs(s_star) / (2 * np.pi))
    return WheelTrackResonance(
        frequency=float(abs(s_star) / (2 * np.pi)), damped_frequency=float(s_star.imag / (2 * np.pi)),
        damping_ratio=float(-s_star.real / abs(s_star)), peak_frequency=f_peak,
        peak_force_per_roughness=peak, lumped_frequency=float(f_lumped), freqs=freqs,
        force_per_roughness=transfer, x=float(x))


def _refine_peak(char, freqs, mag, f_near):
    """Local maximum of ``|P/r|`` nearest to ``f_near`` [Hz], refined by a bounded scalar search.

    Returns ``(nan, nan)`` when ``|P/r|`` has no local maximum within a factor 1.5 of ``f_near``
    (an overdamped resonance).
    """
    from scipy.optimize import minimize_scalar
    from scipy.signal import argrelmax

    (idx,) = argrelmax(mag)
    idx = idx[np.abs(np.log(freqs[idx] / f_near)) < np.log(1.5)] if idx.size else idx
    if idx.size == 0:
        return float("nan"), float("nan")
    k = int(idx[np.argmin(np.abs(np.log(freqs[idx] / f_near)))])
    lo, hi = freqs[k - 1], freqs[k + 1]
    res = minimize_scalar(lambda f: -abs(1.0 / char(np.array([2j * np.pi * f]))[0]),
                          bounds=(lo, hi), method="bounded", options={"xatol": 1e-5 * lo})
    return float(res.x), float(-res.fun)


def _secant_root(fun, s0, tol=1e-10, max_iter=80):
    """Complex secant iteration for ``fun(s) = 0`` from ``s0`` (and a slightly damped neighbour).

    Steps are limited to 30 % of ``|s|`` so that the iteration stays near the starting resonance.
    """
    s_prev, s = s0, s0 * 1.02 - 0.05 * abs(s0)
    f_prev, f = fun(s_prev), fun(s)
    for _ in range(max_iter):
        if f == 0 or f == f_prev:
            return s
        step = -f * (s - s_prev) / (f - f_prev)
        if abs(step) > 0.3 * abs(s):
            step *= 0.3 * abs(s) / abs(step)
        s_prev, f_prev, s = s, f, s + step
        if not np.isfinite(s):
            break
        f = fun(s)
        if abs(s - s_prev) <= tol * abs(s):
            return s
    raise RuntimeError(f"wheel_track_resonance: the coupled pole did not converge (last s = {s})")


# ---------------------------------------------------------------- track resonances
def track_resonances(track: TrackSystem, layer: str = "rail", x: float | None = None,
                     fmin: float = 1.0, fmax: float = 2000.0, n: int = 800,
                     response_layer: str | None = None, prominence: float = 0.05,
                     *, method: str = "banded"):
    """Peaks of ``|H|`` of a point (or transfer, to ``response_layer``) receptance at ``x``.

    Returns a list of ``(frequency [Hz], |H| [m/N])``, lowest first (see :func:`resonance_peaks`),
    on a log grid of ``n`` frequencies from ``fmin`` to ``fmax``.

    Parameters
    ----------
    track : TrackSystem
        The assembled track (``metrovib.build_model(case).track`` or ``track.build_track``).
    layer : str
        Layer loaded by the unit harmonic force (default ``"rail"``).
    x : float, optional
        Position of the force and of the response [m]; default ``0.5 * track.length``.
    fmin, fmax : float
        Lowest and highest grid frequency [Hz], > 0.
    n : int
        Number of grid frequencies [-].
    response_layer : str, optional
        Layer whose displacement is used, at the same ``x``; default ``layer``.
    prominence : float
        Relative prominence of a peak [-] (see :func:`resonance_peaks`).
    method : {"banded", "splu"}
        Band LU (default, fast) or scipy sparse LU (reference).
    """
    x = 0.5 * track.length if x is None else x
    freqs = np.geomspace(fmin, fmax, n)
    return resonance_peaks(freqs, receptance(track, layer, x, freqs, response_layer, method=method),
                           prominence)


def resonance_peaks(freqs, h, prominence: float = 0.05):
    """Local maxima of ``|h|`` on a log-spaced grid ``freqs`` [Hz] with a relative prominence of at
    least ``prominence`` (in ``log |h|``), refined by a parabola through the neighbours in ``log f``.

    Returns a list of ``(frequency [Hz], |h|)``, lowest frequency first.

    Parameters
    ----------
    freqs : array_like, shape (n_f,)
        Log-spaced frequency grid [Hz], > 0.
    h : array_like, shape (n_f,)
        Response on the grid, real or complex [u], e.g. a receptance [m/N]; only ``|h|`` is used.
    prominence : float
        Minimum relative prominence [-]: a peak must rise by a factor ``1 + prominence`` above
        its surroundings (``log1p(prominence)`` in ``log |h|``).
    """
    from scipy.signal import find_peaks

    freqs = np.asarray(freqs, dtype=float)
    mag = np.abs(np.asarray(h))
    logm, lf = np.log(mag), np.log(freqs)
    idx, _ = find_peaks(logm, prominence=np.log1p(prominence))
    out = []
    for k in idx:
        y0, y1, y2 = logm[k - 1], logm[k], logm[k + 1]
        d = y0 - 2 * y1 + y2
        shift = 0.5 * (y0 - y2) / d if d != 0 else 0.0
        out.append((float(np.exp(lf[k] + shift * 0.5 * (lf[k + 1] - lf[k - 1]))), float(mag[k])))
    return out
