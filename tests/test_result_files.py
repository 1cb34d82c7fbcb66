"""The result-file writers without xarray/pandas write the very files xarray and pandas wrote:
same variables in the same order, dims, dtypes, attributes (values and types), fill values,
storage and data; the same CSV bytes. Also: they refuse what they do not reproduce."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import netCDF4
import numpy as np
import pytest
import xarray as xr

import metrovib
from metrovib.results.writers import Unsupported, write_csv, write_netcdf

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture(scope="module")
def small():
    case = metrovib.load_case(EXAMPLES / "paper_40ms.toml").updated({"run.x_end": 5.04})
    return metrovib.simulate(case)


def with_everything(r, band_variables=True):
    """``r`` with node, receiver, band and source coordinates, their variables and extra attributes."""
    nt, nx = r.time.size, 7
    rng = np.random.default_rng(3)
    series = dict(r.series)
    series["blocked_invert_force_per_metre"] = rng.normal(size=(nt, nx))
    series["receiver_velocity"] = rng.normal(size=(nt, 2))
    series["receiver_building"] = np.array(["", "wood frame house"])
    series["floor_fta_vdb"] = np.array([44.7, 51.25])
    if band_variables:
        series["floor_vdb"] = rng.normal(size=(3, 2))
    series["irregularity_by_source"] = rng.normal(size=(nt, r.n_wheels, 2))
    coords = {"x_node": np.linspace(0.0, 3.6, nx), "receiver": ["above", "y = 10 m"],
              "band": np.array([25.0, 31.5, 40.0]), "band_exact": 10 ** (np.arange(14, 17) / 10)}
    attrs = {"propagation_coupling": "substructure", "propagation_track_factor": 1.0,
             "ground": 'name = "µ-soil, ± 15 %"\n', "tags": ["a", "b"]}
    return dataclasses.replace(r, series=series, coords=coords, attrs=attrs,
                               source_names=["irregularity: fra", "irregularity[1]: defect"])


def describe(path):
    """Everything a reader can see in a NetCDF file, in file order, with types."""
    out = []
    with netCDF4.Dataset(path) as ds:
        ds.set_auto_maskandscale(False)
        out.append(("format", ds.data_model, ds.disk_format))
        out.append(("dims", [(d.name, len(d), d.isunlimited()) for d in ds.dimensions.values()]))
        for a in ds.ncattrs():
            v = ds.getncattr(a)
            out.append(("global", a, type(v).__name__, np.asarray(v).dtype.str, np.asarray(v).tolist()))
        for name, v in ds.variables.items():
            out.append(("var", name, str(v.dtype), v.dimensions, v.chunking(), v.filters(), v.endian()))
            for a in v.ncattrs():
                x = v.getncattr(a)
                out.append(("attr", name, a, type(x).__name__, np.asarray(x).dtype.str,
                            "nan" if isinstance(x, float) and np.isnan(x) else np.asarray(x).tolist()))
            data = v[...]
            out.append(("data", name, np.asarray(data).tolist()))
    return out


def xarray_written(r, path):
    r.to_xarray().to_netcdf(path, engine="netcdf4", format="NETCDF4")
    return path


@pytest.mark.parametrize("kind", ["paper", "everything", "unused band coordinate"])
def test_netcdf_is_the_file_xarray_writes(small, tmp_path, kind):
    r = {"paper": small, "everything": with_everything(small),
         "unused band coordinate": with_everything(small, band_variables=False)}[kind]
    new = r.save(tmp_path / "new.nc")
    old = xarray_written(r, tmp_path / "old.nc")
    a, b = describe(new), describe(old)
    assert len(a) == len(b)
    for x, y in zip(a, b):                                  # item by item: a failure names the item
        assert x == y
    names = [x[1] for x in a if x[0] == "var"]
    if kind == "everything":
        assert ("attr", "floor_vdb", "coordinates", "str", "<U10", "band_exact") in a
    if kind == "unused band coordinate":
        assert ("global", "coordinates", "str", "<U10", "band_exact") in a
    assert names[-4:] == ["time", "wheel", "probe", "vehicle_dof"] if kind == "paper" else "source" in names
    with xr.open_dataset(new, engine="netcdf4") as dn, xr.open_dataset(old, engine="netcdf4") as do:
        xr.testing.assert_identical(dn.load(), do.load())
        for k in do.variables:
            enc_n = {e: v for e, v in dn[k].encoding.items() if e != "source"}
            enc_o = {e: v for e, v in do[k].encoding.items() if e != "source"}
            assert repr(enc_n) == repr(enc_o), k             # repr: NaN fill values compare equal
    ds = metrovib.open_result(new)
    np.testing.assert_array_equal(ds["contact_force"].values, r["contact_force"])


@pytest.mark.parametrize("kind", ["paper", "everything"])
def test_csv_is_the_file_pandas_writes(small, tmp_path, kind):
    r = small if kind == "paper" else with_everything(small)
    new = r.save(tmp_path / "new.csv")
    r.to_pandas().to_csv(tmp_path / "old.csv", index=False, float_format="%.9g")
    text = new.read_bytes()
    assert text == (tmp_path / "old.csv").read_bytes()
    assert text.splitlines()[0].startswith(b"time,wheel_position_w0,contact_force_w0,")


def test_csv_of_integers_and_quoted_names(tmp_path):
    import pandas as pd

    cols = {"time": np.array([0.0, 1e-4, -0.0]), "n, steps": np.array([1, 2, 3]), 'say "x"': np.array([1.5, 2, 3])}
    write_csv(tmp_path / "a.csv", cols)
    pd.DataFrame(cols).to_csv(tmp_path / "b.csv", index=False, float_format="%.9g")
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()


@pytest.mark.parametrize("data, attrs, what", [
    ({"flag": ("time", np.array([True, False]))}, {}, "flag: dtype bool"),
    ({"z": ("time", np.array([1j, 2j]))}, {}, "z: dtype complex128"),
    ({"x": ("time", np.zeros(2))}, {"ok": True}, "ok: boolean attribute"),
    ({"x": ("time", np.zeros(2))}, {"d": {"a": 1}}, "d: attribute of type dict"),
    ({"x": np.zeros(2)}, {}, "x: not a (dims, data[, attrs]) tuple"),
])
def test_what_the_writer_does_not_reproduce_is_refused_before_writing(tmp_path, data, attrs, what):
    with pytest.raises(Unsupported, match="^" + re.escape(what)):
        write_netcdf(tmp_path / "x.nc", data, {}, attrs)
    assert not (tmp_path / "x.nc").exists()


def test_a_result_the_writer_refuses_is_written_by_xarray(small, tmp_path):
    r = dataclasses.replace(small, series={**small.series, "flag": ("time", small.time > 0)})
    path = r.save(tmp_path / "r.nc")
    with xr.open_dataset(path) as ds:
        np.testing.assert_array_equal(ds["flag"].values, small.time > 0)
