"""Schemas of the tunnel-soil propagation model (SI units), validated at the input boundary.

``TunnelParams`` describes the lining (Flügge thin shell or elastic annulus), ``SoilParams`` the
homogeneous full space around it. Both are frozen pydantic models with unknown keys forbidden, like
every schema in :mod:`metrovib.case.params`; :func:`tunnel_params` and :func:`soil_params` accept either a
schema instance or a plain dict and turn every validation problem into one
:class:`metrovib.errors.CaseError` whose lines start with the dotted key concerned.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import Field, ValidationError, model_validator

from ..case.params import NonNegative, Params, Positive
from ..errors import CaseError

__all__ = ["TunnelParams", "SoilParams", "tunnel_params", "soil_params"]

Poisson = Annotated[float, Field(gt=-1.0, lt=0.5, allow_inf_nan=False)]
LossFactor = Annotated[float, Field(ge=0.0, lt=1.0, allow_inf_nan=False)]


class TunnelParams(Params):
    """Tunnel lining, infinitely long and straight, loaded at its invert (the lowest point).

    ``pip_thin``: Flügge thin cylindrical shell of mean radius ``radius``.
    ``pip_thick``: elastic annulus from ``radius`` (inner) to ``radius + thickness`` (outer).
    """

    model: Literal["pip_thin", "pip_thick"] = Field(
        "pip_thin", description="lining model: 'pip_thin' (Flügge shell) or 'pip_thick' (elastic annulus)")
    radius: Positive = Field(description="mean radius (pip_thin) or inner radius (pip_thick) [m]")
    thickness: Positive = Field(description="lining wall thickness [m]")
    E: Positive = Field(description="Young's modulus of the lining [Pa]")
    poisson: Poisson = Field(description="Poisson's ratio of the lining [-]")
    density: Positive = Field(description="density of the lining [kg/m^3]")
    loss_factor: LossFactor = Field(0.0, description="hysteretic loss factor of the lining [-]")
    load_width: NonNegative = Field(
        0.0, description="arc length, measured on the loaded surface, over which the invert load "
                         "is spread [m]; 0 = concentrated on the invert line")

    @model_validator(mode="after")
    def _geometry(self):
        if self.model == "pip_thin" and self.thickness >= self.radius:
            raise ValueError(f"@thickness: {self.thickness} m must be less than the mean radius "
                             f"{self.radius} m of a thin shell")
        if self.load_width >= 2 * math.pi * self.load_radius:
            raise ValueError(f"@load_width: {self.load_width} m exceeds the circumference "
                             f"{2 * math.pi * self.load_radius:.4g} m of the loaded surface")
        return self

    @property
    def load_radius(self) -> float:
        """Radius of the surface carrying the invert load [m] (mean radius thin, inner radius thick)."""
        return self.radius

    @property
    def soil_radius(self) -> float:
        """Radius of the tunnel-soil interface [m] (mean radius thin, outer radius thick)."""
        return self.radius if self.model == "pip_thin" else self.radius + self.thickness

    @property
    def half_angle(self) -> float:
        """Half-angle phi0 of the loaded arc [rad]: ``load_width / (2 load_radius)``."""
        return 0.5 * self.load_width / self.load_radius


class SoilParams(Params):
    """Homogeneous, isotropic, hysteretically damped full space.

    Give exactly one pair: ``E`` and ``poisson``, or ``shear_wave_speed`` and
    ``compression_wave_speed``; the other pair is derived (properties ``cs``, ``cp``, ``nu``,
    ``youngs_modulus``).
    """

    model: Literal["full_space"] = Field("full_space", description="soil model: 'full_space'")
    E: Positive | None = Field(None, description="Young's modulus [Pa]")
    poisson: Poisson | None = Field(None, description="Poisson's ratio [-], below 0.5")
    shear_wave_speed: Positive | None = Field(None, description="shear wave speed c_s [m/s]")
    compression_wave_speed: Positive | None = Field(None, description="compression wave speed c_p [m/s]")
    density: Positive = Field(description="density [kg/m^3]")
    loss_factor: LossFactor = Field(0.0, description="hysteretic loss factor (on both Lamé moduli) [-]")

    @model_validator(mode="after")
    def _one_pair(self):
        moduli = (self.E is not None, self.poisson is not None)
        speeds = (self.shear_wave_speed is not None, self.compression_wave_speed is not None)
        if any(moduli) and any(speeds):
            raise ValueError("@E: give either E and poisson, or shear_wave_speed and "
                             "compression_wave_speed, not both pairs")
        if any(moduli) and not all(moduli):
            key = "poisson" if self.poisson is None else "E"
            raise ValueError(f"@{key}: required with {'E' if key == 'poisson' else 'poisson'}")
        if any(speeds) and not all(speeds):
            key = "compression_wave_speed" if self.compression_wave_speed is None else "shear_wave_speed"
            raise ValueError(f"@{key}: required with the other wave speed")
        if not any(moduli) and not any(speeds):
            raise ValueError("@E: give either E [Pa] and poisson [-], or shear_wave_speed and "
                             "compression_wave_speed [m/s]")
        if all(speeds) and self.compression_wave_speed <= self.shear_wave_speed * math.sqrt(4.0 / 3.0):
            raise ValueError(
                f"@compression_wave_speed: {self.compression_wave_speed} m/s must exceed "
                f"sqrt(4/3) c_s = {self.shear_wave_speed * math.sqrt(4 / 3):.6g} m/s (Poisson's ratio "
                f"below 0.5)")
        return self

    @property
    def shear_modulus(self) -> float:
        """Real shear modulus mu [Pa]."""
        if self.E is not None:
            return self.E / (2.0 * (1.0 + self.poisson))
        return self.density * self.shear_wave_speed ** 2

    @property
    def nu(self) -> float:
        """Poisson's ratio [-] (given or derived from the wave speeds)."""
        if self.poisson is not None:
            return self.poisson
        r2 = (self.compression_wave_speed / self.shear_wave_speed) ** 2
        return (r2 - 2.0) / (2.0 * (r2 - 1.0))

    @property
    def youngs_modulus(self) -> float:
        """Young's modulus [Pa] (given or derived)."""
        return self.E if self.E is not None else 2.0 * self.shear_modulus * (1.0 + self.nu)

    @property
    def cs(self) -> float:
        """Shear wave speed of the undamped soil [m/s]."""
        return math.sqrt(self.shear_modulus / self.density)

    @property
    def cp(self) -> float:
        """Compression wave speed of the undamped soil [m/s]."""
        nu = self.nu
        return self.cs * math.sqrt(2.0 * (1.0 - nu) / (1.0 - 2.0 * nu))

    @property
    def lame_lambda(self) -> float:
        """Real first Lamé constant lambda [Pa]."""
        return self.density * (self.cp ** 2 - 2.0 * self.cs ** 2)


def _coerce(cls, value: Any, section: str):
    if isinstance(value, cls):
        return value
    if not isinstance(value, dict):
        raise CaseError(f"{section}: must be a {cls.__name__} or a table/dict (got {type(value).__name__})",
                        key=section)
    try:
        return cls.model_validate(value)
    except ValidationError as exc:
        lines = []
        for err in exc.errors():
            loc = ".".join(str(p) for p in err["loc"])
            msg = err["msg"]
            if msg.startswith("Value error, @"):
                key, _, rest = msg[len("Value error, @"):].partition(": ")
                loc, msg = key, rest
            elif err["type"] == "extra_forbidden":
                allowed = ", ".join(cls.model_fields)
                msg = f"unknown key; allowed: {allowed}"
            dotted = f"{section}.{loc}" if loc else section
            lines.append(f"{dotted}: {msg}")
        raise CaseError(lines, key=lines[0].split(":")[0]) from None


def tunnel_params(value: TunnelParams | dict) -> TunnelParams:
    """Validate a tunnel given as :class:`TunnelParams` or dict; bad input raises ``CaseError``.

    Parameters
    ----------
    value : TunnelParams or dict
        Tunnel lining (dimensions in [m], moduli in [Pa], density in [kg/m^3]); a dict is
        validated into :class:`TunnelParams`.
    """
    return _coerce(TunnelParams, value, "tunnel")


def soil_params(value: SoilParams | dict) -> SoilParams:
    """Validate a soil given as :class:`SoilParams` or dict; bad input raises ``CaseError``.

    Parameters
    ----------
    value : SoilParams or dict
        Full-space soil (modulus [Pa] or wave speeds [m/s], density [kg/m^3], loss factor [-]); a
        dict is validated into :class:`SoilParams`.
    """
    return _coerce(SoilParams, value, "soil")
