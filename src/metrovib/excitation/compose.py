"""Sum track and wheel sources into the per-wheel kernel input r[step, wheel]."""

from __future__ import annotations

import numpy as np

from .base import wheel_profile

__all__ = ["irregularity_matrix"]


def irregularity_matrix(sources, x_wheels) -> np.ndarray:
    """r[i, j] [m] (+ upward) seen by wheel j at step i.

    Parameters
    ----------
    sources : iterable of track and wheel sources (:mod:`.base`).
    x_wheels : array (n_steps, n_wheels) of wheel positions along the track [m]; row 0 is the run
        start, so wheel j's travel is ``s = x_wheels[:, j] - x_wheels[0, j]``.

    Returns
    -------
    ndarray (n_steps, n_wheels): the sum of every track source at x_wheels and of every wheel
    source, at its wheels' own travel (each wheel's own profile, :func:`.base.wheel_profile`).
    """
    x = np.asarray(x_wheels, dtype=float)
    if x.ndim != 2:
        raise ValueError(f"x_wheels must be (n_steps, n_wheels), got shape {x.shape}")
    r = np.zeros_like(x)
    s = x - x[0]
    for src in sources:
        if src.kind == "track":
            r += src(x)
        elif src.kind == "wheel":
            for j in src.wheels(x.shape[1]):
                r[:, j] += wheel_profile(src, j)(s[:, j])
        else:
            raise ValueError(f"{src.name}: unknown source kind {src.kind!r}; expected 'track' or 'wheel'")
    return r
