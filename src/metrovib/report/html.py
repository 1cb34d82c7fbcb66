"""The self-contained HTML vibration report of a result: template, CSS and sections.

Works on the :class:`xarray.Dataset` of a result file (:func:`metrovib.open_result`), so any saved
run can be assessed later. Three layers, one module each:

- :mod:`metrovib.assess.assessment` computes everything (pure numbers):
  :func:`~metrovib.assess.assessment.assess`, :func:`~metrovib.assess.assessment.band_table`
  (the one-third-octave table of ``metrovib spectra``), ...;
- :mod:`metrovib.report.figures` draws the figures (matplotlib figure objects, no global state)
  as base64 PNG;
- this module assembles them into one HTML file with inline CSS (:func:`report_html`,
  :func:`write_report`): no external resources, no JavaScript.
"""

from __future__ import annotations

import datetime as _dt
import html
from pathlib import Path

import numpy as np

from ..assess.assessment import Assessment, assess
from .figures import (fig_bands, fig_contact_force, fig_forces, fig_irregularity, fig_probes, fig_receptance,
                      fig_spectra, fig_velocity_bands, png)
from .receiver_section import has_receivers, receivers_section
from .style import styled

__all__ = ["write_report", "report_html"]


_CSS = """
:root{--ink:#1b1f24;--muted:#5a6470;--rule:#d5dbe1;--accent:#1f4e79;--bg:#f4f6f8;--warn:#c00000}
*{box-sizing:border-box}
body{margin:0;background:var(--bg);color:var(--ink);font:14px/1.5 "Segoe UI",Helvetica,Arial,sans-serif}
main{max-width:1120px;margin:0 auto;background:#fff;padding:0 40px 40px;box-shadow:0 0 8px rgba(0,0,0,.08)}
header{background:var(--accent);color:#fff;margin:0 -40px 24px;padding:28px 40px 20px}
header h1{margin:0 0 4px;font-size:24px;font-weight:600}
header .sub{opacity:.85;font-size:13px}
h2{color:var(--accent);font-size:18px;border-bottom:2px solid var(--accent);padding-bottom:4px;margin:32px 0 12px}
h3{font-size:15px;margin:20px 0 8px}
p{margin:6px 0 10px}
.muted{color:var(--muted)}
.cards{display:grid;grid-template-columns:repeat(4,1fr);gap:12px;margin:8px 0 16px}
.card{border:1px solid var(--rule);border-left:4px solid var(--accent);padding:10px 12px;border-radius:3px}
.card .v{font-size:20px;font-weight:600}
.card .k{font-size:12px;color:var(--muted)}
table{border-collapse:collapse;width:100%;margin:6px 0 14px;font-size:13px}
th,td{border-bottom:1px solid var(--rule);padding:4px 8px;text-align:right;vertical-align:top}
th{background:#e9eef3;font-weight:600}
td:first-child,th:first-child{text-align:left;white-space:nowrap}
tbody tr:nth-child(even){background:#fafbfc}
.two{display:grid;grid-template-columns:1fr 1fr;gap:24px}
.two table td:first-child{color:var(--muted);width:45%}
figure{margin:10px 0 22px;text-align:center}
figure img{max-width:100%;height:auto;border:1px solid var(--rule)}
figcaption{font-size:12.5px;color:var(--muted);text-align:left;margin-top:4px}
.note{background:#fff8e5;border-left:4px solid #bf9000;padding:8px 12px;margin:10px 0;font-size:13px}
.hot{color:var(--warn);font-weight:600}
footer{margin-top:30px;font-size:12px;color:var(--muted);border-top:1px solid var(--rule);padding-top:8px}
@media print{body{background:#fff}main{box-shadow:none;max-width:none;padding:0 10mm}
 header{margin:0 -10mm 16px;padding:16px 10mm}figure,table{page-break-inside:avoid}}
"""


def _e(x) -> str:
    return html.escape(str(x))


def _table(header, rows, cls="") -> str:
    head = "".join(f"<th>{_e(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in rows)
    return f'<table class="{cls}"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


def _kv(rows) -> str:
    return "<table><tbody>" + "".join(f"<tr><td>{_e(k)}</td><td>{v}</td></tr>" for k, v in rows) + \
        "</tbody></table>"


def _fmt(x, spec=".3g", unit=""):
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "–"
    return f"{x:{spec}}{(' ' + unit) if unit else ''}"


def _value(v) -> str:
    """A case value for the tables: numbers with %g, train car lists as 'count x model (length)'."""
    if isinstance(v, bool) or not isinstance(v, (int, float, list)):
        return _e(str(v))
    if isinstance(v, list):
        parts = []
        for entry in v:
            if isinstance(entry, dict) and "car" in entry:
                car = entry["car"]
                parts.append(f"{entry.get('count', 1)} × {car.get('model', '?')} ({entry.get('length', 0):g} m)")
            else:
                parts.append(str(entry))
        return _e(", ".join(parts))
    return f"{v:g}"


def _case_rows(a: Assessment):
    c = a.case
    tr, ve, co, ir, run = c.track, c.vehicle, c.contact, c.irregularity, c.run
    track = [("model", _e(tr.model)), ("length / element", f"{tr.length:g} m / {tr.element_length:g} m"),
             ("rail EI, m", f"{tr.rail.E * tr.rail.I:.3e} N m², {tr.rail.mass_per_length:g} kg/m")]
    for name in ("slab", "base"):
        sec = getattr(tr, name, None)
        if sec is not None:
            seg = getattr(sec, "segment_length", None)
            track.append((f"{name} EI, m", f"{sec.E * sec.I:.3e} N m², {sec.mass_per_length:g} kg/m"
                          + (f", precast {seg:g} m segments" if seg else "")))
    for name in ("sleeper", "ballast"):
        sec = getattr(tr, name, None)
        if sec is not None:
            track.append((f"{name} mass", f"{sec.mass:g} kg per rail seat"))
    for name, unit in (("pad", "N/m, N s/m"), ("mortar", "N/m², N s/m²"), ("hbl", "N/m², N s/m²"),
                       ("foundation", "N/m², N s/m²"), ("supports", "N/m, N s/m"), ("bearing", "N/m, N s/m"),
                       ("mat", "N/m², N s/m²"), ("ballast", "N/m, N s/m"), ("subgrade", "N/m, N s/m")):
        sd = getattr(tr, name, None)
        if sd is not None and hasattr(sd, "stiffness"):
            spacing = getattr(sd, "spacing", None)
            track.append((f"{name} k, c", f"{sd.stiffness:.3g}, {sd.damping:.3g} {unit}"
                          + (f", every {spacing:g} m" if spacing else "")))
    if getattr(tr, "ends", "simply_supported") != "simply_supported":
        track.append(("ends", _e(tr.ends)))
    for i, sec in enumerate(getattr(tr, "sections", [])):
        changes = "; ".join(f"{k}: " + ", ".join(f"{q} = {v:.3g}" for q, v in ov.model_dump(exclude_none=True).items())
                            for k, ov in sec.overrides().items())
        track.append((f"section {i + 1}", f"x = {sec.x_start:g} → {sec.x_end:g} m: {_e(changes)}"))
    track.append(("Rayleigh α, β", f"{tr.rayleigh.alpha:g} 1/s, {tr.rayleigh.beta:g} s"))
    veh = [("model", _e(ve.model))]
    for k, v in ve.model_dump().items():
        if k != "model":
            veh.append((k.replace("_", " "), _value(v)))
    veh.append(("contact", _e(co.model) + (f", G = {co.hertz_constant:.4g} m/N^(2/3)" if co.model == "hertz"
                                            else "")))
    irr = ", ".join(f"{k} = {v}" for k, v in ir.model_dump().items() if k != "model")
    runrows = [("speed", f"{run.speed:g} m/s = {3.6 * run.speed:.1f} km/h"),
               ("wheel from → to", f"{run.x_start:g} → {run.x_end:g} m"),
               ("time step / record", f"{run.dt:g} s / {a.duration:.3f} s ({a.counters.get('n_steps', '–')} steps)"),
               ("irregularity", f"{_e(ir.model)}" + (f" ({_e(irr)})" if irr else "")),
               ("engine, wall time", f"{_e(a.counters.get('engine', '–'))}, {_fmt(a.counters.get('wall_time_s'), '.2f', 's')}")]
    return track, veh, runrows


def _cards(a: Assessment):
    c = a.counters
    p0, pmax, pmin = c.get("static_contact_force"), c.get("contact_force_max"), c.get("contact_force_min")
    m = a.mechanisms
    items = [("static wheel load", _fmt(p0 and 1e-3 * p0, ".1f", "kN")),
             ("peak / min wheel–rail force", f"{_fmt(pmax and 1e-3 * pmax, '.1f')} / {_fmt(pmin and 1e-3 * pmin, '.1f', 'kN')}"),
             ("P2 resonance (coupled)", _fmt(m.p2.frequency if m.p2 else None, ".1f", "Hz")),
             ("fastener passing fₐ = v/a", _fmt(m.passing_frequency, ".1f", "Hz"))]
    rail = [p for p in a.probes if p.layer == a.mechanisms.contact_layer]
    if rail:
        items.append((f"peak deflection {rail[0].label}", _fmt(1e3 * rail[0].peak_displacement, ".3f", "mm")))
    for p in a.probes[:4]:
        items.append((f"VLz,max {p.label}", _fmt(p.vlz_max, ".1f", "dB")))
    return '<div class="cards">' + "".join(
        f'<div class="card"><div class="v">{v}</div><div class="k">{_e(k)}</div></div>' for k, v in items) + "</div>"


def _levels_table(a: Assessment):
    head = ["probe", "peak |w| [mm]", "peak |a| [m/s²]", "RMS a [m/s²]", "dominant frequencies [Hz]",
            "loudest band", "VLz [dB]", "VLz,max [dB]", "a_w (W_k) [m/s²]", "FTA L_v,max [VdB]"]
    rows = []
    for p in a.probes:
        fc, lev = p.max_band
        rows.append([_e(p.label), f"{1e3 * p.peak_displacement:.4f}", f"{p.peak_acceleration:.3g}",
                     f"{p.rms_acceleration:.3g}", ", ".join(f"{f:.1f}" for f, _ in p.dominant),
                     f"{fc:g} Hz: {lev:.1f} dB", f"{p.vlz:.1f}", f"{p.vlz_max:.1f}", f"{p.awk:.3g}",
                     f"{p.fta_vdb:.1f}"])
    return _table(head, rows)


def _mechanism_table(a: Assessment):
    m = a.mechanisms
    rows = []
    if np.isfinite(m.passing_frequency):
        h = m.harmonics(250.0)[:4]
        rows.append(["support (fastener) passing fₐ = v / a and harmonics",
                     ", ".join(f"{f:.1f}" for f in h), f"v = {m.speed:g} m/s, a = {m.support_spacing:g} m"])
    if m.p2 is not None:
        rows.append(["P2: unsprung mass on contact spring and rail (coupled pole)", f"{m.p2.frequency:.1f}",
                     f"ζ = {m.p2.damping_ratio:.3f}; |P/r| peak at {m.p2.peak_frequency:.1f} Hz; "
                     f"lumped √(k_eq/m_w)/2π = {m.p2.lumped_frequency:.1f} Hz; k_H = {m.contact_stiffness:.3g} N/m"])
    for lay, peaks in m.track_resonances.items():
        rows.append([f"track resonances, peaks of |H| (rail force → {lay})",
                     ", ".join(f"{f:.0f}" for f, _ in peaks) or "none in 1–2000 Hz", ""])
    rows.append(["static track stiffness at the rail", f"{m.static_stiffness:.3g} N/m", f"x = {m.receptance_x:g} m"])
    return _table(["mechanism", "frequency [Hz]", "details"], rows)


def _band_html_table(a: Assessment):
    nom = a.probes[0].bands.centres_nominal
    head = ["band [Hz]"] + [f"{p.label} L_a" for p in a.probes] + [f"{p.label} L_a+W_z" for p in a.probes]
    rows = []
    for k, fc in enumerate(nom):
        row = [f"{fc:g}"]
        for p in a.probes:
            lev = p.bands.level_db[k]
            hot = "hot" if fc == p.max_band[0] else ""
            row.append(f'<span class="{hot}">{lev:.1f}</span>')
        row += [_fmt(float(p.z_weighted_db[k]), ".1f") for p in a.probes]
        rows.append(row)
    for lab, attr in (("<b>VLz</b> (record)", "vlz"), ("<b>VLz,max</b> (1 s)", "vlz_max")):
        rows.append([lab] + [""] * len(a.probes) + [f"<b>{getattr(p, attr):.1f}</b>" for p in a.probes])
    return _table(head, rows)


def _figure(b64, n, caption):
    return (f'<figure><img alt="Figure {n}" src="data:image/png;base64,{b64}">'
            f"<figcaption><b>Figure {n}.</b> {caption}</figcaption></figure>")


def _figures(a: Assessment, ds) -> dict:
    """The report's ``<figure>`` blocks by section key, numbered in the order they appear."""
    with styled() as plt:
        return _figure_blocks(plt, a, ds)


def _figure_blocks(plt, a: Assessment, ds) -> dict:
    figs = {}

    def add(key, fig, caption):
        figs[key] = _figure(png(fig), len(figs) + 1, caption)

    m = a.mechanisms
    add("irr", fig_irregularity(plt, a), "Left: the irregularity r(x) under the leading wheel "
        "(grey: fade-in). Right: its PSD (Welch, after the fade-in) against the spectrum "
        "the case samples; a short record cannot carry waves longer than about a quarter of "
        "its length, so the low-wavenumber end scatters.")
    add("force", fig_contact_force(plt, a, ds), "Wheel–rail contact force; dashed: static wheel load.")
    if a.probes:
        add("probes", fig_probes(plt, a, ds), "Displacement and acceleration histories of the probes.")
        add("spectra", fig_spectra(plt, a, ds), "Acceleration PSD of each probe. Dotted: fastener "
            "passing frequency fₐ = v/a and harmonics; red dashed: coupled P2 resonance.")
        add("bands", fig_bands(plt, a), "One-third-octave acceleration levels L_a (IEC 61260 base-10 "
            "bands) and Z-weighted levels L_a + W_z (ISO 2631-1:1985, 1–80 Hz). The GB 10070 "
            "limits apply to the overall VLz in buildings; they are drawn for orientation.")
        add("vbands", fig_velocity_bands(plt, a), "One-third-octave velocity levels with the FTA "
            "ground-borne vibration criteria (overall levels at receivers, for orientation).")
    add("rec", fig_receptance(plt, a), "Track receptance from the assembled matrices "
        f"(x = {m.receptance_x:g} m): point receptance of the rail over a support and mid-bay, "
        "transfer receptances from a rail force to the lower layers, and the wheel–rail force "
        "per unit roughness of the linearised wheel–track system (P2 marked).")
    if len(a.forces) > 1:
        add("forces", fig_forces(plt, a, ds), "Forces into the structure: total force through the "
            "layer on the ground, the force per metre at the probes' x, and the rail-pad "
            "force nearest each probe.")
    return figs


def report_html(ds, source: str = "", base_dir=".", reference=None, reference_source: str = "") -> str:
    """The HTML text of the report of a result dataset (see :func:`write_report`); with a
    ``reference`` dataset, also the insertion loss of the force into the ground re the reference."""
    from .._version import __version__

    a = assess(ds, base_dir)
    sec = _figures(a, ds)
    track, veh, runrows = _case_rows(a)
    date = _dt.datetime.now().strftime("%Y-%m-%d %H:%M")
    parts = [f"<header><h1>Vibration assessment — {_e(a.name)}</h1><div class='sub'>metrovib "
             f"{_e(__version__)} · result {_e(source or 'dataset')} · generated {date}</div></header>",
             "<h2>1. Summary</h2>", _cards(a), _summary_text(a),
             "<h2>2. Case</h2><div class='two'><div><h3>Track</h3>" + _kv(track) + "</div><div><h3>Vehicle "
             "and contact</h3>" + _kv(veh) + "</div></div><h3>Run</h3>" + _kv(runrows),
             "<h2>3. Excitation: irregularity and wheel–rail force</h2>", sec["irr"], _source_table(a),
             sec["force"]]
    if a.probes:
        parts += ["<h2>4. Response at the probes</h2>", sec["probes"], "<h3>Peaks and levels</h3>",
                  _levels_table(a), sec["spectra"], "<h2>5. Vibration levels</h2>", sec["bands"], sec["vbands"],
                  "<h3>One-third-octave acceleration levels [dB re 1e-6 m/s²]</h3>", _band_html_table(a)]
    parts += ["<h2>6. Track dynamics: receptance and resonances</h2>", sec["rec"], _mechanism_table(a)]
    if len(a.forces) > 1:
        parts += ["<h2>7. Forces into the structure</h2>", sec["forces"], _force_table(a)]
    if reference is not None:
        parts += _insertion_loss_section(ds, reference, reference_source)
    if has_receivers(ds):
        parts.append(receivers_section(ds, len(sec) + 1, _figure))
    parts += [_method_notes(), f"<footer>metrovib {_e(__version__)} — report generated {date}. "
              "All quantities SI; displacements and accelerations + downward.</footer>"]
    return ("<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
            f"<title>metrovib report — {_e(a.name)}</title><style>{_CSS}</style></head><body><main>"
            + "\n".join(parts) + "</main></body></html>")


def _insertion_loss_section(ds, ref, ref_source):
    """Section 8: one-third-octave insertion loss of ``ground_force`` re the reference result."""
    from .figures import png
    from .insertion_loss import fig_insertion_loss, insertion_loss

    title = f"<h2>8. Insertion loss re {_e(ref_source or 'the reference')}</h2>"
    if "ground_force" not in ds or "ground_force" not in ref:
        return [title, "<p>Both results need a ground_force (a track with a layer on rigid ground).</p>"]
    c, il, lev, lev_ref = insertion_loss(ds["time"].values, ds["ground_force"].values,
                                         ref["time"].values, ref["ground_force"].values)
    fig = fig_insertion_loss(c, {"this result": il}, ref_source or "reference")
    rows = [[f"{f:g}", f"{a:.1f}", f"{b:.1f}", f"{x:.1f}"] for f, a, b, x in zip(c, lev, lev_ref, il)]
    return [title, "<p>Levels of the dynamic force into the ground/invert, one-third octaves, dB re 1 N; "
            "IL = L_reference − L (positive: less force reaches the structure).</p>",
            f"<img alt='insertion loss' src='data:image/png;base64,{png(fig)}'>",
            _table(["band [Hz]", "L [dB re 1 N]", "L reference [dB re 1 N]", "IL [dB]"], rows)]


def _summary_text(a: Assessment):
    m = a.mechanisms
    bits = [f"The vehicle runs at {a.case.run.speed:g} m/s ({3.6 * a.case.run.speed:.0f} km/h) for "
            f"{a.duration:.2f} s over the {a.case.track.model} track."]
    for p in a.probes:
        fc, lev = p.max_band
        bits.append(f"At the {_e(p.label)} probe the loudest one-third-octave band is {fc:g} Hz "
                    f"({lev:.1f} dB re 1e-6 m/s²); VLz,max = {p.vlz_max:.1f} dB, FTA L_v = {p.fta_vdb:.1f} VdB.")
    if m.p2 is not None:
        bits.append(f"The coupled wheel–track (P2) resonance is at {m.p2.frequency:.1f} Hz "
                    f"(damping ratio {m.p2.damping_ratio:.2f}); the fastener passing frequency is "
                    f"{m.passing_frequency:.1f} Hz.")
    return ("<p>" + " ".join(bits) + "</p><div class='note'>Levels are computed on track components "
            "(source side). Criteria of GB 10070 and the FTA apply at receivers (buildings); they are "
            "drawn for orientation and are not a compliance statement.</div>")


def _source_table(a: Assessment) -> str:
    """The excitation sources with their positions and the impact force peaks (several or local)."""
    if len(a.sources) < 2 and not any(s["extent"] or s["peak"] for s in a.sources):
        return ""
    rows = [[_e(s["key"]), _e(s["model"]), _e(s["where"]), _fmt(s["peak"] and 1e-3 * s["peak"], ".1f", "kN")]
            for s in a.sources]
    return "<h3>Excitation sources</h3>" + _table(["source", "model", "where", "peak wheel–rail force"], rows)


def _force_table(a: Assessment):
    rows = []
    for k, unit, sc in (("ground_force", "kN", 1e-3), ("ground_force_per_metre", "kN/m", 1e-3),
                        ("pad_force", "kN", 1e-3)):
        y = a.forces.get(k)
        if y is None:
            continue
        cols = [y] if y.ndim == 1 else [y[:, i] for i in range(y.shape[1])]
        for i, col in enumerate(cols):
            lab = k.replace("_", " ") + ("" if y.ndim == 1 else f" at x = {a.forces['x'][i]:g} m")
            rows.append([_e(lab), f"{sc * col[0]:.3f}", f"{sc * col.max():.3f}", f"{sc * col.min():.3f}",
                         f"{sc * (col.max() - col.min()):.3f}", unit])
    return _table(["quantity", "at t = 0", "max", "min", "range", "unit"], rows)


def _method_notes():
    return """<h2>Method and references</h2><ul>
<li>One-third-octave bands: IEC 61260-1 base-10, exact centres 1000·10^(n/10) Hz, edges ×10^(±1/20);
band mean squares from the periodogram of the record continued evenly (its time reverse appended: the jump
between the ends of a passage leaks into no band), levels 20 lg(a_rms/1e-6 m/s²) (GB 10071-88 §2.1). Records
shorter than 1/bandwidth are continued further and rescaled to the record.</li>
<li>VLz: 10 lg Σ 10^((L_i+W_i)/10), 1–80 Hz, ISO 2631-1:1985 Z weights (GB 10070/10071); VLz,max: maximum of
the 1 s running RMS of the Z-weighted signal.</li>
<li>a_w: ISO 2631-1:1997 W_k weighting (ISO 8041 filter) applied in the frequency domain to the record
band-limited to the [assessment] vibration bands (default 4–80 Hz: FFT lines outside 3.55–89.1 Hz zeroed),
RMS over the record.</li>
<li>FTA velocity level: L_v = 20 lg(v_rms / 1e-6 in/s), maximum 1 s running RMS of the velocity band-limited
to the same bands (frequency-domain integration of the acceleration).</li>
<li>Receptance H = nᵀ(K − ω²M + iωC)⁻¹f from the same assembled matrices as the time integration; P2 resonance:
pole of P/r = 1/(α_W + 1/k_H + α_R) with the Hertz stiffness linearised at the static load.</li>
<li>Irregularity PSD: Welch in cycles/m, S(Ω) = G(n)/2π, one-sided (model notes §6).</li></ul>"""


def write_report(result_file, output, base_dir=None) -> Path:
    """Write the self-contained HTML report of a result file (``.nc``) to ``output``."""
    from ..results.result import atomic_write, open_result

    result_file = Path(result_file)
    ds = open_result(result_file)
    text = report_html(ds, source=result_file.name,
                       base_dir=result_file.parent if base_dir is None else base_dir)
    output = Path(output)
    atomic_write(output, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))
    return output
