"""``metrovib check``: validate a case and print what the run will be (model size, static loads,
time-step and output-resolution checks, track and ground checks; optionally a time-step study)."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.markup import escape
from rich.table import Table

from ..dt_study import WINDOW as DT_WINDOW
from ..errors import CaseError, SimulationError
from .common import console, fail, load_or_fail
from .dt_study_tables import output_resolution, print_dt_study


def check(case_file: Path = typer.Argument(..., help="case file (TOML)"),
          dt_study: bool = typer.Option(False, "--dt-study", help="also run a window of the case at dt, dt/2, "
                                        "dt/4: change per halving, observed order, Richardson value, dt for --tol"),
          tol: float = typer.Option(0.01, "--tol", help="relative tolerance of the --dt-study dt estimate"),
          window: float = typer.Option(DT_WINDOW, "--window", help="--dt-study: measured travel of the leading "
                                       "wheel around the probes [m] (plus the wheel span)")):
    """Validate a case; print it resolved, the model size and the time-step check."""
    from ..engine.banded import half_bandwidth
    from ..model.builder import build_model, wheel_frequency
    from ..vehicle.full_car import required_track_length

    case = load_or_fail(case_file)
    console.print(f"[bold green]{case_file}: valid[/]")
    console.rule("resolved case")
    console.print(case.to_toml(), markup=False, highlight=False)
    try:
        model = build_model(case)
    except (SimulationError, ValueError) as exc:
        fail(exc, 2)
    console.rule("model")
    tr, veh = model.track, model.vehicle
    tab = Table(show_header=False)
    tab.add_row("track DOFs (free)", f"{tr.n_dof}")
    tab.add_row("elements per layer", f"{tr.n_elements} x {tr.element_length:g} m, layers: {', '.join(tr.layers)}")
    tab.add_row("half bandwidth", f"{half_bandwidth(tr.M, tr.C, tr.K)}")
    tab.add_row("vehicle DOFs / wheels", f"{veh.n_dof} / {veh.n_wheels}")
    span = float(veh.wheel_offsets.max()) if veh.n_wheels else 0.0
    run_range = case.run.x_end - case.run.x_start
    tab.add_row("track length needed", f"{required_track_length(veh, run_range):.3f} m = wheel span {span:.3f} m "
                f"+ run range {run_range:.3f} m (+ lead-in/out); track.length = {tr.length:g} m")
    tab.add_row("time steps", f"{model.n_steps:,} of {model.dt:g} s ({model.n_steps * model.dt:.4g} s)")
    tab.add_row("static wheel loads", ", ".join(f"{p / 1e3:.3f} kN" for p in model.static.contact_force))
    f = wheel_frequency(model)
    if f > 0:
        spp = 1.0 / (f * model.dt)
        tab.add_row("highest resonance (wheel on contact)", f"{f:.1f} Hz -> {spp:.1f} steps per period")
    f_n, f_band, f_edge = output_resolution(model)
    tab.add_row("highest output frequency", f"{f_n:.4g} Hz (Nyquist of dt x output.every = {case.output.every}) "
                f"against the assessment's bands up to {f_band:g} Hz (upper edge {f_edge:.4g} Hz)")
    console.print(tab)
    if f > 0 and 1.0 / (f * model.dt) < 20:
        console.print(f"[bold yellow]warning:[/] dt = {model.dt:g} s gives fewer than 20 steps per period "
                      f"of the {f:.1f} Hz wheel-contact resonance; use dt <= {1 / (20 * f):.3g} s")
    if f_n < f_edge:
        console.print(f"[bold yellow]warning:[/] the output resolves up to {f_n:.4g} Hz, below the {f_band:g} Hz "
                      f"band's upper edge {f_edge:.4g} Hz the assessment reports: lower output.every to "
                      f"<= {max(1, int(1 / (2 * model.dt * f_edge)))} or run.dt", highlight=False)
    _source_warnings(case, model)
    _wavelength_checks(case, model)
    _track_checks(case, model, console)
    if case.ground is not None:
        from ..propagation.receiver_metrics import resolved_fmax
        from ..propagation.resolution_checks import free_surface_warnings, propagation_warnings

        record = model.n_steps * model.dt
        dt_out = model.dt * case.output.every
        _ground_checks(case.ground, resolved_fmax(case.ground.propagation.fmax, case.assessment,
                                                  model.n_steps // case.output.every + 1, dt_out))
        for w in propagation_warnings(case.ground, record, dt_out, case.assessment) + \
                free_surface_warnings(case.ground):
            console.print(f"[bold yellow]warning:[/] {escape(w)}", highlight=False)
    if dt_study:
        for name, value in (("--tol", tol), ("--window", window)):
            if not value > 0:
                fail(CaseError(f"{name}: {value} must be > 0"), 2)
        print_dt_study(case, tol, window)


def _source_warnings(case, model) -> None:
    """Warn where a defect is shorter than ~20 steps of travel or 4 rail elements."""
    from ..case.config import source_keys
    from ..excitation import defect_resolution

    radius = getattr(case.contact, "wheel_radius", None)
    for key, src in zip(source_keys(case), model.sources):
        if not hasattr(src, "feature_length"):
            continue
        for w in defect_resolution(src, case.run.speed, case.run.dt, model.track.element_length, radius):
            console.print(f"[bold yellow]warning:[/] {key}: {w}", highlight=False)


def _wavelength_checks(case, model) -> None:
    """The wavelengths lambda = v / f that feed the assessment bands (4-250 Hz) at the run's speed,
    the sources whose wavelength ranges cover them, and a warning for the bands no spectrum covers."""
    from ..assess.bands import third_octave_centres
    from ..assess.metrics import FMAX
    from ..case.config import source_keys
    from ..excitation.coverage import band_coverage, source_wavelengths
    from .dt_study_tables import COMPACT

    v = float(case.run.speed)
    ranges, broad = {}, []
    for key, params, src in zip(source_keys(case), case.irregularities, model.sources):
        try:
            r = source_wavelengths(params, src, case.base_dir, key)
        except CaseError:
            r = None
        label = params.model + key[len("irregularity"):]          # "roughness", "wheel_roughness[1]"
        if r is None:
            broad.append(label)
        elif r:
            ranges[label] = r
    rows = band_coverage(v, *third_octave_centres(4.0, FMAX), ranges)
    tab = Table(title=f"wavelengths feeding the assessment bands at {v:g} m/s (lambda = v / f)", **COMPACT)
    for col in ("band [Hz]", "edges [Hz]", "wavelengths [m]", "covered", "by"):
        tab.add_column(col, justify="left" if col in ("covered", "by") else "right")
    for r in rows:
        tab.add_row(f"{r.nominal:g}", f"{r.f_lo:.3g}-{r.f_hi:.3g}", f"{r.shortest:.3g}-{r.longest:.3g}", r.covered,
                    ", ".join(r.keys) or "-")
    console.print(tab)
    if broad:
        console.print(f"not counted (broadband, no wavelength range): {', '.join(broad)}", highlight=False)
    bad = [r for r in rows if r.missing]
    if bad:
        gaps = "; ".join(f"{r.nominal:g} Hz: " + ", ".join(f"{a:.3g}-{b:.3g} m" for a, b in r.missing) for r in bad)
        console.print(f"[bold yellow]warning:[/] at {v:g} m/s {len(bad)} assessment band(s) need wavelengths outside "
                      f"every excitation spectrum's range ({gaps}): no source excites them there; extend a source's "
                      "wavelength_min / wavelength_max (within its table) or add a source (rail: roughness; wheels: "
                      "wheel_roughness; FRA for >= 1.524 m)", highlight=False)


def _ground_checks(ground, fmax) -> None:
    """Wave speeds and wavelengths of the soil at ``fmax`` [Hz] (and the Rayleigh dispersion of a layered one)."""
    import numpy as np

    from ..halfspace import rayleigh_dispersion, rayleigh_speed

    soil = ground.soil
    layers = getattr(soil, "layers", None) or [soil]
    tab = Table(title=f"soil: wave speeds and wavelengths at fmax = {fmax:g} Hz")
    for col in ("layer", "thickness [m]", "c_s [m/s]", "c_p [m/s]", "c_R [m/s]", "lambda_s at fmax [m]"):
        tab.add_column(col)
    for i, lay in enumerate(layers):
        nu = (lay.cp ** 2 - 2 * lay.cs ** 2) / (2 * (lay.cp ** 2 - lay.cs ** 2))
        h = getattr(lay, "thickness", None)
        rest = "half-space" if getattr(soil, "layers", None) is not None else "full space"
        tab.add_row(str(i), rest if h is None else f"{h:g}", f"{lay.cs:.1f}", f"{lay.cp:.1f}",
                    f"{float(np.real(rayleigh_speed(nu, lay.cs))):.1f}", f"{lay.cs / fmax:.2f}")
    console.print(tab)
    if getattr(soil, "layers", None) is not None:
        f = np.array([2.0, 5.0, 10.0, 20.0, 40.0, fmax])
        c = rayleigh_dispersion(soil, f)[:, 0]
        console.print("surface (Rayleigh) wave, fundamental mode: " + ", ".join(
            f"{fi:g} Hz: {ci:.0f} m/s" for fi, ci in zip(f, c)), highlight=False)
        console.print(f"tunnel axis {soil.axis_depth:g} m deep (the fictitious-force method neglects the surface's "
                      f"back-scattering onto the tunnel: reliable for axis depths >= 6 tunnel radii)", highlight=False)


def _track_checks(case, model, console):
    """Fastener-bay mesh and end-reflection checks of the track (:mod:`metrovib.track.mesh_checks`)."""
    from ..track.mesh_checks import end_reflection_rows, mesh_warnings

    rows, warns = end_reflection_rows(case, model.track, model.vehicle)
    tab = Table(title="wave decay length of each layer against the distance from the run to the ends")
    for col in ("layer", "decay length [m]", "at [Hz]", "run to the nearer end (or absorbing zone) [m]"):
        tab.add_column(col)
    for layer, ld, fr, d in rows:
        tab.add_row(layer, f"{ld:.1f}", f"{fr:.1f}", f"{d:.1f}")
    console.print(tab)
    for w in mesh_warnings(case, model.track) + warns:
        console.print(f"[bold yellow]warning:[/] {escape(w)}", highlight=False)
