"""Turn validated excitation schemas into sources: ``build_source(params, ...)``.

Every model is registered in :data:`metrovib.case.registry.IRREGULARITIES` (built in) with the kind's
signature ``build(params, ctx) -> TrackSource | WheelSource``, ``ctx`` an
:class:`~metrovib.excitation.irregularity.IrregularityContext` (:data:`BuildContext`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..case.registry import IRREGULARITIES
from ..errors import CaseError
from .base import TrackSource, WheelSource
from .irregularity import FadedProfile, IrregularityContext
from .irregularity_spectra import ChineseParams, GermanParams, SNCFParams
from .rail_defects import (Corrugation, CorrugationParams, DippedJointParams, LocalDip, RailStep, RailStepParams,
                           SquatParams)
from .roughness import SumProfile
from .roughness_file import DetrendedProfile, RoughnessFileParams, read_roughness_table, resolve_band, table_sample
from .wheel_defects import OutOfRoundParams, WheelFlatParams, build_out_of_round, build_wheel_flat
from .wheel_roughness import WheelRoughnessParams, WheelRoughnessSource, wheel_roughness_source

__all__ = ["EXCITATIONS", "BuildContext", "build_source", "SCHEMAS"]



#: the builders' context (the irregularity kind's, see :mod:`metrovib.case.registry`)
BuildContext = IrregularityContext


def build_source(params, *, wheel_radius: float | None = None, x_start: float | None = None,
                 x_end: float | None = None, base_dir=Path("."), prefix: str = "irregularity"):
    """The source of validated ``params`` (any schema in :data:`SCHEMAS`).

    Parameters
    ----------
    params : pydantic model
        Validated excitation schema (lengths in [m]); its ``model`` selects the builder.
    wheel_radius : float, optional
        Nominal wheel radius of the case's contact [m] (wheel defects, abrupt steps).
    x_start : float, optional
        Leading wheel's position at t = 0 [m] (start of the fade-in); None: no fade-in.
    x_end : float, optional
        Leading wheel's last position [m] (detrending range), None if not known.
    base_dir : str or Path
        Folder that file names in ``params`` are relative to.
    prefix : str
        Dotted case key of the source (``irregularity`` or ``irregularity[i]``), for messages.

    Returns
    -------
    TrackSource or WheelSource
    """
    ctx = BuildContext(x_start, x_end, Path(base_dir), wheel_radius, prefix)
    return IRREGULARITIES.build(params, ctx)


def _faded(profile, p, ctx: BuildContext):
    if ctx.x_start is None or p.fade_in <= 0:
        return profile
    return FadedProfile(profile, ctx.x_start, p.fade_in)


def _spectrum(p, ctx):
    return TrackSource(p.model, _faded(p.sample(), p, ctx), float(p.wavelength_min))


def _roughness_file(p: RoughnessFileParams, ctx):
    key = f"{ctx.key}.file"
    path = Path(p.file) if Path(p.file).is_absolute() else ctx.base_dir / p.file
    table = read_roughness_table(path, key)
    wmin, wmax = resolve_band(p, table, ctx.key)
    # SumProfile's sampled() evaluates log-grid harmonics at 16 points per shortest wave (roughness.py)
    profile = SumProfile((table_sample(table, p.seed, wmin, wmax, p.n_harmonics),))
    if p.detrend == "linear":
        if ctx.x_start is None or ctx.x_end is None or ctx.x_end <= ctx.x_start:
            raise CaseError(f"{ctx.key}.detrend: 'linear' needs the run range x_start < x_end from the caller",
                            key=f"{ctx.key}.detrend")
        profile = DetrendedProfile.over(profile, ctx.x_start, ctx.x_end)
    return TrackSource("roughness_file", _faded(profile, p, ctx), wmin)


def _dip(name, x, shape, depth, length):
    dip = LocalDip(x, shape, depth, length)
    curv = None if shape == "angle" else dip.curvature
    return TrackSource(name, dip, dip.feature_length, (x - length / 2, x + length / 2), curv)


def _dipped_joint(p: DippedJointParams, ctx):
    depth, length = p.resolved()
    return _dip("dipped_joint", p.x, p.shape, depth, length)


def _squat(p: SquatParams, ctx):
    return _dip("squat", p.x, p.shape, p.depth, p.length)


def _corrugation(p: CorrugationParams, ctx):
    taper = p.taper()
    prof = Corrugation(p.wavelength, p.amplitude, p.x_start, p.x_end, taper)
    curv = p.amplitude * (2 * np.pi / p.wavelength) ** 2
    return TrackSource("corrugation", prof, p.wavelength, (p.x_start, p.x_end), curv)


def _rail_step(p: RailStepParams, ctx):
    if p.ramp_length > 0:
        prof = RailStep(p.x, p.height, p.ramp_length, None)
        curv = 0.5 * abs(p.height) * (np.pi / p.ramp_length) ** 2
        return TrackSource("rail_step", prof, p.ramp_length, (p.x - p.ramp_length / 2, np.inf), curv)
    R = p.radius if p.radius is not None else ctx.wheel_radius
    if R is None:
        raise CaseError(f"{ctx.key}.radius: an abrupt rail step (ramp_length = 0) needs the wheel radius; "
                        "not given and the caller passed none", key=f"{ctx.key}.radius")
    if abs(p.height) >= R:
        raise CaseError(f"{ctx.key}.height: |{p.height}| m is not small against the wheel radius {R} m",
                        key=f"{ctx.key}.height")
    prof = RailStep(p.x, p.height, 0.0, float(R))
    a = prof.pivot_length
    lo, hi = (p.x - a, p.x) if p.height > 0 else (p.x, p.x + a)
    return TrackSource("rail_step", prof, a, (lo, np.inf), None)


def _wheel_flat(p: WheelFlatParams, ctx) -> WheelSource:
    return build_wheel_flat(p, ctx.wheel_radius, ctx.key)


def _out_of_round(p: OutOfRoundParams, ctx) -> WheelSource:
    return build_out_of_round(p, ctx.wheel_radius, ctx.key)


def _wheel_roughness(p: WheelRoughnessParams, ctx) -> WheelRoughnessSource:
    return wheel_roughness_source(p, ctx.wheel_radius, ctx.base_dir, ctx.key)


SCHEMAS = {"german": GermanParams, "chinese": ChineseParams, "sncf": SNCFParams,
           "roughness_file": RoughnessFileParams, "dipped_joint": DippedJointParams, "squat": SquatParams,
           "corrugation": CorrugationParams, "rail_step": RailStepParams, "wheel_flat": WheelFlatParams,
           "out_of_round": OutOfRoundParams, "wheel_roughness": WheelRoughnessParams}
_BUILDERS = {"german": _spectrum, "chinese": _spectrum, "sncf": _spectrum, "roughness_file": _roughness_file,
             "dipped_joint": _dipped_joint, "squat": _squat, "corrugation": _corrugation,
             "rail_step": _rail_step, "wheel_flat": _wheel_flat, "out_of_round": _out_of_round,
             "wheel_roughness": _wheel_roughness}
#: the excitation models (all registered in IRREGULARITIES)
EXCITATIONS = dict(_BUILDERS)
for _name, _schema in SCHEMAS.items():
    IRREGULARITIES.register(_name, _schema, _BUILDERS[_name], builtin=True)
