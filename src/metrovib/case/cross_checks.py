"""Checks of a case that involve several sections: the run inside the track, probes on the track,
excitation sources that can be built and cover the run.

:func:`cross_section_errors` takes the validated sections of a case, any of them None where that
section failed its schema, and returns a message per problem (``dotted.key: what is wrong;
allowed: ...``). A check runs when every section it needs is valid, so a case with a schema error
in one section still has its other sections cross-checked: :func:`metrovib.case.config.case_from_dict`
reports schema and cross-section problems in one :class:`~metrovib.errors.CaseError`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import CaseError
from .registry import IRREGULARITIES, TRACKS, VEHICLES, IrregularityContext

__all__ = ["cross_section_errors", "source_keys_of"]


def source_keys_of(n: int) -> list[str]:
    """The dotted case key of each of ``n`` excitation sources (``irregularity`` or ``irregularity[i]``).

    Parameters
    ----------
    n : int
        Number of sources (no unit).
    """
    return ["irregularity"] if n == 1 else [f"irregularity[{i}]" for i in range(n)]


def cross_section_errors(track, vehicle, contact, sources, run, output, base_dir=Path(".")) -> list[str]:
    """Problems between the sections of a case (empty when none).

    Parameters
    ----------
    track, vehicle, contact, run, output : pydantic model or None
        Validated sections (None: the section failed validation; checks that need it are skipped).
    sources : sequence of (pydantic model or None)
        The excitation sources in case order (``[irregularity]`` or ``[[irregularity]]``).
    base_dir : pathlib.Path
        Directory that profile files are resolved against.

    Returns
    -------
    list of str
        One message per problem, starting with the dotted key it concerns.
    """
    errors: list[str] = []
    system = None
    if vehicle is not None:
        try:
            system = VEHICLES.build(vehicle)
        except CaseError as exc:
            errors.extend(exc.messages)
    if track is not None and system is not None and run is not None:
        errors += _run_errors(track.length, system, run)
    if track is not None and output is not None:
        errors += _probe_errors(track, output)
    if system is not None and run is not None and contact is not None:
        rear = _rear(system)
        errors += _source_errors(sources, system.n_wheels, run, contact, base_dir,
                                 run.x_start - rear, run.x_end)
    return errors


def _rear(system) -> float:
    """Distance from the leading to the last wheel [m]."""
    offsets = system.wheel_offsets
    return float(np.max(offsets)) if offsets.size else 0.0


def _run_errors(L: float, system, run) -> list[str]:
    errors = []
    rear = _rear(system)
    lead_in = max(run.x_start - rear, 0.0)
    run_range = run.x_end - run.x_start
    needed = lead_in + rear + run_range      # = metrovib.vehicle.full_car.required_track_length(system, ...)
    need = (f"the run needs track.length >= {needed:.3f} m = lead-in {lead_in:.3f} m (track start to the "
            f"last wheel at t = 0) + wheel span {rear:.3f} m (first to last wheel) + run range "
            f"{run_range:.3f} m (x_end - x_start)")
    if run.x_start - rear < 0:
        errors.append(f"run.x_start: {run.x_start} m puts the last wheel, {rear:.3f} m behind the "
                      f"leading wheel, off the track; allowed: x_start >= {rear:.3f} m; {need}")
    if run.x_end > L:
        errors.append(f"run.x_end: {run.x_end} m is beyond the track end; allowed: x_end <= "
                      f"track.length = {L} m; {need}")
    return errors


def _track_layers(params) -> list:
    """Layer names of a track: the schema's ``layers`` class variable if it declares one, else
    those of the assembled track (a user model need not declare them)."""
    declared = getattr(type(params), "layers", None)
    if isinstance(declared, tuple):
        return list(declared)
    return list(TRACKS.build(params).layers)


def _probe_errors(track, output) -> list[str]:
    errors = []
    L = track.length
    try:
        layers = _track_layers(track)
    except CaseError as exc:
        return list(exc.messages)
    for i, pr in enumerate(output.probes):
        if pr.layer not in layers:
            errors.append(f"output.probes[{i}].layer: {pr.layer!r} is not a layer of this track; "
                          f"allowed: {', '.join(layers)}")
        if not 0.0 <= pr.x <= L:
            errors.append(f"output.probes[{i}].x: {pr.x} m is outside the track; allowed: 0 <= x <= {L}")
    return errors


def _source_errors(sources, n_wheels: int, run, contact, base_dir, lo: float, hi: float) -> list[str]:
    """Every valid source can be built, covers or lies on the run, and names wheels that exist."""
    errors = []
    radius = getattr(contact, "wheel_radius", None)
    for key, params in zip(source_keys_of(len(sources)), sources):
        if params is None:
            continue
        try:
            src = IRREGULARITIES.build(params, IrregularityContext(float(run.x_start), run.x_end, Path(base_dir),
                                                                   radius, key))
            if getattr(src, "kind", "track") == "wheel":
                src.wheels(n_wheels)
        except CaseError as exc:
            errors.extend(exc.messages)
            continue
        if params.model == "profile":
            prof = src.profile
            if prof.x[0] > lo + 1e-12 or prof.x[-1] < hi - 1e-12:
                errors.append(f"{key}.file: the profile covers x = {prof.x[0]} .. {prof.x[-1]} m but the wheels "
                              f"run over {lo} .. {hi} m; allowed: a profile covering the run")
        extent = getattr(src, "extent", None)
        if extent is not None and (extent[1] < lo or extent[0] > hi):
            errors.append(f"{key}.x: the defect at {extent[0]:g} .. {extent[1]:g} m lies outside the run "
                          f"(the wheels pass {lo:g} .. {hi:g} m); allowed: a position the wheels pass")
    return errors
