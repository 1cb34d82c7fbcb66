"""Is a run fine enough for a source? Steps of travel and rail elements per defect length."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["ResolutionWarning", "defect_resolution", "STEPS_PER_FEATURE", "ELEMENTS_PER_FEATURE"]

#: Minimum time steps of travel (v dt) across a source's shortest feature.
STEPS_PER_FEATURE = 20
#: Minimum rail elements across a source's shortest feature.
ELEMENTS_PER_FEATURE = 4


@dataclass(frozen=True)
class ResolutionWarning:
    """One under-resolution: ``what`` ("dt" | "element_length"), the value ``have`` and the ``need``."""

    what: str
    have: float
    need: float
    message: str

    def __str__(self) -> str:
        return self.message


def defect_resolution(source, speed: float, dt: float, element_length: float,
                      wheel_radius: float | None = None) -> list[ResolutionWarning]:
    """Warnings for a source whose shortest feature is under-resolved in time or space.

    Parameters
    ----------
    source : a track or wheel source (``feature_length`` [m], ``name``; see :mod:`.base`).
    speed : vehicle speed v [m/s]; dt : time step [s]; element_length : rail element length [m].
    wheel_radius : optional [m]; for track sources with a known curvature, warns when ``|r''| > 1/R``
        (the wheel bridges the dip instead of following it).

    Returns
    -------
    list of ResolutionWarning, empty if the feature spans >= 20 steps of travel v dt and
    >= 4 rail elements (not asked of a random roughness spectrum, ``source.random_spectrum``).
    Each names the dt or element length it needs.
    """
    L = float(source.feature_length)
    out = []
    if L < STEPS_PER_FEATURE * speed * dt:
        need = L / (STEPS_PER_FEATURE * speed)
        out.append(ResolutionWarning("dt", dt, need,
                                     f"{source.name}: its {L:.4g} m feature is crossed in {L / (speed * dt):.3g} "
                                     f"steps at {speed} m/s (< {STEPS_PER_FEATURE}); needs dt <= {need:.3g} s"))
    # a random roughness spectrum (rail or wheel) is no local feature: the rail's response to its
    # shortest wave, at v / lambda, needs the rail's bending wave at that frequency resolved (metres
    # at a few hundred Hz: the track checks), not the roughness wavelength itself
    if L < ELEMENTS_PER_FEATURE * element_length and not getattr(source, "random_spectrum", False):
        need = L / ELEMENTS_PER_FEATURE
        out.append(ResolutionWarning("element_length", element_length, need,
                                     f"{source.name}: its {L:.4g} m feature spans {L / element_length:.3g} rail "
                                     f"elements (< {ELEMENTS_PER_FEATURE}); needs element_length <= {need:.3g} m"))
    curv = getattr(source, "curvature", None)
    if wheel_radius and curv is not None and curv > 1.0 / wheel_radius:
        out.append(ResolutionWarning("curvature", curv, 1.0 / wheel_radius,
                                     f"{source.name}: its curvature {curv:.3g} 1/m exceeds 1/R = "
                                     f"{1 / wheel_radius:.3g} 1/m; a wheel of radius {wheel_radius} m bridges it "
                                     "rather than following it"))
    return out
