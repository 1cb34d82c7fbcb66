"""Frequency weightings and vibration criteria of sampled signals (pure functions, SI units).

The GB 10070/10071 Z vibration level VLz (ISO 2631-1:1985 band weights) and its 1 s running
maximum; the ISO 2631-1:1997 / ISO 8041 W_k filter and weighted acceleration a_w; the FTA
velocity level [VdB re 1e-6 in/s]; the FTA and GB 10070 criteria tables. Band analysis, running
RMS and input validation come from :mod:`metrovib.assess.bands`. Values and their sources: docs
reference-values.md §8.
"""

from __future__ import annotations

from types import MappingProxyType

import numpy as np
from scipy import signal

from .bands import (A_REF, EXTENSIONS, band_edges, bin_edges, check_choice, check_positive, check_signal, db20,
                    even_extension, running_rms, third_octave_levels)

__all__ = [
    "V_REF_FTA", "Z_WEIGHTS_DB", "FTA_CRITERIA_VDB", "GB10070_LIMITS_DB",
    "z_weighting_db", "vlz", "vlz_max",
    "wk_response", "wk_weighting_db", "weighted_acceleration_wk", "awk_rms",
    "velocity_level_db", "fta_velocity_level",
]

V_REF_FTA = 2.54e-8
"""FTA reference velocity, 1e-6 in/s [m/s]."""

Z_WEIGHTS_DB = MappingProxyType(dict(zip(
    (1, 1.25, 1.6, 2, 2.5, 3.15, 4, 5, 6.3, 8, 10, 12.5, 16, 20, 25, 31.5, 40, 50, 63, 80),
    (-6, -5, -4, -3, -2, -1, 0, 0, 0, 0, -2, -4, -6, -8, -10, -12, -14, -16, -18, -20))))
"""ISO 2631-1:1985 Z (vertical) band weights [dB] at nominal 1/3-octave centres, as used by
GB 10070/10071 (added to the band level)."""

FTA_CRITERIA_VDB = MappingProxyType({
    1: MappingProxyType({"frequent": 65.0, "occasional": 65.0, "infrequent": 65.0}),  # vibration-sensitive
    2: MappingProxyType({"frequent": 72.0, "occasional": 75.0, "infrequent": 80.0}),  # residences, sleeping
    3: MappingProxyType({"frequent": 75.0, "occasional": 78.0, "infrequent": 83.0}),  # institutional, daytime
})
"""FTA ground-borne vibration criteria [VdB re 1e-6 in/s] by land-use category (FTA 2018 Table 6-3):
frequent means more than 70 events per day, occasional 30 to 70, infrequent fewer than 30."""

GB10070_LIMITS_DB = MappingProxyType({
    "special_residential": (65.0, 65.0),
    "residential_cultural_educational": (70.0, 67.0),
    "mixed_commercial": (75.0, 72.0),
    "industrial": (75.0, 72.0),
    "traffic_trunk_road": (75.0, 72.0),
    "railway_trunk_line": (80.0, 80.0),
})
"""GB 10070-88 limits of VLz [dB re 1e-6 m/s^2] by zone: (day, night)."""

# ISO 8041 / ISO 2631-1:1997 W_k parameters: f1..f6 [Hz], Q1 = Q2 = 1/sqrt(2), Q4, Q5, Q6, K.
_WK = dict(f1=0.4, f2=100.0, f3=12.5, f4=12.5, q4=0.63, f5=2.37, q5=0.91, f6=3.35, q6=0.91, k=1.0)


# ---------------------------------------------------------------- Z weighting (GB 10071)
def z_weighting_db(f_nominal):
    """ISO 2631-1:1985 Z weight [dB] at nominal (or exact, within 2 %) band centres 1-80 Hz.

    Table lookup in ``Z_WEIGHTS_DB``; raises ValueError for frequencies not in the table.

    Parameters
    ----------
    f_nominal : float or array_like
        Nominal (or exact) one-third-octave band centre(s) [Hz], 1-80 Hz.

    Returns
    -------
    float or ndarray
        Z weight(s) [dB]; a float for a scalar ``f_nominal``.
    """
    f = np.atleast_1d(np.asarray(f_nominal, dtype=float))
    keys = np.array(list(Z_WEIGHTS_DB))
    idx = np.abs(np.log(f[:, None] / keys[None, :])).argmin(axis=1)
    bad = np.abs(f / keys[idx] - 1) > 0.02
    if np.any(bad):
        raise ValueError(f"f_nominal: {f[bad]} Hz not in the Z table (1/3-octave centres 1-80 Hz)")
    w = np.array([Z_WEIGHTS_DB[keys[i]] for i in idx], dtype=float)
    return w if np.ndim(f_nominal) else float(w[0])


def vlz(a, fs):
    """Z vibration level ``VLz = 10 lg sum_i 10^((L_i + W_i)/10)`` [dB re 1e-6 m/s^2].

    ``L_i`` from :func:`third_octave_levels` (FFT method) over the 1-80 Hz bands and ``W_i``
    the Z weights (GB 10071-88 §2.3, ISO 2631-1:1985); the whole record is one average.

    Parameters
    ----------
    a : array_like, shape (n,)
        Acceleration [m/s^2], finite and real; must last >= 1/bandwidth of the 1 Hz band
        (about 4.33 s).
    fs : float
        Sampling rate [Hz]; fs/2 must exceed the 80 Hz band's upper edge (89.1 Hz), i.e.
        fs > 178.3 Hz.

    Returns
    -------
    float
        VLz [dB re 1e-6 m/s^2].
    """
    res = third_octave_levels(a, fs, 1.0, 80.0)
    g2 = 10.0 ** (z_weighting_db(res.centres_nominal) / 10.0)
    return float(10.0 * np.log10(np.sum(g2 * res.rms ** 2) / A_REF ** 2))


def _z_weighted_signal(a, fs):
    """Z-weighted signal by frequency-domain weighting of the whole record (circular)."""
    nominal, _, lower, upper = band_edges(a, fs, 1.0, 80.0)
    g2 = 10.0 ** (z_weighting_db(nominal) / 10.0)
    knots = np.concatenate((lower, upper[-1:]))  # contiguous bands: lower[i+1] == upper[i]
    cum_w = np.interp(bin_edges(a.size, fs), knots, np.concatenate(([0.0], np.cumsum(
        g2 * (upper - lower)))))
    gain2 = np.diff(cum_w) / (fs / a.size)  # band-weight power gain averaged over each bin
    return np.fft.irfft(np.fft.rfft(a) * np.sqrt(gain2), a.size)


def vlz_max(a, fs, window=1.0, kind="linear"):
    """Maximum running Z vibration level VLz,max [dB re 1e-6 m/s^2] (GB 10071).

    The record is Z-weighted in the frequency domain with the same per-bin band weights as
    :func:`vlz` (so the mean square of the weighted signal over the record gives exactly
    :func:`vlz`; the weighting is circular, i.e. assumes the record repeats, harmless when it
    starts and ends quiet), then :func:`running_rms` with ``window`` [s] and ``kind`` gives
    ``VLz(t) = 20 lg(a_z,rms(t) / 1e-6)``. The GB 10071 meter's 1 s time constant corresponds
    to ``kind="exponential"``; the default is a 1 s linear (block-sliding) average.

    Parameters
    ----------
    a : array_like, shape (n,)
        Acceleration [m/s^2], finite and real; must last >= 1/bandwidth of the 1 Hz band
        (about 4.33 s).
    fs : float
        Sampling rate [Hz]; fs/2 must exceed the 80 Hz band's upper edge (89.1 Hz), i.e.
        fs > 178.3 Hz.
    window : float
        Averaging time of :func:`running_rms` [s] (window length or time constant).
    kind : {"linear", "exponential"}
        Averaging of :func:`running_rms`.

    Returns
    -------
    vlz_max : float
    t : ndarray [s]
        Times at the end of each averaging window.
    vlz_running : ndarray [dB]
    """
    a, fs = check_signal(a, "a"), check_positive(fs, "fs", "Hz")
    t, r = running_rms(_z_weighted_signal(a, fs), fs, window, kind)
    levels = db20(r / A_REF)
    return float(levels.max()), t, levels


# ---------------------------------------------------------------- W_k weighting (ISO 2631-1:1997)
def _wk_zpk(warp=None):
    """Analog zpk of W_k = K H_h H_l H_t H_s; corner angular frequencies mapped by ``warp``."""
    p = _WK
    w = {k: 2 * np.pi * p[k] for k in ("f1", "f2", "f3", "f4", "f5", "f6")}
    if warp is not None:
        w = {k: warp(v) for k, v in w.items()}

    def quad(w0, q):  # roots of s^2 + s w0/q + w0^2
        return list(np.roots([1.0, w0 / q, w0 ** 2]))
    q1 = 1.0 / np.sqrt(2.0)
    zeros = [0.0, 0.0, -w["f3"]] + quad(w["f5"], p["q5"])
    poles = (quad(w["f1"], q1) + quad(w["f2"], q1) + quad(w["f4"], p["q4"])
             + quad(w["f6"], p["q6"]))
    gain = p["k"] * w["f2"] ** 2 * w["f4"] ** 2 / w["f3"]
    return np.array(zeros, complex), np.array(poles, complex), gain


def wk_response(f):
    """Complex frequency response H(j 2 pi f) of the ISO 8041 analog W_k filter.

    ``H = K H_h H_l H_t H_s`` with high-pass ``s^2/(s^2 + w1 s/Q1 + w1^2)``, low-pass
    ``w2^2/(s^2 + w2 s/Q2 + w2^2)`` (Q1 = Q2 = 1/sqrt 2), acceleration-velocity transition
    ``(1 + s/w3)/(1 + s/(Q4 w4) + s^2/w4^2)`` and upward step
    ``(s^2 + w5 s/Q5 + w5^2)/(s^2 + w6 s/Q6 + w6^2)`` (ISO 2631-1:1997 Annex A form), with
    f1 = 0.4, f2 = 100, f3 = f4 = 12.5 Hz, Q4 = 0.63, f5 = 2.37, Q5 = 0.91, f6 = 3.35 Hz,
    Q6 = 0.91, K = 1 (ISO 8041, reference-values.md §8). Reproduces the §8 W_k table to
    0.005 dB at the nominal band centres (the table is rounded to 0.01 dB).

    Parameters
    ----------
    f : float or array_like
        Frequency or frequencies [Hz].

    Returns
    -------
    complex or ndarray of complex
        ``H`` [-], same shape as ``f`` (a complex for a scalar ``f``).
    """
    f = np.asarray(f, dtype=float)
    _, h = signal.freqs_zpk(*_wk_zpk(), worN=2 * np.pi * np.atleast_1d(f).ravel())
    return h.reshape(f.shape) if f.ndim else complex(h[0])


def wk_weighting_db(f):
    """W_k weighting ``20 lg |H(f)|`` [dB] of :func:`wk_response`.

    Parameters
    ----------
    f : float or array_like
        Frequency or frequencies [Hz].

    Returns
    -------
    float or ndarray
        Weighting [dB], same shape as ``f``.
    """
    return db20(np.abs(wk_response(f)))


def weighted_acceleration_wk(a, fs, method="iir"):
    """W_k-weighted acceleration a_w(t) [m/s^2], same length as ``a``.

    ``method="iir"`` (default, causal like a meter): bilinear transform of the analog filter
    with every corner frequency pre-warped (``w -> 2 fs tan(w / (2 fs))``), run as SOS from
    rest; needs fs > 2 f2 = 200 Hz. Gain error vs. ``|H|`` for 1-80 Hz: < 0.002 dB at fs = 10 kHz,
    < 0.13 dB at 1 kHz, 0.5 dB at 500 Hz (use "fft" below 1 kHz). The output starts with the
    transient of the 0.4 Hz high-pass (time constant ~0.6 s).
    ``method="fft"``: multiply rfft(a) by H(f) exactly at each bin (circular).

    Parameters
    ----------
    a : array_like, shape (n,)
        Acceleration [m/s^2], finite and real, n >= 8.
    fs : float
        Sampling rate [Hz]; > 200 Hz for ``method="iir"``.
    method : {"iir", "fft"}
        Causal pre-warped bilinear IIR filter or exact frequency-domain weighting.
    """
    a, fs = check_signal(a, "a"), check_positive(fs, "fs", "Hz")
    if check_choice(method, "method", ("iir", "fft")) == "fft":
        h = wk_response(np.fft.rfftfreq(a.size, 1.0 / fs))
        return np.fft.irfft(np.fft.rfft(a) * h, a.size)
    if fs <= 2 * _WK["f2"]:
        raise ValueError(f"fs: the W_k filter needs fs > {2 * _WK['f2']} Hz, got {fs}")
    zpk = signal.bilinear_zpk(*_wk_zpk(lambda w: 2 * fs * np.tan(w / (2 * fs))), fs)
    return signal.sosfilt(signal.zpk2sos(*zpk), a)


def awk_rms(a, fs, method="iir"):
    """Frequency-weighted RMS acceleration a_w [m/s^2] (ISO 2631-1:1997 basic method) over the
    whole record of :func:`weighted_acceleration_wk`.

    Parameters
    ----------
    a : array_like, shape (n,)
        Acceleration [m/s^2], finite and real, n >= 8.
    fs : float
        Sampling rate [Hz]; > 200 Hz for ``method="iir"``.
    method : {"iir", "fft"}
        Weighting method of :func:`weighted_acceleration_wk`.
    """
    return float(np.sqrt(np.mean(weighted_acceleration_wk(a, fs, method) ** 2)))


# ---------------------------------------------------------------- FTA velocity level
def velocity_level_db(v_rms):
    """FTA velocity level ``L_v = 20 lg(v_rms / 2.54e-8 m/s)`` [VdB re 1e-6 in/s].

    Parameters
    ----------
    v_rms : float or array_like
        RMS velocity [m/s] (0 gives -inf).
    """
    return db20(np.asarray(v_rms, dtype=float) / V_REF_FTA)


def fta_velocity_level(a=None, v=None, *, fs, window=1.0, kind="linear", f_highpass=1.0, f_lowpass=None,
                       extension="periodic"):
    """Maximum running-RMS velocity level [VdB re 1e-6 in/s] (FTA, reference-values.md §8).

    Give exactly one of ``a`` [m/s^2] or ``v`` [m/s]. Both are band-limited in the frequency
    domain: lines below ``f_highpass`` [Hz] (incl. DC: removes offsets and integration drift) and
    above ``f_lowpass`` are set to zero; acceleration is integrated there as ``V = A / (j 2 pi f)``.
    The record is continued beyond its ends periodically (``extension="periodic"``: assumes the
    record repeats) or evenly (``"even"``, :func:`metrovib.assess.bands.even_extension`: no
    leakage of the jump between the ends of a passage into the band). Then
    ``max L_v(running_rms(v, window, kind))``. The levels compared with criteria use the
    ``[assessment] vibration_bands`` edges and ``extension="even"``
    (:func:`metrovib.assess.metrics.record_fta_level`).

    Parameters
    ----------
    a : array_like, shape (n,), optional
        Acceleration [m/s^2], finite and real, n >= 8.
    v : array_like, shape (n,), optional
        Velocity [m/s], finite and real, n >= 8.
    fs : float
        Sampling rate [Hz] (keyword-only, required).
    window : float
        Averaging time of :func:`running_rms` [s] (window length or time constant).
    kind : {"linear", "exponential"}
        Averaging of :func:`running_rms`.
    f_highpass : float
        High-pass cut-off [Hz], 0 < f_highpass < fs/2: lines below it are set to zero.
    f_lowpass : float, optional
        Low-pass cut-off [Hz], above ``f_highpass``: lines above it are set to zero (default none).
    extension : {"periodic", "even"}
        How the record is continued beyond its ends for the FFT.

    Returns
    -------
    float
        Maximum velocity level [VdB re 1e-6 in/s].
    """
    if (a is None) == (v is None):
        raise ValueError("a, v: give exactly one of acceleration a or velocity v")
    x = check_signal(a if v is None else v, "a" if v is None else "v")
    fs, fhp = check_positive(fs, "fs", "Hz"), check_positive(f_highpass, "f_highpass", "Hz")
    if fhp >= fs / 2:
        raise ValueError(f"f_highpass: must be below fs/2 = {fs / 2} Hz, got {fhp}")
    flp = np.inf if f_lowpass is None else check_positive(f_lowpass, "f_lowpass", "Hz")
    if flp <= fhp:
        raise ValueError(f"f_lowpass: must be above f_highpass = {fhp} Hz, got {f_lowpass}")
    y = even_extension(x) if check_choice(extension, "extension", EXTENSIONS) == "even" else x
    f = np.fft.rfftfreq(y.size, 1.0 / fs)
    spec = np.fft.rfft(y)
    keep = (f >= fhp) & (f <= flp)
    spec = np.where(keep, spec, 0.0)
    if v is None:
        spec[keep] /= 2j * np.pi * f[keep]
    _, r = running_rms(np.fft.irfft(spec, y.size)[: x.size], fs, window, kind)
    return float(velocity_level_db(r.max()))
