"""Point-force Green's functions of the layered soil by wavenumber integration.

Two routes share the stiffness kernels of :mod:`.kernels`:

* **Hankel** (axisymmetric, cylindrical harmonics n = 0 for a vertical force, n = 1 for a horizontal
  one): ``point_load_response``. With ``r``, ``theta`` the receiver's polar coordinates about the
  force (theta measured from the horizontal force direction)::

      vertical force:   u_z = 1/(2 pi) ∫ zz J0(kr) k dk,   u_r = 1/(2 pi) ∫ i xz J1(kr) k dk
      horizontal force: u_z = cos(theta)/(2 pi) ∫ i zx J1 k dk
                        u_r = cos(theta)/(2 pi) ∫ [A J0 - B J2] k dk
                        u_theta = -sin(theta)/(2 pi) ∫ [A J0 + B J2] k dk,  A, B = (L ± T) / 2

* **2.5D** (Cartesian): :func:`~metrovib.halfspace.green_2p5d.transfer_2p5d` integrates the 3x3
  transfer over xi_y at fixed xi_x (:mod:`metrovib.halfspace.green_2p5d`).

When source and receiver share a depth the kernels decay only like 1/k; their static limit
``C / k`` (:func:`.kernels.static_asymptote`) is subtracted before integration and added back in
closed form (Hankel: ``∫_0^∞ J_n(kr) dk = 1/r``; 2.5D: ``C / sqrt(k^2 + kappa^2)`` and its
rotations, whose xi_y transforms are K0, K1 and exp terms), leaving a remainder that decays like
``(k_s / k)^2 / k``.

Wavenumber range: initial panels up to ``1.5 k_top + (ln(1/tol) + 3) / dz`` (``k_top`` the
wavenumber of the slowest Rayleigh wave, dz the source-receiver depth difference), no wider than
``pi / r_max`` nor ``k_top / 16``, with break points at every layer's k_p, k_s and k_R; adaptive
Gauss–Kronrod bisection (it refines around the Rayleigh poles, which damping moves off the real
axis by about ``eta k_R / 2``); then doubling tail chunks until they are negligible.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import j0, j1, jv

from ..errors import CaseError
from .dispersion import rayleigh_speed
from .adaptive_quadrature import integrate_to_infinity
from .kernels import kernels, static_asymptote
from .layered_params import LayeredSoilParams
from .stiffness import Profile, discretise

__all__ = ["PointLoadResult", "point_load_response", "hankel_components"]


@dataclass(frozen=True)
class PointLoadResult:
    """Frequency-domain displacement per unit point force.

    Attributes
    ----------
    freqs : ndarray, shape (n_f,)
        Frequencies [Hz].
    receivers : ndarray, shape (n_rec, 3)
        Receiver (x, y, depth) [m]; the force acts at (0, 0, source_depth).
    displacement : ndarray of complex, shape (n_f, n_rec, 3)
        ``(u_x, u_y, u_z)`` [m/N], u_z positive **down**; time factor exp(+i omega t).
    direction : str
        Force direction: "x", "y" (horizontal) or "z" (vertical, positive **down**).
    info : list of list of QuadInfo
        ``info[i_f][g]``: integration counters of receiver-depth group g at frequency i_f.
    """

    freqs: np.ndarray
    receivers: np.ndarray
    displacement: np.ndarray
    direction: str
    info: list

    @property
    def converged(self) -> bool:
        """True if every wavenumber integral met its tolerance."""
        return all(q.converged for row in self.info for q in row)

    def to_xarray(self):
        """The displacement as an ``xarray.DataArray`` (freq, receiver, component) with coordinates
        (x, y, depth of each receiver) and units in the attributes."""
        import xarray as xr

        return xr.DataArray(
            self.displacement, dims=("freq", "receiver", "component"),
            coords={"freq": self.freqs, "component": ["x", "y", "z_down"],
                    "x": ("receiver", self.receivers[:, 0]), "y": ("receiver", self.receivers[:, 1]),
                    "depth": ("receiver", self.receivers[:, 2])},
            name="displacement_per_force",
            attrs={"units": "m/N", "force_direction": self.direction,
                   "convention": "exp(+i omega t); z positive down"})


def _check_damping(soil: LayeredSoilParams):
    for i, layer in enumerate(soil.layers):
        if layer.loss_factor <= 0.0:
            raise CaseError(f"soil.layers[{i}].loss_factor: must be > 0 for the wavenumber "
                            "integrals (undamped Rayleigh poles lie on the real axis)",
                            key=f"soil.layers[{i}].loss_factor")


def _characteristic_k(soil: LayeredSoilParams, omega: float) -> np.ndarray:
    """Wavenumbers omega/c_p, omega/c_s, omega/c_R of every layer [1/m] (break points)."""
    ks = []
    for layer in soil.layers:
        ks += [omega / layer.cp, omega / layer.cs, omega / rayleigh_speed(layer.nu, layer.cs)]
    return np.unique(ks)


def _edges(kc, k_top, dz, r_max, tol):
    """Initial panel edges [1/m] and the tail-chunk panel width.

    Up to ``1.5 k_top`` (where the poles and branch points lie) panels are at most ``k_top / 16``
    wide, with break points at ``kc``; beyond, up to ``1.5 k_top + (ln(1/tol) + 3) / dz`` (or
    ``3 k_top`` when dz = 0), at most ``pi / r_max`` (oscillation) and ``2 / dz`` (decay) wide.
    """
    osc = np.pi / r_max if r_max > 0 else np.inf
    decay = 2.0 / dz if dz > 0 else np.inf
    k_mid = 1.5 * k_top
    upper = k_mid + (np.log(1.0 / tol) + 3.0) / dz if dz > 0 else 3.0 * k_top
    w_near = min(k_top / 16.0, osc, decay)
    w_far = min(osc, decay, upper - k_mid)
    pts = np.unique(np.concatenate([[0.0, k_mid], kc[(kc > 0) & (kc < k_mid)]]))
    out = [pts[:1]]
    for lo, hi in zip(pts[:-1], pts[1:]):
        out.append(np.linspace(lo, hi, max(1, int(np.ceil((hi - lo) / w_near))) + 1)[1:])
    out.append(np.linspace(k_mid, upper, max(1, int(np.ceil((upper - k_mid) / w_far))) + 1)[1:])
    tail = osc if np.isfinite(osc) else upper / 4.0
    return np.concatenate(out), tail


def _distance_to_nearest_change(profile: Profile, node: int) -> float:
    """Distance [m] from node to the nearest free surface, bedrock or change of material other
    than at the node itself (0 if there is none: the surface of a homogeneous half-space)."""
    z = profile.depths[node]
    mats = profile.material
    changes = [profile.depths[j] for j in range(1, len(profile.depths))
               if mats[j] != mats[j - 1]]
    changes = [0.0] + changes
    d = [abs(c - z) for c in changes if abs(c - z) > 1e-9 * max(1.0, z)]
    return min(d) if d else 0.0


def _same_depth_cap(profile: Profile, node: int, k_top: float, tol: float) -> float:
    """Upper wavenumber [1/m] beyond which the same-depth remainder is negligible.

    The remainder is the dynamic correction, below ~1e-6 of the static part beyond ~1e3 k_top
    (where the P-SV kernels start to lose ~eps (k / k_s)^2 to the near-degeneracy of P and SV),
    plus reflections from the nearest material change or free surface at distance d,
    ~exp(-2 k d).
    """
    d = _distance_to_nearest_change(profile, node)
    return max(1e3 * k_top, (np.log(1.0 / tol) + 5.0) / (2.0 * d) if d > 0 else 0.0)


def _static_hankel(c, r, horizontal):
    """Closed-form Hankel transforms of the subtracted ``C / k`` terms, shape (n_rec, 2 or 3)."""
    inv_r = 1.0 / (2.0 * np.pi * r)
    if not horizontal:
        return np.stack([c["zz"] * inv_r, 1j * c["xz"] * inv_r], -1)
    a, b = 0.5 * (c["L"] + c["T"]), 0.5 * (c["L"] - c["T"])
    return np.stack([1j * c["zx"] * inv_r, (a - b) * inv_r, (a + b) * inv_r], -1)


def hankel_components(profile: Profile, omega: float, source_node: int, receiver_node: int,
                      r, horizontal: bool, kc, tol: float, max_evals: int = 400_000):
    """Cylindrical components of the point-force response at radii r, one receiver depth.

    Parameters
    ----------
    r : ndarray, shape (n_rec,)
        Horizontal distances [m] (> 0 if the receiver is at the source depth).
    horizontal : bool
        False: vertical force -> columns ``(u_z, u_r)``. True: horizontal force -> columns
        ``(u_z / cos theta, u_r / cos theta, u_theta / (-sin theta))``.
    kc : ndarray
        Characteristic wavenumbers [1/m] (break points).

    Returns
    -------
    values : ndarray of complex, shape (n_rec, 2 or 3) [m/N]
    info : QuadInfo
    """
    r = np.asarray(r, dtype=float)
    dz = abs(profile.depths[receiver_node] - profile.depths[source_node])
    same = receiver_node == source_node
    if same and np.any(r <= 0):
        raise ValueError("a receiver at the source point: the point-force response is infinite")
    c = static_asymptote(profile, source_node, omega) if same else dict.fromkeys(
        ("L", "T", "xz", "zx", "zz"), 0.0)

    def integrand(k):
        kern = kernels(profile, omega, k, source_node, [receiver_node])
        kk = k[:, None]
        kr = kk * r[None, :]
        rem = {key: kern[key] - c[key] / kk for key in kern}
        w = kk / (2.0 * np.pi)
        if not horizontal:
            return np.stack([rem["zz"] * j0(kr) * w, 1j * rem["xz"] * j1(kr) * w], -1)
        a, b = 0.5 * (rem["L"] + rem["T"]), 0.5 * (rem["L"] - rem["T"])
        jj0, jj2 = j0(kr), jv(2, kr)
        return np.stack([1j * rem["zx"] * j1(kr) * w, (a * jj0 - b * jj2) * w,
                         (a * jj0 + b * jj2) * w], -1)

    edges, tail = _edges(kc, kc.max(), dz, r.max(), tol)
    static = _static_hankel(c, r, horizontal) if same else None
    cap = _same_depth_cap(profile, source_node, kc.max(), tol) if same else np.inf
    vals, info = integrate_to_infinity(integrand, edges, tol, tail, max_evals=max_evals, cap=cap,
                                       ref=static)
    vals = vals.reshape(r.size, -1)
    if same:
        vals = vals + static
    return vals, info


def _receivers(receivers):
    rec = np.atleast_2d(np.asarray(receivers, dtype=float))
    if rec.shape[-1] != 3:
        raise ValueError("receivers must have shape (n, 3): x [m], y [m], depth [m]")
    return rec


def point_load_response(soil: LayeredSoilParams, source_depth: float, receivers, freqs,
                        direction: str = "z", tol: float = 1e-4,
                        max_evals: int = 400_000) -> PointLoadResult:
    """Displacement due to a unit harmonic point force in a layered soil (Hankel route).

    Parameters
    ----------
    soil : LayeredSoilParams
        Layered profile; every loss factor must be > 0.
    source_depth : float
        Depth of the force below the surface [m] (0: surface load).
    receivers : array_like, shape (n_rec, 3)
        Receiver positions (x, y, depth) [m]; the force acts at (0, 0, source_depth).
    freqs : array_like, shape (n_f,)
        Frequencies [Hz], > 0.
    direction : {"z", "x", "y"}
        Force direction; "z" is vertical, positive **downward**.
    tol : float
        Relative tolerance of every wavenumber integral (per output, floored at 1e-3 of the largest
        output of the same receiver depth).
    max_evals : int
        Wavenumber-point budget per integral.

    Returns
    -------
    PointLoadResult
        ``displacement[i_f, j] = (u_x, u_y, u_z)`` [m/N], u_z positive down, e^{+i omega t}.
    """
    if direction not in ("x", "y", "z"):
        raise ValueError(f"direction must be 'x', 'y' or 'z' (got {direction!r})")
    _check_damping(soil)
    rec = _receivers(receivers)
    freqs = np.atleast_1d(np.asarray(freqs, dtype=float))
    if np.any(freqs <= 0):
        raise ValueError("freqs must be > 0 [Hz] (use a static solution at 0 Hz)")
    profile = discretise(soil, [source_depth, *rec[:, 2]])
    s_node = profile.node(source_depth)
    r = np.hypot(rec[:, 0], rec[:, 1])
    theta_f = {"x": 0.0, "y": 0.5 * np.pi, "z": 0.0}[direction]
    theta = np.where(r > 0, np.arctan2(rec[:, 1], rec[:, 0]), theta_f)
    er = np.stack([np.cos(theta), np.sin(theta)], -1)
    et = np.stack([-np.sin(theta), np.cos(theta)], -1)
    depths = np.unique(rec[:, 2])
    out = np.zeros((freqs.size, rec.shape[0], 3), dtype=complex)
    infos = []
    for i_f, f in enumerate(freqs):
        omega = 2.0 * np.pi * f
        kc = _characteristic_k(soil, omega)
        row = []
        for d in depths:
            sel = np.nonzero(np.isclose(rec[:, 2], d, rtol=0, atol=1e-9 * max(1.0, d)))[0]
            vals, info = hankel_components(profile, omega, s_node, profile.node(d), r[sel],
                                           direction != "z", kc, tol, max_evals)
            row.append(info)
            if direction == "z":
                uz, ur = vals[:, 0], vals[:, 1]
                uh = ur[:, None] * er[sel]
            else:
                tp = theta[sel] - theta_f
                uz = np.cos(tp) * vals[:, 0]
                ur, ut = np.cos(tp) * vals[:, 1], -np.sin(tp) * vals[:, 2]
                uh = ur[:, None] * er[sel] + ut[:, None] * et[sel]
            out[i_f, sel, :2] = uh
            out[i_f, sel, 2] = uz
        infos.append(row)
    return PointLoadResult(freqs=freqs, receivers=rec, displacement=out, direction=direction,
                           info=infos)
