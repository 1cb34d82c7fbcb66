"""Wavelengths feeding each frequency band (lambda = v / f) and the sources that carry them.

A wheel running at speed v over a wavelength lambda is excited at ``f = v / lambda``; a
one-third-octave band [f_lo, f_hi] is fed by the wavelengths ``v / f_hi .. v / f_lo``. A random
spectrum (FRA, the other track spectra, rail and wheel roughness) carries only the wavelengths
between its ``wavelength_min`` and ``wavelength_max``; a band that needs wavelengths outside every
spectrum's range gets no excitation from the spectra (local defects such as dipped joints or wheel
flats excite broadly and are not counted; nor is the parametric excitation of the fastener bay).

:func:`source_wavelengths` gives a source's ranges from its validated parameters (and its built
source: a source that has ``wavelength_range`` declares its own), :func:`band_coverage` the table
of bands, their wavelengths and the sources that cover them (``metrovib check`` prints it).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["BandCoverage", "source_wavelengths", "band_coverage"]

_HALF_BAND = 10.0 ** 0.05
_SPECTRA = ("fra", "german", "chinese", "sncf")       # wavelength_min / wavelength_max, always set


@dataclass(frozen=True)
class BandCoverage:
    """One frequency band: its nominal centre and edges [Hz], the wavelengths that feed it [m]
    (``shortest = v / f_hi``, ``longest = v / f_lo``), the keys of the sources whose ranges reach
    into it and the parts of it no source covers (list of (shortest, longest) [m])."""

    nominal: float
    f_lo: float
    f_hi: float
    shortest: float
    longest: float
    keys: tuple[str, ...]
    missing: tuple[tuple[float, float], ...]

    @property
    def covered(self) -> str:
        """'yes', 'partly' or 'no'."""
        if not self.missing:
            return "yes"
        return "partly" if self.keys else "no"


def source_wavelengths(params, source=None, base_dir=Path("."), key: str = "irregularity"):
    """The wavelength ranges [m] a source carries: a tuple of (shortest, longest), or None.

    None: a broadband source (local rail or wheel defects, measured profiles, models this function
    does not know) whose wavelengths are not a range. ``()`` for no irregularity.

    Parameters
    ----------
    params : pydantic model
        The source's validated parameters (``params.model`` selects the rule; lengths in [m]).
    source : object, optional
        The built source; one with ``wavelength_range`` (shortest, longest) [m] declares its own.
    base_dir : str or Path
        Folder of the case file (``roughness_file`` reads its table to resolve the default band).
    key : str
        Dotted case key of the source, for messages.
    """
    declared = getattr(source, "wavelength_range", None)
    if declared is not None and np.all(np.isfinite(declared)):
        return ((float(declared[0]), float(declared[1])),)
    model = getattr(params, "model", None)
    if model == "none":
        return ()
    if model in _SPECTRA:
        return ((float(params.wavelength_min), float(params.wavelength_max)),)
    if model == "roughness":
        out = [(float(params.wavelength_min), float(params.wavelength_max))]
        if params.fra_grade:
            out.insert(0, (float(params.fra_wavelength_min), float(params.fra_wavelength_max)))
        return tuple(out)
    if model == "roughness_file":
        from .roughness_file import read_roughness_table, resolve_band

        path = Path(params.file) if Path(params.file).is_absolute() else Path(base_dir) / params.file
        return (resolve_band(params, read_roughness_table(path, f"{key}.file"), key),)
    if model == "corrugation":
        return ((float(params.wavelength), float(params.wavelength)),)
    if model == "out_of_round" and getattr(source, "radius", None):
        lam = 2 * np.pi * float(source.radius) / params.order
        return ((lam, lam),)
    return None


def band_coverage(speed: float, nominal, exact, ranges: dict) -> list[BandCoverage]:
    """The wavelengths feeding each band at ``speed`` and the sources that cover them.

    Parameters
    ----------
    speed : float
        Vehicle speed v [m/s].
    nominal, exact : array_like
        Nominal labels and exact centres of the one-third-octave bands [Hz] (edges exact 10^(+-1/20)).
    ranges : dict
        Source key -> tuple of (shortest, longest) wavelength ranges [m] (:func:`source_wavelengths`;
        broadband sources left out).
    """
    out = []
    for nom, fc in zip(np.asarray(nominal, dtype=float), np.asarray(exact, dtype=float)):
        f_lo, f_hi = fc / _HALF_BAND, fc * _HALF_BAND
        a, b = speed / f_hi, speed / f_lo
        keys = tuple(k for k, rs in ranges.items() if any(lo <= b and hi >= a for lo, hi in rs))
        spans = sorted((max(lo, a), min(hi, b)) for rs in ranges.values() for lo, hi in rs if lo <= b and hi >= a)
        missing, start = [], a
        for lo, hi in spans:
            if lo > start * (1 + 1e-9):
                missing.append((start, lo))
            start = max(start, hi)
        if start < b * (1 - 1e-9):
            missing.append((start, b))
        out.append(BandCoverage(float(nom), float(f_lo), float(f_hi), float(a), float(b), keys, tuple(missing)))
    return out
