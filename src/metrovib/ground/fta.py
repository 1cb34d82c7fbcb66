"""FTA Detailed Vibration Assessment quantities from the model: line transfer mobility, force density,
building adjustments and velocity levels.

Source: U.S. Federal Transit Administration, *Transit Noise and Vibration Impact Assessment Manual*,
FTA Report No. 0123, September 2018, §6.5 (Detailed Vibration Analysis; first in the May 2006
edition, FTA-VA-90-1003-06, Chapter 11). The FTA method works in one-third-octave bands:
``L_v = L_F + TM_line + C_build``, with L_F the force density level of the train, TM_line the line
transfer mobility of the ground path and C_build the building adjustment (:mod:`.buildings`:
the general method's flat values or the detailed method's per-band curves).

Here every level is in SI: L_F in dB re 1 N/m^0.5, TM_line in dB re 1 (m/s)/(N/m^0.5), so that
L_F + TM_line is a velocity level in dB re 1 m/s; :func:`velocity_levels` converts to
VdB re 1 micro-inch/s (FTA) and dB re 1e-8 m/s. (The manual states L_F and TM_line in US units;
the SI form is the same equation with consistent references.)

The General Vibration Assessment's empirical base curves and speed term (§6.4) live in
:mod:`.fta_general`; :func:`base_curve` and :func:`speed_adjustment` are re-exported here.
"""

from __future__ import annotations

import numpy as np
from scipy.fft import rfft, rfftfreq

from ..errors import CaseError
from . import cache
from .buildings import (  # noqa: F401
    BUILDING_METHODS,
    BUILDINGS,
    FLOOR_RESONANCE,
    V_REF_SI,
    V_REF_VDB,
    BuildingAdjustment,
    building_adjustment,
    velocity_levels,
)
from .fta_general import base_curve, speed_adjustment
from .receiver_groups import group_receivers
from .transfer import _check_tol, map_frequencies, resolve, table_task

__all__ = ["third_octave_bands", "band_lines", "line_transfer_mobility", "force_density",
           "velocity_levels", "BUILDINGS", "BUILDING_METHODS", "BuildingAdjustment", "building_adjustment",
           "V_REF_VDB", "V_REF_SI", "base_curve", "speed_adjustment"]

def third_octave_bands(fmin=4.0, fmax=250.0):
    """Exact base-10 one-third-octave centres 10^(k/10) Hz (IEC 61260-1), nominal fmin to fmax.

    Parameters
    ----------
    fmin : float
        Nominal centre of the lowest band [Hz].
    fmax : float
        Nominal centre of the highest band [Hz].

    Returns
    -------
    ndarray, shape (n_bands,)
        Centre frequencies [Hz] (exact; nominal 4, 5, 6.3, ... are their rounded values).
    """
    k = np.arange(round(10 * np.log10(fmin)), round(10 * np.log10(fmax)) + 1)
    return 10.0 ** (k / 10.0)


def band_lines(bands, lines_per_band=5):
    """Frequencies evenly spaced in log inside each band (edges f_c 10^(+-1/20)).

    Parameters
    ----------
    bands : array_like, shape (n_bands,)
        One-third-octave centre frequencies f_c [Hz].
    lines_per_band : int
        Number of frequencies per band [-], at the centres of equal log sub-intervals.

    Returns
    -------
    ndarray, shape (n_bands, lines_per_band)
        [Hz]; the mean over a row approximates the band average of a smooth ``|H|^2``.
    """
    bands = np.asarray(bands, dtype=float)
    m = int(lines_per_band)
    frac = (np.arange(m) + 0.5) / m
    return bands[:, None] * 10.0 ** ((frac[None, :] - 0.5) / 10.0)


def line_transfer_mobility(tunnel, soil, receiver, length, bands, *, spacing=None, lines_per_band=5,
                           tol=1e-3, workers=1, cache_dir=None, return_info=False):
    """Line-source transfer mobility TM_line per one-third-octave band [dB re 1 (m/s)/(N/m^0.5)].

    Definition (FTA 2018 §6.5; the manual's numerical integration of point transfer mobilities
    along the line): incoherent point forces at spacing h along the invert, from x = -L/2 to L/2,
    ``TM_line = 10 log10( sum_k <|M(x_k)|^2>_band h )`` with ``M = i omega H`` the vertical point
    transfer mobility [(m/s)/N] to the receiver, averaged in energy over the band's lines.

    Parameters
    ----------
    tunnel, soil : schemas or dicts
    receiver : (x, y, z)
        Receiver [m] (x along the tunnel; the line is centred on x = 0).
    length : float
        Length L of the line source [m] (e.g. the train length).
    bands : array_like, shape (n_bands,)
        One-third-octave centre frequencies [Hz].
    spacing : float, optional
        Source spacing h [m]; default min(1 m, L / 10).
    lines_per_band : int
        Frequencies per band.
    tol, workers, cache_dir : as in :func:`~metrovib.ground.point_receptance` (the cache holds
        the table of receptances over the source separations).
    return_info : bool
        Also return ``info`` (spacing [m], number of sources, frequencies [Hz], counts).

    Returns
    -------
    TM : ndarray, shape (n_bands,)
    info : dict, if ``return_info``
    """
    _check_tol(tol)
    if not length > 0:
        raise CaseError(f"length: line source length must be > 0 m (got {length!r})", key="length")
    tunnel, soil, system = resolve(tunnel, soil)
    h = min(1.0, length / 10) if spacing is None else float(spacing)
    n = max(1, int(round(length / h)) + 1)
    xs = np.linspace(-length / 2, length / 2, n) if n > 1 else np.zeros(1)
    rec = np.atleast_2d(np.asarray(receiver, dtype=float))
    groups = group_receivers(rec, system.a_soil, allow_surface=system.model == "pip_thin")
    sep = np.abs(rec[0, 0] - xs)
    g = np.zeros(sep.size, dtype=int)
    ctrl = (np.array([sep.min()]), np.zeros(1, dtype=int))
    freqs = band_lines(bands, lines_per_band)
    key = cache.cache_key("ltm", tunnel=tunnel, soil=soil, r=groups.r, theta=groups.theta, x=sep,
                          freqs=freqs, tol=float(tol))
    hit = cache.load(cache_dir, "ltm", key)
    if hit is None:
        tasks = [(system, 2 * np.pi * f, groups, float(tol), sep, g, ctrl) for f in freqs.ravel()]
        res = map_frequencies(table_task, tasks, workers)
        hit = {"H": np.array([u for u, _ in res]),
               "n_modes": np.array([i["n_modes"] for _, i in res]),
               "converged": np.array([i["converged"] for _, i in res])}
        cache.save(cache_dir, "ltm", key, **hit)
    H = hit["H"].reshape(freqs.shape + (sep.size,))
    M2 = (2 * np.pi * freqs[..., None]) ** 2 * np.abs(H) ** 2
    TM = 10 * np.log10(np.mean(np.sum(M2, axis=-1) * h, axis=-1))
    info = {"spacing": h, "n_sources": n, "freqs": freqs,
            "n_modes": hit["n_modes"].reshape(freqs.shape),
            "converged": hit["converged"].reshape(freqs.shape)}
    return (TM, info) if return_info else TM


def force_density(force, dt, length, bands):
    """Force density level L_F per one-third-octave band [dB re 1 N/m^0.5].

    Definition (FTA 2018 §6.5): the force per square root of length of an equivalent line of
    incoherent point forces, ``FD_b^2 = sum_j F_j,b^2 / L`` with F_j,b the band rms of source j
    over the record and L the **train length** (the line the sources occupy). For a metrovib run
    use the wheel-rail (or ground) forces of the axles, or for a force-per-metre field on nodes
    ``F_j = f_j dx``, and L the train's length (:func:`metrovib.vehicle.train_length`); ``L_F +
    TM_line`` is then the velocity level (see :func:`velocity_levels`).

    The band rms is the periodogram of each record continued evenly (the record and its time
    reverse, :func:`metrovib.assess.even_extension`; Parseval over the FFT lines within the band
    edges f_c 10^(+-1/20)). A force record of a passage starts with the train standing on the
    track and ends without it (or elsewhere): a plain periodogram would leak the jump between its
    ends, a 1/f floor, into every band; the even extension is continuous at its joins and keeps
    the record's mean square and uniform time weighting.

    Parameters
    ----------
    force : array_like, shape (n_time, n_source)
        Point-force histories [N].
    dt : float
        Time step [s].
    length : float
        Length L occupied by the sources: the train length [m].
    bands : array_like, shape (n_bands,)
        Centre frequencies [Hz].

    Returns
    -------
    ndarray, shape (n_bands,)
    """
    from ..assess.bands import even_extension

    f = np.asarray(force, dtype=float)
    if f.ndim == 1:
        f = f[:, None]
    if not length > 0:
        raise CaseError(f"length: the length of the line of sources must be > 0 m (got {length!r})", key="length")
    y = even_extension(f - f.mean(axis=0))
    n = y.shape[0]
    spec = np.abs(rfft(y, axis=0)) ** 2
    spec[1:] *= 2.0
    if n % 2 == 0:
        spec[-1] /= 2.0
    ms = spec / n ** 2                                           # mean square per line
    lines = rfftfreq(n, dt)
    bands = np.asarray(bands, dtype=float)
    lo, hi = bands * 10 ** -0.05, bands * 10 ** 0.05
    band_ms = np.array([ms[(lines >= a) & (lines < b)].sum(axis=0) for a, b in zip(lo, hi)])
    fd2 = band_ms.sum(axis=1) / float(length)
    with np.errstate(divide="ignore"):
        return 10 * np.log10(fd2)
