"""From the track run to receivers in the soil: the case keys, the source force and the levels.

The tunnel-soil transfer functions are :mod:`metrovib.ground` (pipe-in-pipe, full space). This
module is the glue between them and a metrovib run:

- the case keys ``[tunnel]``, ``[soil]`` (validated by :mod:`metrovib.ground.params`),
  ``[[receivers]]`` and ``[propagation]`` (:class:`ReceiverParams`, :class:`PropagationParams`),
  held by a case as one :class:`GroundSpec`;
- the PiP model registered under :data:`metrovib.registry.PROPAGATION` as ``"pip"``;
- the source: the run records ``blocked_invert_force_per_metre`` (time, x_node), the force per
  metre through the ground layer(s) of the modelled track into a *rigid* invert at every node
  (:mod:`metrovib.observers`). :func:`coupled_invert_force` turns it into the force entering the
  compliant tunnel, ``invert_force_per_metre``, by a frequency-wavenumber substructure correction
  (ground notes §1.7)::

      F(xi, w) = F_b(xi, w) / (1 + s K_s(xi, w) H_r(xi, w))  =  H_s (H_s + H_r / s)^-1 F_b

  with ``K_s = 1 / H_s = k* - k*^2 G_bb(xi, w)`` the dynamic stiffness of the track seen from the
  foot of its ground layer (``k* = k + i w c`` per metre, ``G_bb`` the receptance of the layer the
  ground springs hang from, from :func:`metrovib.receptance.receptances` on the assembled model,
  transformed over x), ``H_r`` the invert receptance of the tunnel in the soil (the ring-mode sum
  at the load line, :func:`metrovib.ground.synthesis.modal_integrand`) and ``s`` the
  ``track_factor`` (2: metrovib's tracks are half tracks, both rails load the tunnel in phase);
  ``coupling = "rigid"`` keeps ``F = F_b``;
- :func:`propagate`: receiver histories (:func:`metrovib.ground.receiver_response`), their
  one-third-octave levels, FTA building adjustments and criteria, as result variables. The
  receivers see the change of the invert force from the static state at t = 0 (the run starts in
  static equilibrium with the train standing on the track; propagating that static load would
  switch it on at t = 0, a transient of the finite record, not of the train): receiver
  displacements are measured from the static deflection under the train at t = 0.
"""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import CaseError, key_text
from .ground import cache as gcache
from .receiver_levels import BAND_RANGE, building_sources, level_bands, receiver_levels, receiver_vlz  # noqa: F401
from .receivers import (GROUND_SECTIONS, RECEIVER_VARIABLES, GroundSpec, PipModel, PipParams,  # noqa: F401
                        PropagationParams, ReceiverParams, ground_from_dict)

__all__ = ["coupled_invert_force", "CoupledForce", "propagate", "receiver_levels", "level_bands",
           "with_receivers", "propagate_dataset", "load_ground", "default_cache_dir", "track_foot_stiffness"]

log = logging.getLogger(__name__)

def default_cache_dir() -> Path:
    """``$METROVIB_CACHE`` or ``$XDG_CACHE_HOME/metrovib/ground`` (``~/.cache/metrovib/ground``)."""
    env = os.environ.get("METROVIB_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "metrovib" / "ground"


# ---------------------------------------------------------------- the source: substructure correction
@dataclass(frozen=True)
class CoupledForce:
    """Invert force of the whole track and what the correction did.

    Attributes
    ----------
    force : ndarray, shape (n_time, n_node)
        ``invert_force_per_metre`` [N/m]: track_factor x (corrected or blocked) force.
    freqs : ndarray, shape (n_f,)
        Frequencies [Hz] of the correction (empty for 'rigid').
    xi : ndarray, shape (n_xi,)
        Wavenumbers [1/m] (FFT order).
    correction : ndarray, shape (n_f, n_xi)
        ``F / F_b`` per (f, xi).
    coupling : str
    """

    force: np.ndarray
    freqs: np.ndarray
    xi: np.ndarray
    correction: np.ndarray
    coupling: str


def _ground_springs(track, omega):
    """Layer the ground springs hang from and their complex stiffness per metre k* [N/m^2]."""
    parts = [p for p in track.parts.values() if p.bottom is None]
    if not parts:
        raise CaseError("track: has no layer on the ground, nothing enters the tunnel", key="track")
    tops = {p.top for p in parts}
    if len(tops) > 1:
        raise CaseError(f"track: ground springs under several layers {sorted(tops)}; the substructure "
                        f"correction needs one (use [propagation] coupling = 'rigid')", key="propagation.coupling")
    l = track.element_length
    k = sum((p.stiffness + 1j * omega * p.damping) / (1.0 if p.continuous else l) for p in parts)
    return tops.pop(), k


def track_foot_stiffness(track, freqs, xi):
    """``K_s(xi, w) = k* - k*^2 G_bb(xi, w)`` [N/m^2]: the track seen from the foot of its ground layer.

    ``G_bb`` is the point-to-line receptance of the layer above the ground springs, from the
    mid-track node to every node (:func:`metrovib.receptance.receptances`), transformed over x on
    the node grid (``sum_m G(m dx) exp(-i xi m dx) dx``); the track ends are ignored (the response
    of the mid node has decayed there). Shape (n_f, n_xi).

    Parameters
    ----------
    track : TrackSystem
        The assembled track (its lowest springs stand on the ground).
    freqs : array_like, shape (n_f,)
        Frequencies [Hz].
    xi : array_like, shape (n_xi,)
        Wavenumbers along the track [rad/m].
    """
    from .receptance import receptances

    x = track.x_nodes
    mid = len(x) // 2
    layer, _ = _ground_springs(track, 0.0)
    G = receptances(track, layer, float(x[mid]), freqs, [(layer, float(xr)) for xr in x])   # (n_f, n_x)
    dx = track.element_length
    m = np.arange(len(x)) - mid
    phase = np.exp(-1j * np.outer(m * dx, xi))                                              # (n_x, n_xi)
    Gt = (G @ phase) * dx
    out = np.empty_like(Gt)
    for i, f in enumerate(np.atleast_1d(freqs)):
        _, k = _ground_springs(track, 2 * np.pi * f)
        out[i] = k - k * k * Gt[i]
    return out


def coupled_invert_force(blocked, dt, track, ground: GroundSpec, *, cache_dir=None) -> CoupledForce:
    """The force entering the tunnel from the run's rigid-invert force (module docstring).

    Parameters
    ----------
    blocked : array_like, shape (n_time, n_node)
        ``blocked_invert_force_per_metre`` [N/m] of the modelled track on the track's node grid.
    dt : float
        Time step of the record [s].
    track : TrackSystem
        The assembled track of the run (its node grid and matrices).
    ground : GroundSpec
    cache_dir : path, optional
        Cache of the correction table (keyed by track matrices, tunnel, soil, grids).

    Returns
    -------
    CoupledForce
        With the correction applied on the lines up to ``propagation.fmax`` (above: the blocked
        force); the 0 Hz line takes the real part of the correction at the first frequency. The
        correction acts on the change from the static state at t = 0, ``f(t) - f(0)``: the record
        starts from equilibrium, and transforming the static load itself would switch it on
        abruptly at t = 0 (a transient that is an artifact of the finite record).
    """
    from scipy.fft import fft, ifft, irfft, next_fast_len, rfft, rfftfreq

    p = ground.propagation
    fb = np.asarray(blocked, dtype=float)
    s = p.track_factor
    if p.coupling == "rigid":
        return CoupledForce(s * fb, np.zeros(0), np.zeros(0), np.zeros((0, 0)), "rigid")
    n_t, n_x = fb.shape
    n_ft = next_fast_len(2 * n_t, real=True)
    n_fx = next_fast_len(2 * n_x)
    lines = rfftfreq(n_ft, dt)
    dx = track.element_length
    xi = 2 * np.pi * np.fft.fftfreq(n_fx, dx)
    fmax = min(p.fmax, lines[-1])
    step = p.coupling_freq_step
    freqs = np.arange(step, fmax + step, step)
    freqs = freqs[freqs <= fmax + 1e-9]
    C = _correction_table(track, ground, freqs, xi, cache_dir)
    f0 = fb[0].copy()                      # the static state at t = 0: kept as it is (see the docstring)
    F = rfft(fb - f0, n=n_ft, axis=0)
    sel = np.flatnonzero(lines <= fmax)
    Fx = fft(F[sel], n=n_fx, axis=1)
    from .ground.timedomain import _interp_complex

    Cl = _interp_complex(lines[sel], freqs, C)
    Cl[lines[sel] < freqs[0]] = C[0].real        # quasi-static lines (incl. 0 Hz)
    F[sel] = ifft(Fx * Cl, axis=1)[:, :n_x]
    force = f0 + irfft(F, n=n_ft, axis=0)[:n_t]
    return CoupledForce(s * force, freqs, xi, C, "substructure")


def _correction_table(track, ground, freqs, xi, cache_dir):
    p = ground.propagation
    key = gcache.cache_key("coupling", tunnel=ground.tunnel, soil=ground.soil, freqs=freqs, xi=xi,
                           factor=p.track_factor, K=track.K.data, C=track.C.data, M=track.M.data,
                           n=track.n_dof, l=track.element_length, tol=p.tol)
    hit = gcache.load(cache_dir, "coupling", key)
    if hit is not None:
        return hit["C"]
    Ks = track_foot_stiffness(track, freqs, xi)
    model = ground.model
    axi = np.abs(xi)
    u, inv = np.unique(axi, return_inverse=True)
    Hr = np.array([model.invert_receptance(u, 2 * np.pi * f, tol=max(p.tol, 1e-3))[inv] for f in freqs])
    C = 1.0 / (1.0 + p.track_factor * Ks * Hr)
    gcache.save(cache_dir, "coupling", key, C=C)
    return C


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

    from .ground import force_density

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
    """A copy of a :class:`~metrovib.results.Result` with :func:`propagate`'s variables added.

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
        from .config import case_from_dict
        from .track import build_track
        import tomllib

        track = build_track(case_from_dict(tomllib.loads(result.case_toml)).track)
    new, coords, attrs = propagate(result.series, result.time, track, ground, workers=workers,
                                   cache_dir=cache_dir)
    import tomli_w

    return dataclasses.replace(result, series={**result.series, **new}, coords={**result.coords, **coords},
                               attrs={**result.attrs, **{f"propagation_{k}": v for k, v in attrs.items()},
                                      "ground": tomli_w.dumps(ground.to_dict())})


def propagate_dataset(ds, ground: GroundSpec, *, workers=1, cache_dir=None, base_dir="."):
    """Receivers of a saved run (``metrovib propagate``): an :class:`xarray.Dataset` of the new variables.

    ``ds`` is a result file opened with :func:`metrovib.results.open_result`; its resolved case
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

    from .assess.assessment import rebuild_case
    from .track import build_track

    if "blocked_invert_force_per_metre" not in ds:
        raise CaseError("result: has no blocked_invert_force_per_metre; re-run the case with [output] "
                        "invert_force = true (or with [tunnel] and [soil])", key="output.invert_force")
    case = rebuild_case(ds, base_dir)
    track = build_track(case.track)
    series = {"blocked_invert_force_per_metre": ds["blocked_invert_force_per_metre"].values}
    new, coords, attrs = propagate(series, ds["time"].values, track, ground, workers=workers,
                                   cache_dir=cache_dir)
    from .result_format import FORMAT_ATTRIBUTE, RESULT_FORMAT_VERSION
    from .results import COORDS, VARIABLES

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
    from .config import read_toml

    data = read_toml(path, "ground file")
    errors = [f"{key_text(k)}: unknown section or key; allowed: {', '.join(GROUND_SECTIONS)}"
              for k in data if k not in GROUND_SECTIONS]
    from .config import _format_errors

    ground = ground_from_dict(data, errors, _format_errors, need_receivers=True)
    if errors:
        raise CaseError(errors, key=errors[0].split(":")[0])
    return ground
