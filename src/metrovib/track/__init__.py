"""Track models: assembled sparse M, C, K of rail, slab, base, sleepers and ballast on springs.

:mod:`~metrovib.track.track_params`
    the schemas of the built-in track forms (beam sections, springs, supports, sections).
:mod:`~metrovib.track.layers`, :mod:`~metrovib.track.assembly`
    the layer and spring declarations and :func:`assemble`, which turns them into a track.
:mod:`~metrovib.track.track_system`
    :class:`TrackSystem`, the assembled track every later stage reads.
:mod:`~metrovib.track.forms`
    the built-in track forms (``slab3``, ``beam``, ``floating_slab``, ``ballasted``), registered
    under :data:`metrovib.case.registry.TRACKS`.
:mod:`~metrovib.track.mesh_checks`
    mesh, decay-length and end-reflection checks of ``metrovib check``.
"""

from .assembly import assemble
from .forms import build_ballasted, build_beam, build_floating_slab, build_slab3, build_track
from .layers import BeamLayer, MassLayer, Spring
from .track_params import (AbsorbingParams, BallastedParams, BallastSection, BeamSection, BeamTrackParams,
                           DiscreteSupport, FloatingSlabParams, MassSection, Rayleigh, Slab3Params, SlabSection,
                           SpringDashpot, SpringOverride, TrackSection, nodes_per)
from .track_system import Interpolation, SpringLayer, TrackSystem

__all__ = ["TrackSystem", "SpringLayer", "Interpolation", "BeamLayer", "MassLayer", "Spring", "assemble",
           "build_track", "build_slab3", "build_beam", "build_floating_slab", "build_ballasted",
           "BeamSection", "SpringDashpot", "DiscreteSupport", "Rayleigh", "SpringOverride", "TrackSection",
           "AbsorbingParams", "Slab3Params", "BeamTrackParams", "SlabSection", "FloatingSlabParams",
           "MassSection", "BallastSection", "BallastedParams", "nodes_per"]
