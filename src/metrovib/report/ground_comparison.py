"""One run's receivers in several ground models side by side (``metrovib compare-ground``).

Works on the receiver datasets of :func:`metrovib.propagation.propagate_dataset` (one per ground
file: full space, half-space, layered soil, ...) of the same run and the same receivers: a table
of the FTA free-field and floor levels per receiver and model (with the difference to the first
model), a figure of those levels across the receivers and one of the one-third-octave free-field
spectra at each receiver. One self-contained HTML file (the CSS of :mod:`.html`).
"""

from __future__ import annotations

import html
import tomllib

import numpy as np

from ..errors import CaseError
from .figures import png
from .receiver_section import has_receivers
from .style import styled

__all__ = ["ground_comparison_html", "fig_ground_levels", "fig_ground_spectra", "soil_summary"]


def _names(ds):
    return [str(n) for n in ds["receiver"].values]


def _check(results):
    if len(results) < 2:
        raise CaseError("ground files: give at least two to compare", key="ground")
    labels = [lab for lab, _ in results]
    for lab in {x for x in labels if labels.count(x) > 1}:
        raise CaseError(f"labels: {lab!r} is used by more than one ground model", key="labels")
    first_label, first = results[0]
    for lab, ds in results:
        if not has_receivers(ds):
            raise CaseError(f"{lab}: has no receiver results", key=lab)
        if _names(ds) != _names(first):
            raise CaseError(f"{lab}: receivers {_names(ds)} differ from those of {first_label} "
                            f"{_names(first)}; compare the same [[receivers]]", key=lab)
        if not np.array_equal(ds["band"].values, first["band"].values):
            raise CaseError(f"{lab}: its one-third-octave bands differ from those of {first_label} "
                            "(use the same [propagation] fmax)", key=lab)


def soil_summary(ds) -> str:
    """One line describing the soil a receiver dataset was propagated with.

    Parameters
    ----------
    ds : xarray.Dataset
        Receiver dataset with the ``ground`` attribute (TOML; speeds [m/s], depths [m]).
    """
    soil = tomllib.loads(ds.attrs.get("ground", "")).get("soil", {}) if ds.attrs.get("ground") else {}
    def speed(x):
        from ..ground.ground_params import soil_params

        v = x.get("shear_wave_speed")
        if not isinstance(v, (int, float)) and x.get("model") == "full_space":
            v = soil_params(x).cs
        return f"{v:.0f}" if isinstance(v, (int, float)) else "?"

    if soil.get("model") == "half_space":
        lay = soil.get("layers", [])
        kind = "homogeneous half-space" if len(lay) == 1 else f"{len(lay)} layers"
        return (f"{kind}, tunnel axis {soil.get('axis_depth', 0):g} m deep, "
                f"c_s = {', '.join(speed(x) for x in lay)} m/s")
    return f"full space, c_s = {speed(soil)} m/s" if soil else "?"


def fig_ground_levels(plt, results):
    """FTA free-field and floor levels [VdB] of every receiver, one line per ground model.

    Parameters
    ----------
    plt : module
        The pyplot of :func:`~metrovib.report.style.styled`.
    results : list of (str, xarray.Dataset)
        Label and receiver dataset (levels [VdB]) of each model.
    """
    names = _names(results[0][1])
    x = np.arange(len(names))
    fig, axes = plt.subplots(1, 2, figsize=(9.0, 3.4), sharey=True, constrained_layout=True)
    for k, (lab, ds) in enumerate(results):
        for ax, var in zip(axes, ("receiver_fta_vdb", "floor_fta_vdb")):
            ax.plot(x, ds[var].values, marker="os^vDP"[k % 6], lw=1.2, label=lab)
    for ax, title in zip(axes, ("free field (FTA level)", "floor (free field + building)")):
        ax.set_xticks(x, names, rotation=45 if len(names) > 4 else 0)
        ax.set_title(title)
        ax.set_xlabel("receiver")
    axes[0].set_ylabel("level [VdB re 1 µin/s]")
    axes[0].legend(fontsize=8)
    return fig


def fig_ground_spectra(plt, results):
    """One-third-octave free-field velocity levels at each receiver, one line per ground model.

    Parameters
    ----------
    plt : module
        The pyplot of :func:`~metrovib.report.style.styled`.
    results : list of (str, xarray.Dataset)
        Label and receiver dataset (band levels [VdB]) of each model.
    """
    names = _names(results[0][1])
    bands = results[0][1]["band"].values
    ncol = min(len(names), 3)
    nrow = -(-len(names) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.2 * ncol, 2.6 * nrow), sharex=True, sharey=True,
                             constrained_layout=True, squeeze=False)
    x = np.arange(bands.size)
    for i, name in enumerate(names):
        ax = axes.flat[i]
        for k, (lab, ds) in enumerate(results):
            ax.plot(x, ds["receiver_vdb"].values[:, i], lw=1.0, marker="os^vDP"[k % 6], ms=2.5, label=lab)
        ax.set_title(name, fontsize=9)
        step = max(1, bands.size // 6)
        ax.set_xticks(x[::step], [f"{b:g}" for b in bands[::step]])
    for ax in axes.flat[len(names):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("band [Hz]")
    for ax in axes[:, 0]:
        ax.set_ylabel("free field [VdB]")
    axes.flat[0].legend(fontsize=7)
    return fig


def _table(results) -> str:
    first = results[0][1]
    head = ["receiver", "x, y, z [m]", "building"]
    for k, (lab, _) in enumerate(results):
        head += [f"{lab}: free field [VdB]", f"{lab}: floor [VdB]"]
        if k:
            head.append(f"{lab} − {results[0][0]} [dB]")
    rows = []
    for i, name in enumerate(_names(first)):
        xyz = ", ".join(f"{float(first[f'receiver_{c}'][i]):g}" for c in "xyz")
        row = [name, xyz, str(first["receiver_building"].values[i]) or "—"]
        ref = float(first["receiver_fta_vdb"].values[i])
        for k, (_, ds) in enumerate(results):
            ff = float(ds["receiver_fta_vdb"].values[i])
            row += [f"{ff:.1f}", f"{float(ds['floor_fta_vdb'].values[i]):.1f}"]
            if k:
                row.append(f"{ff - ref:+.1f}")
        rows.append(row)
    th = "".join(f"<th>{html.escape(h)}</th>" for h in head)
    tb = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{th}</tr></thead><tbody>{tb}</tbody></table>"


def ground_comparison_html(results, source: str = "") -> str:
    """The HTML text of the side-by-side comparison.

    Parameters
    ----------
    results : list of (str, xarray.Dataset)
        Label and receiver dataset of each ground model (same run, same receivers and bands); the
        first is the reference of the differences.
    source : str
        Name of the run's result file, for the header.

    Returns
    -------
    str
        A self-contained HTML document.
    """
    from .._version import __version__
    from .html import _CSS, _figure

    _check(results)
    models = "".join(f"<tr><td>{html.escape(lab)}</td><td>{html.escape(soil_summary(ds))}</td><td>"
                     f"{'yes' if int(ds.attrs.get('propagation_transfer_converged', 1)) else 'no'}</td></tr>"
                     for lab, ds in results)
    with styled() as plt:
        figs = [(fig_ground_levels(plt, results), "FTA levels (maximum 1 s running rms) of every receiver in each "
                 "ground model: free field (left) and floor (right)."),
                (fig_ground_spectra(plt, results), "One-third-octave free-field velocity levels at each receiver, "
                 "one line per ground model.")]
        blocks = [_figure(png(f), k + 1, c) for k, (f, c) in enumerate(figs)]
    name = html.escape(str(results[0][1].attrs.get("name", "")))
    parts = [f"<header><h1>Ground models side by side — {name}</h1><div class='sub'>metrovib "
             f"{html.escape(__version__)} · run {html.escape(source or 'dataset')}</div></header>",
             "<h2>Ground models</h2><table><thead><tr><th>label</th><th>soil</th><th>transfer functions "
             f"converged</th></tr></thead><tbody>{models}</tbody></table>",
             "<p>The same run (the same force entering the tunnel, up to each model's own substructure "
             "correction) propagated through each ground model to the same receivers. The half-space "
             "models neglect the surface's back-scattering onto the tunnel (fictitious-force method); "
             "the error this makes falls with depth and frequency: below 0.5 dB for axis depths of 10 "
             "tunnel radii and more, below 0.35 dB from 40 Hz at 5 radii (up to 3 dB at 10 Hz), several "
             "dB at 3 radii and less (docs/ground.md).</p>",
             "<h2>Levels at the receivers</h2>", _table(results), *blocks]
    return ("<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
            f"<title>metrovib ground comparison — {name}</title><style>{_CSS}</style></head><body><main>"
            + "\n".join(parts) + "</main></body></html>")
