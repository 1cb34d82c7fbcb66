"""Vehicles and the wheel-rail contact: the linear vehicle systems and the contact laws.

:mod:`~metrovib.vehicle.quarter_car`
    :class:`VehicleSystem`, the paper's quarter car and a moving force.
:mod:`~metrovib.vehicle.full_car`
    the full car (car body pitch, two bogies, four wheels) and trains of cars.
:mod:`~metrovib.vehicle.contact`
    :class:`ContactLaw`: Hertz and linear contact with loss of contact.
:mod:`~metrovib.vehicle.vehicle_params`
    the schemas of the built-in vehicles and contact laws.

Every model is registered under :data:`metrovib.case.registry.VEHICLES` or ``CONTACTS``; named
parameter sets (``preset = "..."``) are :mod:`metrovib.case.presets`.
"""

from .contact import ContactLaw, build_contact
from .full_car import (FullCarParams, TrainCarParams, TrainParams, build_full_car, build_train,
                       fixed_wheel_frequencies, full_car_closed_form_frequencies, quarter_car_values,
                       required_track_length, train_length)
from .quarter_car import VehicleSystem, build_moving_force, build_quarter_car, build_vehicle, chain_matrix
from .vehicle_params import HertzParams, LinearParams, MovingForceParams, QuarterCarParams

__all__ = ["VehicleSystem", "build_vehicle", "build_quarter_car", "build_moving_force", "chain_matrix",
           "FullCarParams", "TrainCarParams", "TrainParams", "build_full_car", "build_train", "quarter_car_values",
           "fixed_wheel_frequencies", "full_car_closed_form_frequencies", "required_track_length", "train_length",
           "ContactLaw", "build_contact", "QuarterCarParams", "MovingForceParams", "HertzParams", "LinearParams"]
