"""The built-in track forms: the paper's slab track, a single beam, floating slab and ballasted track.

``slab3``
    the paper's three-layer slab track: rail -- pads -- precast slab -- CA mortar -- concrete
    base -- HBL -- rigid ground.
``beam``
    one beam with an optional Winkler foundation (continuous) and node supports (discrete).

All are assembled by :func:`metrovib.track.assembly.assemble` on the rail's node grid (DOFs numbered by
position, so the band stays narrow):

``floating_slab``
    rail -- pads (every ``pad.spacing``) -- slab beam (continuous, or precast segments of
    ``slab.segment_length`` with free ends: the joint node is duplicated, no shear or moment
    transfer) -- discrete bearings (every ``bearing.spacing``) or a continuous mat -- rigid invert.
    A pad or bearing that falls on a joint is split equally between the two slab ends.
``ballasted``
    Zhai's model per rail seat: rail -- pad -- sleeper mass -- ballast spring -- ballast mass
    (with shear springs to the neighbouring ballast masses) -- subgrade -- rigid ground; sleepers
    every ``pad.spacing``.

Layer names (for probes): ``rail, slab`` and ``rail, sleeper, ballast``. Spring layers (results'
``parts``, ``[[track.sections]]``): ``pad, bearing | mat`` and ``pad, ballast, ballast_shear,
subgrade``.
"""

from __future__ import annotations

from ..case.registry import TRACKS
from .assembly import assemble
from .layers import BeamLayer, MassLayer, Spring
from .track_params import BallastedParams, BeamTrackParams, FloatingSlabParams, Slab3Params, SpringDashpot, nodes_per
from .track_system import TrackSystem

__all__ = ["build_track", "build_slab3", "build_beam", "build_floating_slab", "build_ballasted"]


def _every(sd, l):
    return nodes_per(getattr(sd, "spacing", None), l)


def build_slab3(p: Slab3Params) -> TrackSystem:
    """The paper's three-layer slab track (Sect. 2; docs/model.md §3).

    Parameters
    ----------
    p : Slab3Params
        Rail, slab and base beams, pad, mortar and HBL springs, element length [m].
    """
    l = p.element_length
    return assemble(
        p, [BeamLayer("rail", p.rail), BeamLayer("slab", p.slab), BeamLayer("base", p.base)],
        [Spring("pad", p.pad, "rail", "slab", False, _every(p.pad, l)),
         Spring("mortar", p.mortar, "slab", "base", True),
         Spring("hbl", p.hbl, "base", None, True)],
    )


def build_beam(p: BeamTrackParams) -> TrackSystem:
    """One beam with optional Winkler foundation (continuous) and node supports (discrete).

    Parameters
    ----------
    p : BeamTrackParams
        Rail beam, optional foundation [N/m^2] and supports [N/m], element length [m].
    """
    springs = []
    if p.foundation is not None:
        springs.append(Spring("foundation", p.foundation, "rail", None, True))
    if p.supports is not None:
        springs.append(Spring("supports", p.supports, "rail", None, False, _every(p.supports, p.element_length)))
    return assemble(p, [BeamLayer("rail", p.rail)], springs)


def build_track(params) -> TrackSystem:
    """Build the track registered under ``params.model``.

    Parameters
    ----------
    params : pydantic model
        Validated track schema (lengths in [m], stiffnesses in [N/m] or [N/m^2], masses in [kg]).
    """
    return TRACKS.build(params)


def build_floating_slab(p: FloatingSlabParams) -> TrackSystem:
    """Floating slab track on discrete bearings or a continuous mat (one rail, slab per rail).

    Parameters
    ----------
    p : FloatingSlabParams
        Rail and slab beams, pads, bearings [N/m] or mat [N/m^2], slab segment length and element
        length [m].
    """
    l = p.element_length
    seg = nodes_per(p.slab.segment_length, l) if p.slab.segment_length is not None else 0
    springs = [Spring("pad", p.pad, "rail", "slab", False, nodes_per(p.pad.spacing, l))]
    if p.bearing is not None:
        springs.append(Spring("bearing", p.bearing, "slab", None, False, nodes_per(p.bearing.spacing, l)))
    else:
        springs.append(Spring("mat", p.mat, "slab", None, True))
    return assemble(p, [BeamLayer("rail", p.rail), BeamLayer("slab", p.slab, seg)], springs)


def build_ballasted(p: BallastedParams) -> TrackSystem:
    """Zhai's ballasted track, per rail seat (one rail), sleepers every ``pad.spacing``.

    Parameters
    ----------
    p : BallastedParams
        Rail beam, pad [N/m, N s/m], sleeper and ballast masses [kg], ballast, shear and subgrade
        springs [N/m, N s/m], element length [m].
    """
    l = p.element_length
    every = nodes_per(p.pad.spacing, l)
    b = p.ballast
    return assemble(
        p, [BeamLayer("rail", p.rail), MassLayer("sleeper", p.sleeper.mass, every),
            MassLayer("ballast", b.mass, every)],
        [Spring("pad", p.pad, "rail", "sleeper", False, every),
         Spring("ballast", SpringDashpot(stiffness=b.stiffness, damping=b.damping), "sleeper", "ballast",
                False, every),
         Spring("ballast_shear", _Values(b.shear_stiffness, b.shear_damping), "ballast", "ballast", False,
                every, neighbour=True),
         Spring("subgrade", p.subgrade, "ballast", None, False, every)],
    )


class _Values:
    """Stiffness and damping of a spring that may be zero (the ballast shear coupling)."""

    def __init__(self, stiffness, damping):
        self.stiffness, self.damping = float(stiffness), float(damping)


TRACKS.register("slab3", Slab3Params, build_slab3, builtin=True)
TRACKS.register("beam", BeamTrackParams, build_beam, builtin=True)
TRACKS.register("floating_slab", FloatingSlabParams, build_floating_slab, builtin=True)
TRACKS.register("ballasted", BallastedParams, build_ballasted, builtin=True)
