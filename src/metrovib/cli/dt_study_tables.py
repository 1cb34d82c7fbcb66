"""``metrovib check --dt-study``: the time-step study's table, and the output-resolution check."""

from __future__ import annotations

import numpy as np
from rich import box
from rich.table import Table

from ..errors import SimulationError
from .common import console, fail

#: narrow tables (they fit 80 columns)
COMPACT = {"box": box.SIMPLE_HEAD, "pad_edge": False, "collapse_padding": True}


def _num(v: float) -> str:
    return "-" if not np.isfinite(v) else f"{v:.6g}"


def _dt(v: float) -> str:
    return "any" if not np.isfinite(v) else f"{v:.3g}"


def print_dt_study(case, tol: float, window: float) -> None:
    """Run :func:`metrovib.dt_study.dt_study` on ``case`` (tolerance ``tol`` [-], measured window
    ``window`` [m]) and print its tables."""
    from ..dt_study import dt_study

    try:
        st = dt_study(case, tol=tol, window=window)
    except SimulationError as exc:
        fail(exc, 1)
    w, dts = st.window, st.dts
    console.rule("time-step study")
    console.print(f"window: leading wheel from x = {w.x_first:.4g} m to {w.x_last:.4g} m ({w.last - w.first} steps of "
                  f"{w.dt:g} s), each run started from static equilibrium at x = {w.x_start:.4g} m; "
                  f"dt = {', '.join(f'{d:g}' for d in dts)} s; the same irregularity and output times at every dt",
                  highlight=False)
    labels = ["dt"] + [f"dt/{2 ** k}" for k in range(1, len(dts))]
    tab = Table(title=f"values at each step ({', '.join(f'{a} = {d:g} s' for a, d in zip(labels, dts))})",
                header_style="bold", **COMPACT)
    tab.add_column("quantity", no_wrap=True)
    for a in labels:
        tab.add_column(a, justify="right", no_wrap=True)
    for b in labels[1:]:
        tab.add_column(f"chg {b}", justify="right", no_wrap=True)
    for q in st.quantities:
        tab.add_row(f"{q.name} [{q.unit}]", *(_num(v) for v in q.values), *(f"{100 * c:+.2g}%" for c in q.changes))
    console.print(tab)
    tab = Table(title=f"observed order, Richardson value, dt for {100 * tol:g} %", header_style="bold", **COMPACT)
    for col in ("quantity", "order p", "Richardson", "error at dt", f"dt for {100 * tol:g}% [s]"):
        tab.add_column(col, justify="right" if col != "quantity" else "left", no_wrap=True)
    for q in st.quantities:
        mark = "" if q.order_used == q.order else f" ({q.order_used:g})"
        tab.add_row(f"{q.name} [{q.unit}]", (f"{q.order:.2f}" if np.isfinite(q.order) else "-") + mark,
                    _num(q.extrapolated), f"{100 * q.errors[0]:.2g} %", _dt(q.dt_tol))
    console.print(tab)
    need = st.dt_needed
    verdict = ("[green]meets[/]" if need >= w.dt else "[bold yellow]does not meet[/]")
    console.print(f"order p = log2(|q1 - q2| / |q2 - q3|); in parentheses the rule's formal order "
                  f"({st.formal_order:g}), used where p is not a clean monotone order; Richardson "
                  f"q3 + (q3 - q2)/(2^p - 1); error at dt = |q1 - Richardson| / |Richardson|; dt for the tolerance from the "
                  f"error model C dt^p. run.dt = {w.dt:g} s {verdict} the {100 * tol:g} % "
                  f"tolerance on every quantity (largest dt that does: {_dt(need)} s); "
                  f"{st.wall_time_s:.1f} s", highlight=False)


def output_resolution(model) -> tuple[float, float, float]:
    """``(f_nyquist, f_band, f_edge)`` [Hz]: the Nyquist frequency of the output (dt x output.every),
    the assessment's top one-third-octave band and that band's upper edge."""
    from ..assess.bands import third_octave_centres
    from ..assess.metrics import FMAX

    nominal, exact = third_octave_centres(1.0, FMAX)
    f_n = 1.0 / (2.0 * model.dt * model.case.output.every)
    return f_n, float(nominal[-1]), float(exact[-1] * 10 ** 0.05)
