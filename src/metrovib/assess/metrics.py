"""Scalar metrics of one run: contact-force statistics, probe peaks and whole-record levels.

:func:`case_metrics` turns a :class:`~metrovib.results.Result` into a flat dict of numbers (the
sweep summary columns of ``docs/case-format.md`` and more, see :data:`METRIC_DOCS`). The
whole-record levels the report and the sweep summaries share (:func:`record_band_levels`,
:func:`record_vlz`, :func:`record_fta_level`) live in :mod:`metrovib.assess.record_levels`; the
probe FTA levels are band-limited to the case's ``[assessment] vibration_bands``.
"""

from __future__ import annotations

import re
from typing import Sequence

import numpy as np

from .record_levels import (FMAX, FMIN, case_assessment, record_band_levels, record_fta_level,  # noqa: F401
                            record_vlz, vlz_from_bands)
from .spectra import sampling_rate
from .weighting import vlz_max

__all__ = ["case_metrics", "record_band_levels", "record_vlz", "vlz_from_bands", "metric_units",
           "CONTACT_PERCENTILES", "METRIC_DOCS", "FMIN", "FMAX"]

#: Percentiles [%] of the contact force over all wheels and kept steps, one column each.
CONTACT_PERCENTILES = (1.0, 5.0, 50.0, 95.0, 99.0)

#: name (``{i}`` = probe index) -> (units, meaning).
METRIC_DOCS = {
    "contact_force_max": ("N", "largest wheel-rail force, all wheels, all steps"),
    "contact_force_min": ("N", "smallest wheel-rail force, all wheels, all steps (0: lift-off)"),
    "contact_force_mean": ("N", "mean wheel-rail force over wheels and kept steps"),
    "contact_force_std": ("N", "standard deviation (ddof 0) over wheels and kept steps"),
    "contact_force_rms": ("N", "root mean square over wheels and kept steps"),
    "contact_force_p{q}": ("N", "q-th percentile over wheels and kept steps"),
    "contact_force_static": ("N", "mean static wheel load"),
    "load_reduction_max": ("1", "largest wheel-load reduction (static - min) / static"),
    "liftoff_fraction": ("1", "share of wheel-steps without contact"),
    "n_steps": ("1", "time steps of the run"),
    "probe{i}_displacement_absmax": ("m", "largest |displacement| of probe i"),
    "probe{i}_velocity_absmax": ("m/s", "largest |velocity| of probe i"),
    "probe{i}_acceleration_absmax": ("m/s^2", "largest |acceleration| of probe i"),
    "probe{i}_acceleration_rms": ("m/s^2", "RMS acceleration of probe i over the record"),
    "probe{i}_vlz_db": ("dB", "VLz re 1e-6 m/s^2 of the whole record (GB 10071 Z weights, 1-80 Hz), "
                              "as in the HTML report: a record shorter than 4.33 s is zero-padded "
                              "and its band mean squares rescaled to its duration"),
    "probe{i}_vlz_max_db": ("dB", "VLz,max re 1e-6 m/s^2 (GB 10071, 1 s linear); NaN if the record "
                                  "is shorter than 4.33 s (the 1 Hz band; see probe{i}_vlz_db)"),
    "probe{i}_fta_vdb": ("VdB", "FTA max velocity level re 1e-6 in/s (1 s) over the [assessment] vibration bands "
                                "(default 4-80 Hz); NaN if shorter than 1 s"),
    "receiver_{name}_fta_vdb": ("VdB", "FTA level of the free field at the receiver (receiver_fta_vdb)"),
    "receiver_{name}_floor_fta_vdb": ("VdB", "FTA level on the floor of the receiver's building (floor_fta_vdb)"),
    "receiver_{name}_floor_vdb_max": ("VdB", "highest one-third-octave floor level of the vibration bands "
                                             "(floor_vdb_max)"),
    "receiver_{name}_floor_vlz_db": ("dB", "GB 10070 VLz re 1e-6 m/s^2 on the floor, whole record (floor_vlz_db)"),
    "receiver_{name}_floor_gbn_dba": ("dBA", "ground-borne noise in the receiver's room, maximum 1 s running "
                                             "A-weighted level (floor_gbn_dba; NaN without a building)"),
}
_RECEIVER_METRICS = ("fta_vdb", "floor_fta_vdb", "floor_vdb_max", "floor_vlz_db", "floor_gbn_dba")


def case_metrics(result, contact_percentiles: Sequence[float] = CONTACT_PERCENTILES) -> dict:
    """Summary metrics of one run (:data:`METRIC_DOCS`), plain floats keyed by column name.

    ``contact_force_max``/``_min`` come from the solver counters (every step, also when the
    output is decimated); the other contact statistics are over the kept steps. Vibration levels
    that need a longer record than the run gives are NaN.
    """
    p = np.asarray(result["contact_force"], dtype=float)
    c = result.counters
    m: dict[str, float] = {}
    m["contact_force_max"] = float(c.get("contact_force_max", np.max(p) if p.size else np.nan))
    m["contact_force_min"] = float(c.get("contact_force_min", np.min(p) if p.size else np.nan))
    m["contact_force_mean"] = float(np.mean(p)) if p.size else np.nan
    m["contact_force_std"] = float(np.std(p)) if p.size else np.nan
    m["contact_force_rms"] = float(np.sqrt(np.mean(p ** 2))) if p.size else np.nan
    for q in contact_percentiles:
        m[f"contact_force_p{q:g}"] = float(np.percentile(p, q)) if p.size else np.nan
    static = float(c.get("static_contact_force", np.nan))
    m["contact_force_static"] = static
    m["load_reduction_max"] = (static - m["contact_force_min"]) / static if static > 0 else np.nan
    m["liftoff_fraction"] = float(c.get("liftoff_fraction", np.mean(p <= 0) if p.size else np.nan))
    m["n_steps"] = float(c.get("n_steps", len(result.time) - 1))
    m.update(_probe_metrics(result))
    m.update(_receiver_metrics(result))
    return m


def _receiver_metrics(result) -> dict:
    """Levels of each receiver of a run with receivers (:mod:`metrovib.propagation`), else none."""
    if "floor_fta_vdb" not in result.series:
        return {}
    out = {}
    for i, name in enumerate(result.coords["receiver"]):
        for k in _RECEIVER_METRICS:
            var = "receiver_fta_vdb" if k == "fta_vdb" else k
            if var in result.series:           # floor_gbn_dba: not in the results of earlier releases
                out[f"receiver_{name}_{k}"] = float(result[var][i])
    return out


def _probe_metrics(result) -> dict:
    t = np.asarray(result.time, dtype=float)
    fs = sampling_rate(t) if t.size > 1 else np.nan
    edges = case_assessment(getattr(result, "case_toml", "")).edges("vibration")
    out = {}
    for i in range(len(result.probe_x)):
        d, v, a = (np.asarray(result[k][:, i], dtype=float) for k in ("displacement", "velocity", "acceleration"))
        out[f"probe{i}_displacement_absmax"] = float(np.max(np.abs(d)))
        out[f"probe{i}_velocity_absmax"] = float(np.max(np.abs(v)))
        out[f"probe{i}_acceleration_absmax"] = float(np.max(np.abs(a)))
        out[f"probe{i}_acceleration_rms"] = float(np.sqrt(np.mean(a ** 2)))
        out[f"probe{i}_vlz_db"] = _or_nan(lambda: record_vlz(a, fs))
        out[f"probe{i}_vlz_max_db"] = _or_nan(lambda: vlz_max(a, fs)[0])
        out[f"probe{i}_fta_vdb"] = _or_nan(lambda: record_fta_level(a, fs, acceleration=True, edges=edges))
    return out


def _or_nan(f) -> float:
    """``f()``, or NaN when the record does not allow it (spectra raise ValueError)."""
    try:
        return float(f())
    except ValueError:
        return float("nan")


def metric_units(name: str) -> tuple:
    """(units, long name) of a metric column, or of a statistic ``{metric}_{mean|std|...}``."""
    pattern = re.sub(r"probe(\d+)_", "probe{i}_", name)
    pattern = re.sub(r"^contact_force_p[\d.]+$", "contact_force_p{q}", pattern)
    pattern = re.sub(r"^receiver_.+?_(floor_fta_vdb|floor_vdb_max|floor_vlz_db|floor_gbn_dba|fta_vdb)$",
                     r"receiver_{name}_\1",
                     pattern)
    if pattern in METRIC_DOCS:
        return METRIC_DOCS[pattern]
    base, _, stat = name.rpartition("_")
    if base and base != name:
        units, long = metric_units(base)
        return units, f"{stat} over the seeds of: {long}" if long else ""
    return "", ""

