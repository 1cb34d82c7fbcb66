"""Case keys of ground vibration: ``[tunnel]``, ``[soil]``, ``[[receivers]]``, ``[propagation]``.

The schemas and their validation (a leaf module: :mod:`metrovib.case.config` uses it); the
computation is :mod:`metrovib.propagation`, the transfer functions :mod:`metrovib.ground`. The
pipe-in-pipe model is registered here under :data:`metrovib.case.registry.PROPAGATION` as ``"pip"``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, ValidationError, model_validator

from ..case.params import Finite, Params, Positive
from ..case.registry import PROPAGATION, register_sections
from ..ground.buildings import BUILDING_METHODS, BUILDINGS
from ..ground.ground_params import SoilParams, TunnelParams
from ..halfspace.layered_params import LayeredSoilParams
from ..results.result_format import RECEIVER_VARIABLES

__all__ = ["RoomParams", "ReceiverParams", "PropagationParams", "PipParams", "PipModel", "GroundSpec",
           "ground_from_dict",
           "GROUND_SECTIONS", "RECEIVER_VARIABLES"]

#: the case sections of the propagation model (in the order a resolved case writes them)
GROUND_SECTIONS = ("tunnel", "soil", "receivers", "propagation", "criteria")

# ---------------------------------------------------------------- schemas
class RoomParams(Params):
    """The room a receiver's floor radiates into, for its ground-borne noise (``[receivers.room]``).

    ``L_p = L_v + 10 lg sigma + 10 lg(4 S / A) - 5.6 dB`` per band (:mod:`metrovib.assess.noise`).
    Typical values: sigma about 1 above the floor's coincidence frequency, lower below it (0.1-1 for
    timber floors at 30-60 Hz [GUESS]); a furnished 4 m x 4 m room radiating from its floor has
    S = 16 m^2 and A = 8-16 m^2 sabine (reverberation time 0.5 s in 40 m^3), 10 lg(4 S / A) = +6 to
    +9 dB; the FTA rule (sigma = 1, 4 S / A = 1, the default) is the room term 0 dB.
    """

    radiation_efficiency: Positive = Field(1.0, description="radiation efficiency sigma of the floor [-]")
    radiating_area: Positive | None = Field(None, description="radiating area S [m^2] (with absorption_area)")
    absorption_area: Positive | None = Field(None, description="room absorption area A [m^2 sabine] "
                                                               "(with radiating_area)")

    @model_validator(mode="after")
    def _both(self):
        if (self.radiating_area is None) != (self.absorption_area is None):
            raise ValueError("@radiating_area: give radiating_area and absorption_area together (the room term "
                             "10 lg(4 S / A)) or neither (0 dB, the FTA rule)")
        return self


class ReceiverParams(Params):
    """A point in the soil where the ground motion is computed (``[[receivers]]``)."""

    name: str = Field(description="label of the receiver (unique)")
    x: Finite = Field(description="position along the track, in the track's x [m]")
    y: Finite = Field(description="horizontal offset from the tunnel axis [m]")
    z: Finite = Field(description="height above the tunnel axis [m] (ground surface: the axis depth)")
    building: str | None = Field(None, description="FTA building/foundation type for the floor level; "
                                                   "allowed: " + ", ".join(BUILDINGS))
    floors_above_grade: Annotated[int, Field(ge=0, le=10)] = Field(
        0, description="floor of the receiver above grade for the FTA floor attenuation (0 = ground floor)")
    building_method: str = Field(
        "general", description="building adjustment: 'general' (FTA general assessment, flat coupling loss "
                               "and +6 dB) or 'detailed' (per-band FTA detailed-assessment coupling-loss "
                               "curves and ANC 2001 floor amplification); allowed: " + ", ".join(BUILDING_METHODS))
    horizontal: bool = Field(False, description="also the horizontal motion (not available yet: must be false)")
    room: RoomParams | None = Field(None, description="room for the ground-borne noise (table; default the FTA "
                                                      "rule, L_p = L_v - 5.6 dB)")

    @model_validator(mode="after")
    def _checks(self):
        if self.building is not None and self.building not in BUILDINGS:
            raise ValueError(f"@building: unknown building type {self.building!r}; allowed: {', '.join(BUILDINGS)}")
        if self.building_method not in BUILDING_METHODS:
            raise ValueError(f"@building_method: unknown method {self.building_method!r}; allowed: "
                             f"{', '.join(BUILDING_METHODS)}")
        if self.room is not None and self.building is None:
            raise ValueError("@room: a room needs the receiver's building (the floor it radiates from); set "
                             "building, allowed: " + ", ".join(BUILDINGS))
        if self.horizontal:
            raise ValueError("@horizontal: horizontal receiver motion is not available yet "
                             "(metrovib.ground.receiver_response is vertical only); allowed: false")
        return self


class PropagationParams(Params):
    """How the run's forces enter the tunnel and how the receiver histories are computed."""

    coupling: Literal["substructure", "rigid"] = Field(
        "substructure", description="tunnel compliance: 'substructure' (frequency-wavenumber correction "
                                    "F = H_s (H_s + H_r)^-1 F_b) or 'rigid' (the blocked force of the run)")
    track_factor: Positive = Field(
        2.0, description="force on the tunnel per force of the modelled track (2: half-track model, both "
                         "rails in phase) [-]")
    fmax: Positive | None = Field(
        None, description="highest frequency propagated [Hz]; lines above are zero. Default: the upper edge of "
                          "the highest [assessment] band (noise_bands: 281.8 Hz for 250 Hz) plus 10 / T, at most the "
                          "Nyquist frequency; a value below the upper edge of the highest vibration band is an error")
    freq_step: Positive = Field(
        0.5, description="frequency step of the transfer functions and of the coupling correction, "
                         "interpolated onto the FFT lines [Hz]")
    coupling_freq_step: Positive = Field(
        1.0, description="frequency step of the substructure correction, interpolated onto the lines [Hz]")
    tol: Annotated[float, Field(ge=1e-8, lt=0.5)] = Field(1e-3, description="relative tolerance of the "
                                                                             "transfer functions [-]")
    x_window: Positive | None = Field(
        None, description="use only the nodes within this distance of the receivers' x range [m] "
                          "(default: the whole track)")
    roll: Annotated[float, Field(ge=0.0, le=60.0)] = Field(
        2.0, description="seconds the force record is continued before t = 0 and after its end by its first "
                         "and last patterns moving on at the train's speed (a steady passage; 0: none) [s]")


class PipParams(Params):
    """The pipe-in-pipe propagation model: a tunnel ([tunnel]) in a full space or, by the
    fictitious-force method, in a layered half-space ([soil] model = "half_space")."""

    model: Literal["pip"] = "pip"
    tunnel: TunnelParams = Field(description="lining (table, metrovib.ground.TunnelParams)")
    soil: SoilParams | LayeredSoilParams = Field(
        description="soil (table): model = 'full_space' (metrovib.ground.SoilParams) or 'half_space' "
                    "(metrovib.halfspace.LayeredSoilParams)")

    @property
    def layered(self) -> bool:
        return isinstance(self.soil, LayeredSoilParams)


@dataclass(frozen=True)
class PipModel:
    """The PiP model of :class:`PipParams`: the transfer functions of :mod:`metrovib.ground`."""

    params: PipParams

    def point_receptance(self, receivers, freqs, **kwargs):
        """Receiver displacement per unit downward invert point force, complex (n_freq, n_receiver) [m/N]."""
        if self.params.layered:
            from ..ground.halfspace_tunnel import halfspace_point_receptance as point_receptance
        else:
            from ..ground.transfer import fullspace_point_receptance as point_receptance

        return point_receptance(self.params.tunnel, self.params.soil, receivers, freqs, **kwargs)

    def line_receptance(self, receivers, freqs, **kwargs):
        """Per unit force per metre along the whole tunnel [m^2/N], complex (n_freq, n_receiver)."""
        if self.params.layered:
            from ..ground.halfspace_tunnel import halfspace_line_receptance as line_receptance
        else:
            from ..ground.transfer import fullspace_line_receptance as line_receptance

        return line_receptance(self.params.tunnel, self.params.soil, receivers, freqs, **kwargs)

    @property
    def tunnel_soil(self) -> SoilParams:
        """The full-space soil around the tunnel (a layered soil: the layer containing the axis; the
        fictitious-force method neglects the surface's back-scattering onto the tunnel)."""
        if not self.params.layered:
            return self.params.soil
        from ..ground.halfspace_tunnel import tunnel_layer

        return tunnel_layer(self.params.soil, self.params.tunnel)[1]

    def receiver_response(self, force_per_metre, x_nodes, dt, receivers, **kwargs):
        """Receiver histories (:func:`metrovib.ground.receiver_response`)."""
        from ..ground import receiver_response

        return receiver_response(force_per_metre, x_nodes, dt, self.params.tunnel, self.params.soil,
                                 receivers, **kwargs)

    def invert_receptance(self, xi, omega, tol=1e-3):
        """Invert receptance in the wavenumber domain, ``H_r(xi, w)`` [m^2/N], shape (len(xi),).

        Displacement transform of the loaded line (soil interface radius, theta = 0; for
        ``pip_thick`` the outer lining surface, a stiff-lining approximation) per unit point force,
        the ring-mode series summed until its remainder estimate is below ``tol``.
        """
        from ..ground.coupled import System
        from ..ground.synthesis import MAX_MODES, modal_integrand, mode_remainder

        system = System.from_params(self.params.tunnel, self.tunnel_soil)
        xi = np.abs(np.asarray(xi, dtype=float))
        n_max = 40
        while True:
            f = modal_integrand(system, n_max, xi, omega, np.array([system.a_soil]), np.zeros(1))[..., 0]
            total = f.sum(0)
            if np.all(mode_remainder(f) <= tol * np.abs(total)) or n_max >= MAX_MODES - 1:
                return total
            n_max = min(MAX_MODES - 1, n_max + 20)


PROPAGATION.register("pip", PipParams, PipModel, builtin=True)


@dataclass(frozen=True)
class GroundSpec:
    """The validated propagation sections of a case (or of a GROUND.toml for ``metrovib propagate``)."""

    tunnel: TunnelParams
    soil: SoilParams | LayeredSoilParams
    receivers: tuple = ()
    propagation: PropagationParams = PropagationParams()
    criteria: tuple = ()                 # CriterionParams: the case's own limits ([[criteria]])

    @property
    def model(self) -> PipModel:
        return PROPAGATION.build(PipParams(tunnel=self.tunnel, soil=self.soil))

    @property
    def points(self) -> np.ndarray:
        """Receiver (x, y, z) [m], shape (n_receiver, 3)."""
        return np.array([[r.x, r.y, r.z] for r in self.receivers], dtype=float).reshape(-1, 3)

    def to_dict(self) -> dict:
        out = {"tunnel": self.tunnel.model_dump(mode="json", exclude_none=True),
               "soil": self.soil.model_dump(mode="json", exclude_none=True)}
        if self.receivers:
            out["receivers"] = [r.model_dump(mode="json", exclude_none=True) for r in self.receivers]
        out["propagation"] = self.propagation.model_dump(mode="json", exclude_none=True)
        if self.criteria:
            out["criteria"] = [c.model_dump(mode="json", exclude_none=True) for c in self.criteria]
        return out


def _fmax_errors(prop, data) -> list[str]:
    """``propagation.fmax`` and the output's Nyquist frequency against the case's ``[assessment]``
    vibration bands (raw sections; invalid ones are reported by the case itself)."""
    from ..case.params import AssessmentParams

    if prop is None:
        return []
    try:
        a = AssessmentParams.model_validate(data.get("assessment", {}))
    except ValidationError:
        return []
    upper = a.edges("vibration")[1]
    bands = f"the bands of assessment.vibration_bands = {a.vibration_bands} (upper edge {upper:.4g} Hz)"
    if prop.fmax is not None and prop.fmax < upper:
        return [f"propagation.fmax: {prop.fmax:g} Hz cuts {bands}, which the overall levels need; allowed: >= "
                f"{upper:.4g} Hz (plus the 10 / T margin of metrovib check), or leave fmax out (the default covers "
                f"the assessment's bands), or narrow assessment.vibration_bands"]
    run, out = data.get("run"), data.get("output") or {}
    try:
        dt = float(run["dt"]) * int(out.get("every", 1))
    except (KeyError, TypeError, ValueError, AttributeError):
        return []
    if dt > 0 and 0.5 / dt < upper:
        return [f"output.every: the output's Nyquist frequency 0.5 / (run.dt x output.every) = {0.5 / dt:.4g} Hz cuts "
                f"{bands}, which the receivers' overall levels need; allowed: output.every <= "
                f"{max(1, int(0.5 / (upper * float(run['dt']))))}, or narrow assessment.vibration_bands"]
    return []


def ground_from_dict(data, errors: list, format_errors, *, need_receivers=False) -> GroundSpec | None:
    """Validate the propagation sections of ``data`` (problems appended to ``errors``).

    ``[tunnel]`` and ``[soil]`` come together; ``[[receivers]]`` and ``[propagation]`` need both.
    The case reads these sections through :func:`metrovib.case.registry.register_sections`.

    Parameters
    ----------
    data : mapping
        The raw case (top-level tables; lengths in [m], moduli in [Pa], densities in [kg/m^3]).
    errors : list of str
        Problems are appended here, one message per problem, starting with its dotted key.
    format_errors : callable
        ``format_errors(exc, schema, prefix)`` turns a pydantic error into the case's messages
        (:func:`metrovib.case.config._format_errors`).
    need_receivers : bool
        Whether at least one ``[[receivers]]`` entry is required [-] (a GROUND.toml: then
        ``propagation.fmax`` is checked against the run's ``[assessment]`` when it is propagated,
        otherwise against the case's here).

    Returns
    -------
    GroundSpec or None
        None when the case has none of the sections (or one of them is invalid).
    """
    _format_errors = format_errors
    present = [s for s in GROUND_SECTIONS if s in data]
    if not present and not need_receivers:
        return None
    n0 = len(errors)
    for s in ("tunnel", "soil"):
        if s not in data:
            why = f"the case has [{present[0]}]" if present else "needed to propagate"
            errors.append(f"{s}: required section missing ({why})")
    if need_receivers and not data.get("receivers"):
        errors.append("receivers: at least one [[receivers]] entry is needed")

    def one(schema, raw, prefix):
        if not isinstance(raw, dict):
            errors.append(f"{prefix}: must be a table (got {raw!r})")
            return None
        try:
            return schema.model_validate(raw)
        except ValidationError as exc:
            errors.extend(_format_errors(exc, schema, prefix))
            return None

    tunnel = one(TunnelParams, data["tunnel"], "tunnel") if "tunnel" in data else None
    layered = isinstance(data.get("soil"), dict) and data["soil"].get("model") == "half_space"
    soil = one(LayeredSoilParams if layered else SoilParams, data["soil"], "soil") if "soil" in data else None
    prop = one(PropagationParams, data.get("propagation", {}), "propagation")
    if not need_receivers:
        errors.extend(_fmax_errors(prop, data))
    raw_rec = data.get("receivers", [])
    receivers = []
    if not isinstance(raw_rec, list):
        errors.append("receivers: must be an array of tables [[receivers]]")
        raw_rec = []
    for i, r in enumerate(raw_rec):
        receivers.append(one(ReceiverParams, r, f"receivers[{i}]"))
    names = [r.name for r in receivers if r is not None]
    for name in {n for n in names if names.count(n) > 1}:
        errors.append(f"receivers[{names.index(name)}].name: {name!r} is used by more than one receiver")
    if tunnel is not None:
        a = tunnel.soil_radius
        for i, r in enumerate(receivers):
            if r is not None and math.hypot(r.y, r.z) < a * (1 + 1e-9) and (r.y, r.z) != (0.0, -a):
                errors.append(f"receivers[{i}].z: (y, z) = ({r.y}, {r.z}) m is at r = {math.hypot(r.y, r.z):.4g} m "
                              f"from the axis, inside the tunnel; allowed: r >= {a:g} m (the soil)")
    if isinstance(soil, LayeredSoilParams):
        for i, r in enumerate(receivers):
            if r is not None and r.z > soil.axis_depth * (1 + 1e-9):
                errors.append(f"receivers[{i}].z: {r.z} m is above the ground surface (soil.axis_depth = "
                              f"{soil.axis_depth} m above the axis); allowed: z <= {soil.axis_depth}")
    criteria = _criteria(data.get("criteria", []), names, errors, one)
    if len(errors) > n0:
        return None
    return GroundSpec(tunnel, soil, tuple(receivers), prop, tuple(criteria))


def _criteria(raw, receiver_names, errors, one) -> list:
    """``[[criteria]]``: validated, names unique, the receivers and buildings they name known."""
    from ..assess.criteria import CriterionParams

    if not isinstance(raw, list):
        errors.append("criteria: must be an array of tables [[criteria]]")
        return []
    out = [one(CriterionParams, c, f"criteria[{i}]") for i, c in enumerate(raw)]
    names = [c.name for c in out if c is not None]
    for name in {n for n in names if names.count(n) > 1}:
        errors.append(f"criteria[{names.index(name)}].name: {name!r} is used by more than one criterion")
    for i, c in enumerate(out):
        for r in (c.receivers or []) if c is not None else []:
            if r not in receiver_names:
                errors.append(f"criteria[{i}].receivers: no receiver is named {r!r}; allowed: "
                              f"{', '.join(receiver_names) or '(none)'}")
        for b in (c.buildings or []) if c is not None else []:
            if b not in BUILDINGS:
                errors.append(f"criteria[{i}].buildings: unknown building type {b!r}; allowed: {', '.join(BUILDINGS)}")
    return out


#: the case reads these sections through the registry (the case stage imports no later stage)
register_sections("ground", GROUND_SECTIONS, ground_from_dict)
