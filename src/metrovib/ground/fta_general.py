"""FTA General Vibration Assessment: base curves and adjustments to the floor of a building.

Source: U.S. Federal Transit Administration, *Transit Noise and Vibration Impact Assessment Manual*,
FTA Report No. 0123, September 2018, §6.4 (General Vibration Assessment). The overall rms velocity
level [VdB re 1 micro-inch/s] at a distance D from the track is read from a base curve and adjusted
by single numbers:

- Table 6-10, base curves: ``L_v = a0 + a1 x + a2 x^2 + a3 x^3``, ``x = log10(D / 1 ft)``, fitted
  for 10-300 ft (3.05-91.4 m) at the curve's reference speed; vehicles in good condition on welded
  track, normal propagation in soil. The curves are "the upper range" of well-maintained systems; a
  subway is read at the slant distance (:func:`slant_distance`), and the rapid-transit curve then
  assumes a bored tunnel in soil.
- Table 6-11, source: the speed, ``20 log10(v / v_ref)``, and the track treatments: floating slab,
  ballast mats, high-resilience fasteners (and resiliently supported ties, which the secondary source
  places in Table 6-12); only the largest one applies.
- Table 6-12, path: the type of transit structure relative to a bored tunnel in soil, +10 dB for
  geologic conditions that promote efficient propagation in soil, and the building's coupling loss.
- Table 6-13, receiver: -2 dB per floor (1-5), -1 dB per floor (6-10), +6 dB for the resonances of
  floors, walls and ceilings (the coupling, floors and resonance come from
  :func:`metrovib.ground.buildings.building_adjustment`, ``method="general"``).

The numbers are those of the FTA 2018 tables as reproduced, with the table numbers, by a secondary
source (the acoustic-spaces package; the project's assessment notes §2), not re-read from the manual;
the rapid-transit base curve is checked against the levels it gives at 10/25/50/100/200 ft and the
speed term against Table 6-11. Only the adjustments a
metrovib tunnel case needs are kept: no at-grade or elevated structures, rock-layer propagation,
vehicle or track-condition terms.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from ..errors import CaseError
from .buildings import building_adjustment

__all__ = ["FOOT", "MPH", "BASE_CURVES", "BASE_CURVE_RANGE", "STRUCTURE_ADJUSTMENT", "EFFICIENT_PROPAGATION",
           "TRACK_TREATMENT_ADJUSTMENT", "TRACK_MODEL_TREATMENTS", "SOURCE", "GeneralAssessment", "base_curve",
           "speed_adjustment", "track_treatment_for", "slant_distance", "general_assessment"]

FOOT = 0.3048                    # [m]
MPH = 0.44704                    # 1 mile per hour [m/s]

#: Table 6-10: curve -> (a0, a1, a2, a3 [VdB], reference speed [m/s]); x = log10(D / ft)
BASE_CURVES = MappingProxyType({
    "rapid_transit": (85.88, -1.06, -2.32, -0.87, 50 * MPH),    # rapid transit / light rail, 50 mph
    "locomotive": (92.28, 14.81, -14.17, 1.65, 50 * MPH),       # locomotive-powered trains, 50 mph
    "rubber_tyred": (66.08, 34.28, -30.25, 5.40, 30 * MPH),     # rubber-tyred vehicles, 30 mph
})
#: distances the base curves are fitted for, 10-300 ft [m]
BASE_CURVE_RANGE = (10 * FOOT, 300 * FOOT)

#: Table 6-12: type of transit structure relative to a bored tunnel in soil [dB]
STRUCTURE_ADJUSTMENT = MappingProxyType({
    "bored_tunnel_soil": 0.0,
    "station": -5.0,
    "cut_and_cover": -3.0,
    "rock": -15.0,                # rock-based subway
})
#: Table 6-12: geologic conditions that promote efficient propagation in soil [dB]
EFFICIENT_PROPAGATION = 10.0
#: Table 6-11: track treatments [dB]; only the largest reduction applies
TRACK_TREATMENT_ADJUSTMENT = MappingProxyType({
    "floating_slab": -15.0,
    "ballast_mat": -10.0,
    "high_resilience_fasteners": -5.0,
    "resilient_ties": -10.0,      # resiliently supported ties (low-vibration track)
})
#: built-in metrovib track models -> the FTA treatment they are (None: none of the table's)
TRACK_MODEL_TREATMENTS = MappingProxyType({
    "slab3": None,                # slab track on ordinary rail pads and CA mortar
    "beam": None,                 # a single beam on a Winkler foundation
    "floating_slab": "floating_slab",
    "ballasted": None,            # Zhai's ballasted track, no ballast mat
})

SOURCE = ("FTA Transit Noise and Vibration Impact Assessment Manual, FTA Report No. 0123 (2018), general "
          "vibration assessment: base curves (Table 6-10), speed and track treatments (Table 6-11), structure, "
          "efficient propagation and coupling (Table 6-12), floors and resonances (Table 6-13)")

_RANGE_TEXT = "3.05-91.4 m (10-300 ft)"


def _choice(value, allowed, key):
    if value not in allowed:
        raise CaseError(f"{key}: unknown value {value!r}; allowed: {', '.join(allowed)}", key=key)
    return value


def _scalar_or_array(x):
    return float(x) if np.ndim(x) == 0 else x


def base_curve(distance, curve="rapid_transit", *, extrapolate=False):
    """Base-curve velocity level [VdB re 1 micro-inch/s] at the curve's reference speed (Table 6-10).

    ``L_v = a0 + a1 x + a2 x^2 + a3 x^3`` with ``x = log10(D / 1 ft)``; e.g. rapid transit gives
    81.6 / 77.5 / 73.1 / 67.5 / 60.6 VdB at 10 / 25 / 50 / 100 / 200 ft.

    Parameters
    ----------
    distance : float or array_like
        Distance D from the track [m] (for a subway the slant distance to the tunnel axis), > 0.
    curve : {'rapid_transit', 'locomotive', 'rubber_tyred'}
        Base curve (:data:`BASE_CURVES`).
    extrapolate : bool
        Evaluate the cubic outside the 3.05-91.4 m (10-300 ft) it is fitted for; else a distance
        outside raises.

    Returns
    -------
    float or ndarray
        Level(s) [VdB], shape of ``distance``.

    Raises
    ------
    CaseError
        Unknown curve, a distance not finite and > 0, or outside 3.05-91.4 m without ``extrapolate``.
    """
    a0, a1, a2, a3, _ = BASE_CURVES[_choice(curve, BASE_CURVES, "curve")]
    d = np.asarray(distance, dtype=float)
    if not np.all(np.isfinite(d) & (d > 0)):
        raise CaseError(f"distance: must be finite and > 0 m (got {distance!r})", key="distance")
    lo, hi = BASE_CURVE_RANGE
    out = (d < lo * (1 - 1e-9)) | (d > hi * (1 + 1e-9))
    if not extrapolate and np.any(out):
        raise CaseError(f"distance: {np.atleast_1d(d)[np.atleast_1d(out)][0]:g} m is outside the {_RANGE_TEXT} "
                        f"the FTA base curves are fitted for; pass extrapolate=True to evaluate the cubic there",
                        key="distance")
    x = np.log10(d / FOOT)
    return _scalar_or_array(a0 + x * (a1 + x * (a2 + x * a3)))


def speed_adjustment(speed, curve="rapid_transit"):
    """Speed adjustment ``20 log10(v / v_ref)`` [dB] to a base curve (Table 6-11).

    E.g. 60 / 50 / 40 / 30 / 20 mph on the rapid-transit curve (v_ref = 50 mph):
    +1.6 / 0 / -1.9 / -4.4 / -8.0 dB.

    Parameters
    ----------
    speed : float or array_like
        Train speed v [m/s], > 0.
    curve : {'rapid_transit', 'locomotive', 'rubber_tyred'}
        Base curve whose reference speed v_ref applies (50 mph, 50 mph, 30 mph).

    Returns
    -------
    float or ndarray
        Adjustment(s) [dB], shape of ``speed``.
    """
    v_ref = BASE_CURVES[_choice(curve, BASE_CURVES, "curve")][4]
    v = np.asarray(speed, dtype=float)
    if not np.all(np.isfinite(v) & (v > 0)):
        raise CaseError(f"speed: must be finite and > 0 m/s (got {speed!r})", key="speed")
    return _scalar_or_array(20 * np.log10(v / v_ref))


def track_treatment_for(track_model: str):
    """The FTA track treatment a metrovib track model stands for (:data:`TRACK_MODEL_TREATMENTS`).

    A floating slab model maps to ``floating_slab`` (-15 dB); every other model, built-in or a
    user's, to no treatment of the table.

    Parameters
    ----------
    track_model : str
        Registered track model name (``[track] model``: ``slab3``, ``beam``, ``floating_slab``,
        ``ballasted`` or a user model) [-].

    Returns
    -------
    (str or None, float)
        Treatment name (a key of :data:`TRACK_TREATMENT_ADJUSTMENT`) or None, and its adjustment [dB].
    """
    name = TRACK_MODEL_TREATMENTS.get(str(track_model))
    return (name, TRACK_TREATMENT_ADJUSTMENT[name]) if name is not None else (None, 0.0)


def _track_db(track_treatment):
    """(names, dB) of ``track_treatment``: None, one name or several; the largest reduction applies."""
    if track_treatment is None:
        return None, 0.0
    names = [track_treatment] if isinstance(track_treatment, str) else list(track_treatment)
    if not all(isinstance(n, str) for n in names) or not names:
        raise CaseError(f"track_treatment: give None, a name or a list of names (got {track_treatment!r}); "
                        f"allowed: {', '.join(TRACK_TREATMENT_ADJUSTMENT)}", key="track_treatment")
    for n in names:
        _choice(n, TRACK_TREATMENT_ADJUSTMENT, "track_treatment")
    best = min(names, key=TRACK_TREATMENT_ADJUSTMENT.__getitem__)
    return best, TRACK_TREATMENT_ADJUSTMENT[best]


def slant_distance(dy, dz):
    """Slant distance ``sqrt(dy^2 + dz^2)`` [m] from the tunnel axis to a receiver (FTA: subways).

    Parameters
    ----------
    dy : float or array_like
        Horizontal offset of the receiver from the tunnel axis [m].
    dz : float or array_like
        Height of the receiver above the tunnel axis [m].

    Returns
    -------
    float or ndarray
        [m], the broadcast shape of ``dy`` and ``dz``.
    """
    dy, dz = np.asarray(dy, dtype=float), np.asarray(dz, dtype=float)
    if not (np.all(np.isfinite(dy)) and np.all(np.isfinite(dz))):
        raise CaseError(f"dy, dz: offsets must be finite m (got {dy!r}, {dz!r})", key="dy")
    return _scalar_or_array(np.hypot(dy, dz))


@dataclass(frozen=True, eq=False)
class GeneralAssessment:
    """Result of :func:`general_assessment`: the terms of the FTA general assessment [dB].

    Attributes
    ----------
    base_vdb : float or ndarray
        Base-curve level at the reference speed [VdB re 1 micro-inch/s] (Table 6-10).
    speed_db, structure_db, track_db, propagation_db : float or ndarray
        Speed, structure, track-treatment and efficient-propagation adjustments [dB].
    free_field_vdb : float or ndarray
        Their sum: the ground-surface level near the building [VdB].
    building_db : float
        General-method building adjustment (coupling + floors + 6 dB resonance) [dB]; 0 without a
        building.
    floor_vdb : float or ndarray or None
        ``free_field_vdb + building_db`` [VdB]; None without a building.
    track_treatment : str or None
        The treatment applied (the largest reduction of those given).
    source : str
        Where the values come from (:data:`SOURCE`).
    """

    base_vdb: float | np.ndarray
    speed_db: float | np.ndarray
    structure_db: float
    track_db: float
    propagation_db: float
    free_field_vdb: float | np.ndarray
    building_db: float
    floor_vdb: float | np.ndarray | None
    track_treatment: str | None = None
    source: str = SOURCE


def general_assessment(distance, speed, *, curve="rapid_transit", structure="bored_tunnel_soil",
                       track_treatment: str | Iterable[str] | None = None, efficient_propagation=False,
                       building=None, floors_above_grade=0, extrapolate=False) -> GeneralAssessment:
    """FTA general vibration assessment at a distance from the track (module docstring, Tables 6-10 to 6-13).

    ``free_field = base_curve(D) + speed + structure + track + propagation`` and, in a building,
    ``floor = free_field + coupling + floors + 6 dB``.

    Parameters
    ----------
    distance : float or array_like
        Distance from the track [m] (slant distance for a subway, :func:`slant_distance`).
    speed : float or array_like
        Train speed [m/s] (broadcast with ``distance``).
    curve : {'rapid_transit', 'locomotive', 'rubber_tyred'}
        Base curve (:data:`BASE_CURVES`).
    structure : str
        Transit structure (:data:`STRUCTURE_ADJUSTMENT`) [-].
    track_treatment : str, sequence of str or None
        Track treatment(s) (:data:`TRACK_TREATMENT_ADJUSTMENT`, e.g. from :func:`track_treatment_for`);
        of several, only the largest reduction applies [-].
    efficient_propagation : bool
        Add +10 dB for geologic conditions that promote efficient propagation in soil.
    building : str, optional
        Building / foundation type (:data:`metrovib.ground.buildings.BUILDINGS`); None: free field only.
    floors_above_grade : int
        Receiver floor (0 = ground floor) [-], 0..10; needs ``building``.
    extrapolate : bool
        As in :func:`base_curve` (distances outside 3.05-91.4 m).

    Returns
    -------
    GeneralAssessment
    """
    s = STRUCTURE_ADJUSTMENT[_choice(structure, STRUCTURE_ADJUSTMENT, "structure")]
    treatment, t = _track_db(track_treatment)
    if not isinstance(efficient_propagation, (bool, np.bool_)):
        raise CaseError(f"efficient_propagation: must be true or false (got {efficient_propagation!r})",
                        key="efficient_propagation")
    p = EFFICIENT_PROPAGATION if efficient_propagation else 0.0
    base = base_curve(distance, curve, extrapolate=extrapolate)
    v = speed_adjustment(speed, curve)
    free = _scalar_or_array(np.add(np.add(base, v), s + t + p))
    if building is None:
        if floors_above_grade != 0:
            raise CaseError(f"floors_above_grade: {floors_above_grade!r} needs a building type; allowed: the "
                            "building types of metrovib.ground.buildings.BUILDINGS", key="floors_above_grade")
        b, floor = 0.0, None
    else:
        b = float(building_adjustment(building, [1.0], method="general",
                                      floors_above_grade=floors_above_grade).total[0])
        floor = _scalar_or_array(np.add(free, b))
    return GeneralAssessment(base, v, s, t, p, free, b, floor, treatment)
