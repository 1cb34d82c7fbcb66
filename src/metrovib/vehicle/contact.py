"""Wheel–rail contact laws (registered as the ``contact`` model kind).

A contact law is the power law ``P = k_c * delta^n`` for ``delta > 0`` and ``P = 0`` otherwise
(loss of contact), with ``delta = z_w - z_r(x_w) + r(x_w)`` (docs/model.md §1, §5). Hertz contact is
``k_c = G^-1.5, n = 1.5``; a linear spring is ``k_c = k, n = 1``.

Within a Newmark step both subsystems are linear, so the compression of every wheel is affine in
the contact forces: ``delta = d0 - C P`` with ``C`` the (symmetric positive definite) coupled
compliance of track and vehicle. The step's contact problem is therefore

    P_i = k_c * max(d0_i - (C P)_i, 0)^n        for every wheel i,

which the engines solve per step (:mod:`metrovib.engine.contact_solvers`). Each wheel carries its
own law (:class:`ContactLaw` with per-wheel arrays, see :meth:`ContactLaw.per_wheel`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..case.registry import CONTACTS
from .vehicle_params import HertzParams, LinearParams

__all__ = ["ContactLaw", "build_contact"]


@dataclass(frozen=True)
class ContactLaw:
    """``P = coefficient * max(delta, 0)^exponent`` [N], delta in m."""

    coefficient: float
    exponent: float

    def force(self, delta):
        """Contact force [N] for compression ``delta`` [m] (0 when delta <= 0)."""
        d = np.maximum(np.asarray(delta, dtype=float), 0.0)
        return self.coefficient * d ** self.exponent

    def stiffness(self, delta):
        """Tangent stiffness dP/d delta [N/m] (0 when delta <= 0)."""
        d = np.maximum(np.asarray(delta, dtype=float), 0.0)
        return self.coefficient * self.exponent * d ** (self.exponent - 1.0) * (d > 0)

    def compression(self, force):
        """Inverse law: compression [m] that carries ``force`` [N] >= 0."""
        return (np.asarray(force, dtype=float) / self.coefficient) ** (1.0 / self.exponent)

    def per_wheel(self, n_wheels: int) -> tuple[np.ndarray, np.ndarray]:
        """``(coefficient, exponent)`` as arrays of shape (n_wheels,) for the engines."""
        return (np.broadcast_to(np.asarray(self.coefficient, dtype=float), (n_wheels,)).copy(),
                np.broadcast_to(np.asarray(self.exponent, dtype=float), (n_wheels,)).copy())


def build_contact(params) -> ContactLaw:
    """Build the contact law registered under ``params.model``."""
    return CONTACTS.build(params)


CONTACTS.register("hertz", HertzParams, lambda p: ContactLaw(p.hertz_constant ** -1.5, 1.5), builtin=True)
CONTACTS.register("linear", LinearParams, lambda p: ContactLaw(p.stiffness, 1.0), builtin=True)
