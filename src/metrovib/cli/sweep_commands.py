"""Command line of parameter studies: ``metrovib sweep`` and ``metrovib sweep-plot``.

The two functions are typer commands, registered by :mod:`metrovib.cli`; ``python -m
metrovib.cli_sweep`` runs them on their own. Exit status of ``sweep``: 0 every case succeeded,
1 some cases failed (each recorded with its error) or a file of the sweep folder could not be
written, 2 bad input (also a sweep folder that holds another sweep, unless ``--accept-changes``,
or that cannot be written), 130 interrupted (finished cases are kept; re-run the same command to
go on).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import List, Optional

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.table import Table

from ..errors import CaseError, OutputError
from .common import Command, Group, console, err, fail

__all__ = ["sweep", "sweep_plot", "app"]



def sweep(sweep_file: Path = typer.Argument(..., help="sweep file (TOML)"),
          output: Path = typer.Option(..., "-o", "--output", help="sweep folder (created; re-use to resume)"),
          workers: Optional[int] = typer.Option(
              None, "-w", "--workers", help="local worker processes (default: all cores; 1: in this process)"),
          dask: Optional[str] = typer.Option(
              None, "--dask", help="ADDRESS of a dask.distributed scheduler, or 'local' for a LocalCluster"),
          keep_histories: bool = typer.Option(False, "--keep-histories", help="also save every full result"),
          retry_failed: bool = typer.Option(True, "--retry-failed/--skip-failed",
                                            help="re-run cases recorded as failed"),
          ensemble: Optional[int] = typer.Option(
              None, "--ensemble", help="seeds of one case run together as an ensemble, at most N "
                                       "(default: [execution] ensemble_size, 16; 1: no ensembles)"),
          accept_changes: bool = typer.Option(
              False, "--accept-changes", help="resume in a folder written by another sweep file or metrovib "
                                              "version (kept: the finished cases whose resolved case is unchanged)"),
          dry_run: bool = typer.Option(False, "--dry-run", help="validate and count, run nothing"),
          quiet: bool = typer.Option(False, "-q", "--quiet", help="no progress bar")):
    """Run a parameter study: every case of SWEEP_FILE, each committed as it finishes."""
    import dataclasses

    from ..sweep import Store, check_resume, default_workers, load_sweep, make_backend, pending_cases, run_sweep

    if workers is not None and workers < 1:
        fail(f"--workers: must be >= 1 (got {workers})", 2, "sweep failed")
    if ensemble is not None and ensemble < 1:
        fail(f"--ensemble: must be >= 1 (got {ensemble}; 1: no ensembles)", 2, "sweep failed")
    try:
        sw = load_sweep(sweep_file)
    except CaseError as exc:
        fail(exc, 2, "sweep failed")
    try:
        resumed = sw if ensemble is None else dataclasses.replace(sw, ensemble_size=ensemble)
        changes = check_resume(Store(output), resumed, accept_changes)
    except CaseError as exc:
        fail(exc, 2, "sweep failed")
    for c in changes:
        err.print(f"[yellow]accepted change[/]: {c}", highlight=False)
    todo = pending_cases(sw, Store(output), keep_histories, retry_failed)
    n_work = workers or default_workers()
    where = f"dask {dask}" if dask else ("this process" if n_work == 1 else f"{n_work} processes")
    err.print(f"{sweep_file}: {len(sw.cases)} cases ({' x '.join(_dim_sizes(sw))}), "
              f"{len(sw.cases) - len(todo)} done, {len(todo)} to run on {where}"
              + _units_text(sw, todo, ensemble or sw.ensemble_size))
    if dry_run:
        raise typer.Exit(0)
    t0 = time.perf_counter()
    columns = (TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
               TextColumn("{task.fields[failed]}"), TimeElapsedColumn(), TimeRemainingColumn())
    with Progress(*columns, console=err, disable=quiet, transient=False) as bar:
        task = bar.add_task(sw.name or sweep_file.stem, total=len(sw.cases),  # skipped: no ETA jump
                            completed=len(sw.cases) - len(todo), failed="")

        def progress(done, total, failed):
            bar.update(task, completed=done, failed=f"[red]{failed} failed[/]" if failed else "")
        try:
            report = run_sweep(sw, output, make_backend(workers, dask), keep_histories=keep_histories,
                               retry_failed=retry_failed, ensemble_size=ensemble, progress=progress,
                               accept_changes=accept_changes)
        except CaseError as exc:
            fail(exc, 2, "sweep failed")
        except OutputError as exc:
            fail(exc, exc.exit_code, "sweep failed")
        except KeyboardInterrupt:
            err.print(f"[bold yellow]interrupted[/]: finished cases are kept in {output}; "
                      "run the same command again to go on")
            raise typer.Exit(130)
    _report(report, time.perf_counter() - t0)
    raise typer.Exit(1 if report.n_failed or report.n_missing else 0)


def _units_text(sw, todo, size: int) -> str:
    """`` in K units (E ensembles of up to N seeds)`` for the cases ``todo``."""
    from ..sweep import plan_units

    if not todo or size == 1:
        return ""
    units = plan_units(sw.cases, [c.key for c in todo], size)
    n_ens = sum(len(u.tasks) > 1 for u in units)
    return f" in {len(units)} units ({n_ens} ensembles of up to {size} seeds)" if n_ens else ""


def _dim_sizes(sw) -> list:
    return [f"{len(v)} {d}" for d, v in sw.coords().items()]


def _report(report, wall: float) -> None:
    tab = Table(title="metrovib sweep", show_header=False)
    tab.add_row("cases", f"{report.n_cases}")
    tab.add_row("already done (skipped)", f"{report.n_skipped}")
    tab.add_row("run now", f"{report.n_run} on {report.backend}")
    if report.n_ensembles:
        tab.add_row("ensembles", f"{report.n_ensembles} of up to {report.ensemble_size} seeds "
                                 f"({report.n_units} units of work)")
    tab.add_row("succeeded", f"{report.n_ok}")
    tab.add_row("failed", f"{report.n_failed}")
    if report.n_missing:
        tab.add_row("missing", f"{report.n_missing}")
    tab.add_row("wall time", f"{wall:.1f} s")
    console.print(tab)
    for index, key, message in report.failures[:20]:
        console.print(f"[red]failed[/] case {index} ({key}): {message.splitlines()[0] if message else ''}",
                      highlight=False)
    if len(report.failures) > 20:
        console.print(f"... and {len(report.failures) - 20} more (see the error column of summary.csv)")
    for w in report.written:
        console.print(f"wrote {w}")
    if report.n_failed:
        console.print(f"[bold red]{report.n_failed} of {report.n_cases} cases failed[/]")


def sweep_plot(sweep_dir: Path = typer.Argument(..., help="sweep folder written by `metrovib sweep`"),
               metric: Optional[List[str]] = typer.Option(
                   None, "-m", "--metric", help="summary column (repeatable; probe{i}_... for all probes; all)"),
               x: Optional[str] = typer.Option(None, "--x", help="axis for the horizontal axis (default run.speed)"),
               output: Optional[Path] = typer.Option(None, "-o", "--output", help="folder for the PNG files")):
    """Plot each metric of a sweep against an axis, with bands over the seeds."""
    from ..report.sweep_figures import plot_sweep

    try:
        written = plot_sweep(sweep_dir, metrics=metric or None, x=x, folder=output)
    except ValueError as exc:
        fail(f"--{exc}", 2, "sweep failed")
    except (CaseError, KeyError) as exc:
        fail(exc if isinstance(exc, CaseError) else CaseError(str(exc)), 2, "sweep failed")
    for f in written:
        console.print(f"wrote {f}")


app = typer.Typer(add_completion=False, no_args_is_help=True, cls=Group, help="metrovib parameter studies")
app.command("sweep", cls=Command)(sweep)
app.command("sweep-plot", cls=Command)(sweep_plot)

if __name__ == "__main__":  # pragma: no cover
    app()
