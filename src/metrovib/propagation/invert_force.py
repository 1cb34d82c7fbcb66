"""The force into the tunnel: the run's blocked invert force corrected for the tunnel's compliance.

The run records ``blocked_invert_force_per_metre`` (time, x_node), the force per metre through the
ground layer(s) of the modelled track into a *rigid* invert at every node
(:mod:`metrovib.model.observers`). :func:`coupled_invert_force` turns it into the force entering the
compliant tunnel, ``invert_force_per_metre``, by a frequency-wavenumber substructure correction
(ground notes §1.7)::

    F(xi, w) = F_b(xi, w) / (1 + s K_s(xi, w) H_r(xi, w))  =  H_s (H_s + H_r / s)^-1 F_b

with ``K_s = 1 / H_s = k* - k*^2 G_bb(xi, w)`` the dynamic stiffness of the track seen from the
foot of its ground layer (``k* = k + i w c`` per metre, ``G_bb`` the receptance of the layer the
ground springs hang from, from :func:`metrovib.assess.receptance.receptances` on the assembled
model, transformed over x), ``H_r`` the invert receptance of the tunnel in the soil (the ring-mode
sum at the load line, :func:`metrovib.ground.synthesis.modal_integrand`) and ``s`` the
``track_factor`` (2: metrovib's tracks are half tracks, both rails load the tunnel in phase);
``coupling = "rigid"`` keeps ``F = F_b``.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from ..errors import CaseError
from ..ground import cache as gcache
from .ground_keys import GroundSpec

__all__ = ["CoupledForce", "coupled_invert_force", "track_foot_stiffness"]

log = logging.getLogger(__name__)


# ---------------------------------------------------------------- the source: substructure correction
@dataclass(frozen=True)
class CoupledForce:
    """Invert force of the whole track and what the correction did.

    Attributes
    ----------
    force : ndarray, shape (n_time, n_node)
        ``invert_force_per_metre`` [N/m]: track_factor x (corrected or blocked) force.
    freqs : ndarray, shape (n_f,)
        Frequencies [Hz] of the correction (empty for 'rigid').
    xi : ndarray, shape (n_xi,)
        Wavenumbers [1/m] (FFT order).
    correction : ndarray, shape (n_f, n_xi)
        ``F / F_b`` per (f, xi).
    coupling : str
    """

    force: np.ndarray
    freqs: np.ndarray
    xi: np.ndarray
    correction: np.ndarray
    coupling: str


def _ground_springs(track, omega):
    """Layer the ground springs hang from and their complex stiffness per metre k* [N/m^2]."""
    parts = [p for p in track.parts.values() if p.bottom is None]
    if not parts:
        raise CaseError("track: has no layer on the ground, nothing enters the tunnel", key="track")
    tops = {p.top for p in parts}
    if len(tops) > 1:
        raise CaseError(f"track: ground springs under several layers {sorted(tops)}; the substructure "
                        f"correction needs one (use [propagation] coupling = 'rigid')", key="propagation.coupling")
    l = track.element_length
    k = sum((p.stiffness + 1j * omega * p.damping) / (1.0 if p.continuous else l) for p in parts)
    return tops.pop(), k


def track_foot_stiffness(track, freqs, xi):
    """``K_s(xi, w) = k* - k*^2 G_bb(xi, w)`` [N/m^2]: the track seen from the foot of its ground layer.

    ``G_bb`` is the point-to-line receptance of the layer above the ground springs, from the
    mid-track node to every node (:func:`metrovib.assess.receptance.receptances`), transformed over x on
    the node grid (``sum_m G(m dx) exp(-i xi m dx) dx``); the track ends are ignored (the response
    of the mid node has decayed there). Shape (n_f, n_xi).

    Parameters
    ----------
    track : TrackSystem
        The assembled track (its lowest springs stand on the ground).
    freqs : array_like, shape (n_f,)
        Frequencies [Hz].
    xi : array_like, shape (n_xi,)
        Wavenumbers along the track [rad/m].
    """
    from ..assess.receptance import receptances

    x = track.x_nodes
    mid = len(x) // 2
    layer, _ = _ground_springs(track, 0.0)
    G = receptances(track, layer, float(x[mid]), freqs, [(layer, float(xr)) for xr in x])   # (n_f, n_x)
    dx = track.element_length
    m = np.arange(len(x)) - mid
    phase = np.exp(-1j * np.outer(m * dx, xi))                                              # (n_x, n_xi)
    Gt = (G @ phase) * dx
    out = np.empty_like(Gt)
    for i, f in enumerate(np.atleast_1d(freqs)):
        _, k = _ground_springs(track, 2 * np.pi * f)
        out[i] = k - k * k * Gt[i]
    return out


def coupled_invert_force(blocked, dt, track, ground: GroundSpec, *, fmax=None, cache_dir=None) -> CoupledForce:
    """The force entering the tunnel from the run's rigid-invert force (module docstring).

    Parameters
    ----------
    blocked : array_like, shape (n_time, n_node)
        ``blocked_invert_force_per_metre`` [N/m] of the modelled track on the track's node grid.
    dt : float
        Time step of the record [s].
    track : TrackSystem
        The assembled track of the run (its node grid and matrices).
    ground : GroundSpec
    fmax : float, optional
        Highest frequency corrected [Hz] (default ``propagation.fmax``, or the Nyquist frequency when
        that is left to its default: :func:`metrovib.propagation.receiver_metrics.resolved_fmax`).
    cache_dir : path, optional
        Cache of the correction table (keyed by track matrices, tunnel, soil, grids).

    Returns
    -------
    CoupledForce
        With the correction applied on the lines up to ``fmax`` (above: the blocked
        force); the 0 Hz line takes the real part of the correction at the first frequency. The
        correction acts on the change from the static state at t = 0, ``f(t) - f(0)``: the record
        starts from equilibrium, and transforming the static load itself would switch it on
        abruptly at t = 0 (a transient that is an artifact of the finite record).
    """
    from scipy.fft import fft, ifft, irfft, next_fast_len, rfft, rfftfreq

    p = ground.propagation
    fb = np.asarray(blocked, dtype=float)
    s = p.track_factor
    if p.coupling == "rigid":
        return CoupledForce(s * fb, np.zeros(0), np.zeros(0), np.zeros((0, 0)), "rigid")
    n_t, n_x = fb.shape
    n_ft = next_fast_len(2 * n_t, real=True)
    n_fx = next_fast_len(2 * n_x)
    lines = rfftfreq(n_ft, dt)
    dx = track.element_length
    xi = 2 * np.pi * np.fft.fftfreq(n_fx, dx)
    fmax = min(fmax or p.fmax or lines[-1], lines[-1])
    step = p.coupling_freq_step
    freqs = np.arange(step, fmax + step, step)
    freqs = freqs[freqs <= fmax + 1e-9]
    C = _correction_table(track, ground, freqs, xi, cache_dir)
    f0 = fb[0].copy()                      # the static state at t = 0: kept as it is (see the docstring)
    F = rfft(fb - f0, n=n_ft, axis=0)
    sel = np.flatnonzero(lines <= fmax)
    Fx = fft(F[sel], n=n_fx, axis=1)
    from ..ground.timedomain import _interp_complex

    Cl = _interp_complex(lines[sel], freqs, C)
    Cl[lines[sel] < freqs[0]] = C[0].real        # quasi-static lines (incl. 0 Hz)
    F[sel] = ifft(Fx * Cl, axis=1)[:, :n_x]
    force = f0 + irfft(F, n=n_ft, axis=0)[:n_t]
    return CoupledForce(s * force, freqs, xi, C, "substructure")


def _correction_table(track, ground, freqs, xi, cache_dir):
    p = ground.propagation
    key = gcache.cache_key("coupling", tunnel=ground.tunnel, soil=ground.soil, freqs=freqs, xi=xi,
                           factor=p.track_factor, K=track.K.data, C=track.C.data, M=track.M.data,
                           n=track.n_dof, l=track.element_length, tol=p.tol)
    hit = gcache.load(cache_dir, "coupling", key)
    if hit is not None:
        return hit["C"]
    Ks = track_foot_stiffness(track, freqs, xi)
    model = ground.model
    axi = np.abs(xi)
    u, inv = np.unique(axi, return_inverse=True)
    Hr = np.array([model.invert_receptance(u, 2 * np.pi * f, tol=max(p.tol, 1e-3))[inv] for f in freqs])
    C = 1.0 / (1.0 + p.track_factor * Ks * Hr)
    gcache.save(cache_dir, "coupling", key, C=C)
    return C
