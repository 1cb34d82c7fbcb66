"""Criteria at the receivers: the limits a level is judged against, built in or the user's own.

A criterion names the receiver quantity it judges (:data:`QUANTITIES`: an overall level such as
``floor_fta_vdb`` or ``floor_gbn_dba``, or a per-band level such as ``floor_vdb``), its limit (a
number, or a table of limits by nominal band centre for a per-band quantity), optionally the period
(day / night) it applies to and the receivers or building types it applies to, and always its
source. ``[[criteria]]`` in a case (or in a ground file for ``metrovib propagate``) enters a local
limit the package does not ship, for instance a project's specification or India's RDSO *Metro Rail
Transit System - Guidelines for Noise and Vibrations* (2015), whose tables are not reproduced here::

    [[criteria]]
    name = "project spec, residences at night"
    quantity = "floor_fta_vdb"
    limit = 70.0
    period = "night"
    buildings = ["2-4_story_masonry"]
    source = "project noise and vibration specification, rev. B, clause 4.2"

The built-in tables (:func:`builtin_criteria`: FTA ground-borne vibration and noise, GB 10070) are
instances of the same class. :func:`evaluate` gives one :class:`Verdict` per criterion and receiver
it applies to: the level, the limit, the margin (limit - level, positive when met) and, for a
per-band criterion, the governing band (the smallest margin).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from ..case.params import Params
from .noise import FTA_NOISE_CRITERIA_DBA
from .weighting import FTA_CRITERIA_VDB, GB10070_LIMITS_DB

__all__ = ["QUANTITIES", "CriterionParams", "Verdict", "builtin_criteria", "evaluate", "FTA_SOURCE", "GB_SOURCE"]

#: quantity -> (units, "overall" or "band", what it is)
QUANTITIES = {
    "floor_fta_vdb": ("VdB", "overall", "FTA level on the floor (max 1 s running rms, vibration bands)"),
    "receiver_fta_vdb": ("VdB", "overall", "FTA level of the free field"),
    "floor_vdb": ("VdB", "band", "one-third-octave floor velocity level"),
    "floor_vlz_db": ("dB", "overall", "GB 10070 VLz on the floor"),
    "floor_gbn_dba": ("dBA", "overall", "ground-borne noise, max 1 s running A-weighted level"),
    "floor_gbn_fta_dba": ("dBA", "overall", "ground-borne noise by FTA's conversion"),
    "floor_noise_db": ("dB", "band", "one-third-octave unweighted ground-borne noise"),
}

FTA_SOURCE = "FTA Transit Noise and Vibration Impact Assessment Manual, FTA Report No. 0123 (2018), Tables 6-3, 6-4"
GB_SOURCE = "GB 10070-88, Standard of environmental vibration in urban area"


class CriterionParams(Params):
    """A limit for a receiver quantity (``[[criteria]]``)."""

    name: str = Field(description="label of the criterion (unique)")
    quantity: Literal[tuple(QUANTITIES)] = Field(description="receiver quantity judged; allowed: "
                                                             + ", ".join(QUANTITIES))
    limit: float | dict[str, float] = Field(
        description="limit in the quantity's units; for a per-band quantity a number (every band) or a table "
                    "of limits by nominal band centre [Hz], e.g. { \"31.5\" = 60.0, \"40\" = 58.0 }")
    period: Literal["day", "night"] | None = Field(None, description="period the limit applies to (a label)")
    receivers: list[str] | None = Field(None, description="receivers it applies to (default all with the quantity)")
    buildings: list[str] | None = Field(None, description="building types it applies to (default all)")
    source: str = Field(description="where the limit comes from (a standard, a specification, a clause)")

    @model_validator(mode="after")
    def _checks(self):
        if not self.source.strip():
            raise ValueError("@source: say where the limit comes from (a standard, a specification, a clause)")
        if isinstance(self.limit, dict):
            if QUANTITIES[self.quantity][1] != "band":
                raise ValueError(f"@limit: a table of band limits needs a per-band quantity (floor_vdb, "
                                 f"floor_noise_db); {self.quantity} is an overall level: give a number")
            for k, v in self.limit.items():
                try:
                    f = float(k)
                except ValueError:
                    raise ValueError(f"@limit: band {k!r} is not a nominal band centre in Hz (e.g. \"31.5\")") from None
                if not (f > 0 and np.isfinite(v)):
                    raise ValueError(f"@limit: band {k!r}: need a centre > 0 Hz and a finite limit (got {v!r})")
        elif not np.isfinite(self.limit):
            raise ValueError(f"@limit: must be finite (got {self.limit!r})")
        return self

    def applies_to(self, receiver: str, building: str) -> bool:
        """Whether the criterion judges this receiver (name) with this building type ('' for none)."""
        return ((self.receivers is None or receiver in self.receivers)
                and (self.buildings is None or building in self.buildings))


@dataclass(frozen=True)
class Verdict:
    """A criterion applied to one receiver: ``margin = limit - level`` [dB], met when >= 0."""

    criterion: str
    receiver: str
    quantity: str
    level: float
    limit: float
    margin: float
    meets: bool
    band: float | None
    period: str | None
    source: str


def builtin_criteria() -> tuple[CriterionParams, ...]:
    """The shipped criteria as :class:`CriterionParams`: FTA ground-borne vibration on the floor
    (categories 1-3; frequent, occasional, infrequent events), FTA ground-borne noise (categories 2-3
    and the special buildings) and GB 10070 VLz by zone, day and night."""
    out = []
    for cat, levels in FTA_CRITERIA_VDB.items():
        for events, limit in levels.items():
            out.append(CriterionParams(name=f"FTA vibration category {cat}, {events}", quantity="floor_fta_vdb",
                                       limit=limit, source=FTA_SOURCE))
    for use, levels in FTA_NOISE_CRITERIA_DBA.items():
        for events, limit in levels.items():
            if limit is not None:
                label = f"category {use}" if isinstance(use, int) else use.replace("_", " ")
                out.append(CriterionParams(name=f"FTA noise {label}, {events}", quantity="floor_gbn_dba",
                                           limit=limit, source=FTA_SOURCE))
    for zone, (day, night) in GB10070_LIMITS_DB.items():
        for period, limit in (("day", day), ("night", night)):
            out.append(CriterionParams(name=f"GB 10070 {zone.replace('_', ' ')}, {period}", quantity="floor_vlz_db",
                                       limit=limit, period=period, source=GB_SOURCE))
    return tuple(out)


def evaluate(criteria, levels, receivers, buildings, bands=None) -> list[Verdict]:
    """Apply criteria to the receivers of a result.

    Parameters
    ----------
    criteria : sequence of CriterionParams
        The criteria (a case's ``[[criteria]]``, :func:`builtin_criteria`, or both).
    levels : mapping
        Receiver quantities by name (a :class:`~metrovib.results.result.Result`'s series or a result
        Dataset): overall ones of shape (R,), per-band ones (n_band, R).
    receivers : sequence of str
        Receiver names, in the order of the levels' receiver axis.
    buildings : sequence of str
        Their building types ('' for none).
    bands : array_like, optional
        Nominal band centres [Hz] of the per-band quantities.

    Returns
    -------
    list of Verdict
        One per criterion and receiver it applies to whose level is finite (a receiver without a
        building has no floor noise: no verdict).
    """
    out = []
    nominal = None if bands is None else _nominal(bands)
    for c in criteria:
        if c.quantity not in levels:
            continue
        values = np.asarray(levels[c.quantity], dtype=float)
        for i, (name, building) in enumerate(zip(receivers, buildings)):
            if not c.applies_to(name, building):
                continue
            if QUANTITIES[c.quantity][1] == "overall":
                level, limit, band = float(values[i]), float(c.limit), None
            else:
                if nominal is None:
                    raise ValueError(f"criteria: {c.name!r} judges the per-band {c.quantity}; give the bands")
                table = {f"{float(k):g}": v for k, v in c.limit.items()} if isinstance(c.limit, dict) else None
                lim = (np.full(nominal.size, float(c.limit)) if table is None else
                       np.array([table.get(f"{f:g}", np.nan) for f in nominal]))
                margin = lim - values[:, i]
                if not np.any(np.isfinite(margin)):
                    continue
                k = int(np.nanargmin(margin))
                level, limit, band = float(values[k, i]), float(lim[k]), float(nominal[k])
            if not np.isfinite(level):
                continue
            out.append(Verdict(c.name, name, c.quantity, level, limit, limit - level, level <= limit, band,
                               c.period, c.source))
    return out


def _nominal(bands) -> np.ndarray:
    """Nominal one-third-octave centres [Hz] of exact or nominal ones (base-10 band numbers)."""
    from .bands import third_octave_centres

    f = np.asarray(bands, dtype=float)
    k = np.round(10 * np.log10(f)).astype(int)
    nominal, _ = third_octave_centres(10 ** (k.min() / 10), 10 ** (k.max() / 10))
    return np.asarray(nominal, dtype=float)[k - k.min()]
