"""Track irregularity spectra beyond FRA: German, Chinese (TB/T 3352) and SNCF vertical profile.

Every PSD here is **one-sided in wavenumber**, S(Omega) [m^2/(rad/m)] with Omega = 2 pi/lambda
[rad/m], so the variance over a band is ``integral S dOmega`` (the same convention as
:func:`metrovib.excitation.irregularity.fra_psd`). Samples use the same harmonic superposition as the FRA
model, ``a_k = sqrt(2 S(Omega_k) dOmega)`` on equally spaced mid-point wavenumbers with phases from
``numpy.random.default_rng(seed)``, returned as :class:`metrovib.excitation.irregularity.HarmonicProfile`
(its ``sampled(lo, hi)`` takes the one-FFT fast path because the grid is uniform).

German (docs/track-forms-notes.md §5; Guo et al., Comput. Struct. 112-113, 2012, as used by
TTB-2D)::

    S(Omega) = A_v Omega_c^2 / ((Omega^2 + Omega_r^2)(Omega^2 + Omega_c^2))

Units: Omega_c^2/((Omega^2 + ...)(Omega^2 + ...)) is in (rad/m)^-2, so S is in m^2/(rad/m) when
A_v is in m^2 (rad/m) = m rad, which is how the notes and the literature ("m rad") state it.
A_v = 4.032e-7 (low interference) / 1.080e-6 (high), Omega_c = 0.8246, Omega_r = 0.0206 rad/m.
TTB-2D's cycles-per-metre version divides A_v by 2 pi (the Jacobian dOmega/dn), consistent with a
one-sided wavenumber PSD here. Its extra factor (0.4/0.9843)^2 is unexplained and is NOT applied.
Band enforced: 0.5-150 m, the union of the bands seen in public codes (TTB-2D 3-150 m; another
public code 0.5-80 m); default 3-150 m [U: no primary source for the fitted range was read].

Chinese ballastless, TB/T 3352-2014 vertical profile (notes §5)::

    S_f(f) = A_i / f^n_i   [mm^2/(1/m)],  f = 1/lambda [1/m],  0.005 <= f <= 0.5 (2-200 m)

Conversion to one wavenumber PSD: Omega = 2 pi f and equal variance in matching bands,
S(Omega) dOmega = S_f(f) df, so ``S(Omega) = 1e-6 S_f(Omega / 2 pi) / (2 pi)`` [m^2/(rad/m)]
(1e-6: mm^2 -> m^2). The four branches meet within 0.4 % at the break frequencies.

SNCF (notes §5; TTB-2D ``A04_Options.m`` after Berawi's thesis)::

    S_n(n) = A / (1 + n/n0)^3   [m^2/(1/m)],  n = 1/lambda [1/m],  n0 = 0.0489 1/m,  2-40 m

with A = 0.509 x 308e-6 m^3 (good track) or 1.790 x 308e-6 (poor). TTB-2D feeds S_n as a one-sided
PSD in m^3 against cycles/m; the same Jacobian gives ``S(Omega) = S_n(Omega / 2 pi) / (2 pi)``.
The units of A are inferred from that use [U]. Good track gives 1.28 mm RMS over 2-40 m.
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from ..case.params import MAX_SEED, NonNegative, Params, Positive
from .irregularity import HarmonicProfile

__all__ = ["GERMAN", "CHINESE", "SNCF", "german_psd", "chinese_psd", "sncf_psd", "german_variance",
           "chinese_variance", "sncf_variance", "spectrum_sample", "GermanParams", "ChineseParams",
           "SNCFParams", "BANDS", "spectrum_psd", "spectrum_variance"]

#: German spectrum: A_v [m rad] by level, Omega_c, Omega_r [rad/m].
GERMAN = {"A_v": {"low": 4.032e-7, "high": 1.080e-6}, "omega_c": 0.8246, "omega_r": 0.0206}
#: TB/T 3352 ballastless vertical: branch breaks f [1/m], A_i [mm^2/(1/m) (1/m)^n], n_i.
CHINESE = {"breaks": (0.0187, 0.0474, 0.1533),
           "A": (1.0544e-5, 3.5588e-3, 1.9784e-2, 3.9488e-4),
           "n": (3.3891, 1.9271, 1.3643, 3.4516)}
#: SNCF: A [m^2/(1/m)] by level, n0 [1/m].
SNCF = {"A": {"good": 0.509 * 308e-6, "poor": 1.790 * 308e-6}, "n0": 0.0489}
#: Valid wavelength band [m] of each spectrum (enforced by the schemas).
BANDS = {"german": (0.5, 150.0), "chinese": (2.0, 200.0), "sncf": (2.0, 40.0)}


def german_psd(omega, level: str = "low"):
    """German vertical profile PSD S(Omega) [m^2/(rad/m)] at wavenumbers ``omega`` [rad/m].

    Parameters
    ----------
    omega : array_like
        Wavenumbers Omega [rad/m].
    level : {'low', 'high'}
        Interference level (selects A_v [m rad]).
    """
    om2 = np.asarray(omega, dtype=float) ** 2
    wc, wr = GERMAN["omega_c"], GERMAN["omega_r"]
    return GERMAN["A_v"][level] * wc**2 / ((om2 + wr**2) * (om2 + wc**2))


def german_variance(level: str, wavelength_min: float, wavelength_max: float) -> float:
    """``integral S dOmega`` [m^2] over a wavelength band, closed form by partial fractions.

    wc^2/((w^2+a^2)(w^2+b^2)) = wc^2/(b^2-a^2) [1/(w^2+a^2) - 1/(w^2+b^2)], a = Omega_r, b = Omega_c.
    """
    a, b = GERMAN["omega_r"], GERMAN["omega_c"]
    lo, hi = 2 * np.pi / wavelength_max, 2 * np.pi / wavelength_min

    def prim(w):
        return (np.arctan(w / a) / a - np.arctan(w / b) / b) * b**2 / (b**2 - a**2)

    return float(GERMAN["A_v"][level] * (prim(hi) - prim(lo)))


def _chinese_f(f):
    """TB/T 3352 S_f(f) [mm^2/(1/m)] at spatial frequencies f [1/m]."""
    f = np.asarray(f, dtype=float)
    i = np.searchsorted(np.asarray(CHINESE["breaks"]), f, side="right")
    return np.asarray(CHINESE["A"])[i] / f ** np.asarray(CHINESE["n"])[i]


def chinese_psd(omega):
    """TB/T 3352 ballastless vertical PSD S(Omega) [m^2/(rad/m)] at ``omega`` [rad/m].

    Parameters
    ----------
    omega : array_like
        Wavenumbers Omega [rad/m].
    """
    om = np.asarray(omega, dtype=float)
    return 1e-6 * _chinese_f(om / (2 * np.pi)) / (2 * np.pi)


def chinese_variance(wavelength_min: float, wavelength_max: float) -> float:
    """``integral S dOmega = 1e-6 integral S_f df`` [m^2] over a wavelength band (closed form)."""
    f_lo, f_hi = 1.0 / wavelength_max, 1.0 / wavelength_min
    edges = np.concatenate(([0.0], CHINESE["breaks"], [np.inf]))
    total = 0.0
    for A, n, e0, e1 in zip(CHINESE["A"], CHINESE["n"], edges[:-1], edges[1:]):
        a, b = max(f_lo, e0), min(f_hi, e1)
        if b > a:
            total += A * (a ** (1 - n) - b ** (1 - n)) / (n - 1)
    return 1e-6 * total


def sncf_psd(omega, level: str = "good"):
    """SNCF vertical PSD S(Omega) [m^2/(rad/m)] at ``omega`` [rad/m].

    Parameters
    ----------
    omega : array_like
        Wavenumbers Omega [rad/m].
    level : {'good', 'poor'}
        Track quality.
    """
    n = np.asarray(omega, dtype=float) / (2 * np.pi)
    return SNCF["A"][level] / (1.0 + n / SNCF["n0"]) ** 3 / (2 * np.pi)


def sncf_variance(level: str, wavelength_min: float, wavelength_max: float) -> float:
    """``integral S_n dn`` [m^2] over a band: A n0/2 [(1+n1/n0)^-2 - (1+n2/n0)^-2] (closed form)."""
    n0, A = SNCF["n0"], SNCF["A"][level]
    n1, n2 = 1.0 / wavelength_max, 1.0 / wavelength_min
    return float(A * n0 / 2 * ((1 + n1 / n0) ** -2 - (1 + n2 / n0) ** -2))


def spectrum_psd(model: str, omega, level: str | None = None):
    """S(Omega) [m^2/(rad/m)] of a named spectrum ("german", "chinese", "sncf").

    Parameters
    ----------
    model : {'german', 'chinese', 'sncf'}
        The spectrum.
    omega : array_like
        Wavenumbers Omega [rad/m].
    level : str, optional
        Level of the German ('low', 'high') or SNCF ('good', 'poor') spectrum; ignored for
        'chinese'.
    """
    if model == "german":
        return german_psd(omega, level)
    if model == "chinese":
        return chinese_psd(omega)
    if model == "sncf":
        return sncf_psd(omega, level)
    raise ValueError(f"model: {model!r} is not a spectrum; allowed: 'german', 'chinese', 'sncf'")


def spectrum_variance(model: str, wavelength_min: float, wavelength_max: float,
                      level: str | None = None) -> float:
    """Target variance [m^2] of a named spectrum over a wavelength band [m].

    Parameters
    ----------
    model : {'german', 'chinese', 'sncf'}
        The spectrum.
    wavelength_min, wavelength_max : float
        Shortest and longest wavelength of the band [m].
    level : str, optional
        Level of the German ('low', 'high') or SNCF ('good', 'poor') spectrum; ignored for
        'chinese'.
    """
    if model == "german":
        return german_variance(level, wavelength_min, wavelength_max)
    if model == "chinese":
        return chinese_variance(wavelength_min, wavelength_max)
    if model == "sncf":
        return sncf_variance(level, wavelength_min, wavelength_max)
    raise ValueError(f"model: {model!r} is not a spectrum; allowed: 'german', 'chinese', 'sncf'")


def spectrum_sample(psd, seed: int, wavelength_min: float, wavelength_max: float,
                    n_harmonics: int = 2000) -> HarmonicProfile:
    """A random profile of the one-sided PSD ``psd(omega)`` [m^2/(rad/m)] over a wavelength band.

    ``n_harmonics`` equal wavenumber bands of [2 pi/lambda_max, 2 pi/lambda_min], harmonic at each
    mid-point with ``a_k = sqrt(2 S dOmega)``, phases ~ U(0, 2 pi) from ``default_rng(seed)``
    (the FRA sampler's rule, so the expected mean square is ``sum S dOmega``, the midpoint rule
    for ``integral S dOmega``). The sum repeats every 2 pi / dOmega metres.

    Parameters
    ----------
    psd : callable
        ``psd(omega) -> S``: one-sided PSD [m^2/(rad/m)] at wavenumbers [rad/m].
    seed : int
        Seed of the random phases.
    wavelength_min, wavelength_max : float
        Shortest and longest wavelength of the band [m].
    n_harmonics : int
        Number of harmonics [-].
    """
    lo, hi = 2 * np.pi / wavelength_max, 2 * np.pi / wavelength_min
    d_om = (hi - lo) / n_harmonics
    om = lo + (np.arange(n_harmonics) + 0.5) * d_om
    phases = np.random.default_rng(seed).uniform(0.0, 2 * np.pi, n_harmonics)
    return HarmonicProfile(np.sqrt(2.0 * psd(om) * d_om), om, phases)


class _SpectrumBase(Params):
    seed: Annotated[int, Field(ge=0, le=MAX_SEED)] = Field(1, description="random seed of the phases")
    n_harmonics: Annotated[int, Field(ge=16, le=200000)] = Field(2000, description="number of harmonics")
    fade_in: NonNegative = Field(5.0, description="half-cosine fade-in length after x_start [m]")

    @model_validator(mode="after")
    def _band(self):
        lo, hi = BANDS[self.model]
        if self.wavelength_min >= self.wavelength_max:
            raise ValueError(f"@wavelength_min: {self.wavelength_min} m must be below wavelength_max "
                             f"= {self.wavelength_max} m")
        if self.wavelength_min < lo * (1 - 1e-12):
            raise ValueError(f"@wavelength_min: {self.wavelength_min} m is below the {self.model} "
                             f"spectrum's valid band {lo}-{hi} m")
        if self.wavelength_max > hi * (1 + 1e-12):
            raise ValueError(f"@wavelength_max: {self.wavelength_max} m is above the {self.model} "
                             f"spectrum's valid band {lo}-{hi} m")
        return self

    def psd(self, omega):
        """S(Omega) [m^2/(rad/m)] of this spectrum at ``omega`` [rad/m]."""
        return spectrum_psd(self.model, omega, getattr(self, "level", None))

    def variance(self) -> float:
        """Target variance [m^2] over this schema's band."""
        return spectrum_variance(self.model, self.wavelength_min, self.wavelength_max,
                                 getattr(self, "level", None))

    def sample(self) -> HarmonicProfile:
        """The random profile r(x) [m] of this schema."""
        return spectrum_sample(self.psd, self.seed, self.wavelength_min, self.wavelength_max,
                               self.n_harmonics)


class GermanParams(_SpectrumBase):
    """German vertical track spectrum (low / high interference), harmonic superposition."""

    model: Literal["german"] = "german"
    level: Literal["low", "high"] = Field("low", description="'low' or 'high' interference (A_v = 4.032e-7 / 1.080e-6 m rad)")
    wavelength_min: Positive = Field(3.0, description="shortest wavelength [m], >= 0.5")
    wavelength_max: Positive = Field(150.0, description="longest wavelength [m], <= 150")


class ChineseParams(_SpectrumBase):
    """TB/T 3352-2014 ballastless-track vertical spectrum, harmonic superposition."""

    model: Literal["chinese"] = "chinese"
    wavelength_min: Positive = Field(2.0, description="shortest wavelength [m], >= 2")
    wavelength_max: Positive = Field(200.0, description="longest wavelength [m], <= 200")


class SNCFParams(_SpectrumBase):
    """SNCF vertical track spectrum (good / poor track), harmonic superposition."""

    model: Literal["sncf"] = "sncf"
    level: Literal["good", "poor"] = Field("good", description="'good' or 'poor' track (A = 0.509 / 1.790 x 308e-6 m^2/(1/m))")
    wavelength_min: Positive = Field(2.0, description="shortest wavelength [m], >= 2")
    wavelength_max: Positive = Field(40.0, description="longest wavelength [m], <= 40")
