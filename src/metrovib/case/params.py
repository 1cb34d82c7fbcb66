"""Case-file schemas: the base of every schema, the constrained number types, ``[run]`` and ``[output]``.

Each section of a case file (``docs/case-format.md``) is validated by a pydantic model at the input
boundary. Unknown keys are rejected; every number carries its unit in the field description.
Physics modules receive these frozen objects and never raw dicts. The schemas of the built-in
models live with their stage: :mod:`metrovib.track.track_params`,
:mod:`metrovib.vehicle.vehicle_params`, :mod:`metrovib.excitation.irregularity_params`.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

__all__ = ["Params", "Positive", "NonNegative", "Finite", "NewmarkParams", "RunParams", "ProbeParams",
           "OutputParams", "MAX_ELEMENTS", "MAX_STEPS", "MAX_SEED", "ENGINE_NAMES"]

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
