"""CNOSSOS-EU rail and wheel roughness: one-third-octave band levels by wavelength, with their source.

Source
------
Commission Directive (EU) 2015/996 (CNOSSOS-EU), Appendix G, as amended by (EU) 2021/1226: rail
roughness and wheel roughness, 35 one-third-octave
wavelength bands from 2000 mm down to 0.8 mm, levels ``L = 20 lg(r_rms,band / 1 um)`` [dB re 1 um].

The numbers below are read from the CNOSSOS-EU railway tables as shipped by the open-source
noise-mapping project NoiseModelling (Université Gustave Eiffel), file ``RailwayCnossosEU_2020.json``
(``noisemodelling-emission/src/main/resources/org/noise_planet/noisemodelling/emission/railway/``),
sections ``Track.RailRoughness`` (rows "EN ISO 3095 2013", "Average network") and
``Vehicle.WheelRoughness`` (rows "cast iron tread", "composite", "disc brake"); the file labels the
rows' reference "IMAGINE". A secondary source that reproduces the Directive's table: re-check
against the printed Appendix G where it can be reached.

- Rail rows: as in the file (0.1 dB).
- Wheel rows: **rounded to 0.1 dB** here; the file holds more digits (e.g. cast iron 2.1685 dB at
  2000-200 mm), so each value is within 0.05 dB of it.

Condition adjustments for ``offset_db`` (FTA, *Transit Noise and Vibration Impact Assessment
Manual*, FTA Report 0123, 2018, Table 6-11, as reproduced in a secondary source): worn or corrugated
track +10 dB; worn wheels or wheel flats +10 dB (:data:`FTA_CONDITION_DB`). They are vibration-level
adjustments of the FTA general assessment; applying them to roughness band levels assumes the
response is linear in the roughness (as the model is, while the wheels keep contact).
"""

from __future__ import annotations

import numpy as np

__all__ = ["CNOSSOS_WAVELENGTHS_MM", "CNOSSOS_WAVELENGTHS", "RAIL_ROUGHNESS_DB", "WHEEL_ROUGHNESS_DB",
           "WAVELENGTH_RANGE", "FTA_CONDITION_DB", "SOURCE", "rail_table", "wheel_table",
           "range_problem"]

#: band-centre wavelengths [mm] of the CNOSSOS-EU roughness tables (nominal one-third-octave values)
CNOSSOS_WAVELENGTHS_MM = (2000.0, 1600.0, 1250.0, 1000.0, 800.0, 630.0, 500.0, 400.0, 315.0, 250.0, 200.0,
                          160.0, 125.0, 100.0, 80.0, 63.0, 50.0, 40.0, 31.5, 25.0, 20.0, 16.0, 12.5, 10.0, 8.0,
                          6.3, 5.0, 4.0, 3.15, 2.5, 2.0, 1.6, 1.25, 1.0, 0.8)
#: the same [m], longest first
CNOSSOS_WAVELENGTHS = tuple(w / 1000.0 for w in CNOSSOS_WAVELENGTHS_MM)
#: (shortest, longest) band-centre wavelength of the tables [m]: the range in which a table decides
WAVELENGTH_RANGE = (CNOSSOS_WAVELENGTHS[-1], CNOSSOS_WAVELENGTHS[0])

#: rail roughness [dB re 1 um] per band, 2000 mm -> 0.8 mm (CNOSSOS-EU Appendix G, rail rows)
RAIL_ROUGHNESS_DB = {
    # "EN ISO 3095:2013": well maintained and very smooth (the ISO 3095 limit of a test track)
    "iso3095_limit": (17.1, 17.1, 17.1, 17.1, 17.1, 17.1, 17.1, 17.1, 15.0, 13.0, 11.0, 9.0, 7.0, 4.9, 2.9, 0.9,
                      -1.1, -3.2, -5.0, -5.6, -6.2, -6.8, -7.4, -8.0, -8.6, -9.2, -9.8, -10.4, -11.0, -11.6,
                      -12.2, -12.8, -13.4, -14.0, -14.0),
    # "Average network": normally maintained, smooth
    "cnossos_average_network": (35.0, 31.0, 28.0, 25.0, 23.0, 20.0, 17.0, 13.5, 10.5, 9.0, 6.5, 5.5, 5.0, 3.5, 2.0,
                                0.1, -0.2, -0.3, -0.8, -3.0, -5.0, -7.0, -8.0, -9.0, -10.0, -12.0, -13.0, -14.0,
                                -15.0, -16.0, -17.0, -18.0, -19.0, -19.0, -19.0),
}

#: wheel roughness [dB re 1 um] per band by braking type, 2000 mm -> 0.8 mm (rounded to 0.1 dB)
WHEEL_ROUGHNESS_DB = {
    "cast_iron": (2.2, 2.2, 2.2, 2.2, 2.2, 2.2, 2.2, 2.2, 2.2, 2.2, 2.2, 2.4, 0.6, 2.6, 5.8, 8.8, 11.1, 11.0, 9.8,
                  7.5, 5.1, 3.0, 1.3, 0.2, -0.7, -1.2, -1.0, 0.3, 0.2, 1.3, 3.1, 3.1, 3.1, 3.1, 3.1),
    "composite": (-4.0, -4.0, -4.0, -4.0, -4.0, -4.0, -4.0, -4.0, -4.0, -4.0, -4.0, -4.0, -4.0, -4.0, -4.3, -4.6,
                  -4.9, -5.2, -6.3, -6.8, -7.2, -7.3, -7.3, -7.1, -6.9, -6.7, -6.0, -3.7, -2.4, -2.6, -2.5, -2.5,
                  -2.5, -2.5, -2.5),
    "disc": (-5.9, -5.9, -5.9, -5.9, -5.9, -5.9, -5.9, -5.9, -5.9, 2.3, 2.8, 2.6, 1.2, 2.1, 0.9, -0.3, -1.6, -2.9,
             -4.9, -7.0, -8.6, -9.3, -9.5, -10.1, -10.3, -10.3, -10.8, -10.9, -9.5, -9.5, -9.5, -9.5, -9.5, -9.5,
             -9.5),
}

#: FTA 2018 Table 6-11 condition adjustments [dB], guidance for ``offset_db``
FTA_CONDITION_DB = {"worn or corrugated track": 10.0, "worn wheels or wheel flats": 10.0}

#: how a case or a report cites the tables
SOURCE = ("CNOSSOS-EU, Commission Directive (EU) 2015/996, Appendix G (amended by (EU) 2021/1226), "
          "as shipped by NoiseModelling in RailwayCnossosEU_2020.json")


def _table(rows: dict, name: str, kind: str):
    if name not in rows:
        raise ValueError(f"spectrum: {name!r} is not a CNOSSOS-EU {kind} roughness row; allowed: "
                         + ", ".join(repr(k) for k in rows))
    lam = np.array(CNOSSOS_WAVELENGTHS[::-1])
    return lam, np.array(rows[name][::-1], dtype=float)


def rail_table(name: str):
    """(band-centre wavelengths [m] increasing, levels [dB re 1 um]) of a rail row of :data:`RAIL_ROUGHNESS_DB`."""
    return _table(RAIL_ROUGHNESS_DB, name, "rail")


def wheel_table(name: str):
    """(band-centre wavelengths [m] increasing, levels [dB re 1 um]) of a wheel row of :data:`WHEEL_ROUGHNESS_DB`."""
    return _table(WHEEL_ROUGHNESS_DB, name, "wheel")


def range_problem(wavelength_min: float, wavelength_max: float, fra_hint: str) -> str | None:
    """The ``@key: message`` of a band that leaves :data:`WAVELENGTH_RANGE`, or None when it is inside.

    Parameters
    ----------
    wavelength_min, wavelength_max : float
        Requested shortest and longest wavelength [m].
    fra_hint : str
        Where a case puts wavelengths >= 1.524 m instead (e.g. "fra_grade, or a second [[irregularity]]").
    """
    lo, hi = WAVELENGTH_RANGE
    tol = 1e-9
    allowed = f"the CNOSSOS-EU table covers band centres {lo:g}-{hi:g} m, and a slope beyond it would be a guess"
    if wavelength_min < lo * (1 - tol):
        return (f"@wavelength_min: {wavelength_min:g} m is outside the table; allowed: {lo:g} <= wavelength_min "
                f"<= {hi:g} m ({allowed})")
    if wavelength_max > hi * (1 + tol):
        return (f"@wavelength_max: {wavelength_max:g} m is outside the table; allowed: {lo:g} <= wavelength_max "
                f"<= {hi:g} m ({allowed}); wavelengths >= 1.524 m are the FRA profile's: {fra_hint}")
    return None
