"""Command line: a thin layer over the public API (``metrovib --help``).

Exit status: 0 success, 1 the run failed (non-finite state, solver failure) or an output file
could not be written (disk full), 2 bad input (also an unusable output path), 130 interrupted;
see :mod:`metrovib.cli.common`. An output file is complete or absent.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Optional

import numpy as np
import typer
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.table import Table

from ..case.params import ENGINE_NAMES
from ..errors import CaseError, SimulationError
from .check import check
from .common import Command, Group, check_output, console, err, fail, interrupted, load_or_fail, write_outputs

app = typer.Typer(add_completion=False, no_args_is_help=True, cls=Group,
                  help="metrovib: metro train-induced vibration, vehicle-track interaction in time.")


def _print_version(value: bool):
    """Print ``metrovib X.Y.Z`` (the installed distribution's version) and exit."""
    if value:
        from .._version import __version__

        typer.echo(f"metrovib {__version__}")
        raise typer.Exit()


@app.callback()
def _root(version: bool = typer.Option(False, "--version", callback=_print_version, is_eager=True,
                                       help="print the version and exit")):
    pass


@app.command(cls=Command)
def run(case_file: Path = typer.Argument(..., help="case file (TOML)"),
        output: Path = typer.Option(..., "-o", "--output", help="result file (.nc), a .csv is written beside"),
        csv: bool = typer.Option(True, help="also write the series as CSV beside the NetCDF file"),
        engine: Optional[str] = typer.Option(None, help="override run.engine: compiled | reference"),
        seeds: Optional[str] = typer.Option(None, "--seeds", help="irregularity seeds, e.g. 1-64 or 1,5,9: "
                                            "run them together, one result file per seed (OUT_seed<N>.nc)"),
        quiet: bool = typer.Option(False, "-q", "--quiet", help="no progress bar"),
        workers: int = typer.Option(1, "--workers", help="processes for the tunnel-soil transfer functions"),
        cache_dir: Optional[Path] = typer.Option(None, "--cache", help="transfer-function cache folder "
                                                 "(default $METROVIB_CACHE or ~/.cache/metrovib/ground)"),
        no_cache: bool = typer.Option(False, "--no-cache", help="do not read or write the transfer-function cache")):
    r"""Run a case and write its result file (with the receivers when the case has \[tunnel] and \[soil])."""
    from ..simulate import simulate

    case = load_or_fail(case_file)
    check_output(output)
    if seeds is not None:
        return _run_seeds(case, case_file, output, seeds, csv, quiet,
                          receivers=dict(workers=workers, cache_dir=cache_dir, no_cache=no_cache))
    if output.suffix.lower() not in (".nc", ".csv"):
        fail(CaseError(f"--output: {output.name!r} must end in .nc or .csv"), 2)
    if engine is not None and engine not in ENGINE_NAMES:
        fail(CaseError(f"--engine: {engine!r} is not known; allowed: {', '.join(ENGINE_NAMES)}"), 2)
    t0 = time.perf_counter()
    try:
        with _progress(quiet) as bar:
            task = bar.add_task(f"{case.name or case_file.stem}", total=None)
            try:
                with _compile_notice(bar, task):
                    result = simulate(case, engine=engine,
                                      progress=lambda done, total: bar.update(task, completed=done, total=total))
            except CaseError as exc:                   # found while assembling (e.g. overflowing values)
                fail(exc, 2)
            except SimulationError as exc:
                fail(exc, 1)
        if case.ground is not None:
            result = _with_receivers(result, case, workers, cache_dir, no_cache)
    except KeyboardInterrupt:
        interrupted()
    writes = [lambda: result.save(output)]
    if csv and output.suffix.lower() == ".nc":
        writes.append(lambda: result.save(output.with_suffix(".csv")))
    written = write_outputs(writes)
    _summary(result, time.perf_counter() - t0, written)


def _with_receivers(result, case, workers, cache_dir, no_cache):
    """The propagation step of ``run``: invert force, receiver histories and levels."""
    from ..ground.cache import default_cache_dir
    from ..model.builder import build_model
    from ..propagation.chain import with_receivers

    cache = None if no_cache else (cache_dir or default_cache_dir())
    t0 = time.perf_counter()
    try:
        out = with_receivers(result, case.ground, build_model(case).track, workers=workers, cache_dir=cache)
    except CaseError as exc:
        fail(exc, 2)
    err.print(f"receivers: {len(case.ground.receivers)} in {time.perf_counter() - t0:.1f} s "
              f"(coupling {case.ground.propagation.coupling})")
    return out


@app.command(cls=Command)
def propagate(result_file: Path = typer.Argument(..., help="result file (.nc) of a finished run"),
              ground_file: Path = typer.Argument(..., help="GROUND.toml: \\[tunnel], \\[soil], \\[\\[receivers]], "
                                                            "optional \\[propagation]"),
              output: Path = typer.Option(..., "-o", "--output", help="receiver file (.nc)"),
              workers: int = typer.Option(1, "--workers", help="processes over frequencies"),
              dask: Optional[str] = typer.Option(None, "--dask", help="Dask scheduler address, or 'local' for a "
                                                 "local cluster of --workers processes (transfer functions "
                                                 "over frequencies)"),
              cache_dir: Optional[Path] = typer.Option(None, "--cache", help="transfer-function cache folder"),
              no_cache: bool = typer.Option(False, "--no-cache", help="no transfer-function cache")):
    """Re-use a finished run with other tunnel, soil or receivers; write the receivers' results."""
    from ..ground.cache import default_cache_dir
    from ..propagation.chain import load_ground, propagate_dataset
    from ..results.result import atomic_write, open_result

    if output.suffix.lower() != ".nc":
        fail(CaseError(f"--output: {output.name!r} must end in .nc"), 2)
    if not result_file.is_file():
        fail(CaseError(f"{result_file}: result file does not exist"), 2)
    check_output(output)
    try:
        ground = load_ground(ground_file)
        ds = open_result(result_file)
    except CaseError as exc:
        fail(exc, 2)
    except (OSError, ValueError) as exc:
        fail(CaseError(f"{result_file}: not a metrovib result file ({exc})"), 2)
    t0 = time.perf_counter()
    import contextlib

    from ..sweep.backends import DaskBackend

    try:
        with contextlib.ExitStack() as stack:
            pool = DaskBackend(dask, workers).connect(stack) if dask is not None else workers
            out = propagate_dataset(ds, ground, workers=pool, base_dir=result_file.parent,
                                    cache_dir=None if no_cache else (cache_dir or default_cache_dir()))
    except CaseError as exc:
        fail(f"--{exc}" if str(exc).startswith("dask:") else exc, 2)
    except KeyboardInterrupt:
        interrupted()
    write_outputs([lambda: atomic_write(output, lambda tmp: out.to_netcdf(tmp, engine="netcdf4",
                                                                         format="NETCDF4")) or output])
    tab = Table(title=f"metrovib propagate: {ds.attrs.get('name', '')}", header_style="bold")
    tab.add_column("receiver")
    band = _band_words(out.attrs)
    for c in ("x, y, z [m]", "building", f"FTA level free field{band}", f"FTA level floor{band}",
              "max vibration band floor level", "FTA general assessment free field / floor",
              "ground-borne noise (FTA K)"):
        tab.add_column(c, justify="right")
    for i, r in enumerate(ground.receivers):
        tab.add_row(r.name, f"{r.x:g}, {r.y:g}, {r.z:g}", r.building or "-",
                    f"{float(out['receiver_fta_vdb'][i]):.1f} VdB", f"{float(out['floor_fta_vdb'][i]):.1f} VdB",
                    f"{float(out['floor_vdb_max'][i]):.1f} VdB", _general_words(out, i), _noise_words(out, i))
    console.print(tab)
    _print_verdicts(ground, out, out["band"].values)
    console.print(f"FTA levels: maximum 1 s running rms, {out.attrs.get('propagation_vibration_bands', '')}; "
                  f"ground-borne noise: maximum 1 s running A-weighted level, "
                  f"{out.attrs.get('propagation_noise_bands_used', '')}; "
                  f"coupling {ground.propagation.coupling}; fmax {out.attrs.get('propagation_fmax', 0):.4g} Hz; "
                  f"{time.perf_counter() - t0:.1f} s; wrote {output}", highlight=False)


def _print_verdicts(ground, levels, bands):
    """The case's own [[criteria]] at its receivers, if it has any."""
    from .verdicts import verdict_table

    tab = verdict_table(ground.criteria, levels, [r.name for r in ground.receivers],
                        [r.building or "" for r in ground.receivers], bands)
    if tab is not None:
        console.print(tab)


def _general_words(out, i) -> str:
    """``a / b VdB``: the FTA general assessment of receiver i (free field / floor), '-' outside its range."""
    free, floor = (float(out[k][i]) for k in ("receiver_fta_general_vdb", "floor_fta_general_vdb"))
    return "-" if not np.isfinite(free) else f"{free:.1f} / {floor:.1f} VdB"


def _noise_words(out, i) -> str:
    """``a dBA (b)``: the ground-borne noise of receiver i and FTA's conversion, '-' without a building."""
    gbn, fta = (float(out[k][i]) for k in ("floor_gbn_dba", "floor_gbn_fta_dba"))
    return "-" if not np.isfinite(gbn) else f"{gbn:.1f} dBA ({fta:.1f})"


def _band_words(attrs) -> str:
    """`` (4-80 Hz)``: the band range of the overall levels of a result's attributes ('' if none)."""
    from ..assess.record_levels import range_label

    lo, hi = attrs.get("propagation_vibration_band_lower_hz"), attrs.get("propagation_vibration_band_upper_hz")
    return "" if lo is None or hi is None else f" ({range_label(lo, hi)})"


def _progress(quiet):
    return Progress(TextColumn("[bold]{task.description}"), BarColumn(), TextColumn("{task.percentage:>5.1f}%"),
                    TimeElapsedColumn(), TimeRemainingColumn(), console=err, disable=quiet, transient=True)


def _compile_notice(bar, task):
    """While the kernels compile (a numba cache miss: the first run only), say so in the progress
    bar; afterwards print one line with the compile time."""
    from ..engine.jit import COMPILE_MESSAGE, watch_compilation

    description = next(t.description for t in bar.tasks if t.id == task)

    def start():
        bar.update(task, description=f"{COMPILE_MESSAGE}…")

    def end(seconds):
        bar.update(task, description=description)
        err.print(f"{COMPILE_MESSAGE}… done in {seconds:.1f} s", highlight=False)

    return watch_compilation(start, end)


def _run_seeds(case, case_file, output, seeds_text, csv, quiet, receivers=None):
    """``run --seeds``: an ensemble, one result file per seed and a table of statistics; with
    ground sections each seed's file carries its receivers (transfer functions computed once)."""
    from ..ensemble import ensemble_receivers, parse_seeds, simulate_ensemble

    t0 = time.perf_counter()
    try:
        try:
            seeds = parse_seeds(seeds_text)
        except ValueError as exc:
            fail(f"--{exc}", 2)
        with _progress(quiet) as bar:
            task = bar.add_task(f"{case.name or case_file.stem} x{len(seeds)}", total=len(seeds))
            with _compile_notice(bar, task):
                results = simulate_ensemble(case, seeds, progress=lambda d, n: bar.update(task, completed=d))
        if case.ground is not None:
            from ..ground.cache import default_cache_dir

            opts = receivers or {}
            cache = None if opts.get("no_cache") else (opts.get("cache_dir") or default_cache_dir())
            t1 = time.perf_counter()
            with _progress(quiet) as bar:
                task = bar.add_task("receivers", total=len(seeds))
                results = ensemble_receivers(case, results, workers=opts.get("workers", 1), cache_dir=cache,
                                             progress=lambda d, n: bar.update(task, completed=d))
            err.print(f"receivers: {len(case.ground.receivers)} x {len(seeds)} seeds in "
                      f"{time.perf_counter() - t1:.1f} s (coupling {case.ground.propagation.coupling}; "
                      f"transfer functions shared by the seeds)")
    except CaseError as exc:
        fail(exc, 2)
    except SimulationError as exc:
        fail(exc, 1)
    except KeyboardInterrupt:
        interrupted()
    writes = []
    for s, res in zip(seeds, results):
        path = output.with_name(f"{output.stem}_seed{s}{output.suffix}")
        writes.append(lambda res=res, path=path: res.save(path))
        if csv and output.suffix.lower() == ".nc":
            writes.append(lambda res=res, path=path: res.save(path.with_suffix(".csv")))
    written = write_outputs(writes)
    tab = Table(title=f"metrovib ensemble: {case.name} over {len(seeds)} seeds", header_style="bold")
    for col in ("quantity", "mean", "std", "min", "max"):
        tab.add_column(col, justify="right" if col != "quantity" else "left")
    rows = {"peak contact force (kN)": [r.counters["contact_force_max"] / 1e3 for r in results],
            "min contact force (kN)": [r.counters["contact_force_min"] / 1e3 for r in results]}
    for i, (lay, x) in enumerate(zip(results[0].probe_layer, results[0].probe_x)):
        rows[f"{lay} @ {x:g} m peak displacement (mm)"] = [1e3 * np.max(r["displacement"][:, i]) for r in results]
        rows[f"{lay} @ {x:g} m peak |acc| (m/s²)"] = [np.max(np.abs(r["acceleration"][:, i])) for r in results]
    if "floor_fta_vdb" in results[0].series:
        for i, name in enumerate(results[0].coords["receiver"]):
            rows[f"receiver {name}: floor FTA level (VdB)"] = [r["floor_fta_vdb"][i] for r in results]
            rows[f"receiver {name}: max band floor level (VdB)"] = [r["floor_vdb_max"][i] for r in results]
    for name, vals in rows.items():
        v = np.asarray(vals)
        tab.add_row(name, f"{v.mean():.4g}", f"{v.std(ddof=1) if v.size > 1 else 0.0:.3g}", f"{v.min():.4g}",
                    f"{v.max():.4g}")
    console.print(tab)
    console.print(f"{len(seeds)} realisations in {time.perf_counter() - t0:.2f} s; wrote {len(written)} files "
                  f"({written[0].name} ...)")


def _summary(result, wall, written):
    tab = Table(title=f"metrovib run: {result.name}", show_header=True, header_style="bold")
    tab.add_column("quantity")
    tab.add_column("value", justify="right")
    p = result["contact_force"]
    c = result.counters
    tab.add_row("steps", f"{c['n_steps']:,}")
    tab.add_row("static wheel load", f"{c['static_contact_force'] / 1e3:.3f} kN")
    tab.add_row("peak contact force", f"{c['contact_force_max'] / 1e3:.3f} kN")
    tab.add_row("minimum contact force", f"{c['contact_force_min'] / 1e3:.3f} kN")
    if c.get("liftoff_wheel_steps"):
        tab.add_row("loss of contact", f"{c['liftoff_wheel_steps']} wheel-steps ({100 * c['liftoff_fraction']:.2f} %)")
    for i, (lay, x) in enumerate(zip(result.probe_layer, result.probe_x)):
        d = result["displacement"][:, i]
        acc = result["acceleration"][:, i]
        tab.add_row(f"{lay} @ {x:g} m: peak displacement", f"{1e3 * np.max(d):.4f} mm")
        tab.add_row(f"{lay} @ {x:g} m: peak |acceleration|", f"{np.max(np.abs(acc)):.4g} m/s²")
    if "floor_fta_vdb" in result.series:
        band = _band_words(result.attrs)
        for i, name in enumerate(result.coords["receiver"]):
            tab.add_row(f"receiver {name}: FTA level free field / floor{band}",
                        f"{result['receiver_fta_vdb'][i]:.1f} / {result['floor_fta_vdb'][i]:.1f} VdB")
            if "floor_fta_general_vdb" in result.series:
                tab.add_row(f"receiver {name}: FTA general assessment free field / floor",
                            _general_words(result, i))
                tab.add_row(f"receiver {name}: ground-borne noise (FTA conversion)", _noise_words(result, i))
    tab.add_row("wall time (all)", f"{wall:.2f} s")
    tab.add_row("wall time (simulate)", f"{c['wall_time_s']:.2f} s")
    console.print(tab)
    if "floor_fta_vdb" in result.series:
        from ..assess.assessment import rebuild_case

        ground = rebuild_case(result.case_toml).ground
        if ground is not None:
            _print_verdicts(ground, result.series, result.coords["band"])
    for w in written:
        console.print(f"wrote {w}")
    if p.size == 0:
        console.print("no output steps")


@app.command(cls=Command)
def plot(result_file: Path = typer.Argument(..., help="result file (.nc)"),
         output: Path = typer.Option(Path("figures"), "-o", "--output", help="folder for the PNG files")):
    """Write the paper's figures (irregularity, force, rail deflection, acceleration) as PNG."""
    from ..report.plots import plot_result
    from ..results.result import open_result

    if not result_file.is_file():
        fail(CaseError(f"{result_file}: result file does not exist"), 2)
    try:
        ds = open_result(result_file)
    except CaseError as exc:
        fail(exc, 2)
    except (OSError, ValueError) as exc:
        fail(CaseError(f"{result_file}: not a metrovib result file ({exc})"), 2)
    for f in plot_result(ds, output):
        console.print(f"wrote {f}")


from . import assess_commands as cli_assess  # noqa: E402
from .ground_commands import compare_ground  # noqa: E402
from .preset_commands import presets  # noqa: E402
from .sweep_commands import sweep as _sweep_cmd  # noqa: E402
from .sweep_commands import sweep_plot as _sweep_plot_cmd

app.command(cls=Command)(check)
app.command(cls=Command)(presets)
app.command(cls=Command)(cli_assess.report)
app.command(cls=Command)(cli_assess.spectra)
app.command("sweep", cls=Command)(_sweep_cmd)
app.command("sweep-plot", cls=Command)(_sweep_plot_cmd)
app.command("compare-ground", cls=Command)(compare_ground)


def main():  # pragma: no cover
    app()


if __name__ == "__main__":  # pragma: no cover
    main()
