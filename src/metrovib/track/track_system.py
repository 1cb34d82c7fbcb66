"""The assembled track: sparse M, C, K with its layers, springs and interpolation.

A :class:`TrackSystem` is what every track builder returns (:mod:`metrovib.track.forms`,
:func:`metrovib.track.assembly.assemble`) and what the model, the receptance and the observers read.
DOFs are numbered node by node (``[rail v, rail theta, slab v, slab theta, ...]`` at node 0, then
node 1, ...); both ends are simply supported (docs/model.md §3).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ..fem.contact_layer import ContactLayer
from ..fem.elements import hermite_shape, hermite_shape_dx, timoshenko_shape, timoshenko_shape_dx

__all__ = ["TrackSystem", "SpringLayer", "Interpolation"]


@dataclass(frozen=True)
class Interpolation:
    """Hermite interpolation of one layer at a point: ``value = weights @ state[dofs]``.

    Constrained DOFs carry index -1 and weight 0. ``weights_dx`` gives the slope.
    """

    dofs: np.ndarray
    weights: np.ndarray
    weights_dx: np.ndarray
    element: int


@dataclass(frozen=True)
class SpringLayer:
    """A spring-dashpot layer of the track and its share of the matrices.

    ``bottom`` is None for a layer on rigid ground; ``continuous`` layers have per-metre values.
    """

    name: str
    top: str
    bottom: str | None
    continuous: bool
    stiffness: float
    damping: float
    K: sp.csr_matrix
    C: sp.csr_matrix
    x_points: np.ndarray | None = None
    top_dofs: np.ndarray | None = None
    spacing: float = 0.0
    local_values: tuple | None = None

    def values_at(self, element: int) -> tuple[float, float]:
        """Stiffness and damping of a continuous layer in ``element`` (sections applied)."""
        if self.local_values is None:
            return self.stiffness, self.damping
        return float(self.local_values[0][element]), float(self.local_values[1][element])

    def point_force_row(self, x: float):
        """Rows ``(k, c)`` (dense, n_dof) of the force [N] in the discrete spring(s) nearest ``x``
        (+ compression; a spring split over the two slab ends at a joint is summed)."""
        xp = self.x_points
        target = round(x / self.spacing) * self.spacing
        near = np.flatnonzero(np.abs(xp - target) <= 1e-9 * max(1.0, abs(target)))
        if near.size == 0:
            near = np.flatnonzero(np.isclose(xp, xp[np.argmin(np.abs(xp - x))]))
        dofs = np.unique(self.top_dofs[near])
        dofs = dofs[dofs >= 0]
        k = np.asarray(self.K[dofs].sum(axis=0)).ravel() if dofs.size else np.zeros(self.K.shape[0])
        c = np.asarray(self.C[dofs].sum(axis=0)).ravel() if dofs.size else np.zeros(self.K.shape[0])
        return k, c


@dataclass(frozen=True)
class TrackSystem:
    """An assembled, constrained track: sparse matrices plus the DOF map.

    Attributes
    ----------
    M, C, K : scipy.sparse.csr_matrix, shape (n_dof, n_dof)
        Mass [kg], damping [N s/m] and stiffness [N/m] of the free DOFs.
    layers : tuple of str
        Layer names, top first.
    length, element_length : float
        Track length and element length [m].
    dof_map : ndarray of int, shape (n_nodes, n_layers, 2)
        Free-DOF index of (node, layer, [v, theta]); -1 where constrained.
    parts : dict of str -> SpringLayer
        Each spring layer with its stiffness and damping matrices, for the forces it transmits.
    contact_layer : str
        The layer the wheels run on (default: the first layer).
    support_spacing : dict of str -> float
        Spacing [m] of each discrete spring layer (e.g. the fastener spacing of ``"pad"``).
    element_dofs : dict of str -> ndarray of int, shape (n_elements, 4)
        Free DOFs ``[v_i, theta_i, v_j, theta_j]`` of each element of each beam layer (a segmented
        slab's elements end at their own joint nodes); empty: taken from ``dof_map``.
    point_layers : dict of str -> int
        Layers of rigid masses (vertical only, no beam) and their node step (a mass at every
        n-th node); their ``dof_map`` theta entries and the nodes without a mass are -1.
    shear_flexibility : dict of str -> float
        ``12 EI / (kappa G A)`` [m^2] of each Timoshenko beam layer (interpolated with the
        interdependent shape functions, phi = value / l^2); absent: Euler–Bernoulli (Hermite).
    """

    M: sp.csr_matrix
    C: sp.csr_matrix
    K: sp.csr_matrix
    layers: tuple[str, ...]
    length: float
    element_length: float
    dof_map: np.ndarray
    parts: dict = field(default_factory=dict)
    contact_layer: str = ""
    support_spacing: dict = field(default_factory=dict)
    element_dofs: dict = field(default_factory=dict)
    point_layers: dict = field(default_factory=dict)
    shear_flexibility: dict = field(default_factory=dict)

    def __post_init__(self):
        if not self.contact_layer:
            object.__setattr__(self, "contact_layer", self.layers[0])
        if self.contact_layer not in self.layers:
            raise ValueError(f"contact_layer {self.contact_layer!r} is not one of the layers {self.layers}")

    @property
    def n_dof(self) -> int:
        return self.M.shape[0]

    @property
    def n_elements(self) -> int:
        return self.dof_map.shape[0] - 1

    @property
    def x_nodes(self) -> np.ndarray:
        return np.arange(self.dof_map.shape[0]) * self.element_length

    @property
    def vertical_dofs(self) -> np.ndarray:
        """Every free vertical-displacement DOF (all layers, both slab ends at joints), sorted."""
        v = [self.dof_map[:, :, 0].ravel()] + [d[:, [0, 2]].ravel() for d in self.element_dofs.values()]
        v = np.unique(np.concatenate(v))
        return v[v >= 0]

    def layer_index(self, layer: str) -> int:
        return self.layers.index(layer)

    def contact_mesh(self) -> ContactLayer:
        """The contact layer as the engines' :class:`~metrovib.engine.records.ContactLayer`."""
        dofs = np.ascontiguousarray(self.dof_map[:, self.layer_index(self.contact_layer), :], dtype=np.int64)
        return ContactLayer(dofs, np.ascontiguousarray(self.x_nodes, dtype=float), float(self.element_length),
                            float(self.shear_flexibility.get(self.contact_layer, 0.0)))

    @property
    def fastener_spacing(self) -> float:
        """Spacing [m] of the discrete supports under the contact layer (NaN if it has none):
        the span of the fastener-passing excitation ``v / a``."""
        spans = [self.support_spacing[k] for k, p in self.parts.items()
                 if k in self.support_spacing and p.top == self.contact_layer]
        return float(min(spans)) if spans else float("nan")

    def contact_load_vector(self, x: float) -> np.ndarray:
        """Consistent load vector of a unit downward point force at ``x`` on the contact layer."""
        return self.load_vector(self.contact_layer, x)

    def interpolation(self, layer: str, x: float) -> Interpolation:
        """Hermite interpolation data of ``layer`` at position ``x`` [m]."""
        li = self.layer_index(layer)
        l = self.element_length
        if layer in self.point_layers:             # the nearest mass: its vertical DOF, weight 1
            step = self.point_layers[layer]
            node = min(max(int(round(x / (step * l))) * step, 0), self.n_elements // step * step)
            dofs = np.array([self.dof_map[node, li, 0], -1, -1, -1], dtype=np.int64)
            w = np.array([1.0, 0.0, 0.0, 0.0]) * (dofs >= 0)
            return Interpolation(dofs, w, np.zeros(4), node)
        e = min(max(int(np.floor(x / l)), 0), self.n_elements - 1)
        xi = x / l - e
        dofs = (self.element_dofs[layer][e] if layer in self.element_dofs
                else self.dof_map[e:e + 2, li, :].reshape(4))
        if layer in self.shear_flexibility:
            phi = self.shear_flexibility[layer] / (l * l)
            w = timoshenko_shape(xi, l, phi) * (dofs >= 0)
            wdx = timoshenko_shape_dx(xi, l, phi) * (dofs >= 0)
        else:
            w = hermite_shape(xi, l) * (dofs >= 0)
            wdx = hermite_shape_dx(xi, l) * (dofs >= 0)
        return Interpolation(dofs.copy(), w, wdx, e)

    def load_vector(self, layer: str, x: float) -> np.ndarray:
        """Consistent nodal load vector of a unit downward point force at ``x`` on ``layer``."""
        ip = self.interpolation(layer, x)
        f = np.zeros(self.n_dof)
        ok = ip.dofs >= 0
        f[ip.dofs[ok]] = ip.weights[ok]
        return f
