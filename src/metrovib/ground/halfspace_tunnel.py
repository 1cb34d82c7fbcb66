"""A tunnel in a layered half-space by the fictitious-force method (Hussein et al., JSV 2014).

1. PiP in a full space of the soil around the tunnel (the layer containing the axis).
2. The PiP exterior field as forces on the circle r = a_soil in a cavity-free space
   (:mod:`.fictitious`), sampled at N angles as point-line forces ``F_j(xi)``.
3. Those forces applied to the layered half-space through its (xi_x, xi_y) Green's functions
   (:func:`metrovib.halfspace.kernels`, the direct stiffness method): for receivers at depth z_r
   ``u_z(xi, eta) = sum_j [zz F_z,j + zx (c F_x,j + s F_y,j)] exp(-i eta y_j)`` with
   ``k = |(xi, eta)|``, ``c = xi / k``, ``s = eta / k``, then
   ``u(x, y) = (1 / pi^2) int_0^inf int_0^inf u_z cos(xi x) cos(eta y) dxi deta`` (u_z is even in
   xi and eta for the symmetric invert load), by Filon weights (:mod:`.quadrature`) on one
   product grid shared by the PiP step (xi) and the soil (xi, eta).

**Limit.** The half-space's reflected waves are not scattered again by the tunnel: the tunnel
radiates as it would in a full space (Hussein et al.; the back-scattering is what the iterative
method of Edirisinghe, Talbot & Hussein adds for shallow tunnels). The neglected term is the
tunnel's scattering of the wave reflected back onto it from the surface (and interfaces); a
concrete lining in soil is a strong scatterer, so its size is about that of the reflected field
at the tunnel relative to the PiP field there. Measured with this module (classic tunnel,
a = 3 m, homogeneous classic soil, eta 0.1; reflected / PiP field 1 m above the crown):

=============  ==========  ==========
axis depth     10 Hz       40 Hz
=============  ==========  ==========
7.5 m (2.5 a)  99 %        43 %
12 m (4 a)     57 %        3 %
20 m (6.7 a)   18 %        3 %
40 m (13 a)    3.5 %       0.6 %
=============  ==========  ==========

(below the invert: 5 %, 2.4 %, 0.7 %, 0.1 % at 10 Hz). Read as an error bound of the order of
20 log10(1 + eps): at ``axis_depth ~ 6.7 a`` about 0.3 dB at 40 Hz and 1.5 dB at 10 Hz; from
``axis_depth ~ 13 a`` below 0.3 dB at all frequencies; for ``axis_depth <= 4 a`` the reflected
wave at the crown is as strong as the direct one at low frequency and the result is an estimate
(several dB). Use it for ``axis_depth >= 6 a`` (twice a diameter of cover and more), the range
of deep bored metro tunnels (around the whole tunnel: ``docs/ground.md``). It is exact without
a scatterer (a soil "tunnel": tested against the layered point-force solution). The statics check (0.5 Hz, surface above the axis,
half-space / full space -> Mindlin / Kelvin = 3 - 2 nu) holds to 0.7 % at ``axis_depth = 6.7 a``.

Why not :func:`metrovib.halfspace.transfer_2p5d` per xi: its adaptive xi_y integral per source
depth and offset costs ~30 s for 20 xi at one frequency for this geometry; the same stiffness
kernels on one (xi, eta) grid, eta-integrated once per receiver, cost ~1 s per frequency. The two
routes agree to 5e-5 at a test wavenumber (``tests/ground/test_ground_halfspace.py``).

Also required here: the circle r = a_soil lies inside one layer (interfaces may touch it but not
cut it), and receivers lie in the soil outside it (distance from the axis > a_soil). Receivers
in the tunnel layer within a_soil in depth of the circle -- level with the tunnel included, where
the source and receiver depths coincide and the layered integrand does not decay -- are computed
as the full-space PiP field plus the reflected part (layered minus full-space kernels, which
decay exponentially): :mod:`.hs_split`. Every other receiver goes through the layered kernels
directly, whose integrand decays like ``exp(-k |z_r - z_s|)``.

Convergence control per frequency (counts returned): ring modes by the remainder estimate of
:func:`~metrovib.ground.synthesis.mode_remainder` (on the first grid); circle points N by an
a-priori rule from ``tol`` (:func:`_circle_for`; doubling N changes results by < 1e-4 in the
tests); the wavenumber grid (spacing from the damping length of the slowest
decaying wave and the receivers' span, range from the smallest source-receiver depth difference)
by Richardson extrapolation: the Filon rule on the piecewise-linear interpolant has an error
expansion in h^2 (measured ratio 3.9-4.0 per halving), so ``(4 u_h - u_2h) / 3`` is returned and
its error is estimated from the same extrapolation on (2h, 4h) (every other / every fourth node):
``|R(h) - R(2h)| / 8`` (the asymptotic ratio 16, with a safety factor 2); the spacing is halved
until every receiver is within ``tol``.
"""

from __future__ import annotations

import logging
import math

import numpy as np

from ..errors import CaseError
from ..halfspace import LayeredSoilParams
from ..halfspace.layered_params import soil_from_dict
from . import cache
from .coupled import System
from .fictitious import circle_forces, fictitious_tractions
from .ground_params import SoilParams, tunnel_params
from .hs_split import solve_split, split_mask
from .hs_wavenumber import KernelTable, depth_gap, grid, projections, synthesize_receivers
from .synthesis import MAX_MODES, mode_remainder
from .transfer import _check_tol, _freqs, map_frequencies

__all__ = ["halfspace_point_receptance", "halfspace_line_receptance", "tunnel_layer",
           "resolve_halfspace", "HalfspaceCase", "MAX_GRID", "MAX_CIRCLE"]

log = logging.getLogger(__name__)

MAX_GRID = 1601          # wavenumber nodes per axis at most
MAX_CIRCLE = 256         # circle points at most


def tunnel_layer(soil, tunnel):
    """Index of the layer around the tunnel and its full-space :class:`SoilParams`.

    The layer containing the tunnel axis is the PiP soil. An interface strictly inside the
    soil circle (depth within ``axis_depth +- a_soil``) is refused: the fictitious forces assume
    a homogeneous medium around the tunnel.
    """
    i = _check_geometry(soil, tunnel.soil_radius)
    lay = soil.layers[i]
    if not 0 < lay.loss_factor < 1:
        raise CaseError(f"soil.layers[{i}].loss_factor: must be in (0, 1) around the tunnel",
                        key=f"soil.layers[{i}].loss_factor")
    full = SoilParams(shear_wave_speed=lay.cs, compression_wave_speed=lay.cp, density=lay.density,
                      loss_factor=lay.loss_factor)
    return i, full


def _check_geometry(soil, a):
    """Index of the layer holding the circle r = a around the axis; CaseError if none does."""
    d = soil.axis_depth
    if d - a <= 0:
        raise CaseError(f"soil.axis_depth: the tunnel (outer radius {a} m) must lie below the surface "
                        f"(axis_depth = {d} m)", key="soil.axis_depth")
    iface = soil.interfaces
    if soil.bedrock and d + a >= iface[-1]:
        raise CaseError(f"soil.axis_depth: the tunnel reaches the bedrock at {iface[-1]} m",
                        key="soil.axis_depth")
    cut = [z for z in iface[1:] if d - a * (1 - 1e-9) < z < d + a * (1 - 1e-9)]
    if cut:
        raise CaseError(f"soil.layers: the interface at {cut[0]} m depth cuts the tunnel "
                        f"(axis {d} m, outer radius {a} m); the fictitious-force method needs one layer "
                        "around the tunnel: move the interface above or below it", key="soil.layers")
    i = int(np.searchsorted(iface[1:], d, side="right"))
    return min(i, len(soil.layers) - 1)


class HalfspaceCase:
    """Resolved inputs of one computation (what the per-frequency solver sees).

    Attributes
    ----------
    system : System
        PiP system in the full space of the tunnel layer.
    soil : LayeredSoilParams
    green : str
        'layered' (the half-space) or 'full_space' (closed-form Stokes kernels of the tunnel layer:
        the check of step 1 and 2 without the half-space); 'reflected' (layered minus full space,
        :mod:`.hs_split`) on sub-cases.
    x, y, depth : ndarray, shape (R,)
        Receiver coordinates: along the tunnel, offset [m], depth below the surface [m].
    layer : int
        Index of the tunnel layer.
    gap : float or None
        Decay length of the kernels [m] if set (reflected sub-cases), else the depth gap.
    """

    def __init__(self, system, soil, green, x, y, depth, layer=0, gap=None):
        self.system, self.soil, self.green = system, soil, green
        self.x, self.y, self.depth = x, y, depth
        self.layer, self.gap = layer, gap

    def subset(self, mask, green=None, gap=None):
        """The case restricted to receivers ``mask``."""
        return HalfspaceCase(self.system, self.soil, green or self.green, self.x[mask], self.y[mask],
                             self.depth[mask], self.layer, gap)


def resolve_halfspace(tunnel, soil, receivers, green="layered"):
    """Validate the inputs; returns (tunnel params, soil params, HalfspaceCase)."""
    if isinstance(soil, dict):
        soil = soil_from_dict(soil)
    if not isinstance(soil, LayeredSoilParams):
        raise CaseError("soil: expected a LayeredSoilParams or a [soil] table with model = "
                        "'half_space'", key="soil")
    if green not in ("layered", "full_space"):
        raise ValueError(f"green must be 'layered' or 'full_space' (got {green!r})")
    if isinstance(tunnel, System):
        # a ready system, e.g. System.free_field(layer_soil, a): no tunnel, the force acts on the
        # imaginary cylinder r = a (a point force at the invert); its soil must be the tunnel layer
        system = tunnel
        layer = _check_geometry(soil, system.a_soil)
    else:
        tunnel = tunnel_params(tunnel)
        layer, fs = tunnel_layer(soil, tunnel)
        system = System.from_params(tunnel, fs)
    for j, lay in enumerate(soil.layers):
        if lay.loss_factor <= 0:
            raise CaseError(f"soil.layers[{j}].loss_factor: must be > 0", key=f"soil.layers[{j}].loss_factor")
    rec = np.asarray(receivers, dtype=float)
    if rec.ndim == 1:
        rec = rec[None, :]
    if rec.ndim != 2 or rec.shape[1] != 3 or rec.shape[0] == 0 or not np.all(np.isfinite(rec)):
        raise CaseError(f"receivers: expected a list of finite (x, y, z) [m], got shape {rec.shape}",
                        key="receivers")
    a, d = system.a_soil, soil.axis_depth
    depth = d - rec[:, 2]
    for i, (y, z, dep) in enumerate(zip(rec[:, 1], rec[:, 2], depth)):
        if dep < -1e-9 * d:
            raise CaseError(f"receivers.{i}: z = {z} m is above the surface (z <= axis_depth = {d} m)",
                            key=f"receivers.{i}")
        if math.hypot(y, z) <= a * (1 + 1e-9):
            raise CaseError(f"receivers.{i}: (y, z) = ({y}, {z}) m is at {math.hypot(y, z):.4g} m from "
                            f"the tunnel axis, inside the tunnel or its lining; allowed: distance > "
                            f"{a} m (the soil outside the lining)", key=f"receivers.{i}")
    depth = np.maximum(depth, 0.0)
    return tunnel, soil, HalfspaceCase(system, soil, green, rec[:, 0].copy(), rec[:, 1].copy(), depth,
                                       layer)


# ------------------------------------------------------------------------------ one frequency

def _circle_for(n_max, case, omega, tol):
    """Circle points N for ring modes 0..n_max (a priori, from ``tol``; a multiple of 8).

    The trapezoidal rule on N points is exact for angular harmonics below N. The forces carry
    harmonics up to n_max; the Green's function seen from the receivers adds harmonics m whose
    weight falls like ``rho^m`` with ``rho = a / (a + gap)`` (gap: smallest distance from the
    circle to a receiver depth; the static multipole decay) once m exceeds the dynamic content
    ``~ k_s a``. N is the smallest multiple of 8 with ``N - n_max >= max(n_max + 6, m_tol,
    1.5 k_s a + 6)``, ``rho^m_tol = tol / 10``: the aliased remainder is below tol / 10.
    """
    a = case.system.a_soil
    rho = a / (a + depth_gap(case))
    m_tol = math.ceil(math.log(0.1 * tol) / math.log(rho))
    ks_a = abs(np.sqrt(case.system.soil.ks2(omega) + 0j).real) * a
    need = n_max + max(n_max + 6, m_tol, math.ceil(1.5 * ks_a) + 6)
    return 8 * math.ceil(need / 8)


def _initial_modes(system, omega):
    ks_a = abs(np.sqrt(system.soil.ks2(omega) + 0j).real) * system.a_soil
    return min(math.ceil(ks_a) + 4, MAX_MODES - 1)


def _solve_frequency(task):
    """Receptance at all receivers for one frequency: directly, or full space + reflected for
    receivers near the tunnel (:mod:`.hs_split`)."""
    case, omega, tol, line = task
    near = split_mask(case, case.layer)
    if not near.any():
        return _solve_direct(case, omega, tol, line)
    return solve_split(case, omega, tol, line, near, _solve_direct)


def _solve_direct(case, omega, tol, line, base=0.0):
    """Receptance through the kernels of ``case.green``, with the convergence loops; the
    tolerance is relative to ``|u + base|``."""
    system = case.system
    rec_depths, rd_index = np.unique(np.round(case.depth, 9), return_inverse=True)
    x = np.zeros_like(case.x) if line else case.x

    def synth(Q, forces, nodes):
        """Richardson-extrapolated integrals (h, 2h) and their error estimate (2h, 4h)."""
        u = synthesize_receivers(Q, forces, nodes, x, line)
        r1, r2 = (4 * u[1] - u[2]) / 3, (4 * u[2] - u[4]) / 3
        return r1, np.abs(r1[0] - r2[0]) / 8.0

    refine = 1
    n_max = _initial_modes(system, omega)
    n_pts = _circle_for(n_max, case, omega, tol)
    ok_grid = ok_modes = ok_circle = False
    u = None
    while True:
        nodes = grid(case, omega, tol, refine, line)
        if nodes.size > MAX_GRID and u is not None:
            break
        xi = np.zeros(1) if line else nodes
        while True:                                             # circle points and ring modes
            n_pts = max(n_pts, _circle_for(n_max, case, omega, tol))
            theta = 2 * np.pi * np.arange(n_pts // 2 + 1) / n_pts
            depth = case.soil.axis_depth + system.a_soil * np.cos(theta)
            table = KernelTable(case, omega, nodes, depth, rec_depths, line)
            paired = (theta > 0) & (theta < np.pi * (1 - 1e-12))
            Q = projections(table, system.a_soil * np.sin(theta), paired, nodes, xi, case.y,
                             rd_index)
            while True:
                q, _ = fictitious_tractions(system, n_max, xi, omega)
                # ring modes are a property of the forces, not of the grid: their remainder is
                # estimated on the first grid only (single-mode versions cost a contraction each)
                extra = range(n_max - 3, n_max + 1) if refine == 1 else ()
                circle = circle_forces(q, system.a_soil, n_pts, modes=extra)
                u, err = synth(Q, circle.force, nodes)
                level = np.abs(u[0] + base)
                if refine > 1:
                    break
                ok_modes = bool(np.all(mode_remainder(u[1:]) <= tol * level))
                if ok_modes or n_max >= MAX_MODES - 1:
                    break
                n_max = min(n_max + max(3, n_max // 2), MAX_MODES - 1)
                if _circle_for(n_max, case, omega, tol) > n_pts:       # more modes need more points
                    break
            if not ok_modes and n_max < MAX_MODES - 1 and n_pts <= MAX_CIRCLE:
                continue
            ok_circle = n_pts <= MAX_CIRCLE
            break
        ok_grid = bool(np.all(err <= tol * level))
        log.debug("f = %.4g Hz: grid %d, circle %d, modes %d; worst grid error %.3g",
                  omega / (2 * np.pi), nodes.size, n_pts, n_max + 1, np.max(err / level))
        if ok_grid or nodes.size > MAX_GRID // 2:
            break
        refine *= 2
    info = {"n_modes": n_max + 1, "n_circle": n_pts, "n_xi": int(nodes.size),
            "xi_max": float(nodes[-1]), "converged": bool(ok_grid and ok_modes and ok_circle)}
    return u[0], info


# ---------------------------------------------------------------------------------- public API

def _run(kind, tunnel, soil, receivers, freqs, tol, return_info, workers, cache_dir, green):
    tunnel, soil, case = resolve_halfspace(tunnel, soil, receivers, green)
    f = _freqs(freqs)
    _check_tol(tol)
    extra = {"near": "split"} if split_mask(case, case.layer).any() else {}
    key = cache.cache_key(kind, tunnel=case.system if isinstance(tunnel, System) else tunnel, soil=soil, receivers=np.asarray(receivers, float),
                          freqs=f, tol=float(tol), green=green, **extra)
    hit = cache.load(cache_dir, kind, key)
    if hit is None:
        tasks = [(case, 2 * np.pi * fk, float(tol), kind == "hs_line") for fk in f]
        results = map_frequencies(_solve_frequency, tasks, workers)
        H = np.array([u for u, _ in results])
        info = {"freqs": f, "tol": tol}
        for k in ("n_modes", "n_circle", "n_xi", "xi_max", "converged"):
            info[k] = np.array([i[k] for _, i in results])
        cache.save(cache_dir, kind, key, H=H, **{k: v for k, v in info.items() if k != "tol"})
    else:
        H = hit.pop("H")
        info = dict(hit, tol=tol, cached=True)
    if not np.all(info["converged"]):
        log.warning("%s: not converged to tol=%g at %s Hz", kind, tol, f[~info["converged"]])
    return (H, info) if return_info else H


def halfspace_point_receptance(tunnel, soil, receivers, freqs, *, tol=3e-3, return_info=False,
                               workers=1, cache_dir=None, green="layered"):
    """Vertical receiver displacement per unit downward point force on the invert at x = 0,
    tunnel in a layered half-space (fictitious-force method; see the module docstring for the
    method's limit: surface-tunnel back-scattering neglected, ``axis_depth >= 2.5 a``).

    Parameters
    ----------
    tunnel : TunnelParams or dict
        Lining (ground package schema).
    soil : LayeredSoilParams or dict
        Layered soil with ``axis_depth`` [m]. The layer containing the axis is the PiP soil; an
        interface cutting the tunnel raises :class:`~metrovib.errors.CaseError`. Every loss factor
        must be > 0.
    receivers : array_like, shape (R, 3)
        (x, y, z) [m]: x along the tunnel from the load, y horizontal offset, z **up** from the
        tunnel axis; ``z = axis_depth`` is the surface. Anywhere in the soil outside the lining
        (distance from the axis > a_soil), level with the tunnel included; inside it is refused.
    freqs : array_like, shape (F,)
        Frequencies [Hz], > 0.
    tol : float
        Relative tolerance of the convergence control (ring modes, circle points, wavenumber
        grid), per receiver.
    return_info : bool
        Also return the counts per frequency.
    workers : int
        Processes for the frequency loop (same numbers as ``workers=1``).
    cache_dir : str or Path, optional
        Transfer-function cache directory (:mod:`metrovib.ground.cache`).
    green : {'layered', 'full_space'}
        'full_space' replaces the half-space by the full space of the tunnel layer (closed-form
        kernels): it must reproduce :func:`~metrovib.ground.point_receptance` (a check).

    Returns
    -------
    H : ndarray of complex, shape (F, R)
        Displacement [m/N], positive **downward**, time factor exp(+i omega t).
    info : dict, only if ``return_info``
        ``freqs``, ``tol``; per frequency ``n_modes``, ``n_circle`` (circle points), ``n_xi``
        (wavenumber nodes per axis), ``xi_max`` [1/m], ``converged``.
    """
    return _run("hs_point", tunnel, soil, receivers, freqs, tol, return_info, workers, cache_dir, green)


def halfspace_line_receptance(tunnel, soil, receivers, freqs, *, tol=3e-3, return_info=False,
                              workers=1, cache_dir=None, green="layered"):
    """Vertical receiver displacement per unit downward force per metre along the whole tunnel
    (the xi = 0 term), tunnel in a layered half-space.

    Parameters
    ----------
    tunnel : TunnelParams or dict
        Lining (ground package schema).
    soil : LayeredSoilParams or dict
        Layered soil with ``axis_depth`` [m]; as in :func:`halfspace_point_receptance`.
    receivers : array_like, shape (R, 3)
        (x, y, z) [m], z **up** from the tunnel axis; x is ignored (line source).
    freqs : array_like, shape (F,)
        Frequencies [Hz], > 0.
    tol : float
        Relative tolerance of the convergence control [-], per receiver.
    return_info : bool
        Also return the counts per frequency.
    workers : int
        Processes for the frequency loop.
    cache_dir : str or Path, optional
        Transfer-function cache directory (:mod:`metrovib.ground.cache`).
    green : {'layered', 'full_space'}
        Half-space kernels, or the full space of the tunnel layer (a check).

    Returns
    -------
    As :func:`halfspace_point_receptance`, with H in [m per N/m] (positive downward,
    exp(+i omega t)); info ``n_xi`` counts the eta nodes.
    """
    return _run("hs_line", tunnel, soil, receivers, freqs, tol, return_info, workers, cache_dir, green)
