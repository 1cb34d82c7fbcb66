"""Time-step study: one window of a case at dt, dt/2 and dt/4; observed order, Richardson value.

The window (:func:`study_window`) is where the response that matters happens: the leading wheel
from ``window/2`` before the probes (their mean position; the middle of the run without probes)
to ``window/2`` after them plus the wheel span, so every wheel passes the probes. Each run starts
``lead`` metres earlier from static equilibrium (:func:`metrovib.model.window_model`) and the
start-up transient of that static start dies over the lead-in, which is not measured.

The same physical problem is solved at every step: the case is built at each dt with the run
range ending on the same whole number of base steps, so the irregularity under the wheels is the
same function of x (and sampled on the same grid) at every dt, and every quantity is measured at
the same physical times (the base step's, the finer runs subsampled).

For each quantity ``q1, q2, q3`` (at dt, dt/2, dt/4): the observed order
``p = log2(|q1 - q2| / |q2 - q3|)``, the Richardson value ``q3 + (q3 - q2) / (2^p - 1)`` (with
the rule's formal order, 2 for ``gamma = 1/2`` and 1 otherwise, where ``p`` is not a clean
monotone order in 0.5..4) and, from the error model ``e = C dt^p``, the largest dt whose error is
within the tolerance.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass

import numpy as np

from .case.config import Case

__all__ = ["StudyWindow", "Quantity", "DtStudy", "study_window", "window_values", "richardson", "dt_study",
           "WINDOW", "LEAD", "LEVELS"]

#: measured window of the leading wheel's travel [m] (plus the wheel span)
WINDOW = 6.0
#: unmeasured lead-in before the window, where the static start's transient dies [m]
LEAD = 4.0
#: step sizes of the study: dt, dt/2, dt/4
LEVELS = 3


@dataclass(frozen=True)
class StudyWindow:
    """Where the study runs, in steps of the case's own dt.

    Attributes
    ----------
    dt : float
        The case's time step [s].
    n_steps : int
        The case's steps [-] (the run range ends on the last of them at every dt).
    start, first, last : int
        Step where the runs start (static equilibrium), first and last measured step [-].
    x_start, x_first, x_last : float
        The leading wheel's position at those steps [m].
    """

    dt: float
    n_steps: int
    start: int
    first: int
    last: int
    x_start: float
    x_first: float
    x_last: float


@dataclass(frozen=True)
class Quantity:
    """One measured quantity of the study.

    Attributes
    ----------
    name, unit : str
        What it is and its unit (``values`` are in it).
    values : ndarray, shape (LEVELS,)
        The quantity at dt, dt/2, dt/4.
    order : float
        The observed order ``log2(|q1 - q2| / |q2 - q3|)`` [-] (NaN where a change is zero).
    order_used : float
        The order of the extrapolation: ``order``, or the formal order where ``order`` is not clean.
    extrapolated : float
        The Richardson value.
    dt_tol : float
        The largest time step [s] with an estimated error within the tolerance (inf: no change).
    """

    name: str
    unit: str
    values: np.ndarray
    order: float
    order_used: float
    extrapolated: float
    dt_tol: float

    @property
    def changes(self) -> np.ndarray:
        """Relative change per halving ``(q_{k+1} - q_k) / |q_k|`` [-], shape (LEVELS - 1,)."""
        return np.diff(self.values) / np.maximum(np.abs(self.values[:-1]), 1e-300)

    @property
    def errors(self) -> np.ndarray:
        """Estimated relative error ``|q_k - q_R| / |q_R|`` of each step size [-]."""
        return np.abs(self.values - self.extrapolated) / max(abs(self.extrapolated), 1e-300)


@dataclass(frozen=True)
class DtStudy:
    """The outcome of :func:`dt_study`.

    Attributes
    ----------
    dts : tuple of float
        The step sizes [s].
    window : StudyWindow
    tol : float
        The relative tolerance [-].
    formal_order : float
        The Newmark rule's order of accuracy [-] (2 for gamma = 1/2, else 1).
    quantities : tuple of Quantity
    wall_time_s : float
        Wall time of the study [s].
    """

    dts: tuple
    window: StudyWindow
    tol: float
    formal_order: float
    quantities: tuple
    wall_time_s: float

    @property
    def dt_needed(self) -> float:
        """The largest dt [s] that meets the tolerance for every quantity."""
        return float(min(q.dt_tol for q in self.quantities)) if self.quantities else float("inf")


def study_window(case: Case, window: float = WINDOW, lead: float = LEAD) -> StudyWindow:
    """The steps the study runs and measures (module docstring).

    Parameters
    ----------
    case : Case
        A validated case.
    window : float
        Measured travel of the leading wheel [m] (the wheel span is added).
    lead : float
        Unmeasured lead-in before the window [m].

    Returns
    -------
    StudyWindow
    """
    from .model.builder import build_model

    if not window > 0 or not lead >= 0:
        raise ValueError(f"window = {window} m must be > 0 and lead = {lead} m >= 0")
    base = build_model(case)
    run, n = case.run, base.n_steps
    h = run.speed * run.dt
    probes = [p.x for p in case.output.probes]
    centre = float(np.mean(probes)) if probes else 0.5 * (run.x_start + run.x_end)
    span = float(base.vehicle.wheel_offsets.max()) if base.vehicle.n_wheels else 0.0
    first = int(np.clip(np.ceil((centre - 0.5 * window - run.x_start) / h), 0, n - 1))
    last = int(np.clip(np.floor((centre + 0.5 * window + span - run.x_start) / h), first + 1, n))
    start = max(0, first - int(round(lead / h)))
    return StudyWindow(float(run.dt), int(n), start, first, last, run.x_start + start * h, run.x_start + first * h,
                       run.x_start + last * h)


def window_values(case: Case, win: StudyWindow, level: int, engine: str | None = None) -> dict:
    """The measured quantities of the window at ``dt / 2**level``.

    Parameters
    ----------
    case : Case
        The case of ``win``.
    win : StudyWindow
        From :func:`study_window`.
    level : int
        The run uses ``dt / 2**level`` [-].
    engine : str, optional
        ``"compiled"`` or ``"reference"`` (default the case's).

    Returns
    -------
    dict
        ``name -> (value, unit)``: peak contact force [kN], peak rail displacement under the
        wheels (``"rail under wheel peak"``) [mm], each probe's peak absolute and RMS acceleration [m/s^2] over the
        window.

    Raises
    ------
    SimulationError
        When a run fails.
    """
    from .model.builder import build_model, window_model
    from .simulate import run_model

    m = 2 ** level
    run = case.run
    x_end = run.x_start + win.n_steps * (run.speed * run.dt)
    fine = case.updated({"run.dt": run.dt / m, "run.x_end": x_end, "output.every": 1})
    model = build_model(fine)
    if model.n_steps != win.n_steps * m:                      # pragma: no cover (guards the alignment)
        raise ValueError(f"dt study: {model.n_steps} steps at dt/{m}, expected {win.n_steps * m}")
    res = run_model(window_model(model, win.start * m, win.last * m), engine=engine or run.engine)
    rows = slice((win.first - win.start) * m, (win.last - win.start) * m + 1, m)   # the base step's times
    out = {"contact force peak": (float(np.max(res["contact_force"][rows])) / 1e3, "kN"),
           "rail under wheel peak": (1e3 * float(np.max(res["rail_displacement_at_wheel"][rows])), "mm")}
    for i, (lay, x) in enumerate(zip(res.probe_layer, res.probe_x)):
        a = res["acceleration"][rows, i]
        out[f"{lay} @ {x:g} m acc. peak"] = (float(np.max(np.abs(a))), "m/s²")
        out[f"{lay} @ {x:g} m acc. RMS"] = (float(np.sqrt(np.mean(a ** 2))), "m/s²")
    return out


def richardson(values, dt_finest: float, tol: float, formal_order: float) -> tuple[float, float, float, float]:
    """Observed order, order used, Richardson value and the dt meeting ``tol`` of three values.

    Parameters
    ----------
    values : array_like, shape (3,)
        A quantity at dt, dt/2, dt/4.
    dt_finest : float
        The finest step dt/4 [s].
    tol : float
        Relative tolerance [-].
    formal_order : float
        The order used where the observed one is not a clean monotone order in 0.5..4 [-].

    Returns
    -------
    (float, float, float, float)
        ``(p_observed, p_used, q_R, dt_tol)``; ``dt_tol`` [s] is inf when the values do not change.
    """
    q1, q2, q3 = (float(v) for v in values)
    d1, d2 = q2 - q1, q3 - q2
    with np.errstate(divide="ignore", invalid="ignore"):
        p_obs = float(np.log2(abs(d1) / abs(d2))) if d1 != 0 and d2 != 0 else float("nan")
    clean = np.isfinite(p_obs) and 0.5 <= p_obs <= 4.0 and d1 * d2 > 0
    p = p_obs if clean else float(formal_order)
    q_r = q3 + d2 / (2.0 ** p - 1.0)
    e3 = abs(q3 - q_r)
    dt_tol = float("inf") if e3 == 0 else dt_finest * (tol * abs(q_r) / e3) ** (1.0 / p)
    return p_obs, p, q_r, float(dt_tol)


def dt_study(case: Case, *, tol: float = 0.01, window: float = WINDOW, lead: float = LEAD,
             engine: str | None = None) -> DtStudy:
    """Run the window of ``case`` at dt, dt/2 and dt/4 and estimate the time-step error.

    Parameters
    ----------
    case : Case
        A validated case.
    tol : float
        Relative tolerance [-] of the dt estimate (default 1 %).
    window : float
        Measured travel of the leading wheel [m].
    lead : float
        Unmeasured lead-in [m].
    engine : str, optional
        ``"compiled"`` or ``"reference"`` (default the case's).

    Returns
    -------
    DtStudy

    Raises
    ------
    SimulationError
        When a run fails.
    """
    if not tol > 0:
        raise ValueError(f"tol = {tol} must be > 0")
    t0 = _time.perf_counter()
    win = study_window(case, window, lead)
    runs = [window_values(case, win, k, engine) for k in range(LEVELS)]
    formal = 2.0 if case.run.newmark.gamma == 0.5 else 1.0
    dts = tuple(case.run.dt / 2 ** k for k in range(LEVELS))
    quantities = []
    for name, (_, unit) in runs[0].items():
        vals = np.array([r[name][0] for r in runs])
        p_obs, p, q_r, dt_tol = richardson(vals, dts[-1], tol, formal)
        quantities.append(Quantity(name, unit, vals, p_obs, p, q_r, dt_tol))
    return DtStudy(dts, win, float(tol), formal, tuple(quantities), _time.perf_counter() - t0)
