"""Track checks for ``metrovib check``: mesh per fastener bay and wave reflections from the ends.

Pure functions of the validated case and the assembled track; the command line prints them.

Decay length of free waves in a layer (for the end-reflection check): each beam layer is taken as
a beam of bending stiffness EI and mass m' (plus the masses of the layers above it, which ride
along at low frequency) on the springs below it smeared per metre (k', c'; a discrete spring k
at spacing s gives k/s). Free waves have ``EI k^4 = w^2 m' - k' - i w c'``; the slowest-decaying
root gives the decay length ``1 / Im(k)`` (amplitude falls by e). Above the layer's cut-on
``sqrt(k'/m') / 2 pi`` the waves propagate and only damping makes them decay, so decay lengths
there reach tens to hundreds of metres on a floating slab. Beam Rayleigh damping is ignored
(conservative).
"""

from __future__ import annotations

import numpy as np

__all__ = ["mesh_warnings", "decay_lengths", "end_reflection_rows"]

#: frequency band over which the decay lengths are evaluated [Hz]
BAND = (1.0, 250.0)


def mesh_warnings(case, track) -> list[str]:
    """Warnings about the rail mesh against the fastener bay (empty when fine).

    Parameters
    ----------
    case : Case
        The validated case (its run speed [m/s] sets the fastener-passing frequencies).
    track : TrackSystem
        The assembled track (fastener spacing and element length [m]).
    """
    a, l = track.fastener_spacing, track.element_length
    if not np.isfinite(a) or round(a / l) > 1:
        return []
    v = case.run.speed
    return [f"the rail has one element per fastener bay (track.element_length = {l:g} m = fastener spacing): "
            f"a Hermite element per bay misses the rail's local bending between fasteners, so the static "
            f"deflection at mid-bay comes out smaller than over a fastener (e.g. -1.12 % instead of +1.33 % "
            f"for 60 MN/m pads at 0.6 m): the support-stiffness variation that drives fastener-passing "
            f"excitation at v/a = {v / a:.1f} Hz (and {2 * v / a:.1f}, {3 * v / a:.1f} Hz) has the wrong "
            f"sign and the pinned-pinned frequency is ~11 % high. Use >= 2 elements per bay: "
            f"track.element_length = {a / 2:g} m with the pad `spacing = {a:g}` (4 per bay: {a / 4:g} m)"]


def _smeared(track, layer):
    """Per-metre stiffness [N/m^2] and damping [N s/m^2] of the springs directly under ``layer``."""
    k = c = 0.0
    for p in track.parts.values():
        if p.top != layer or p.bottom == layer:
            continue
        s = 1.0 if p.continuous else track.support_spacing[p.name]
        k += p.stiffness / s
        c += p.damping / s
    return k, c


def decay_lengths(track, params, freqs=None) -> dict:
    """Longest decay length [m] of free waves in each beam layer over ``freqs`` [Hz] (default
    :data:`BAND`) and the frequency where it occurs: ``{layer: (length, f)}``.

    Parameters
    ----------
    track : TrackSystem
        The assembled track (its spring layers, smeared per metre).
    params : track schema
        The track's parameters (beam sections E [Pa], I [m^4], mass_per_length [kg/m]).
    freqs : array_like, optional
        Frequencies [Hz].
    """
    freqs = np.geomspace(*BAND, 400) if freqs is None else np.asarray(freqs, dtype=float)
    out, above = {}, 0.0
    for layer in track.layers:
        sec = getattr(params, layer, None)
        if layer in track.point_layers or not hasattr(sec, "E"):
            above += _point_mass(params, layer, track)
            continue
        m = sec.mass_per_length + above
        k, c = _smeared(track, layer)
        w = 2 * np.pi * freqs
        rhs = (w * w * m - k - 1j * w * c) / (sec.E * sec.I)
        roots = np.power(rhs.astype(complex)[:, None], 0.25) * np.exp(0.5j * np.pi * np.arange(4))[None, :]
        im = np.abs(roots.imag)
        im = np.where(im > 0, im, np.inf).min(axis=1)
        i = int(np.argmin(im))
        out[layer] = (float(1.0 / im[i]), float(freqs[i]))
        above = m
    return out


def _point_mass(params, layer, track):
    sec = getattr(params, layer, None)
    mass = getattr(sec, "mass", 0.0)
    step = track.point_layers.get(layer, 1) * track.element_length
    return mass / step


def end_reflection_rows(case, track, vehicle) -> tuple[list, list[str]]:
    """Rows ``(layer, decay length [m], at f [Hz], distance to the nearer end [m])`` and warnings
    recommending ``ends = "absorbing"`` where waves reflected at an end reach the wheels with more
    than 5 % of their amplitude (round trip ``2 d`` shorter than 3 decay lengths).

    Parameters
    ----------
    case : Case
        The validated case (run range [m], ends, absorbing zones).
    track : TrackSystem
        The assembled track.
    vehicle : VehicleSystem
        The assembled vehicle (wheel offsets [m]).
    """
    run, L = case.run, track.length
    rear = float(np.max(vehicle.wheel_offsets)) if vehicle.n_wheels else 0.0
    zone = case.track.absorbing.length if case.track.ends == "absorbing" else 0.0
    d = min(run.x_start - rear, L - run.x_end) - zone
    rows, warnings = [], []
    for layer, (ld, f) in decay_lengths(track, case.track).items():
        rows.append((layer, ld, f, d))
        if 2 * d < 3 * ld and case.track.ends != "absorbing":
            warnings.append(f"{layer}: free waves decay over {ld:.1f} m (at {f:.1f} Hz) but the wheels come within "
                            f"{d:.1f} m of a track end: reflections from the ends reach the wheels (amplitude "
                            f"{np.exp(-2 * d / ld) * 100:.0f} %); set [track] ends = \"absorbing\" (damped end zones "
                            f"[track.absorbing] length, damping) or lengthen the track")
    return rows, warnings
