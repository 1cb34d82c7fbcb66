"""``metrovib compare-ground``: one run through several ground models, a side-by-side report."""

from __future__ import annotations

import contextlib
import time
from pathlib import Path
from typing import List, Optional

import typer
from rich.table import Table

from ..errors import CaseError
from .common import console, fail

__all__ = ["compare_ground"]


def compare_ground(result_file: Path = typer.Argument(..., help="result file (.nc) of a finished run"),
                   ground_files: List[Path] = typer.Argument(..., help="two or more ground files (tunnel, soil, "
                                                             "receivers and optional propagation tables, "
                                                             "as for propagate) with the same receivers"),
                   output: Path = typer.Option(Path("ground-comparison.html"), "-o", "--output",
                                               help="HTML report (self-contained)"),
                   labels: Optional[str] = typer.Option(None, "--labels", help="comma-separated names of "
                                                        "the ground models (default: the file stems)"),
                   save: Optional[Path] = typer.Option(None, "--save", help="folder: also write each "
                                                       "model's receiver file (LABEL.nc)"),
                   workers: int = typer.Option(1, "--workers", help="processes over frequencies"),
                   dask: Optional[str] = typer.Option(None, "--dask", help="Dask scheduler address, or "
                                                      "'local' (transfer functions over frequencies)"),
                   cache_dir: Optional[Path] = typer.Option(None, "--cache", help="transfer-function cache folder"),
                   no_cache: bool = typer.Option(False, "--no-cache", help="no transfer-function cache")):
    """Propagate a finished run through several ground models (e.g. full space, half-space, layered)
    to the same receivers and write their levels side by side (figure + table) as HTML."""
    from ..ground.cache import default_cache_dir
    from ..propagation.chain import load_ground, propagate_dataset
    from ..report.ground_comparison import ground_comparison_html
    from ..results.result import atomic_write, open_result
    from ..sweep.backends import DaskBackend

    if output.suffix.lower() not in (".html", ".htm"):
        fail(CaseError(f"--output: {output.name!r} must end in .html"), 2)
    names = [p.stem for p in ground_files] if labels is None else [s.strip() for s in labels.split(",")]
    if len(names) != len(ground_files):
        fail(CaseError(f"--labels: {len(names)} labels for {len(ground_files)} ground files"), 2)
    if not result_file.is_file():
        fail(CaseError(f"{result_file}: result file does not exist"), 2)
    try:
        grounds = [load_ground(p) for p in ground_files]
        ds = open_result(result_file)
    except CaseError as exc:
        fail(exc, 2)
    except (OSError, ValueError) as exc:
        fail(CaseError(f"{result_file}: not a metrovib result file ({exc})"), 2)
    cache = None if no_cache else (cache_dir or default_cache_dir())
    t0 = time.perf_counter()
    results = []
    try:
        with contextlib.ExitStack() as stack:
            pool = DaskBackend(dask, workers).connect(stack) if dask is not None else workers
            for name, ground in zip(names, grounds):
                results.append((name, propagate_dataset(ds, ground, workers=pool, base_dir=result_file.parent,
                                                        cache_dir=cache)))
        text = ground_comparison_html(results, source=result_file.name)
    except CaseError as exc:
        fail(f"--{exc}" if str(exc).startswith("dask:") else exc, 2)
    if save is not None:
        save.mkdir(parents=True, exist_ok=True)
        for name, out in results:
            atomic_write(save / f"{name}.nc", lambda tmp, o=out: o.to_netcdf(tmp, engine="netcdf4", format="NETCDF4"))
    atomic_write(output, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))
    tab = Table(title="FTA free-field level [VdB]", header_style="bold")
    tab.add_column("receiver")
    for name in names:
        tab.add_column(name, justify="right")
    first = results[0][1]
    for i, r in enumerate(first["receiver"].values):
        tab.add_row(str(r), *[f"{float(o['receiver_fta_vdb'][i]):.1f}" for _, o in results])
    console.print(tab)
    console.print(f"{len(results)} ground models; {time.perf_counter() - t0:.1f} s; wrote {output}")
