"""From a validated case to everything a time loop needs (assembled, not yet run).

:func:`build_model` assembles the subsystems from the registries and lays out the engines'
input, :class:`~metrovib.engine.records.KernelInput` (``Model.kernel``): band-ready matrices, the
contact layer's DOF map, per-wheel contact laws and irregularity, probe and observer weights and
the static start. The engines see only that record.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..case.config import Case
from ..engine.newmark import NewmarkCoefficients
from ..engine.records import (SOLVER_EXACT, SOLVER_FIXED_POINT, ContactSolver, InitialState, KernelInput, OutputMap,
                              TrackMatrices, VehicleModel, WheelInput, csr_rows)
from ..errors import CaseError
from ..excitation.base import wheel_profile
from ..excitation.irregularity import build_irregularity
from ..track.forms import build_track
from ..track.track_system import TrackSystem
from ..vehicle.contact import ContactLaw, build_contact
from ..vehicle.quarter_car import VehicleSystem, build_vehicle
from .observers import Observers, build_observers
from .static import StaticState, static_equilibrium

__all__ = ["Model", "build_model", "window_model", "wheel_frequency"]


@dataclass(frozen=True)
class Model:
    """An assembled case.

    Attributes
    ----------
    track, vehicle, law : assembled subsystems and the contact law (``law`` None for moving forces)
    profile : callable
        Irregularity r(x) [m] (faded in).
    coefficients : NewmarkCoefficients
    n_steps : int
        Number of time steps after t = 0.
    x0 : ndarray, shape (n_wheel,)
        Wheel positions at t = 0 [m].
    r_wheels : ndarray, shape (n_steps + 1, n_wheel)
        Irregularity under each wheel at every step [m].
    probe_dofs, probe_weights : ndarray, shape (n_probe, 4)
        Hermite interpolation of each probe (constrained DOFs: index 0, weight 0).
    static : StaticState
        The equilibrium at t = 0.
    observers : Observers
        Forces into the structure recorded at the kept steps.
    kernel : KernelInput
        What the engines read (never the case).
    sources : tuple
        The built excitation sources (track sources ``r(x)``, wheel sources ``r(s)``), case order.
    r_parts : ndarray, shape (n_source, n_steps + 1, n_wheel), or None
        Each source's share of ``r_wheels`` [m] when the case has several sources (else None).
    """

    case: Case
    track: TrackSystem
    vehicle: VehicleSystem
    law: ContactLaw | None
    profile: object
    coefficients: NewmarkCoefficients
    n_steps: int
    x0: np.ndarray
    r_wheels: np.ndarray
    probe_dofs: np.ndarray
    probe_weights: np.ndarray
    static: StaticState
    observers: Observers
    kernel: KernelInput
    sources: tuple = ()
    r_parts: np.ndarray | None = None

    @property
    def speed(self) -> float:
        return self.case.run.speed

    @property
    def dt(self) -> float:
        return self.case.run.dt

    def wheel_positions(self, steps) -> np.ndarray:
        """Wheel positions [m] at the given step numbers, shape (len(steps), n_wheel)."""
        t = np.asarray(steps, dtype=float)[:, None] * self.dt
        return self.x0[None, :] + self.speed * t

    @property
    def p_scale(self) -> float:
        """Force scale for relative tolerances: the mean static wheel load [N] (>= 1 N)."""
        return _force_scale(self.static)


def build_model(case: Case, profile=None, base: Model | None = None) -> Model:
    """Assemble track, vehicle, contact, irregularity, probes and the static state of ``case``.

    ``profile`` overrides the case's irregularity. ``base`` is an assembled model of the same case
    except the irregularity (an ensemble member): its matrices, probes and, when the irregularity
    under the wheels at t = 0 is the same, its static state are reused.

    Parameters
    ----------
    case : Case
        A validated case (:func:`metrovib.load_case`), all values in SI units.
    profile : callable, optional
        Irregularity ``r(x)`` [m], positive upward, at absolute track positions x [m]; default
        the case's (:func:`metrovib.excitation.irregularity.build_irregularity`).
    base : Model, optional
        An assembled model of the same case except the irregularity.

    Returns
    -------
    Model
    """
    run = case.run
    if base is not None:
        profile, sources, r_wheels, r_parts = _excitation(case, profile, base.x0, base.n_steps)
        same = np.array_equal(r_wheels[0], base.r_wheels[0])
        static = base.static if same else static_equilibrium(base.track, base.vehicle, base.law, base.x0,
                                                              r_wheels[0], run.gravity)
        k = base.kernel
        kernel = k._replace(wheels=k.wheels._replace(r=r_wheels), initial=_initial(static),
                            solver=k.solver._replace(force_scale=_force_scale(static)))
        return replace(base, case=case, profile=profile, r_wheels=r_wheels, static=static, kernel=kernel,
                       sources=sources, r_parts=r_parts)
    track = build_track(case.track)
    vehicle = build_vehicle(case.vehicle)
    _check_finite(track, vehicle, run)
    law = None if vehicle.prescribed_force is not None else build_contact(case.contact)
    n_steps = int(np.floor((run.x_end - run.x_start) / (run.speed * run.dt) + 1e-9))
    x0 = run.x_start - vehicle.wheel_offsets
    profile, sources, r_wheels, r_parts = _excitation(case, profile, x0, n_steps)
    dofs, weights = [], []
    for pr in case.output.probes:
        ip = track.interpolation(pr.layer, pr.x)
        dofs.append(np.where(ip.dofs >= 0, ip.dofs, 0))
        weights.append(ip.weights)
    probe_dofs = np.array(dofs, dtype=np.int64).reshape(-1, 4)
    probe_weights = np.array(weights, dtype=float).reshape(-1, 4)
    static = static_equilibrium(track, vehicle, law, x0, r_wheels[0], run.gravity)
    co = NewmarkCoefficients(run.newmark.beta, run.newmark.gamma, run.dt)
    observers = build_observers(track, case.output.probes,
                                invert=bool(case.output.invert_force) or case.ground is not None)
    kernel = _kernel_input(case, track, vehicle, law, n_steps, x0, r_wheels, probe_dofs, probe_weights, static,
                           observers)
    return Model(case, track, vehicle, law, profile, co, n_steps, x0, r_wheels, probe_dofs,
                 probe_weights, static, observers, kernel, sources, r_parts)


def window_model(model: Model, first: int, last: int) -> Model:
    """The part of ``model``'s run from step ``first`` to step ``last``, started from static equilibrium.

    The wheels start where they are at step ``first`` over the same irregularity (the rows
    ``first .. last`` of ``r_wheels``, so the realisation is the full run's); the state at
    ``first`` is the static equilibrium there (the dynamic state of the full run is not known
    without running it). The window's step 0 is the full run's step ``first``.

    Parameters
    ----------
    model : Model
        An assembled case.
    first, last : int
        First and last step of the window [-], ``0 <= first < last <= model.n_steps``.

    Returns
    -------
    Model
    """
    if not 0 <= first < last <= model.n_steps:
        raise ValueError(f"window: steps {first}..{last} are not within 0..{model.n_steps}")
    x0 = model.wheel_positions([first])[0]
    r = np.ascontiguousarray(model.r_wheels[first:last + 1])
    static = static_equilibrium(model.track, model.vehicle, model.law, x0, r[0], model.case.run.gravity)
    k = model.kernel
    kernel = k._replace(wheels=k.wheels._replace(x0=np.ascontiguousarray(x0, dtype=float), r=r), n_steps=last - first,
                        initial=_initial(static), solver=k.solver._replace(force_scale=_force_scale(static)))
    return replace(model, x0=x0, n_steps=last - first, r_wheels=r, static=static, kernel=kernel, r_parts=None)


_MATRICES = {"M": "mass", "C": "damping", "K": "stiffness"}


def _check_finite(track: TrackSystem, vehicle: VehicleSystem, run) -> None:
    """A CaseError when the assembled matrices, the Newmark effective matrices or the weights
    overflow: every value of the case is finite, but products of huge ones (``rayleigh.alpha`` x
    mass, E x I, mass / dt^2, gravity x mass) can exceed the largest double, 1.8e308."""
    errors = []
    nm = run.newmark
    scale = {"M": 1.0 / (nm.beta * run.dt ** 2), "C": nm.gamma / (nm.beta * run.dt), "K": 1.0}
    for section, system in (("track", track), ("vehicle", vehicle)):
        effective = 0.0
        for name, what in _MATRICES.items():
            m = getattr(system, name)
            values = m.data if hasattr(m, "data") and not isinstance(m, np.ndarray) else np.asarray(m)
            if not np.all(np.isfinite(values)):
                errors.append(f"{section}: the assembled {what} matrix {name} has non-finite entries: products "
                              f"of the {section}'s values overflow; allowed: values whose products stay below "
                              f"1.8e308 (e.g. rayleigh.alpha x mass per length, E x I)")
            elif values.size:
                with np.errstate(over="ignore"):
                    effective += float(np.max(np.abs(values))) * scale[name]
        if not np.isfinite(effective):
            errors.append(f"{section}: the effective matrix M / (beta dt^2) + C gamma / (beta dt) + K of the time "
                          f"step overflows (run.dt = {run.dt:g} s); allowed: masses, damping and stiffness whose "
                          f"step matrix stays below 1.8e308")
    with np.errstate(over="ignore"):
        weight = run.gravity * np.asarray(vehicle.gravity_mass, dtype=float)
    if not np.all(np.isfinite(weight)):
        errors.append("run.gravity: gravity x the vehicle's masses overflows; allowed: values whose product stays "
                      "below 1.8e308")
    if errors:
        raise CaseError(errors, key=errors[0].split(":")[0])


def _force_scale(static: StaticState) -> float:
    """Force scale for relative tolerances: the mean static wheel load [N] (>= 1 N)."""
    return float(max(np.mean(np.abs(static.contact_force)), 1.0))


def _initial(static: StaticState) -> InitialState:
    return InitialState(static.track, static.vehicle, np.asarray(static.contact_force, dtype=float))


def _kernel_input(case, track, vehicle, law, n_steps, x0, r_wheels, probe_dofs, probe_weights, static,
                  observers) -> KernelInput:
    """The engines' input record for an assembled case."""
    run, c = case.run, case.contact
    nw = vehicle.n_wheels
    prescribed = vehicle.prescribed_force is not None
    coef, expo = (np.ones(nw), np.ones(nw)) if law is None else law.per_wheel(nw)
    wheels = WheelInput(np.ascontiguousarray(x0, dtype=float), float(run.speed), float(run.dt), r_wheels,
                        prescribed, vehicle.prescribed_force.astype(float) if prescribed else np.zeros(nw),
                        coef, expo)
    solver = ContactSolver(SOLVER_EXACT if c.solver == "exact" else SOLVER_FIXED_POINT, float(c.tolerance),
                           int(c.max_iterations), float(c.relaxation), _force_scale(static))
    output = OutputMap(probe_dofs, probe_weights, int(case.output.every), *csr_rows(observers.K, observers.C))
    veh = VehicleModel(vehicle.M, vehicle.C, vehicle.K, vehicle.wheel_dofs,
                       run.gravity * vehicle.gravity_mass)
    return KernelInput(TrackMatrices(track.M, track.C, track.K), track.contact_mesh(), veh, wheels, solver, output,
                       _initial(static), int(n_steps), float(run.newmark.beta), float(run.newmark.gamma),
                       observers.K, observers.C)


def _excitation(case, profile, x0, n_steps):
    """``(profile, sources, r_wheels, r_parts)`` of the case (or of the override ``profile``).

    One track source: ``r_wheels`` as it always was (bit for bit). Several sources: each is
    evaluated under every wheel (a track source at the wheels' positions, a wheel source at its
    wheels' own travel) and ``r_wheels`` is their sum in case order.
    """
    from ..case.config import source_keys

    run = case.run
    if profile is not None:
        return profile, (profile,), _irregularity_at_wheels(profile, x0, n_steps, run), None
    radius = getattr(case.contact, "wheel_radius", None)
    sources = tuple(build_irregularity(p, run.x_start, case.base_dir, x_end=run.x_end, wheel_radius=radius, key=k)
                    for p, k in zip(case.irregularities, source_keys(case)))
    if len(sources) == 1 and getattr(sources[0], "kind", "track") != "wheel":
        return sources[0], sources, _irregularity_at_wheels(sources[0], x0, n_steps, run), None
    xw = x0[None, :] + run.speed * run.dt * np.arange(n_steps + 1)[:, None]
    parts = np.zeros((len(sources),) + xw.shape)
    for k, (src, key) in enumerate(zip(sources, source_keys(case))):
        if getattr(src, "kind", "track") == "wheel":
            travel = xw - xw[0]
            for j in src.wheels(xw.shape[1]):
                parts[k, :, j] = wheel_profile(src, j)(travel[:, j])
        else:
            fast = getattr(src, "sampled", None)
            parts[k] = np.asarray((fast(xw.min(), xw.max()) if fast else src)(xw), dtype=float)
        if not np.all(np.isfinite(parts[k])):
            raise CaseError(f"{key}: the source gives non-finite values on the run", key=key)
    r = parts[0].copy()
    for k in range(1, len(sources)):
        r += parts[k]
    track = [s for s in sources if getattr(s, "kind", "track") != "wheel"]
    return _SumOfTrackSources(tuple(track)), sources, r, parts


@dataclass(frozen=True)
class _SumOfTrackSources:
    """r(x) [m] of the track sources of a case together (wheel sources are not functions of x)."""

    parts: tuple

    def __call__(self, x):
        x = np.asarray(x, dtype=float)
        out = np.zeros_like(x)
        for p in self.parts:
            out = out + np.asarray(p(x), dtype=float)
        return out


def _irregularity_at_wheels(profile, x0, n_steps, run) -> np.ndarray:
    """r(x) under every wheel at every step, shape (n_steps + 1, n_wheel) [m]."""
    xw = x0[None, :] + run.speed * run.dt * np.arange(n_steps + 1)[:, None]
    fast = getattr(profile, "sampled", None)
    r = np.asarray((fast(xw.min(), xw.max()) if fast else profile)(xw), dtype=float)
    if not np.all(np.isfinite(r)):
        raise CaseError("irregularity: the profile gives non-finite values on the run", key="irregularity")
    return r


def wheel_frequency(model: Model) -> float:
    """Highest resonance the step must resolve: the wheel on the linearised contact spring [Hz].

    ``f = sqrt(k_H / m_w) / (2 pi)`` with the Hertz tangent stiffness ``k_H`` at the static wheel
    load and the lightest wheel mass ``m_w``; 0 for moving forces.
    """
    if model.law is None:
        return 0.0
    veh = model.vehicle
    k_h = float(np.max(model.law.stiffness(model.law.compression(np.abs(model.static.contact_force)))))
    m_w = float(np.min(np.diag(veh.M)[veh.wheel_dofs]))
    return float(np.sqrt(k_h / m_w) / (2 * np.pi))
