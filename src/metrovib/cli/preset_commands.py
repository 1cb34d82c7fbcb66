"""``metrovib presets``: list the named vehicle and track parameter sets (:mod:`metrovib.case.presets`).

Registered in :mod:`metrovib.cli` as ``app.command()(presets)``.
"""

from __future__ import annotations

from typing import Optional

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from .common import fail

__all__ = ["presets"]


def presets(name: Optional[str] = typer.Argument(None, help="a preset name: show its values and sources")):
    """List the vehicle presets (name, kind, wheels, axle load, source) and the track presets (name,
    track form, what it is, source), or one preset in full."""
    from ..case.presets import PRESETS, TRACK_PRESETS, get_preset, preset_summary
    from ..errors import CaseError

    console = Console()
    if name is None:
        tab = Table(title=escape('metrovib vehicle presets (use: [vehicle] preset = "name"; other keys '
                                 'override)'), header_style="bold")
        for col, just in (("name", "left"), ("kind", "left"), ("wheels/rail", "right"),
                          ("axle load", "right"), ("mass", "right")):
            tab.add_column(col, justify=just, no_wrap=True)
        tab.add_column("source")
        for p in PRESETS.values():
            s = preset_summary(p)
            tab.add_row(s["name"], s["model"], str(s["wheels"]), f"{s['axle_load_t']:.2f} t",
                        f"{s['mass_t']:.1f} t", s["source"])
        console.print(tab)
        tracks = Table(title=escape('metrovib track presets (use: [track] preset = "name"; other keys '
                                    'override, tables merge)'), header_style="bold")
        for col in ("name", "track form"):
            tracks.add_column(col, no_wrap=True)
        tracks.add_column("what it is")
        tracks.add_column("source")
        for p in TRACK_PRESETS.values():
            tracks.add_row(p.name, p.model, p.description, p.source)
        console.print(tracks)
        return
    if isinstance(name, str) and name in TRACK_PRESETS:
        p = TRACK_PRESETS[name]
        console.print(_values_table(p))
        for n in p.notes:
            console.print(f"note: {n}", highlight=False)
        return
    try:
        p = get_preset(name, key="presets NAME")
    except CaseError as exc:
        fail(CaseError(f"{exc.messages[0]}; track presets: " + ", ".join(repr(n) for n in TRACK_PRESETS),
                       key=exc.key), 2)
    s = preset_summary(p)
    tab = _values_table(p)
    if p.car_length is not None:
        tab.add_row("(car length)", f"{p.car_length.value:g}", p.car_length.source)
    console.print(tab)
    console.print(f"{s['wheels']} wheels per rail, mean axle load {s['axle_load_t']:.2f} t, "
                  f"mass {s['mass_t']:.1f} t", highlight=False)
    for n in p.notes:
        console.print(f"note: {n}", highlight=False)


def _values_table(p) -> Table:
    """A preset's keys, values and sources (vehicle or track preset), under its name and description."""
    tab = Table(title=f"{p.name}: {p.description}", header_style="bold")
    tab.add_column("key")
    tab.add_column("value", justify="right")
    tab.add_column("source")
    tab.add_row("model", p.model, "")
    for key, v in p.values.items():
        tab.add_row(key, _shown(v.value), v.source)
    return tab


def _shown(value) -> str:
    """A preset value as the table shows it: numbers with %g, tables as key = value pairs."""
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, dict):
        return ", ".join(f"{k} = {_shown(v)}" for k, v in value.items())
    return str(value)
