"""Writers of the result files without xarray or pandas: NetCDF-4 through netCDF4, CSV through ``csv``.

The files are the ones xarray (``Dataset.to_netcdf(engine="netcdf4", format="NETCDF4")``) and
pandas (``DataFrame.to_csv(index=False, float_format="%.9g")``) write from the same data: the
same variables in the same order, dimensions, dtypes (float variables carry ``_FillValue = NaN``,
strings are variable-length), attributes with their types, the CF ``coordinates`` attributes of
non-index coordinates, contiguous storage; the same CSV text. Importing xarray and pandas costs
~75 MB of memory and ~1 s, which a run that only writes its file does not need.

Anything outside the plain cases handled here (an unusual dtype or attribute value) raises
:class:`Unsupported`, and the caller falls back to xarray.
"""

from __future__ import annotations

import csv
import io
from numbers import Number

import numpy as np

__all__ = ["write_netcdf", "write_csv", "Unsupported", "CSV_ROWS"]

#: rows formatted at a time by :func:`write_csv`
CSV_ROWS = 2048


class Unsupported(TypeError):
    """The data holds something this writer does not reproduce exactly; use xarray."""


def _variable(name, spec):
    """``(dims, array, attrs)`` of a Dataset-constructor entry, or :class:`Unsupported`."""
    if not isinstance(spec, tuple) or len(spec) not in (2, 3):
        raise Unsupported(f"{name}: not a (dims, data[, attrs]) tuple")
    dims = (spec[0],) if isinstance(spec[0], str) else tuple(spec[0])
    attrs = dict(spec[2]) if len(spec) == 3 else {}
    arr = np.asarray(spec[1])
    if arr.dtype.kind == "O":
        if not all(isinstance(x, str) for x in arr.flat):
            raise Unsupported(f"{name}: object array of non-strings")
        arr = arr.astype(str)
    if arr.dtype.kind not in "iufU" or arr.ndim != len(dims) or not all(isinstance(d, str) for d in dims):
        raise Unsupported(f"{name}: dtype {arr.dtype} or dims {dims}")
    for k, v in attrs.items():
        _check_attr(f"{name}.{k}", v)
    if "_FillValue" in attrs or "coordinates" in attrs:
        raise Unsupported(f"{name}: explicit encoding attributes")
    return dims, arr, attrs


def _check_attr(name, value):
    if isinstance(value, (bool, np.bool_)):
        raise Unsupported(f"{name}: boolean attribute")
    if isinstance(value, (list, tuple)) and value and all(isinstance(x, str) for x in value):
        return
    if not isinstance(value, (str, Number, np.number)):
        raise Unsupported(f"{name}: attribute of type {type(value).__name__}")
    if isinstance(value, (complex, np.complexfloating)):
        raise Unsupported(f"{name}: complex attribute")


def _set_attr(obj, key, value):
    if isinstance(value, (list, tuple)):
        obj.setncattr_string(key, list(value))
    else:
        obj.setncattr(key, value)


def write_netcdf(path, data: dict, coords: dict, attrs: dict) -> None:
    """Write a NetCDF-4 file as ``xarray.Dataset(data, coords=coords, attrs=attrs).to_netcdf(path)`` would.

    Parameters
    ----------
    path : str or pathlib.Path
        The file to create (overwritten if it exists).
    data, coords : dict of str -> tuple
        Data variables and coordinates, each ``(dims, array[, attrs])`` (arrays in SI units,
        float, integer or string).
    attrs : dict
        Global attributes (strings, numbers, lists of strings).

    Raises
    ------
    Unsupported
        Before anything is written, when the data holds something not handled here.
    """
    import netCDF4

    coord_vars = {k: _variable(k, v) for k, v in coords.items()}
    data_vars = {k: _variable(k, v) for k, v in data.items() if k not in coord_vars}
    for k, v in attrs.items():
        _check_attr(k, v)
    variables = {**data_vars, **coord_vars}
    sizes: dict = {}
    for name, (dims, arr, _) in variables.items():
        for d, n in zip(dims, arr.shape):
            if sizes.setdefault(d, n) != n:
                raise Unsupported(f"{name}: dimension {d} has sizes {sizes[d]} and {n}")
    non_index = [k for k, (dims, _, _) in coord_vars.items() if dims != (k,)]
    if any(k in sizes for k in non_index):
        raise Unsupported("a coordinate named like a dimension but not along it")
    var_coords = {k: sorted(c for c in non_index if set(coord_vars[c][0]) <= set(dims) and k not in dims)
                  for k, (dims, _, _) in variables.items() if k not in non_index}
    written = {c for cs in var_coords.values() for c in cs}
    global_attrs = dict(attrs)
    if set(non_index) - written:
        global_attrs["coordinates"] = " ".join(sorted(set(non_index) - written))
    ds = netCDF4.Dataset(path, mode="w", clobber=True, diskless=False, persist=False, format="NETCDF4")
    try:
        for k, v in global_attrs.items():
            _set_attr(ds, k, v)
        for d, n in sizes.items():
            ds.createDimension(d, size=n)
        for name, (dims, arr, vattrs) in variables.items():
            floating = arr.dtype.kind == "f"
            dtype = str if arr.dtype.kind == "U" else arr.dtype.newbyteorder("=")
            var = ds.createVariable(varname=name, datatype=dtype, dimensions=dims, zlib=False, complevel=4,
                                    shuffle=True, fletcher32=False, contiguous=False, chunksizes=None,
                                    endian="native", least_significant_digit=None,
                                    fill_value=arr.dtype.type(np.nan) if floating else None)
            if var_coords.get(name):
                vattrs = {**vattrs, "coordinates": " ".join(var_coords[name])}
            for k, v in vattrs.items():
                _set_attr(var, k, v)
            var[...] = arr.astype(object) if arr.dtype.kind == "U" else arr
    finally:
        ds.close()


def write_csv(path, columns: dict) -> None:
    """Write ``columns`` (name -> 1-D array, one row per output time) as
    ``pandas.DataFrame(columns).to_csv(path, index=False, float_format="%.9g")`` would.

    Parameters
    ----------
    path : str or pathlib.Path
        The file to create (overwritten if it exists).
    columns : dict of str -> ndarray
        Equal-length float or integer columns (values in SI units).

    Raises
    ------
    Unsupported
        When a column is neither float nor integer, or the lengths differ.
    """
    cols = [np.asarray(v) for v in columns.values()]
    n = cols[0].shape[0] if cols else 0
    if any(c.ndim != 1 or c.shape[0] != n or c.dtype.kind not in "iuf" for c in cols):
        raise Unsupported("CSV columns must be 1-D float or integer arrays of one length")
    head = io.StringIO()
    csv.writer(head, lineterminator="\n").writerow(list(columns))
    row = ",".join("%.9g" if c.dtype.kind == "f" else "%d" for c in cols) + "\n"
    with open(path, "w", encoding="utf-8", newline="") as f:
        f.write(head.getvalue())
        for i in range(0, n, CSV_ROWS):              # in blocks: Python floats cost 32 bytes each
            f.writelines(row % r for r in zip(*(c[i:i + CSV_ROWS].tolist() for c in cols)))
