"""Receivers near (or level with) the tunnel: the layered response split into full space + reflected.

The fictitious forces act on the circle r = a_soil, i.e. at every depth of the band
``axis_depth +- a_soil``. For a receiver whose depth is in (or near) that band the layered Green's
function of the nearest circle points decays only like ``exp(-k |z_r - z_s|)`` in the horizontal
wavenumber k (not at all for coincident depths): the wavenumber integrals of
:mod:`.hs_wavenumber` then need very long ranges and do not converge within the grid cap.

For such receivers (in the tunnel layer, within one ``a_soil`` of the band) the response is split:

``u = u_PiP + u_refl``

- ``u_PiP``: the field of the forces in the cavity-free full space of the tunnel layer. By
  construction of the fictitious forces (:func:`~.fictitious.fictitious_tractions`) this is the
  PiP exterior field, computed by the full-space solver itself (ring modes and one axial
  wavenumber, :func:`~metrovib.ground.point_receptance`; its own convergence control);
- ``u_refl``: the same forces through the *reflected* kernels, layered minus full space of the
  tunnel layer (:func:`.hs_wavenumber._kernel_values` with ``green = 'reflected'``). Between a
  source and a receiver in the same layer these are the waves reflected at the surface and the
  interfaces: their integrand decays like ``exp(-k g)``, g the shortest reflected depth path
  (:func:`reflection_gap`), for every receiver depth, including the band of source depths.

The reflected part goes through the same fictitious-force machinery (ring modes, circle points,
Richardson-controlled grid); its tolerance is relative to the total ``|u_PiP + u_refl|``.
"""

from __future__ import annotations

import numpy as np

from .receiver_groups import group_receivers
from .transfer import _line_task, _point_task

__all__ = ["SPLIT_GAP", "split_mask", "reflection_gap", "fullspace_part", "layer_bounds", "solve_split"]

SPLIT_GAP = 1.0          # split receivers whose depth gap to the circle is below SPLIT_GAP a_soil


def layer_bounds(soil, layer):
    """Top and bottom depth [m] of layer ``layer`` (bottom ``inf`` for the half-space).

    Parameters
    ----------
    soil : LayeredSoilParams
        The layered soil (thicknesses [m]).
    layer : int
        Layer index [-], 0 at the surface.
    """
    iface = soil.interfaces
    top = float(iface[layer])
    bot = float(iface[layer + 1]) if layer + 1 < iface.size else np.inf
    return top, bot


def split_mask(case, layer):
    """Receivers computed as full space + reflected: in the tunnel layer and closer than
    ``SPLIT_GAP a_soil`` in depth to the circle (negative gaps: level with the tunnel).

    Parameters
    ----------
    case : HalfspaceCase
        Receivers (depths [m]) and the system (``a_soil`` [m]).
    layer : int
        Index of the tunnel layer [-].
    """
    d, a = case.soil.axis_depth, case.system.a_soil
    gaps = np.where(case.depth < d, d - a - case.depth, case.depth - d - a)
    top, bot = layer_bounds(case.soil, layer)
    inside = (case.depth > top) & (case.depth < bot)
    return (gaps < SPLIT_GAP * a) & inside


def reflection_gap(case, layer):
    """Shortest depth path [m] from the circle to a receiver via the top or bottom of the tunnel
    layer (the decay length of the reflected kernels); at least ``1e-3 a_soil``.

    Parameters
    ----------
    case : HalfspaceCase
        The receivers to split (depths [m]).
    layer : int
        Index of the tunnel layer [-].
    """
    d, a = case.soil.axis_depth, case.system.a_soil
    top, bot = layer_bounds(case.soil, layer)
    g = (case.depth - top) + (d - a - top)
    if np.isfinite(bot):
        g = np.minimum(g, (bot - case.depth) + (bot - d - a))
    return float(max(np.min(g), 1e-3 * a))


def fullspace_part(system, receivers, omega, tol, line):
    """PiP field of the tunnel in the full space of its layer at the receivers [m/N or m/(N/m)].

    Parameters
    ----------
    system : System
        The full-space PiP system of the tunnel layer.
    receivers : ndarray, shape (R, 3)
        (x, y, z) [m], z up from the axis.
    omega : float
        Angular frequency [rad/s].
    tol : float
        Relative tolerance of the full-space solver [-].
    line : bool
        Line load (xi = 0 term, x ignored) instead of the point load at x = 0.

    Returns
    -------
    u : ndarray of complex, shape (R,)
        Vertical displacement, positive downward.
    info : dict
        ``n_modes``, ``n_xi``, ``xi_max``, ``converged`` of the full-space solver.
    """
    groups = group_receivers(receivers, system.a_soil, allow_surface=system.model == "pip_thin")
    task = _line_task if line else _point_task
    return task((system, omega, groups, tol, "vertical"))


def solve_split(case, omega, tol, line, near, direct):
    """One frequency with the receivers ``near`` split into full space + reflected.

    Parameters
    ----------
    case : HalfspaceCase
        All receivers.
    omega : float
        Angular frequency [rad/s].
    tol : float
        Relative tolerance [-], per receiver, of the total response.
    line : bool
        Line load instead of the point load.
    near : ndarray of bool, shape (R,)
        Receivers to split (:func:`split_mask`).
    direct : callable
        ``direct(case, omega, tol, line, base=0)`` -> (u, info): the fictitious-force solve with
        the kernels of ``case.green``, its tolerance relative to ``|u + base|``.

    Returns
    -------
    u : ndarray of complex, shape (R,)
        Vertical displacement [m/N or m/(N/m)], positive downward.
    info : dict
        Counts merged over the parts (largest), ``converged`` of all.
    """
    u = np.empty(case.depth.size, dtype=complex)
    infos = []
    if not near.all():
        u[~near], info = direct(case.subset(~near), omega, tol, line)
        infos.append(info)
    sub = case.subset(near)
    rec = np.column_stack([sub.x, sub.y, case.soil.axis_depth - sub.depth])
    u_fs, info_fs = fullspace_part(case.system, rec, omega, tol, line)
    if case.green == "full_space":            # the check without the half-space: PiP itself
        u[near] = u_fs
        infos.append({"n_modes": info_fs["n_modes"], "n_circle": 0, "n_xi": 0, "xi_max": 0.0,
                      "converged": info_fs["converged"]})
    else:
        sub = case.subset(near, "reflected", reflection_gap(sub, case.layer))
        u_r, info = direct(sub, omega, tol, line, base=u_fs)
        u[near] = u_fs + u_r
        info["converged"] = bool(info["converged"] and info_fs["converged"])
        infos.append(info)
    merged = {k: max(i[k] for i in infos) for k in ("n_modes", "n_circle", "n_xi", "xi_max")}
    merged["converged"] = all(i["converged"] for i in infos)
    return u, merged
