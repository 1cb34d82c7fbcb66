"""Receiver answers beside the vibration levels: ground-borne noise and the FTA general assessment.

For every receiver :func:`metrovib.propagation.chain.propagate` adds

- **ground-borne noise** in the room of its building (:mod:`metrovib.assess.noise`): per band the
  unweighted sound pressure level radiated by the floor, ``floor_noise_db`` =
  ``floor_vdb + 10 lg sigma + 10 lg(4 S / A) - 5.6 dB`` (the receiver's ``room``; without one sigma = 1
  and 4 S / A = 1, FTA's "about 5 dB below the room-surface velocity level"), over the
  ``[assessment] noise_bands`` the record carries (NaN in the other bands); ``floor_gbn_dba``, the
  maximum 1 s running A-weighted level of the floor history band-limited to the noise bands; and
  ``floor_gbn_fta_dba``, FTA's conversion ``floor_fta_vdb + K`` (K = -50 / -35 / -20 dB for a floor
  spectrum peaking below 30 Hz / at 30-60 Hz / above 60 Hz, FTA 2018 Table 6-14). A receiver without
  a building has no room: NaN;
- **the FTA general assessment** at the same place (:mod:`metrovib.ground.fta_general`): the
  rapid-transit base curve at the slant distance from the track (the invert, ``tunnel.radius`` below
  the tunnel axis) to the receiver, the speed adjustment, the track treatment the case's track form
  maps to (a floating slab: -15 dB; other forms: 0, said in the attributes) and, on the floor, the
  general building adjustment: ``receiver_fta_general_vdb`` and ``floor_fta_general_vdb``. The curve
  holds for 10-300 ft (3.05-91.4 m); receivers outside get NaN.
"""

from __future__ import annotations

import numpy as np

from .ground_keys import GroundSpec
from .receiver_metrics import _adjuster, _detailed, _through_building

__all__ = ["noise_range", "receiver_noise", "general_assessment_levels"]

_EDGE = 10 ** 0.05


def noise_range(bands, assessment):
    """The noise bands among the receiver bands: (mask over ``bands``, (lower, upper) edge [Hz], complete).

    ``complete`` is False when the record (``propagation.fmax`` or its sampling rate) does not carry
    every band of ``[assessment] noise_bands``; the levels then cover the bands it carries.

    Parameters
    ----------
    bands : array_like
        Exact one-third-octave centres of the receiver bands [Hz].
    assessment : AssessmentParams
        The case's ``[assessment]``.
    """
    k = np.round(10 * np.log10(np.asarray(bands, dtype=float))).astype(int)
    lo, hi = (round(10 * np.log10(f)) for f in assessment.noise_bands)
    mask = (k >= lo) & (k <= hi)
    if not np.any(mask):
        return mask, (np.nan, np.nan), False
    e = np.asarray(bands, dtype=float)[mask]
    return mask, (float(e[0] / _EDGE), float(e[-1] * _EDGE)), bool(k[mask].max() == hi and k[mask].min() == lo)


def _room(receiver) -> dict:
    room = getattr(receiver, "room", None)
    if room is None:
        return {}
    return {"radiation_efficiency": room.radiation_efficiency, "radiating_area": room.radiating_area,
            "absorption_area": room.absorption_area}


def receiver_noise(velocity, dt, ground: GroundSpec, bands, levels: dict, noise) -> dict:
    """Ground-borne noise of each receiver's room (module docstring).

    Parameters
    ----------
    velocity : array_like, shape (n_time, R)
        Free-field receiver velocity [m/s].
    dt : float
        Time step [s].
    ground : GroundSpec
        Ground case; its receivers' ``building``, ``building_method`` and ``room``.
    bands : array_like, shape (n_band,)
        Exact centres of the receiver bands [Hz].
    levels : dict
        :func:`metrovib.propagation.receiver_metrics.receiver_levels` of the same receivers
        (``floor_vdb``, ``floor_fta_vdb``, ``building_adjustment``).
    noise : (mask, (lower, upper), complete)
        :func:`noise_range` of ``bands``.

    Returns
    -------
    dict with ``floor_noise_db`` (n_band, R) [dB re 20 micro-Pa], ``floor_gbn_dba`` and
    ``floor_gbn_fta_dba`` (R,) [dB(A) re 20 micro-Pa]
    """
    from ..assess.noise import fta_noise_dba, max_running_a_weighted_level, room_pressure_levels

    v = np.asarray(velocity, dtype=float)
    mask, edges, _ = noise
    n_band, n_rec = levels["floor_vdb"].shape
    lp = np.full((n_band, n_rec), np.nan)
    dba = np.full(n_rec, np.nan)
    fta = np.full(n_rec, np.nan)
    if not np.any(mask):
        return {"floor_noise_db": lp, "floor_gbn_dba": dba, "floor_gbn_fta_dba": fta}
    exact = np.asarray(bands, dtype=float)
    for i, r in enumerate(ground.receivers):
        if r.building is None:
            continue
        room = _room(r)
        sigma = room.pop("radiation_efficiency", 1.0)
        lp[mask, i] = room_pressure_levels(levels["floor_vdb"][mask, i], sigma, **room)
        if _detailed(r):
            floor = _through_building(v[:, i], dt, _adjuster(r), edges)
        else:
            floor = v[:, i] * 10 ** (levels["building_adjustment"][0, i] / 20)
        dba[i] = max_running_a_weighted_level(floor, dt, radiation_efficiency=sigma, edges=edges,
                                              window=min(1.0, 0.5 * v.shape[0] * dt), **room)
        fta[i] = fta_noise_dba(levels["floor_fta_vdb"][i], levels["floor_vdb"][:, i], exact)
    return {"floor_noise_db": lp, "floor_gbn_dba": dba, "floor_gbn_fta_dba": fta}


def general_assessment_levels(ground: GroundSpec, speed, track_model=None) -> tuple[dict, dict]:
    """The FTA general assessment (rapid-transit curve, bored tunnel in soil) at every receiver.

    Parameters
    ----------
    ground : GroundSpec
        Ground case: the tunnel radius [m] and the receivers' positions [m] and buildings.
    speed : float or None
        Train speed [m/s]; None gives NaN (no speed adjustment can be made).
    track_model : str, optional
        The case's ``track.model`` for the track-treatment adjustment.

    Returns
    -------
    (variables, attrs)
        ``receiver_fta_general_vdb``, ``floor_fta_general_vdb``, ``receiver_fta_general_distance``
        (R,) and the attributes naming the curve, the treatment and the source.
    """
    from ..ground.fta_general import (BASE_CURVE_RANGE, SOURCE, general_assessment, slant_distance,
                                      track_treatment_for)

    n = len(ground.receivers)
    free = np.full(n, np.nan)
    floor = np.full(n, np.nan)
    pts = ground.points
    dist = slant_distance(pts[:, 1], pts[:, 2] + ground.tunnel.radius) if n else np.zeros(0)
    treatment, track_db = track_treatment_for(track_model) if track_model else (None, 0.0)
    for i, r in enumerate(ground.receivers):
        if speed is None or not (BASE_CURVE_RANGE[0] <= dist[i] <= BASE_CURVE_RANGE[1]):
            continue
        g = general_assessment(float(dist[i]), float(speed), track_treatment=treatment, building=r.building,
                               floors_above_grade=r.floors_above_grade if r.building is not None else 0)
        free[i] = float(g.free_field_vdb)
        floor[i] = float(g.floor_vdb) if g.floor_vdb is not None else float(g.free_field_vdb)
    attrs = {"fta_general": f"FTA general assessment, rapid transit base curve (bored tunnel in soil) at the "
                            f"slant distance from the invert, speed adjustment 20 lg(v / 50 mph), track "
                            f"treatment {treatment or 'none that maps'} ({track_db:+.0f} dB), general building "
                            f"adjustment on the floor; NaN outside 3.05-91.4 m; {SOURCE}"}
    return {"receiver_fta_general_vdb": free, "floor_fta_general_vdb": floor,
            "receiver_fta_general_distance": dist}, attrs
