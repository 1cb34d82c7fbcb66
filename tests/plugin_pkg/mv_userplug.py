"""A user's models, as a plugin module would register them (used by tests/test_plugins.py).

A Winkler-beam track given by its track modulus and a sinusoidal irregularity with a random phase.
"""

from typing import Literal

import numpy as np
from pydantic import Field

from metrovib.case import NonNegative, Params, Positive
from metrovib.case.registry import IRREGULARITIES, TRACKS
from metrovib.track import BeamSection, BeamTrackParams, SpringDashpot, build_beam


class ModulusTrack(Params):
    """A rail on a Winkler foundation given by its track modulus."""

    model: Literal["user_modulus"] = "user_modulus"
    length: Positive = Field(description="track length [m]")
    element_length: Positive = Field(description="element length [m]")
    rail: BeamSection = Field(description="rail beam (table)")
    modulus: Positive = Field(description="track modulus [N/m^2]")
    damping: NonNegative = Field(0.0, description="foundation damping [N s/m^2]")


def build_modulus_track(p: ModulusTrack):
    return build_beam(BeamTrackParams(length=p.length, element_length=p.element_length, rail=p.rail,
                                      foundation=SpringDashpot(stiffness=p.modulus, damping=p.damping)))


class PhasedSine(Params):
    """r(x) = a sin(2 pi x / wavelength + phase), the phase drawn from the seed."""

    model: Literal["user_sine"] = "user_sine"
    amplitude: NonNegative = Field(description="amplitude [m]")
    wavelength: Positive = Field(description="wavelength [m]")
    seed: int = Field(1, description="seed of the random phase [-]")


def build_sine(p: PhasedSine, ctx):
    phase = np.random.default_rng(p.seed).uniform(0, 2 * np.pi)
    return lambda x: p.amplitude * np.sin(2 * np.pi * np.asarray(x) / p.wavelength + phase)


def register():
    """Entry-point hook: register both models (idempotent)."""
    if "user_modulus" not in TRACKS:
        TRACKS.register("user_modulus", ModulusTrack, build_modulus_track)
    if "user_sine" not in IRREGULARITIES:
        IRREGULARITIES.register("user_sine", PhasedSine, build_sine)


register()
