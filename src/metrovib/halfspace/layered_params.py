"""Schemas of the horizontally layered soil (SI units).

A profile is a stack of homogeneous, isotropic, hysteretically damped layers, counted from the free
surface downwards. The last layer is either a half-space (``bedrock = false``) or a layer of finite
thickness on rigid bedrock (``bedrock = true``).

Rule for thicknesses: every layer but the last must have ``thickness``; the last layer must have
``thickness`` if and only if ``bedrock`` is true (a half-space has no thickness, and a layer on
bedrock needs one). Each layer gives its elasticity as exactly one of the pairs
(``shear_wave_speed``, ``compression_wave_speed``) or (``E``, ``poisson``).
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field, ValidationError, model_validator

from metrovib.errors import CaseError

from ..case.params import NonNegative, Params, Positive

__all__ = ["LayerParams", "LayeredSoilParams", "soil_from_dict"]


class LayerParams(Params):
    """One homogeneous soil layer: elastic constants, density, loss factor and thickness."""

    thickness: Positive | None = Field(
        None, description="layer thickness [m]; absent for the half-space (last layer without bedrock)")
    shear_wave_speed: Positive | None = Field(None, description="shear wave speed c_s [m/s]")
    compression_wave_speed: Positive | None = Field(None, description="compression wave speed c_p [m/s]")
    E: Positive | None = Field(None, description="Young's modulus [Pa]")
    poisson: Annotated[float, Field(gt=-1.0, lt=0.5, allow_inf_nan=False)] | None = Field(
        None, description="Poisson's ratio [-], in (-1, 0.5)")
    density: Positive = Field(description="mass density [kg/m^3]")
    loss_factor: NonNegative = Field(
        0.0, description="hysteretic loss factor eta [-]: mu* = mu (1 + i eta), lambda* likewise")

    @model_validator(mode="after")
    def _one_pair(self):
        speeds = (self.shear_wave_speed, self.compression_wave_speed)
        moduli = (self.E, self.poisson)
        n_speed = sum(v is not None for v in speeds)
        n_mod = sum(v is not None for v in moduli)
        if n_speed and n_mod:
            raise ValueError("@shear_wave_speed: give either (shear_wave_speed, compression_wave_speed) "
                             "or (E, poisson), not both")
        if n_speed == 1:
            key = "compression_wave_speed" if self.compression_wave_speed is None else "shear_wave_speed"
            raise ValueError(f"@{key}: missing; shear_wave_speed and compression_wave_speed go together")
        if n_mod == 1:
            key = "poisson" if self.poisson is None else "E"
            raise ValueError(f"@{key}: missing; E and poisson go together")
        if not n_speed and not n_mod:
            raise ValueError("@shear_wave_speed: give (shear_wave_speed, compression_wave_speed) "
                             "or (E, poisson)")
        if n_speed and self.compression_wave_speed <= self.shear_wave_speed * np.sqrt(4.0 / 3.0):
            raise ValueError(
                f"@compression_wave_speed: {self.compression_wave_speed} m/s must exceed "
                f"sqrt(4/3) shear_wave_speed = {self.shear_wave_speed * np.sqrt(4.0 / 3.0):.6g} m/s "
                "(Poisson's ratio above -1)")
        return self

    @property
    def cs(self) -> float:
        """Shear wave speed c_s [m/s] (undamped)."""
        if self.shear_wave_speed is not None:
            return float(self.shear_wave_speed)
        return float(np.sqrt(self.E / (2.0 * (1.0 + self.poisson)) / self.density))

    @property
    def cp(self) -> float:
        """Compression wave speed c_p [m/s] (undamped)."""
        if self.compression_wave_speed is not None:
            return float(self.compression_wave_speed)
        nu = self.poisson
        return float(np.sqrt(self.E * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu)) / self.density))

    @property
    def nu(self) -> float:
        """Poisson's ratio [-]."""
        if self.poisson is not None:
            return float(self.poisson)
        r2 = (self.cp / self.cs) ** 2
        return float((r2 - 2.0) / (2.0 * (r2 - 1.0)))

    @property
    def mu(self) -> float:
        """Shear modulus (undamped) [Pa]."""
        return self.density * self.cs ** 2

    @property
    def lam(self) -> float:
        """Lamé's first parameter (undamped) [Pa]."""
        return self.density * (self.cp ** 2 - 2.0 * self.cs ** 2)


class LayeredSoilParams(Params):
    """A horizontally layered soil over a half-space or on rigid bedrock, with the tunnel depth."""

    model: Literal["half_space"] = "half_space"
    axis_depth: Positive = Field(description="depth of the tunnel axis below the free surface [m]")
    layers: list[LayerParams] = Field(description="layers from the surface down (array of tables)")
    bedrock: bool = Field(
        False, description="true: the last layer (with thickness) rests on rigid bedrock; "
                           "false: the last layer (without thickness) is a half-space")

    @model_validator(mode="after")
    def _stack(self):
        if not self.layers:
            raise ValueError("@layers: at least one layer is required")
        for i, layer in enumerate(self.layers[:-1]):
            if layer.thickness is None:
                raise ValueError(f"@layers[{i}].thickness: every layer but the last needs a thickness [m]")
        last = len(self.layers) - 1
        if self.bedrock and self.layers[-1].thickness is None:
            raise ValueError(f"@layers[{last}].thickness: the last layer rests on bedrock "
                             "(bedrock = true) and needs a thickness [m]")
        if not self.bedrock and self.layers[-1].thickness is not None:
            raise ValueError(f"@layers[{last}].thickness: the last layer is a half-space "
                             "(bedrock = false) and must not have a thickness")
        return self

    @property
    def interfaces(self) -> np.ndarray:
        """Depths of the layer interfaces below the surface, surface (0) included [m], shape (n,).

        The last entry is the top of the half-space, or the bedrock depth when ``bedrock``.
        """
        h = [layer.thickness for layer in self.layers if layer.thickness is not None]
        return np.concatenate([[0.0], np.cumsum(h)])


def soil_from_dict(raw: dict, prefix: str = "soil") -> LayeredSoilParams:
    """Validate a raw table (e.g. a case-file section) into :class:`LayeredSoilParams`.

    Parameters
    ----------
    raw : dict
        The raw soil table (layer thicknesses [m], moduli [Pa], densities [kg/m^3], loss
        factors [-]).
    prefix : str
        Dotted key prepended to every error message (e.g. ``soil``).

    Raises
    ------
    CaseError
        One message per problem, each starting with its dotted key (``soil.layers[1].thickness``).
    """
    try:
        return LayeredSoilParams.model_validate(raw)
    except ValidationError as exc:
        messages, keys = [], []
        for err in exc.errors(include_url=False):
            loc = [prefix] + list(err["loc"])
            msg = err["msg"].removeprefix("Value error, ")
            if msg.startswith("@"):
                field, msg = msg[1:].split(":", 1)
                loc, msg = loc + [field], msg.strip()
            key = ""
            for part in loc:
                key += f"[{part}]" if isinstance(part, int) else (f".{part}" if key else str(part))
            if err["type"] == "extra_forbidden":
                msg = "unknown key"
            elif err["type"] == "missing":
                msg = "required key missing"
            keys.append(key)
            messages.append(f"{key}: {msg}")
        raise CaseError(messages, key=keys[0]) from None
