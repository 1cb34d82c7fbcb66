"""Why an engine stopped: :class:`EngineFailure`, and the growth test of the state between chunks.

A run that blows up does not always overflow: an unstable mode that grows slowly (a Newmark rule
just past its stability limit, an unphysical parameter) gives huge but finite numbers that the
kernel's finiteness test never sees. :func:`check_growth` is run by both engines after every chunk
of steps (not every step, so it costs nothing measurable; it only reads the state, so results are
unchanged). It stops the run when a displacement exceeds :func:`growth_bounds`:

    bound = GROWTH_FACTOR * max(max |u_static| + max |r|, FLOOR)

separately for the track and the vehicle DOFs, with ``u_static`` the static start of that body
and ``r`` the irregularity under the wheels over the whole run. The argument: a linear track and
vehicle driven by the wheel loads and the irregularity respond with the static deflection times a
dynamic amplification (below ~10 even at a lightly damped resonance) plus the irregularity the
wheel follows (a wheel that leaves the rail rises by about the irregularity it meets), so a
legitimate state stays within a few times ``max |u_static| + max |r|``; 1000 times that is a
state no physical run reaches and an unstable one passes within a few more steps of exponential
growth. ``FLOOR`` (1 um) keeps the bound positive for a run without load or irregularity. Every
example stays below 1 % of its bound.
"""

from __future__ import annotations

import numpy as np

from .kernel import STATUS_NONFINITE, STATUS_NOT_POSITIVE_DEFINITE

__all__ = ["EngineFailure", "STATUS_DIVERGED", "GROWTH_FACTOR", "growth_bounds", "check_growth"]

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


def growth_bounds(track0, vehicle0, r) -> tuple[float, float]:
    """The displacement bounds [m] of the track and the vehicle DOFs (module docstring).

    Parameters
    ----------
    track0 : ndarray, shape (n_dof,)
        Static track displacements [m] (rotations [rad]) at t = 0.
    vehicle0 : ndarray, shape (n_vdof,)
        Static vehicle displacements [m] at t = 0.
    r : ndarray
        Irregularity under the wheels over the run [m].

    Returns
    -------
    (float, float)
        The track and the vehicle bound [m].
    """
    r_max = float(np.max(np.abs(r))) if r.size else 0.0

    def bound(u0):
        return GROWTH_FACTOR * max((float(np.max(np.abs(u0))) if u0.size else 0.0) + r_max, FLOOR)

    return bound(track0), bound(vehicle0)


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
