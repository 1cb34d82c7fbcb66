"""Why an engine stopped: :class:`EngineFailure`, and the growth test of the state between chunks.

A run that blows up does not always overflow: an unstable mode that grows slowly (a Newmark rule
just past its stability limit, an unphysical parameter) gives huge but finite numbers that the
kernel's finiteness test never sees. :func:`check_growth` is run by both engines after every chunk
of steps (not every step, so it costs nothing measurable; it only reads the state, so results are
unchanged). It stops the run when a displacement exceeds :func:`growth_bounds`:

    track:   GROWTH_FACTOR * max(d_track, FLOOR),   d_track = max(|u_static|, |u_mid|) + max |r|
    vehicle: GROWTH_FACTOR * max(max |uv_static| + d_track, FLOOR)

with ``u_static`` the static start, ``u_mid`` the static deflection ``K^-1 f`` under the total
wheel load at the middle of the contact layer (the start alone is not enough: a load that enters
over a support starts with no deflection at all) and ``r`` the irregularity under the wheels over
the whole run. The argument: a linear track and vehicle driven by the wheel loads and the
irregularity respond with the static deflection times a dynamic amplification (below ~10 even at
a lightly damped resonance) plus the irregularity the wheel follows (a wheel that leaves the rail
rises by about the irregularity it meets), so a legitimate state stays within a few times
``d_track``; 1000 times that is a state no physical run reaches and an unstable one passes within
a few more steps of exponential growth. ``FLOOR`` (1 um) keeps the bound positive for a run
without load or irregularity. Every example stays below 1 % of its bound.
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .kernel import STATUS_NONFINITE, STATUS_NOT_POSITIVE_DEFINITE

__all__ = ["EngineFailure", "STATUS_DIVERGED", "GROWTH_FACTOR", "growth_bounds", "mid_deflection", "total_load",
           "check_growth"]

#: the state grew beyond :func:`growth_bounds` (a Python-side status, next to the kernel's)
STATUS_DIVERGED = 4
#: how far beyond the static deflection plus the irregularity a state counts as diverged [-]
GROWTH_FACTOR = 1.0e3
#: the smallest reference displacement [m] (a run without load or irregularity)
FLOOR = 1.0e-6


class EngineFailure(RuntimeError):
    """The time loop stopped: ``status`` (non-finite state, no convergence or a diverged state),
    ``step`` and the ``realisation`` (-1 for a single run). The caller turns it into a user-facing
    error.

    For a diverged state (``diverged``), ``body`` is ``"track"`` or ``"vehicle"``, ``dof`` the
    index of the largest displacement in that body's DOFs, ``value`` that displacement [m] (or
    rotation [rad]) and ``bound`` the bound it exceeded [m].
    """

    def __init__(self, status: int, step: int, realisation: int = -1, *, body: str = "", dof: int = -1,
                 value: float = float("nan"), bound: float = float("nan")):
        self.status, self.step, self.realisation = int(status), int(step), int(realisation)
        self.nonfinite = self.status == STATUS_NONFINITE
        self.not_positive_definite = self.status == STATUS_NOT_POSITIVE_DEFINITE
        self.diverged = self.status == STATUS_DIVERGED
        self.body, self.dof, self.value, self.bound = body, int(dof), float(value), float(bound)
        super().__init__(f"engine stopped with status {status} at step {step}")


def growth_bounds(k, mid: float | None = None) -> tuple[float, float]:
    """The displacement bounds [m] of the track and the vehicle DOFs of a run (module docstring).

    Parameters
    ----------
    k : KernelInput
        The run (its track stiffness, contact layer, initial state and irregularity).
    mid : float, optional
        :func:`mid_deflection` of the run's track and load [m] if already known (ensemble members
        share it); default computed.

    Returns
    -------
    (float, float)
        The track and the vehicle bound [m].
    """
    st = k.initial
    if mid is None:
        mid = mid_deflection(k, total_load(k))
    d_track = max(_max_abs(st.track), mid) + _max_abs(k.wheels.r)
    return GROWTH_FACTOR * max(d_track, FLOOR), GROWTH_FACTOR * max(_max_abs(st.vehicle) + d_track, FLOOR)


def total_load(k) -> float:
    """The total wheel load [N] of a run: its prescribed forces, or the static contact forces."""
    return float(np.sum(np.abs(k.wheels.force if k.wheels.prescribed else k.initial.contact_force)))


def _max_abs(x) -> float:
    return float(np.max(np.abs(x))) if np.size(x) else 0.0


def mid_deflection(k, load: float) -> float:
    """Largest static displacement [m] of the track under ``load`` [N] at the contact layer's middle node.

    Parameters
    ----------
    k : KernelInput
        The run (its track stiffness and contact layer).
    load : float
        The total wheel load [N].

    Returns
    -------
    float
        ``max |K^-1 f|`` [m]; 0 without load, or when the middle node is constrained or ``K`` singular.
    """
    dofs = k.layer.dofs[:, 0]
    dof = int(dofs[dofs.size // 2])
    if load == 0 or dof < 0:
        return 0.0
    f = np.zeros(k.track.K.shape[0])
    f[dof] = load
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            u = spla.spsolve(sp.csc_matrix(k.track.K), f)
        except (RuntimeError, ValueError):          # pragma: no cover (a singular factorisation)
            return 0.0
    return _max_abs(u) if np.all(np.isfinite(u)) else 0.0


def check_growth(u, uv, bounds, step: int, realisation: int = -1) -> None:
    """Raise :class:`EngineFailure` (``STATUS_DIVERGED``) if a displacement exceeds its bound.

    Parameters
    ----------
    u : ndarray, shape (n_dof,)
        Track displacements [m] after ``step``.
    uv : ndarray, shape (n_vdof,)
        Vehicle displacements [m] after ``step``.
    bounds : (float, float)
        :func:`growth_bounds` of the run [m].
    step : int
        The step just completed [-].
    realisation : int, optional
        The ensemble member (-1: a single run).
    """
    for body, x, b in (("track", u, bounds[0]), ("vehicle", uv, bounds[1])):
        if x.size:
            i = int(np.argmax(np.abs(x)))
            if abs(x[i]) > b:
                raise EngineFailure(STATUS_DIVERGED, step, realisation, body=body, dof=i, value=float(x[i]), bound=b)
