"""The report's "At the receivers" section: spectra, FTA levels and the path from force to floor.

Reads the variables :mod:`metrovib.propagation` writes (``receiver_velocity``, ``floor_vdb``,
``force_density``, ...) from a result dataset; figures are built inside
:func:`~metrovib.report.style.styled` as Figure objects (no pyplot state).
"""

from __future__ import annotations

import html

import numpy as np

from ..assess.weighting import FTA_CRITERIA_VDB, GB10070_LIMITS_DB
from .figures import png
from .style import styled

__all__ = ["has_receivers", "receivers_section", "fig_receiver_spectra", "fig_receiver_bands", "fig_path"]

_CATEGORY = {1: "1: vibration-sensitive", 2: "2: residences (sleep)", 3: "3: institutional (day)"}

UNCERTAINTY = (
    "<p><b>How far to trust these numbers.</b> The soil is a homogeneous full space: no free surface "
    "(at the surface, near-vertical arrivals roughly double, about +6 dB), no layering, no water table. "
    "Soil wave speeds and density known to ±15 % move receiver levels by several dB (PiP studies "
    "report up to 6 dB), moving the receiver by 5 m can change a band by more than 5 dB, and absolute "
    "predictions of this kind are rarely better than 10 dB. The building adjustments are generic "
    "tabulated values ({buildings}; taken as tabulated, not re-read from the sources: check them), "
    "not a model of this building. Tunnel dimensions and soil data of the worked example are partly "
    "guessed (flagged in the case file). Read the levels as a comparison between designs and a first "
    "screening against the criteria, not as a compliance prediction.</p>")


def _uncertainty(ds) -> str:
    methods = {m for m in _methods(ds) if m}
    what = {frozenset(): "none used here", frozenset({"general"}): "FTA's frequency-independent general-assessment "
            "values", frozenset({"detailed"}): "FTA's per-band detailed-assessment coupling curves and a typical "
            "suspended-floor amplification"}.get(frozenset(methods), "FTA's general values and per-band "
                                                                    "detailed-assessment curves")
    return UNCERTAINTY.format(buildings=what)


def _methods(ds) -> list:
    """Building adjustment method of each receiver ('' without building; 'general' in older files)."""
    if "receiver_building_method" in ds:
        return [str(m) for m in ds["receiver_building_method"].values]
    return ["general" if str(b) else "" for b in ds["receiver_building"].values]


def _receiver(ds, i) -> dict:
    """The ``[[receivers]]`` entry of receiver ``i`` (from the ground or case attribute), {} if none."""
    import tomllib

    name = _names(ds)[i]
    for key in ("ground", "case"):
        if key in ds.attrs:
            for r in tomllib.loads(ds.attrs[key]).get("receivers", []):
                if r.get("name") == name:
                    return r
    return {}


def _adjustment_parts(ds, i):
    """(coupling, amplification, the other method's total) per band [dB], or None without building."""
    from ..ground.buildings import building_adjustment

    r = _receiver(ds, i)
    if not r.get("building"):
        return None
    bands = ds["band_exact"].values if "band_exact" in ds else ds["band"].values
    method = _methods(ds)[i] or "general"
    kw = dict(floors_above_grade=int(r.get("floors_above_grade", 0)))
    this = building_adjustment(r["building"], bands, method=method, **kw)
    other = building_adjustment(r["building"], bands, method="general" if method == "detailed" else "detailed", **kw)
    return this.coupling, this.amplification, other


def has_receivers(ds) -> bool:
    """Whether the dataset carries receiver results."""
    return "receiver_velocity" in ds and "receiver" in ds.coords


def _names(ds):
    return [str(n) for n in ds["receiver"].values]


def fig_receiver_spectra(plt, ds):
    """Velocity PSD of every receiver (Welch, 1 s segments or the record)."""
    from ..assess import psd_welch

    t = ds["time"].values
    fs = 1.0 / (t[1] - t[0])
    v = ds["receiver_velocity"].values
    fmax = float(ds.attrs.get("propagation_fmax", fs / 2))
    fig, ax = plt.subplots(figsize=(7.0, 3.2), constrained_layout=True)
    for i, name in enumerate(_names(ds)):
        f, p = psd_welch(v[:, i], fs, nperseg=min(v.shape[0], int(fs)))
        ok = (f > 0) & (f <= fmax)
        ax.semilogy(f[ok], p[ok], lw=1.0, label=name)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("velocity PSD [(m/s)²/Hz]")
    ax.legend(ncol=4)
    return fig


def fig_receiver_bands(plt, ds):
    """Floor VdB per one-third-octave band of every receiver, with the FTA criteria."""
    bands = ds["band"].values
    L = ds["floor_vdb"].values
    fig, ax = plt.subplots(figsize=(7.0, 3.4), constrained_layout=True)
    x = np.arange(bands.size)
    for i, name in enumerate(_names(ds)):
        ax.plot(x, L[:, i], marker="o", ms=3, lw=1.0, label=name)
    for cat, color in ((1, "tab:red"), (2, "tab:orange"), (3, "tab:green")):
        lim = FTA_CRITERIA_VDB[cat]["frequent"]
        ax.axhline(lim, color=color, ls="--", lw=0.8)
        ax.text(x[-1], lim + 0.5, f"FTA cat. {cat} frequent {lim:g} VdB", ha="right", fontsize=7, color=color)
    ax.set_xticks(x, [f"{b:g}" for b in bands], rotation=90)
    ax.set_xlabel("one-third-octave band [Hz]")
    ax.set_ylabel("floor level [VdB re 1 µin/s]")
    ax.legend(ncol=4, loc="lower left")
    return fig


def fig_path(plt, ds, i):
    """The path of receiver ``i``: force density, transfer mobility, building adjustment, floor level."""
    bands = ds["band"].values
    x = np.arange(bands.size)
    LF = ds["force_density"].values
    Lv = ds["receiver_velocity_level"].values[:, i] + 20 * np.log10(1e-8)        # dB re 1 m/s
    TM = Lv - LF
    adj = ds["building_adjustment"].values[:, i]
    floor = ds["floor_vdb"].values[:, i]
    method = _methods(ds)[i]
    fig, axes = plt.subplots(4, 1, figsize=(7.0, 7.2), sharex=True, constrained_layout=True)
    rows = ((LF, "force density L_F\n[dB re 1 N/m^0.5]\n(per train length)"),
            (TM, "transfer mobility\nTM = L_v − L_F\n[dB re 1 (m/s)/(N/m^0.5)]"),
            (adj, "building adjustment\nper band [dB]"), (floor, "floor level\n[VdB re 1 µin/s]"))
    for ax, (y, label) in zip(axes, rows):
        ax.plot(x, y, marker="o", ms=3, lw=1.0, label=f"C_build ({method})" if y is adj and method else None)
        ax.set_ylabel(label, fontsize=7)
    parts = _adjustment_parts(ds, i)
    if parts is not None:
        coupling, amplification, other = parts
        axes[2].plot(x, coupling, ls="--", lw=0.8, label="coupling loss")
        axes[2].plot(x, amplification, ls=":", lw=0.8, label="floor amplification")
        axes[2].plot(x, other.total, ls="-.", lw=0.8, color="0.5", label=f"C_build ({other.method}, for comparison)")
        axes[2].legend(fontsize=6, ncol=2, loc="best")
    for cat, color in ((2, "tab:orange"), (3, "tab:green")):
        axes[3].axhline(FTA_CRITERIA_VDB[cat]["frequent"], color=color, ls="--", lw=0.8)
    axes[3].set_xticks(x, [f"{b:g}" for b in bands], rotation=90)
    axes[3].set_xlabel("one-third-octave band [Hz]")
    axes[0].set_title(f"receiver {_names(ds)[i]}: L_v = L_F + TM, floor = L_v + C_build")
    return fig


def _gb_cells(ds, i) -> list:
    """Floor VLz (whole record) and the GB 10070 zones whose day / night limits it meets."""
    if "floor_vlz_db" not in ds:
        return []
    v = float(ds["floor_vlz_db"].values[i])
    if not np.isfinite(v):
        return ["–", "–"]
    day = [z for z, (d, n) in GB10070_LIMITS_DB.items() if v <= d]
    night = [z for z, (d, n) in GB10070_LIMITS_DB.items() if v <= n]
    return [f"{v:.1f}", f"{len(day)} / {len(night)} of {len(GB10070_LIMITS_DB)}"
            + (f" (incl. {night[0]} at night)" if night else "")]


def _table(ds) -> str:
    bands = ds["band"].values
    show = [b for b in (31.5, 40.0, 50.0) if b in bands]
    methods = _methods(ds)
    rng = _band_range(ds)
    head = (["receiver", "x, y, z [m]", "building", "adjustment", f"FTA level free field{rng} [VdB]",
             f"FTA level floor{rng} [VdB]"]
            + [f"floor {b:g} Hz [VdB]" for b in show] + ["FTA criteria met (frequent events)"]
            + (["floor VLz [dB]", "GB 10070 zones met (day / night)"] if "floor_vlz_db" in ds else []))
    rows = []
    for i, name in enumerate(_names(ds)):
        fl = float(ds["floor_fta_vdb"].values[i])
        met = [_CATEGORY[c] for c in (1, 2, 3) if fl <= FTA_CRITERIA_VDB[c]["frequent"]]
        b = str(ds["receiver_building"].values[i]) or "—"
        xyz = f"{float(ds['receiver_x'][i]):g}, {float(ds['receiver_y'][i]):g}, {float(ds['receiver_z'][i]):g}"
        rows.append([name, xyz, b, methods[i] or "—", f"{float(ds['receiver_fta_vdb'].values[i]):.1f}", f"{fl:.1f}"]
                    + [f"{float(ds['floor_vdb'].sel(band=s).values[i]):.1f}" for s in show]
                    + ["; ".join(met) if met else "none"] + _gb_cells(ds, i))
    th = "".join(f"<th>{html.escape(h)}</th>" for h in head)
    tb = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{th}</tr></thead><tbody>{tb}</tbody></table>" + _sources(ds, methods)


def _band_range(ds) -> str:
    """`` (4–80 Hz)``: the bands of the overall levels (result attributes), '' for older files."""
    from ..assess.record_levels import range_label

    lo, hi = (ds.attrs.get(f"propagation_vibration_band_{k}_hz") for k in ("lower", "upper"))
    return "" if lo is None or hi is None else f" ({range_label(lo, hi, '–')})"


def _sources(ds, methods) -> str:
    """Where the building adjustments of the table come from."""
    from ..ground.buildings import SOURCES

    used = [m for m in SOURCES if m in methods]
    if not used:
        return ""
    items = "".join(f"<li><b>{m}</b>: {html.escape(SOURCES[m])}</li>" for m in used)
    return f"<p>Building adjustments (floor = free field + C_build per band):</p><ul>{items}</ul>"


def _soil(ds) -> dict:
    """The ``[soil]`` table of the result (from its ground or case attribute), {} if none."""
    import tomllib

    for key in ("ground", "case"):
        if key in ds.attrs:
            soil = tomllib.loads(ds.attrs[key]).get("soil")
            if soil:
                return soil
    return {}


def fig_dispersion(plt, soil: dict, fmax: float):
    """Fundamental Rayleigh-wave phase velocity of the layered soil (what an SASW/MASW survey
    measures) with each layer's shear-wave and Rayleigh speeds."""
    from ..halfspace import LayeredSoilParams, rayleigh_dispersion, rayleigh_speed

    p = LayeredSoilParams.model_validate(soil)
    f = np.linspace(1.0, max(fmax, 10.0), 120)
    c = rayleigh_dispersion(p, f)[:, 0]
    fig, ax = plt.subplots(figsize=(7.5, 3.4), constrained_layout=True)
    ax.plot(f, c, lw=1.6, label="fundamental Rayleigh mode")
    for i, lay in enumerate(p.layers):
        cr = float(np.real(rayleigh_speed(lay.nu, lay.cs)))
        ax.axhline(cr, ls="--", lw=0.8, color=f"C{i + 1}", label=f"layer {i}: c_R = {cr:.0f} m/s (c_s {lay.cs:.0f})")
    ax.set(xlabel="frequency [Hz]", ylabel="phase velocity [m/s]", title="Surface-wave dispersion of the soil")
    ax.legend(fontsize=7)
    return fig


def _method(ds) -> str:
    a = ds.attrs
    coupling = a.get("propagation_coupling", "?")
    change = ds["substructure_force_change"].values if "substructure_force_change" in ds else np.zeros(0)
    how = ("the blocked force of the rigid-invert track model, corrected for the tunnel's own compliance "
           "by a frequency-wavenumber substructure correction F = H_s (H_s + H_r)^-1 F_b (track receptance "
           "at the foot of the ground layer from the assembled matrices, invert receptance from the "
           "tunnel-soil model)" if coupling == "substructure" else
           "the blocked force of the rigid-invert track model (coupling = 'rigid')")
    layered = _soil(ds).get("model") == "half_space"
    path = ("pipe-in-pipe transfer functions of the tunnel in a layered half-space (fictitious forces on the "
            "cavity applied to the layered soil, metrovib.ground.halfspace_tunnel; back-scattering from the "
            "surface onto the tunnel neglected)" if layered else
            "pipe-in-pipe transfer functions (tunnel in a full space, metrovib.ground)")
    txt = (f"<p>Source: {how}, times track_factor = {a.get('propagation_track_factor', '?')} for both rails. "
           f"Path: {path}, summed over the "
           "force at every track node and transformed back to time (the force record continued before and after "
           "the run by the train arriving and leaving at its speed, so that the run's abrupt start and end are no "
           "transients at the receivers). Levels: one-third-octave rms over the record, the record continued "
           "evenly (its time reverse appended) so that the quasi-static passage, the jump between the record's "
           "ends, leaks into no band; the FTA level is the maximum 1 s running rms of the record band-limited to "
           f"the assessment's vibration bands ({html.escape(str(a.get('propagation_vibration_bands', '4-80 Hz')))}): "
           "the quasi-static passage of the train's weight below them enters no level compared with a criterion. "
           "The force density L_F divides by the train length "
           f"({float(a.get('propagation_force_density_length_m', float('nan'))):.4g} m, "
           f"{html.escape(str(a.get('propagation_force_density_length', '')))}), as FTA defines it. The transfer "
           "mobility in the path figure is the model's own L_v − L_F for this train (coherent forces), not FTA's "
           "incoherent line-source mobility measured by impacts.")
    if change.size and coupling == "substructure":
        txt += (f" The substructure correction changed the force by {change.min():+.1f} to {change.max():+.1f} dB "
                "across the bands shown.")
    return txt + "</p>"


def receivers_section(ds, first_figure: int, figure_html) -> str:
    """HTML of the "At the receivers" section; figures numbered from ``first_figure``."""
    with styled() as plt:
        L = ds["floor_vdb"].values
        worst = int(np.argmax(np.nanmax(np.where(np.isfinite(L), L, -np.inf), axis=0)))
        figs = [(fig_receiver_spectra(plt, ds), "Vertical velocity PSD of the soil at each receiver."),
                (fig_receiver_bands(plt, ds), "One-third-octave floor velocity levels (free field + FTA building "
                 "adjustment) against the FTA ground-borne vibration criteria for frequent events (the criteria "
                 "apply to the overall level; drawn per band for orientation)."),
                (fig_path(plt, ds, worst), f"The path from force to floor at receiver {_names(ds)[worst]} (the "
                 "loudest): force density of the invert force, transfer mobility, building adjustment per band "
                 "(with its coupling loss and floor amplification, and the other method for comparison), "
                 "floor level.")]
        soil = _soil(ds)
        if soil.get("model") == "half_space":
            figs.append((fig_dispersion(plt, soil, float(ds.attrs.get("propagation_fmax", 100.0))),
                         "Rayleigh-wave dispersion of the layered soil (fundamental mode, undamped): compare "
                         "with a site's SASW/MASW survey; dashed, each layer's own Rayleigh speed."))
        blocks = [figure_html(png(f), first_figure + k, c) for k, (f, c) in enumerate(figs)]
    return "\n".join(["<h2>At the receivers</h2>", _method(ds), _table(ds), *blocks, _uncertainty(ds)])
