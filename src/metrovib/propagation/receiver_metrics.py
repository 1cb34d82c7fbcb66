"""Receiver levels: one-third-octave free-field and floor levels, the FTA level and GB 10070 VLz.

The levels :func:`metrovib.propagation.chain.propagate` writes for each receiver. The floor levels add
the receiver's building adjustment (:func:`metrovib.ground.building_adjustment`): per band for the
band levels; for the whole-record quantities (FTA maximum running rms, VLz) the general method's
flat adjustment is added to the free-field value, and the detailed method's per-band adjustment is
applied to the record itself (the floor history is the free-field history through zero-phase gains
``10^(C_build(f)/20)``, each FFT line taking its band's value; the VLz from the adjusted bands).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..errors import CaseError
from ..ground.buildings import SOURCES, building_adjustment
from .ground_keys import GroundSpec

__all__ = ["BAND_RANGE", "level_bands", "receiver_levels", "receiver_vlz", "building_sources"]

#: one-third-octave bands of the receiver levels (nominal centres 4-100 Hz)
BAND_RANGE = (4.0, 100.0)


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


def _through_building(x, dt, total):
    """History ``x`` (n_time,) through zero-phase band gains 10^(total(f)/20) (circular, as the FTA level)."""
    spec = np.fft.rfft(x)
    f = np.fft.rfftfreq(x.size, dt)
    f[0] = f[1] if f.size > 1 else 1.0
    return np.fft.irfft(spec * 10 ** (total(f) / 20), x.size)


def level_bands(n_time, dt, fmax):
    """One-third-octave bands a record can carry: nominal 4-100 Hz, at most ``fmax``, and at least
    one bandwidth per record length (``f_c >= 4.4 / T``). Returns (nominal, exact) [Hz].

    Parameters
    ----------
    n_time : int
        Number of samples of the record [-].
    dt : float
        Time step [s]; the record lasts T = n_time dt and its Nyquist frequency 0.5 / dt also
        bounds the bands.
    fmax : float
        Highest frequency of the propagation [Hz].
    """
    from ..assess import third_octave_centres

    T = n_time * dt
    lo = max(BAND_RANGE[0], 4.4 / T)
    hi = min(BAND_RANGE[1], fmax / 10 ** 0.05, 0.5 / dt / 10 ** 0.05)
    if hi < lo * 10 ** 0.05:
        raise CaseError(f"run: the record of {T:.3g} s is too short for one-third-octave receiver levels up "
                        f"to {hi:.3g} Hz (needs >= {4.4 / hi:.3g} s)", key="run.x_end")
    nominal, exact = third_octave_centres(lo * 10 ** 0.05, hi)
    ok = (exact >= lo * 0.999) & (exact <= hi * 1.001)
    return nominal[ok], exact[ok]


def receiver_vlz(acceleration, dt, adjustment, ground: GroundSpec | None = None):
    """GB 10070/10071 Z vibration level VLz [dB re 1e-6 m/s^2] of each receiver's whole record.

    :func:`metrovib.assess.metrics.record_vlz` (ISO 2631-1:1985 Z weights over 1-80 Hz; records
    shorter than 4.33 s zero-padded and rescaled to their duration). The floor value: for the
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
            vlz[i] = record_vlz(a[:, i] - a[:, i].mean(), 1.0 / dt)
        except ValueError:
            pass
    adj = np.asarray(adjustment, dtype=float)
    floor = vlz + (adj[0] if adj.size else 0.0)
    receivers = ground.receivers if ground is not None else ()
    for i, r in enumerate(receivers):
        if _detailed(r) and np.isfinite(vlz[i]):
            res = record_band_levels(a[:, i] - a[:, i].mean(), 1.0 / dt)
            gain = 10 ** (_adjuster(r)(res.centres_exact) / 20)
            floor[i] = vlz_from_bands(dataclasses.replace(res, rms=res.rms * gain))
    return {"receiver_vlz_db": vlz, "floor_vlz_db": floor}


def receiver_levels(velocity, dt, ground: GroundSpec, bands):
    """Free-field and floor one-third-octave levels of receiver velocity histories.

    Band rms over the record (the passage), via :func:`metrovib.assess.third_octave_levels`, and
    the FTA level (maximum 1 s running rms, :func:`metrovib.assess.fta_velocity_level`; half the
    record for records shorter than 2 s);
    VdB re 1 micro-inch/s (:func:`metrovib.assess.velocity_level_db`) and dB re 1e-8 m/s; the floor
    level adds the FTA building adjustment (:func:`metrovib.ground.building_adjustment`) of the
    receiver's ``building`` and ``building_method`` (0 dB without one) to each band; the floor FTA
    level adds the flat adjustment (general) or is the FTA level of the history through the
    per-band adjustments (detailed; module docstring).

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

    Returns
    -------
    dict of name -> ndarray (see :data:`RECEIVER_VARIABLES`)
    """
    from ..assess import third_octave_levels, velocity_level_db

    v = np.asarray(velocity, dtype=float)
    fs = 1.0 / dt
    bands = np.asarray(bands, dtype=float)
    lo, hi = float(bands[0]), float(bands[-1])
    rms = np.array([third_octave_levels(v[:, i] - v[:, i].mean(), fs, lo, hi, ref=1e-8).rms
                    for i in range(v.shape[1])]).T                                    # (n_band, R)
    adj = np.zeros_like(rms)
    for i, r in enumerate(ground.receivers):
        if r.building is not None:
            adj[:, i] = _adjuster(r)(bands)
    with np.errstate(divide="ignore"):
        vdb = velocity_level_db(rms)
        si = 20 * np.log10(rms / 1e-8)
    from ..assess import fta_velocity_level

    window = min(1.0, 0.5 * v.shape[0] * dt)
    fta = np.array([fta_velocity_level(v=v[:, i], fs=fs, window=window) for i in range(v.shape[1])])
    floor_fta = fta + adj[0]
    for i, r in enumerate(ground.receivers):
        if _detailed(r):
            floor_fta[i] = fta_velocity_level(v=_through_building(v[:, i], dt, _adjuster(r)), fs=fs, window=window)
    return {"receiver_fta_vdb": fta, "floor_fta_vdb": floor_fta,
            "receiver_velocity_level": si, "receiver_vdb": vdb, "building_adjustment": adj,
            "floor_vdb": vdb + adj, "floor_velocity_level": si + adj,
            "floor_vdb_max": np.max(vdb + adj, axis=0),
            "receiver_building_method": np.array([r.building_method if r.building is not None else ""
                                                  for r in ground.receivers], dtype=str)}
