"""The kernel contract: the named, typed records an assembled model hands to the engines.

The engines (:mod:`metrovib.engine.driver`, :mod:`metrovib.engine.reference`) see only these
records — never the case, a registry or a schema. Every record is a :class:`typing.NamedTuple` of
numpy arrays and scalars, so the compiled kernel receives it as one argument and reads its fields
by name (adding a field cannot shift another). Invariants are checked once by :func:`validate`.

Conventions: SI units; displacements + downward; DOFs are the free track DOFs numbered node by
node (so the matrices are narrow-banded); constrained DOFs carry index -1.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.sparse as sp

from ..fem.contact_layer import ContactLayer

__all__ = ["TrackMatrices", "ContactLayer", "VehicleModel", "InitialState", "WheelInput", "ContactSolver", "OutputMap",
           "KernelInput", "SOLVER_EXACT", "SOLVER_FIXED_POINT", "csr_rows", "validate", "Band", "VehicleStep",
           "State", "Series"]

SOLVER_EXACT, SOLVER_FIXED_POINT = 0, 1


class TrackMatrices(NamedTuple):
    """The assembled, constrained track.

    Attributes
    ----------
    M, C, K : scipy.sparse.csr_matrix, shape (n_dof, n_dof)
        Mass [kg], damping [N s/m] and stiffness [N/m] of the free DOFs (symmetric).
    """

    M: sp.csr_matrix
    C: sp.csr_matrix
    K: sp.csr_matrix


class VehicleModel(NamedTuple):
    """The linear vehicle (all wheels of all cars on one rail).

    Attributes
    ----------
    M, C, K : ndarray, shape (n_vdof, n_vdof)
        Mass [kg], damping [N s/m] and stiffness [N/m]; empty for prescribed wheel forces.
    wheel_dofs : ndarray of int64, shape (n_wheel,)
        Vehicle DOF of each wheel (0 for a vehicle without DOFs).
    gravity_force : ndarray, shape (n_vdof,)
        Weight on each vehicle DOF [N].
    """

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    wheel_dofs: np.ndarray
    gravity_force: np.ndarray


class InitialState(NamedTuple):
    """The state at t = 0 (static equilibrium): velocities and accelerations are zero.

    Attributes
    ----------
    track : ndarray, shape (n_dof,)
        Track displacements [m].
    vehicle : ndarray, shape (n_vdof,)
        Vehicle displacements [m].
    contact_force : ndarray, shape (n_wheel,)
        Wheel loads [N].
    """

    track: np.ndarray
    vehicle: np.ndarray
    contact_force: np.ndarray


class WheelInput(NamedTuple):
    """Per-wheel data: positions, irregularity and contact law.

    Attributes
    ----------
    x0 : ndarray, shape (n_wheel,)
        Wheel positions at t = 0 [m]; wheel i is at ``x0[i] + speed * step * dt``.
    speed, dt : float
        Running speed [m/s] and time step [s].
    r : ndarray, shape (n_steps + 1, n_wheel)
        Irregularity under each wheel at each step [m], + upward (each wheel its own column).
    prescribed : bool
        True for prescribed wheel forces (no contact problem).
    force : ndarray, shape (n_wheel,)
        The prescribed forces [N] (zeros otherwise).
    coefficient, exponent : ndarray, shape (n_wheel,)
        Contact power law of each wheel, ``P = coefficient * max(delta, 0)**exponent`` [N].
    """

    x0: np.ndarray
    speed: float
    dt: float
    r: np.ndarray
    prescribed: bool
    force: np.ndarray
    coefficient: np.ndarray
    exponent: np.ndarray


class ContactSolver(NamedTuple):
    """The per-step contact solution method (:mod:`metrovib.engine.contact_solvers`).

    Attributes
    ----------
    method : int
        ``SOLVER_EXACT`` or ``SOLVER_FIXED_POINT``.
    tolerance : float
        Relative tolerance of the fixed point.
    max_iterations : int
        Iteration limit of the fixed point.
    relaxation : float
        Under-relaxation factor of the fixed point (0, 1].
    force_scale : float
        Force scale for the relative tolerance [N] (the mean static wheel load).
    """

    method: int
    tolerance: float
    max_iterations: int
    relaxation: float
    force_scale: float


class OutputMap(NamedTuple):
    """What the loop records at the kept steps.

    Attributes
    ----------
    probe_dofs : ndarray of int64, shape (n_probe, 4)
        Track DOFs of each probe's Hermite interpolation (0 where constrained).
    probe_weights : ndarray, shape (n_probe, 4)
        Interpolation weights (0 where constrained).
    every : int
        Keep every ``every``-th step (row ``step // every``).
    obs_ptr, obs_idx : ndarray of int64
        CSR pattern of the observed linear functionals ``y_q = k_q . u + c_q . v``.
    obs_k, obs_c : ndarray
        Their stiffness [N/m] and damping [N s/m] coefficients.
    """

    probe_dofs: np.ndarray
    probe_weights: np.ndarray
    every: int
    obs_ptr: np.ndarray
    obs_idx: np.ndarray
    obs_k: np.ndarray
    obs_c: np.ndarray


class KernelInput(NamedTuple):
    """Everything an engine needs to advance one assembled case.

    Attributes
    ----------
    track : TrackMatrices
    layer : ContactLayer
    vehicle : VehicleModel
    wheels : WheelInput
    solver : ContactSolver
    output : OutputMap
    initial : InitialState
    n_steps : int
        Number of time steps after t = 0.
    beta, gamma : float
        Newmark parameters.
    observers_K, observers_C : scipy.sparse.csr_matrix, shape (n_obs, n_dof)
        The observed functionals as sparse rows (the reference engine evaluates them directly).
    """

    track: TrackMatrices
    layer: ContactLayer
    vehicle: VehicleModel
    wheels: WheelInput
    solver: ContactSolver
    output: OutputMap
    initial: InitialState
    n_steps: int
    beta: float
    gamma: float
    observers_K: sp.csr_matrix
    observers_C: sp.csr_matrix


# ---------------------------------------------------------------- compiled-side records (engine.driver)
class Band(NamedTuple):
    """The track's band storage: distinct [M | C] band rows and the factor of the effective matrix
    (:func:`metrovib.engine.banded.history_rows`, :class:`metrovib.engine.banded.BandedCholesky`)."""

    table: np.ndarray
    index: np.ndarray
    rows: np.ndarray
    cols: np.ndarray
    d2: np.ndarray


class VehicleStep(NamedTuple):
    """The vehicle over one Newmark step: ``M``, ``C`` [kg, N s/m], the effective inverse
    ``K_eff_inv`` [m/N], its wheel columns ``H`` (n_vdof, n_wheel), their wheel rows ``C_wheel``
    (n_wheel, n_wheel), the weight ``gravity_force`` [N] and ``wheel_dofs``."""

    M: np.ndarray
    C: np.ndarray
    K_eff_inv: np.ndarray
    H: np.ndarray
    C_wheel: np.ndarray
    gravity_force: np.ndarray
    wheel_dofs: np.ndarray


class State(NamedTuple):
    """The advancing state (updated in place): track ``u, v, a`` (n_dof,) or (n_dof, R), vehicle
    ``uv, vv, av`` (n_vdof,) or (R, n_vdof), contact forces ``p``, and the cached columns of the
    inverse effective matrix at each wheel's element ``cols`` (n_wheel, 4, n_dof) with the element
    they belong to ``col_elem`` (-1: none yet)."""

    u: np.ndarray
    v: np.ndarray
    a: np.ndarray
    uv: np.ndarray
    vv: np.ndarray
    av: np.ndarray
    p: np.ndarray
    cols: np.ndarray
    col_elem: np.ndarray


class Series(NamedTuple):
    """Output arrays (row = kept step; a leading realisation axis in ensembles): contact force
    ``p`` and rail displacement ``zr`` under the wheels, probe displacement/velocity/acceleration
    ``pd, pv, pa``, vehicle state ``vd, vv, va`` and observed forces ``obs``."""

    p: np.ndarray
    zr: np.ndarray
    pd: np.ndarray
    pv: np.ndarray
    pa: np.ndarray
    vd: np.ndarray
    vv: np.ndarray
    va: np.ndarray
    obs: np.ndarray


def csr_rows(K, C) -> tuple:
    """One CSR pattern for sparse stiffness and damping rows ``K``, ``C`` (n_obs, n_dof):
    ``(ptr, idx, k, c)`` as the :class:`OutputMap` fields ``obs_ptr, obs_idx, obs_k, obs_c``."""
    K, C = sp.csr_matrix(K, copy=True), sp.csr_matrix(C, copy=True)     # scipy may sort indices in place
    pattern = (abs(K) + abs(C)).tocsr()
    pattern.sort_indices()
    rows = np.repeat(np.arange(pattern.shape[0]), np.diff(pattern.indptr))
    if rows.size:
        def pick(m):
            return np.asarray(sp.csr_matrix(m)[rows, pattern.indices]).ravel().astype(float)
    else:
        def pick(m):
            return np.zeros(0)
    return (pattern.indptr.astype(np.int64), pattern.indices.astype(np.int64), pick(K), pick(C))


def validate(k: KernelInput) -> None:
    """Check the invariants of a :class:`KernelInput`; raise ``ValueError`` naming the field."""
    n = k.track.M.shape[0]
    nw = k.wheels.x0.size
    for name in ("M", "C", "K"):
        if getattr(k.track, name).shape != (n, n):
            raise ValueError(f"track.{name}: shape {getattr(k.track, name).shape}, expected ({n}, {n})")
    lay = k.layer
    if lay.dofs.ndim != 2 or lay.dofs.shape[1] != 2 or lay.dofs.shape[0] != lay.x_nodes.size:
        raise ValueError("layer.dofs: expected shape (n_nodes, 2) matching layer.x_nodes")
    if lay.x_nodes.size < 2 or np.any(np.diff(lay.x_nodes) <= 0):
        raise ValueError("layer.x_nodes: the contact layer needs >= 2 strictly increasing nodes")
    if lay.dofs.max() >= n or lay.dofs.dtype != np.int64:
        raise ValueError("layer.dofs: int64 DOF indices below n_dof (-1 for constrained)")
    w = k.wheels
    if w.r.ndim != 2 or w.r.shape != (k.n_steps + 1, nw):
        raise ValueError(f"wheels.r: shape {w.r.shape}, expected ({k.n_steps + 1}, {nw})")
    for name in ("force", "coefficient", "exponent"):
        if getattr(w, name).shape != (nw,):
            raise ValueError(f"wheels.{name}: expected shape ({nw},)")
    if not np.all(np.isfinite(w.r)):
        raise ValueError("wheels.r: the irregularity under the wheels is not finite")
    nv = k.vehicle.M.shape[0]
    if k.vehicle.wheel_dofs.shape != (nw,) or (nv and k.vehicle.wheel_dofs.max(initial=0) >= nv):
        raise ValueError("vehicle.wheel_dofs: one vehicle DOF per wheel expected")
    if k.initial.track.shape != (n,) or k.initial.vehicle.shape != (nv,) or k.initial.contact_force.shape != (nw,):
        raise ValueError("initial: state shapes do not match the track, vehicle and wheels")
    o = k.output
    if o.probe_dofs.shape != o.probe_weights.shape or o.probe_dofs.shape[1:] != (4,):
        raise ValueError("output.probe_dofs/probe_weights: expected matching shapes (n_probe, 4)")
    if o.every < 1:
        raise ValueError("output.every: must be >= 1")
