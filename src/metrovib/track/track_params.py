"""Track schemas: the validated parameters of the built-in track forms (SI units).

Beam sections, springs and dashpots, discrete supports, track sections, absorbing ends and the
slab, floating-slab and ballasted track forms; the base types are :mod:`metrovib.case.params`.
"""

from __future__ import annotations

import math
from typing import ClassVar, Literal

from pydantic import Field, model_validator

from ..case.params import MAX_ELEMENTS, NonNegative, Params, Positive

__all__ = ["BeamSection", "SpringDashpot", "DiscreteSupport", "Rayleigh", "SpringOverride", "TrackSection",
           "AbsorbingParams", "Slab3Params", "BeamTrackParams", "SlabSection", "FloatingSlabParams", "MassSection",
           "BallastSection", "BallastedParams", "nodes_per"]


# --- track -------------------------------------------------------------------------------------
class BeamSection(Params):
    """A beam layer (rail, slab or support layer): Euler–Bernoulli, or Timoshenko (shear and rotary
    inertia) with ``theory = "timoshenko"``."""

    E: Positive = Field(description="Young's modulus [Pa]")
    I: Positive = Field(description="second moment of area for vertical bending [m^4]")
    mass_per_length: Positive = Field(description="mass per unit length [kg/m]")
    theory: Literal["euler_bernoulli", "timoshenko"] = Field(
        "euler_bernoulli", description="beam theory: Euler–Bernoulli, or Timoshenko (needs shear_modulus, "
                                       "shear_coefficient, area)")
    shear_modulus: Positive | None = Field(None, description="shear modulus G [Pa] (Timoshenko)")
    shear_coefficient: Positive | None = Field(None, description="shear coefficient kappa [-] (Timoshenko)")
    area: Positive | None = Field(None, description="cross-section area A [m^2] (Timoshenko: shear area kappa A "
                                                    "and rotary inertia rho I = mass_per_length I / A)")

    @model_validator(mode="after")
    def _theory(self):
        missing = [k for k in ("shear_modulus", "shear_coefficient", "area") if getattr(self, k) is None]
        if self.theory == "timoshenko" and missing:
            raise ValueError(f"@{missing[0]}: required with theory = 'timoshenko' (also "
                             f"{', '.join(missing[1:]) or 'nothing else'})")
        return self

    @property
    def shear_flexibility(self) -> float:
        """``12 EI / (kappa G A)`` [m^2] (0 for Euler–Bernoulli): the shear parameter of an element
        of length l is this over l^2."""
        if self.theory != "timoshenko":
            return 0.0
        return 12.0 * self.E * self.I / (self.shear_coefficient * self.shear_modulus * self.area)


class SpringDashpot(Params):
    """A spring with a parallel dashpot (discrete: N/m, N s/m; continuous: per metre)."""

    stiffness: Positive = Field(description="stiffness [N/m], or [N/m^2] per metre for a layer")
    damping: NonNegative = Field(0.0, description="damping [N s/m], or [N s/m^2] per metre")


class Rayleigh(Params):
    """Rayleigh damping ``C = alpha M + beta K`` on the beam layers (paper Eq. 20)."""

    alpha: NonNegative = Field(0.0, description="mass-proportional coefficient [1/s]")
    beta: NonNegative = Field(0.0, description="stiffness-proportional coefficient [s]")


class DiscreteSupport(SpringDashpot):
    """A spring with a parallel dashpot at discrete points every ``spacing`` metres (N/m, N s/m)."""

    spacing: Positive | None = Field(
        None, description="support spacing [m], an integer multiple of track.element_length "
                          "(absent: one support at every node, spacing = element_length)")


class SpringOverride(Params):
    """New values of one spring layer inside a track section (absent keys keep the base value)."""

    stiffness: NonNegative | None = Field(None, description="stiffness [N/m] (discrete) or [N/m^2] (layer)")
    damping: NonNegative | None = Field(None, description="damping [N s/m] (discrete) or [N s/m^2] (layer)")


class TrackSection(Params):
    """A stretch ``x_start <= x <= x_end`` with other spring-layer values (transition, soft zone, void).

    Discrete springs at nodes inside the range and continuous-layer elements whose midpoint lies
    inside it take the section's values; later sections win where sections overlap.
    """

    x_start: NonNegative = Field(description="section start along the track [m]")
    x_end: NonNegative = Field(description="section end along the track [m]")
    pad: SpringOverride | None = Field(None, description="rail pads (table)")
    mortar: SpringOverride | None = Field(None, description="CA mortar layer, per metre (slab3; table)")
    hbl: SpringOverride | None = Field(None, description="hydraulically bonded layer, per metre (slab3; table)")
    foundation: SpringOverride | None = Field(None, description="Winkler foundation, per metre (beam; table)")
    supports: SpringOverride | None = Field(None, description="discrete rail supports (beam; table)")
    bearing: SpringOverride | None = Field(None, description="slab bearings (floating_slab; table)")
    mat: SpringOverride | None = Field(None, description="slab mat, per metre (floating_slab; table)")
    ballast: SpringOverride | None = Field(None, description="ballast under each sleeper (ballasted; table)")
    subgrade: SpringOverride | None = Field(None, description="subgrade under each ballast mass (ballasted; table)")

    @model_validator(mode="after")
    def _range(self):
        if self.x_end <= self.x_start:
            raise ValueError(f"@x_end: {self.x_end} m must be greater than x_start = {self.x_start} m")
        return self

    def overrides(self) -> dict:
        """Spring layer name -> SpringOverride for the layers this section changes."""
        return {k: v for k in _SECTION_LAYERS if (v := getattr(self, k)) is not None}


_SECTION_LAYERS = ("pad", "mortar", "hbl", "foundation", "supports", "bearing", "mat", "ballast", "subgrade")


class AbsorbingParams(Params):
    """Damped end zones (``ends = "absorbing"``): mass-proportional damping rising as
    ``damping * (d / length)^2`` over the last ``length`` metres at each end (d: depth into the zone)."""

    length: Positive = Field(30.0, description="length of each absorbing end zone [m]")
    damping: Positive = Field(300.0, description="mass-proportional damping coefficient at the track end [1/s]")


class _TrackBase(Params):
    length: Positive = Field(description="track length, simply supported at both ends [m]")
    element_length: Positive = Field(description="beam element length [m]")
    rayleigh: Rayleigh = Field(Rayleigh(), description="Rayleigh damping of the beam layers (table)")
    rail: BeamSection = Field(description="rail beam (table: E, I, mass_per_length)")
    ends: Literal["simply_supported", "free", "absorbing"] = Field(
        "simply_supported", description="end treatment: every layer's displacement fixed at the end nodes, "
                                        "free ends, or simply supported ends behind damped zones [track.absorbing]")
    absorbing: AbsorbingParams = Field(AbsorbingParams(), description="damped end zones of ends = 'absorbing' (table)")
    sections: list[TrackSection] = Field(
        default_factory=list, description="stretches with other spring-layer values ([[track.sections]])")

    #: spring layers of the model (for [[track.sections]]) and the discrete ones (with ``spacing``)
    spring_layers: ClassVar[tuple[str, ...]] = ()

    @model_validator(mode="after")
    def _divides(self):
        n = self.length / self.element_length
        if not n <= MAX_ELEMENTS:                    # also inf: length / a tiny element_length
            raise ValueError(f"@element_length: {self.element_length} m divides length = {self.length} m into "
                             f"{n:.3g} elements; allowed: at most {MAX_ELEMENTS:,} elements per layer")
        if abs(n - round(n)) > 1e-9 * max(1.0, n) or round(n) < 2:
            raise ValueError(
                f"@element_length: {self.element_length} m must divide length = {self.length} m "
                f"into a whole number (>= 2) of elements (got {n:.6g})")
        for name in self.spring_layers:
            sd = getattr(self, name, None)
            if isinstance(sd, DiscreteSupport) and sd.spacing is not None:
                _multiple(f"{name}.spacing", sd.spacing, self.element_length)
        for i, sec in enumerate(self.sections):
            bad = [k for k in sec.overrides() if k not in self.spring_layers or getattr(self, k, None) is None]
            if bad:
                raise ValueError(f"@sections[{i}].{bad[0]}: not a spring layer of this track; allowed: "
                                 + ", ".join(k for k in self.spring_layers if getattr(self, k, None) is not None))
            if sec.x_end > self.length:
                raise ValueError(f"@sections[{i}].x_end: {sec.x_end} m is beyond track.length = {self.length} m")
        return self


def _multiple(key: str, value: float, l: float, what: str = "track.element_length") -> int:
    """``value / l`` as an integer >= 1, or a ValueError naming ``key``."""
    n = value / l
    if not math.isfinite(n) or abs(n - round(n)) > 1e-9 * max(1.0, n) or round(n) < 1:
        raise ValueError(f"@{key}: {value:g} m is not an integer multiple of {what} = {l:g} m")
    return int(round(n))


def nodes_per(value: float | None, l: float) -> int:
    """Number of elements per ``value`` (1 for None).

    Parameters
    ----------
    value : float or None
        A spacing along the track [m] (a multiple of ``l``: :func:`_multiple` checks it).
    l : float
        Element length [m].
    """
    return 1 if value is None else int(round(value / l))


class Slab3Params(_TrackBase):
    """The paper's three-layer slab track (rail / precast slab / support layer), half track."""

    model: Literal["slab3"] = "slab3"
    layers: ClassVar[tuple[str, ...]] = ("rail", "slab", "base")
    spring_layers: ClassVar[tuple[str, ...]] = ("pad", "mortar", "hbl")
    slab: BeamSection = Field(description="precast slab beam, half width (table)")
    base: BeamSection = Field(description="concrete support layer / tunnel invert beam, half width (table)")
    pad: DiscreteSupport = Field(description="rail pad / fastener every `spacing` [N/m, N s/m, m]")
    mortar: SpringDashpot = Field(description="CA mortar, slab-base, per metre [N/m^2, N s/m^2]")
    hbl: SpringDashpot = Field(description="hydraulically bonded layer, base-ground, per metre")


class BeamTrackParams(_TrackBase):
    """One beam (the rail) with an optional Winkler foundation and/or discrete node supports."""

    model: Literal["beam"] = "beam"
    layers: ClassVar[tuple[str, ...]] = ("rail",)
    spring_layers: ClassVar[tuple[str, ...]] = ("foundation", "supports")
    foundation: SpringDashpot | None = Field(None, description="continuous, per metre [N/m^2]")
    supports: DiscreteSupport | None = Field(None, description="discrete every `spacing` [N/m, N s/m, m]")


class SlabSection(BeamSection):
    """A slab beam, continuous or in precast segments with free ends."""

    segment_length: Positive | None = Field(
        None, description="precast slab length [m], an integer multiple of track.element_length; joints "
                          "carry no shear or moment (absent: continuous slab)")


class FloatingSlabParams(_TrackBase):
    """Floating slab track: rail on discrete pads on a slab beam on discrete bearings or a continuous
    mat, on a rigid tunnel invert (one rail; slab values per rail, i.e. half the slab)."""

    model: Literal["floating_slab"] = "floating_slab"
    layers: ClassVar[tuple[str, ...]] = ("rail", "slab")
    spring_layers: ClassVar[tuple[str, ...]] = ("pad", "bearing", "mat")
    slab: SlabSection = Field(description="slab beam per rail (table: E, I, mass_per_length, segment_length)")
    pad: DiscreteSupport = Field(description="rail pad / fastener every `spacing` [N/m, N s/m, m]")
    bearing: DiscreteSupport | None = Field(
        None, description="steel-spring or elastomer bearing per rail every `spacing` [N/m, N s/m, m]")
    mat: SpringDashpot | None = Field(None, description="continuous elastomer mat per rail, per metre [N/m^2, N s/m^2]")

    @model_validator(mode="after")
    def _support(self):
        if (self.bearing is None) == (self.mat is None):
            raise ValueError("@bearing: give exactly one of [track.bearing] (discrete) or [track.mat] (continuous)")
        if self.slab.segment_length is not None:
            n = _multiple("slab.segment_length", self.slab.segment_length, self.element_length)
            if self.bearing is not None:
                _multiple("bearing.spacing", self.bearing.spacing or self.element_length, self.element_length)
            if n < 2:
                raise ValueError(f"@slab.segment_length: {self.slab.segment_length:g} m needs >= 2 elements of "
                                 f"track.element_length = {self.element_length:g} m")
        return self


class MassSection(Params):
    """A rigid mass per rail seat, vertical motion only."""

    mass: Positive = Field(description="mass per rail seat (one rail) [kg]")


class BallastSection(Params):
    """Zhai's ballast block per rail seat: mass, its compression spring to the sleeper and shear
    coupling to the neighbouring blocks."""

    mass: Positive = Field(description="vibrating ballast mass per rail seat [kg]")
    stiffness: Positive = Field(description="ballast stiffness between sleeper and ballast mass [N/m]")
    damping: NonNegative = Field(0.0, description="ballast damping [N s/m]")
    shear_stiffness: NonNegative = Field(0.0, description="shear stiffness between neighbouring ballast masses [N/m]")
    shear_damping: NonNegative = Field(0.0, description="shear damping between neighbouring ballast masses [N s/m]")


class BallastedParams(_TrackBase):
    """Ballasted track after Zhai: rail on pads at sleepers, sleeper mass, ballast mass with shear
    coupling, subgrade spring to rigid ground; all values per rail seat (one rail)."""

    model: Literal["ballasted"] = "ballasted"
    layers: ClassVar[tuple[str, ...]] = ("rail", "sleeper", "ballast")
    spring_layers: ClassVar[tuple[str, ...]] = ("pad", "ballast", "subgrade")
    pad: DiscreteSupport = Field(description="rail pad at every sleeper, every `spacing` [N/m, N s/m, m]")
    sleeper: MassSection = Field(description="sleeper mass per rail seat (table)")
    ballast: BallastSection = Field(description="ballast block per rail seat (table)")
    subgrade: SpringDashpot = Field(description="subgrade under each ballast mass [N/m, N s/m]")
