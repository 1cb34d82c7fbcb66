"""Wheel defects: equivalent irregularity r(s) [m] (+ upward) as a function of the wheel's travel s.

Kinematics. The vehicle models have no wheel-spin degree of freedom: the wheel turns at the
nominal rate v/R, so after a travel s it has turned theta = s/R and every point of its tread meets
the rail again after ``2 pi R``. The wheel centre then sits at the height of the tread point that
is lowest in the rail's frame (the support function of the wheel section in the downward
direction). For a round wheel that height is R; a defect that lowers it by Delta(s) is equivalent
to a rail irregularity ``r(s) = -Delta(s)``.

**New flat** (chord of length L cut off; half angle beta, sin beta = L/(2R); depth
``d = R - sqrt(R^2 - L^2/4) = R (1 - cos beta)``, exactly; ~ L^2/(8R)). With the flat's centre
at angle theta from the downward vertical, the lowest point of the section is the flat's nearer
edge for |theta| < beta, at angle beta - |theta| from the vertical, and a point of the round tread
otherwise. Hence the wheel pivots on the edge and its centre height is::

    h(u) = R cos(beta - |u|/R)   for |u| <= R beta,   R otherwise     (u = s - s_centre)
    r(u) = -(R - h(u))

r is continuous (0 at |u| = R beta, -d at u = 0), its slope is continuous at the flat's ends
(the centre path is tangent to the level line there and has curvature 1/R: the centre circles
about the edge) and jumps by 2 sin(beta) = L/R at the flat's centre, where the support passes from
one edge to the other - the impact kink. No spike: the wheel never "falls into" the flat.
If the wheel rolled without slip instead of turning at v/R, the centre would circle about each
edge in horizontal travel, h = sqrt(R^2 - (L/2 - |x|)^2) over |x| <= L/2: the same depth, a zone
L instead of 2 R beta (0.2 % longer for L = 100 mm, R = 0.43 m) and a kink tan(beta) instead of
sin(beta); the circumference per revolution would also be 2R(beta - sin beta) shorter
(0.23 mm for that flat). We keep the fixed-spin path, whose period is exactly 2 pi R.

**Rounded flat** (a worn flat of length L): the haversine equivalent irregularity of Nielsen &
Igeland (1995) / Wu & Thompson (2002)::

    r(u) = -(d/2)(1 + cos(2 pi u / L))   for |u| <= L/2, else 0

applied directly as the centre path (smooth: r and r' continuous). Depth rule: ``depth`` if given,
else d = L^2/(16 R) [assumed: the notes flag it [U]; it is half the new flat's depth for the same
length]. Note that as a *radius* deviation this dip would be concave where
(d/2)(2 pi/L)^2 > 1/R (for d = L^2/(16R): 2 pi^2/(16 R) = 1.23/R, a slightly concave centre);
taking it as the centre path sidesteps that, as the cited models do.

**Out-of-round** (polygonal wheel of order n): radius deviation ``amplitude cos(n s / R + phase)``,
equivalent irregularity ``r(s) = amplitude cos(n s/R + phase)`` (a larger radius at the contact
lifts the centre like a rail bump). Valid while the tread stays convex, amplitude < R/n^2
(checked).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from ..case.params import Finite, NonNegative, Params, Positive
from ..errors import CaseError
from .base import WheelSource

__all__ = ["WheelFlatParams", "OutOfRoundParams", "new_flat_depth", "new_flat_half_angle",
           "new_flat_drop", "rounded_flat_depth", "rounded_flat_profile", "build_wheel_flat",
           "build_out_of_round", "support_height"]

WheelIndex = Annotated[int, Field(ge=0)] | Literal["all"]


def new_flat_half_angle(length: float, radius: float) -> float:
    """Half angle beta [rad] subtended by a chord of ``length`` [m] on a wheel of ``radius`` [m]."""
    return float(np.arcsin(0.5 * length / radius))


def new_flat_depth(length: float, radius: float) -> float:
    """Depth d = R - sqrt(R^2 - L^2/4) [m] of a new flat (chord L [m]) on a wheel of radius R [m].

    Parameters
    ----------
    length : float
        Flat (chord) length L [m].
    radius : float
        Wheel radius R [m].
    """
    return float(radius - np.sqrt(radius**2 - 0.25 * length**2))


def new_flat_drop(u, length: float, radius: float):
    """Equivalent irregularity ``r(u) = -(R - R cos(beta - |u|/R))`` [m] of a new flat, u [m] from its centre.

    Parameters
    ----------
    u : array_like
        Rolling distance (arc length on the wheel) from the flat's centre [m].
    length : float
        Flat (chord) length L [m].
    radius : float
        Wheel radius R [m].
    """
    u = np.asarray(u, dtype=float)
    beta = new_flat_half_angle(length, radius)
    phi = np.clip(beta - np.abs(u) / radius, 0.0, None)
    return -(radius - radius * np.cos(phi))


def rounded_flat_depth(length: float, radius: float) -> float:
    """Assumed depth L^2/(16 R) [m] of a rounded flat of length L [m] (see the module docstring)."""
    return length**2 / (16.0 * radius)


def rounded_flat_profile(u, length: float, depth: float):
    """Haversine ``r(u) = -(d/2)(1 + cos(2 pi u/L))`` for ``|u| <= L/2``, else 0 [m]."""
    u = np.asarray(u, dtype=float)
    return np.where(np.abs(u) <= 0.5 * length, -0.5 * depth * (1 + np.cos(2 * np.pi * u / length)), 0.0)


def support_height(theta, polar_radius, phi):
    """Centre height above the rail [m] of a wheel section turned by ``theta`` [rad] (brute force).

    ``polar_radius`` [m] is the section's radius at the tread angles ``phi`` [rad] (a dense grid);
    the height is max_phi rho(phi) cos(phi - theta). An independent check of the closed forms.
    """
    theta = np.atleast_1d(np.asarray(theta, dtype=float))
    return np.max(polar_radius[None, :] * np.cos(phi[None, :] - theta[:, None]), axis=1)


@dataclass(frozen=True)
class NewFlatShape:
    """r(u) [m] of a new flat of chord ``length`` [m] on a wheel of ``radius`` [m] (picklable)."""

    length: float
    radius: float

    def __call__(self, u):
        return new_flat_drop(u, self.length, self.radius)


@dataclass(frozen=True)
class RoundedFlatShape:
    """r(u) [m] of a rounded flat (haversine) of ``length`` and ``depth`` [m] (picklable)."""

    length: float
    depth: float

    def __call__(self, u):
        return rounded_flat_profile(u, self.length, self.depth)


@dataclass(frozen=True)
class PolygonShape:
    """r(u) = amplitude cos(order u/radius + phase) [m] (picklable)."""

    order: int
    amplitude: float
    phase: float
    radius: float

    def __call__(self, u):
        return self.amplitude * np.cos(self.order * np.asarray(u, dtype=float) / self.radius + self.phase)


class WheelFlatParams(Params):
    """A wheel flat on one wheel (or all): new (chord) or rounded (haversine) flat."""

    model: Literal["wheel_flat"] = "wheel_flat"
    wheel: WheelIndex = Field(description="wheel index (0-based, vehicle wheel order) or 'all'")
    length: Positive = Field(description="flat length [m] (chord for a new flat)")
    kind: Literal["new", "rounded"] = Field("new", description="'new' (chord, pivots on its edges) or 'rounded' (haversine)")
    depth: Positive | None = Field(None, description="rounded flat depth [m] (default L^2/(16 R)); new flat: not allowed (d follows from L, R)")
    radius: Positive | None = Field(None, description="wheel radius [m] (default: the caller's contact wheel radius)")
    first_contact: NonNegative = Field(description="wheel travel from the run start at which the flat's centre first meets the rail [m]")

    @model_validator(mode="after")
    def _depth(self):
        if self.kind == "new" and self.depth is not None:
            raise ValueError("@depth: a new flat's depth follows from its length and the wheel radius; "
                             "give depth only for kind = 'rounded'")
        if self.radius is not None:
            _check_flat(self, self.radius, "")
        return self


class OutOfRoundParams(Params):
    """Polygonal (out-of-round) wheel: radius deviation amplitude cos(order s/R + phase)."""

    model: Literal["out_of_round"] = "out_of_round"
    wheel: WheelIndex = Field(description="wheel index (0-based, vehicle wheel order) or 'all'")
    order: Annotated[int, Field(ge=1, le=200)] = Field(description="polygon order: waves per circumference [-]")
    amplitude: NonNegative = Field(description="radius deviation amplitude [m]")
    phase: Finite = Field(0.0, description="phase at the run start (s = 0) [rad]")
    radius: Positive | None = Field(None, description="wheel radius [m] (default: the caller's contact wheel radius)")


def _check_flat(p: WheelFlatParams, radius: float, prefix: str):
    """Raise ValueError ('@key: ...') or CaseError (with ``prefix``) for an impossible flat."""
    def fail(key, msg):
        if prefix:
            raise CaseError(f"{prefix}.{key}: {msg}", key=f"{prefix}.{key}")
        raise ValueError(f"@{key}: {msg}")

    if p.length >= 2 * radius:
        fail("length", f"a {p.length} m flat is not a chord of a wheel of radius {radius} m (needs L < 2R)")
    if p.length >= radius:
        fail("length", f"a {p.length} m flat on a wheel of radius {radius} m subtends more than 60 deg; "
                       "the small-flat geometry is meaningless there (needs L < R)")
    if p.kind == "rounded" and p.depth is not None and p.depth >= 0.1 * p.length:
        fail("depth", f"{p.depth} m is not a shallow flat of length {p.length} m (needs depth < L/10)")
    if p.first_contact >= 2 * np.pi * radius:
        fail("first_contact", f"{p.first_contact} m is beyond one revolution (2 pi R = "
                              f"{2 * np.pi * radius:.6g} m): the flat would already have met the rail")


def _radius(p, wheel_radius, prefix) -> float:
    R = p.radius if p.radius is not None else wheel_radius
    if R is None:
        raise CaseError(f"{prefix}.radius: not given and the caller passed no wheel radius",
                        key=f"{prefix}.radius")
    return float(R)


def build_wheel_flat(p: WheelFlatParams, wheel_radius: float | None = None,
                     prefix: str = "irregularity") -> WheelSource:
    """The :class:`WheelSource` of a wheel flat; ``wheel_radius`` [m] is used if ``p.radius`` is None."""
    R = _radius(p, wheel_radius, prefix)
    _check_flat(p, R, prefix)
    L = p.length
    if p.kind == "new":
        half = R * new_flat_half_angle(L, R)
        return WheelSource("wheel_flat", p.wheel, R, NewFlatShape(L, R), p.first_contact,
                           half, 2 * half, prefix)
    d = p.depth if p.depth is not None else rounded_flat_depth(L, R)
    return WheelSource("wheel_flat", p.wheel, R, RoundedFlatShape(L, d), p.first_contact,
                       0.5 * L, L, prefix)


def build_out_of_round(p: OutOfRoundParams, wheel_radius: float | None = None,
                       prefix: str = "irregularity") -> WheelSource:
    """The :class:`WheelSource` of a polygonal wheel (centre at s = 0, so u = s modulo 2 pi R)."""
    R = _radius(p, wheel_radius, prefix)
    n, a, ph = p.order, p.amplitude, p.phase
    if a >= R / n**2:
        raise CaseError(f"{prefix}.amplitude: {a} m makes an order-{n} polygon concave on a wheel of radius "
                        f"{R} m (needs amplitude < R/order^2 = {R / n**2:.4g} m)", key=f"{prefix}.amplitude")
    P = 2 * np.pi * R
    return WheelSource("out_of_round", p.wheel, R, PolygonShape(n, a, ph, R), 0.0, 0.5 * P,
                       P / n, prefix)
