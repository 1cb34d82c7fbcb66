"""Vehicle and contact schemas: the validated parameters of the built-in vehicles and contact laws."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from ..case.params import Finite, NonNegative, Params, Positive

__all__ = ["QuarterCarParams", "MovingForceParams", "HertzParams", "LinearParams"]


# --- vehicle -----------------------------------------------------------------------------------
class QuarterCarParams(Params):
    """The paper's quarter car (Sect. 3): car body, bogie and wheel on one rail."""

    model: Literal["quarter_car"] = "quarter_car"
    car_body_mass: Positive = Field(description="car body share on this wheel [kg]")
    bogie_mass: Positive = Field(description="bogie share on this wheel [kg]")
    wheel_mass: Positive = Field(description="wheel (half wheelset) mass [kg]")
    secondary_stiffness: Positive = Field(description="car body - bogie [N/m]")
    secondary_damping: NonNegative = Field(0.0, description="car body - bogie [N s/m]")
    primary_stiffness: Positive = Field(description="bogie - wheel [N/m]")
    primary_damping: NonNegative = Field(0.0, description="bogie - wheel [N s/m]")


class MovingForceParams(Params):
    """A constant downward force moving at the run speed (no contact, no vehicle DOFs)."""

    model: Literal["moving_force"] = "moving_force"
    force: Finite = Field(description="downward force [N]")


# --- contact -----------------------------------------------------------------------------------
class _ContactBase(Params):
    solver: Literal["exact", "fixed_point"] = Field(
        "exact", description="per-step contact solution: safeguarded Newton or the paper's iteration")
    tolerance: Annotated[float, Field(gt=0, lt=1)] = Field(
        1e-10, description="relative tolerance of the fixed-point iteration [-]")
    max_iterations: Annotated[int, Field(ge=1, le=1_000_000)] = Field(200, description="fixed-point iteration limit")
    relaxation: Annotated[float, Field(gt=0, le=1)] = Field(
        1.0, description="fixed-point relaxation factor mu in (0, 1]")


class HertzParams(_ContactBase):
    """Non-linear Hertz contact ``P = (delta / G)^1.5`` with loss of contact (docs/model.md §5)."""

    model: Literal["hertz"] = "hertz"
    G: Positive | None = Field(None, description="Hertz constant [m/N^(2/3)]")
    wheel_radius: Positive | None = Field(None, description="wheel rolling radius [m]")
    tread: Literal["conical", "worn"] = Field("conical", description="tread for G(R)")

    @model_validator(mode="after")
    def _g_or_radius(self):
        if self.G is None and self.wheel_radius is None:
            raise ValueError("@G: give either G [m/N^(2/3)] or wheel_radius [m] (+ tread)")
        if self.G is not None and self.wheel_radius is not None:
            raise ValueError("@G: give either G or wheel_radius, not both")
        return self

    @property
    def hertz_constant(self) -> float:
        """The Hertz constant G [m/N^(2/3)], from ``G`` or from ``wheel_radius`` and ``tread``."""
        if self.G is not None:
            return self.G
        if self.tread == "conical":
            return 4.57 * self.wheel_radius ** -0.149 * 1e-8
        return 3.86 * self.wheel_radius ** -0.115 * 1e-8


class LinearParams(_ContactBase):
    """Linear contact spring ``P = k delta`` (unilateral: P = 0 when delta <= 0)."""

    model: Literal["linear"] = "linear"
    stiffness: Positive = Field(description="contact stiffness [N/m]")
