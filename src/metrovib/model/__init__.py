"""The assembled model: a case turned into the engines' records, and what is read off a run.

:mod:`~metrovib.model.builder`
    :func:`build_model`: track, vehicle, contact and irregularity from the registries, the static
    equilibrium and the observers, as the records of :mod:`metrovib.engine.records`.
:mod:`~metrovib.model.static`
    the static equilibrium of track and vehicle under gravity (the run's initial state).
:mod:`~metrovib.model.observers`
    probes and the blocked invert force: linear functionals of the track state.
:mod:`~metrovib.model.diagnosis`
    where a diverging state was largest and its likely cause (time step, Newmark coefficients).
"""

from .builder import Model, build_model, wheel_frequency, window_model
from .observers import OBSERVER_VARIABLES, Observers, build_observers
from .static import StaticState, static_equilibrium

__all__ = ["Model", "build_model", "window_model", "wheel_frequency", "StaticState", "static_equilibrium",
           "Observers", "build_observers", "OBSERVER_VARIABLES"]
