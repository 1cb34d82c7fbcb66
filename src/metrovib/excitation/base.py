"""The one interface every excitation source shares: track sources r(x), wheel sources r(s).

A *track source* is fixed to the rail: ``src(x)`` is the rail-top elevation deviation r [m]
(+ upward) at absolute track positions x [m], the same for every wheel that passes.

A *wheel source* is fixed to one wheel (or to every wheel): ``src(s)`` is the equivalent
irregularity r [m] (+ upward, i.e. a larger wheel radius acts like a bump on the rail) as a
function of that wheel's own travel s [m] since the run start (s = x_w(t) - x_w(0)), periodic
with the circumference ``period = 2 pi R``. ``src.wheels(n_wheels)`` lists the wheel indices it
applies to. A wheel source may give each wheel its own profile (a random roughness realised once
per wheel): it then has ``at_wheel(j)``, the callable r(s) of wheel j; :func:`wheel_profile` gives
that (or the source itself) and is how every caller evaluates a wheel source for wheel j.

Both are frozen dataclasses with ``kind`` ("track" | "wheel"), ``name`` (the case-file model
name), ``feature_length`` (the shortest geometric feature [m], used by
:func:`metrovib.excitation.resolution.defect_resolution`) and ``sampled(lo, hi)`` (a cheaper copy
for runs over [lo, hi]; the identity for closed-form defects).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, ClassVar, Literal, Protocol, runtime_checkable

import numpy as np

from ..errors import CaseError

__all__ = ["Source", "TrackSource", "WheelSource", "wheel_profile"]


@runtime_checkable
class Source(Protocol):
    """What a caller may rely on for any excitation source."""

    kind: str                  # "track" (argument x, track position) or "wheel" (argument s, wheel travel)
    name: str                  # case-file model name
    feature_length: float      # shortest geometric feature [m]

    def __call__(self, x_or_s) -> np.ndarray: ...

    def sampled(self, lo: float, hi: float) -> "Source": ...


@dataclass(frozen=True)
class TrackSource:
    """r(x) [m] fixed to the rail; ``profile`` is any callable of x [m] (numpy in, numpy out).

    ``extent`` is the x range [m] outside which r = 0 (None: the profile is everywhere, e.g. a
    random spectrum); ``feature_length`` is the shortest feature [m] (the shortest wavelength of a
    spectrum, the length of a dip, ...); ``curvature`` is the largest ``|r''|`` [1/m] (None if not
    known), used to warn when a wheel of radius R cannot follow the profile (``|r''| > 1/R``).
    """

    kind: ClassVar[Literal["track"]] = "track"
    name: str
    profile: Callable[[Any], Any]
    feature_length: float
    extent: tuple[float, float] | None = None
    curvature: float | None = None

    def __call__(self, x):
        return np.asarray(self.profile(np.asarray(x, dtype=float)), dtype=float)

    def sampled(self, lo: float, hi: float) -> "TrackSource":
        """The same source with the profile's own fast copy on [lo, hi] [m], if it has one."""
        fast = getattr(self.profile, "sampled", None)
        if fast is None:
            return self
        return TrackSource(self.name, fast(lo, hi), self.feature_length, self.extent, self.curvature)


@dataclass(frozen=True)
class WheelSource:
    """r(s) [m] fixed to a wheel: ``local(u)`` on one revolution, repeated every ``period`` [m].

    ``local`` takes the offset u [m] from the defect's centre, wrapped to [-period/2, period/2),
    and must vanish outside ``|u| <= half_width`` unless the defect covers the whole circumference
    (out-of-round: ``half_width = period / 2``). ``centre`` is the wheel travel [m] at which the
    defect's centre first meets the rail. ``wheel`` is a wheel index (0-based, in the caller's
    wheel order) or "all".
    """

    kind: ClassVar[Literal["wheel"]] = "wheel"
    name: str
    wheel: int | Literal["all"]
    radius: float
    local: Callable[[np.ndarray], np.ndarray]
    centre: float
    half_width: float
    feature_length: float
    key: str = field(default="irregularity", compare=False)

    @property
    def period(self) -> float:
        """Wheel circumference 2 pi R [m]: the travel between two passes of the same point."""
        return 2.0 * np.pi * self.radius

    def __call__(self, s):
        s = np.asarray(s, dtype=float)
        p = self.period
        u = np.mod(s - self.centre + 0.5 * p, p) - 0.5 * p
        return np.asarray(self.local(u), dtype=float)

    def sampled(self, lo: float, hi: float) -> "WheelSource":
        return self

    def wheels(self, n_wheels: int) -> tuple[int, ...]:
        """The wheel indices (0-based) of a vehicle with ``n_wheels`` wheels this source applies to."""
        if self.wheel == "all":
            return tuple(range(n_wheels))
        if not 0 <= self.wheel < n_wheels:
            raise CaseError(f"{self.key}.wheel: wheel {self.wheel} does not exist; the vehicle has "
                            f"{n_wheels} wheels, indices 0..{n_wheels - 1}", key=f"{self.key}.wheel")
        return (self.wheel,)


def wheel_profile(source, wheel: int):
    """The r(s) callable [m] of a wheel source for wheel index ``wheel``.

    ``source.at_wheel(wheel)`` when the source realises each wheel on its own (wheel roughness),
    else the source itself (the same defect shape on every wheel it applies to).

    Parameters
    ----------
    source : a wheel source (``kind == "wheel"``)
        Equivalent irregularity r(s) [m] of a wheel's travel s [m].
    wheel : int
        Wheel index (0-based, the vehicle's wheel order) [-].
    """
    at = getattr(source, "at_wheel", None)
    return at(wheel) if at is not None else source
