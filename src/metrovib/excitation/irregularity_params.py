"""Irregularity schemas: the validated parameters of the built-in rail profiles (SI units)."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from ..case.params import MAX_SEED, NonNegative, Params, Positive

__all__ = ["NoIrregularityParams", "FRAParams", "ProfileParams"]


# --- irregularity ------------------------------------------------------------------------------
class _IrregularityBase(Params):
    fade_in: NonNegative = Field(
        5.0, description="length over which the profile fades in after x_start (half cosine) [m]")


class NoIrregularityParams(Params):
    """A perfectly smooth rail."""

    model: Literal["none"] = "none"


class FRAParams(_IrregularityBase):
    """US FRA vertical profile PSD, harmonic superposition (docs/model.md §6)."""

    model: Literal["fra"] = "fra"
    grade: Annotated[int, Field(ge=1, le=6)] = Field(6, description="FRA track class 1..6")
    seed: Annotated[int, Field(ge=0, le=MAX_SEED)] = Field(1, description="random seed of the phases")
    wavelength_min: Positive = Field(1.524, description="shortest wavelength [m]")
    wavelength_max: Positive = Field(120.0, description="longest wavelength [m]")
    n_harmonics: Annotated[int, Field(ge=16, le=100000)] = Field(2000, description="number of harmonics")

    @model_validator(mode="after")
    def _band(self):
        if self.wavelength_min >= self.wavelength_max:
            raise ValueError(f"@wavelength_min: {self.wavelength_min} m must be below wavelength_max "
                             f"= {self.wavelength_max} m")
        return self


class ProfileParams(_IrregularityBase):
    """A measured or designed profile from CSV (header line; columns x [m], r [m], + upward)."""

    model: Literal["profile"] = "profile"
    file: str = Field(description="CSV path, relative to the case file")
    fade_in: NonNegative = Field(0.0, description="half-cosine fade-in length after x_start [m]")
