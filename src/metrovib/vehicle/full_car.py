"""Full cars and whole trains on one rail: ``full_car`` and ``train`` vehicle models.

``full_car`` is the standard vertical model of a four-axle car (two bogies, two wheelsets each),
restricted to the half of the car over one rail (docs/model.md §3: the track is one rail and half
of the slab). Its ten DOFs, all positive downward (docs/model.md §1), are::

    0 body_bounce    1 body_pitch     car body at its centre of gravity
    2 bogie0_bounce  3 bogie0_pitch   front bogie (leading in the direction of travel)
    4 bogie1_bounce  5 bogie1_pitch   rear bogie
    6 wheel0 ... 9 wheel3             wheels, leading first (wheel0, wheel1 on bogie0)

A pitch DOF is a rotation [rad], **positive nose down**: a point a distance ``s`` ahead of a
body's centre moves down by ``z + s * theta``. Its gravity mass is 0.

Reduction of per-vehicle data to one rail (the same rule as docs/model.md §4 for the quarter car):
the parameters are the data-sheet values of the whole car, and the builder takes the half over
one rail, ::

    car body  m = M_c / 2,  J = J_c / 2      bogie  m = M_b / 2,  J = J_b / 2  (each)
    wheel     m = M_w / 2  (half wheelset)   primary = one axle-box spring (k1, c1) per wheel
    secondary = one bogie-side spring (k2, c2) per bogie

so that the static load of every wheel is a quarter of the car's weight for a symmetric car and
a full car whose bogie spacing and wheelbase go to zero is four quarter cars of §4
(``M_c/8, M_b/4, M_w/2, k1, k2/2`` each, see :func:`quarter_car_values`).

``train`` is an ordered list of car entries (each a ``full_car`` or ``quarter_car`` parameter set
and a ``count``) on the same rail. The geometry key of an entry is its ``length`` over couplers
[m]: consecutive car centres are ``(L_i + L_{i+1}) / 2`` apart, and each car's wheel group is
centred in its length (a quarter car's wheel sits at the car centre). DOF names carry the car
index, ``car0.body_bounce`` ... ``car5.wheel3`` (a quarter car: ``car1.car_body``, ``car1.bogie``,
``car1.wheel``); a single ``full_car`` uses the same ``car0.`` names, so a train of one car and
the car alone give identical results.
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
import scipy.linalg as sla
from pydantic import Field, model_validator

from ..case.params import Finite, NonNegative, Params, Positive
from ..case.registry import VEHICLES
from .quarter_car import VehicleSystem, build_quarter_car
from .vehicle_params import QuarterCarParams

__all__ = ["FullCarParams", "TrainCarParams", "TrainParams", "build_full_car", "build_train",
           "quarter_car_values", "fixed_wheel_frequencies", "full_car_closed_form_frequencies", "train_length",
           "required_track_length"]

FULL_CAR_DOFS = ("body_bounce", "body_pitch", "bogie0_bounce", "bogie0_pitch", "bogie1_bounce",
                 "bogie1_pitch", "wheel0", "wheel1", "wheel2", "wheel3")


class FullCarParams(Params):
    """A four-axle car (car body, two bogies, four wheelsets): **whole-vehicle** data.

    The builder reduces them to the half of the car over one rail (module docstring).
    """

    model: Literal["full_car"] = "full_car"
    car_body_mass: Positive = Field(description="car body mass of the whole car (incl. payload) [kg]")
    car_body_pitch_inertia: Positive = Field(
        description="car body pitch moment of inertia about its centre of gravity, whole car [kg m^2]")
    bogie_mass: Positive = Field(description="mass of one bogie without its wheelsets [kg]")
    bogie_pitch_inertia: Positive = Field(description="pitch moment of inertia of one bogie [kg m^2]")
    wheelset_mass: Positive = Field(description="mass of one wheelset (both wheels and axle) [kg]")
    primary_stiffness: Positive = Field(description="primary suspension, one axle box (one wheel) [N/m]")
    primary_damping: NonNegative = Field(0.0, description="primary suspension, one axle box [N s/m]")
    secondary_stiffness: Positive = Field(description="secondary suspension, one bogie side [N/m]")
    secondary_damping: NonNegative = Field(0.0, description="secondary suspension, one bogie side [N s/m]")
    bogie_spacing: Positive = Field(description="distance between the two bogie centres [m]")
    wheelbase: Positive = Field(description="distance between the two axles of a bogie [m]")
    car_body_cg_offset: Finite = Field(
        0.0, description="car body centre of gravity ahead of the mid-point between the bogies [m]")

    @model_validator(mode="after")
    def _geometry(self):
        if self.wheelbase > self.bogie_spacing:
            raise ValueError(f"wheelbase ({self.wheelbase} m) must not exceed bogie_spacing "
                             f"({self.bogie_spacing} m): the bogies' wheels would interleave")
        if abs(self.car_body_cg_offset) >= 0.5 * self.bogie_spacing:
            raise ValueError(f"car_body_cg_offset ({self.car_body_cg_offset} m) must lie between the "
                             f"bogie centres: |offset| < bogie_spacing / 2 = {0.5 * self.bogie_spacing} m")
        return self

    @property
    def span(self) -> float:
        """Distance from the first to the last wheel [m]."""
        return self.bogie_spacing + self.wheelbase


CarParams = Annotated[FullCarParams | QuarterCarParams, Field(discriminator="model")]


class TrainCarParams(Params):
    """One entry of a train: ``count`` identical consecutive cars of ``length`` over couplers."""

    count: Annotated[int, Field(ge=1, le=1000)] = Field(1, description="number of identical consecutive cars")
    length: NonNegative = Field(description="car length over couplers; centres of consecutive cars are "
                                            "(L_i + L_i+1) / 2 apart [m]")
    car: CarParams = Field(description="the car: a full_car or quarter_car table (or preset)")

    @model_validator(mode="after")
    def _fits(self):
        span = _span(self.car)
        if self.length < span - 1e-12:
            raise ValueError(f"length ({self.length} m) is shorter than the car's wheel span "
                             f"({span} m, first to last wheel)")
        return self


class TrainParams(Params):
    """An ordered list of car entries (leading car first), all wheels on the same rail."""

    model: Literal["train"] = "train"
    cars: list[TrainCarParams] = Field(min_length=1, description="car entries, leading first")

    @property
    def n_cars(self) -> int:
        return sum(e.count for e in self.cars)


def _span(car) -> float:
    return car.span if isinstance(car, FullCarParams) else 0.0


# --- builders -----------------------------------------------------------------------------------
def _spring_matrix(links, n) -> np.ndarray:
    """``sum_k value_k d_k d_k^T`` for links ``(value, {dof: coefficient})`` (relative motion d)."""
    m = np.zeros((n, n))
    for value, coeffs in links:
        d = np.zeros(n)
        for dof, c in coeffs.items():
            d[dof] += c
        m += value * np.outer(d, d)
    return m


def _full_car_links(p: FullCarParams, stiffness: bool):
    """Suspension links on one rail: 2 secondary (body-bogie) and 4 primary (bogie-wheel)."""
    k2, k1 = (p.secondary_stiffness, p.primary_stiffness) if stiffness else \
        (p.secondary_damping, p.primary_damping)
    half_c, half_t, e = 0.5 * p.bogie_spacing, 0.5 * p.wheelbase, p.car_body_cg_offset
    arms = (half_c - e, -(half_c + e))                  # bogie pivots relative to the body's CG
    links = []
    for j, s in enumerate(arms):                        # body point (z_c + s theta_c) - bogie j
        links.append((k2, {0: 1.0, 1: s, 2 + 2 * j: -1.0}))
    for j in range(2):
        for k, s in enumerate((half_t, -half_t)):       # bogie point (z_t + s theta_t) - wheel
            links.append((k1, {2 + 2 * j: 1.0, 3 + 2 * j: s, 6 + 2 * j + k: -1.0}))
    return links


def _full_car_system(p: FullCarParams, prefix: str = "") -> VehicleSystem:
    m_c, j_c = p.car_body_mass / 2, p.car_body_pitch_inertia / 2
    m_t, j_t = p.bogie_mass / 2, p.bogie_pitch_inertia / 2
    m_w = p.wheelset_mass / 2
    inertia = np.array([m_c, j_c, m_t, j_t, m_t, j_t, m_w, m_w, m_w, m_w])
    gravity = np.array([m_c, 0.0, m_t, 0.0, m_t, 0.0, m_w, m_w, m_w, m_w])
    b, a = p.bogie_spacing, p.wheelbase
    return VehicleSystem(
        M=np.diag(inertia),
        C=_spring_matrix(_full_car_links(p, stiffness=False), 10),
        K=_spring_matrix(_full_car_links(p, stiffness=True), 10),
        gravity_mass=gravity,
        wheel_dofs=np.arange(6, 10),
        wheel_offsets=np.array([0.0, a, b, a + b]),
        dof_names=tuple(prefix + n for n in FULL_CAR_DOFS),
    )


def build_full_car(p: FullCarParams) -> VehicleSystem:
    """The full car on one rail: 10 DOFs (module docstring), names ``car0.*``."""
    return _full_car_system(p, "car0.")


def _car_system(car, prefix: str) -> VehicleSystem:
    if isinstance(car, FullCarParams):
        return _full_car_system(car, prefix)
    q = build_quarter_car(car)
    return VehicleSystem(q.M, q.C, q.K, q.gravity_mass, q.wheel_dofs, q.wheel_offsets,
                         tuple(prefix + n for n in q.dof_names))


def build_train(p: TrainParams) -> VehicleSystem:
    """All cars of the train on one rail: block-diagonal M, C, K (cars are not coupled: the
    couplers carry no vertical force in this model); wheels ordered leading first."""
    cars, lengths = [], []
    for entry in p.cars:
        cars += [entry.car] * entry.count
        lengths += [entry.length] * entry.count
    systems = [_car_system(c, f"car{i}.") for i, c in enumerate(cars)]
    centre, lead = 0.0, None                            # x of car centres, forward positive
    offsets, dofs, start = [], [], 0
    for i, s in enumerate(systems):
        if i:
            centre -= 0.5 * (lengths[i - 1] + lengths[i])
        span = float(np.max(s.wheel_offsets))
        x_wheels = centre + 0.5 * span - s.wheel_offsets
        lead = x_wheels[0] if lead is None else lead
        offsets.append(lead - x_wheels)
        dofs.append(s.wheel_dofs + start)
        start += s.n_dof
    return VehicleSystem(
        M=sla.block_diag(*(s.M for s in systems)), C=sla.block_diag(*(s.C for s in systems)),
        K=sla.block_diag(*(s.K for s in systems)),
        gravity_mass=np.concatenate([s.gravity_mass for s in systems]),
        wheel_dofs=np.concatenate(dofs), wheel_offsets=np.concatenate(offsets),
        dof_names=tuple(n for s in systems for n in s.dof_names),
    )


VEHICLES.register("full_car", FullCarParams, build_full_car, builtin=True)
VEHICLES.register("train", TrainParams, build_train, builtin=True)


# --- reductions and closed forms ----------------------------------------------------------------
def quarter_car_values(p: FullCarParams) -> dict:
    """The §4 quarter car of a full car (one wheel on one rail): a ``quarter_car`` table.

    ``car_body_mass = M_c/8, bogie_mass = M_b/4, wheel_mass = M_w/2``, primary = one axle-box
    spring, secondary = one bogie-side spring / 2.
    """
    return {"model": "quarter_car", "car_body_mass": p.car_body_mass / 8, "bogie_mass": p.bogie_mass / 4,
            "wheel_mass": p.wheelset_mass / 2,
            "secondary_stiffness": p.secondary_stiffness / 2, "secondary_damping": p.secondary_damping / 2,
            "primary_stiffness": p.primary_stiffness, "primary_damping": p.primary_damping}


def fixed_wheel_frequencies(system: VehicleSystem) -> np.ndarray:
    """Undamped natural frequencies [Hz] of a vehicle on fixed wheels (rigid, smooth rail), ascending."""
    free = np.setdiff1d(np.arange(system.n_dof), system.wheel_dofs)
    lam = sla.eigh(system.K[np.ix_(free, free)], system.M[np.ix_(free, free)], eigvals_only=True)
    return np.sqrt(np.maximum(lam, 0.0)) / (2 * np.pi)


def full_car_closed_form_frequencies(p: FullCarParams) -> dict:
    """Closed-form fixed-wheel frequencies [Hz] of a symmetric full car (``car_body_cg_offset = 0``).

    Bounce (body + bogies in phase) and pitch (body pitch + bogies in anti-phase) are each a
    2-DOF system; per rail (m_c, J_c, m_t, J_t as in the module docstring, l_c, l_t half
    spacing and half wheelbase)::

        bounce: m_c m_t w^4 - (2 k2 m_t + (k2 + 2 k1) m_c) w^2 + 4 k1 k2 = 0
        pitch:  J_c m_t w^4 - (2 k2 l_c^2 m_t + (k2 + 2 k1) J_c) w^2 + 4 k1 k2 l_c^2 = 0
        bogie pitch: w^2 = 2 k1 l_t^2 / J_t

    Returns the lower (body) and upper (bogie) root of each, the bogie pitch, and the massless-
    bogie approximations ``bounce_approx = sqrt(2 k / m_c) / 2 pi``, ``pitch_approx =
    sqrt(2 k l_c^2 / J_c) / 2 pi`` with ``k = 2 k1 k2 / (2 k1 + k2)`` (springs in series).
    """
    if p.car_body_cg_offset != 0.0:
        raise ValueError("closed forms need a symmetric car (car_body_cg_offset = 0)")
    m_c, j_c, m_t, j_t = p.car_body_mass / 2, p.car_body_pitch_inertia / 2, p.bogie_mass / 2, \
        p.bogie_pitch_inertia / 2
    k1, k2 = p.primary_stiffness, p.secondary_stiffness
    l_c, l_t = p.bogie_spacing / 2, p.wheelbase / 2

    def roots(a, b, c):
        disc = np.sqrt(b * b - 4 * a * c)
        return np.sqrt(np.array([(b - disc) / (2 * a), (b + disc) / (2 * a)])) / (2 * np.pi)

    bounce = roots(m_c * m_t, 2 * k2 * m_t + (k2 + 2 * k1) * m_c, 4 * k1 * k2)
    pitch = roots(j_c * m_t, 2 * k2 * l_c**2 * m_t + (k2 + 2 * k1) * j_c, 4 * k1 * k2 * l_c**2)
    k_series = 2 * k1 * k2 / (2 * k1 + k2)
    return {"body_bounce": bounce[0], "body_pitch": pitch[0], "bogie_bounce": bounce[1],
            "bogie_antiphase": pitch[1], "bogie_pitch": np.sqrt(2 * k1 * l_t**2 / j_t) / (2 * np.pi),
            "bounce_approx": np.sqrt(2 * k_series / m_c) / (2 * np.pi),
            "pitch_approx": np.sqrt(2 * k_series * l_c**2 / j_c) / (2 * np.pi)}


def required_track_length(vehicle, run_range: float, lead_in: float = 0.0, lead_out: float = 0.0) -> float:
    """Track length [m] that carries every wheel for the whole run.

    ``lead_in`` (track start to the last wheel at t = 0) + wheel span (first to last wheel) +
    ``run_range`` (x_end - x_start, distance run by the leading wheel) + ``lead_out`` (leading
    wheel at the last step to the track end). ``vehicle`` is a parameter object or a
    :class:`~metrovib.vehicle.quarter_car.VehicleSystem`. The case check (``config.check_consistency``)
    refuses shorter tracks with this number.
    """
    system = vehicle if isinstance(vehicle, VehicleSystem) else VEHICLES.build(vehicle)
    span = float(np.max(system.wheel_offsets)) if system.n_wheels else 0.0
    return lead_in + span + run_range + lead_out


def train_length(vehicle) -> tuple[float, str]:
    """The length of the train [m] and how it was found: the line its axle loads occupy (FTA force density).

    A ``train`` whose cars give their ``length`` over couplers: the sum of the car lengths. Any
    other vehicle (a full car, whose parameters give no overhangs; a user model): the span from the
    first to the last wheel. A single wheel (quarter car, moving force): 1 m, so that a force
    density of one point source reads its force per root metre.

    Parameters
    ----------
    vehicle : parameter object or VehicleSystem
        The case's ``[vehicle]`` (wheel offsets [m]).
    """
    if isinstance(vehicle, TrainParams):
        return float(sum(e.count * e.length for e in vehicle.cars)), "train length over couplers (vehicle.cars)"
    system = vehicle if isinstance(vehicle, VehicleSystem) else VEHICLES.build(vehicle)
    span = float(np.max(system.wheel_offsets)) if system.n_wheels else 0.0
    if span > 0:
        return span, "first-to-last wheel span (the vehicle gives no overhangs)"
    return 1.0, "one wheel: 1 m"
