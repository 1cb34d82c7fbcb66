"""Track assembly: beam layers, springs and elastic layers into sparse M, C, K.

DOFs are numbered node by node (``[rail v, rail theta, slab v, slab theta, ...]`` at node 0, then
node 1, ...) so the matrices stay narrow-banded. Both ends are simply supported: the vertical
displacement of every layer is removed at the end nodes, rotations stay free (docs/model.md §3).
Track displacements are measured from the track's equilibrium under its own weight.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..fem.elements import (beam_mass, beam_stiffness, layer_matrix, shear_parameter, timoshenko_mass,
                            timoshenko_stiffness)
from .layers import BeamLayer
from .track_system import SpringLayer, TrackSystem

__all__ = ["assemble"]


class _Grid:
    """The track's DOF grid: every layer on the rail's nodes, 2 DOFs per (node, column).

    A continuous beam or a mass layer is one column; a segmented beam two (even and odd
    segments alternate, so a joint node carries both ends and the numbering stays by position).
    Unused DOFs are removed with the constrained ones.
    """

    def __init__(self, n_el, layers):
        self.n_el, self.n_nodes = n_el, n_el + 1
        self.layers = {lay.name: lay for lay in layers}
        self.base, c = {}, 0
        for lay in layers:
            self.base[lay.name] = c
            c += 2 if isinstance(lay, BeamLayer) and lay.segment else 1
        self.n_cols = c
        self.n = self.n_nodes * c * 2

    def dof(self, node, col, d):
        return (np.asarray(node) * self.n_cols + col) * 2 + d

    def element_cols(self, name):
        """Column of each element of beam layer ``name``, shape (n_el,)."""
        lay, e = self.layers[name], np.arange(self.n_el)
        return self.base[name] + ((e // lay.segment) % 2 if lay.segment else 0 * e)

    def element_dofs(self, name):
        e, col = np.arange(self.n_el), self.element_cols(name)
        return np.stack([self.dof(e, col, 0), self.dof(e, col, 1),
                         self.dof(e + 1, col, 0), self.dof(e + 1, col, 1)], axis=1)

    def point_dofs(self, name, nodes):
        """Vertical DOF(s) of layer ``name`` at ``nodes``: shape (n, 2), the second column the other
        slab end at a segment joint (-1 elsewhere)."""
        nodes = np.asarray(nodes)
        lay = self.layers[name]
        out = -np.ones((nodes.size, 2), dtype=np.int64)
        if isinstance(lay, BeamLayer) and lay.segment:
            cols = self.element_cols(name)
            right = cols[np.minimum(nodes, self.n_el - 1)]
            left = cols[np.maximum(nodes - 1, 0)]
            out[:, 0] = self.dof(nodes, right, 0)
            joint = left != right
            out[joint, 1] = self.dof(nodes[joint], left[joint], 0)
        else:
            out[:, 0] = self.dof(nodes, self.base[name], 0)
        return out

    def used(self):
        """Mask of the DOFs that exist (before end constraints)."""
        used = np.zeros(self.n, dtype=bool)
        for name, lay in self.layers.items():
            if isinstance(lay, BeamLayer):
                used[self.element_dofs(name).ravel()] = True
            else:
                used[self.dof(np.arange(0, self.n_nodes, lay.every), self.base[name], 0)] = True
        return used


class _Triplets:
    """COO triplets for M, K, C on the full grid."""

    def __init__(self, n):
        self.n = n
        self.trip = {"M": [], "K": [], "C": []}

    def add(self, which, dofs, mats):
        """Add element matrices at every row of ``dofs`` (n_el, n): ``mats`` one (n, n) matrix for
        all rows or an (n_el, n, n) stack."""
        if not np.any(mats) or dofs.shape[0] == 0:
            return
        rows = np.repeat(dofs, dofs.shape[1], axis=1).ravel()
        cols = np.tile(dofs, (1, dofs.shape[1])).ravel()
        mats = np.asarray(mats)
        vals = (np.broadcast_to(mats.ravel(), (dofs.shape[0], mats.size)) if mats.ndim == 2
                else mats.reshape(dofs.shape[0], -1)).ravel()
        self.trip[which].append((rows, cols, vals))

    def matrix(self, which):
        parts = self.trip[which]
        if not parts:
            return sp.csr_matrix((self.n, self.n))
        r, c, v = (np.concatenate(x) for x in zip(*parts))
        return sp.coo_matrix((v, (r, c)), shape=(self.n, self.n)).tocsr()


def _coupling(mat, two_sided):
    """Element matrix of a spring layer between two DOF sets (or one set and rigid ground)."""
    return np.block([[mat, -mat], [-mat, mat]]) if two_sided else mat


def _by_value(values, make):
    """One matrix if all ``values`` are equal, else a stack (each distinct value built once)."""
    uniq, inv = np.unique(values, return_inverse=True)
    if uniq.size == 1:
        return make(float(uniq[0]))
    return np.stack([make(float(u)) for u in uniq])[inv]


def _section_values(springs_values, x, sections, name, what):
    """Per-point ``what`` (stiffness or damping) of spring layer ``name`` at positions ``x``."""
    out = np.full(x.shape, float(getattr(springs_values, what)))
    for sec in sections:
        ov = sec.overrides().get(name)
        if ov is not None and getattr(ov, what) is not None:
            out[(x >= sec.x_start - 1e-9) & (x <= sec.x_end + 1e-9)] = getattr(ov, what)
    return out


def _spring_points(grid, spr, l):
    """DOF rows (n, 1 or 2), positions [m] and weight (1, or 1/2 at a joint) of a discrete spring."""
    nodes = np.arange(0, grid.n_nodes, spr.every)
    if spr.neighbour:
        a = grid.point_dofs(spr.top, nodes[:-1])[:, 0]
        b = grid.point_dofs(spr.top, nodes[1:])[:, 0]
        return np.stack([a, b], axis=1), 0.5 * (nodes[:-1] + nodes[1:]) * l, np.ones(a.size), True
    top = grid.point_dofs(spr.top, nodes)
    bot = None if spr.bottom is None else grid.point_dofs(spr.bottom, nodes)
    rows, xs, w = [], [], []
    for j in range(2):                      # the second column: the other end of a slab at a joint
        if j == 1:
            split = (top[:, 1] >= 0) | (bot is not None and bot[:, 1] >= 0)
            if not np.any(split):
                break
        else:
            split = np.zeros(nodes.size, dtype=bool)
        pick = np.ones(nodes.size, dtype=bool) if j == 0 else split
        t = np.where(top[:, j] >= 0, top[:, j], top[:, 0])[pick]
        r = [t] if bot is None else [t, np.where(bot[:, j] >= 0, bot[:, j], bot[:, 0])[pick]]
        rows.append(np.stack(r, axis=1))
        xs.append(nodes[pick] * l)
        w.append(np.where(split[pick] | (j == 1), 0.5, 1.0))
    if len(rows) > 1:                       # halve the first-pass springs at the joints too
        first = np.ones(nodes.size)
        first[(top[:, 1] >= 0) | (bot is not None and bot[:, 1] >= 0)] = 0.5
        w[0] = first
    return np.vstack(rows), np.concatenate(xs), np.concatenate(w), bot is not None


def _add_spring(tri, grid, spr, l, sections, parts):
    """Add spring layer ``spr`` to ``tri`` and record its own matrices in ``parts``."""
    if spr.continuous:
        dofs = grid.element_dofs(spr.top)
        if spr.bottom is not None:
            dofs = np.hstack([dofs, grid.element_dofs(spr.bottom)])
        x = (np.arange(grid.n_el) + 0.5) * l
        two = spr.bottom is not None

        def make(v):
            return _coupling(layer_matrix(v, l), two)
        xp = None
    else:
        dofs, xp, wt, two = _spring_points(grid, spr, l)
        x = xp

        def make(v):
            return _coupling(np.array([[v]]), two)
    sub = _Triplets(grid.n)
    local = []
    for which, what in (("K", "stiffness"), ("C", "damping")):
        vals = _section_values(spr.values, x, sections, spr.name, what)
        local.append(vals)
        if not spr.continuous:
            vals = vals * wt if np.any(wt != 1.0) else vals
        sub.add(which, dofs, _by_value(vals, make))
        tri.trip[which].extend(sub.trip[which])
    parts[spr.name] = (spr, sub.matrix("K"), sub.matrix("C"), xp, None if spr.continuous else dofs[:, 0],
                       tuple(local) if spr.continuous and sections else None)


def _sponge(p, x):
    """Mass-proportional damping [1/s] of the absorbing end zones at positions ``x`` [m]."""
    if p.ends != "absorbing":
        return np.zeros_like(x)
    a = p.absorbing
    d = np.maximum(np.maximum(a.length - x, x - (p.length - a.length)), 0.0) / a.length
    return a.damping * np.minimum(d, 1.0) ** 2


def assemble(p, layers, springs, contact_layer: str = "") -> TrackSystem:
    """Assemble beam and mass ``layers`` (top first) and ``springs`` into a :class:`TrackSystem`.

    Rayleigh damping acts on the beams only; the absorbing zones add mass-proportional damping to
    every layer. DOFs are numbered node by node on the rail's grid (narrow band).

    Parameters
    ----------
    p : track schema
        ``length`` [m], ``element_length`` [m], ``rayleigh``, ``ends``, ``absorbing``, ``sections``.
    layers : list of BeamLayer or MassLayer
        The layers, top first.
    springs : list of Spring
        The spring-dashpot layers between them (or to rigid ground).
    contact_layer : str, optional
        The layer the wheels run on (default: the first).
    """
    l = p.element_length
    n_el = int(round(p.length / l))
    grid = _Grid(n_el, layers)
    tri = _Triplets(grid.n)
    sponge_el = _sponge(p, (np.arange(n_el) + 0.5) * l)
    for lay in layers:
        if isinstance(lay, BeamLayer):
            dofs = grid.element_dofs(lay.name)
            sec = lay.section
            if getattr(sec, "theory", "euler_bernoulli") == "timoshenko":
                kga = sec.shear_coefficient * sec.shear_modulus * sec.area
                ke = timoshenko_stiffness(sec.E * sec.I, kga, l)
                me = timoshenko_mass(sec.mass_per_length, sec.mass_per_length * sec.I / sec.area,
                                     shear_parameter(sec.E * sec.I, kga, l), l)
            else:
                ke, me = beam_stiffness(sec.E * sec.I, l), beam_mass(sec.mass_per_length, l)
            tri.add("M", dofs, me)
            tri.add("K", dofs, ke)
            tri.add("C", dofs, p.rayleigh.alpha * me + p.rayleigh.beta * ke)
            if np.any(sponge_el):
                tri.add("C", dofs, sponge_el[:, None, None] * me)
        else:
            nodes = np.arange(0, grid.n_nodes, lay.every)
            dofs = grid.dof(nodes, grid.base[lay.name], 0)[:, None]
            tri.add("M", dofs, np.array([[lay.mass]]))
            sp_n = _sponge(p, nodes * l)
            if np.any(sp_n):
                tri.add("C", dofs, sp_n[:, None, None] * lay.mass)
    parts: dict = {}
    for spr in springs:
        _add_spring(tri, grid, spr, l, p.sections, parts)

    constrained = ~grid.used()
    if p.ends in ("simply_supported", "absorbing"):
        for c in range(grid.n_cols):
            constrained[grid.dof(np.array([0, n_el]), c, 0)] = True
    free = np.flatnonzero(~constrained)
    index = -np.ones(grid.n, dtype=np.int64)
    index[free] = np.arange(free.size)

    def reduce(m):
        return m[free][:, free].tocsr()

    names = tuple(lay.name for lay in layers)
    dof_map = -np.ones((n_el + 1, len(names), 2), dtype=np.int64)
    element_dofs, masses = {}, {}
    for li, lay in enumerate(layers):
        nodes = np.arange(n_el + 1)
        if isinstance(lay, BeamLayer):
            v = grid.point_dofs(lay.name, nodes)[:, 0]
            dof_map[:, li, 0], dof_map[:, li, 1] = index[v], index[v + 1]
            element_dofs[lay.name] = index[grid.element_dofs(lay.name)]
        else:
            at = nodes[::lay.every]
            dof_map[at, li, 0] = index[grid.dof(at, grid.base[lay.name], 0)]
            masses[lay.name] = lay.every
    spring_layers = {}
    for k, (spr, kk, cc, xp, top, local) in parts.items():
        tops = None if top is None else np.where(top >= 0, index[np.maximum(top, 0)], -1)
        spring_layers[k] = SpringLayer(k, spr.top, spr.bottom, spr.continuous, spr.values.stiffness,
                                       spr.values.damping, reduce(kk), reduce(cc),
                                       None if xp is None else np.asarray(xp, dtype=float), tops,
                                       0.0 if spr.continuous else float(spr.every * l), local)
    return TrackSystem(
        M=reduce(tri.matrix("M")), C=reduce(tri.matrix("C")), K=reduce(tri.matrix("K")),
        layers=names, length=float(p.length), element_length=float(l), dof_map=dof_map,
        parts=spring_layers, contact_layer=contact_layer,
        support_spacing={k: float(spr.every * l) for k, (spr, *_r) in parts.items() if not spr.continuous},
        element_dofs=element_dofs, point_layers=masses,
        shear_flexibility={lay.name: lay.section.shear_flexibility for lay in layers
                           if isinstance(lay, BeamLayer) and getattr(lay.section, "shear_flexibility", 0.0) > 0},
    )
