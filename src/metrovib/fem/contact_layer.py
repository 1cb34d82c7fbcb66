"""The contact layer: the beam layer the wheels run on, as the track hands it to the engines.

Shared by the track (:class:`metrovib.track.track_system.TrackSystem` carries one) and the engines
(:mod:`metrovib.engine.records` re-exports it as part of the kernel contract).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["ContactLayer"]


class ContactLayer(NamedTuple):
    """Where the wheels run: one contiguous Hermite beam layer (not necessarily the first).

    Attributes
    ----------
    dofs : ndarray of int64, shape (n_nodes, 2)
        Free-DOF index of [v, theta] at each node of the layer (-1 where constrained).
    x_nodes : ndarray, shape (n_nodes,)
        Node positions [m], strictly increasing; element e spans ``x_nodes[e] .. x_nodes[e + 1]``.
    uniform_length : float
        The element length [m] when all elements are equal (then positions are located by
        ``floor(x / l)``), else 0.0 (located by bisection of ``x_nodes``).
    shear_flexibility : float
        ``12 EI / (kappa G A)`` [m^2] of a Timoshenko layer: the interdependent-interpolation
        shape functions with ``phi = shear_flexibility / l^2`` are used; 0.0: Euler–Bernoulli
        (cubic Hermite).
    """

    dofs: np.ndarray
    x_nodes: np.ndarray
    uniform_length: float
    shear_flexibility: float = 0.0
