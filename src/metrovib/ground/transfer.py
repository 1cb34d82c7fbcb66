"""Frequency-domain transfer functions of the tunnel in a full space: point and line receptances.

Conventions (all of metrovib): SI units, vertical displacement positive **downward**, time factor
``exp(+i omega t)``, forward transform ``u~(xi) = int u exp(-i xi x) dx``. The unit force acts
downward on the tunnel invert at x = 0; receivers are (x, y, z) with y the horizontal offset from
the tunnel axis and z vertical **up** from the axis.
"""

from __future__ import annotations

import logging
import os
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from ..errors import CaseError
from . import cache
from .coupled import System
from .ground_params import soil_params, tunnel_params
from .receiver_groups import group_receivers
from .synthesis import MAX_MODES, modal_integrand, mode_remainder, synthesize

__all__ = ["fullspace_point_receptance", "fullspace_line_receptance", "resolve", "map_frequencies", "synthesize_groups",
           "clusters"]

log = logging.getLogger(__name__)


def resolve(tunnel, soil):
    """Validated schemas and the :class:`~metrovib.ground.coupled.System` the solvers see.

    ``tunnel`` may also be a ready :class:`~metrovib.ground.coupled.System` (for instance
    ``System.free_field(soil, a)``: no tunnel, the force acting at (y, z) = (0, -a)); it is then
    used as is and stands for itself in cache keys.
    """
    soil = soil_params(soil)
    if isinstance(tunnel, System):
        return tunnel, soil, tunnel
    tunnel = tunnel_params(tunnel)
    return tunnel, soil, System.from_params(tunnel, soil)


def _freqs(freqs):
    f = np.atleast_1d(np.asarray(freqs, dtype=float))
    if f.ndim != 1 or f.size == 0 or not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise CaseError("freqs: frequencies must be a non-empty 1-D array of finite values > 0 Hz "
                        "(omega = 0 is the static problem: use metrovib.ground.kelvin)", key="freqs")
    return f


def _check_tol(tol):
    if not (isinstance(tol, (float, int)) and 1e-8 <= tol < 0.5):
        raise CaseError(f"tol: relative tolerance must be in [1e-8, 0.5) (got {tol!r})", key="tol")


def map_frequencies(func, tasks, workers=1):
    """``[func(t) for t in tasks]``, in a process pool when ``workers > 1`` (same order, same numbers).

    ``workers`` may also be a :class:`distributed.Client`: the tasks then run on its Dask workers.
    Each task is independent and computed by the same code, so the result does not depend on
    ``workers``.
    """
    if hasattr(workers, "gather") and hasattr(workers, "map"):          # a dask.distributed Client
        return workers.gather(workers.map(func, tasks, pure=False)) if tasks else []
    workers = int(workers or 1)
    if workers <= 1 or len(tasks) <= 1:
        return [func(t) for t in tasks]
    with ProcessPoolExecutor(max_workers=min(workers, len(tasks), os.cpu_count() or 1)) as pool:
        return list(pool.map(func, tasks, chunksize=1))


def clusters(r, a):
    """Cross-section groups whose distance to the interface r - a is within a factor 2.

    Receivers at similar distance need similar wavenumber ranges and ring modes, so they share
    one synthesis (and its wall solves); a driving point (r = a) is never mixed with far
    receivers, which would otherwise inherit its 40+ modes and long wavenumber range.
    """
    d = np.asarray(r) - a
    code = np.where(d > 0.05 * a, np.floor(np.log2(np.maximum(d, 1e-30) / a)), -99)
    return [np.flatnonzero(code == c) for c in np.unique(code)]


def synthesize_groups(system, omega, groups, tol, component="vertical", scale="each", x=None,
                      gidx=None, control=None):
    """:func:`synthesize` per cluster of cross-section groups; u at (x, gidx) and merged info."""
    x = groups.x if x is None else x
    gidx = groups.gidx if gidx is None else gidx
    u = np.empty(len(x), dtype=complex)
    infos = []
    for members in clusters(groups.r, system.a_soil):
        local = np.full(len(groups.r), -1)
        local[members] = np.arange(members.size)
        sel = np.flatnonzero(np.isin(gidx, members))
        ctrl = None
        if control is not None:
            cx, cg = control
            csel = np.isin(cg, members)
            ctrl = (cx[csel], local[cg[csel]])
        u[sel], info = synthesize(system, omega, groups.r[members], groups.theta[members], x[sel],
                                  local[gidx[sel]], tol=tol, scale=scale, component=component,
                                  control=ctrl)
        infos.append(info)
    return u, {"n_modes": max(i["n_modes"] for i in infos), "n_xi": sum(i["n_xi"] for i in infos),
               "xi_max": max(i["xi_max"] for i in infos), "converged": all(i["converged"] for i in infos)}


def table_task(args):
    """One frequency of a separation table: (system, omega, groups, tol, x, gidx, control)."""
    system, omega, groups, tol, x_all, g_all, ctrl = args
    return synthesize_groups(system, omega, groups, tol, scale="peak", x=x_all, gidx=g_all, control=ctrl)


def _point_task(args):
    system, omega, groups, tol, component = args
    return synthesize_groups(system, omega, groups, tol, component)


def _info(infos, tol, freqs, extra=None):
    out = {"freqs": freqs, "tol": tol}
    for k in ("n_modes", "n_xi", "xi_max", "converged"):
        out[k] = np.array([i[k] for i in infos])
    if extra:
        out.update(extra)
    return out


def fullspace_point_receptance(tunnel, soil, receivers, freqs, *, tol=1e-3, return_info=False, workers=1,
                               cache_dir=None, component="vertical"):
    """Receiver displacement per unit downward point force on the invert at x = 0, tunnel in a full space.

    Parameters
    ----------
    tunnel : TunnelParams or dict
        Lining (validated; a bad dict raises :class:`~metrovib.errors.CaseError` naming the key).
    soil : SoilParams or dict
        Full-space soil.
    receivers : array_like, shape (R, 3)
        (x, y, z) [m]: x along the tunnel from the load, y horizontal offset, z up from the axis.
        Receivers must lie in the soil (r >= soil interface radius; on it for the thin shell, e.g.
        the invert driving point (0, 0, -a)).
    freqs : array_like, shape (F,)
        Frequencies [Hz], > 0.
    tol : float
        Relative tolerance of the ring-mode and wavenumber convergence control, per receiver.
    return_info : bool
        Also return the counts used per frequency.
    workers : int
        Processes for the frequency loop (results identical to ``workers=1``).
    cache_dir : str or Path, optional
        Directory of the transfer-function cache (see :mod:`metrovib.ground.cache`).
    component : {'vertical', 'horizontal'}
        'vertical' (+ downward) or 'horizontal' (+y).

    Returns
    -------
    H : ndarray of complex, shape (F, R)
        Receptance [m/N].
    info : dict, only if ``return_info``
        ``freqs`` [Hz], ``tol``, per frequency ``n_modes`` (largest of the receiver clusters),
        ``n_xi`` (wavenumber samples, summed over clusters), ``xi_max`` [1/m], ``converged``.
    """
    tunnel, soil, system = resolve(tunnel, soil)
    f = _freqs(freqs)
    _check_tol(tol)
    groups = group_receivers(receivers, system.a_soil, allow_surface=system.model == "pip_thin")
    key = cache.cache_key("point", tunnel=tunnel, soil=soil, receivers=np.asarray(receivers, float),
                          freqs=f, tol=float(tol), component=component)
    hit = cache.load(cache_dir, "point", key)
    if hit is None:
        tasks = [(system, 2 * np.pi * fk, groups, float(tol), component) for fk in f]
        results = map_frequencies(_point_task, tasks, workers)
        H = np.array([u for u, _ in results])
        info = _info([i for _, i in results], tol, f)
        cache.save(cache_dir, "point", key, H=H, **{k: v for k, v in info.items() if k != "tol"})
    else:
        H = hit.pop("H")
        info = dict(hit, tol=tol, cached=True)
    if not np.all(info["converged"]):
        log.warning("point_receptance (full space): not converged to tol=%g at %s Hz", tol, f[~info["converged"]])
    return (H, info) if return_info else H


def _line_task(args):
    system, omega, groups, tol, component = args
    n_max = int(np.ceil(abs(np.sqrt(system.soil.ks2(omega) + 0j).real) * system.a_soil)) + 4
    while True:
        n_max = min(n_max, MAX_MODES - 1)
        f = modal_integrand(system, n_max, np.zeros(1), omega, groups.r, groups.theta, component)[:, 0]
        total = f.sum(0)
        ok = bool(np.all(mode_remainder(f) <= tol * np.abs(total)))
        if ok or n_max >= MAX_MODES - 1:
            return total[groups.gidx], {"n_modes": n_max + 1, "n_xi": 1, "xi_max": 0.0, "converged": ok}
        n_max += max(3, n_max // 2)


def fullspace_line_receptance(tunnel, soil, receivers, freqs, *, tol=1e-3, return_info=False, workers=1,
                              cache_dir=None, component="vertical"):
    """Receiver displacement per unit downward force per metre along the whole (infinite) tunnel, full space.

    The load ``f(x) = 1 N/m`` has ``F~(xi) = 2 pi delta(xi)``, so the response is the xi = 0
    (plane-strain) term ``u = sum_n u_n(0; r) [cos | sin](n theta)``, independent of x.

    Parameters
    ----------
    tunnel, soil, freqs, tol, return_info, workers, cache_dir, component
        As in :func:`fullspace_point_receptance`.
    receivers : array_like, shape (R, 3) or (R, 2)
        (x, y, z) [m] (x ignored) or (y, z).

    Returns
    -------
    H : ndarray of complex, shape (F, R)
        [m per N/m] = [m^2/N].
    info : dict, only if ``return_info``
    """
    tunnel, soil, system = resolve(tunnel, soil)
    f = _freqs(freqs)
    _check_tol(tol)
    rec = np.asarray(receivers, dtype=float)
    if rec.ndim == 2 and rec.shape[1] == 2:
        rec = np.column_stack([np.zeros(len(rec)), rec])
    groups = group_receivers(rec, system.a_soil, allow_surface=system.model == "pip_thin")
    key = cache.cache_key("line", tunnel=tunnel, soil=soil, receivers=rec[:, 1:], freqs=f,
                          tol=float(tol), component=component)
    hit = cache.load(cache_dir, "line", key)
    if hit is None:
        tasks = [(system, 2 * np.pi * fk, groups, float(tol), component) for fk in f]
        results = map_frequencies(_line_task, tasks, workers)
        H = np.array([u for u, _ in results])
        info = _info([i for _, i in results], tol, f)
        cache.save(cache_dir, "line", key, H=H, **{k: v for k, v in info.items() if k != "tol"})
    else:
        H = hit.pop("H")
        info = dict(hit, tol=tol, cached=True)
    return (H, info) if return_info else H
