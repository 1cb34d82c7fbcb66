"""What a track is assembled from: beam and mass layers (top first) and spring-dashpot layers.

The declarations :func:`metrovib.track.assembly.assemble` takes; each track form
(:mod:`metrovib.track.forms`) lists its layers and springs with these.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["BeamLayer", "MassLayer", "Spring"]


@dataclass(frozen=True)
class BeamLayer:
    """A beam layer for :func:`assemble`: ``segment`` elements per precast segment (0: continuous)."""

    name: str
    section: object          # E [Pa], I [m^4], mass_per_length [kg/m]
    segment: int = 0


@dataclass(frozen=True)
class MassLayer:
    """Rigid masses [kg] (vertical only) at every ``every``-th node, for :func:`assemble`."""

    name: str
    mass: float
    every: int = 1


@dataclass(frozen=True)
class Spring:
    """A spring-dashpot layer for :func:`assemble`.

    ``top``/``bottom`` are layer names (``bottom`` None: rigid ground). ``continuous`` layers have
    per-metre values and act over every element; discrete ones act at every ``every``-th node
    (``neighbour``: between a node of ``top`` and the next point ``every`` nodes on, same layer).
    """

    name: str
    values: object           # stiffness, damping
    top: str
    bottom: str | None
    continuous: bool
    every: int = 1
    neighbour: bool = False
