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
  switch it on at t = 0, a transient of the finite record, not of the train). The run also
  starts the train abruptly at full speed and ends it abruptly: at the receivers both would be
  steps of the quasi-static passage, broadband transients inside the record. So the force record
  is continued ``propagation.roll`` seconds (default ``ROLL_S``) before t = 0 and after its end with its first and last patterns
  moving on at the train's speed (:func:`rolled`: the train arriving and leaving steadily), and the
  receivers see the change from the first state of that continuation; the histories are kept for
  the run's own times.

The bands and overall levels follow the case's ``[assessment]``
(:mod:`metrovib.propagation.receiver_metrics`): band levels without leakage, overall levels
band-limited to the vibration bands; the result's attributes ``propagation_vibration_bands`` and
``propagation_vlz_bands`` say which range each overall level used.
"""

from __future__ import annotations

import logging

import numpy as np

from ..errors import CaseError, key_text
from .ground_keys import GROUND_SECTIONS, GroundSpec, ground_from_dict
from .invert_force import coupled_invert_force
from .receiver_metrics import (building_sources, level_bands, receiver_levels, receiver_vlz, resolved_fmax,
                               vibration_range)
from .receiver_noise import general_assessment_levels, noise_range, receiver_noise

__all__ = ["propagate", "with_receivers", "propagate_dataset", "load_ground", "rolled", "ROLL_S"]

log = logging.getLogger(__name__)

#: default seconds the force record is continued before t = 0 and after its end (:func:`rolled`;
#: the case key ``propagation.roll``)
ROLL_S = 2.0


def rolled(force, dt, x_nodes, speed, seconds=ROLL_S):
    """The force record continued before its start and after its end by its first and last patterns
    moving on at ``speed`` (+x): ``f(x, -s) = f(x + v s, 0)``, ``f(x, T + s) = f(x - v s, T)``.

    A steady train arriving and leaving instead of one that starts and stops abruptly (module
    docstring); the patterns are interpolated linearly between nodes and are zero where they come
    from beyond the track's ends.

    Parameters
    ----------
    force : ndarray, shape (n_time, n_node)
        Force per metre on the nodes [N/m].
    dt : float
        Time step [s].
    x_nodes : ndarray, shape (n_node,)
        Node positions [m], increasing.
    speed : float
        Train speed [m/s] (0 or None: no continuation).
    seconds : float
        Duration of each continuation [s].

    Returns
    -------
    (ndarray, shape (n_time + 2 n_roll, n_node), int n_roll)
    """
    n = int(round(seconds / dt)) if speed else 0
    if n == 0:
        return force, 0
    shift = speed * dt * np.arange(1, n + 1)
    pre = np.array([np.interp(x_nodes + d, x_nodes, force[0], left=0.0, right=0.0) for d in shift[::-1]])
    post = np.array([np.interp(x_nodes - d, x_nodes, force[-1], left=0.0, right=0.0) for d in shift])
    return np.concatenate([pre, force, post]), n


def propagate(series: dict, time, track, ground: GroundSpec, *, assessment=None, train_length=None, speed=None,
              track_model=None, workers=1, cache_dir=None) -> tuple[dict, dict, dict]:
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
    assessment : AssessmentParams, optional
        The case's ``[assessment]``: the bands of the levels (default 4-80 Hz vibration, 16-250 Hz
        noise).
    train_length : (float, str), optional
        The train's length [m] for the force density and how it was found
        (:func:`metrovib.vehicle.train_length`); default the modelled track length.
    speed : float, optional
        Train speed [m/s]: the force record is continued before and after the run at this speed
        (:func:`rolled`); default none (the receivers see the run start and stop abruptly). Also the
        speed of the FTA general assessment beside the levels (NaN without it).
    track_model : str, optional
        The case's ``track.model``: the track treatment of the FTA general assessment
        (:mod:`metrovib.propagation.receiver_noise`).
    workers, cache_dir :
        Processes over frequencies and the transfer-function cache
        (:func:`metrovib.ground.receiver_response`); a ``distributed.Client`` for Dask.

    Returns
    -------
    (variables, coords, attrs)
        New series by name (:data:`RECEIVER_VARIABLES`), coordinates (``receiver``, ``band``) and
        attributes (coupling, counts of the transfer functions, the band ranges of the levels,
        wall times).

    Raises
    ------
    CaseError
        When ``propagation.fmax`` (or the output's sampling rate) cuts a band of the
        ``[assessment]`` vibration range.
    """
    import time as _time

    from ..assess.record_levels import range_description
    from ..case.params import AssessmentParams
    from ..ground import force_density

    if "blocked_invert_force_per_metre" not in series:
        raise CaseError("result: has no blocked_invert_force_per_metre (run the case with [tunnel], [soil] "
                        "and [[receivers]], or [output] invert_force = true)", key="invert_force")
    assessment = assessment or AssessmentParams()
    t0 = _time.perf_counter()
    dt = float(time[1] - time[0])
    fb = np.asarray(series["blocked_invert_force_per_metre"], dtype=float)
    fmax = resolved_fmax(ground.propagation.fmax, assessment, fb.shape[0], dt)
    bands_nominal, bands = level_bands(fb.shape[0], dt, fmax, assessment)
    vib = vibration_range(bands, assessment, fmax=fmax)
    x_nodes = track.x_nodes
    fb_ext, n_roll = rolled(fb, dt, x_nodes, speed, ground.propagation.roll)
    cf = coupled_invert_force(fb_ext, dt, track, ground, fmax=fmax, cache_dir=cache_dir)
    run = slice(n_roll, n_roll + fb.shape[0])
    t1 = _time.perf_counter()
    out = {"invert_force_per_metre": cf.force[run]}
    dx = track.element_length
    length, length_how = train_length or (track.length, "modelled track length (no vehicle given)")
    with np.errstate(divide="ignore"):
        fd_b = force_density(ground.propagation.track_factor * fb * dx, dt, length, bands)
        fd = force_density(cf.force[run] * dx, dt, length, bands)
    out["force_density"] = fd
    out["substructure_force_change"] = fd - fd_b
    nom_vib = bands_nominal[vib[0]]
    attrs = {"coupling": cf.coupling, "track_factor": ground.propagation.track_factor,
             "force_density_length_m": float(length), "force_density_length": length_how,
             "vibration_bands": range_description(nom_vib[0], nom_vib[-1], vib[1]),
             "vibration_band_lower_hz": vib[1][0], "vibration_band_upper_hz": vib[1][1],
             "vlz_bands": "band 1-80 Hz one-third-octave centres (GB 10071), edges 0.8913-89.13 Hz, "
                          "record evenly extended",
             "noise_bands": range_description(*assessment.noise_bands, assessment.edges("noise"), extension=False),
             "band_levels": "one-third-octave rms over the record, evenly extended (no leakage of its ends)",
             "fmax": float(fmax), "roll_s": n_roll * dt, "wall_time_coupling_s": t1 - t0}
    coords = {"band": bands_nominal, "band_exact": bands}
    if ground.receivers:
        pts = ground.points
        p = ground.propagation
        keep = np.ones(x_nodes.size, dtype=bool)
        if p.x_window is not None:
            keep = (x_nodes >= pts[:, 0].min() - p.x_window) & (x_nodes <= pts[:, 0].max() + p.x_window)
        # the change from the first (static) state (module docstring): no switch-on transient
        dyn = cf.force[:, keep] - cf.force[0, keep]
        rr = ground.model.receiver_response(dyn, x_nodes[keep], dt, pts, fmax=fmax, tol=p.tol,
                                            freq_step=p.freq_step, workers=workers, cache_dir=cache_dir)
        out.update(receiver_displacement=rr.displacement[run], receiver_velocity=rr.velocity[run],
                   receiver_acceleration=rr.acceleration[run],
                   receiver_x=pts[:, 0], receiver_y=pts[:, 1], receiver_z=pts[:, 2],
                   receiver_building=np.array([r.building or "" for r in ground.receivers], dtype=str))
        out.update(receiver_levels(out["receiver_velocity"], dt, ground, bands, vib))
        out.update(receiver_vlz(out["receiver_acceleration"], dt, out["building_adjustment"], ground))
        noise = noise_range(bands, assessment)
        out.update(receiver_noise(out["receiver_velocity"], dt, ground, bands, out, noise))
        general, general_attrs = general_assessment_levels(ground, speed, track_model)
        out.update(general)
        attrs.update(general_attrs)
        attrs["noise_bands_used"] = (range_description(bands_nominal[noise[0]][0], bands_nominal[noise[0]][-1],
                                                       noise[1], extension=False)
                                     + ("" if noise[2] else " (fmax cuts assessment.noise_bands: the noise "
                                                            "levels miss its upper bands)")) if np.any(noise[0]) \
            else "none: the record carries no noise band"
        coords["receiver"] = [r.name for r in ground.receivers]
        info = rr.attrs
        attrs.update(transfer_n_modes_max=int(np.max(info["n_modes"])),
                     transfer_n_xi_max=int(np.max(info["n_xi"])),
                     transfer_converged=int(bool(np.all(info["converged"]))),
                     transfer_n_freqs=int(len(info["transfer_freqs"])),
                     building_sources=building_sources(ground),
                     wall_time_receivers_s=_time.perf_counter() - t1)
    return out, coords, attrs


def _case_inputs(case) -> dict:
    """What :func:`propagate` takes from the run's case: its ``[assessment]``, the train length and speed."""
    from ..vehicle.full_car import train_length

    return {"assessment": case.assessment, "train_length": train_length(case.vehicle), "speed": case.run.speed,
            "track_model": case.track.model}


def with_receivers(result, ground: GroundSpec, track=None, *, workers=1, cache_dir=None):
    """A copy of a :class:`~metrovib.results.result.Result` with :func:`propagate`'s variables added.

    ``track`` defaults to the track rebuilt from the result's resolved case; the case's
    ``[assessment]`` and its train's length go to :func:`propagate`.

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

    from ..assess.assessment import rebuild_case

    case = rebuild_case(result.case_toml)
    if track is None:
        from ..track.forms import build_track

        track = build_track(case.track)
    new, coords, attrs = propagate(result.series, result.time, track, ground, workers=workers,
                                   cache_dir=cache_dir, **_case_inputs(case))
    import tomli_w

    return dataclasses.replace(result, series={**result.series, **new}, coords={**result.coords, **coords},
                               attrs={**result.attrs, **{f"propagation_{k}": v for k, v in attrs.items()},
                                      "ground": tomli_w.dumps(ground.to_dict())})


def propagate_dataset(ds, ground: GroundSpec, *, workers=1, cache_dir=None, base_dir="."):
    """Receivers of a saved run (``metrovib propagate``): an :class:`xarray.Dataset` of the new variables.

    ``ds`` is a result file opened with :func:`metrovib.results.result.open_result`; its resolved case
    rebuilds the track and gives the ``[assessment]`` and the train's length. The dataset holds the
    receiver variables, their coordinates, the ground case (``ground`` attribute, TOML) and the
    run's case (``case``).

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
                                   cache_dir=cache_dir, **_case_inputs(case))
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
