"""Static equilibrium of vehicle and track under gravity, the state every run starts from.

Unknowns are the track displacements ``u_t``, vehicle displacements ``u_v`` and, implicitly, the
contact forces ``P_i = f(delta_i)`` with ``delta_i = u_v[w_i] - N_i u_t + r_i``. The residual

    R(u) = K u + sum_i P_i b_i - F_g,     b_i = [-N_i, e_{w_i}]

is solved by Newton's method with the tangent ``K + sum_i f'(delta_i) b_i b_i^T`` (docs/model.md §8).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import SimulationError
from ..track.track_system import TrackSystem
from ..vehicle.contact import ContactLaw
from ..vehicle.quarter_car import VehicleSystem

__all__ = ["StaticState", "static_equilibrium"]


@dataclass(frozen=True)
class StaticState:
    """Displacements [m] of track and vehicle and the wheel loads [N] at equilibrium."""

    track: np.ndarray
    vehicle: np.ndarray
    contact_force: np.ndarray
    iterations: int


def _load_matrix(track: TrackSystem, x_wheels) -> sp.csr_matrix:
    """Columns = consistent load vectors of unit forces on the rail at each wheel."""
    return sp.csr_matrix(np.column_stack([track.contact_load_vector(x) for x in x_wheels]))


def static_equilibrium(track: TrackSystem, vehicle: VehicleSystem, law: ContactLaw | None,
                       x_wheels, r_wheels, gravity: float) -> StaticState:
    """Solve the coupled static problem for wheels at ``x_wheels`` [m] over irregularity
    ``r_wheels`` [m].

    Parameters
    ----------
    track : TrackSystem
        The assembled track; the wheels load its contact layer.
    vehicle : VehicleSystem
        The assembled vehicle; a moving-force vehicle (``prescribed_force`` set) skips the
        contact and loads the track with its prescribed forces [N] (``gravity`` is then not used).
    law : ContactLaw or None
        Wheel-rail contact law ``P(delta)`` [N] of the compression delta [m]; may be None
        only for a moving-force vehicle.
    x_wheels : array_like, shape (n_wheel,)
        Wheel positions along the track [m].
    r_wheels : array_like, shape (n_wheel,)
        Rail irregularity under each wheel [m], positive upward (it adds to the compression).
    gravity : float
        Gravitational acceleration [m/s^2].

    Returns
    -------
    StaticState
        Track and vehicle displacements [m] (positive downward), the contact forces [N]
        (positive in compression) and the number of Newton iterations (0 for moving forces).

    Raises
    ------
    SimulationError
        If Newton's method does not converge (e.g. a wheel cannot carry its load).
    """
    nt, nv, nw = track.n_dof, vehicle.n_dof, vehicle.n_wheels
    Nmat = _load_matrix(track, x_wheels)
    if vehicle.prescribed_force is not None:
        u_t = spla.spsolve(sp.csc_matrix(track.K), Nmat @ vehicle.prescribed_force)
        return StaticState(u_t, np.zeros(0), vehicle.prescribed_force.copy(), 0)

    E = sp.csr_matrix((np.ones(nw), (vehicle.wheel_dofs, np.arange(nw))), shape=(nv, nw))
    B = sp.vstack([-Nmat, E]).tocsr()                       # columns b_i; delta = B^T u + r
    K = sp.block_diag([track.K, sp.csr_matrix(vehicle.K)]).tocsr()
    F = np.concatenate([np.zeros(nt), gravity * vehicle.gravity_mass])
    r = np.asarray(r_wheels, dtype=float)

    p_ref = max(gravity * vehicle.total_mass / nw, 1.0)
    k_ref = float(law.stiffness(law.compression(p_ref)))
    u = np.zeros(nt + nv)
    delta = B.T @ u + r
    k = np.full(nw, k_ref)                                  # first step: secant from the start
    p = law.force(delta)
    for it in range(1, 101):
        J = K + B @ sp.diags(np.maximum(k, 1e-9 * k_ref)) @ B.T
        res = K @ u + B @ p - F
        du = spla.spsolve(sp.csc_matrix(J), -res)
        u = u + du
        delta = B.T @ u + r
        p = law.force(delta)
        k = law.stiffness(delta)
        scale = max(np.max(np.abs(u)), 1e-30)
        if it > 1 and np.max(np.abs(du)) <= 1e-12 * scale:
            break
    else:
        raise SimulationError("static equilibrium did not converge in 100 Newton iterations; check that "
                              "every wheel is supported (contact law, masses, gravity)")
    if not np.all(np.isfinite(u)):
        raise SimulationError("static equilibrium is not finite; check the track and vehicle parameters")
    return StaticState(u[:nt], u[nt:], p, it)
