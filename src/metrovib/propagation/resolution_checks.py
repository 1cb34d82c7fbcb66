"""Propagation checks for ``metrovib check``: the cut at fmax and the transfer-function step.

Pure functions of the validated case; the command line prints them.

- **The cut at fmax.** :func:`metrovib.ground.receiver_response` sets every spectral line above
  ``propagation.fmax`` to zero. The receiver record starts and ends abruptly (the velocity jumps
  at t = 0, when the train starts moving from static equilibrium, and the force stops at the end of
  the record), so the cut rings at fmax (Gibbs), and the rectangular-window band levels of the
  record (:func:`metrovib.assess.third_octave_levels`) pick the ringing up in the bands next to
  fmax through their spectral leakage, which falls off only as 1 / ((fmax - f_upper) T). A band
  with little content of its own (above a floating slab's isolation frequency) then reads the
  ringing: 1 s of the Delhi receivers with a floating slab (examples/delhi_receivers_fst.toml,
  40 Hz band, upper edge 44.7 Hz) read +12.8, +5.4 and +0.6 dB at fmax = 45, 50 and 56 Hz
  against fmax = 63 Hz (freq_step 0.5 Hz); the slab track, whose 40 Hz band carries its peak,
  moved by 0.5 dB. The check asks for ``fmax >= f_upper + GIBBS_LINES / T`` for the top band.
- **The transfer-function step.** The transfer functions are evaluated every ``freq_step`` and
  interpolated linearly; their phase turns by ``2 pi freq_step R / c_s`` per step for a receiver
  at distance R from the tunnel axis, and ``freq_step <= c_s / (20 R)`` keeps the error near 1 %
  (:func:`metrovib.ground.receiver_response`); a step no coarser than the FFT line spacing
  1 / (2 T) evaluates them at the lines themselves. A coarser step adds an interpolation error that
  can exceed a weak band's content (the floating slab's 40 Hz band above: +3.8 dB at 2 Hz against
  0.5 Hz, fmax = 56 Hz).
- **The free surface.** A full-space soil has no ground surface: a receiver meant to stand at the
  surface misses the surface's amplification (the package's own full-space/half-space comparison
  of the Delhi receivers: +5.4 to +6.8 dB at the surface, ``docs/ground.md``), so the check
  names every receiver of a full-space case and points to ``[soil] model = "half_space"``.
"""

from __future__ import annotations

import numpy as np

from .receiver_metrics import GIBBS_LINES, level_bands, resolved_fmax

__all__ = ["GIBBS_LINES", "propagation_warnings", "free_surface_warnings"]


def propagation_warnings(ground, record_s, dt, assessment=None) -> list[str]:
    """Warnings about ``[propagation]`` fmax and freq_step for a record (empty when fine).

    (An fmax that cuts a band of the ``[assessment]`` vibration range is an error of the case
    itself: :func:`metrovib.propagation.receiver_metrics.vibration_range`.)

    Parameters
    ----------
    ground : GroundSpec
        The validated ground sections of the case (soil wave speeds [m/s], receivers [m],
        ``propagation.fmax`` and ``propagation.freq_step`` [Hz]).
    record_s : float
        Duration of the receiver record [s] (the run's duration).
    dt : float
        Time step of the record [s] (``run.dt`` x ``output.every``).
    assessment : AssessmentParams, optional
        The case's ``[assessment]`` (band ranges; default ranges without one).
    """
    p = ground.propagation
    out = []
    n_time = int(round(record_s / dt)) + 1
    fmax = resolved_fmax(p.fmax, assessment, n_time, dt)
    try:
        nominal, exact = level_bands(n_time, dt, fmax, assessment)
    except Exception:                     # a record too short for any band: the run reports that itself
        nominal, exact = np.zeros(0), np.zeros(0)
    if exact.size:
        upper = float(exact[-1]) * 10 ** 0.05
        need = upper + GIBBS_LINES / record_s
        if fmax < need * (1 - 1e-9) and fmax < 0.5 / dt:
            out.append(f"propagation.fmax = {fmax:g} Hz is within {(fmax - upper) * record_s:.1f} lines "
                       f"(of 1/T = {1 / record_s:.3g} Hz for the {record_s:.3g} s record) of the upper edge "
                       f"{upper:.4g} Hz of the {nominal[-1]:g} Hz band: the cut at fmax rings at fmax and the "
                       f"ringing leaks into the top bands (a weak band can read it, +13 dB seen); use "
                       f"propagation.fmax >= {need:.4g} Hz (or a longer record)")
    if p.fmax is not None and assessment is not None and p.fmax < assessment.edges("noise")[1]:
        out.append(f"propagation.fmax = {p.fmax:g} Hz is below the upper edge {assessment.edges('noise')[1]:.4g} "
                   f"Hz of the {assessment.noise_bands[1]:g} Hz band of assessment.noise_bands: the receiver "
                   f"band levels stop below it (ground-borne noise will need them; the default fmax covers them)")
    layers = getattr(ground.soil, "layers", None) or [ground.soil]
    cs = min(float(lay.cs) for lay in layers)
    pts = ground.points
    if pts.size:
        r = float(np.max(np.hypot(pts[:, 1], pts[:, 2])))
        limit = cs / (20 * r) if r > 0 else np.inf
        line = 1.0 / (2 * n_time * dt)     # about the FFT line spacing (record padded to twice its length)
        if p.freq_step > max(limit, line * 1.05):
            out.append(f"propagation.freq_step = {p.freq_step:g} Hz exceeds c_s / (20 R) = {limit:.3g} Hz "
                       f"(c_s = {cs:g} m/s, receiver {r:.3g} m from the tunnel axis): the linear "
                       f"interpolation of the transfer functions errs by more than ~1 %, which can exceed a "
                       f"weak band's content; use propagation.freq_step <= {limit:.3g} Hz")
    return out


def free_surface_warnings(ground) -> list[str]:
    """A warning per receiver of a full-space soil, which has no free surface (empty otherwise).

    Parameters
    ----------
    ground : GroundSpec
        The validated ground sections of the case (the soil model; receiver names and positions [m]).
    """
    if getattr(ground.soil, "model", "full_space") != "full_space":
        return []
    return [f"receivers[{i}] ({r.name!r}, z = {r.z:g} m above the axis) is in a full space, which has no free "
            f"surface: a receiver at the ground surface reads about 6 dB low; use [soil] model = \"half_space\" "
            f"(with axis_depth, the surface at z = axis_depth)" for i, r in enumerate(ground.receivers)]
