"""Rail irregularity: PSD laws, random sample generation and profiles from file.

The irregularity r(x) is the rail-top elevation deviation, positive upward (docs/model.md §1). A
profile object is a callable ``r(x)`` on absolute track coordinates [m], so the same seed gives the
same track whatever the speed.
"""

from __future__ import annotations

import io
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..case.registry import IRREGULARITIES, IrregularityContext
from ..errors import CaseError
from .irregularity_params import FRAParams, NoIrregularityParams, ProfileParams

__all__ = ["FRA_AV", "FRA_OMEGA_C", "fra_psd", "fra_variance", "HarmonicProfile",
           "TabulatedProfile", "ZeroProfile", "FadedProfile", "build_irregularity", "fra_sample",
           "IrregularityContext"]

#: FRA vertical-profile roughness A_v per class [m^2 rad/m] (docs/model.md §6; cm^2 x 1e-4).
FRA_AV = {1: 1.2107e-4, 2: 1.0181e-4, 3: 0.6816e-4, 4: 0.5376e-4, 5: 0.2095e-4, 6: 0.0339e-4}
#: FRA cut-off wavenumber Omega_c [rad/m].
FRA_OMEGA_C = 0.8245
_FRA_K = 0.25


def fra_psd(omega, grade: int):
    """One-sided FRA vertical profile PSD ``S(Omega)`` [m^2/(rad/m)] at wavenumbers [rad/m].

    ``S = k A_v Omega_c^2 / (Omega^2 (Omega^2 + Omega_c^2))`` with k = 0.25 (docs/model.md §6).

    Parameters
    ----------
    omega : float or array_like
        Spatial wavenumber(s) Omega [rad/m], > 0 (the PSD is infinite at 0).
    grade : int
        FRA track class 1-6 (a key of ``FRA_AV``; 6 is the smoothest).

    Returns
    -------
    float or ndarray
        ``S(Omega)`` [m^2/(rad/m)], same shape as ``omega``.
    """
    om = np.asarray(omega, dtype=float)
    return _FRA_K * FRA_AV[grade] * FRA_OMEGA_C**2 / (om**2 * (om**2 + FRA_OMEGA_C**2))


def fra_variance(grade: int, wavelength_min: float, wavelength_max: float) -> float:
    """Variance ``∫ S dOmega`` of the FRA profile over a wavelength band [m^2] (closed form).

    Parameters
    ----------
    grade : int
        FRA track class 1-6 (a key of ``FRA_AV``).
    wavelength_min, wavelength_max : float
        Shortest and longest wavelength of the band [m], 0 < wavelength_min < wavelength_max;
        the integral runs over Omega from 2 pi/wavelength_max to 2 pi/wavelength_min [rad/m].
    """
    a, b = 2 * np.pi / wavelength_max, 2 * np.pi / wavelength_min
    wc = FRA_OMEGA_C

    def antideriv(w):  # ∫ wc^2 / (w^2 (w^2 + wc^2)) dw = -1/w - atan(w/wc)/wc
        return -1.0 / w - np.arctan(w / wc) / wc

    return _FRA_K * FRA_AV[grade] * (antideriv(b) - antideriv(a))


@dataclass(frozen=True)
class ZeroProfile:
    """A smooth rail: r(x) = 0."""

    def __call__(self, x):
        return np.zeros_like(np.asarray(x, dtype=float))


@dataclass(frozen=True)
class HarmonicProfile:
    """``r(x) = sum_k a_k cos(Omega_k x + phi_k)`` (harmonic superposition)."""

    amplitudes: np.ndarray
    wavenumbers: np.ndarray
    phases: np.ndarray

    def sampled(self, lo: float, hi: float, points_per_wavelength: int = 64):
        """A cubic-spline copy on [lo, hi] [m], much cheaper than the sum for long runs.

        The sum is evaluated exactly on a grid of at least ``points_per_wavelength`` points per
        shortest wavelength (relative spline error ~1e-6 of the shortest wave at 64 points): for
        equally spaced wavenumbers by one inverse FFT, otherwise directly.
        """
        from scipy.interpolate import CubicSpline

        om = np.sort(self.wavenumbers)
        h_max = 2 * np.pi / om.max() / points_per_wavelength
        d_om = np.diff(om)
        xs = None
        if om.size > 1 and np.allclose(d_om, d_om[0], rtol=1e-9, atol=0.0):
            xs, rs = self._grid_fft(lo, hi, h_max, float(d_om[0]))
        if xs is None:
            xs = np.linspace(lo, hi, max(4, int(np.ceil((hi - lo) / h_max)) + 1))
            rs = self(xs)
        return CubicSpline(xs, rs, extrapolate=False)

    def _grid_fft(self, lo, hi, h_max, d_om):
        """The sum on ``x_j = lo + j h``, ``h = 2 pi / (M d_om)``, by one inverse FFT of length M.

        ``sum_k c_k e^{i (w_0 + k dw) x_j} = e^{i w_0 x_j} sum_k (c_k e^{i k dw lo}) e^{2 pi i k j / M}``.
        Returns (None, None) when [lo, hi] is longer than one period of the sum.
        """
        order = np.argsort(self.wavenumbers)
        om, amp, phi = self.wavenumbers[order], self.amplitudes[order], self.phases[order]
        n = om.size
        m = 1 << int(np.ceil(np.log2(max(n, 2 * np.pi / (h_max * d_om)))))
        h = 2 * np.pi / (m * d_om)
        npts = int(np.ceil((hi - lo) / h)) + 2
        if npts > m:
            return None, None
        c = np.zeros(m, dtype=complex)
        c[:n] = amp * np.exp(1j * (phi + np.arange(n) * d_om * lo))
        xs = lo + h * np.arange(npts)
        z = np.fft.ifft(c)[:npts] * m
        return xs, np.real(np.exp(1j * om[0] * xs) * z)

    def __call__(self, x):
        x = np.asarray(x, dtype=float)
        flat = x.ravel()
        out = np.empty(flat.size)
        chunk = max(1, 2_000_000 // max(1, self.wavenumbers.size))
        for s in range(0, flat.size, chunk):
            arg = np.outer(flat[s:s + chunk], self.wavenumbers) + self.phases
            out[s:s + chunk] = np.cos(arg) @ self.amplitudes
        return out.reshape(x.shape)


@dataclass(frozen=True)
class TabulatedProfile:
    """Linear interpolation of tabulated (x, r) points [m]."""

    x: np.ndarray
    r: np.ndarray

    def __call__(self, x):
        return np.interp(np.asarray(x, dtype=float), self.x, self.r)


@dataclass(frozen=True)
class FadedProfile:
    """``w(x) r(x)`` with a half-cosine window rising from 0 at ``x0`` to 1 at ``x0 + length``."""

    profile: object
    x0: float
    length: float

    def window(self, x):
        x = np.asarray(x, dtype=float)
        if self.length <= 0:
            return np.ones_like(x)
        s = np.clip((x - self.x0) / self.length, 0.0, 1.0)
        return 0.5 - 0.5 * np.cos(np.pi * s)

    def __call__(self, x):
        return self.window(x) * self.profile(x)

    def sampled(self, lo: float, hi: float):
        """The same fade over a cheaper sampled copy of the inner profile (if it has one)."""
        inner = getattr(self.profile, "sampled", None)
        return FadedProfile(inner(lo, hi), self.x0, self.length) if inner else self


def fra_sample(grade: int, seed: int, wavelength_min: float, wavelength_max: float,
               n_harmonics: int = 2000) -> HarmonicProfile:
    """A random FRA profile: ``a_k = sqrt(2 S(Omega_k) dOmega)``, ``phi_k ~ U(0, 2 pi)``.

    Wavenumbers are the mid-points of ``n_harmonics`` equal bands of [2 pi/lambda_max,
    2 pi/lambda_min]; the phases come from ``numpy.random.default_rng(seed)``.

    Parameters
    ----------
    grade : int
        FRA track class 1-6 (a key of ``FRA_AV``).
    seed : int
        Seed of the random phases; the same seed gives the same profile.
    wavelength_min, wavelength_max : float
        Shortest and longest wavelength lambda_min, lambda_max of the profile [m].
    n_harmonics : int
        Number of harmonics [-].

    Returns
    -------
    HarmonicProfile
        ``r(x)`` [m], positive upward, at absolute track coordinates x [m].
    """
    lo, hi = 2 * np.pi / wavelength_max, 2 * np.pi / wavelength_min
    d_om = (hi - lo) / n_harmonics
    om = lo + (np.arange(n_harmonics) + 0.5) * d_om
    phases = np.random.default_rng(seed).uniform(0.0, 2 * np.pi, n_harmonics)
    return HarmonicProfile(np.sqrt(2.0 * fra_psd(om, grade) * d_om), om, phases)


def _read_profile(p: ProfileParams, base_dir: Path, key: str = "irregularity") -> TabulatedProfile:
    """The (x, r) table of a profile CSV; one :class:`CaseError` naming ``<key>.file`` lists every
    problem of the numbers (non-finite rows, x not increasing)."""
    path = (base_dir / p.file) if not Path(p.file).is_absolute() else Path(p.file)
    fkey = f"{key}.file"
    if not path.is_file():
        raise CaseError(f"{fkey}: {str(path)!r} does not exist", key=fkey)
    try:
        text = path.read_text(encoding="utf-8")
    except (UnicodeDecodeError, OSError) as exc:
        raise CaseError(f"{fkey}: {path.name} is not readable UTF-8 text ({exc})", key=fkey) from None
    first = text.splitlines()[0] if text.strip() else ""
    try:
        np.array(first.split(","), dtype=float)
        header = 0                                   # no header line: the first row is data
    except ValueError:
        header = 1
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")          # an empty file: reported below
            data = np.loadtxt(io.StringIO(text), delimiter=",", skiprows=header, ndmin=2)
    except ValueError as exc:
        raise CaseError(f"{fkey}: {path.name} is not a CSV of numbers (after an optional header "
                        f"line) with columns x [m], r [m] ({exc})", key=fkey) from None
    if data.shape[1] < 2:
        raise CaseError(f"{fkey}: {path.name} needs two columns, x [m] and r [m] "
                        f"(found {data.shape[1]})", key=fkey)
    if data.shape[0] < 2:
        raise CaseError(f"{fkey}: {path.name} needs at least two rows of x, r",
                        key=fkey)
    x, r = data[:, 0], data[:, 1]
    problems = []
    bad = np.flatnonzero(~np.all(np.isfinite(data[:, :2]), axis=1))
    if bad.size:
        problems.append(f"{fkey}: {path.name} contains non-finite values (row "
                        + ", ".join(str(k + 1) for k in bad[:5]) + (" ..." if bad.size > 5 else "") + ")")
    order = np.flatnonzero(~(np.diff(x) > 0) & np.isfinite(x[1:]) & np.isfinite(x[:-1]))
    if order.size:
        k = int(order[0])
        more = f" (and {order.size - 1} more rows)" if order.size > 1 else ""
        problems.append(f"{fkey}: x must be strictly increasing; row {k + 2} (x = {x[k + 1]}) "
                        f"follows x = {x[k]}{more}")
    if problems:
        raise CaseError(problems, key=fkey)
    return TabulatedProfile(x, r)


def build_irregularity(params, x_start: float, base_dir: Path = Path("."), *, x_end: float | None = None,
                       wheel_radius: float | None = None, key: str = "irregularity"):
    """The source of one irregularity model (its registered builder with an :class:`IrregularityContext`).

    Parameters
    ----------
    params : pydantic model
        Validated parameters of a registered irregularity model.
    x_start : float
        Leading wheel's position at t = 0 [m]: random profiles fade in from here over ``fade_in``.
    base_dir : pathlib.Path
        Folder that profile and roughness files are relative to.
    x_end : float, optional
        Leading wheel's last position [m].
    wheel_radius : float, optional
        Nominal wheel radius [m] (for wheel defects that do not give their own).
    key : str
        Dotted case key of the source, for error messages.

    Returns
    -------
    callable or metrovib.excitation.WheelSource
        A track source ``r(x)`` [m, + upward] of positions [m], or a wheel source ``r(s)`` of a
        wheel's own travel s [m] (``kind == "wheel"``).
    """
    ctx = IrregularityContext(float(x_start), x_end, Path(base_dir), wheel_radius, key)
    return IRREGULARITIES.build(params, ctx)


def _build_fra(p: FRAParams, ctx: IrregularityContext):
    sample = fra_sample(p.grade, p.seed, p.wavelength_min, p.wavelength_max, p.n_harmonics)
    return FadedProfile(sample, ctx.x_start, p.fade_in)


def _build_profile(p: ProfileParams, ctx: IrregularityContext):
    return FadedProfile(_read_profile(p, ctx.base_dir, ctx.key), ctx.x_start, p.fade_in)


IRREGULARITIES.register("none", NoIrregularityParams, lambda p, ctx: ZeroProfile(), builtin=True)
IRREGULARITIES.register("fra", FRAParams, _build_fra, builtin=True)
IRREGULARITIES.register("profile", ProfileParams, _build_profile, builtin=True)
