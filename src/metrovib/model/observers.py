"""Forces that enter the structure, as linear functionals of the track state.

Each observed quantity is ``y = k_row . u + c_row . v`` (sparse rows over the free track DOFs), so
the time loop evaluates them at the kept steps without knowing what they mean:

- ``ground_force`` (time) [N]: total force through the spring layer(s) on rigid ground (the HBL
  of ``slab3``; the foundation and supports of ``beam``), + downward on the ground. The share of
  the two simply supported end nodes goes into the end supports and is not included.
- ``ground_force_per_metre`` (time, probe) [N/m]: force per metre of track through the continuous
  ground layer at each probe's x.
- ``pad_force`` (time, probe) [N]: force in the discrete spring under the contact layer (pad)
  nearest each probe, + compression.
- ``bearing_force`` (time, probe) [N]: force in the discrete spring to the ground under a lower
  layer (floating-slab bearing, ballasted subgrade) nearest each probe, + compression.
- ``blocked_invert_force_per_metre`` (time, x_node) [N/m], only on request (a case with a tunnel,
  or ``[output] invert_force = true``): force per metre through the ground layer(s) into a rigid
  invert at every node of the track, + downward (discrete ground supports spread over their
  element length); zero at the simply supported end nodes. The source of :mod:`metrovib.propagation`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..track.track_system import TrackSystem

__all__ = ["Observers", "build_observers", "OBSERVER_VARIABLES"]

#: name -> (dims, units, long_name)
OBSERVER_VARIABLES = {
    "ground_force": (("time",), "N", "total force transmitted to the ground, + downward"),
    "ground_force_per_metre": (("time", "probe"), "N/m",
                               "force per metre transmitted to the ground at the probe's x, + downward"),
    "pad_force": (("time", "probe"), "N", "rail pad force at the pad nearest the probe, + compression"),
    "bearing_force": (("time", "probe"), "N",
                      "force in the discrete support to the ground (slab bearing, subgrade) nearest the probe, "
                      "+ compression"),
    "blocked_invert_force_per_metre": (("time", "x_node"), "N/m",
                                       "force per metre through the ground layer(s) of the modelled track into a "
                                       "rigid invert at each node, + downward"),
}


@dataclass(frozen=True)
class Observers:
    """Rows of the observed quantities and where each variable's rows are."""

    K: sp.csr_matrix
    C: sp.csr_matrix
    groups: dict  # variable name -> (first row, number of rows)

    @property
    def n(self) -> int:
        return self.K.shape[0]

    def split(self, values: np.ndarray) -> dict:
        """Series per variable from the (time, n_obs) array of observed values."""
        out = {}
        for name, (r0, nr) in self.groups.items():
            block = values[:, r0:r0 + nr]
            out[name] = block[:, 0] if OBSERVER_VARIABLES[name][0] == ("time",) else block
        return out


def build_observers(track: TrackSystem, probes, invert: bool = False) -> Observers:
    """Observer rows for ``track`` and the case's probes (only the variables that apply);
    ``invert`` adds ``blocked_invert_force_per_metre`` at every node."""
    n = track.n_dof
    rows_k, rows_c, groups = [], [], {}

    def add(name, ks, cs):
        groups[name] = (len(rows_k), len(ks))
        rows_k.extend(ks)
        rows_c.extend(cs)

    ground = [p for p in track.parts.values() if p.bottom is None]
    if ground:
        trans = np.zeros(n)
        trans[track.vertical_dofs] = 1.0
        add("ground_force", [sum(sp.csr_matrix(trans) @ p.K for p in ground)],
            [sum(sp.csr_matrix(trans) @ p.C for p in ground)])
    cont = [p for p in ground if p.continuous]
    if cont and probes:
        ks, cs = [], []
        for pr in probes:
            rk, rc = np.zeros(n), np.zeros(n)
            for p in cont:
                ip = track.interpolation(p.top, pr.x)
                ok = ip.dofs >= 0
                k, c = p.values_at(ip.element)
                rk[ip.dofs[ok]] += k * ip.weights[ok]
                rc[ip.dofs[ok]] += c * ip.weights[ok]
            ks.append(rk)
            cs.append(rc)
        add("ground_force_per_metre", ks, cs)
    pads = [p for p in track.parts.values()
            if p.bottom is not None and not p.continuous and p.top == track.contact_layer]
    if pads and probes:
        ks, cs = [], []
        for pr in probes:
            rk, rc = np.zeros(n), np.zeros(n)
            for p in pads:
                k, c = p.point_force_row(pr.x)
                rk += k
                rc += c
            ks.append(rk)
            cs.append(rc)
        add("pad_force", ks, cs)
    bearings = [p for p in ground if not p.continuous and p.top != track.contact_layer]
    if bearings and probes:
        rows = [[p.point_force_row(pr.x) for p in bearings] for pr in probes]
        add("bearing_force", [sum(r[0] for r in row) for row in rows], [sum(r[1] for r in row) for row in rows])
    if invert and ground:
        ks, cs = _invert_rows(track, ground)
        groups["blocked_invert_force_per_metre"] = (len(rows_k), len(ks))
        rows_k.extend(ks)
        rows_c.extend(cs)

    def stack(rows):
        if not rows:
            return sp.csr_matrix((0, n))
        return sp.vstack([sp.csr_matrix(r) for r in rows]).tocsr()

    return Observers(stack(rows_k), stack(rows_c), groups)


def _invert_rows(track: TrackSystem, ground) -> tuple:
    """Rows (sparse, one per node) of the force per metre into the ground at every node.

    Continuous layers: ``k(x_j) v_top(x_j) + c(x_j) v'_top(x_j)`` (the layer's values in the element
    at the node); discrete springs on the ground (supports, bearings): the force of each spring
    assigned to its nearest node, divided by the node spacing.
    """
    x = track.x_nodes
    n_nodes, n, l = x.size, track.n_dof, track.element_length
    K = sp.lil_matrix((n_nodes, n))
    C = sp.lil_matrix((n_nodes, n))
    for p in ground:
        if p.continuous:
            for j, xj in enumerate(x):
                ip = track.interpolation(p.top, float(xj))
                k, c = p.values_at(ip.element)
                for d, w in zip(ip.dofs, ip.weights):
                    if d >= 0 and w != 0.0:
                        K[j, d] += k * w
                        C[j, d] += c * w
            continue
        xp = p.x_points if p.x_points is not None else x
        dofs = p.top_dofs if p.top_dofs is not None else track.dof_map[:, track.layer_index(p.top), 0]
        Kp, Cp = p.K.tocsr(), p.C.tocsr()
        seen = set()
        for xi, d in zip(xp, dofs):
            if d < 0 or d in seen:           # a spring split over two slab ends: its DOF's row once
                continue
            seen.add(d)
            j = int(np.clip(round(float(xi) / l), 0, n_nodes - 1))
            K[j] = K[j] + Kp[d] / l
            C[j] = C[j] + Cp[d] / l
    K, C = K.tocsr(), C.tocsr()
    return [K[i] for i in range(n_nodes)], [C[i] for i in range(n_nodes)]
