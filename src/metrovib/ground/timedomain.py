"""Receiver histories from the ground-force history of a time-domain track run (notes §1.6 (a)).

``U(x_r, omega) = sum_j H(x_r - x_j, omega) F_j(omega) w_j`` with ``F_j = rfft(f_j) dt`` the
spectrum of the force per metre at node j, w_j the trapezoidal length of node j and H the point
receptance at the separation (one wavenumber synthesis per frequency serves all separations:
Filon weights, :mod:`.quadrature`). Back to time with irfft, which builds the real signal from
the positive frequencies, i.e. hysteretic damping as ``eta sgn(omega)``. Constant hysteretic
damping is not strictly causal: a small precursor precedes the arrivals (about eta / 5 of the peak
for a short pulse: 2 % at eta = 0.1, 0.2 % at 0.01, measured in the tests).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.fft import irfft, next_fast_len, rfft, rfftfreq

from ..errors import CaseError
from . import cache
from .receiver_groups import group_receivers
from .transfer import map_frequencies, resolve
from .transfer import table_task as _table_task

__all__ = ["ReceiverResponse", "receiver_response", "node_weights"]


@dataclass(frozen=True)
class ReceiverResponse:
    """Receiver histories, shape (n_time, n_receiver), and what was computed.

    Attributes
    ----------
    time : ndarray, shape (n_time,)
        [s], from 0 with the input step.
    displacement, velocity, acceleration : ndarray, shape (n_time, n_receiver)
        Vertical (+ downward) [m], [m/s], [m/s^2].
    freqs : ndarray, shape (n_line,)
        Frequencies [Hz] of the spectral lines kept (all others are zero).
    attrs : dict
        ``n_fft``, ``fmin``, ``fmax`` [Hz], ``tol``, ``transfer_freqs`` [Hz] and per transfer
        frequency ``n_modes``, ``n_xi``, ``converged``.
    """

    time: np.ndarray
    displacement: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    freqs: np.ndarray
    attrs: dict = field(default_factory=dict)


def node_weights(x_nodes):
    """Trapezoidal integration lengths of the nodes [m], shape (n_node,)."""
    x = np.asarray(x_nodes, dtype=float)
    if x.size == 1:
        return np.ones(1)
    w = np.zeros_like(x)
    d = np.diff(x)
    w[:-1] += 0.5 * d
    w[1:] += 0.5 * d
    return w


def _validate(force, x_nodes, dt):
    f = np.asarray(force, dtype=float)
    x = np.asarray(x_nodes, dtype=float).ravel()
    if f.ndim != 2 or f.shape[1] != x.size or f.shape[0] < 2:
        raise CaseError(f"force_per_metre: expected shape (n_time >= 2, n_node = {x.size}), got "
                        f"{f.shape}", key="force_per_metre")
    if x.size > 1 and np.any(np.diff(x) <= 0):
        raise CaseError("x_nodes: node positions must be strictly increasing", key="x_nodes")
    if not (np.isfinite(dt) and dt > 0):
        raise CaseError(f"dt: time step must be > 0 s (got {dt!r})", key="dt")
    return f, x


def _separations(groups, x_nodes):
    """Unique |x_r - x_j| per cross-section group and the index of each (receiver, node) pair.

    Returns
    -------
    x_all, g_all : ndarray, shape (X,)
        Separation [m] and cross-section group of each table column.
    idx : ndarray of int, shape (R, J)
        Table column of receiver r and node j.
    control : (ndarray, ndarray)
        The shortest separation of every group (its largest response) and the group: they steer
        the convergence control (its error bound does not depend on x).
    """
    sep = np.abs(groups.x[:, None] - x_nodes[None, :])                   # (R, J)
    pairs = np.column_stack([np.repeat(groups.gidx, x_nodes.size), np.round(sep, 9).ravel()])
    uniq, inv = np.unique(pairs, axis=0, return_inverse=True)
    g_all, x_all = uniq[:, 0].astype(int), uniq[:, 1]
    ctrl_g = np.unique(g_all)
    ctrl_x = np.array([x_all[g_all == g].min() for g in ctrl_g])
    return x_all, g_all, inv.reshape(sep.shape), (ctrl_x, ctrl_g)


def _lines(n_time, pad, dt, fmin, fmax, freq_step):
    """FFT length, line frequencies, kept lines, transfer-function frequencies, DC flag."""
    pad = n_time if pad is None else max(int(pad), 0)
    n_fft = next_fast_len(n_time + pad, real=True)
    lines = rfftfreq(n_fft, dt)
    fmax = lines[-1] if fmax is None else float(fmax)
    keep = (lines <= fmax) & (lines >= fmin) & (lines > 0)
    eval_freqs = lines[keep]
    if freq_step is not None and eval_freqs.size > 1:
        lo, hi = eval_freqs[0], eval_freqs[-1]
        eval_freqs = np.linspace(lo, hi, max(2, int(np.ceil((hi - lo) / freq_step)) + 1))
    dc = fmin <= 0
    tf_freqs = np.concatenate([[lines[1] / 10.0] if dc else [], eval_freqs])
    return n_fft, lines, keep, eval_freqs, tf_freqs, dc, fmax


def _transfer_table(system, tunnel, soil, groups, x_nodes, tf_freqs, tol, workers, cache_dir):
    """Receptance table over (transfer frequency, separation column), from cache or computed."""
    x_all, g_all, idx, ctrl = _separations(groups, x_nodes)
    key = cache.cache_key("table", tunnel=tunnel, soil=soil, r=groups.r, theta=groups.theta, x=x_all,
                          g=g_all, freqs=tf_freqs, tol=float(tol))
    hit = cache.load(cache_dir, "table", key)
    if hit is None:
        tasks = [(system, 2 * np.pi * fk, groups, float(tol), x_all, g_all, ctrl) for fk in tf_freqs]
        res = map_frequencies(_table_task, tasks, workers)
        hit = {"table": np.array([u for u, _ in res]),
               **{k: np.array([i[k] for _, i in res]) for k in ("n_modes", "n_xi", "converged")}}
        cache.save(cache_dir, "table", key, **hit)
    table = hit.pop("table")
    return table, idx, hit


def _is_layered(soil) -> bool:
    from ..halfspace.layered_params import LayeredSoilParams

    return isinstance(soil, LayeredSoilParams) or (isinstance(soil, dict) and soil.get("model") == "half_space")


def _halfspace_table(tunnel, soil, receivers, x_nodes, tf_freqs, tol, workers, cache_dir):
    """Receptance table of a tunnel in a layered half-space over (transfer frequency, separation):
    one column per distinct (|x_r - x_j|, y, z) of every receiver and node (H is even in x)."""
    from .halfspace_tunnel import halfspace_point_receptance

    pts = np.asarray(receivers, dtype=float).reshape(-1, 3)
    sep = np.round(np.abs(pts[:, 0][:, None] - x_nodes[None, :]), 9)           # (R, J)
    keys = np.column_stack([sep.ravel(), np.repeat(pts[:, 1], x_nodes.size), np.repeat(pts[:, 2], x_nodes.size)])
    cols, inverse = np.unique(keys, axis=0, return_inverse=True)
    idx = inverse.reshape(pts.shape[0], x_nodes.size)
    table, info = halfspace_point_receptance(tunnel, soil, cols, tf_freqs, tol=tol, return_info=True,
                                             workers=workers, cache_dir=cache_dir)
    infos = {k: np.asarray(info[k]) for k in ("n_modes", "n_xi", "converged") if k in info}
    return np.asarray(table), idx, infos


def _interp_complex(x, xp, fp):
    """Linear interpolation of complex columns fp (len(xp), K) at x, shape (len(x), K)."""
    w = np.interp(x, xp, np.arange(xp.size))
    i0 = np.clip(np.floor(w).astype(int), 0, xp.size - 2)
    t = (w - i0)[:, None]
    return (1 - t) * fp[i0] + t * fp[i0 + 1]


def receiver_response(force_per_metre, x_nodes, dt, tunnel, soil, receivers, *, fmax=None, fmin=0.0,
                      pad=None, tol=1e-3, freq_step=None, workers=1, cache_dir=None):
    """Displacement, velocity and acceleration histories at receivers from a ground-force history.

    Parameters
    ----------
    force_per_metre : array_like, shape (n_time, n_node)
        Force per metre on the invert f(t, x_j) [N/m], + downward, sampled every ``dt`` from t = 0
        at the nodes ``x_nodes`` (what a metrovib track run records for the ground).
    x_nodes : array_like, shape (n_node,)
        Node positions along the tunnel [m], increasing (spacing <= lambda_s / 6 at ``fmax``).
    dt : float
        Time step [s].
    tunnel, soil : TunnelParams / SoilParams or dicts
        A ``soil`` with ``model = "half_space"`` (:class:`metrovib.halfspace.LayeredSoilParams`)
        takes the tunnel in the layered half-space
        (:func:`metrovib.ground.halfspace_tunnel.halfspace_point_receptance`).
    receivers : array_like, shape (R, 3)
        (x, y, z) [m], x in the coordinate of ``x_nodes``; z up from the tunnel axis.
    fmax : float, optional
        Cut-off [Hz]; spectral lines above it are **set to zero** (default: Nyquist). Choose it
        above the content of the force (zeroing a line that carries force truncates, and the
        history rings).
    fmin : float
        Lines below it are **set to zero** [Hz]. With ``fmin <= 0`` (default) the mean (0 Hz line)
        is kept, from the real part of the receptance at a tenth of the line spacing (the
        quasi-static limit; hysteretic damping is undefined at 0 Hz).
    pad : int, optional
        Zeros appended before the FFT (default ``n_time``) so that the response to the end of the
        record does not wrap onto its start; histories are returned for the input's n_time.
    tol : float
        Tolerance of the transfer functions, relative to the largest response of each receiver
        cross-section over the separations.
    freq_step : float, optional
        Evaluate the transfer functions every ``freq_step`` [Hz] and interpolate them linearly
        (complex) onto the FFT lines; default: exactly at every line. The phase of H turns by
        ``phi = 2 pi freq_step R / c_s`` per step for a receiver at distance R, and the linear
        interpolation errs by about ``phi^2 / 8``: ``freq_step <= c_s / (20 R)`` keeps it near 1 %.
    workers : int
        Processes for the frequency loop (identical results).
    cache_dir : str or Path, optional
        Cache of the transfer-function tables.

    Returns
    -------
    ReceiverResponse
    """
    f, x_nodes = _validate(force_per_metre, x_nodes, dt)
    n_time = f.shape[0]
    n_fft, lines, keep, eval_freqs, tf_freqs, dc, fmax = _lines(n_time, pad, dt, fmin, fmax, freq_step)
    if _is_layered(soil):
        table, idx, infos = _halfspace_table(tunnel, soil, receivers, x_nodes, tf_freqs, tol, workers, cache_dir)
        n_rec = len(idx)
    else:
        tunnel, soil, system = resolve(tunnel, soil)
        groups = group_receivers(receivers, system.a_soil, allow_surface=system.model == "pip_thin")
        table, idx, infos = _transfer_table(system, tunnel, soil, groups, x_nodes, tf_freqs, tol, workers,
                                            cache_dir)
        n_rec = groups.x.size
    H_dc, H_tab = (table[0].real, table[1:]) if dc else (None, table)
    interpolate = freq_step is not None and eval_freqs.size > 1
    H_lines = _interp_complex(lines[keep], eval_freqs, H_tab) if interpolate else H_tab
    F = rfft(f, n=n_fft, axis=0) * dt * node_weights(x_nodes)               # (n_line, J) [N s]
    spec = np.zeros((lines.size, n_rec), dtype=complex)
    line_idx = np.flatnonzero(keep)
    for i in range(n_rec):
        spec[line_idx, i] = np.einsum("lj,lj->l", H_lines[:, idx[i]], F[line_idx])
        if dc:
            spec[0, i] = H_dc[idx[i]] @ F[0].real
    omega = 2 * np.pi * lines[:, None]
    out = [irfft(s, n=n_fft, axis=0)[:n_time] / dt for s in (spec, 1j * omega * spec, -omega ** 2 * spec)]
    attrs = {"n_fft": n_fft, "fmin": float(fmin), "fmax": fmax, "tol": tol, "transfer_freqs": tf_freqs,
             "dc_included": dc, **infos}
    return ReceiverResponse(np.arange(n_time) * dt, *out, lines[keep | (dc & (lines == 0))], attrs)
