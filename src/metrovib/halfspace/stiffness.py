"""Direct stiffness method (Kausel–Roësset) for a layered soil in the (k, omega) domain.

Internal axes: x along the horizontal wavenumber, z **downward** (depth below the surface). Fields
vary as ``exp(i (omega t + k x))`` (the inverse of the forward transform ``∫ u exp(-i k x) dx``), so
``d/dx -> i k``. Vertical wavenumbers ``alpha = sqrt(k^2 - k_p^2)``, ``beta = sqrt(k^2 - k_s^2)``
take the principal branch (``Re >= 0``): with hysteretic damping (``Im k_p^2 < 0``) ``exp(-alpha z)``
decays and radiates downward.

Each layer's field is a sum of a down-going and an up-going P and SV (or SH) wave. Down-going
amplitudes are referred to the top of the layer and up-going ones to its bottom, so only
``exp(-alpha h)``, ``exp(-beta h)`` (modulus <= 1) ever appear: the matrices stay finite for any
``k h`` (no sinh/cosh overflow).

Nodal degrees of freedom: P-SV ``(u_x, u_z)`` and SH ``u_y`` at every interface, u_z positive down.
Nodal "forces" are tractions [N/m^2] applied to the layer (the external load in the wavenumber
domain). Stiffness matrices map displacement amplitudes [m] to those tractions: ``f = K u``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .layered_params import LayeredSoilParams

__all__ = [
    "Profile", "discretise", "vertical_wavenumbers", "layer_stiffness_psv", "layer_stiffness_sh",
    "halfspace_stiffness_psv", "halfspace_stiffness_sh", "global_stiffness", "solve_columns",
    "solve_columns_dense", "block_tridiagonal_solve",
]


@dataclass(frozen=True)
class Profile:
    """A soil stack cut into sub-layers at the requested depths (internal, SI units).

    Attributes
    ----------
    depths : ndarray, shape (n_nodes,)
        Node depths below the surface [m], ``depths[0] == 0``.
    thickness : ndarray, shape (n_nodes - 1,)
        Sub-layer thicknesses [m] (``depths[j+1] - depths[j]``).
    material : ndarray of int, shape (n_nodes,)
        Index into ``soil.layers`` of sub-layer j (j < n_nodes - 1); the last entry is the material
        below the last node (the half-space), or -1 on rigid bedrock.
    mu, lam, rho, eta : ndarray, shape (n_layers,)
        Undamped shear modulus [Pa], Lamé lambda [Pa], density [kg/m^3], loss factor [-] of each
        material of ``soil.layers``.
    bedrock : bool
        True if the last node is fixed (rigid bedrock).
    """

    depths: np.ndarray
    thickness: np.ndarray
    material: np.ndarray
    mu: np.ndarray
    lam: np.ndarray
    rho: np.ndarray
    eta: np.ndarray
    bedrock: bool

    def node(self, depth: float) -> int:
        """Index of the node at ``depth`` [m] (it must be one of ``depths``)."""
        j = int(np.argmin(np.abs(self.depths - depth)))
        if abs(self.depths[j] - depth) > 1e-9 * max(1.0, depth):
            raise ValueError(f"no node at depth {depth} m")
        return j

    @property
    def n_dof_psv(self) -> int:
        """Number of free P-SV degrees of freedom (2 per node, minus a fixed bedrock node)."""
        return 2 * (len(self.depths) - (1 if self.bedrock else 0))

    def moduli(self, index, omega):
        """Complex ``(mu*, lambda*, rho, k_s^2, k_p^2)`` of material ``index`` at ``omega`` [rad/s]."""
        f = 1.0 + 1j * self.eta[index]
        mu, lam, rho = self.mu[index] * f, self.lam[index] * f, self.rho[index]
        return mu, lam, rho, rho * omega ** 2 / mu, rho * omega ** 2 / (lam + 2.0 * mu)


def discretise(soil: LayeredSoilParams, extra_depths=(), damping: bool = True) -> Profile:
    """Cut the soil stack at its interfaces and at ``extra_depths`` (sources, receivers) [m].

    Parameters
    ----------
    soil : LayeredSoilParams
        The layered profile.
    extra_depths : sequence of float
        Depths [m] where a node is needed (>= 0; <= the bedrock depth when ``soil.bedrock``).
    damping : bool
        False sets every loss factor to zero (undamped dispersion analysis).
    """
    iface = soil.interfaces
    extra = np.asarray(list(extra_depths), dtype=float)
    if extra.size and extra.min() < 0:
        raise ValueError("depths must be >= 0 (below the surface)")
    if soil.bedrock and extra.size and extra.max() > iface[-1] * (1 + 1e-12):
        raise ValueError(f"depth {extra.max()} m lies below the bedrock at {iface[-1]} m")
    depths = np.unique(np.concatenate([iface, extra]))
    keep = np.concatenate([[True], np.diff(depths) > 1e-9 * np.maximum(1.0, depths[1:])])
    depths = depths[keep]
    mid = 0.5 * (depths[:-1] + depths[1:])
    n_mat = len(soil.layers)
    material = np.searchsorted(iface[1:], mid, side="right")
    below = -1 if soil.bedrock else n_mat - 1
    material = np.concatenate([np.minimum(material, n_mat - 1), [below]]).astype(int)
    layers = soil.layers
    eta = np.array([la.loss_factor for la in layers]) if damping else np.zeros(n_mat)
    return Profile(depths=depths, thickness=np.diff(depths), material=material,
                   mu=np.array([la.mu for la in layers]), lam=np.array([la.lam for la in layers]),
                   rho=np.array([la.density for la in layers]), eta=eta, bedrock=soil.bedrock)


def vertical_wavenumbers(k, kp2, ks2):
    """``alpha = sqrt(k^2 - k_p^2)``, ``beta = sqrt(k^2 - k_s^2)`` on the branch ``Re >= 0`` [1/m].

    ``k`` real [1/m], shape (n,); ``kp2``, ``ks2`` complex scalars [1/m^2].
    """
    k = np.asarray(k, dtype=complex)
    return np.sqrt(k * k - kp2), np.sqrt(k * k - ks2)


def _psv_waves(k, alpha, beta, mu, ks2):
    """Displacements ``(u_x, u_z)`` and stresses ``(s_xz, s_zz)`` of the four P-SV waves.

    Order: P down, SV down, P up, SV up, each with unit amplitude at its reference plane.
    Returns two arrays of shape (n, 2, 4).
    """
    ik = 1j * k
    gam = 2.0 * k * k - ks2
    one = np.ones_like(alpha)
    u = np.stack([np.stack([ik, beta, ik, -beta], -1),
                  np.stack([-alpha, ik, alpha, ik], -1)], -2)
    s = mu * np.stack([np.stack([-2 * ik * alpha, -gam * one, 2 * ik * alpha, -gam * one], -1),
                       np.stack([gam * one, -2 * ik * beta, gam * one, 2 * ik * beta], -1)], -2)
    return u, s


def layer_stiffness_psv(k, omega, h, mu, lam, rho):
    """Exact P-SV stiffness of a layer of thickness h, shape (n, 4, 4).

    Parameters
    ----------
    k : ndarray, shape (n,)
        Horizontal wavenumber [1/m] (real, any value but ``omega = 0`` with k = 0).
    omega : float
        Angular frequency [rad/s], > 0.
    h : float
        Thickness [m].
    mu, lam : complex
        Complex Lamé constants [Pa]; ``rho`` density [kg/m^3].

    Returns
    -------
    ndarray, shape (n, 4, 4)
        ``[f_x(top), f_z(top), f_x(bot), f_z(bot)] = K [u_x(top), u_z(top), u_x(bot), u_z(bot)]``,
        tractions applied to the layer [N/m^2] per displacement [m]; z down.
    """
    ks2 = rho * omega ** 2 / mu
    kp2 = rho * omega ** 2 / (lam + 2.0 * mu)
    k = np.asarray(k, dtype=float)
    alpha, beta = vertical_wavenumbers(k, kp2, ks2)
    u, s = _psv_waves(k, alpha, beta, mu, ks2)
    ea, eb = np.exp(-alpha * h), np.exp(-beta * h)
    e_top = np.stack([np.ones_like(ea), np.ones_like(eb), ea, eb], -1)[:, None, :]
    e_bot = np.stack([ea, eb, np.ones_like(ea), np.ones_like(eb)], -1)[:, None, :]
    disp = np.concatenate([u * e_top, u * e_bot], axis=1)
    force = np.concatenate([-s * e_top, s * e_bot], axis=1)
    return _right_divide(force, disp)


def halfspace_stiffness_psv(k, omega, mu, lam, rho):
    """P-SV stiffness of a half-space below its top face, shape (n, 2, 2) [N/m^3 per m of k]."""
    ks2 = rho * omega ** 2 / mu
    kp2 = rho * omega ** 2 / (lam + 2.0 * mu)
    k = np.asarray(k, dtype=float)
    alpha, beta = vertical_wavenumbers(k, kp2, ks2)
    u, s = _psv_waves(k, alpha, beta, mu, ks2)
    return _right_divide(-s[:, :, :2], u[:, :, :2])


def layer_stiffness_sh(k, omega, h, mu, rho):
    """Exact SH stiffness of a layer, shape (n, 2, 2): ``[f_y(top), f_y(bot)] = K [u_y(top), u_y(bot)]``.

    Equal to ``mu beta / (1 - E^2) [[1 + E^2, -2E], [-2E, 1 + E^2]]`` with ``E = exp(-beta h)``
    (Kausel's ``mu beta coth(beta h)`` and ``-mu beta csch(beta h)`` without overflow).
    """
    ks2 = rho * omega ** 2 / mu
    beta = np.sqrt(np.asarray(k, dtype=complex) ** 2 - ks2)
    e = np.exp(-beta * h)
    scale = mu * beta / (1.0 - e * e)
    diag, off = scale * (1.0 + e * e), -2.0 * scale * e
    return np.stack([np.stack([diag, off], -1), np.stack([off, diag], -1)], -2)


def halfspace_stiffness_sh(k, omega, mu, rho):
    """SH stiffness ``mu beta`` of a half-space, shape (n, 1, 1) [N/m^3]."""
    beta = np.sqrt(np.asarray(k, dtype=complex) ** 2 - rho * omega ** 2 / mu)
    return (mu * beta)[:, None, None]


def _right_divide(a, b):
    """``a @ inv(b)`` for stacks of square matrices."""
    return np.swapaxes(np.linalg.solve(np.swapaxes(b, -1, -2), np.swapaxes(a, -1, -2)), -1, -2)


def global_stiffness(profile: Profile, k, omega, wave: str = "psv"):
    """Assembled stiffness of the whole stack, shape (n, n_dof, n_dof).

    ``wave = "psv"``: DOFs ``(u_x, u_z)`` per free node; ``"sh"``: ``u_y`` per free node. A fixed
    bedrock node is removed.

    Parameters
    ----------
    profile : Profile
        Discretised layered soil.
    k : array_like, shape (n,)
        Horizontal wavenumbers [1/m].
    omega : float
        Angular frequency [rad/s].
    wave : {'psv', 'sh'}
        P-SV or SH motion.

    Returns
    -------
    ndarray of complex, shape (n, n_dof, n_dof)
        Stiffness [Pa/m] (transformed traction per transformed displacement).
    """
    k = np.atleast_1d(np.asarray(k, dtype=float))
    per = 2 if wave == "psv" else 1
    n_nodes = len(profile.depths)
    n_full = per * n_nodes
    kg = np.zeros((k.size, n_full, n_full), dtype=complex)
    for j, h in enumerate(profile.thickness):
        mu, lam, rho, _, _ = profile.moduli(profile.material[j], omega)
        ke = (layer_stiffness_psv(k, omega, h, mu, lam, rho) if per == 2
              else layer_stiffness_sh(k, omega, h, mu, rho))
        sl = slice(per * j, per * (j + 2))
        kg[:, sl, sl] += ke
    if not profile.bedrock:
        mu, lam, rho, _, _ = profile.moduli(profile.material[-1], omega)
        kh = (halfspace_stiffness_psv(k, omega, mu, lam, rho) if per == 2
              else halfspace_stiffness_sh(k, omega, mu, rho))
        kg[:, n_full - per:, n_full - per:] += kh
        return kg
    return kg[:, : n_full - per, : n_full - per]


def _blocks(profile: Profile, k, omega, wave: str):
    """Block-tridiagonal form of the global stiffness: diagonal, upper and lower blocks.

    Returns ``diag`` (n_free, n, p, p), ``upper`` and ``lower`` (n_free - 1, n, p, p) with
    p = 2 (P-SV) or 1 (SH); ``upper[j]`` couples node j to node j + 1.
    """
    per = 2 if wave == "psv" else 1
    n_nodes = len(profile.depths)
    diag = np.zeros((n_nodes, k.size, per, per), dtype=complex)
    upper = np.zeros((n_nodes - 1, k.size, per, per), dtype=complex)
    lower = np.zeros_like(upper)
    for j, h in enumerate(profile.thickness):
        mu, lam, rho, _, _ = profile.moduli(profile.material[j], omega)
        ke = (layer_stiffness_psv(k, omega, h, mu, lam, rho) if per == 2
              else layer_stiffness_sh(k, omega, h, mu, rho))
        diag[j] += ke[:, :per, :per]
        diag[j + 1] += ke[:, per:, per:]
        upper[j], lower[j] = ke[:, :per, per:], ke[:, per:, :per]
    if profile.bedrock:
        return diag[:-1], upper[:-1], lower[:-1]
    mu, lam, rho, _, _ = profile.moduli(profile.material[-1], omega)
    diag[-1] += (halfspace_stiffness_psv(k, omega, mu, lam, rho) if per == 2
                 else halfspace_stiffness_sh(k, omega, mu, rho))
    return diag, upper, lower


def _inv_small(a):
    """Inverse of a stack of 1x1 or 2x2 matrices in closed form, shape (..., p, p)."""
    if a.shape[-1] == 1:
        return 1.0 / a
    det = a[..., 0, 0] * a[..., 1, 1] - a[..., 0, 1] * a[..., 1, 0]
    inv = np.empty_like(a)
    inv[..., 0, 0], inv[..., 1, 1] = a[..., 1, 1] / det, a[..., 0, 0] / det
    inv[..., 0, 1], inv[..., 1, 0] = -a[..., 0, 1] / det, -a[..., 1, 0] / det
    return inv


def block_tridiagonal_solve(diag, upper, lower, rhs):
    """Solve the block-tridiagonal system by block elimination (recursive condensation).

    ``diag`` (m, n, p, p), ``upper``/``lower`` (m - 1, n, p, p), ``rhs`` (m, n, p, q), p <= 2;
    returns the solution, shape (m, n, p, q). The eliminated diagonal blocks are the dynamic
    stiffnesses of the stack above each node (free top); they are singular only at resonances of
    those sub-stacks with a fixed base, which damping moves off the real frequency axis. Cost is
    linear in the number of nodes.
    """
    m = diag.shape[0]
    inv, bp = [_inv_small(diag[0])], [rhs[0]]
    for j in range(1, m):
        w = lower[j - 1] @ inv[-1]
        inv.append(_inv_small(diag[j] - w @ upper[j - 1]))
        bp.append(rhs[j] - w @ bp[-1])
    x = [None] * m
    x[-1] = inv[-1] @ bp[-1]
    for j in range(m - 2, -1, -1):
        x[j] = inv[j] @ (bp[j] - upper[j] @ x[j + 1])
    return np.stack(x)


def solve_columns(profile: Profile, k, omega, source_node):
    """Displacements at every node due to unit tractions at the source node(s).

    Uses :func:`block_tridiagonal_solve` (linear in the number of nodes).

    Parameters
    ----------
    source_node : int or sequence of int
        One source node, or several (several right-hand sides).

    Returns
    -------
    psv : ndarray, shape (n, n_nodes, 2, 2) or (n, n_nodes, 2, 2, n_src)
        ``psv[:, j, a, b]``: displacement a (0: u_x along k, 1: u_z down) at node j per unit
        traction b (0: along k, 1: down) at the source [m per N/m^2]; fixed bedrock node is 0.
    sh : ndarray, shape (n, n_nodes) or (n, n_nodes, n_src)
        ``u_y`` at node j per unit transverse traction at the source.
    """
    single = np.ndim(source_node) == 0
    src = np.atleast_1d(np.asarray(source_node, dtype=int))
    k = np.atleast_1d(np.asarray(k, dtype=float))
    n_nodes, n_src = len(profile.depths), src.size
    cols = np.arange(n_src)
    diag, upper, lower = _blocks(profile, k, omega, "psv")
    rhs = np.zeros((diag.shape[0], k.size, 2, 2 * n_src), dtype=complex)
    rhs[src, :, 0, 2 * cols] = rhs[src, :, 1, 2 * cols + 1] = 1.0
    x = block_tridiagonal_solve(diag, upper, lower, rhs)            # (m, n, 2, 2 n_src)
    psv = np.zeros((k.size, n_nodes, 2, 2, n_src), dtype=complex)
    psv[:, :diag.shape[0]] = x.reshape(x.shape[:3] + (n_src, 2)).transpose(1, 0, 2, 4, 3)
    diag, upper, lower = _blocks(profile, k, omega, "sh")
    rhs = np.zeros((diag.shape[0], k.size, 1, n_src), dtype=complex)
    rhs[src, :, 0, cols] = 1.0
    x = block_tridiagonal_solve(diag, upper, lower, rhs)[:, :, 0, :]
    sh = np.zeros((k.size, n_nodes, n_src), dtype=complex)
    sh[:, :diag.shape[0]] = np.swapaxes(x, 0, 1)
    if single:
        return psv[..., 0], sh[..., 0]
    return psv, sh


def solve_columns_dense(profile: Profile, k, omega, source_node: int):
    """Reference for :func:`solve_columns`: one dense solve of the assembled global stiffness."""
    k = np.atleast_1d(np.asarray(k, dtype=float))
    n_nodes = len(profile.depths)
    kp = global_stiffness(profile, k, omega, "psv")
    n_free = kp.shape[1] // 2
    rhs = np.zeros((kp.shape[1], 2))
    rhs[2 * source_node, 0] = rhs[2 * source_node + 1, 1] = 1.0
    psv = np.zeros((k.size, n_nodes, 2, 2), dtype=complex)
    psv[:, :n_free] = np.linalg.solve(kp, np.broadcast_to(rhs, (k.size,) + rhs.shape)).reshape(
        k.size, n_free, 2, 2)
    ks = global_stiffness(profile, k, omega, "sh")
    rhs = np.zeros((ks.shape[1], 1))
    rhs[source_node, 0] = 1.0
    sh = np.zeros((k.size, n_nodes), dtype=complex)
    sh[:, :n_free] = np.linalg.solve(ks, np.broadcast_to(rhs, (k.size,) + rhs.shape))[..., 0]
    return psv, sh
