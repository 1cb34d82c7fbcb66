"""Command-line assessment of a result file: ``metrovib report`` and ``metrovib spectra``.

``metrovib report`` also takes a case file (``.toml``): it runs the case first, so the report of a
case is one command (``metrovib report examples/paper_40ms.toml -o report.html``).

Typer command functions; the main app (:mod:`metrovib.cli`) registers them::

    app.command()(cli_assess.report)
    app.command()(cli_assess.spectra)

Exit status as for the other commands (:mod:`metrovib.cli.common`): 0 success, 1 output not
written (I/O failure), 2 bad input or an unusable output path, 130 interrupted.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import typer
from rich.table import Table

from ..errors import CaseError
from ..excitation import roughness  # noqa: F401  (registers the "roughness" irregularity model)
from .common import check_output, console, err, fail, interrupted, write_outputs

__all__ = ["report", "spectra", "open_checked"]



def open_checked(result_file: Path):
    """Open a result file or exit with status 2 and a message saying what is wrong."""
    from ..results.result import open_result

    if not result_file.is_file():
        fail(f"{result_file}: result file does not exist", 2)
    try:
        ds = open_result(result_file)
    except CaseError as exc:
        fail(exc, 2)
    except (OSError, ValueError) as exc:
        fail(f"{result_file}: not a metrovib result file ({exc})", 2)
    missing = [k for k in ("time", "acceleration", "velocity", "displacement", "contact_force")
               if k not in ds]
    if missing or "case" not in ds.attrs:
        fail(f"{result_file}: not a metrovib result file (missing {', '.join(missing) or 'case attribute'})", 2)
    return ds


def report(result_file: Path = typer.Argument(
               ..., help="result file (.nc) written by `metrovib run`, or a case file (.toml) to run first"),
           output: Path = typer.Option(Path("report.html"), "-o", "--output",
                                       help="HTML file to write (self-contained)"),
           reference: Path = typer.Option(None, "--reference",
                                          help="a second result (.nc or .toml): adds the insertion loss of the "
                                               "force into the ground re this reference")):
    """Write a self-contained HTML vibration-assessment report of a result (or of a case, run first)."""
    from ..report.html import report_html
    from ..results.result import atomic_write

    if output.suffix.lower() not in (".html", ".htm"):
        fail(f"--output: {output.name!r} must end in .html", 2)
    check_output(output)
    try:
        ds = _run_case(result_file) if result_file.suffix.lower() == ".toml" else open_checked(result_file)
        ref = None
        if reference is not None:
            ref = _run_case(reference) if reference.suffix.lower() == ".toml" else open_checked(reference)
        text = report_html(ds, source=result_file.name, base_dir=result_file.parent, reference=ref,
                           reference_source=reference.name if reference is not None else "")
    except KeyboardInterrupt:
        interrupted()
    write_outputs([lambda: atomic_write(output, lambda tmp: Path(tmp).write_text(text, encoding="utf-8")) or output])
    console.print(f"wrote {output} ({len(text) / 1e6:.2f} MB)")


def _run_case(case_file: Path):
    """Validate and run a case file; exit 2 on bad input, 1 if the run fails."""
    from ..case.config import load_case
    from ..errors import CaseError, SimulationError
    from ..simulate import simulate

    try:
        case = load_case(case_file)
    except CaseError as exc:
        fail(str(exc).replace("\n", "; "), 2)
    try:
        with console.status(f"running {case.name or case_file.stem} ..."):
            result = simulate(case)
    except SimulationError as exc:
        err.print("[bold red]metrovib: run failed[/]")
        err.print(f"  {exc}", markup=False, highlight=False)
        raise typer.Exit(1)
    if case.ground is not None:
        from ..ground.cache import default_cache_dir
        from ..model.builder import build_model
        from ..propagation.chain import with_receivers

        with console.status("receivers ..."):
            result = with_receivers(result, case.ground, build_model(case).track, cache_dir=default_cache_dir())
    return result.to_xarray()


def spectra(result_file: Path = typer.Argument(..., help="result file (.nc) written by `metrovib run`"),
            output: Path = typer.Option(None, "-o", "--output",
                                        help="CSV file: one row per probe and band")):
    """Print one-third-octave acceleration levels of every probe; optionally write them as CSV.

    CSV columns: probe (index, case order), band_centre_hz (nominal), acceleration_level_db
    (re 1e-6 m/s^2), vlz_weighted_db (level + ISO 2631-1:1985 Z weight, empty above 80 Hz).
    """
    from ..assess.assessment import band_table, probe_levels
    from ..results.result import atomic_write

    ds = open_checked(result_file)
    if output is not None and output.suffix.lower() != ".csv":
        fail(f"--output: {output.name!r} must end in .csv", 2)
    probes = [probe_levels(ds, i) for i in range(ds.sizes.get("probe", 0))]
    if not probes:
        fail(f"{result_file}: the result has no probes (add [output] probes to the case)", 2)
    from ..assess.record_levels import case_assessment, range_label

    _print_bands(probes, result_file.name, range_label(*case_assessment(ds.attrs.get("case")).edges()))
    if output is not None:
        table = band_table(ds)
        write_outputs([lambda: atomic_write(output, lambda tmp: table.to_csv(tmp, index=False,
                                                                            float_format="%.3f")) or output])
        console.print(f"wrote {output}")


def _print_bands(probes, name, bands=None):
    tab = Table(title=f"one-third-octave acceleration levels, {name} [dB re 1e-6 m/s²]",
                header_style="bold")
    tab.add_column("band [Hz]", justify="right")
    for p in probes:
        tab.add_column(f"{p.label}\nL_a", justify="right")
        tab.add_column("L_a+W_z", justify="right")
    nom = probes[0].bands.centres_nominal
    for k, fc in enumerate(nom):
        row = [f"{fc:g}"]
        for p in probes:
            z = p.z_weighted_db[k]
            row += [f"{p.bands.level_db[k]:.1f}", "" if np.isnan(z) else f"{z:.1f}"]
        tab.add_row(*row)
    tab.add_section()
    tab.add_row("VLz", *sum(([f"{p.vlz:.1f}", ""] for p in probes), []))
    tab.add_row("VLz,max", *sum(([f"{p.vlz_max:.1f}", ""] for p in probes), []))
    tab.add_row("FTA L_v [VdB]", *sum(([f"{p.fta_vdb:.1f}", ""] for p in probes), []))
    if bands:
        tab.add_row(f"({bands})", *([""] * 2 * len(probes)))
    console.print(tab)
