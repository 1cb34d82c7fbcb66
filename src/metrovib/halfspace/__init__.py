"""Layered half-space: Green's functions by the direct stiffness method and Rayleigh dispersion.

Conventions (metrovib-wide): SI units; time factor ``exp(+i omega t)``; forward transform
``u(xi) = ∫ u(x) exp(-i xi x) dx``; hysteretic damping ``mu* = mu (1 + i eta)``, ``lambda*`` likewise;
vertical wavenumbers on the branch ``Re >= 0``.

Axes of this package: x, y horizontal, **z = depth, positive downward** (internally and in the
public API): vertical forces and vertical displacements are positive **down**. The tunnel model's
axes (x along the tunnel, y horizontal, z up, origin on the tunnel axis) map by
``depth = soil.axis_depth - z``; vertical components change sign, so a transfer matrix in tunnel
axes is ``G_up = S G S`` with ``S = diag(1, 1, -1)`` (x, y unchanged).

2.5D transfer convention: ``G(xi_x, y) = ∫ u(x, y) exp(-i xi_x x) dx`` for a unit point force at
x = 0; a force density on the cavity ``f(x, y_s, z_s)`` (N/m^2 of surface, say) with
``F(xi_x) = ∫ f exp(-i xi_x x) dx`` gives ``u(xi_x; y_r, z_r) = ∫ G(xi_x, y_r - y_s; z_s, z_r)
F(xi_x; s) ds`` over the cavity contour, and ``u(x) = 1/(2 pi) ∫ u(xi_x) exp(+i xi_x x) dxi_x``.

Public functions
----------------
point_load_response(soil, source_depth, receivers, freqs, direction="z", tol=1e-4)
    Displacement [m/N] at (x, y, depth) receivers due to a unit point force at (0, 0, source_depth)
    (Hankel route, n = 0 and n = 1 cylindrical harmonics).
transfer_2p5d(soil, xi_x, y, freq, source_depth, receiver_depth, tol=1e-4)
    2.5D transfer G(xi_x, y) [m^2/N]: the forward x-transform of the point-force response.
transfer_xy(soil, xi_x, xi_y, freq, source_depth, receiver_depth)
    The 3x3 (xi_x, xi_y) transfer [m^3/N] (``cartesian_transfer`` is the low-level form on a
    discretised profile; see :mod:`.kernels`).
rayleigh_dispersion(soil, freqs, n_modes=1)
    Rayleigh-mode phase velocities [m/s] of the undamped profile.
rayleigh_speed(poisson, cs)
    Closed-form Rayleigh speed of a homogeneous half-space [m/s].
"""

from __future__ import annotations

from .dispersion import rayleigh_dispersion, rayleigh_speed, stiffness_determinant
from .green import PointLoadResult, point_load_response
from .green_2p5d import transfer_2p5d, transfer_xy
from .kernels import cartesian_transfer, kernels, static_asymptote
from .layered_params import LayeredSoilParams, LayerParams, soil_from_dict
from .stiffness import Profile, discretise, global_stiffness

__all__ = [
    "LayerParams", "LayeredSoilParams", "soil_from_dict", "point_load_response", "PointLoadResult",
    "transfer_2p5d", "transfer_xy", "cartesian_transfer", "kernels", "static_asymptote", "rayleigh_dispersion",
    "rayleigh_speed", "stiffness_determinant", "Profile", "discretise", "global_stiffness",
]
