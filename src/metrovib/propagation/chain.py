"""From the track run to receivers in the soil: the force into the tunnel, the histories, the levels.

The tunnel-soil transfer functions are :mod:`metrovib.ground` (pipe-in-pipe, full space or layered
half-space). This module is the glue between them and a metrovib run:

- the case keys ``[tunnel]``, ``[soil]``, ``[[receivers]]`` and ``[propagation]``, held by a case
  as one :class:`~metrovib.propagation.ground_keys.GroundSpec` (:mod:`metrovib.propagation.ground_keys`);
- the source: the force into the tunnel, :func:`~metrovib.propagation.invert_force.coupled_invert_force`
  (the blocked invert force of the run corrected for the tunnel's compliance);
- :func:`propagate`: receiver histories (:func:`metrovib.ground.receiver_response`), their
  one-third-octave levels, FTA building adjustments and criteria, as result variables. The
  receivers see the change of the invert force from the static state at t = 0 (the run starts in
  static equilibrium with the train standing on the track; propagating that static load would
  switch it on at t = 0, a transient of the finite record, not of the train): receiver
  displacements are measured from the static deflection under the train at t = 0.
"""

from __future__ import annotations

import logging

import numpy as np

from ..errors import CaseError, key_text
from .ground_keys import GROUND_SECTIONS, GroundSpec, ground_from_dict
from .invert_force import coupled_invert_force
from .receiver_metrics import building_sources, level_bands, receiver_levels, receiver_vlz

__all__ = ["propagate", "with_receivers", "propagate_dataset", "load_ground"]

log = logging.getLogger(__name__)


def propagate(series: dict, time, track, ground: GroundSpec, *, workers=1, cache_dir=None) -> tuple[dict, dict, dict]:
    """Receivers of a run: the invert force, the receiver histories and their levels.

    Parameters
    ----------
    series : dict
        The run's series; needs ``blocked_invert_force_per_metre`` (time, x_node) [N/m].
    time : ndarray, shape (n_time,)
        Output times [s], uniform.
    track : TrackSystem
        The assembled track of the run.
    ground : GroundSpec
        Tunnel, soil, receivers and options.
    workers, cache_dir :
        Processes over frequencies and the transfer-function cache
        (:func:`metrovib.ground.receiver_response`); a ``distributed.Client`` for Dask.

    Returns
    -------
    (variables, coords, attrs)
        New series by name (:data:`RECEIVER_VARIABLES`), coordinates (``receiver``, ``band``) and
        attributes (coupling, counts of the transfer functions, wall times).
    """
    import time as _time

    from ..ground import force_density

    if "blocked_invert_force_per_metre" not in series:
        raise CaseError("result: has no blocked_invert_force_per_metre (run the case with [tunnel], [soil] "
                        "and [[receivers]], or [output] invert_force = true)", key="invert_force")
    t0 = _time.perf_counter()
    dt = float(time[1] - time[0])
    fb = np.asarray(series["blocked_invert_force_per_metre"], dtype=float)
    cf = coupled_invert_force(fb, dt, track, ground, cache_dir=cache_dir)
    t1 = _time.perf_counter()
    out = {"invert_force_per_metre": cf.force}
    x_nodes = track.x_nodes
    bands_nominal, bands = level_bands(fb.shape[0], dt, ground.propagation.fmax)
    dx = track.element_length
    with np.errstate(divide="ignore"):
        fd_b = force_density(ground.propagation.track_factor * fb * dx, dt, track.length, bands)
        fd = force_density(cf.force * dx, dt, track.length, bands)
    out["force_density"] = fd
    out["substructure_force_change"] = fd - fd_b
    attrs = {"coupling": cf.coupling, "track_factor": ground.propagation.track_factor,
             "wall_time_coupling_s": t1 - t0}
    coords = {"band": bands_nominal, "band_exact": bands}
    if ground.receivers:
        pts = ground.points
        p = ground.propagation
        keep = np.ones(x_nodes.size, dtype=bool)
        if p.x_window is not None:
            keep = (x_nodes >= pts[:, 0].min() - p.x_window) & (x_nodes <= pts[:, 0].max() + p.x_window)
        # the change from the static state at t = 0 (module docstring): no switch-on transient
        dyn = cf.force[:, keep] - cf.force[0, keep]
        rr = ground.model.receiver_response(dyn, x_nodes[keep], dt, pts, fmax=p.fmax, tol=p.tol,
                                            freq_step=p.freq_step, workers=workers, cache_dir=cache_dir)
        out.update(receiver_displacement=rr.displacement, receiver_velocity=rr.velocity,
                   receiver_acceleration=rr.acceleration,
                   receiver_x=pts[:, 0], receiver_y=pts[:, 1], receiver_z=pts[:, 2],
                   receiver_building=np.array([r.building or "" for r in ground.receivers], dtype=str))
        out.update(receiver_levels(rr.velocity, dt, ground, bands))
        out.update(receiver_vlz(rr.acceleration, dt, out["building_adjustment"], ground))
        coords["receiver"] = [r.name for r in ground.receivers]
        info = rr.attrs
        attrs.update(transfer_n_modes_max=int(np.max(info["n_modes"])),
                     transfer_n_xi_max=int(np.max(info["n_xi"])),
                     transfer_converged=int(bool(np.all(info["converged"]))),
                     transfer_n_freqs=int(len(info["transfer_freqs"])), fmax=float(p.fmax),
                     building_sources=building_sources(ground),
                     wall_time_receivers_s=_time.perf_counter() - t1)
    return out, coords, attrs


def with_receivers(result, ground: GroundSpec, track=None, *, workers=1, cache_dir=None):
    """A copy of a :class:`~metrovib.results.result.Result` with :func:`propagate`'s variables added.

    ``track`` defaults to the track rebuilt from the result's resolved case.

    Parameters
    ----------
    result : Result
        A run holding ``blocked_invert_force_per_metre`` [N/m].
    ground : GroundSpec
        Tunnel, soil, receivers (positions [m]) and options.
    track : TrackSystem, optional
        The assembled track of the run.
    workers, cache_dir :
        Processes over frequencies and the transfer-function cache, as in :func:`propagate`.
    """
    import dataclasses

    if track is None:
        import tomllib

        from ..case.config import case_from_dict
        from ..track.forms import build_track

        track = build_track(case_from_dict(tomllib.loads(result.case_toml)).track)
    new, coords, attrs = propagate(result.series, result.time, track, ground, workers=workers,
                                   cache_dir=cache_dir)
    import tomli_w

    return dataclasses.replace(result, series={**result.series, **new}, coords={**result.coords, **coords},
                               attrs={**result.attrs, **{f"propagation_{k}": v for k, v in attrs.items()},
                                      "ground": tomli_w.dumps(ground.to_dict())})


def propagate_dataset(ds, ground: GroundSpec, *, workers=1, cache_dir=None, base_dir="."):
    """Receivers of a saved run (``metrovib propagate``): an :class:`xarray.Dataset` of the new variables.

    ``ds`` is a result file opened with :func:`metrovib.results.result.open_result`; its resolved case
    rebuilds the track. The dataset holds the receiver variables, their coordinates, the ground
    case (``ground`` attribute, TOML) and the run's case (``case``).

    Parameters
    ----------
    ds : xarray.Dataset
        A saved run with ``blocked_invert_force_per_metre`` [N/m] and ``time`` [s].
    ground : GroundSpec
        Tunnel, soil, receivers (positions [m]) and options.
    workers, cache_dir :
        Processes over frequencies and the transfer-function cache, as in :func:`propagate`.
    base_dir : str or Path
        Folder that file names in the run's case are relative to.
    """
    import tomli_w
    import xarray as xr

    from ..assess.assessment import rebuild_case
    from ..track.forms import build_track

    if "blocked_invert_force_per_metre" not in ds:
        raise CaseError("result: has no blocked_invert_force_per_metre; re-run the case with [output] "
                        "invert_force = true (or with [tunnel] and [soil])", key="output.invert_force")
    case = rebuild_case(ds, base_dir)
    track = build_track(case.track)
    series = {"blocked_invert_force_per_metre": ds["blocked_invert_force_per_metre"].values}
    new, coords, attrs = propagate(series, ds["time"].values, track, ground, workers=workers,
                                   cache_dir=cache_dir)
    from ..results.result import COORDS, VARIABLES
    from ..results.result_format import FORMAT_ATTRIBUTE, RESULT_FORMAT_VERSION

    cds = {"time": ds["time"], "x_node": ("x_node", track.x_nodes, {"units": "m", "long_name": COORDS["x_node"][1]})}
    for k, v in coords.items():
        cds[k] = ("band" if k == "band_exact" else k, np.asarray(v), {"units": COORDS[k][0], "long_name": COORDS[k][1]})
    data = {k: (VARIABLES[k][0], v, {"units": VARIABLES[k][1], "long_name": VARIABLES[k][2]}) for k, v in new.items()}
    out = xr.Dataset(data, coords=cds)
    out.attrs.update({f"propagation_{k}": v for k, v in attrs.items()})
    out.attrs["case"] = ds.attrs.get("case", "")
    out.attrs["ground"] = tomli_w.dumps(ground.to_dict())
    out.attrs["name"] = ds.attrs.get("name", "")
    out.attrs[FORMAT_ATTRIBUTE] = RESULT_FORMAT_VERSION
    return out


def load_ground(path) -> GroundSpec:
    """Read a GROUND.toml (``[tunnel]``, ``[soil]``, ``[[receivers]]``, optional ``[propagation]``).

    Parameters
    ----------
    path : str or Path
        The ground file (lengths in [m], moduli in [Pa], frequencies in [Hz]).

    Raises
    ------
    CaseError
        Unknown sections or keys, or invalid values.
    """
    from ..case.config import read_toml

    data = read_toml(path, "ground file")
    errors = [f"{key_text(k)}: unknown section or key; allowed: {', '.join(GROUND_SECTIONS)}"
              for k in data if k not in GROUND_SECTIONS]
    from ..case.config import _format_errors

    ground = ground_from_dict(data, errors, _format_errors, need_receivers=True)
    if errors:
        raise CaseError(errors, key=errors[0].split(":")[0])
    return ground
