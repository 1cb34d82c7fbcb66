"""Tunnel-soil propagation: a tunnel (pipe-in-pipe) in a full space or in a layered half-space.

An infinitely long tunnel lining (Flügge thin shell or elastic annulus) in a homogeneous,
hysteretically damped full space, loaded at its invert; solved by ring modes and an axial
wavenumber transform (ground notes ``docs/ground-notes.md``; Forrest & Hunt, JSV 294 (2006)
678-705; Hussein & Hunt for the thick lining). In a layered half-space the tunnel's full-space
field is carried to the layered soil by fictitious forces (Hussein et al., JSV 2014;
:mod:`.halfspace_tunnel`, with the layered Green's functions of :mod:`metrovib.halfspace`).

Conventions: SI units, vertical displacement positive **downward**, time factor ``exp(+i omega t)``,
forward transform ``u~(xi) = int u exp(-i xi x) dx``. Receivers are (x, y, z): x along the tunnel,
y horizontal offset from the axis, z vertical **up** from the axis; the invert is at the bottom.

Public API
----------
point_receptance, line_receptance
    transfer functions at receivers (frequency domain), for a full-space soil (pipe-in-pipe) or a
    layered half-space (fictitious-force method, :mod:`.halfspace_tunnel`): :mod:`.receptances`
halfspace_point_receptance, halfspace_line_receptance
    deprecated names (release 0.1) of the half-space case of the two above
receiver_response
    receiver histories from a time-domain ground-force record
line_transfer_mobility, force_density, building_adjustment, velocity_levels
    FTA quantities
stokes, kelvin
    full-space Green's functions (references)
TunnelParams, SoilParams
    the validated schemas
"""

from .coupled import System
from .fta import (BUILDINGS, BuildingAdjustment, band_lines, building_adjustment, force_density,
                  line_transfer_mobility, third_octave_bands, velocity_levels)
from .ground_params import SoilParams, TunnelParams, soil_params, tunnel_params
from .stokes import kelvin, stokes
from .timedomain import ReceiverResponse, receiver_response
from .receptances import (halfspace_line_receptance, halfspace_point_receptance, line_receptance,
                          point_receptance, soil_model)

__all__ = [
    "TunnelParams", "SoilParams", "tunnel_params", "soil_params", "System",
    "point_receptance", "line_receptance", "receiver_response", "ReceiverResponse",
    "line_transfer_mobility", "force_density", "building_adjustment", "BuildingAdjustment",
    "BUILDINGS", "velocity_levels", "third_octave_bands", "band_lines", "stokes", "kelvin",
    "halfspace_point_receptance", "halfspace_line_receptance", "soil_model",
]
