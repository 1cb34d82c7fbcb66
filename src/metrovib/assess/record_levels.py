"""Whole-record levels of a passage: band levels without leakage, overall levels over the assessment's bands.

A passage record starts with the train standing on the track and ends with it elsewhere (or gone):
its quasi-static part (the train's weight arriving and leaving, below a few Hz) makes the two ends
differ. Two rules follow (docs/assessment.md):

- **Band levels without leakage.** Every band level of a record is the periodogram of the record
  continued evenly (:func:`metrovib.assess.bands.even_extension`: the record and its time reverse),
  so the jump between its ends leaks no 1/f floor into the bands; the mean square and the uniform
  time weighting of the record are kept.
- **Overall levels over the assessment's bands.** An overall level compared with a criterion is
  taken of the record band-limited to the ``[assessment]`` range: the FFT lines of the evenly
  continued record below the lower edge of the lowest band and above the upper edge of the highest
  band are set to zero (:func:`metrovib.assess.bands.band_limited`), then the metric's own
  averaging (the FTA level: maximum 1 s running rms; a_w: rms of the W_k-weighted record). The
  quasi-static passage never enters such a level. GB 10070/10071 VLz keeps its standard's 1-80 Hz.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..case.params import AssessmentParams
from .bands import A_REF, ThirdOctaveResult, even_extension, third_octave_centres, third_octave_levels
from .weighting import fta_velocity_level, wk_response, z_weighting_db

__all__ = ["FMIN", "FMAX", "VIBRATION_EDGES", "record_band_levels", "record_vlz", "vlz_from_bands",
           "record_fta_level", "record_awk", "range_description", "range_label", "case_assessment"]

FMIN, FMAX = 1.0, 250.0          # band range of the probe band tables [Hz]

#: edges of the default ``[assessment] vibration_bands`` (4-80 Hz): 3.548 and 89.13 Hz
VIBRATION_EDGES = AssessmentParams().edges("vibration")


def case_assessment(case_toml: str | None) -> AssessmentParams:
    """The ``[assessment]`` of a resolved case's TOML (the default without one or for an older file).

    Parameters
    ----------
    case_toml : str or None
        The resolved case (a result's ``case`` attribute).
    """
    import tomllib

    raw = tomllib.loads(case_toml).get("assessment", {}) if case_toml else {}
    return AssessmentParams.model_validate(raw)


def range_description(nominal_lo, nominal_hi, edges, extension=True) -> str:
    """Words for a result attribute: which bands an overall level used, e.g. "band 4-80 Hz one-third-
    octave centres, edges 3.548-89.13 Hz (FFT lines outside zeroed, record evenly extended)".

    Parameters
    ----------
    nominal_lo, nominal_hi : float
        Nominal centres of the lowest and highest band [Hz].
    edges : (float, float)
        Lower edge of the lowest and upper edge of the highest band [Hz].
    extension : bool
        Whether to name the band limiting and the even extension.
    """
    how = " (FFT lines outside zeroed, record evenly extended)" if extension else ""
    return (f"band {nominal_lo:g}-{nominal_hi:g} Hz one-third-octave centres, edges {edges[0]:.4g}-"
            f"{edges[1]:.4g} Hz{how}")


def range_label(lower_edge, upper_edge, dash="-") -> str:
    """``"4-80 Hz"``: the nominal centres of the lowest and highest band between two band edges.

    Parameters
    ----------
    lower_edge, upper_edge : float
        Lower edge of the lowest and upper edge of the highest band [Hz] (e.g. the result
        attributes ``propagation_vibration_band_lower_hz`` and ``..._upper_hz``).
    dash : str
        Between the two centres.
    """
    nominal, _ = third_octave_centres(float(lower_edge) * 10 ** 0.05, float(upper_edge) / 10 ** 0.05)
    return f"{nominal[0]:g}{dash}{nominal[-1]:g} Hz"


def record_band_levels(x, fs, fmin=FMIN, fmax=FMAX, ref=A_REF) -> ThirdOctaveResult:
    """One-third-octave levels of a whole record, without the leakage of its ends (module docstring).

    The periodogram of the record continued evenly; when the extension is shorter than the lowest
    band needs (its 1 / bandwidth), it is continued further with its end value (which is the
    record's first sample: no jump) and the mean squares are rescaled by ``n_padded / (2 n)`` so
    they are means over the record itself and ``sum(rms^2)`` stays the record's band-limited mean
    square. ``fmax`` is lowered to the highest band below the Nyquist frequency.

    Parameters
    ----------
    x : array_like, shape (n,)
        Record [u].
    fs : float
        Sampling rate [Hz].
    fmin, fmax : float
        Lowest and highest band centres [Hz].
    ref : float
        Level reference [u].
    """
    y = even_extension(np.asarray(x, dtype=float))
    fmax = _highest_band(fs, fmax)
    _, exact = third_octave_centres(fmin, fmax)
    need = int(np.ceil(1.05 * fs / (exact[0] * (10 ** 0.05 - 10 ** -0.05))))
    yp = np.pad(y, (0, max(0, need - y.size)), mode="edge")
    res = third_octave_levels(yp, fs, fmin, fmax, ref)
    rms = res.rms * np.sqrt(yp.size / y.size)
    with np.errstate(divide="ignore"):
        return dataclasses.replace(res, rms=rms, level_db=20 * np.log10(rms / ref))


def _highest_band(fs, fmax):
    nominal, exact = third_octave_centres(1.0, fmax)
    ok = exact * 10 ** 0.05 < fs / 2
    if not np.any(ok):
        raise ValueError(f"fs = {fs} Hz is too low for one-third-octave analysis")
    return float(nominal[ok][-1])


def vlz_from_bands(bands: ThirdOctaveResult) -> float:
    """Z vibration level VLz [dB re 1e-6 m/s^2] from one-third-octave band RMS of an acceleration.

    Z weights (GB 10071-88, ISO 2631-1:1985) added over the 1-80 Hz bands of ``bands``.

    Parameters
    ----------
    bands : ThirdOctaveResult
        Band rms of an acceleration [m/s^2] (nominal centres [Hz]).
    """
    nominal = bands.centres_nominal
    z = nominal <= 80.0
    ms_z = np.sum(10 ** (z_weighting_db(nominal[z]) / 10) * bands.rms[z] ** 2)
    return float(10 * np.log10(ms_z / A_REF ** 2))


def record_vlz(a, fs) -> float:
    """Whole-record Z vibration level VLz [dB re 1e-6 m/s^2], as the HTML report computes it.

    :func:`vlz_from_bands` of :func:`record_band_levels` (GB 10071's 1-80 Hz bands of the evenly
    continued record, extended to the 4.33 s the 1 Hz band needs, mean squares of the record's own
    duration).

    Parameters
    ----------
    a : array_like, shape (n,)
        Acceleration [m/s^2].
    fs : float
        Sampling rate [Hz].
    """
    return vlz_from_bands(record_band_levels(a, fs))


def record_fta_level(x, fs, *, acceleration=False, edges=VIBRATION_EDGES, window=1.0) -> float:
    """FTA velocity level [VdB re 1e-6 in/s] of a record band-limited to ``edges`` (module docstring).

    The maximum ``window`` running rms (:func:`metrovib.assess.fta_velocity_level`) of the record
    with every FFT line of its even extension outside ``edges`` set to zero.

    Parameters
    ----------
    x : array_like, shape (n,)
        Velocity [m/s], or acceleration [m/s^2] with ``acceleration=True`` (integrated in the
        frequency domain).
    fs : float
        Sampling rate [Hz].
    acceleration : bool
        Whether ``x`` is an acceleration.
    edges : (float, float)
        Lower edge of the lowest and upper edge of the highest band [Hz] (default: 4-80 Hz bands).
    window : float
        Running-rms window [s].
    """
    kw = {"a" if acceleration else "v": x}
    return fta_velocity_level(**kw, fs=fs, window=window, f_highpass=edges[0], f_lowpass=edges[1],
                              extension="even")


def record_awk(a, fs, edges=VIBRATION_EDGES) -> float:
    """W_k-weighted rms acceleration a_w [m/s^2] (ISO 2631-1:1997) of a record band-limited to ``edges``.

    The FFT of the evenly continued record (:func:`metrovib.assess.bands.band_limited`), lines
    outside ``edges`` set to zero, the others weighted by ``W_k(f)``
    (:func:`metrovib.assess.wk_response`); the rms over the record of the first n samples.

    Parameters
    ----------
    a : array_like, shape (n,)
        Acceleration [m/s^2].
    fs : float
        Sampling rate [Hz].
    edges : (float, float)
        Lower edge of the lowest and upper edge of the highest band [Hz].
    """
    a = np.asarray(a, dtype=float)
    y = even_extension(a)
    f = np.fft.rfftfreq(y.size, 1.0 / fs)
    keep = (f >= edges[0]) & (f <= edges[1])
    aw = np.fft.irfft(np.where(keep, np.fft.rfft(y) * wk_response(f), 0.0), y.size)[: a.size]
    return float(np.sqrt(np.mean(aw ** 2)))

