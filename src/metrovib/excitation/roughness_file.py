"""Measured rail roughness from a CSV of one-third-octave band levels: model ``roughness_file``.

File format (UTF-8 CSV, one header line, ``#`` comment lines and blank lines ignored)::

    wavelength_m,level_db
    0.4,17.1
    0.315,15.0
    ...

``wavelength_m`` is the band-centre wavelength [m], ``level_db`` the band level
L = 20 lg(r_rms,band / 1 um) [dB re 1e-6 m]; columns may come in any order, extra columns are
ignored. Wavelengths must be strictly monotonic (increasing or decreasing), without duplicates,
positive and finite; levels finite. Each wavelength must be a nominal one-third-octave band centre
(within 3.5 % of an exact base-10 centre 10^(k/10) m: 0.4 -> 0.398, 0.315 -> 0.316, 0.063 -> 0.0631
...), and the bands contiguous; the exact centres are used. Errors name ``<prefix>.file`` and the
file's line number.

Each level is a band mean square (1e-6 10^(L/20))^2 [m^2], spread over the band's cell with a
constant level per relative bandwidth (S ~ 1/Omega, see :func:`table_psd`), so each band's mean
square is reproduced exactly. (Log-log interpolation between band centres, as
:mod:`metrovib.excitation.roughness` does for its built-in table, was tried and misses band levels by up to
0.25 dB where the slope changes, e.g. at the ends of the ISO 3095 table.) The default band is the
table's full span, from the shortest band's lower edge lambda_c 10^-0.05 to the longest band's
upper edge lambda_c 10^0.05; ``wavelength_min`` / ``wavelength_max`` band-pass it (within that
span: no extrapolation). The profile is a harmonic superposition on a logarithmic wavenumber grid
laid out band by band
(``a_k = sqrt(2 S dOmega_k)``, as :func:`metrovib.excitation.roughness.roughness_sample`), phases from
``default_rng([seed, 3352])``.

``detrend = "linear"`` removes the least-squares line of the sample over the run [x_start, x_end]
(needs that range from the caller); ``"none"`` leaves the zero-mean random sample as is.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from ..case.params import MAX_SEED, NonNegative, Params, Positive
from ..errors import CaseError
from .irregularity import HarmonicProfile

__all__ = ["RoughnessFileParams", "RoughnessTable", "read_roughness_table", "table_psd",
           "table_sample", "DetrendedProfile"]

_HALF_BAND = 10.0 ** 0.05        # ratio of a third-octave band's edge to its centre
_SNAP = 0.15                     # |10 lg(lambda) - k| allowed for a nominal band centre (~3.5 %)


@dataclass(frozen=True)
class RoughnessTable:
    """Band-centre wavelengths [m] (increasing) and band levels [dB re 1 um]."""

    wavelength: np.ndarray
    level_db: np.ndarray

    @property
    def span(self) -> tuple[float, float]:
        """(shortest, longest) wavelength [m] covered by the bands' edges."""
        return float(self.wavelength[0] / _HALF_BAND), float(self.wavelength[-1] * _HALF_BAND)


class RoughnessFileParams(Params):
    """Random rail roughness from measured one-third-octave band levels (CSV)."""

    model: Literal["roughness_file"] = "roughness_file"
    file: str = Field(description="CSV path (columns wavelength_m [m], level_db [dB re 1 um]), relative to the case file")
    seed: Annotated[int, Field(ge=0, le=MAX_SEED)] = Field(1, description="random seed of the phases")
    wavelength_min: Positive | None = Field(None, description="shortest wavelength [m] (default: the table's shortest band edge)")
    wavelength_max: Positive | None = Field(None, description="longest wavelength [m] (default: the table's longest band edge)")
    detrend: Literal["none", "linear"] = Field("none", description="'linear': remove the least-squares line over the run")
    n_harmonics: Annotated[int, Field(ge=16, le=20000)] = Field(600, description="number of harmonics")
    fade_in: NonNegative = Field(0.0, description="half-cosine fade-in length after x_start [m]")

    @model_validator(mode="after")
    def _band(self):
        if self.wavelength_min is not None and self.wavelength_max is not None \
                and self.wavelength_min >= self.wavelength_max:
            raise ValueError(f"@wavelength_min: {self.wavelength_min} m must be below wavelength_max "
                             f"= {self.wavelength_max} m")
        return self


def _fail(key, path, msg):
    raise CaseError(f"{key}: {Path(path).name}: {msg}", key=key)


def read_roughness_table(path, key: str = "irregularity.file") -> RoughnessTable:
    """Read and check a band-level CSV (format in the module docstring).

    Returns the table on exact base-10 third-octave centres, sorted by increasing wavelength;
    raises :class:`CaseError` naming ``key`` and the offending line.

    Parameters
    ----------
    path : str or Path
        The CSV file (band-centre wavelengths [m], band levels [dB re 1 um]).
    key : str
        Dotted case key named in error messages.
    """
    path = Path(path)
    if not path.is_file():
        raise CaseError(f"{key}: {str(path)!r} does not exist", key=key)
    lines, w, lev = _read_rows(path, key)
    band = _check_bands(path, key, lines, w)
    order = np.argsort(w)
    return RoughnessTable(10.0 ** (band[order] / 10.0), lev[order])


def _read_rows(path: Path, key: str):
    """(file line numbers, wavelengths [m], levels [dB]) of the data rows, in file order."""
    with open(path, encoding="utf-8", newline="") as fh:
        rows = [(i, r) for i, r in enumerate(csv.reader(fh), start=1)
                if r and any(c.strip() for c in r) and not r[0].lstrip().startswith("#")]
    if not rows:
        _fail(key, path, "is empty; needs a header line wavelength_m,level_db and data rows")
    hline, header = rows[0]
    names = [c.strip() for c in header]
    missing = [c for c in ("wavelength_m", "level_db") if c not in names]
    if missing:
        _fail(key, path, f"line {hline}: header lacks column(s) {', '.join(missing)} (found {names})")
    iw, il = names.index("wavelength_m"), names.index("level_db")
    lines, lam, lev = [], [], []
    for line, r in rows[1:]:
        try:
            w, v = float(r[iw]), float(r[il])
        except (IndexError, ValueError):
            _fail(key, path, f"line {line}: needs numbers in columns wavelength_m and level_db (got {r})")
        if not (np.isfinite(w) and np.isfinite(v)):
            _fail(key, path, f"line {line}: non-finite value (wavelength_m = {r[iw]}, level_db = {r[il]})")
        if w <= 0:
            _fail(key, path, f"line {line}: wavelength_m = {w} must be positive")
        lines.append(line)
        lam.append(w)
        lev.append(v)
    if len(lam) < 2:
        _fail(key, path, "needs at least two bands")
    return lines, np.array(lam), np.array(lev)


def _check_bands(path: Path, key: str, lines, w) -> np.ndarray:
    """Band indices k (centre 10^(k/10) m) of sorted, distinct, contiguous third-octave wavelengths."""
    d = np.diff(w)
    for k in np.flatnonzero(d == 0):
        _fail(key, path, f"line {lines[k + 1]}: duplicate wavelength {w[k + 1]} m (also on line {lines[k]})")
    if not (np.all(d > 0) or np.all(d < 0)):
        k = int(np.flatnonzero(np.sign(d) != np.sign(d[0]))[0])
        _fail(key, path, f"line {lines[k + 1]}: wavelengths must be sorted (monotonic); {w[k + 1]} m "
                         f"follows {w[k]} m")
    band = np.round(10 * np.log10(w)).astype(int)
    for k in np.flatnonzero(np.abs(10 * np.log10(w) - band) > _SNAP):
        _fail(key, path, f"line {lines[k]}: {w[k]} m is not a one-third-octave band centre "
                         f"(nearest: {10 ** (band[k] / 10):.4g} m)")
    for k in np.flatnonzero(np.abs(np.diff(band)) != 1):
        _fail(key, path, f"line {lines[k + 1]}: band {w[k + 1]} m is not the one-third-octave band next to "
                         f"{w[k]} m (missing or repeated band)")
    return band


def _cells(table: RoughnessTable):
    """Band cells in wavenumber: (lower edges, upper edges) [rad/m] increasing, mean squares [m^2]."""
    om = 2 * np.pi / table.wavelength[::-1]                        # increasing wavenumber
    ms = (1e-6 * 10.0 ** (table.level_db[::-1] / 20.0)) ** 2     # dB re 1 um, as roughness.band_level_psd
    return om / _HALF_BAND, om * _HALF_BAND, ms


def table_psd(omega, table: RoughnessTable):
    """One-sided PSD S(Omega) [m^2/(rad/m)] at ``omega`` [rad/m] of a band-level table.

    Each band's mean square is spread over its cell with a constant level per relative bandwidth,
    ``S = ms_b / (Omega ln(hi_b/lo_b))``, so ``integral S dOmega`` over the cell is exactly ms_b.
    Cells are the exact base-10 third-octave bands, edges lambda_c 10^(+-0.05); S = 0 outside the
    table. For exact third octaves this is :func:`metrovib.excitation.roughness.band_level_psd` at the centre
    times 0.2316/ln(10^0.1) = 1.0057 (band_level_psd spreads the band uniformly in Omega instead).

    Parameters
    ----------
    omega : array_like
        Wavenumbers Omega [rad/m].
    table : RoughnessTable
        Band-centre wavelengths [m] and band levels [dB re 1 um].
    """
    om = np.asarray(omega, dtype=float)
    lo, hi, ms = _cells(table)
    i = np.clip(np.searchsorted(hi, om, side="left"), 0, ms.size - 1)
    inside = (om >= lo[0]) & (om <= hi[-1])
    return np.where(inside, ms[i] / (om * np.log(hi[i] / lo[i])), 0.0)


def table_sample(table: RoughnessTable, seed: int, wavelength_min: float, wavelength_max: float,
                 n_harmonics: int = 600) -> HarmonicProfile:
    """Random profile of the table's PSD between the band-pass limits [m].

    Harmonics sit on a logarithmic grid laid out band by band (about ``n_harmonics`` in all, at
    least 4 per band, none straddling a band edge), at the geometric centre of their sub-cell with
    ``a_k = sqrt(2 S(Omega_k) dOmega_k)``; phases from ``default_rng([seed, 3352])``. The sample's
    mean square in each band is then the band's mean square to ~1e-5.

    Parameters
    ----------
    table : RoughnessTable
        Band-centre wavelengths [m] and band levels [dB re 1 um].
    seed : int
        Seed of the random phases.
    wavelength_min, wavelength_max : float
        Band-pass limits [m] (shortest and longest wavelength kept).
    n_harmonics : int
        Approximate total number of harmonics [-].
    """
    w_lo, w_hi = 2 * np.pi / wavelength_max, 2 * np.pi / wavelength_min
    lo, hi, _ = _cells(table)
    lo, hi = np.clip(lo, w_lo, w_hi), np.clip(hi, w_lo, w_hi)
    keep = hi > lo * (1 + 1e-12)
    lo, hi = lo[keep], hi[keep]
    logw = np.log(hi / lo)
    counts = np.maximum(4, np.round(n_harmonics * logw / logw.sum()).astype(int))
    edges = [np.geomspace(a, b, n + 1) for a, b, n in zip(lo, hi, counts)]
    e0 = np.concatenate([e[:-1] for e in edges])
    e1 = np.concatenate([e[1:] for e in edges])
    om = np.sqrt(e0 * e1)
    amp = np.sqrt(2.0 * table_psd(om, table) * (e1 - e0))
    phases = np.random.default_rng([seed, 3352]).uniform(0.0, 2 * np.pi, om.size)
    return HarmonicProfile(amp, om, phases)


@dataclass(frozen=True)
class DetrendedProfile:
    """``r(x) - (c0 + c1 (x - x_mid))``: a profile less its least-squares line over [lo, hi] [m]."""

    profile: object
    c0: float
    c1: float
    x_mid: float

    @classmethod
    def over(cls, profile, lo: float, hi: float, n: int = 20001) -> "DetrendedProfile":
        """Fit the line on ``n`` equally spaced points of [lo, hi] [m]."""
        xs = np.linspace(lo, hi, n)
        xm = 0.5 * (lo + hi)
        c1, c0 = np.polyfit(xs - xm, profile(xs), 1)
        return cls(profile, float(c0), float(c1), xm)

    def __call__(self, x):
        x = np.asarray(x, dtype=float)
        return self.profile(x) - (self.c0 + self.c1 * (x - self.x_mid))

    def sampled(self, lo: float, hi: float):
        inner = getattr(self.profile, "sampled", None)
        return DetrendedProfile(inner(lo, hi), self.c0, self.c1, self.x_mid) if inner else self


def resolve_band(p: RoughnessFileParams, table: RoughnessTable, prefix: str) -> tuple[float, float]:
    """(wavelength_min, wavelength_max) [m], checked to lie within the table's span."""
    lo, hi = table.span
    wmin = lo if p.wavelength_min is None else p.wavelength_min
    wmax = hi if p.wavelength_max is None else p.wavelength_max
    tol = 1e-9
    if wmin < lo * (1 - tol) or wmin >= hi:
        raise CaseError(f"{prefix}.wavelength_min: {wmin} m is outside the table's span {lo:.4g}-{hi:.4g} m",
                        key=f"{prefix}.wavelength_min")
    if wmax > hi * (1 + tol) or wmax <= lo:
        raise CaseError(f"{prefix}.wavelength_max: {wmax} m is outside the table's span {lo:.4g}-{hi:.4g} m",
                        key=f"{prefix}.wavelength_max")
    if wmin >= wmax:
        raise CaseError(f"{prefix}.wavelength_min: {wmin} m must be below wavelength_max = {wmax} m",
                        key=f"{prefix}.wavelength_min")
    return wmin, wmax
