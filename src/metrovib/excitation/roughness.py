"""Short-wave rail roughness on top of the FRA long-wave profile: irregularity model ``roughness``.

The FRA spectrum is valid for wavelengths >= 1.524 m (docs/model.md §6), so at metro speeds it only
excites the track below v / 1.524 m (7-9 Hz at 40-50 km/h). Ground-borne vibration from metro
tunnels lies at 16-250 Hz (ISO 14837-1), excited by wavelengths of a few centimetres to ~1 m: rail
roughness and corrugation. This model adds a random rail roughness described, as acoustic
roughness is in practice (EN 15610, ISO 3095), by one-third-octave band levels in wavelength

    L_r(lambda_c) = 20 lg(r_rms,band / 1 um)    [dB re 1e-6 m]

to an FRA sample. A band level is turned into a one-sided PSD in wavenumber Omega = 2 pi/lambda by
spreading the band's mean square uniformly over its width (base-10 third octaves,
dOmega = Omega_c (10^0.05 - 10^-0.05) = 0.2316 Omega_c):

    S(Omega_c) = (1e-6 10^(L_r/20))^2 / (0.2316 Omega_c)     [m^2/(rad/m)]

interpolated log-log between band centres. The sample is a harmonic superposition on a
logarithmic wavenumber grid, ``a_k = sqrt(2 S(Omega_k) dOmega_k)``, random phases (docs/model.md §6).

Spectra (``spectrum``), rows of the CNOSSOS-EU rail roughness table
(:mod:`metrovib.excitation.roughness_tables`, with its source):

- ``"iso3095_limit"`` (default): the CNOSSOS-EU "EN ISO 3095:2013" row, the ISO 3095 limit for a
  reference (test) track, a *smooth* rail: 17.1 dB flat from 2 m to 0.4 m, then 15.0, 13.0, ... dB
  down to -14.0 dB at 0.8 mm. (Until this release the table stopped at 0.4 m and was extrapolated
  to ``wavelength_max`` with a guessed 6 dB per octave, +6.0 dB at 0.8 m and +11.7 dB at 1.524 m
  above the CNOSSOS-EU row, which is flat there.)
- ``"cnossos_average_network"``: the CNOSSOS-EU "average network" row (normally maintained,
  smooth), 35 bands 2 m-0.8 mm.

Within the table's band centres, 0.0008-2 m, the table decides and nothing is extrapolated: a band
outside that range is a case error naming the key (longer waves are the FRA part's, ``fra_grade``,
or a second ``[[irregularity]]`` source).

``offset_db`` is added to every band level. Sourced guidance for it, the FTA condition adjustments
(FTA 2018 Table 6-11): worn or corrugated track +10 dB, worn wheels or wheel flats +10 dB.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from ..case.params import MAX_SEED, NonNegative, Params, Positive
from ..case.registry import IRREGULARITIES
from .irregularity import FadedProfile, HarmonicProfile, fra_sample
from .roughness_tables import CNOSSOS_WAVELENGTHS, RAIL_ROUGHNESS_DB, range_problem, rail_table

__all__ = ["ISO3095_LIMIT_DB", "RoughnessParams", "roughness_psd", "roughness_sample",
           "band_level_psd", "SumProfile"]

#: ISO 3095:2013 rail roughness limit (the CNOSSOS-EU "EN ISO 3095:2013" row): wavelength [m] ->
#: 1/3-octave level [dB re 1 um], 2 m ... 0.8 mm
ISO3095_LIMIT_DB = dict(zip(CNOSSOS_WAVELENGTHS, RAIL_ROUGHNESS_DB["iso3095_limit"]))
_BAND_WIDTH = 10.0 ** 0.05 - 10.0 ** -0.05   # relative width of a base-10 third-octave band


class RoughnessParams(Params):
    """FRA long-wave profile plus short-wave rail roughness from 1/3-octave levels."""

    model: Literal["roughness"] = "roughness"
    spectrum: Literal["iso3095_limit", "cnossos_average_network"] = Field(
        "iso3095_limit", description="rail roughness band levels, CNOSSOS-EU rows: 'iso3095_limit' (EN ISO 3095:2013, "
                                     "very smooth) or 'cnossos_average_network' (normally maintained)")
    offset_db: float = Field(0.0, ge=-40.0, le=40.0,
                             description="added to every band level [dB]; + is rougher (FTA 2018 Table 6-11: worn or "
                                         "corrugated track +10 dB, worn wheels or flats +10 dB)")
    wavelength_min: Positive = Field(0.05, description="shortest roughness wavelength [m], >= 0.0008 (the table)")
    wavelength_max: Positive = Field(1.524, description="longest roughness wavelength [m], <= 2 (the table; longer "
                                                        "waves: the FRA part)")
    n_harmonics: Annotated[int, Field(ge=16, le=20000)] = Field(600, description="roughness harmonics")
    seed: Annotated[int, Field(ge=0, le=MAX_SEED)] = Field(1, description="random seed (FRA and roughness)")
    fra_grade: Annotated[int, Field(ge=0, le=6)] = Field(
        6, description="FRA class 1..6 of the long-wave part; 0: no long-wave part")
    fra_wavelength_min: Positive = Field(1.524, description="shortest FRA wavelength [m]")
    fra_wavelength_max: Positive = Field(120.0, description="longest FRA wavelength [m]")
    fra_harmonics: Annotated[int, Field(ge=16, le=100000)] = Field(2000, description="FRA harmonics")
    fade_in: NonNegative = Field(5.0, description="half-cosine fade-in length after x_start [m]")

    @model_validator(mode="after")
    def _bands(self):
        if self.wavelength_min >= self.wavelength_max:
            raise ValueError(f"wavelength_min ({self.wavelength_min} m) must be below wavelength_max "
                             f"({self.wavelength_max} m)")
        problem = range_problem(self.wavelength_min, self.wavelength_max,
                                "fra_grade here, or a second [[irregularity]] source with model = 'fra'")
        if problem:
            raise ValueError(problem)
        if self.fra_grade and self.fra_wavelength_min >= self.fra_wavelength_max:
            raise ValueError("fra_wavelength_min must be below fra_wavelength_max")
        return self


def band_level_psd(wavelength, level_db):
    """One-sided PSD [m^2/(rad/m)] at ``Omega = 2 pi / wavelength`` of a band level [dB re 1 um]."""
    om = 2 * np.pi / np.asarray(wavelength, dtype=float)
    rms = 1e-6 * 10.0 ** (np.asarray(level_db, dtype=float) / 20.0)
    return rms ** 2 / (_BAND_WIDTH * om)


def _table(spectrum: str):
    if spectrum not in RAIL_ROUGHNESS_DB:
        raise ValueError(f"spectrum: {spectrum!r} is not known; allowed: "
                         + ", ".join(repr(k) for k in RAIL_ROUGHNESS_DB))
    return rail_table(spectrum)


def roughness_psd(omega, spectrum: str = "iso3095_limit", offset_db: float = 0.0):
    """One-sided roughness PSD ``S(Omega)`` [m^2/(rad/m)] at wavenumbers ``omega`` [rad/m].

    Log-log interpolation of :func:`band_level_psd` of the table (plus ``offset_db``) between its
    band centres; ``ValueError`` outside them (no extrapolation).

    Parameters
    ----------
    omega : array_like
        Wavenumbers Omega = 2 pi / wavelength [rad/m].
    spectrum : str
        Row of the rail roughness table (``RoughnessParams.spectrum``).
    offset_db : float
        Added to every band level [dB].
    """
    lam, lev = _table(spectrum)
    om_c = 2 * np.pi / lam[::-1]                       # increasing wavenumber
    log_s = np.log(band_level_psd(lam[::-1], lev[::-1] + offset_db))
    log_om = np.log(om_c)
    x = np.log(np.asarray(omega, dtype=float))
    y = np.interp(x, log_om, log_s)
    if np.any(x < log_om[0] - 1e-9) or np.any(x > log_om[-1] + 1e-9):
        raise ValueError(f"roughness_psd: wavenumbers outside the {spectrum!r} table "
                         f"({om_c[0]:.4g}-{om_c[-1]:.4g} rad/m, wavelengths {lam[0]:g}-{lam[-1]:g} m)")
    return np.exp(y)


def roughness_sample(seed: int, wavelength_min: float, wavelength_max: float, n_harmonics: int = 600,
                     spectrum: str = "iso3095_limit", offset_db: float = 0.0) -> HarmonicProfile:
    """A random roughness profile, harmonics on a log-spaced wavenumber grid.

    Band edges ``Omega_j`` are geometric between 2 pi/wavelength_max and 2 pi/wavelength_min;
    harmonic k sits at the geometric mid-point of its band with ``a_k = sqrt(2 S dOmega_k)``; phases
    from ``numpy.random.default_rng(seed)`` (a different stream from the FRA part).
    """
    edges = np.geomspace(2 * np.pi / wavelength_max, 2 * np.pi / wavelength_min, n_harmonics + 1)
    om = np.sqrt(edges[:-1] * edges[1:])
    amp = np.sqrt(2.0 * roughness_psd(om, spectrum, offset_db) * np.diff(edges))
    phases = np.random.default_rng([seed, 3095]).uniform(0.0, 2 * np.pi, n_harmonics)
    return HarmonicProfile(amp, om, phases)


@dataclass(frozen=True)
class SumProfile:
    """``r(x) = sum_i parts[i](x)``; ``sampled`` sums sampled copies (cheap on long runs)."""

    parts: tuple

    def __call__(self, x):
        return sum(np.asarray(p(x), dtype=float) for p in self.parts)

    def sampled(self, lo: float, hi: float):
        return SumProfile(tuple(_sampled(p, lo, hi) for p in self.parts))


def _sampled(p, lo, hi):
    if isinstance(p, HarmonicProfile):     # 16 points per shortest wave: spline error ~1e-4
        return p.sampled(lo, hi, points_per_wavelength=16)
    fast = getattr(p, "sampled", None)
    return fast(lo, hi) if fast else p


def _build_roughness(p: RoughnessParams, ctx):
    parts = [roughness_sample(p.seed, p.wavelength_min, p.wavelength_max, p.n_harmonics, p.spectrum,
                              p.offset_db)]
    if p.fra_grade:
        parts.insert(0, fra_sample(p.fra_grade, p.seed, p.fra_wavelength_min, p.fra_wavelength_max,
                                   p.fra_harmonics))
    return FadedProfile(SumProfile(tuple(parts)), ctx.x_start, p.fade_in)


IRREGULARITIES.register("roughness", RoughnessParams, _build_roughness, builtin=True)
