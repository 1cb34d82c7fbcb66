"""The linear vehicle: :class:`VehicleSystem` (dense M, C, K and the wheel layout), quarter car, moving force.

All vehicle DOFs are vertical (or pitch) displacements, positive downward. A vehicle touches the
rail only through its wheels: wheel ``i`` is vehicle DOF ``wheel_dofs[i]`` at distance
``wheel_offsets[i]`` behind the leading wheel. A vehicle without DOFs and with
``prescribed_force`` is a set of moving forces (no contact).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..case.registry import VEHICLES
from .vehicle_params import MovingForceParams, QuarterCarParams

__all__ = ["VehicleSystem", "build_vehicle", "build_quarter_car", "build_moving_force", "chain_matrix"]


@dataclass(frozen=True)
class VehicleSystem:
    """Assembled vehicle.

    Attributes
    ----------
    M, C, K : ndarray, shape (n_dof, n_dof)
        Mass [kg or kg m^2], damping [N s/m], stiffness [N/m] (unsupported: K is singular).
    gravity_mass : ndarray, shape (n_dof,)
        Gravity load per unit g [kg] (zero for rotations).
    wheel_dofs : ndarray of int, shape (n_wheel,)
        Vehicle DOF of each wheel (empty vehicle: -1).
    wheel_offsets : ndarray, shape (n_wheel,)
        Distance of each wheel behind the leading wheel [m], >= 0.
    dof_names : tuple of str
        Names of the vehicle DOFs.
    prescribed_force : ndarray or None, shape (n_wheel,)
        Constant downward wheel forces [N] for a moving-force "vehicle"; None for contact.
    """

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    gravity_mass: np.ndarray
    wheel_dofs: np.ndarray
    wheel_offsets: np.ndarray
    dof_names: tuple[str, ...]
    prescribed_force: np.ndarray | None = None

    @property
    def n_dof(self) -> int:
        return self.M.shape[0]

    @property
    def n_wheels(self) -> int:
        return self.wheel_offsets.size

    @property
    def total_mass(self) -> float:
        return float(self.gravity_mass.sum())


def chain_matrix(values) -> np.ndarray:
    """Matrix of springs (or dashpots) in a chain of bodies 0-1-2-...: ``values[i]`` joins i, i+1."""
    n = len(values) + 1
    m = np.zeros((n, n))
    for i, k in enumerate(values):
        m[i:i + 2, i:i + 2] += k * np.array([[1.0, -1.0], [-1.0, 1.0]])
    return m


def build_quarter_car(p: QuarterCarParams) -> VehicleSystem:
    """The paper's quarter car (Eqs. 22–25): DOFs [car body, bogie, wheel], secondary on top."""
    masses = np.array([p.car_body_mass, p.bogie_mass, p.wheel_mass])
    return VehicleSystem(
        M=np.diag(masses),
        C=chain_matrix([p.secondary_damping, p.primary_damping]),
        K=chain_matrix([p.secondary_stiffness, p.primary_stiffness]),
        gravity_mass=masses,
        wheel_dofs=np.array([2]),
        wheel_offsets=np.zeros(1),
        dof_names=("car_body", "bogie", "wheel"),
    )


def build_moving_force(p: MovingForceParams) -> VehicleSystem:
    """A constant downward force: no DOFs, one prescribed wheel force."""
    empty = np.zeros((0, 0))
    return VehicleSystem(M=empty, C=empty, K=empty, gravity_mass=np.zeros(0),
                         wheel_dofs=np.array([-1]), wheel_offsets=np.zeros(1), dof_names=(),
                         prescribed_force=np.array([p.force]))


def build_vehicle(params) -> VehicleSystem:
    """Build the vehicle registered under ``params.model``."""
    return VEHICLES.build(params)


VEHICLES.register("quarter_car", QuarterCarParams, build_quarter_car, builtin=True)
VEHICLES.register("moving_force", MovingForceParams, build_moving_force, builtin=True)
