"""Results: time series with coordinates, units and the resolved case; NetCDF and CSV output.

Variable names, dimensions and units are the public contract of ``docs/case-format.md``.
Files are written atomically (a temporary file in the same folder, fsynced, then renamed), so a
result file is either complete or absent.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..model.observers import OBSERVER_VARIABLES
from .result_format import FORMAT_ATTRIBUTE, RECEIVER_VARIABLES, RESULT_FORMAT_VERSION, check_result_format
from .safe_output import atomic_write
from .writers import Unsupported, write_csv, write_netcdf

__all__ = ["Result", "open_result", "atomic_write"]

#: (dims, units, long_name) of every series a Result carries.
VARIABLES = {
    "wheel_position": (("time", "wheel"), "m", "position of each wheel along the track"),
    "contact_force": (("time", "wheel"), "N", "wheel-rail contact force, + compressive"),
    "irregularity_at_wheel": (("time", "wheel"), "m", "rail irregularity under each wheel, + upward"),
    "irregularity_by_source": (("time", "wheel", "source"), "m",
                               "share of each excitation source in the irregularity under each wheel, + upward"),
    "rail_displacement_at_wheel": (("time", "wheel"), "m", "rail displacement under each wheel, + down"),
    "displacement": (("time", "probe"), "m", "displacement of the probed layer, + downward"),
    "velocity": (("time", "probe"), "m/s", "velocity of the probed layer, + downward"),
    "acceleration": (("time", "probe"), "m/s^2", "acceleration of the probed layer, + downward"),
    "vehicle_displacement": (("time", "vehicle_dof"), "m", "vehicle displacement, + downward"),
    "vehicle_velocity": (("time", "vehicle_dof"), "m/s", "vehicle velocity, + downward"),
    "vehicle_acceleration": (("time", "vehicle_dof"), "m/s^2", "vehicle acceleration, + downward"),
    **OBSERVER_VARIABLES,
    **RECEIVER_VARIABLES,
}

#: units and long names of the optional coordinates (present with the variables that use them)
COORDS = {
    "x_node": ("m", "position of the track node along the track"),
    "receiver": ("1", "receiver name"),
    "band": ("Hz", "nominal one-third-octave band centre"),
    "band_exact": ("Hz", "exact base-10 one-third-octave band centre"),
}


@dataclass
class Result:
    """The outcome of :func:`metrovib.simulate`.

    Attributes
    ----------
    time : ndarray, shape (n_out,)
        Output times [s]; t = 0 is the static state.
    series : dict of str -> ndarray
        The arrays named in ``VARIABLES``.
    probe_layer : list of str, probe_x : ndarray
        Probe coordinates (layer name, position [m]).
    vehicle_dofs : tuple of str
        Names of the vehicle DOFs.
    case_toml : str
        The fully resolved case.
    counters : dict
        Solver counters and run statistics (plain scalars).
    coords : dict of str -> ndarray
        Optional coordinates (``x_node``, ``receiver``, ``band``; :data:`COORDS`).
    attrs : dict
        Further attributes (plain scalars/strings), e.g. ``propagation_coupling``.
    source_names : list of str
        The excitation sources (``irregularity[i]: model``) when the case has several.
    """

    time: np.ndarray
    series: dict
    probe_layer: list
    probe_x: np.ndarray
    vehicle_dofs: tuple
    case_toml: str
    name: str = ""
    counters: dict = field(default_factory=dict)
    coords: dict = field(default_factory=dict)
    attrs: dict = field(default_factory=dict)
    source_names: list = field(default_factory=list)

    def __getitem__(self, key):
        return self.series[key]

    @property
    def n_wheels(self) -> int:
        return self.series["contact_force"].shape[1]

    def to_xarray(self):
        """An :class:`xarray.Dataset` with coordinates, units and the case in the attributes."""
        import xarray as xr

        data, coords, attrs = self.layout()
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def layout(self) -> tuple[dict, dict, dict]:
        """``(data, coords, attrs)``: the arguments of ``xarray.Dataset`` for this result.

        Variables and coordinates are ``(dims, array, attrs)`` tuples (units and long names in the
        attributes); :meth:`to_xarray` and the NetCDF writer both start from here.
        """
        from .._version import __version__

        coords = {
            "time": ("time", self.time, {"units": "s", "long_name": "time"}),
            "wheel": ("wheel", np.arange(self.n_wheels), {"units": "1", "long_name": "wheel index, leading first"}),
            "probe": ("probe", np.arange(len(self.probe_x)), {"units": "1", "long_name": "probe index"}),
            "vehicle_dof": ("vehicle_dof", list(self.vehicle_dofs), {"units": "1", "long_name": "vehicle DOF"}),
        }
        for k, v in self.coords.items():
            dim = "band" if k == "band_exact" else k
            coords[k] = (dim, np.asarray(v), {"units": COORDS[k][0], "long_name": COORDS[k][1]})
        if self.source_names:
            coords["source"] = ("source", list(self.source_names), {"units": "1", "long_name": "excitation source"})
        data = {k: (VARIABLES[k][0], v, {"units": VARIABLES[k][1], "long_name": VARIABLES[k][2]})
                for k, v in self.series.items() if k in VARIABLES}
        for k, v in self.series.items():
            if k not in VARIABLES:
                data[k] = v
        data["probe_layer"] = ("probe", np.array(self.probe_layer, dtype=str),
                               {"units": "1", "long_name": "track layer of the probe"})
        data["probe_x"] = ("probe", np.asarray(self.probe_x, dtype=float),
                           {"units": "m", "long_name": "position of the probe"})
        attrs = {"metrovib_version": __version__, FORMAT_ATTRIBUTE: RESULT_FORMAT_VERSION,
                 "case": self.case_toml, "name": self.name}
        attrs.update({f"counter_{k}": v for k, v in self.counters.items()})
        attrs.update(self.attrs)
        return data, coords, attrs

    def to_pandas(self):
        """Wide table of every series: one row per output time, columns ``name_w0``, ``name_p0``..."""
        import pandas as pd

        return pd.DataFrame(self.columns())

    def columns(self) -> dict:
        """The columns of :meth:`to_pandas` and of the CSV file (name -> 1-D array)."""
        cols = {"time": self.time}
        for k, arr in self.series.items():
            if k not in VARIABLES or VARIABLES[k][0][0] != "time" or VARIABLES[k][0][1:] == ("x_node",):
                continue                 # node-grid and band variables: NetCDF only
            if arr.ndim == 1:
                cols[k] = arr
                continue
            if arr.ndim > 2:                       # per-source shares: NetCDF only
                continue
            dim = VARIABLES[k][0][1]
            labels = {"vehicle_dof": self.vehicle_dofs,
                      "receiver": self.coords.get("receiver", ())}.get(dim, range(arr.shape[1]))
            tag = {"wheel": "w", "probe": "p", "vehicle_dof": "", "receiver": ""}[dim]
            for j, lab in enumerate(labels):
                cols[f"{k}_{tag}{lab}"] = arr[:, j]
        return cols

    def plot(self) -> dict:
        """The paper's figures of this result (:func:`metrovib.report.plots.paper_figures`) as
        :class:`matplotlib.figure.Figure` objects by name; matplotlib is imported only here."""
        from ..report.plots import paper_figures

        return paper_figures(self.to_xarray())

    def save(self, path) -> Path:
        """Write ``.nc`` (NetCDF-4) or ``.csv``, atomically. Returns the path written."""
        path = Path(path)
        suffix = path.suffix.lower()
        if suffix == ".nc":
            atomic_write(path, lambda tmp: self._write_netcdf(tmp))
        elif suffix == ".csv":
            atomic_write(path, lambda tmp: self._write_csv(tmp))
        else:
            raise ValueError(f"result path {str(path)!r}: unknown suffix {path.suffix!r}; allowed: .nc, .csv")
        return path

    def _write_netcdf(self, tmp) -> None:
        """The NetCDF file, written by :func:`metrovib.results.writers.write_netcdf` (no xarray);
        through xarray when the result holds something that writer does not handle."""
        try:
            write_netcdf(tmp, *self.layout())
        except Unsupported:
            self.to_xarray().to_netcdf(tmp, engine="netcdf4", format="NETCDF4")

    def _write_csv(self, tmp) -> None:
        """The CSV file, written by :func:`metrovib.results.writers.write_csv` (no pandas)."""
        try:
            write_csv(tmp, self.columns())
        except Unsupported:
            self.to_pandas().to_csv(tmp, index=False, float_format="%.9g")


def open_result(path):
    """Open a result file written by :meth:`Result.save` as an :class:`xarray.Dataset`.

    Parameters
    ----------
    path : str or pathlib.Path
        A ``.nc`` (NetCDF-4) result file; every variable carries its ``units`` (SI) and
        ``long_name`` attributes.

    Returns
    -------
    xarray.Dataset
        The whole file loaded into memory (the file is closed on return).

    Raises
    ------
    metrovib.errors.ResultFormatError
        The file was written in a newer result format (``metrovib_format_version``) than this
        metrovib reads; a file without the attribute is format 1.
    """
    import xarray as xr

    with xr.open_dataset(path, engine="netcdf4") as ds:
        check_result_format(ds.attrs, path)
        return ds.load()
