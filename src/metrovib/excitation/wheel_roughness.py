"""Wheel roughness: a random profile per wheel, periodic in 2 pi R (model wheel_roughness).

The roughness of a wheel tread turns with the wheel (as the wheel defects of
:mod:`metrovib.excitation.wheel_defects` do): as a function of the wheel's travel s it repeats every
circumference ``C = 2 pi R``. A periodic profile holds only the wavelengths ``C / n`` (n = 1, 2, ...),
so the sample is a sum of harmonics of the circumference::

    r_j(s) = sum_n a_n cos(n s / R + phi_{j,n}),    Omega_n = n / R  [rad/m]

exactly periodic in C. The band levels ``L_b`` [dB re 1 um] come from a CNOSSOS-EU wheel row
(``spectrum = "cast_iron" | "composite" | "disc"``, :mod:`metrovib.excitation.roughness_tables`,
with its source) or from a CSV of band levels (``spectrum = "file"``, read by
:func:`metrovib.excitation.roughness_file.read_roughness_table`), plus ``offset_db`` (sourced
guidance: worn wheels or wheel flats +10 dB, FTA 2018 Table 6-11). Each one-third-octave band b
(exact base-10 cells, edges lambda_c 10^(+-0.05)) keeps the part of its mean square
``(1e-6 10^(L_b/20))^2`` that falls within [wavelength_min, wavelength_max] (in proportion to the
log width kept, as :func:`~metrovib.excitation.roughness_file.table_psd` spreads it), shared among the
harmonics in the band in proportion to ``S(Omega_n) dOmega ~ 1/n``, so that
``sum a_n^2 / 2`` over the band is that mean square exactly, in every realisation.

A band narrower than the harmonic spacing 1/R may hold no harmonic: its power is absent, because
no wavelength of that band fits a whole number of times into the circumference (for R = 0.43 m,
C = 2.70 m: the 2 m, 1.6 m and 0.8 m bands). ``WheelRoughnessSource.empty_bands`` lists them.

The default band of the CNOSSOS rows is 0.05-2 m, as the rail ``roughness`` model's: 0.05 m is
v / 250 Hz at 45 km/h, the top of the assessment bands; shorter waves are, in reality, smoothed by
the contact patch (a filter the point contact here does not apply), so a case that asks for them
should know why. Outside the table's band centres 0.0008-2 m nothing is extrapolated.

Each wheel j has its own realisation: phases ``phi_{j,n}`` from ``default_rng([seed, 2015, j])``,
the same for a wheel index whatever ``wheels`` selects; amplitudes are the same for every wheel.
Rail and wheel sources add (``delta = z_w - z_r + r_rail + r_wheel``, docs/model.md §1).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, ClassVar, Literal

import numpy as np
from pydantic import Field, model_validator

from ..case.params import MAX_SEED, Params, Positive
from ..errors import CaseError
from .roughness_file import RoughnessTable, read_roughness_table, resolve_band
from .roughness_tables import WHEEL_ROUGHNESS_DB, range_problem, wheel_table

__all__ = ["WheelRoughnessParams", "WheelRoughnessSource", "PeriodicProfile", "wheel_roughness_source",
           "cnossos_wheel_table"]

_HALF_BAND = 10.0 ** 0.05
_POINTS_PER_WAVE = 32           # grid of the fast periodic spline per shortest wavelength
DEFAULT_BAND = (0.05, 2.0)      # wavelength_min, wavelength_max [m] of the CNOSSOS rows when not given


class WheelRoughnessParams(Params):
    """Random wheel-tread roughness from one-third-octave band levels, one realisation per wheel."""

    model: Literal["wheel_roughness"] = "wheel_roughness"
    spectrum: Literal["cast_iron", "composite", "disc", "file"] = Field(
        description="band levels: CNOSSOS-EU wheel rows by braking type ('cast_iron' tread brake, 'composite' "
                    "block brake, 'disc' brake) or 'file' (CSV wavelength_m [m], level_db [dB re 1 um])")
    file: str | None = Field(None, description="CSV of band levels for spectrum = 'file', relative to the case file")
    seed: Annotated[int, Field(ge=0, le=MAX_SEED)] = Field(1, description="random seed; wheel j's phases come from (seed, j)")
    wheels: list[Annotated[int, Field(ge=0)]] | Literal["all"] = Field(
        "all", description="wheel indices (0-based, vehicle wheel order) or 'all'")
    offset_db: float = Field(0.0, ge=-40.0, le=40.0, description="added to every band level [dB]; + is rougher (FTA 2018 "
                                                                  "Table 6-11: worn wheels or wheel flats +10 dB)")
    wavelength_min: Positive | None = Field(None, description="shortest wavelength [m] (default 0.05; 'file': the table's "
                                                              "shortest band edge)")
    wavelength_max: Positive | None = Field(None, description="longest wavelength [m] (default 2.0; 'file': the table's "
                                                              "longest band edge)")
    radius: Positive | None = Field(None, description="wheel radius [m] (default: the caller's contact wheel radius)")

    @model_validator(mode="after")
    def _check(self):
        if (self.spectrum == "file") != (self.file is not None):
            raise ValueError("@file: give a file with spectrum = 'file', and only then")
        if self.wheels != "all" and (not self.wheels or len(set(self.wheels)) != len(self.wheels)):
            raise ValueError("@wheels: list each wheel index once (at least one), or 'all'")
        if self.spectrum != "file":
            wmin, wmax = self.band()
            if wmin >= wmax:
                raise ValueError(f"@wavelength_min: {wmin} m must be below wavelength_max = {wmax} m")
            problem = range_problem(wmin, wmax, "a second [[irregularity]] source with model = 'fra'")
            if problem:
                raise ValueError(problem)
        return self

    def band(self) -> tuple[float, float]:
        """(wavelength_min, wavelength_max) [m] of a CNOSSOS row, defaults filled in."""
        lo = DEFAULT_BAND[0] if self.wavelength_min is None else self.wavelength_min
        hi = DEFAULT_BAND[1] if self.wavelength_max is None else self.wavelength_max
        return float(lo), float(hi)


def cnossos_wheel_table(spectrum: str) -> RoughnessTable:
    """A CNOSSOS-EU wheel row as a :class:`RoughnessTable` on exact base-10 band centres.

    Parameters
    ----------
    spectrum : str
        'cast_iron', 'composite' or 'disc' (a key of ``WHEEL_ROUGHNESS_DB``; levels in dB re 1 um).
    """
    lam, lev = wheel_table(spectrum)
    return RoughnessTable(10.0 ** (np.round(10 * np.log10(lam)) / 10.0), lev)


def harmonic_amplitudes(table: RoughnessTable, radius: float, wavelength_min: float, wavelength_max: float,
                        offset_db: float = 0.0):
    """(orders n, amplitudes a_n [m], empty band centres [m]) of a periodic profile of the table.

    Parameters
    ----------
    table : RoughnessTable
        Band-centre wavelengths [m] and band levels [dB re 1 um].
    radius : float
        Wheel radius R [m]; harmonic n has the wavenumber n / R [rad/m].
    wavelength_min, wavelength_max : float
        Band-pass limits [m].
    offset_db : float
        Added to every band level [dB].
    """
    w_lo, w_hi = 2 * np.pi / wavelength_max, 2 * np.pi / wavelength_min
    om_c = 2 * np.pi / table.wavelength[::-1]                            # increasing wavenumber
    ms = (1e-6 * 10.0 ** ((table.level_db[::-1] + offset_db) / 20.0)) ** 2
    lo, hi = om_c / _HALF_BAND, om_c * _HALF_BAND
    k_lo, k_hi = np.clip(lo, w_lo, w_hi), np.clip(hi, w_lo, w_hi)
    target = ms * np.log(np.maximum(k_hi / k_lo, 1.0)) / np.log(hi / lo)    # the band's mean square kept
    n = np.arange(int(np.ceil(w_lo * radius * (1 - 1e-12))), int(np.floor(w_hi * radius * (1 + 1e-12))) + 1)
    n = n[n >= 1]
    om = n / radius
    band = np.searchsorted(hi, om, side="right")
    inside = (om >= max(w_lo, lo[0]) * (1 - 1e-12)) & (om <= min(w_hi, hi[-1]) * (1 + 1e-12)) & (band < ms.size)
    n, band = n[inside], band[inside]
    weight = 1.0 / n
    total = np.bincount(band, weights=weight, minlength=ms.size)
    power = target[band] * weight / total[band]                           # a_n^2 / 2
    empty = [float(2 * np.pi / om_c[b]) for b in np.flatnonzero((target > 0) & (total == 0))]
    return n, np.sqrt(2.0 * power), empty


@dataclass(frozen=True)
class PeriodicProfile:
    """r(s) [m] of one wheel: a periodic cubic spline of the harmonic sum on one revolution (fast)."""

    period: float
    spline: object

    def __call__(self, s):
        s = np.asarray(s, dtype=float)
        return self.spline(np.mod(s, self.period))


@dataclass(frozen=True)
class WheelRoughnessSource:
    """A wheel source (``kind == "wheel"``) with its own random realisation on every wheel.

    ``at_wheel(j)`` is wheel j's r(s) [m] (fast spline), ``exact(s, j)`` the plain harmonic sum it
    is held to; ``src(s, wheel=0)`` evaluates ``at_wheel(wheel)``. ``orders`` are the harmonic
    numbers n (wavelength C / n), ``amplitudes`` a_n [m].
    """

    kind: ClassVar[Literal["wheel"]] = "wheel"
    #: a random spectrum, not a local defect (no rail-element check: excitation.resolution)
    random_spectrum: ClassVar[bool] = True
    name: str
    wheel: tuple[int, ...] | Literal["all"]
    radius: float
    seed: int
    orders: np.ndarray
    amplitudes: np.ndarray
    feature_length: float
    spectrum: str
    empty_bands: tuple[float, ...] = ()
    key: str = field(default="irregularity", compare=False)

    @property
    def period(self) -> float:
        """Wheel circumference 2 pi R [m]."""
        return 2.0 * np.pi * self.radius

    @property
    def wavelength_range(self) -> tuple[float, float]:
        """(shortest, longest) wavelength carried [m]: C / n_max, C / n_min."""
        if not self.orders.size:
            return (np.nan, np.nan)
        return float(self.period / self.orders.max()), float(self.period / self.orders.min())

    def phases(self, wheel: int) -> np.ndarray:
        """Random phases [rad] of wheel ``wheel``'s realisation (from the seed and the wheel index)."""
        return np.random.default_rng([self.seed, 2015, int(wheel)]).uniform(0.0, 2 * np.pi, self.orders.size)

    def exact(self, s, wheel: int = 0):
        """The harmonic sum r(s) [m] of wheel ``wheel`` at its travel s [m] (the plain reference)."""
        s = np.asarray(s, dtype=float)
        arg = np.multiply.outer(s, self.orders / self.radius) + self.phases(wheel)
        return np.cos(arg) @ self.amplitudes

    def at_wheel(self, wheel: int) -> PeriodicProfile:
        """Wheel ``wheel``'s r(s) [m]: a periodic spline through the sum on >= 32 points per shortest wave."""
        from scipy.interpolate import CubicSpline

        n_max = int(self.orders.max()) if self.orders.size else 1
        m = 1 << int(np.ceil(np.log2(max(64, _POINTS_PER_WAVE * n_max))))
        c = np.zeros(m, dtype=complex)
        c[self.orders] = self.amplitudes * np.exp(1j * self.phases(wheel))
        r = np.real(np.fft.ifft(c)) * m                      # sum_n a_n cos(2 pi n k / m + phi_n)
        s = self.period * np.arange(m + 1) / m
        return PeriodicProfile(self.period, CubicSpline(s, np.append(r, r[0]), bc_type="periodic"))

    def __call__(self, s, wheel: int = 0):
        return self.at_wheel(wheel)(s)

    def sampled(self, lo: float, hi: float) -> "WheelRoughnessSource":
        return self

    def wheels(self, n_wheels: int) -> tuple[int, ...]:
        """The wheel indices (0-based) of a vehicle with ``n_wheels`` wheels this source applies to."""
        if self.wheel == "all":
            return tuple(range(n_wheels))
        bad = [j for j in self.wheel if not 0 <= j < n_wheels]
        if bad:
            raise CaseError(f"{self.key}.wheels: wheel {bad[0]} does not exist; the vehicle has {n_wheels} wheels, "
                            f"indices 0..{n_wheels - 1}", key=f"{self.key}.wheels")
        return tuple(self.wheel)


def wheel_roughness_source(p: WheelRoughnessParams, wheel_radius: float | None = None, base_dir=Path("."),
                           prefix: str = "irregularity") -> WheelRoughnessSource:
    """The :class:`WheelRoughnessSource` of validated parameters.

    Parameters
    ----------
    p : WheelRoughnessParams
        The source's keys (lengths in [m], levels in [dB re 1 um]).
    wheel_radius : float, optional
        The contact's wheel radius [m], used when ``p.radius`` is None.
    base_dir : str or Path
        Folder that ``p.file`` is relative to.
    prefix : str
        Dotted case key of the source, for messages.
    """
    R = p.radius if p.radius is not None else wheel_radius
    if R is None:
        raise CaseError(f"{prefix}.radius: not given and the caller passed no wheel radius", key=f"{prefix}.radius")
    if p.spectrum == "file":
        path = Path(p.file) if Path(p.file).is_absolute() else Path(base_dir) / p.file
        table = read_roughness_table(path, f"{prefix}.file")
        wmin, wmax = resolve_band(p, table, prefix)
    else:
        table = cnossos_wheel_table(p.spectrum)
        wmin, wmax = p.band()
    n, amp, empty = harmonic_amplitudes(table, float(R), wmin, wmax, p.offset_db)
    if not n.size:
        raise CaseError(f"{prefix}.wavelength_min: no wavelength 2 pi R / n of a wheel of radius {R} m lies within "
                        f"{wmin:g}-{wmax:g} m", key=f"{prefix}.wavelength_min")
    wheels = "all" if p.wheels == "all" else tuple(p.wheels)
    return WheelRoughnessSource("wheel_roughness", wheels, float(R), int(p.seed), n, amp,
                                float(2 * np.pi * R / n.max()), p.spectrum, tuple(empty), prefix)
