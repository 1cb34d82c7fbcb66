"""Receiver levels: one-third-octave free-field and floor levels, the FTA level and GB 10070 VLz.

The levels :func:`metrovib.propagation.chain.propagate` writes for each receiver, over the bands of
the case's ``[assessment]`` (:class:`metrovib.case.params.AssessmentParams`):

- **band levels** over every band the record carries from the lowest band of the vibration and
  noise ranges to the highest (4-250 Hz by default), each the rms over the record of the record
  continued evenly (:func:`metrovib.assess.even_extension`: no leakage of the quasi-static
  passage, the jump between the record's ends, into the bands);
- **overall levels compared with criteria** (the FTA level, ``floor_vdb_max``) over the vibration
  bands only (4-80 Hz by default): the FTA level is the maximum 1 s running rms of the record
  band-limited to the lower edge of the lowest and the upper edge of the highest band
  (:func:`metrovib.assess.band_limited`: the FFT lines of the evenly continued record outside them
  set to zero); GB 10070 VLz keeps GB 10071's 1-80 Hz.

The floor levels add the receiver's building adjustment (:func:`metrovib.ground.building_adjustment`):
per band for the band levels; for the whole-record quantities (FTA maximum running rms, VLz) the
general method's flat adjustment is added to the free-field value, and the detailed method's
per-band adjustment is applied to the record itself (the floor history is the band-limited
free-field history through zero-phase gains ``10^(C_build(f)/20)``, each FFT line taking its band's
value; the VLz from the adjusted bands).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..case.params import AssessmentParams
from ..errors import CaseError
from ..ground.buildings import SOURCES, building_adjustment
from .ground_keys import GroundSpec

__all__ = ["BAND_RANGE", "GIBBS_LINES", "level_bands", "vibration_range", "resolved_fmax", "receiver_levels",
           "receiver_vlz", "building_sources"]

#: default range of the receiver band levels: the lowest and the highest band of the default
#: ``[assessment]`` vibration and noise ranges (nominal centres 4-250 Hz)
BAND_RANGE = (4.0, 250.0)

#: FFT lines of the record (of spacing 1 / T) between the top band's upper edge and fmax [-]
#: (the cut at fmax rings; :mod:`metrovib.propagation.resolution_checks`)
GIBBS_LINES = 10.0

_EDGE = 10 ** 0.05


def _adjuster(receiver):
    """The receiver's building adjustment as a function of frequency [Hz] -> [dB], or None."""
    if receiver is None or receiver.building is None:
        return None

    def total(freqs):
        return building_adjustment(receiver.building, freqs, floors_above_grade=receiver.floors_above_grade,
                                   method=receiver.building_method).total

    return total


def _detailed(receiver) -> bool:
    return receiver is not None and receiver.building is not None and receiver.building_method == "detailed"


def building_sources(ground: GroundSpec) -> str:
    """The sources of the building adjustments the receivers use ('' without buildings).

    Parameters
    ----------
    ground : GroundSpec
        Ground case; its receivers' ``building`` and ``building_method`` [-].
    """
    used = [m for m in SOURCES if any(r.building is not None and r.building_method == m for r in ground.receivers)]
    return " | ".join(f"{m}: {SOURCES[m]}" for m in used)


def _through_building(v, dt, total, edges):
    """History ``v`` (n_time,) band-limited to ``edges`` [Hz] through zero-phase band gains
    10^(total(f)/20), the record continued evenly (as the FTA level)."""
    from ..assess import even_extension

    y = even_extension(v)
    f = np.fft.rfftfreq(y.size, dt)
    keep = (f >= edges[0]) & (f <= edges[1])
    gain = np.zeros(f.size)
    gain[keep] = 10 ** (total(f[keep]) / 20)
    return np.fft.irfft(np.fft.rfft(y) * gain, y.size)[: v.size]


def resolved_fmax(fmax, assessment: AssessmentParams | None, n_time, dt) -> float:
    """The highest frequency propagated [Hz]: ``fmax`` as given, or by default the upper edge of the
    highest assessment band (vibration and noise: 281.8 Hz for the 250 Hz band) plus the margin
    ``GIBBS_LINES / T`` that ``metrovib check`` asks for, at most the Nyquist frequency.

    Parameters
    ----------
    fmax : float or None
        ``propagation.fmax`` [Hz] (None: the default).
    assessment : AssessmentParams or None
        The case's ``[assessment]`` (None: the default ranges).
    n_time : int
        Samples of the record [-].
    dt : float
        Time step of the record [s].
    """
    if fmax is not None:
        return float(fmax)
    top = (assessment or AssessmentParams()).top_edge
    return float(min(top + GIBBS_LINES / (max(n_time - 1, 1) * dt), 0.5 / dt))


def level_bands(n_time, dt, fmax, assessment: AssessmentParams | None = None):
    """One-third-octave bands a record can carry: from the lowest to the highest band of the
    assessment's vibration and noise ranges (default 4-250 Hz), those whose upper edge is at most
    ``fmax`` and the Nyquist frequency, and with at least one bandwidth per record length
    (``f_c >= 4.4 / T``). Returns (nominal, exact) [Hz].

    Parameters
    ----------
    n_time : int
        Number of samples of the record [-].
    dt : float
        Time step [s]; the record lasts T = n_time dt and its Nyquist frequency 0.5 / dt also
        bounds the bands.
    fmax : float
        Highest frequency of the propagation [Hz].
    assessment : AssessmentParams, optional
        The case's ``[assessment]`` (default ranges without one).
    """
    from ..assess import third_octave_centres

    a = assessment or AssessmentParams()
    T = n_time * dt
    f_lo = min(a.vibration_bands[0], a.noise_bands[0])
    f_hi = max(a.vibration_bands[1], a.noise_bands[1])
    nominal, exact = third_octave_centres(f_lo, f_hi)
    top = min(fmax, 0.5 / dt)
    ok = (exact >= 4.4 / T * 0.999) & (exact * _EDGE <= top * 1.001)
    if not np.any(ok):
        raise CaseError(f"run: the record of {T:.3g} s (up to {top:.4g} Hz) carries none of the one-third-octave "
                        f"bands {f_lo:g}-{f_hi:g} Hz of the receiver levels (needs >= {4.4 / exact[-1]:.3g} s "
                        f"and the {nominal[0]:g} Hz band's upper edge {exact[0] * _EDGE:.4g} Hz)", key="run.x_end")
    return nominal[ok], exact[ok]


def vibration_range(exact, assessment: AssessmentParams | None = None, *, fmax=None):
    """The bands of the overall vibration levels: ``[assessment] vibration_bands`` among the bands the
    record carries (:func:`level_bands`). Returns (mask over the bands, (lower, upper) edge [Hz]).

    Parameters
    ----------
    exact : ndarray
        Exact centres of the receiver bands [Hz].
    assessment : AssessmentParams, optional
        The case's ``[assessment]``.
    fmax : float, optional
        Highest frequency propagated [Hz], for the message when it cuts the range.

    Raises
    ------
    CaseError
        When the highest vibration band is not carried (``propagation.fmax`` or the output's
        sampling rate cuts it) or no vibration band is.
    """
    a = assessment or AssessmentParams()
    lo, hi = (round(10 * np.log10(f)) for f in a.vibration_bands)
    k = np.round(10 * np.log10(np.asarray(exact, dtype=float))).astype(int)
    mask = (k >= lo) & (k <= hi)
    if not np.any(mask) or k[mask].max() < hi:
        upper = 10 ** (hi / 10) * _EDGE
        why = (f"propagation.fmax = {fmax:g} Hz" if fmax is not None and fmax < upper else
               "the record's sampling rate or length")
        raise CaseError(f"propagation.fmax: {why} cuts assessment.vibration_bands = {a.vibration_bands} (upper "
                        f"edge {upper:.4g} Hz): the overall levels need every band of the range; raise fmax to at "
                        f"least {upper:.4g} Hz plus the 10 / T margin of metrovib check (or leave it out: the "
                        f"default covers the assessment's bands), or narrow the range", key="propagation.fmax")
    e = np.asarray(exact, dtype=float)[mask]
    return mask, (float(e[0] / _EDGE), float(e[-1] * _EDGE))


def receiver_vlz(acceleration, dt, adjustment, ground: GroundSpec | None = None):
    """GB 10070/10071 Z vibration level VLz [dB re 1e-6 m/s^2] of each receiver's whole record.

    :func:`metrovib.assess.metrics.record_vlz` (ISO 2631-1:1985 Z weights over GB 10071's 1-80 Hz,
    whatever the ``[assessment]`` vibration bands; the record continued evenly, no leakage of its
    ends; records shorter than 4.33 s continued further and rescaled to their duration). The floor value: for the
    general method (and without ``ground``) the free-field VLz plus the receiver's flat building
    adjustment (its first band); for the detailed method the VLz of the 1-80 Hz bands of the
    record, each raised by its band's adjustment (below 5 Hz the 5 Hz value). Both approximate
    GB 10070's floor of the building. NaN where the sampling rate cannot carry the 80 Hz band.

    Parameters
    ----------
    acceleration : array_like, shape (n_time, R)
        Receiver vertical acceleration histories [m/s^2].
    dt : float
        Time step [s].
    adjustment : array_like, shape (n_band, R)
        Building adjustments [dB] (``building_adjustment`` of :func:`receiver_levels`).
    ground : GroundSpec, optional
        Ground case: the receivers' building methods (default: every adjustment flat).

    Returns
    -------
    dict with ``receiver_vlz_db`` and ``floor_vlz_db``, shape (R,) [dB re 1e-6 m/s^2]
    """
    from ..assess.metrics import record_band_levels, record_vlz, vlz_from_bands

    a = np.asarray(acceleration, dtype=float)
    vlz = np.full(a.shape[1], np.nan)
    for i in range(a.shape[1]):
        try:
            vlz[i] = record_vlz(a[:, i], 1.0 / dt)
        except ValueError:
            pass
    adj = np.asarray(adjustment, dtype=float)
    floor = vlz + (adj[0] if adj.size else 0.0)
    receivers = ground.receivers if ground is not None else ()
    for i, r in enumerate(receivers):
        if _detailed(r) and np.isfinite(vlz[i]):
            res = record_band_levels(a[:, i], 1.0 / dt)
            gain = 10 ** (_adjuster(r)(res.centres_exact) / 20)
            floor[i] = vlz_from_bands(dataclasses.replace(res, rms=res.rms * gain))
    return {"receiver_vlz_db": vlz, "floor_vlz_db": floor}


def receiver_levels(velocity, dt, ground: GroundSpec, bands, vibration=None):
    """Free-field and floor one-third-octave levels and overall levels of receiver velocity histories.

    Band rms over the record (the passage) of the record continued evenly, via
    :func:`metrovib.assess.third_octave_levels` (``extension="even"``); the FTA level, maximum 1 s
    running rms (half the record for records shorter than 2 s) of the record band-limited to the
    vibration bands (:func:`metrovib.assess.band_limited`); ``floor_vdb_max`` the highest floor band
    of the vibration bands. VdB re 1 micro-inch/s (:func:`metrovib.assess.velocity_level_db`) and dB
    re 1e-8 m/s; the floor level adds the FTA building adjustment
    (:func:`metrovib.ground.building_adjustment`) of the receiver's ``building`` and
    ``building_method`` (0 dB without one) to each band; the floor FTA level adds the flat
    adjustment (general) or is the FTA level of the band-limited history through the per-band
    adjustments (detailed; module docstring).

    Parameters
    ----------
    velocity : array_like, shape (n_time, R)
        Receiver velocity histories [m/s], one column per receiver of ``ground``.
    dt : float
        Time step [s], uniform.
    ground : GroundSpec
        Ground case; its receivers give the buildings for the floor levels.
    bands : array_like, shape (n_band,)
        Exact one-third-octave centre frequencies [Hz] (as from :func:`level_bands`).
    vibration : (mask, (lower, upper)), optional
        The vibration bands among ``bands`` and their outer edges [Hz] (:func:`vibration_range`;
        default: the default ``[assessment]``).

    Returns
    -------
    dict of name -> ndarray (see :data:`RECEIVER_VARIABLES`)
    """
    from ..assess import band_limited, running_rms, third_octave_levels, velocity_level_db

    v = np.asarray(velocity, dtype=float)
    fs = 1.0 / dt
    bands = np.asarray(bands, dtype=float)
    mask, edges = vibration if vibration is not None else vibration_range(bands)
    lo, hi = float(bands[0]), float(bands[-1])
    rms = np.array([third_octave_levels(v[:, i], fs, lo, hi, ref=1e-8, extension="even").rms
                    for i in range(v.shape[1])]).T                                    # (n_band, R)
    adj = np.zeros_like(rms)
    for i, r in enumerate(ground.receivers):
        if r.building is not None:
            adj[:, i] = _adjuster(r)(bands)
    with np.errstate(divide="ignore"):
        vdb = velocity_level_db(rms)
        si = 20 * np.log10(rms / 1e-8)
    window = min(1.0, 0.5 * v.shape[0] * dt)

    def fta(x):
        return float(velocity_level_db(running_rms(x, fs, window)[1].max()))

    vb = band_limited(v, fs, *edges)
    free = np.array([fta(vb[:, i]) for i in range(v.shape[1])])
    floor_fta = free + adj[0]
    for i, r in enumerate(ground.receivers):
        if _detailed(r):
            floor_fta[i] = fta(_through_building(v[:, i], dt, _adjuster(r), edges))
    return {"receiver_fta_vdb": free, "floor_fta_vdb": floor_fta,
            "receiver_velocity_level": si, "receiver_vdb": vdb, "building_adjustment": adj,
            "floor_vdb": vdb + adj, "floor_velocity_level": si + adj,
            "floor_vdb_max": np.max((vdb + adj)[mask], axis=0),
            "receiver_building_method": np.array([r.building_method if r.building is not None else ""
                                                  for r in ground.receivers], dtype=str)}
