"""Vibration assessment of a result: levels, excitation mechanisms and the irregularity PSD.

Works on the :class:`xarray.Dataset` of a result file (:func:`metrovib.open_result`), so any saved
run can be assessed later. Pure numbers, no plotting (figures: :mod:`metrovib.report.figures`;
HTML: :mod:`metrovib.report.html`):

- :func:`assess` computes everything the report shows: per-probe one-third-octave levels, VLz,
  VLz,max, W_k-weighted acceleration, FTA velocity level, dominant frequencies
  (:func:`probe_levels`); the excitation mechanisms (fastener passing harmonics, the P2
  wheel-track resonance, track resonances and receptances, from :mod:`metrovib.assess.receptance`:
  :func:`mechanisms`); the irregularity PSD against its target spectrum; the force series;
- :func:`band_table` is the one-third-octave table (``metrovib spectra``).

Record length and bands: :mod:`metrovib.assess.record_levels` (band levels without the leakage of the
record's ends; FTA level and a_w over ``[assessment] vibration_bands``, VLz over GB 10071's 1-80 Hz).
"""

from __future__ import annotations

import logging
import tomllib
from dataclasses import dataclass, field

import numpy as np

from . import bands as B, spectra as S, weighting as W
from .record_levels import FMAX, FMIN, case_assessment, record_awk, record_band_levels, record_fta_level, vlz_from_bands

__all__ = ["ProbeLevels", "Mechanisms", "Assessment", "assess", "probe_levels", "mechanisms",
           "record_band_levels", "profile_psd", "target_psd", "band_table", "rebuild_case",
           "excitation_sources"]

log = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class ProbeLevels:
    """Levels of one probe's record (acceleration in m/s^2, velocity in m/s).

    ``bands`` / ``velocity_bands``: :class:`metrovib.spectra.ThirdOctaveResult` [dB re 1e-6 m/s^2]
    and [VdB re 1e-6 in/s]; ``vlz``, ``vlz_max`` [dB]; ``awk`` [m/s^2]; ``fta_vdb`` [VdB];
    ``dominant``: ``(f [Hz], amplitude [m/s^2])`` of the amplitude spectrum, largest first.
    """

    probe: int
    layer: str
    x: float
    peak_displacement: float
    peak_acceleration: float
    rms_acceleration: float
    bands: object
    velocity_bands: object
    vlz: float
    vlz_max: float
    awk: float
    fta_vdb: float
    dominant: list

    @property
    def label(self) -> str:
        return f"{self.layer} @ {self.x:g} m"

    @property
    def z_weighted_db(self) -> np.ndarray:
        """Band level + Z weight for the 1-80 Hz bands, NaN above [dB]."""
        nom = self.bands.centres_nominal
        out = np.full(nom.size, np.nan)
        ok = nom <= 80.0
        out[ok] = self.bands.level_db[ok] + W.z_weighting_db(nom[ok])
        return out

    @property
    def max_band(self) -> tuple[float, float]:
        """``(nominal centre [Hz], level [dB])`` of the loudest band."""
        k = int(np.nanargmax(self.bands.level_db))
        return float(self.bands.centres_nominal[k]), float(self.bands.level_db[k])


@dataclass(frozen=True, eq=False)
class Mechanisms:
    """Excitation and resonance frequencies of the case [Hz] (NaN / empty where not applicable)."""

    speed: float
    support_spacing: float
    contact_layer: str
    passing_frequency: float
    p2: object = None                      # receptance.WheelTrackResonance
    track_resonances: dict = field(default_factory=dict)   # layer -> [(f, |H|)]
    contact_stiffness: float = float("nan")
    static_stiffness: float = float("nan")
    receptance_x: float = float("nan")
    receptance_freqs: np.ndarray | None = None
    receptances: dict = field(default_factory=dict)         # label -> complex array

    def harmonics(self, fmax: float = 250.0) -> np.ndarray:
        if not np.isfinite(self.passing_frequency) or self.passing_frequency <= 0:
            return np.zeros(0)
        return self.passing_frequency * np.arange(1, int(fmax / self.passing_frequency) + 1)


@dataclass(frozen=True, eq=False)
class Assessment:
    """Everything the report shows, computed from one result dataset."""

    name: str
    case: object
    fs: float
    duration: float
    probes: list
    mechanisms: Mechanisms
    profile: dict
    counters: dict
    forces: dict
    sources: list = field(default_factory=list)     # one dict per excitation source (excitation_sources)


def rebuild_case(ds, base_dir="."):
    """The validated case of a result (``ds.attrs["case"]``, or the resolved case's TOML text).

    If the case cannot be rebuilt where it is read (e.g. a profile file that is not at hand), the
    irregularity is replaced by ``none``: the track, vehicle and contact are what the assessment
    needs from it. A case written by an earlier metrovib whose ``propagation.fmax`` cuts the
    ``[assessment]`` vibration bands is rebuilt without that fmax (the receivers it carries were
    computed with it; a new propagation takes the default).
    """
    from ..case.config import case_from_dict
    from ..errors import CaseError

    data = tomllib.loads(ds if isinstance(ds, str) else ds.attrs["case"])
    try:
        return case_from_dict(data, base_dir)
    except CaseError as exc:
        if any(m.startswith("propagation.fmax:") for m in exc.messages):
            log.warning("case rebuilt without its propagation.fmax (%s)", exc)
            data.get("propagation", {}).pop("fmax", None)
            try:
                return case_from_dict(data, base_dir)
            except CaseError as again:
                exc = again
        log.warning("case rebuilt without its irregularity (%s)", exc)
        data["irregularity"] = {"model": "none"}
        return case_from_dict(data, base_dir)


def _padded(x, fs, seconds):
    n = int(np.ceil(seconds * fs))
    return np.concatenate([x, np.zeros(max(0, n - x.size))])


def probe_levels(ds, i: int) -> ProbeLevels:
    """:class:`ProbeLevels` of probe ``i`` of a result dataset."""
    t = ds["time"].values
    fs = S.sampling_rate(t)
    a = ds["acceleration"].values[:, i].astype(float)
    v = ds["velocity"].values[:, i].astype(float)
    d = ds["displacement"].values[:, i]
    edges = case_assessment(ds.attrs.get("case")).edges("vibration")
    bands = record_band_levels(a, fs)
    vel_bands = record_band_levels(v, fs, ref=W.V_REF_FTA)
    long = _padded(a, fs, 6.0)                   # >= 4.3 s for the 1 Hz band, >= the 1 s window
    fmax_dom = min(250.0, 0.4 * fs)
    return ProbeLevels(
        probe=i, layer=str(ds["probe_layer"].values[i]), x=float(ds["probe_x"].values[i]),
        peak_displacement=float(np.max(np.abs(d))), peak_acceleration=float(np.max(np.abs(a))),
        rms_acceleration=float(np.sqrt(np.mean(a ** 2))), bands=bands, velocity_bands=vel_bands,
        vlz=vlz_from_bands(bands), vlz_max=W.vlz_max(long, fs)[0],
        awk=record_awk(a, fs, edges),
        fta_vdb=record_fta_level(long, fs, acceleration=True, edges=edges),
        dominant=S.dominant_frequencies(a, fs, n=3, fmin=2.0, fmax=fmax_dom,
                                        min_separation=max(2.0, 4 * fs / a.size)))


def mechanisms(case, ds=None, x=None) -> Mechanisms:
    """Passing frequency, P2 resonance, track resonances and receptances of a case (no time stepping)."""
    from ..track.forms import build_track
    from ..vehicle.quarter_car import build_vehicle
    from . import receptance as R
    from . import resonance as RS

    track = build_track(case.track)
    veh = build_vehicle(case.vehicle)
    x = 0.5 * track.length if x is None else float(x)
    spacing = track.fastener_spacing
    freqs = np.geomspace(1.0, 2000.0, 400)
    rec, res = _receptance_curves(track, x, freqs)
    k_s = R.static_stiffness(track, track.contact_layer, x)
    p2, k_c = None, float("nan")
    if veh.prescribed_force is None:
        k_c = _contact_stiffness(case, veh, ds)
        p2 = RS.wheel_track_resonance(track, veh, k_c, x)
    return Mechanisms(speed=case.run.speed, support_spacing=spacing, contact_layer=track.contact_layer,
                      passing_frequency=case.run.speed / spacing if np.isfinite(spacing) else np.nan,
                      p2=p2, track_resonances=res, contact_stiffness=k_c, static_stiffness=k_s,
                      receptance_x=x, receptance_freqs=freqs, receptances=rec)


def _receptance_curves(track, x, freqs):
    """Receptances [m/N] at ``freqs`` [Hz] for the report and the peaks of each.

    Returns ``(curves, peaks)``: ``curves`` maps a label to the complex receptance (rail point
    receptance over a support at ``x`` and mid-bay, transfer receptances rail -> each lower
    layer); ``peaks`` maps a layer to its resonance peaks ``[(f [Hz], |H| [m/N])]``.
    """
    from . import receptance as R
    from . import resonance as RS

    top = track.contact_layer
    bay = track.fastener_spacing if np.isfinite(track.fastener_spacing) else track.element_length
    layers = [top] + [lay for lay in track.layers if lay != top]
    over = R.receptances(track, top, x, freqs, [(lay, x) for lay in layers])
    mid = R.receptance(track, top, x + bay / 2, freqs)
    rec = {f"{top} point, over a support (x = {x:g} m)": over[:, 0],
           f"{top} point, mid-bay (x = {x + bay / 2:g} m)": mid}
    res = {top: RS.resonance_peaks(freqs, over[:, 0])}
    for j, lay in enumerate(layers[1:], start=1):
        rec[f"transfer {top} → {lay}"] = over[:, j]
        res[lay] = RS.resonance_peaks(freqs, over[:, j])
    return rec, res


def _contact_stiffness(case, veh, ds=None) -> float:
    """Contact stiffness [N/m] linearised at the static wheel load (from the result if it has it)."""
    from ..vehicle.contact import build_contact

    law = build_contact(case.contact)
    p0 = float(ds.attrs.get("counter_static_contact_force", np.nan)) if ds is not None else np.nan
    if not np.isfinite(p0):
        p0 = case.run.gravity * veh.total_mass / veh.n_wheels
    return float(law.stiffness(law.compression(p0)))


def profile_psd(x, r, nperseg=None):
    """One-sided PSD ``S(Omega)`` [m^2/(rad/m)] of a profile sampled uniformly in x [m].

    Welch in cycles/m (``G(n)`` [m^2/(cycle/m)]), then ``Omega = 2 pi n`` and ``S = G / (2 pi)``
    so that ``integral S dOmega = integral G dn`` (reference-values.md §1.3, pitfall 2).

    Returns
    -------
    omega : ndarray [rad/m]
    psd : ndarray [m^2/(rad/m)]
    """
    x = np.asarray(x, dtype=float)
    dx = float(np.mean(np.diff(x)))
    n, g = S.psd_welch(np.asarray(r, dtype=float), 1.0 / dx, nperseg=nperseg)
    return 2 * np.pi * n[1:], g[1:] / (2 * np.pi)


def target_psd(irregularity, omega):
    """The PSD [m^2/(rad/m)] the case's irregularity model samples, NaN outside its band.

    ``fra``: the FRA law in [2 pi/lambda_max, 2 pi/lambda_min]; ``roughness``: FRA part plus
    roughness; ``german``, ``chinese``, ``sncf``: their spectra in their bands; a tuple of sources:
    the sum of their targets; other models have no target (None).
    """
    from ..excitation import spectrum_psd
    from ..excitation.irregularity import fra_psd
    from ..excitation.roughness import roughness_psd

    om = np.asarray(omega, dtype=float)

    def band(lo_lam, hi_lam, psd):          # psd(om) evaluated within the band only (tables end there)
        inside = (om >= 2 * np.pi / hi_lam) & (om <= 2 * np.pi / lo_lam)
        s = np.zeros(om.shape)
        s[inside] = psd(om[inside])
        return s, inside

    if isinstance(irregularity, (tuple, list)):          # several sources: the sum of their targets
        parts = [t for t in (target_psd(q, om) for q in irregularity) if t is not None]
        if not parts:
            return None
        total = np.nansum(np.stack(parts), axis=0)
        return np.where(np.all(np.isnan(np.stack(parts)), axis=0), np.nan, total)
    p = irregularity
    if p.model in ("german", "chinese", "sncf"):
        level = getattr(p, "level", None)
        s, inside = band(p.wavelength_min, p.wavelength_max, lambda w: spectrum_psd(p.model, w, level))
    elif p.model == "fra":
        s, inside = band(p.wavelength_min, p.wavelength_max, lambda w: fra_psd(w, p.grade))
    elif p.model == "roughness":
        s, inside = band(p.wavelength_min, p.wavelength_max, lambda w: roughness_psd(w, p.spectrum, p.offset_db))
        if p.fra_grade:
            s2, in2 = band(p.fra_wavelength_min, p.fra_wavelength_max, lambda w: fra_psd(w, p.fra_grade))
            s, inside = s + s2, inside | in2
    else:
        return None
    return np.where(inside, s, np.nan)


def _profile(ds, case) -> dict:
    x = ds["wheel_position"].values[:, 0]
    r = ds["irregularity_at_wheel"].values[:, 0]
    fade = getattr(case.irregularity, "fade_in", 0.0)
    keep = x >= x[0] + fade
    out = {"x": x, "r": r, "fade_end": x[0] + fade, "omega": None, "psd": None, "target": None,
           "sigma": float(np.std(r[keep])) if keep.sum() > 1 else float("nan"), "sigma_target": None}
    if case.irregularity.model == "none" or keep.sum() < 64 or np.ptp(r[keep]) == 0:
        return out
    om, s = profile_psd(x[keep], r[keep])
    out.update(omega=om, psd=s, target=target_psd(case.irregularities if len(case.irregularities) > 1
                                                  else case.irregularity, om))
    p = case.irregularity
    if p.model == "fra":
        from ..excitation.irregularity import fra_variance
        out["sigma_target"] = float(np.sqrt(fra_variance(p.grade, p.wavelength_min, p.wavelength_max)))
    return out


def excitation_sources(ds, case) -> list:
    """One dict per excitation source: ``key``, ``model``, ``where`` (text), ``extent`` (x range [m]
    of a local rail defect, else None) and ``peak`` (largest contact force [N] while a wheel is on
    the defect, or, for a wheel defect, within its half-width of a pass; None for spectra)."""
    from ..case.config import source_keys
    from ..excitation.irregularity import build_irregularity

    xw = ds["wheel_position"].values
    p = ds["contact_force"].values
    out = []
    radius = getattr(case.contact, "wheel_radius", None)
    for key, params in zip(source_keys(case), case.irregularities):
        try:
            src = build_irregularity(params, case.run.x_start, case.base_dir, x_end=case.run.x_end,
                                     wheel_radius=radius, key=key)
        except Exception:                                    # e.g. a profile file not at hand
            src = None
        row = {"key": key, "model": params.model, "where": "along the track", "extent": None, "peak": None}
        if getattr(src, "kind", "track") == "wheel" and not hasattr(src, "centre"):
            row["where"] = f"wheels {getattr(params, 'wheels', 'all')}, one realisation each, every {src.period:.3f} m of travel"
        elif getattr(src, "kind", "track") == "wheel":
            wheels = list(src.wheels(xw.shape[1]))
            s = xw - xw[0]
            u = np.mod(s - src.centre + 0.5 * src.period, src.period) - 0.5 * src.period
            on = np.abs(u) <= max(src.half_width, 1e-9)
            sel = np.zeros_like(on)
            sel[:, wheels] = on[:, wheels]
            row["where"] = f"wheel {params.wheel}, every {src.period:.3f} m of travel"
            row["peak"] = float(p[sel].max()) if sel.any() else None
        elif getattr(src, "extent", None) is not None:
            lo, hi = src.extent
            on = (xw >= lo) & (xw <= min(hi, float(xw.max()) + 1.0))
            if not np.isfinite(hi):
                on = (xw >= lo) & (xw <= lo + 1.0)
            row["extent"] = (float(lo), float(hi))
            row["where"] = f"x = {lo:g} .. {hi:g} m" if np.isfinite(hi) else f"x >= {lo:g} m"
            row["peak"] = float(p[on].max()) if on.any() else None
        out.append(row)
    return out


def _forces(ds) -> dict:
    """Force series of the result; per-probe series kept once per distinct probe x."""
    out = {}
    xs = ds["probe_x"].values if "probe_x" in ds else np.zeros(0)
    first = [i for i in range(xs.size) if not np.any(np.isclose(xs[:i], xs[i]))]
    for name in ("ground_force", "ground_force_per_metre", "pad_force"):
        if name in ds:
            y = np.asarray(ds[name].values, dtype=float)
            out[name] = y if y.ndim == 1 else y[:, first]
    out["x"] = xs[first]
    return out


def assess(ds, base_dir=".") -> Assessment:
    """Compute the whole assessment of a result dataset (see the module docstring)."""
    case = rebuild_case(ds, base_dir)
    t = ds["time"].values
    fs = S.sampling_rate(t)
    n_probe = ds.sizes.get("probe", 0)
    probes = [probe_levels(ds, i) for i in range(n_probe)]
    top = _contact_layer(case)
    rail = [p for p in probes if p.layer == top]
    mid = 0.5 * case.track.length
    x_rec = min(rail, key=lambda p: abs(p.x - mid)).x if rail else None
    counters = {k[len("counter_"):]: v for k, v in ds.attrs.items() if k.startswith("counter_")}
    return Assessment(name=ds.attrs.get("name", "") or case.name or "metrovib", case=case, fs=fs,
                      duration=float(t[-1] - t[0]), probes=probes,
                      mechanisms=mechanisms(case, ds, x_rec), profile=_profile(ds, case),
                      counters=counters, forces=_forces(ds), sources=excitation_sources(ds, case))


def _contact_layer(case) -> str:
    from ..track.forms import build_track

    return build_track(case.track).contact_layer


def band_table(ds_or_assessment):
    """One row per probe and band: ``probe``, ``band_centre_hz``, ``acceleration_level_db``
    (re 1e-6 m/s^2), ``vlz_weighted_db`` (level + ISO 2631-1:1985 Z weight; empty above 80 Hz)."""
    import pandas as pd

    probes = (ds_or_assessment.probes if isinstance(ds_or_assessment, Assessment)
              else [probe_levels(ds_or_assessment, i) for i in range(ds_or_assessment.sizes["probe"])])
    rows = []
    for p in probes:
        for fc, lev, lz in zip(p.bands.centres_nominal, p.bands.level_db, p.z_weighted_db):
            rows.append({"probe": p.probe, "band_centre_hz": float(fc),
                         "acceleration_level_db": float(lev), "vlz_weighted_db": float(lz)})
    return pd.DataFrame(rows, columns=["probe", "band_centre_hz", "acceleration_level_db",
                                       "vlz_weighted_db"])
