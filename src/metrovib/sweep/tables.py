"""Statistics over random realisations and the summary files of a sweep (above the store).

The per-run metrics of each case come from :func:`metrovib.assess.metrics.case_metrics`.
:func:`seed_statistics` summarises one metric over the seeds; :func:`write_summary` assembles a
sweep's ``summary.csv``/``.parquet``/``.nc`` and ``statistics.csv``/``.parquet`` from the case
records, always in expansion order, so the files do not depend on how the cases were run.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np

from ..assess.metrics import metric_units
from ..results.result import atomic_write

if TYPE_CHECKING:  # pragma: no cover
    from .spec import Sweep

__all__ = ["seed_statistics", "summary_table", "statistics_table", "summary_dataset", "write_summary", "rebuild_summary"]

# ============================================================================ statistics
def seed_statistics(values, percentiles: Sequence[float]) -> dict:
    """Statistics of one metric over realisations; NaN entries (failed runs) are left out.

    Returns ``n`` (finite values), ``mean``, ``std`` (sample, ddof = 1; NaN for n < 2), ``min``,
    ``max`` and ``p{q}`` (numpy's linear interpolation) for every q in ``percentiles``.
    """
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    n = v.size
    out = {"n": float(n), "mean": float(np.mean(v)) if n else np.nan,
           "std": float(np.std(v, ddof=1)) if n > 1 else np.nan,
           "min": float(np.min(v)) if n else np.nan, "max": float(np.max(v)) if n else np.nan}
    for q in percentiles:
        out[f"p{q:g}"] = float(np.percentile(v, q)) if n else np.nan
    return out


# ============================================================================ tables
def _metric_names(records: Sequence) -> list:
    names: dict = {}
    for rec in records:
        if rec and rec.get("status") == "ok":
            names.update(dict.fromkeys(rec["metrics"]))
    return list(names)


def _column(values: list):
    """A uniform column: numbers (NaN for None), strings, or JSON text for anything else."""
    def number(v):
        return isinstance(v, (int, float)) and not isinstance(v, bool)
    if all(number(v) for v in values) and any(isinstance(v, float) for v in values):
        return [float(v) for v in values]
    if all(number(v) or isinstance(v, bool) for v in values):
        return list(values)
    if all(number(v) or v is None for v in values):
        return [np.nan if v is None else float(v) for v in values]
    if all(isinstance(v, str) for v in values):
        return list(values)
    return [v if isinstance(v, str) else json.dumps(v, sort_keys=True) for v in values]


def summary_table(sweep: "Sweep", records: Mapping[str, Any]):
    """One row per case (expansion order): ``case``, ``key``, the sweep's columns, ``status``
    (ok | failed | missing), ``ensemble_size`` (members of the ensemble that computed the case;
    1: a single run, 0: missing), ``error`` and the metrics (NaN where a case has none)."""
    import pandas as pd

    recs = [records.get(c.key) for c in sweep.cases]
    metrics = _metric_names(recs)
    data: dict = {"case": [c.index for c in sweep.cases], "key": [c.key for c in sweep.cases]}
    for col in sweep.columns:
        data[col] = _column([c.values.get(col) for c in sweep.cases])
    data["status"] = [r["status"] if r else "missing" for r in recs]
    data["ensemble_size"] = [int(r.get("ensemble_size", 1)) if r else 0 for r in recs]
    data["error"] = ["" if not r or r["status"] == "ok" else _one_line(r) for r in recs]
    for name in metrics:
        data[name] = [_value(r, name) for r in recs]
    return pd.DataFrame(data)


def _one_line(rec: Mapping) -> str:
    msg = str(rec.get("message", "")).strip().splitlines()
    return f"{rec.get('error_type', 'Error')}: {msg[0] if msg else ''}"


def _value(rec, name: str) -> float:
    if not rec or rec.get("status") != "ok":
        return np.nan
    v = rec["metrics"].get(name)
    return np.nan if v is None else float(v)


def metric_columns(df) -> list:
    """The metric columns of a summary table (everything after ``error``)."""
    cols = list(df.columns)
    return cols[cols.index("error") + 1:]


def _grid(sweep: "Sweep", df, name: str) -> np.ndarray:
    """A metric of the summary table on the sweep grid (shape of :meth:`Sweep.coords`)."""
    shape = tuple(len(v) for v in sweep.coords().values())
    arr = np.full(shape, np.nan)
    for c, v in zip(sweep.cases, df[name].to_numpy()):
        arr[c.grid] = v
    return arr


def _stat_blocks(sweep: "Sweep", df, metrics: list):
    """metric -> (statistics arrays on the grid without the ``over`` dimension)."""
    dims = list(sweep.dims)
    ax = dims.index(sweep.over)
    out = {}
    for name in metrics:
        arr = np.moveaxis(_grid(sweep, df, name), ax, -1)
        rest = arr.shape[:-1]
        stats = [seed_statistics(arr[idx], sweep.percentiles) for idx in np.ndindex(*rest)]
        out[name] = {k: np.array([s[k] for s in stats]).reshape(rest) for k in stats[0]} if stats else {}
    return out


def statistics_table(sweep: "Sweep", df):
    """Statistics over ``sweep.over`` for every other grid point: one row per point (grid
    order), its coordinates, then ``{metric}_n|mean|std|min|max|p{q}``. None without ``over``."""
    import pandas as pd

    if sweep.over is None:
        return None
    coords = {d: v for d, v in sweep.coords().items() if d != sweep.over}
    points = list(np.ndindex(*(len(v) for v in coords.values())))
    data: dict = {d: _column([v[p[j]] for p in points]) for j, (d, v) in enumerate(coords.items())}
    for k in sweep.variant_keys:  # describe the explicit cases by their keys
        first = {c.grid[0]: c.values.get(k) for c in reversed(sweep.cases)}
        data[k] = _column([first.get(p[0]) for p in points])
    for name, blocks in _stat_blocks(sweep, df, metric_columns(df)).items():
        for stat, arr in blocks.items():
            data[f"{name}_{stat}"] = arr.reshape(-1)
    return pd.DataFrame(data)


def summary_dataset(sweep: "Sweep", df):
    """The summary on the grid as an :class:`xarray.Dataset`: dimensions named as the axes
    (plus ``variant`` with explicit cases), a variable per metric, ``status``, ``key`` and
    ``ensemble_size``;
    with ``over``, ``{metric}_mean|std|min|max`` without that dimension and
    ``{metric}_percentile`` along ``percentile``."""
    import xarray as xr

    coords = sweep.coords()
    dims = list(sweep.dims)
    xcoords = {d: (d, _column(list(v)), {"long_name": f"sweep axis {d}"}) for d, v in coords.items()}
    for k in sweep.variant_keys:
        first = {c.grid[0]: c.values.get(k) for c in reversed(sweep.cases)}
        xcoords[k] = ("variant", _column([first.get(i) for i in coords["variant"]]), {})
    data = {}
    for name in ("status", "key"):
        arr = np.full(tuple(len(v) for v in coords.values()), "", dtype=object)
        for c, v in zip(sweep.cases, df[name]):
            arr[c.grid] = v
        data[name] = (dims, arr.astype(str), {"long_name": f"case {name}"})
    size = np.zeros(tuple(len(v) for v in coords.values()), dtype=np.int64)
    for c, v in zip(sweep.cases, df["ensemble_size"]):
        size[c.grid] = v
    data["ensemble_size"] = (dims, size, {"units": "1", "long_name": "members of the ensemble that "
                                          "computed the case (1: a single run, 0: missing)"})
    metrics = metric_columns(df)
    for name in metrics:
        units, long = metric_units(name)
        data[name] = (dims, _grid(sweep, df, name), {"units": units, "long_name": long})
    if sweep.over is not None:
        rest = [d for d in dims if d != sweep.over]
        xcoords["percentile"] = ("percentile", list(sweep.percentiles), {"units": "%"})
        for name, blocks in _stat_blocks(sweep, df, metrics).items():
            units, long = metric_units(name)
            for stat in ("n", "mean", "std", "min", "max"):
                data[f"{name}_{stat}"] = (rest, blocks[stat], {
                    "units": "1" if stat == "n" else units, "long_name": f"{stat} over {sweep.over}: {long}"})
            pct = np.stack([blocks[f"p{q:g}"] for q in sweep.percentiles], axis=-1)
            data[f"{name}_percentile"] = (rest + ["percentile"], pct, {
                "units": units, "long_name": f"percentiles over {sweep.over}: {long}"})
    from .._version import __version__

    attrs = {"metrovib_version": __version__, "sweep": sweep.name, "base_case": sweep.base.to_toml(),
             "statistics_over": sweep.over or "", "source": sweep.source}
    return xr.Dataset(data, coords=xcoords, attrs=attrs)


def write_summary(out_dir, sweep: "Sweep", records: Mapping[str, Any]) -> list:
    """Write ``summary.csv``, ``.parquet``, ``.nc`` (and ``statistics.csv``, ``.parquet`` with
    ``sweep.over``) into ``out_dir``, each atomically. Returns the paths written."""
    out_dir = Path(out_dir)
    df = summary_table(sweep, records)
    written = []

    def put(name, writer):
        path = out_dir / name
        atomic_write(path, writer)
        written.append(path)
    put("summary.csv", lambda tmp: df.to_csv(tmp, index=False))
    put("summary.parquet", lambda tmp: df.to_parquet(tmp, index=False, engine="pyarrow"))
    ds = summary_dataset(sweep, df)
    put("summary.nc", lambda tmp: ds.to_netcdf(tmp, engine="netcdf4", format="NETCDF4"))
    stats = statistics_table(sweep, df)
    if stats is not None:
        put("statistics.csv", lambda tmp: stats.to_csv(tmp, index=False))
        put("statistics.parquet", lambda tmp: stats.to_parquet(tmp, index=False, engine="pyarrow"))
    return written


def rebuild_summary(store, sweep: "Sweep") -> tuple:
    """Rebuild the summary files of ``sweep`` from the case files of ``store``.

    Returns
    -------
    records : dict
        Case key -> record (None for a case not run yet), for every case of the sweep.
    written : list of Path
        The summary files written.
    """
    records = {c.key: store.load(c.key) for c in sweep.cases}
    return records, write_summary(store.root, sweep, records)
