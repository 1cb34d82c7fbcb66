"""Figures of the vibration report: matplotlib figures of an :class:`metrovib.assess.Assessment`.

Each ``fig_*`` function takes a figure factory (:func:`metrovib.report.style.styled`), the
assessment and, where it draws time series, the result dataset, and returns a
:class:`matplotlib.figure.Figure`; :func:`png` turns a figure into the base64 PNG text that
:mod:`metrovib.report.html` inlines. No pyplot state, no backend switch, no global style.
"""

from __future__ import annotations

import base64
import io

import numpy as np

from ..assess import bands as B
from ..assess import spectra as S
from ..assess import weighting as W
from ..assess.assessment import Assessment, Mechanisms, _padded

__all__ = ["png", "fig_irregularity", "fig_contact_force", "fig_probes", "fig_spectra",
           "fig_bands", "fig_velocity_bands", "fig_receptance", "fig_forces"]

_GB_LINES = (("residential_cultural_educational", 0), ("mixed_commercial", 0),
             ("railway_trunk_line", 0))          # (zone, 0 = day limit) drawn on the band figure
_FTA_LINES = ((1, "frequent"), (2, "frequent"), (3, "frequent"))


_COLORS = ("#1f4e79", "#c55a11", "#548235", "#7030a0", "#bf9000", "#2e75b6")


def png(fig) -> str:
    """The figure as base64-encoded PNG text (ASCII)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _envelope(x, y, n=2500):
    """Min/max envelope of a long series in ``n`` chunks (keeps the peaks, draws ~2n points)."""
    x, y = np.asarray(x), np.asarray(y)
    if y.size <= 4 * n:
        return x, y
    m = y.size // n
    yc = y[: m * n].reshape(n, m)
    xc = x[: m * n].reshape(n, m)
    lo, hi = yc.argmin(axis=1), yc.argmax(axis=1)
    first = np.minimum(lo, hi)
    second = np.maximum(lo, hi)
    rows = np.arange(n)
    xs = np.column_stack([xc[rows, first], xc[rows, second]]).ravel()
    ys = np.column_stack([yc[rows, first], yc[rows, second]]).ravel()
    return xs, ys


def fig_irregularity(plt, a: Assessment):
    pr = a.profile
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 3.4), constrained_layout=True)
    ax1.plot(*_envelope(pr["x"], 1e3 * pr["r"]), lw=0.7, color=_COLORS[0])
    ax1.axvspan(pr["x"][0], pr["fade_end"], color="0.85", lw=0, label="fade-in")
    for k, src in enumerate(s for s in a.sources if s["extent"] is not None):
        lo, hi = src["extent"]
        hi = hi if np.isfinite(hi) else lo
        ax1.axvspan(lo, max(hi, lo + 1e-3), color=_COLORS[1], alpha=0.3, lw=0,
                    label="local defects" if k == 0 else None)
    ax1.set(xlabel="position of the leading wheel x [m]", ylabel="irregularity r [mm] (+ up)",
            title="Rail irregularity under the leading wheel")
    ax1.legend(loc="upper right")
    if pr["omega"] is None:
        ax2.text(0.5, 0.5, "no irregularity", ha="center", va="center", transform=ax2.transAxes)
        ax2.set_axis_off()
        return fig
    ax2.loglog(pr["omega"], pr["psd"], lw=0.9, color=_COLORS[0], label=f"sample (Welch), σ = {1e3 * pr['sigma']:.2f} mm")
    if pr["target"] is not None:
        lab = "target spectrum" + (f", σ = {1e3 * pr['sigma_target']:.2f} mm" if pr["sigma_target"] else "")
        ax2.loglog(pr["omega"], pr["target"], lw=1.6, ls="--", color=_COLORS[1], label=lab)
    om = pr["omega"]
    band = np.isfinite(pr["target"]) if pr["target"] is not None else pr["psd"] > 1e-9 * pr["psd"].max()
    if np.any(band):
        lo, hi = om[band].min(), om[band].max()
        ax2.set_xlim(max(om[0], lo / 1.5), min(om[-1], hi * 2.0))
        sel = (om >= lo / 1.5) & (om <= hi * 2.0)
        ax2.set_ylim(pr["psd"][sel].min() / 3, pr["psd"][sel].max() * 3)
    ax2.set(xlabel="wavenumber Ω [rad/m]", ylabel="PSD S(Ω) [m²/(rad/m)]",
            title="Irregularity PSD against the target spectrum")
    sec = ax2.secondary_xaxis("top", functions=(lambda w: 2 * np.pi / np.maximum(w, 1e-9),
                                                 lambda lam: 2 * np.pi / np.maximum(lam, 1e-9)))
    sec.set_xlabel("wavelength [m]")
    from matplotlib.ticker import FuncFormatter, NullFormatter

    for axis in (ax2.xaxis, sec.xaxis):
        axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        axis.set_minor_formatter(NullFormatter())
    ax2.legend(loc="lower left")
    return fig


def fig_contact_force(plt, a: Assessment, ds):
    t = ds["time"].values
    p = ds["contact_force"].values
    fig, ax = plt.subplots(figsize=(10, 3.2), constrained_layout=True)
    for w, label in _named_wheels(p):
        ax.plot(*_envelope(t, 1e-3 * p[:, w]), lw=0.6, color=_COLORS[len(ax.lines) % 6], label=label)
    if p.shape[1] > MAX_WHEEL_LINES:              # the others as the band between the lowest and highest
        lo_t, lo = _envelope(t, 1e-3 * p.min(axis=1))
        hi_t, hi = _envelope(t, 1e-3 * p.max(axis=1))
        ax.fill_between(lo_t, lo, np.interp(lo_t, hi_t, hi), color="0.75", lw=0, zorder=0,
                        label=f"all {p.shape[1]} wheels: lowest to highest")
    p0 = a.counters.get("static_contact_force")
    if p0 is not None:
        ax.axhline(1e-3 * float(p0), color="k", lw=0.9, ls="--", label=f"static load {1e-3 * float(p0):.1f} kN")
    v, x0 = a.case.run.speed, float(ds["wheel_position"].values[0, 0])
    sec = ax.secondary_xaxis("top", functions=(lambda tt: x0 + v * tt, lambda xx: (xx - x0) / v))
    sec.set_xlabel("position of the leading wheel [m]")
    for i, s in enumerate(getattr(a.case.track, "sections", [])):       # track sections along x
        ax.axvspan((s.x_start - x0) / v, (s.x_end - x0) / v, color="#bf9000", alpha=0.12, lw=0,
                   label="track section (leading wheel inside)" if i == 0 else None)
    ax.set(xlabel="time t [s]", ylabel="wheel–rail force P [kN]", title="Wheel–rail contact force")
    ax.legend(loc="lower right", ncol=3)
    return fig


#: up to this many wheels each get a line of their own in the contact-force figure
MAX_WHEEL_LINES = 4


def _named_wheels(p) -> list[tuple[int, str]]:
    """The wheels drawn as lines: all of a small vehicle; of a train, the leading and the last
    wheel and the wheel with the highest peak force (the rest is an envelope band)."""
    n = p.shape[1]
    if n <= MAX_WHEEL_LINES:
        return [(w, f"wheel {w}") for w in range(n)]
    peak = int(np.argmax(p.max(axis=0)))
    out = [(0, "wheel 0 (leading)"), (n - 1, f"wheel {n - 1} (last)")]
    if peak not in (0, n - 1):
        out.append((peak, f"wheel {peak} (highest peak)"))
    return out


def _passage_time(a: Assessment, ds, x):
    x0 = float(ds["wheel_position"].values[0, 0])
    tp = (x - x0) / a.case.run.speed
    return tp if 0 <= tp <= a.duration else None


def fig_probes(plt, a: Assessment, ds):
    t = ds["time"].values
    n = len(a.probes)
    fig, axes = plt.subplots(n, 2, figsize=(10, 1.9 * n + 0.6), sharex=True, squeeze=False,
                             constrained_layout=True)
    for i, p in enumerate(a.probes):
        c = _COLORS[i % 6]
        axes[i, 0].plot(*_envelope(t, 1e3 * ds["displacement"].values[:, i]), lw=0.7, color=c)
        axes[i, 1].plot(*_envelope(t, ds["acceleration"].values[:, i]), lw=0.5, color=c)
        axes[i, 0].set_ylabel(f"{p.label}\nw [mm] (+ down)")
        axes[i, 1].set_ylabel("a [m/s²] (+ down)")
        tp = _passage_time(a, ds, p.x)
        for ax in axes[i]:
            if tp is not None:
                ax.axvline(tp, color="0.4", lw=0.7, ls=":")
    axes[0, 0].set_title("Displacement")
    axes[0, 1].set_title("Acceleration (dotted: leading wheel over the probe)")
    for ax in axes[-1]:
        ax.set_xlabel("time t [s]")
    return fig


def _mark_mechanisms(ax, m: Mechanisms, fmax, text=True, harmonics=True):
    for k, f in enumerate(m.harmonics(fmax) if harmonics else [], start=1):
        ax.axvline(f, color="#7f7f7f", lw=0.7, ls=":")
        if text and k <= 6:
            ax.text(f, 0.98, f"{k}fₐ" if k > 1 else "fₐ", transform=ax.get_xaxis_transform(),
                    ha="center", va="top", fontsize=7, color="#595959")
    if m.p2 is not None:
        ax.axvline(m.p2.frequency, color="#c00000", lw=1.2, ls="--")
        if text:
            ax.text(m.p2.frequency, 0.88, " P2", transform=ax.get_xaxis_transform(), color="#c00000",
                    fontsize=8, ha="left")


def fig_spectra(plt, a: Assessment, ds):
    fs = a.fs
    fig, ax = plt.subplots(figsize=(10, 3.8), constrained_layout=True)
    fmax = min(500.0, 0.45 * fs)
    for i, p in enumerate(a.probes):
        x = ds["acceleration"].values[:, i]
        nper = min(x.size, 2 ** int(np.ceil(np.log2(fs))))       # ~1 s segments, 1 Hz resolution
        f, pxx = S.psd_welch(_padded(x, fs, nper / fs), fs, nperseg=nper)
        ok = (f >= 1.0) & (f <= fmax)
        ax.loglog(f[ok], pxx[ok], lw=0.9, color=_COLORS[i % 6], label=p.label)
    _mark_mechanisms(ax, a.mechanisms, fmax)
    ax.set(xlabel="frequency f [Hz]", ylabel="acceleration PSD [(m/s²)²/Hz]", xlim=(1, fmax),
           title="Acceleration spectra of the probes (Welch, ~1 s segments, over the record)")
    ax.legend(loc="lower left")
    return fig


def _band_axes(ax, nominal):
    ax.set_xticks(np.arange(nominal.size))
    ax.set_xticklabels([f"{f:g}" for f in nominal], rotation=60)
    ax.set_xlabel("one-third-octave band centre frequency [Hz]")


def _criteria_lines(ax, limits, labels, colors, title):
    """Dashed horizontal criteria lines at ``limits`` with their own legend, below the data legend.

    Both legends stand outside the axes, on the right: the data (drawn before) at the top, the
    criteria with ``title`` at the bottom.
    """
    data = ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)
    lines = [ax.axhline(lim, color=c, lw=1.0, ls=(0, (6, 2)), label=lab)
             for lim, lab, c in zip(limits, labels, colors)]
    ax.add_artist(data)
    ax.legend(handles=lines, loc="lower left", bbox_to_anchor=(1.01, 0.0), fontsize=7,
              title=title, title_fontsize=7)


def fig_bands(plt, a: Assessment):
    fig, ax = plt.subplots(figsize=(10, 4.2), constrained_layout=True)
    nom = a.probes[0].bands.centres_nominal
    k = np.arange(nom.size)
    for i, p in enumerate(a.probes):
        c = _COLORS[i % 6]
        ax.plot(k, p.bands.level_db, "-o", ms=3.5, lw=1.2, color=c, label=f"{p.label}: L_a")
        ax.plot(k, p.z_weighted_db, "--", lw=1.0, color=c, label=f"{p.label}: L_a + W_z")
    limits = [W.GB10070_LIMITS_DB[zone][day] for zone, day in _GB_LINES]
    _criteria_lines(ax, limits, [f"{zone.replace('_', ' ')}: {lim:g} dB" for (zone, _), lim
                                 in zip(_GB_LINES, limits)], ("#e06666", "#c00000", "#7f0000"),
                    "GB 10070 VLz limits, day\n(overall level)")
    _band_axes(ax, nom)
    ax.set(ylabel="acceleration level [dB re 1e-6 m/s²]",
           title="One-third-octave acceleration levels over the record, with GB 10070 VLz limits")
    return fig


def fig_velocity_bands(plt, a: Assessment):
    fig, ax = plt.subplots(figsize=(10, 3.8), constrained_layout=True)
    nom = a.probes[0].velocity_bands.centres_nominal
    k = np.arange(nom.size)
    for i, p in enumerate(a.probes):
        ax.plot(k, p.velocity_bands.level_db, "-s", ms=3.2, lw=1.1, color=_COLORS[i % 6], label=p.label)
    names = {1: "Cat. 1 vibration-sensitive", 2: "Cat. 2 residential", 3: "Cat. 3 institutional"}
    limits = [W.FTA_CRITERIA_VDB[cat][freq] for cat, freq in _FTA_LINES]
    _criteria_lines(ax, limits, [f"{names[cat]}: {lim:g} VdB" for (cat, _), lim in zip(_FTA_LINES, limits)],
                    ("#b4a7d6", "#7030a0", "#3f1a63"), "FTA criteria, frequent events\n(overall level)")
    _band_axes(ax, nom)
    ax.set(ylabel="velocity level [VdB re 1e-6 in/s]",
           title="One-third-octave velocity levels over the record, with FTA criteria")
    return fig


def fig_receptance(plt, a: Assessment):
    m = a.mechanisms
    fig = plt.figure(figsize=(10, 6.4), constrained_layout=True)
    gs = fig.add_gridspec(2, 2)
    ax_m, ax_p, ax_f = fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[0, 1]), fig.add_subplot(gs[1, :])
    for i, (lab, h) in enumerate(m.receptances.items()):
        ax_m.loglog(m.receptance_freqs, np.abs(h), lw=1.1, color=_COLORS[i % 6], label=lab)
        ax_p.semilogx(m.receptance_freqs, np.degrees(np.unwrap(np.angle(h))), lw=1.1, color=_COLORS[i % 6])
    ax_m.set(xlabel="f [Hz]", ylabel="|H| [m/N]", title="Receptance: magnitude")
    ax_m.legend(fontsize=6.5, loc="lower left")
    from matplotlib.ticker import MultipleLocator

    ax_p.set(xlabel="f [Hz]", ylabel="phase of H [°] (unwrapped)", title="Receptance: phase")
    ax_p.yaxis.set_major_locator(MultipleLocator(90))
    for ax in (ax_m, ax_p):
        _mark_mechanisms(ax, m, 2000.0, text=False, harmonics=False)
    if m.p2 is not None:
        ax_f.loglog(m.p2.freqs, 1e-6 * np.abs(m.p2.force_per_roughness), lw=1.3, color=_COLORS[0])
        _mark_mechanisms(ax_f, m, min(250.0, m.p2.freqs[-1]))
        ax_f.set(xlabel="f [Hz]", ylabel="|P / r| [kN/mm]", xlim=(m.p2.freqs[0], m.p2.freqs[-1]),
                 title=f"Wheel–rail force per unit roughness (linearised): P2 at {m.p2.frequency:.1f} Hz, "
                       f"ζ = {m.p2.damping_ratio:.2f}")
    else:
        ax_f.text(0.5, 0.5, "moving force: no wheel–track resonance", ha="center", va="center",
                  transform=ax_f.transAxes)
        ax_f.set_axis_off()
    return fig


def fig_forces(plt, a: Assessment, ds):
    fr = a.forces
    t = ds["time"].values
    panels = [k for k in ("ground_force", "ground_force_per_metre", "pad_force") if k in fr]
    fig, axes = plt.subplots(len(panels), 1, figsize=(10, 2.3 * len(panels) + 0.4), sharex=True,
                             squeeze=False, constrained_layout=True)
    labels = {"ground_force": ("ground force, total [kN]", 1e-3),
              "ground_force_per_metre": ("ground force [kN/m]", 1e-3),
              "pad_force": ("rail pad force [kN]", 1e-3)}
    for ax, k in zip(axes[:, 0], panels):
        y = fr[k]
        ylab, sc = labels[k]
        if y.ndim == 1:
            ax.plot(*_envelope(t, sc * y), lw=0.7, color=_COLORS[0])
        else:
            for i in range(y.shape[1]):
                ax.plot(*_envelope(t, sc * y[:, i]), lw=0.7, color=_COLORS[i % 6],
                        label=f"x = {fr['x'][i]:g} m")
            ax.legend(loc="upper right", fontsize=7)
        ax.set_ylabel(ylab)
    axes[0, 0].set_title("Forces transmitted into the structure (+ downward / compression)")
    axes[-1, 0].set_xlabel("time t [s]")
    return fig
