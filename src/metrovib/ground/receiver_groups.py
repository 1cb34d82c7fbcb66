"""Receiver positions: Cartesian (x, y, z) around the tunnel to (r, theta, x) groups.

x along the tunnel axis [m], y horizontal offset from the axis [m], z vertical, **up** from the
axis [m]. The invert (load point) is at the bottom, (y, z) = (0, -a); theta is measured from it
(theta = 0 straight below the axis, pi straight above, +pi/2 at y > 0):
``y = r sin theta``, ``z = -r cos theta``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import CaseError

__all__ = ["ReceiverGroups", "group_receivers"]


@dataclass(frozen=True)
class ReceiverGroups:
    """Receivers grouped by cross-section position.

    Attributes
    ----------
    r, theta : ndarray, shape (G,)
        Radius [m] and angle from the invert [rad] of each distinct (y, z).
    x : ndarray, shape (R,)
        Axial coordinate of each receiver [m].
    gidx : ndarray of int, shape (R,)
        Group of each receiver.
    """

    r: np.ndarray
    theta: np.ndarray
    x: np.ndarray
    gidx: np.ndarray


def group_receivers(receivers, r_min, *, allow_surface=True):
    """Validate receivers and group them by (y, z).

    Parameters
    ----------
    receivers : array_like, shape (R, 3)
        (x, y, z) [m].
    r_min : float
        Radius of the soil interface [m]: receivers must be in the soil, r >= r_min.
    allow_surface : bool
        Whether r == r_min (the interface itself) is allowed.

    Returns
    -------
    ReceiverGroups
    """
    rec = np.asarray(receivers, dtype=float)
    if rec.ndim == 1:
        rec = rec[None, :]
    if rec.ndim != 2 or rec.shape[1] != 3 or rec.shape[0] == 0:
        raise CaseError(f"receivers: expected a list of (x, y, z) [m], got shape {rec.shape}", key="receivers")
    if not np.all(np.isfinite(rec)):
        raise CaseError("receivers: coordinates must be finite", key="receivers")
    yz = np.round(rec[:, 1:], 12)
    uniq, gidx = np.unique(yz, axis=0, return_inverse=True)
    r = np.hypot(uniq[:, 0], uniq[:, 1])
    bad = r < r_min * (1 - 1e-9) if allow_surface else r <= r_min * (1 + 1e-9)
    if np.any(bad):
        i = int(np.flatnonzero(bad[gidx])[0])
        raise CaseError(f"receivers.{i}: (y, z) = ({rec[i, 1]}, {rec[i, 2]}) m is at r = "
                        f"{np.hypot(*rec[i, 1:]):.4g} m, inside the tunnel (soil starts at r = {r_min} m)",
                        key=f"receivers.{i}")
    r = np.maximum(r, r_min)
    theta = np.arctan2(uniq[:, 0], -uniq[:, 1])
    return ReceiverGroups(r, theta, rec[:, 0].copy(), gidx.ravel())
