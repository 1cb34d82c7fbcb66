"""One-third-octave bands, running RMS and the input checks shared by every assessment module.

The leaf of :mod:`metrovib.assess` (it imports no other metrovib module): IEC 61260-1 base-10
one-third-octave centres and band levels, running RMS, and the validation helpers that give a
clear ``ValueError`` naming the argument. :mod:`~metrovib.assess.spectra` and
:mod:`~metrovib.assess.weighting` build on it. Values and their sources: docs
reference-values.md §8.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

__all__ = ["A_REF", "ThirdOctaveResult", "third_octave_centres", "third_octave_levels", "running_rms",
           "band_edges", "bin_power", "bin_edges", "even_extension", "band_limited", "EXTENSIONS",
           "check_signal", "check_positive", "check_choice", "db20"]

A_REF = 1e-6
"""Reference acceleration of GB 10071 vibration levels [m/s^2]."""

_R10 = (1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0)  # IEC 61260-1 nominal mantissas
_HALF_BAND = 10.0 ** 0.05  # band edge ratio fm * 10^(+-1/20)

#: how a finite record is continued beyond its ends for its spectrum (see :func:`even_extension`)
EXTENSIONS = ("periodic", "even")


@dataclass(frozen=True, eq=False)
class ThirdOctaveResult:
    """One-third-octave band analysis; all arrays have shape (n_bands,).

    Attributes
    ----------
    centres_nominal, centres_exact : ndarray
        Nominal labels and exact base-10 centres fm [Hz].
    lower, upper : ndarray
        Band edges fm * 10^(-1/20), fm * 10^(1/20) [Hz].
    rms, level_db : ndarray
        Band RMS [u] and 20 lg(rms / ref) [dB re ``ref``] (-inf for an empty band).
    ref : float
        Level reference [u].
    method : str
        ``"fft"`` or ``"filter"``.
    """

    centres_nominal: np.ndarray
    centres_exact: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    rms: np.ndarray
    level_db: np.ndarray
    ref: float
    method: str


def check_signal(x, name="x", min_len=8):
    """``x`` as a finite 1-D float array of at least ``min_len`` samples, else ``ValueError``."""
    arr = np.asarray(x)
    if arr.ndim != 1:
        raise ValueError(f"{name}: expected a 1-D signal, got an array of shape {arr.shape}")
    if np.iscomplexobj(arr) or not np.issubdtype(arr.dtype, np.number):
        raise ValueError(f"{name}: expected real numbers, got dtype {arr.dtype}")
    if arr.size < min_len:
        raise ValueError(f"{name}: need at least {min_len} samples, got {arr.size}")
    arr = arr.astype(float)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: contains NaN or inf samples; only finite values are allowed")
    return arr


def check_positive(value, name, unit):
    """``value`` as a finite float > 0 [``unit``], else ``ValueError`` naming ``name``."""
    if not np.isscalar(value) or not np.isfinite(value) or value <= 0:
        raise ValueError(f"{name}: must be a finite number > 0 [{unit}], got {value!r}")
    return float(value)


def check_choice(value, name, allowed):
    """``value`` if it is one of ``allowed``, else ``ValueError`` listing them."""
    if value not in allowed:
        raise ValueError(f"{name}: unknown value {value!r}; allowed: {', '.join(allowed)}")
    return value


def db20(ratio):
    """``20 lg(ratio)`` [dB] (-inf for 0, without a warning)."""
    with np.errstate(divide="ignore"):
        return 20.0 * np.log10(ratio)


# ---------------------------------------------------------------- 1/3-octave bands
def third_octave_centres(fmin=1.0, fmax=250.0):
    """IEC 61260-1 base-10 one-third-octave centres from ``fmin`` to ``fmax``.

    Exact centres ``fm = 1000 * 10^(n/10)`` for the integers n whose centres are nearest to
    ``fmin`` and ``fmax`` and all between; nominal labels are the R10 preferred numbers
    (1, 1.25, 1.6, 2, 2.5, 3.15, 4, 5, 6.3, 8) times powers of ten. Band edges are
    ``fm * 10^(-1/20)`` and ``fm * 10^(1/20)``.

    Parameters
    ----------
    fmin, fmax : float
        Lowest and highest band centres [Hz], 0 < fmin <= fmax; each selects the base-10 band
        whose exact centre is nearest to it on a log scale.

    Returns
    -------
    nominal, exact : ndarray [Hz]
    """
    fmin, fmax = check_positive(fmin, "fmin", "Hz"), check_positive(fmax, "fmax", "Hz")
    if fmax < fmin:
        raise ValueError(f"fmax: must be >= fmin={fmin}, got {fmax}")
    n = np.arange(round(10 * np.log10(fmin / 1e3)), round(10 * np.log10(fmax / 1e3)) + 1)
    nominal = np.array([round(_R10[k % 10] * 10.0 ** (k // 10 + 3), 6) for k in n])
    return nominal, 1e3 * 10.0 ** (n / 10.0)


def bin_power(x):
    """One-sided power per rfft bin, sum = mean(x^2) (Parseval)."""
    p = np.abs(np.fft.rfft(x)) ** 2 / x.size ** 2
    p[1: (x.size + 1) // 2] *= 2.0
    return p


def bin_edges(n, fs):
    """Edges of the rfft bins: bin k covers [(k - 1/2) df, (k + 1/2) df]."""
    return (np.arange(n // 2 + 2) - 0.5) * fs / n


def band_edges(x, fs, fmin, fmax, name="a"):
    """Nominal and exact centres and lower/upper edges [Hz] of the bands ``fmin..fmax`` for the
    record ``x`` sampled at ``fs`` [Hz]; ``ValueError`` if the record is too short or fs too low."""
    nominal, exact = third_octave_centres(fmin, fmax)
    lower, upper = exact / _HALF_BAND, exact * _HALF_BAND
    if upper[-1] > fs / 2:
        raise ValueError(f"fmax: band {nominal[-1]} Hz reaches {upper[-1]:.4g} Hz, above the "
                         f"Nyquist frequency fs/2 = {fs / 2:.4g} Hz")
    if fs / x.size > upper[0] - lower[0]:
        raise ValueError(f"{name}: record of {x.size / fs:.3g} s is too short for the "
                         f"{nominal[0]} Hz band; need >= {1 / (upper[0] - lower[0]):.3g} s "
                         "(1/bandwidth)")
    return nominal, exact, lower, upper


def third_octave_levels(a, fs, fmin=1.0, fmax=250.0, ref=A_REF, method="fft", extension="periodic"):
    """One-third-octave band RMS and levels ``L = 20 lg(rms / ref)`` (GB 10071 VAL, §8).

    ``method="fft"`` (default, spectral method): the one-sided periodogram of the whole record
    (rectangular window, bin powers ``P_k`` with ``sum P_k = mean(a^2)``) is spread uniformly
    over each bin ``[(k-1/2) df, (k+1/2) df]`` and integrated between the band edges, so a bin
    cut by an edge is shared in proportion and ``sum(rms^2)`` equals the mean square of the
    signal band-limited to [lower[0], upper[-1]] (Parseval). With ``extension="even"`` the
    periodogram is that of the record followed by its time reverse (:func:`even_extension`): the
    same mean square and the same uniform weighting of the record, without the leakage of the
    jump between its ends (use it for a passage, whose ends differ). ``method="filter"``: order-3
    Butterworth band-pass per band (SOS, -3 dB at the edges, IEC 61260-like), RMS over the whole
    output including the start transient (~1/(pi B) s: a 30 s 1 Hz tone reads 0.5 dB low).

    Parameters
    ----------
    a : array_like, shape (n,)
        Signal [u], e.g. acceleration [m/s^2]; must last >= 1/bandwidth of the lowest band.
    fs : float
        Sampling rate [Hz]; fs/2 must exceed the top band's upper edge.
    fmin, fmax : float
        Lowest and highest band centres [Hz].
    ref : float
        Level reference [u]; default 1e-6 m/s^2.
    method : {"fft", "filter"}
    extension : {"periodic", "even"}
        How the ``"fft"`` method continues the record beyond its ends: periodically (the plain
        periodogram) or evenly (:func:`even_extension`); the filter method ignores it.

    Returns
    -------
    ThirdOctaveResult
    """
    a, fs = check_signal(a, "a"), check_positive(fs, "fs", "Hz")
    ref = check_positive(ref, "ref", "signal unit")
    nominal, exact, lower, upper = band_edges(a, fs, fmin, fmax)
    if check_choice(extension, "extension", EXTENSIONS) == "even" and method == "fft":
        a = even_extension(a)
    if check_choice(method, "method", ("fft", "filter")) == "fft":
        cum = np.concatenate(([0.0], np.cumsum(bin_power(a))))
        cum_at = np.interp(np.concatenate((lower, upper)), bin_edges(a.size, fs), cum)
        ms = np.maximum(cum_at[lower.size:] - cum_at[: lower.size], 0.0)
    else:
        ms = np.array([np.mean(signal.sosfilt(
            signal.butter(3, [lo, hi], btype="bandpass", fs=fs, output="sos"), a) ** 2)
            for lo, hi in zip(lower, upper)])
    rms = np.sqrt(ms)
    return ThirdOctaveResult(nominal, exact, lower, upper, rms, db20(rms / ref), ref, method)


# ---------------------------------------------------------------- finite records without leakage
def even_extension(x):
    """The record followed by its time reverse, ``[x_0, ..., x_{n-1}, x_{n-1}, ..., x_0]``, shape (2n, ...).

    A DFT treats a record as one period of a periodic signal; a passage record (the train standing
    at the start, gone or elsewhere at the end) then jumps between its ends, and the jump leaks a
    1/f floor into every band (its line powers fall as 1/f^2 only). The even extension is continuous
    at both joins: what is left is a kink where the record ends with a slope, whose leakage falls as
    1/f^4. It keeps the mean square and the uniform weighting of the record (a taper window would
    weight the middle of the passage more than its ends, and its scaling correction holds for
    stationary signals only); spectrally it is the DCT-II of the record.

    Parameters
    ----------
    x : array_like, shape (n, ...)
        Record(s) [u], time along axis 0.
    """
    x = np.asarray(x)
    return np.concatenate([x, x[::-1]], axis=0)


def band_limited(x, fs, f_lo, f_hi, extension="even"):
    """The record band-limited to ``[f_lo, f_hi]``: FFT lines outside set to zero, same shape.

    The record is first continued evenly (:func:`even_extension`, default; ``"periodic"``: as it
    is), so the jump between the ends of a passage (the quasi-static part: the train's weight
    arriving or leaving) leaks no energy into the band; the first n samples of the filtered
    extension are returned (a zero-phase brick-wall filter). Overall levels compared with criteria
    are taken of this signal (``[assessment]``, docs/assessment.md).

    Parameters
    ----------
    x : array_like, shape (n,) or (n, m)
        Record(s) [u], time along axis 0.
    fs : float
        Sampling rate [Hz].
    f_lo, f_hi : float
        Lowest and highest frequency kept [Hz], 0 <= f_lo < f_hi (lines at or above f_lo and at or
        below f_hi are kept; above the Nyquist frequency means up to it).
    extension : {"even", "periodic"}
        How the record is continued beyond its ends.

    Returns
    -------
    ndarray, same shape as ``x`` [u]
    """
    x = np.asarray(x, dtype=float)
    fs = check_positive(fs, "fs", "Hz")
    if not (np.isfinite(f_lo) and f_lo >= 0 and f_hi > f_lo):
        raise ValueError(f"f_lo, f_hi: need 0 <= f_lo < f_hi [Hz], got {f_lo!r}, {f_hi!r}")
    y = even_extension(x) if check_choice(extension, "extension", EXTENSIONS) == "even" else x
    f = np.fft.rfftfreq(y.shape[0], 1.0 / fs)
    keep = (f >= f_lo) & (f <= f_hi)
    spec = np.fft.rfft(y, axis=0) * keep.reshape((-1,) + (1,) * (y.ndim - 1))
    return np.fft.irfft(spec, y.shape[0], axis=0)[: x.shape[0]]


# ---------------------------------------------------------------- running RMS
def running_rms(x, fs, window=1.0, kind="linear"):
    """Running RMS of ``x`` with averaging time ``window`` [s].

    ``kind="linear"``: ``sqrt(mean(x^2))`` over the last N = round(window fs) samples, one
    value per full window, time stamped at the window's last sample (``t = i / fs``).
    ``kind="exponential"``: sound-level-meter time weighting with time constant tau = window,
    ``r^2(t) = (1/tau) int x^2(s) exp(-(t - s)/tau) ds``, discretised as
    ``y_i = c y_{i-1} + (1 - c) x_i^2``, c = exp(-1/(fs tau)), starting from rest.

    Parameters
    ----------
    x : array_like, shape (n,)
        Signal [u], finite and real, e.g. acceleration [m/s^2].
    fs : float
        Sampling rate [Hz].
    window : float
        Averaging time [s]: the linear window length (N = round(window fs) samples, with
        1 <= N <= n) or the exponential time constant tau.
    kind : {"linear", "exponential"}
        Block-sliding mean over the window or exponential time weighting.

    Returns
    -------
    t : ndarray [s]
    rms : ndarray [unit of x]
    """
    x, fs = check_signal(x, "x", min_len=1), check_positive(fs, "fs", "Hz")
    window = check_positive(window, "window", "s")
    if check_choice(kind, "kind", ("linear", "exponential")) == "exponential":
        c = np.exp(-1.0 / (fs * window))
        return np.arange(x.size) / fs, np.sqrt(signal.lfilter([1 - c], [1, -c], x ** 2))
    n = int(round(window * fs))
    if not 1 <= n <= x.size:
        raise ValueError(f"window: {window} s is {n} samples; need 1 <= n <= len(x)={x.size}")
    cum = np.concatenate(([0.0], np.cumsum(x ** 2)))
    ms = np.maximum(cum[n:] - cum[:-n], 0.0) / n
    return np.arange(n - 1, x.size) / fs, np.sqrt(ms)


