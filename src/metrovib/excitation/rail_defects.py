"""Local rail defects: closed-form r(x) [m] (+ upward) at track positions x [m].

Geometry of each model (u = x - x_c, the offset from the defect's centre):

``dipped_joint``, ``shape = "cosine"`` (Kabo et al. 2006; STEM/UVEC's joint)::

    r = -(depth/2) (1 + cos(2 pi u / length))   for |u| <= length/2, else 0

``dipped_joint``, ``shape = "angle"`` (Jenkins et al. 1974): a symmetric V whose flanks have slope
-alpha and +alpha, alpha = dip_angle/2, over length/2 each side, so the slope changes by
``dip_angle = 2 alpha`` at the joint (the wheel's kink) and by alpha at each end::

    r = -alpha (length/2 - |u|)   for |u| <= length/2, else 0;   depth = alpha length / 2

Give ``dip_angle`` and one of ``length`` / ``depth``; if both are given they must satisfy the rule
within 0.1 %.

``squat``: a local depression, ``shape = "cosine"`` as the cosine joint, or ``"two_lobe"``,
two adjacent cosine dips of length/2 each and the same depth (the W-shaped section of measured
squats; the shape is assumed, no standard profile was found)::

    r = -(depth/2) (1 - cos(4 pi u / length))   for |u| <= length/2, else 0

``corrugation``: ``r = amplitude sin(2 pi (x - x_start)/wavelength) w(x)`` on [x_start, x_end]
(amplitude = half peak-to-peak). ``ends = "smooth"``: w rises as a half cosine from 0 to 1 over
``taper_length`` (default one wavelength) at both ends, so r and r' are continuous. ``ends =
"abrupt"``: w = 1 inside, 0 outside; r is continuous (x_end - x_start must be a whole number of
half wavelengths) but its slope jumps at both ends.

``rail_step``: rail top ``height`` higher (+) or lower (-) after x. ``ramp_length > 0``: half-cosine
ramp over [x - ramp/2, x + ramp/2]. ``ramp_length = 0`` (abrupt): r is the *wheel-centre path* of a
wheel of radius R over the corner (a true jump cannot be followed by a round wheel)::

    step up (h > 0):   r = h - R + sqrt(R^2 - (x_s - x)^2)   for x_s - a <= x <= x_s
    step down (h < 0): r = sqrt(R^2 - (x - x_s)^2) - R       for x_s <= x <= x_s + a
    a = sqrt(2 R |h| - h^2)

(up: the wheel meets the corner a ahead of the step and pivots on it - a slope kink a/(R - h)
at x_s - a; down: it pivots off the corner and lands at x_s + a). R defaults to the caller's
wheel radius.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from ..case.params import Finite, NonNegative, Params, Positive

__all__ = ["DippedJointParams", "SquatParams", "CorrugationParams", "RailStepParams", "cosine_dip",
           "angle_dip", "two_lobe_dip", "Corrugation", "RailStep", "LocalDip"]

_ANGLE_RTOL = 1e-3


def cosine_dip(u, depth: float, length: float):
    """-(depth/2)(1 + cos(2 pi u/length)) for |u| <= length/2, else 0 [m]; u [m] from the centre."""
    u = np.asarray(u, dtype=float)
    inside = np.abs(u) <= 0.5 * length
    return np.where(inside, -0.5 * depth * (1.0 + np.cos(2 * np.pi * u / length)), 0.0)


def angle_dip(u, dip_angle: float, length: float):
    """-(dip_angle/2)(length/2 - |u|) for |u| <= length/2, else 0 [m]; a V of total kink dip_angle."""
    u = np.asarray(u, dtype=float)
    return -0.5 * dip_angle * np.clip(0.5 * length - np.abs(u), 0.0, None)


def two_lobe_dip(u, depth: float, length: float):
    """-(depth/2)(1 - cos(4 pi u/length)) for |u| <= length/2, else 0 [m]: two cosine dips."""
    u = np.asarray(u, dtype=float)
    inside = np.abs(u) <= 0.5 * length
    return np.where(inside, -0.5 * depth * (1.0 - np.cos(4 * np.pi * u / length)), 0.0)


@dataclass(frozen=True)
class LocalDip:
    """r(x) [m] of a local dip centred at ``x`` [m]: ``shape`` in cosine / angle / two_lobe."""

    x: float
    shape: str
    depth: float
    length: float

    def __call__(self, x):
        u = np.asarray(x, dtype=float) - self.x
        if self.shape == "cosine":
            return cosine_dip(u, self.depth, self.length)
        if self.shape == "two_lobe":
            return two_lobe_dip(u, self.depth, self.length)
        return angle_dip(u, 4.0 * self.depth / self.length, self.length)

    @property
    def curvature(self) -> float:
        """Largest |r''| [1/m] (inf for the V: kinks)."""
        if self.shape == "angle":
            return np.inf
        k = 2.0 if self.shape == "cosine" else 4.0
        return 0.5 * self.depth * (k * np.pi / self.length) ** 2

    @property
    def feature_length(self) -> float:
        return self.length / 2 if self.shape == "two_lobe" else self.length


@dataclass(frozen=True)
class Corrugation:
    """r(x) = amplitude sin(2 pi (x - x_start)/wavelength) w(x) on [x_start, x_end] [m]."""

    wavelength: float
    amplitude: float
    x_start: float
    x_end: float
    taper_length: float          # 0: abrupt ends

    def window(self, x):
        x = np.asarray(x, dtype=float)
        inside = (x >= self.x_start) & (x <= self.x_end)
        if self.taper_length <= 0:
            return inside.astype(float)
        d = np.minimum(x - self.x_start, self.x_end - x) / self.taper_length
        return np.where(inside, 0.5 - 0.5 * np.cos(np.pi * np.clip(d, 0.0, 1.0)), 0.0)

    def __call__(self, x):
        x = np.asarray(x, dtype=float)
        return self.amplitude * np.sin(2 * np.pi * (x - self.x_start) / self.wavelength) * self.window(x)


@dataclass(frozen=True)
class RailStep:
    """Rail step of ``height`` [m] at ``x`` [m]: half-cosine ramp, or the wheel-centre path if abrupt."""

    x: float
    height: float
    ramp_length: float
    radius: float | None         # wheel radius [m], used when ramp_length == 0

    @property
    def pivot_length(self) -> float:
        """Horizontal length a = sqrt(2 R |h| - h^2) [m] of the pivot over the corner (abrupt step)."""
        h = abs(self.height)
        return float(np.sqrt(2 * self.radius * h - h * h))

    def __call__(self, x):
        x = np.asarray(x, dtype=float)
        h = self.height
        if self.ramp_length > 0:
            s = np.clip((x - self.x + 0.5 * self.ramp_length) / self.ramp_length, 0.0, 1.0)
            return h * (0.5 - 0.5 * np.cos(np.pi * s))
        R, a = self.radius, self.pivot_length
        if h > 0:
            d = np.clip(self.x - x, 0.0, a)
            return np.where(x >= self.x, h, np.where(x < self.x - a, 0.0, h - R + np.sqrt(R * R - d * d)))
        d = np.clip(x - self.x, 0.0, a)
        return np.where(x <= self.x, 0.0, np.where(x > self.x + a, h, np.sqrt(R * R - d * d) - R))


class DippedJointParams(Params):
    """A dipped rail joint (or weld) at x: cosine dip (depth, length) or V dip (dip_angle)."""

    model: Literal["dipped_joint"] = "dipped_joint"
    x: Finite = Field(description="joint (dip centre) position along the track [m]")
    shape: Literal["cosine", "angle"] = Field("cosine", description="'cosine' dip or 'angle' (V) dip")
    depth: Positive | None = Field(None, description="dip depth [m] (cosine: required; angle: = dip_angle/2 * length/2)")
    length: Positive | None = Field(None, description="full width of the dip [m]")
    dip_angle: Positive | None = Field(None, description="total slope change 2 alpha at the joint [rad] (angle only)")

    @model_validator(mode="after")
    def _geometry(self):
        if self.shape == "cosine":
            for key in ("depth", "length"):
                if getattr(self, key) is None:
                    raise ValueError(f"@{key}: required for shape = 'cosine'")
            if self.dip_angle is not None:
                raise ValueError("@dip_angle: only for shape = 'angle' (a cosine dip has no kink)")
            return self
        if self.dip_angle is None:
            raise ValueError("@dip_angle: required for shape = 'angle' [rad]")
        if self.dip_angle > 0.2:
            raise ValueError(f"@dip_angle: {self.dip_angle} rad is outside the small-angle model (<= 0.2 rad)")
        if self.length is None and self.depth is None:
            raise ValueError("@length: shape = 'angle' needs length (or depth) besides dip_angle")
        if self.length is not None and self.depth is not None:
            want = 0.25 * self.dip_angle * self.length
            if abs(self.depth - want) > _ANGLE_RTOL * want:
                raise ValueError(f"@dip_angle: {self.dip_angle} rad over length {self.length} m gives depth "
                                 f"dip_angle/2 * length/2 = {want:.6g} m, not depth = {self.depth} m; give two "
                                 "of dip_angle, length, depth")
        return self

    def resolved(self) -> tuple[float, float]:
        """(depth, length) [m] after applying depth = (dip_angle/2)(length/2) for the V dip."""
        if self.shape == "angle":
            if self.length is None:
                return self.depth, 4.0 * self.depth / self.dip_angle
            return 0.25 * self.dip_angle * self.length, self.length
        return self.depth, self.length


class SquatParams(Params):
    """A squat: a local rail-head depression of depth over length at x."""

    model: Literal["squat"] = "squat"
    x: Finite = Field(description="squat centre position along the track [m]")
    depth: Positive = Field(description="depression depth [m]")
    length: Positive = Field(description="full length of the depression [m]")
    shape: Literal["cosine", "two_lobe"] = Field("cosine", description="'cosine' dip or 'two_lobe' (W: two cosine dips of length/2)")


class CorrugationParams(Params):
    """Sinusoidal rail corrugation between x_start and x_end."""

    model: Literal["corrugation"] = "corrugation"
    wavelength: Positive = Field(description="corrugation wavelength [m]")
    amplitude: Positive = Field(description="amplitude, half peak-to-peak [m]")
    x_start: Finite = Field(description="start of the corrugated stretch [m]")
    x_end: Finite = Field(description="end of the corrugated stretch [m]")
    ends: Literal["smooth", "abrupt"] = Field("smooth", description="'smooth' (half-cosine taper) or 'abrupt' ends")
    taper_length: Positive | None = Field(None, description="taper length at each end for smooth ends [m] (default: one wavelength)")

    @model_validator(mode="after")
    def _stretch(self):
        span = self.x_end - self.x_start
        if span <= 0:
            raise ValueError(f"@x_end: {self.x_end} m must be beyond x_start = {self.x_start} m")
        if self.ends == "abrupt":
            if self.taper_length is not None:
                raise ValueError("@taper_length: only for ends = 'smooth'")
            halves = 2 * span / self.wavelength
            if abs(halves - round(halves)) > 1e-6 * max(1.0, halves):
                raise ValueError(f"@x_end: with abrupt ends the stretch ({span} m) must be a whole number of "
                                 f"half wavelengths ({self.wavelength / 2} m) so that r ends at zero")
        elif 2 * self.taper() > span * (1 + 1e-12):
            raise ValueError(f"@taper_length: two tapers of {self.taper()} m do not fit in the {span} m stretch")
        return self

    def taper(self) -> float:
        """Taper length [m] (0 for abrupt ends)."""
        if self.ends == "abrupt":
            return 0.0
        return self.wavelength if self.taper_length is None else self.taper_length


class RailStepParams(Params):
    """A step in the rail top at x (e.g. mismatched rail heights at a joint)."""

    model: Literal["rail_step"] = "rail_step"
    x: Finite = Field(description="step position along the track [m]")
    height: Finite = Field(description="rail-top change after the step [m], + higher")
    ramp_length: NonNegative = Field(0.0, description="half-cosine ramp length centred at x [m]; 0: abrupt (wheel-centre path)")
    radius: Positive | None = Field(None, description="wheel radius for the abrupt step's wheel-centre path [m] (default: the caller's)")

    @model_validator(mode="after")
    def _height(self):
        if self.height == 0:
            raise ValueError("@height: a rail step needs a non-zero height [m]")
        return self
