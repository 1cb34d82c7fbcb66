"""What a failed run tells the user: where the state was largest and the likely cause.

Used by :func:`metrovib.simulate.engine_error` when an engine stops with a diverged or non-finite
state. The cause is judged from the Newmark parameters the engine ran with and from the two
highest frequencies the step must carry: the wheel on the linearised contact spring
(:func:`metrovib.model.builder.wheel_frequency`) and the highest resonance of the assembled track (the
element-level bending of its stiffest, lightest layer, :func:`highest_track_frequency`).

Newmark stability (undamped, linear): ``gamma < 1/2`` amplifies every mode at every step;
``gamma >= 1/2`` and ``beta >= gamma/2`` is unconditionally stable; ``beta < gamma/2`` is stable
only for ``omega dt < 1 / sqrt(gamma/2 - beta)``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["dof_location", "highest_track_frequency", "newmark_limit", "likely_cause"]


def dof_location(track, dof: int) -> tuple[str, str, float]:
    """Layer, kind (``"displacement"`` or ``"rotation"``) and position x [m] of a free track DOF.

    Parameters
    ----------
    track : TrackSystem
        The assembled track.
    dof : int
        A free-DOF index (0 <= dof < n_dof).

    Returns
    -------
    (str, str, float)
        Layer name, kind and the node position [m].
    """
    kinds = ("displacement", "rotation")
    hit = np.argwhere(track.dof_map == dof)
    if hit.size:
        node, layer, d = hit[0]
        return track.layers[layer], kinds[d], float(track.x_nodes[node])
    for name, el in track.element_dofs.items():          # the second end of a segmented slab's joint
        hit = np.argwhere(el == dof)
        if hit.size:
            e, c = hit[0]
            return name, kinds[c % 2], float(track.x_nodes[e + c // 2])
    return "track", "DOF", float("nan")


def highest_track_frequency(track) -> float:
    """The highest natural frequency of the assembled track [Hz] (``K phi = omega^2 M phi``).

    Parameters
    ----------
    track : TrackSystem
        The assembled track.

    Returns
    -------
    float
        ``omega_max / (2 pi)`` [Hz] by Lanczos iteration; if that fails, the estimate
        ``sqrt(max_i K_ii / M_ii) / (2 pi)``.
    """
    from scipy.sparse.linalg import eigsh

    try:
        lam = eigsh(track.K.tocsc(), k=1, M=track.M.tocsc(), which="LA", tol=1e-6,
                    return_eigenvectors=False, maxiter=2000)
        return float(np.sqrt(max(lam[0], 0.0)) / (2 * np.pi))
    except Exception:                                     # noqa: BLE001 (an estimate is enough here)
        d_m = track.M.diagonal()
        ok = d_m > 0
        return float(np.sqrt(np.max(track.K.diagonal()[ok] / d_m[ok])) / (2 * np.pi))


def newmark_limit(beta: float, gamma: float) -> float:
    """The largest stable ``omega dt`` [-] of the Newmark rule (inf: unconditionally stable, 0: never).

    Parameters
    ----------
    beta, gamma : float
        Newmark parameters [-].

    Returns
    -------
    float
        ``1 / sqrt(gamma/2 - beta)`` for ``beta < gamma/2``, ``inf`` for ``beta >= gamma/2``, and
        0 for ``gamma < 1/2``.
    """
    if gamma < 0.5:
        return 0.0
    if beta >= gamma / 2:
        return float("inf")
    return float(1.0 / np.sqrt(gamma / 2 - beta))


def likely_cause(model) -> str:
    """One sentence on the likely cause of a run that blew up, with the values to change.

    Parameters
    ----------
    model : Model
        The assembled case that failed (its ``kernel`` holds the Newmark parameters that ran).

    Returns
    -------
    str
    """
    from .builder import wheel_frequency

    beta, gamma, dt = model.kernel.beta, model.kernel.gamma, model.dt
    f_track = highest_track_frequency(model.track)
    f_wheel = wheel_frequency(model)
    f_max = max(f_track, f_wheel)
    wdt = 2 * np.pi * f_max * dt
    freqs = (f"the highest track resonance {f_track:.4g} Hz" +
             (f" and the wheel on the contact spring {f_wheel:.4g} Hz" if f_wheel > 0 else ""))
    if gamma < 0.5:
        return (f"run.newmark gamma = {gamma:g} < 1/2 makes the Newmark rule amplify every mode at every step "
                f"(unstable for any dt): use gamma = 0.5 (average acceleration with beta = 0.25)")
    limit = newmark_limit(beta, gamma)
    if np.isfinite(limit):
        verdict = "exceeds" if wdt > limit else "is close to"
        return (f"run.newmark beta = {beta:g} < gamma/2 = {gamma / 2:g} is only conditionally stable "
                f"(omega dt < {limit:.3g}); {freqs} give omega dt = {wdt:.3g} at run.dt = {dt:g} s, which "
                f"{verdict} the limit: use beta >= gamma/2 (0.25: average acceleration) or "
                f"run.dt < {limit / (2 * np.pi * f_max):.3g} s")
    wheel = (f"the wheel on the contact spring ({f_wheel:.4g} Hz) has {1 / (f_wheel * dt):.3g} steps per period at "
             f"run.dt = {dt:g} s (20 or more: run.dt <= {1 / (20 * f_wheel):.3g} s); " if f_wheel > 0 else "")
    return (f"the Newmark parameters (beta = {beta:g}, gamma = {gamma:g}) are unconditionally stable, so a "
            f"growing state points to the model: {wheel}check the contact stiffness (contact.*) and zero or "
            f"negative stiffness, damping or mass values")
