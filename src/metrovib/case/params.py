"""Case-file schemas: the base of every schema, the constrained number types, ``[run]`` and ``[output]``.

Each section of a case file (``docs/case-format.md``) is validated by a pydantic model at the input
boundary; ``[assessment]`` (:class:`AssessmentParams`: the band ranges of the levels compared with
criteria) is read by the assessment and the propagation stages. Unknown keys are rejected; every
number carries its unit in the field description.
Physics modules receive these frozen objects and never raw dicts. The schemas of the built-in
models live with their stage: :mod:`metrovib.track.track_params`,
:mod:`metrovib.vehicle.vehicle_params`, :mod:`metrovib.excitation.irregularity_params`.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

__all__ = ["Params", "Positive", "NonNegative", "Finite", "NewmarkParams", "RunParams", "ProbeParams",
           "OutputParams", "AssessmentParams", "band_range_edges", "MAX_ELEMENTS", "MAX_STEPS", "MAX_SEED",
           "ENGINE_NAMES"]

#: most beam elements per layer a track may have (the assembled matrices must fit in memory)
MAX_ELEMENTS = 1_000_000
#: most time steps a run may have (the recorded histories must fit in memory)
MAX_STEPS = 100_000_000

#: largest random seed (seeds are stored as 64-bit integers in result files)
MAX_SEED = 2 ** 63 - 1

#: the engines :func:`metrovib.simulate` can run (:data:`metrovib.simulate.ENGINES`)
ENGINE_NAMES = ("compiled", "reference")

Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Finite = Annotated[float, Field(allow_inf_nan=False)]


class Params(BaseModel):
    """Base of all schemas: frozen, unknown keys forbidden."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


# --- run and output ----------------------------------------------------------------------------
class NewmarkParams(Params):
    """Newmark coefficients; the default is the average-acceleration rule."""

    beta: Annotated[float, Field(gt=0, le=0.5)] = Field(0.25, description="Newmark beta (1/4: average acceleration)")
    gamma: Annotated[float, Field(ge=0.5, le=1.0)] = Field(0.5, description="Newmark gamma (> 1/2 adds numerical damping)")


class RunParams(Params):
    """Speed, time step and the range of the leading wheel."""

    speed: Positive = Field(description="vehicle speed [m/s]")
    dt: Positive = Field(description="time step [s]")
    x_start: NonNegative = Field(description="leading wheel position at t = 0 [m]")
    x_end: Positive = Field(description="leading wheel position at the last step [m]")
    gravity: NonNegative = Field(9.81, description="gravitational acceleration [m/s^2]")
    newmark: NewmarkParams = Field(NewmarkParams(), description="Newmark coefficients (table)")
    engine: Literal[ENGINE_NAMES] = Field(
        "compiled", description="compiled banded kernel or the plain scipy reference path")

    @model_validator(mode="after")
    def _range(self):
        if self.x_end <= self.x_start:
            raise ValueError(f"@x_end: {self.x_end} m must be greater than x_start = {self.x_start} m")
        step = self.speed * self.dt                  # 0 when the product underflows
        n = (self.x_end - self.x_start) / step if step > 0 else math.inf
        if n < 1.0:
            raise ValueError("@x_end: the run is shorter than one time step: (x_end - x_start) / (speed dt) < 1")
        if not n <= MAX_STEPS:
            raise ValueError(f"@dt: the run has (x_end - x_start) / (speed dt) = {n:.3g} time steps; allowed: at "
                             f"most {MAX_STEPS:,} (a longer dt, a higher speed or a shorter run)")
        return self


class ProbeParams(Params):
    """A point of a track layer where displacement, velocity and acceleration are recorded."""

    layer: str = Field(description="track layer name (slab3: rail, slab, base; beam: rail)")
    x: NonNegative = Field(description="position along the track [m]")


class OutputParams(Params):
    """What the result keeps."""

    probes: list[ProbeParams] = Field(default_factory=list, description="points where layer motion is recorded")
    every: Annotated[int, Field(ge=1, le=MAX_STEPS)] = Field(1, description="keep every n-th step")
    invert_force: bool | None = Field(
        None, description="record blocked_invert_force_per_metre (time, x_node) at every node; on by itself "
                          "when the case has [tunnel] and [soil]")


# --- assessment ------------------------------------------------------------------------------------
def _band_number(f: float) -> int:
    """Base-10 one-third-octave band number k (exact centre 10^(k/10) Hz) of a nominal centre [Hz]."""
    return round(10 * math.log10(f))


def band_range_edges(bands) -> tuple[float, float]:
    """Lower edge of the lowest and upper edge of the highest band of ``(lowest, highest)`` nominal
    one-third-octave centres [Hz]: exact centres 10^(k/10) (IEC 61260-1 base 10) times 10^(-+1/20)."""
    lo, hi = (_band_number(f) for f in bands)
    return 10 ** (lo / 10 - 0.05), 10 ** (hi / 10 + 0.05)


BandRange = Annotated[list[Positive], Field(min_length=2, max_length=2)]


class AssessmentParams(Params):
    """The band ranges of the levels compared with criteria.

    The ``[assessment]`` section of a case. Every overall level compared with a criterion is
    computed from the record band-limited to its range (FFT lines outside the lower edge of the
    lowest and the upper edge of the highest band zeroed, :func:`metrovib.assess.band_limited`): the
    FTA velocity level (VdB) and the W_k-weighted acceleration a_w over ``vibration_bands``;
    ground-borne noise over ``noise_bands``. A metric whose standard fixes its own range keeps it
    (GB 10070/10071 VLz: 1-80 Hz).
    """

    vibration_bands: BandRange = Field(
        [4.0, 80.0], description="lowest and highest one-third-octave band (nominal centres) of the overall "
                                 "vibration levels (FTA VdB, a_w; VLz keeps GB 10071's 1-80 Hz) [Hz]")
    noise_bands: BandRange = Field(
        [16.0, 250.0], description="lowest and highest one-third-octave band (nominal centres) of ground-borne "
                                   "noise (ISO 14837-1: 16-250 Hz) [Hz]")

    @model_validator(mode="after")
    def _bands(self):
        for name in ("vibration_bands", "noise_bands"):
            lo, hi = getattr(self, name)
            for f in (lo, hi):
                if not 0.98 <= f <= 1.3e4 or abs(f / 10 ** (_band_number(f) / 10) - 1) > 0.02:
                    raise ValueError(f"@{name}: {f:g} Hz is not a nominal one-third-octave centre (IEC 61260-1: "
                                     f"..., 3.15, 4, 5, 6.3, 8, 10, 12.5, ..., 80, 100, ... Hz, 1 Hz to 12.5 kHz)")
            if hi < lo:
                raise ValueError(f"@{name}: the highest band {hi:g} Hz is below the lowest {lo:g} Hz; give "
                                 f"[lowest, highest]")
        return self

    def edges(self, which: str = "vibration") -> tuple[float, float]:
        """(lower edge of the lowest band, upper edge of the highest band) of ``which`` range [Hz]."""
        return band_range_edges(getattr(self, f"{which}_bands"))

    @property
    def top_edge(self) -> float:
        """Upper edge of the highest band of any range [Hz] (what the receiver synthesis must carry)."""
        return max(self.edges("vibration")[1], self.edges("noise")[1])
