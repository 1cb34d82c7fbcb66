"""Point and line receptances of a tunnel in any soil model: one function per concept.

:func:`point_receptance` and :func:`line_receptance` take the soil as it comes (a full-space
:class:`~metrovib.ground.ground_params.SoilParams`, a layered half-space
:class:`~metrovib.halfspace.layered_params.LayeredSoilParams`, or a dict with ``model =
"full_space"`` or ``"half_space"``) and dispatch to the pipe-in-pipe solution
(:mod:`metrovib.ground.transfer`) or to the fictitious-force method of the tunnel in the layered
half-space (:mod:`metrovib.ground.halfspace_tunnel`). The names ``halfspace_point_receptance`` and
``halfspace_line_receptance`` of release 0.1 remain, deprecated, for one release.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping

from ..errors import CaseError
from ..halfspace.layered_params import LayeredSoilParams
from .ground_params import SoilParams
from .halfspace_tunnel import halfspace_line_receptance as _hs_line
from .halfspace_tunnel import halfspace_point_receptance as _hs_point
from .transfer import fullspace_line_receptance, fullspace_point_receptance

__all__ = ["point_receptance", "line_receptance", "soil_model", "halfspace_point_receptance",
           "halfspace_line_receptance"]

#: the default relative tolerance of each soil model's convergence control [-]
DEFAULT_TOL = {"full_space": 1e-3, "half_space": 3e-3}


def soil_model(soil) -> str:
    """``"full_space"`` or ``"half_space"``: which solution a soil asks for.

    Parameters
    ----------
    soil : SoilParams, LayeredSoilParams or mapping
        The soil (a mapping is read by its ``model`` key, default ``"full_space"``) [-].

    Returns
    -------
    str
        ``"full_space"`` or ``"half_space"``.
    """
    if isinstance(soil, LayeredSoilParams):
        return "half_space"
    if isinstance(soil, SoilParams):
        return "full_space"
    if isinstance(soil, Mapping):
        model = soil.get("model", "full_space")
        if model in DEFAULT_TOL:
            return model
        raise CaseError(f"soil.model: {model!r} is not a soil model; allowed: 'full_space', 'half_space'",
                        key="soil.model")
    raise CaseError(f"soil: a SoilParams, LayeredSoilParams or a table is needed (got {type(soil).__name__}); "
                    "allowed: soil.model = 'full_space' or 'half_space'", key="soil")


def _options(model: str, tol, component: str, green):
    if model == "full_space":
        if green is not None:
            raise CaseError(f"green: {green!r} applies to the half-space only (the full space has closed-form "
                            "kernels); allowed: leave it out for soil.model = 'full_space'", key="green")
        return {"tol": DEFAULT_TOL[model] if tol is None else tol, "component": component}
    if component != "vertical":
        raise CaseError(f"component: {component!r} is not computed for the tunnel in a half-space (vertical "
                        "only); allowed: 'vertical'", key="component")
    return {"tol": DEFAULT_TOL[model] if tol is None else tol, "green": "layered" if green is None else green}


def point_receptance(tunnel, soil, receivers, freqs, *, tol=None, return_info=False, workers=1, cache_dir=None,
                     component="vertical", green=None):
    """Receiver displacement per unit downward point force on the invert at x = 0, any soil.

    Parameters
    ----------
    tunnel : TunnelParams or dict
        Lining (validated; a bad dict raises :class:`~metrovib.errors.CaseError` naming the key).
    soil : SoilParams, LayeredSoilParams or dict
        Full-space soil, or a layered half-space with ``axis_depth`` [m] (``model = "half_space"``).
    receivers : array_like, shape (R, 3)
        (x, y, z) [m]: x along the tunnel from the load, y horizontal offset, z up from the axis
        (``z = axis_depth`` is the surface of a half-space).
    freqs : array_like, shape (F,)
        Frequencies [Hz], > 0.
    tol : float, optional
        Relative tolerance of the convergence control [-], per receiver; default 1e-3 in a full
        space, 3e-3 in a half-space.
    return_info : bool
        Also return the counts used per frequency.
    workers : int
        Processes for the frequency loop (results identical to ``workers=1``).
    cache_dir : str or Path, optional
        Directory of the transfer-function cache (:mod:`metrovib.ground.cache`).
    component : {'vertical', 'horizontal'}
        'vertical' (+ downward) or 'horizontal' (+y, full space only).
    green : {'layered', 'full_space'}, optional
        Half-space only: 'full_space' replaces the half-space by the full space of the tunnel layer
        (a check that must reproduce the full-space solution).

    Returns
    -------
    H : ndarray of complex, shape (F, R)
        Receptance [m/N], positive downward, time factor exp(+i omega t).
    info : dict, only if ``return_info``
        Counts per frequency (see :func:`~metrovib.ground.transfer.fullspace_point_receptance` and
        :func:`~metrovib.ground.halfspace_tunnel.halfspace_point_receptance`).
    """
    model = soil_model(soil)
    opts = _options(model, tol, component, green)
    solve = fullspace_point_receptance if model == "full_space" else _hs_point
    return solve(tunnel, soil, receivers, freqs, return_info=return_info, workers=workers, cache_dir=cache_dir,
                 **opts)


def line_receptance(tunnel, soil, receivers, freqs, *, tol=None, return_info=False, workers=1, cache_dir=None,
                    component="vertical", green=None):
    """Receiver displacement per unit downward force per metre along the whole tunnel, any soil.

    Parameters
    ----------
    tunnel, soil, tol, return_info, workers, cache_dir, component, green
        As in :func:`point_receptance`.
    receivers : array_like, shape (R, 3) or (R, 2)
        (x, y, z) [m] (x ignored: a line source) or (y, z) in a full space.
    freqs : array_like, shape (F,)
        Frequencies [Hz], > 0.

    Returns
    -------
    H : ndarray of complex, shape (F, R)
        [m per N/m] = [m^2/N], positive downward.
    info : dict, only if ``return_info``
    """
    model = soil_model(soil)
    opts = _options(model, tol, component, green)
    solve = fullspace_line_receptance if model == "full_space" else _hs_line
    return solve(tunnel, soil, receivers, freqs, return_info=return_info, workers=workers, cache_dir=cache_dir,
                 **opts)


def _deprecated(old: str, new: str):
    warnings.warn(f"metrovib.ground.{old} is deprecated since metrovib 0.2 and will be removed in the next "
                  f"release: use metrovib.ground.{new}, which takes a half-space soil too", DeprecationWarning,
                  stacklevel=3)


def halfspace_point_receptance(tunnel, soil, receivers, freqs, **kwargs):
    """Deprecated alias of :func:`point_receptance` for a layered half-space (release 0.1 name).

    Parameters
    ----------
    tunnel, soil, receivers, freqs, kwargs
        As in :func:`~metrovib.ground.halfspace_tunnel.halfspace_point_receptance` (soil: a layered
        half-space, ``axis_depth`` [m]; frequencies [Hz]).
    """
    _deprecated("halfspace_point_receptance", "point_receptance")
    return _hs_point(tunnel, soil, receivers, freqs, **kwargs)


def halfspace_line_receptance(tunnel, soil, receivers, freqs, **kwargs):
    """Deprecated alias of :func:`line_receptance` for a layered half-space (release 0.1 name).

    Parameters
    ----------
    tunnel, soil, receivers, freqs, kwargs
        As in :func:`~metrovib.ground.halfspace_tunnel.halfspace_line_receptance` (soil: a layered
        half-space, ``axis_depth`` [m]; frequencies [Hz]).
    """
    _deprecated("halfspace_line_receptance", "line_receptance")
    return _hs_line(tunnel, soil, receivers, freqs, **kwargs)
