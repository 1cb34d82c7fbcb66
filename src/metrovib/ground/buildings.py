"""Building adjustments of the FTA method: from the free-field velocity to the floor of a building
(and :func:`velocity_levels`, dB re 1 m/s to VdB and dB re 1e-8 m/s).

Two methods, chosen per receiver (``building_method``):

``"general"``
    Broadband single numbers, applied alike to every band: the coupling loss to the foundation
    by building / foundation type, -2 dB per floor for floors 1-5 above grade and -1 dB per floor
    for floors 6-10, and +6 dB for the resonances of floors, walls and ceilings. The values are
    those commonly quoted from the adjustment table of the FTA general vibration assessment
    (U.S. Federal Transit Administration, *Transit Noise and Vibration Impact Assessment Manual*,
    FTA Report No. 0123, September 2018; the 2006 manual's Table 10-1); they were not re-read
    from the manual for this code.
``"detailed"``
    Per one-third-octave band: the coupling-loss ("foundation response") curves of the FTA
    detailed assessment, which trace to Nelson, P. M. (ed.), *Transportation Noise Reference
    Book*, Butterworths, 1987 and Nelson & Saurenman 1983 (UMTA-MA-06-0049-83-4), 5-315 Hz (the
    values below 16 Hz extrapolated by the tabulator), with the same floor-to-floor attenuation
    and, instead of the flat +6 dB, a per-band floor amplification (ANC 2001, Association of
    Noise Consultants, *Measurement and Assessment of Groundborne Noise & Vibration*): a typical
    amplification of a suspended floor, +9 to +11 dB up to 80 Hz and 0 dB from 100 Hz. The band
    values are as tabulated there, not re-read from the sources for this code.

Band rule of the detailed tables: the values belong to one-third-octave bands. A frequency takes
the value of the base-10 band that contains it (IEC 61260-1 edges ``f_c 10^(+-1/20)``, so the
nominal and the exact centre of a band both select it); below the 5 Hz band the 5 Hz value is
held, above the 315 Hz band the 315 Hz value (no interpolation between bands, no extrapolation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import CaseError

__all__ = ["BUILDINGS", "BUILDING_METHODS", "DETAILED_COUPLING_LOSS", "DETAILED_FLOOR_AMPLIFICATION",
           "DETAILED_BANDS", "FLOOR_RESONANCE", "SOURCES", "BuildingAdjustment", "building_adjustment",
           "band_values", "velocity_levels", "V_REF_VDB", "V_REF_SI"]

#: general method: coupling to the building foundation [dB] (module docstring)
BUILDINGS = {
    "wood_frame_house": -5.0,
    "1-2_story_commercial": -7.0,
    "2-4_story_masonry": -10.0,
    "large_masonry_on_piles": -10.0,
    "large_masonry_on_spread_footings": -13.0,
    "foundation_in_rock": 0.0,
}
FLOOR_RESONANCE = 6.0            # general method: resonances of floors, walls, ceilings [dB]

#: nominal centres [Hz] of the detailed tables' bands (base-10 band numbers 7..25)
DETAILED_BANDS = (5.0, 6.3, 8.0, 10.0, 12.5, 16.0, 20.0, 25.0, 31.5, 40.0, 50.0, 63.0, 80.0, 100.0,
                  125.0, 160.0, 200.0, 250.0, 315.0)
_K0 = 7                          # base-10 band number of 5 Hz: f_c = 10^(k/10)

#: detailed method: coupling loss per band [dB] (a loss: applied as a negative adjustment)
DETAILED_COUPLING_LOSS = {
    "wood_frame_house": (3, 3, 4, 4, 5, 5, 6, 6, 6, 6, 6, 6, 6, 5, 5, 5, 4, 4, 4),
    "1-2_story_commercial": (4, 5, 5, 6, 7, 8, 8, 9, 9, 9, 9, 9, 9, 8, 8, 8, 7, 6, 5),
    "2-4_story_masonry": (5, 6, 6, 7, 9, 11, 11, 12, 13, 13, 13, 13, 13, 12, 12, 11, 10, 9, 8),
    "large_masonry_on_piles": (6, 6, 6, 6, 7, 7, 7, 8, 9, 10, 11, 12, 13, 13, 14, 14, 15, 15, 15),
    "large_masonry_on_spread_footings": (11, 11, 11, 11, 12, 13, 14, 14, 15, 15, 15, 15, 14, 14, 14, 14, 13, 12,
                                         11),
    "foundation_in_rock": (0,) * 19,
}
#: detailed method: amplification of a suspended floor per band [dB]
DETAILED_FLOOR_AMPLIFICATION = (10, 10, 10, 10, 10, 10, 10, 11, 11, 11, 10, 9, 9, 0, 0, 0, 0, 0, 0)

BUILDING_METHODS = ("general", "detailed")

V_REF_VDB = 25.4e-9      # 1 micro-inch/s in m/s (FTA VdB reference)
V_REF_SI = 1e-8          # m/s (ISO 1683 reference of vibration velocity)

#: method -> where its values come from (written to the result attributes and the report)
SOURCES = {
    "general": "FTA Transit Noise and Vibration Impact Assessment Manual, FTA Report No. 0123 (2018), "
               "general vibration assessment adjustment factors (the values commonly quoted from that "
               "table): flat coupling loss by building type, -2 dB/floor (1-5), -1 dB/floor (6-10), "
               "+6 dB floor/wall resonance",
    "detailed": "FTA 2018 detailed assessment foundation-response (coupling-loss) curves, after Nelson (ed.), "
                "Transportation Noise Reference Book, Butterworths 1987, and Nelson & Saurenman 1983 "
                "(UMTA-MA-06-0049-83-4), 5-315 Hz (below 16 Hz extrapolated by the tabulator); floor "
                "amplification per band after ANC 2001, Measurement and Assessment of Groundborne Noise & "
                "Vibration (a typical suspended floor); -2 dB/floor (1-5), -1 dB/floor (6-10); bands outside "
                "5-315 Hz hold the end values",
}


def band_values(table, freqs):
    """Values of a per-band table of the detailed method at frequencies (module docstring rule).

    Parameters
    ----------
    table : sequence of float, length 19
        Values [dB] in the bands :data:`DETAILED_BANDS` (5-315 Hz).
    freqs : array_like
        Frequencies [Hz], > 0.

    Returns
    -------
    ndarray, shape of ``freqs``
        The value of the band containing each frequency [dB]; the end values outside 5-315 Hz.
    """
    t = np.asarray(table, dtype=float)
    k = np.round(10 * np.log10(np.asarray(freqs, dtype=float))).astype(int) - _K0
    return t[np.clip(k, 0, t.size - 1)]


def velocity_levels(level_re_1ms):
    """Velocity level in dB re 1 m/s to (VdB re 1 micro-inch/s, dB re 1e-8 m/s).

    Parameters
    ----------
    level_re_1ms : array_like
        Velocity level(s) [dB re 1 m/s].

    Returns
    -------
    vdb, level_si : ndarray
        The same levels [VdB re 1 micro-inch/s] and [dB re 1e-8 m/s].
    """
    L = np.asarray(level_re_1ms, dtype=float)
    return L - 20 * np.log10(V_REF_VDB), L - 20 * np.log10(V_REF_SI)


def _floor_attenuation(floors):
    """-2 dB per floor for floors 1-5 above grade, -1 dB per floor for floors 6-10."""
    f = int(floors)
    return -2.0 * min(f, 5) - 1.0 * max(0, min(f, 10) - 5)


@dataclass(frozen=True)
class BuildingAdjustment:
    """Building adjustment C_build per band [dB]: coupling loss + floor attenuation + amplification.

    Attributes
    ----------
    name : str
        Building / foundation type (a key of :data:`BUILDINGS`).
    bands : ndarray, shape (n_bands,)
        [Hz].
    coupling, floor_attenuation, amplification, total : ndarray, shape (n_bands,)
        [dB]; flat for the general method, per band for the detailed one.
    method : str
        ``"general"`` or ``"detailed"``.
    source : str
        Where the values come from (:data:`SOURCES`).
    """

    name: str
    bands: np.ndarray
    coupling: np.ndarray
    floor_attenuation: np.ndarray
    amplification: np.ndarray
    total: np.ndarray
    method: str = "general"
    source: str = SOURCES["general"]

    def floor_levels(self, ground_velocity_rms):
        """Floor velocity levels from the free-field band rms velocity.

        Parameters
        ----------
        ground_velocity_rms : array_like, shape (n_bands,)
            Free-field band rms velocity [m/s].

        Returns
        -------
        (VdB re 1 micro-inch/s, dB re 1e-8 m/s), each shape (n_bands,).
        """
        v = np.asarray(ground_velocity_rms, dtype=float)
        with np.errstate(divide="ignore"):
            L = 20 * np.log10(v) + self.total
        return velocity_levels(L)


def building_adjustment(name, bands, *, floors_above_grade=0, resonance=True, method="general"):
    """FTA building adjustment by building / foundation type (module docstring: methods, sources).

    Parameters
    ----------
    name : str
        One of :data:`BUILDINGS`.
    bands : array_like, shape (n_bands,)
        Centre frequencies [Hz] (any frequencies for the detailed method: the band rule applies).
    floors_above_grade : int
        Receiver floor (0 = ground floor) [-].
    resonance : bool
        Include the floor amplification (+6 dB flat, or the detailed per-band values).
    method : {'general', 'detailed'}
        Broadband FTA values, or the per-band detailed-assessment curves.

    Returns
    -------
    BuildingAdjustment

    Raises
    ------
    CaseError
        Unknown building type or method, or a floor outside 0..10 (naming the allowed values).
    """
    if name not in BUILDINGS:
        raise CaseError(f"building: unknown type {name!r}; allowed: {', '.join(BUILDINGS)}", key="building")
    if method not in BUILDING_METHODS:
        raise CaseError(f"building_method: unknown method {method!r}; allowed: {', '.join(BUILDING_METHODS)}",
                        key="building_method")
    if not (isinstance(floors_above_grade, int) and 0 <= floors_above_grade <= 10):
        raise CaseError(f"floors_above_grade: must be an integer 0..10 (got {floors_above_grade!r})",
                        key="floors_above_grade")
    bands = np.asarray(bands, dtype=float)
    one = np.ones_like(bands)
    fl = _floor_attenuation(floors_above_grade) * one
    if method == "general":
        c = BUILDINGS[name] * one
        amp = (FLOOR_RESONANCE if resonance else 0.0) * one
    else:
        c = -band_values(DETAILED_COUPLING_LOSS[name], bands)
        amp = band_values(DETAILED_FLOOR_AMPLIFICATION, bands) if resonance else 0.0 * one
    return BuildingAdjustment(name, bands, c, fl, amp, c + fl + amp, method, SOURCES[method])
