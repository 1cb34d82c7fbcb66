"""Excitation sources: track spectra, measured roughness, rail defects and wheel defects.

Two kinds of source share one interface (:mod:`.base`):

* **track sources** - ``src.kind == "track"``; ``src(x)`` is the rail-top deviation r [m],
  + upward, at absolute track positions x [m] (any array shape). Every wheel at x_w sees
  ``src(x_w)``. Models: ``german``, ``chinese``, ``sncf`` (random spectra), ``roughness_file``
  (random, from measured band levels), ``dipped_joint``, ``squat``, ``corrugation``, ``rail_step``.
* **wheel sources** - ``src.kind == "wheel"``; ``src(s)`` is the equivalent irregularity r [m],
  + upward, as a function of that wheel's own travel s = x_w(t) - x_w(0) [m], periodic with
  ``src.period = 2 pi R``; ``src.wheels(n_wheels)`` gives the wheel indices it applies to.
  Models: ``wheel_flat``, ``out_of_round``, ``wheel_roughness`` (a random realisation per wheel:
  ``wheel_profile(src, j)`` is wheel j's r(s)).

For a kernel input r[step, wheel] the caller sums, for each wheel j at x_j(t_i)::

    r[i, j] = sum over track sources T of T(x_j(t_i))
            + sum over wheel sources W with j in W.wheels(n) of W_j(x_j(t_i) - x_j(t_0))

(``W_j = wheel_profile(W, j)``: wheel j's own realisation for a wheel roughness, W itself otherwise)

with the sign convention of docs/model-notes.md §1 (compression delta = z_w - z_r + r);
:func:`.compose.irregularity_matrix` does exactly this for an array of wheel positions.

Schemas are pydantic models in the style of :mod:`metrovib.case.params` (frozen, closed, strict, units
in every description, ``model`` literal); ``build_source(params, wheel_radius=R, x_start=...,
x_end=..., base_dir=..., prefix="irregularity")`` turns one into a source. Wheel sources (and an
abrupt rail step) need the contact's wheel radius R from the caller unless their ``radius`` key is
set. :mod:`.oracles` holds closed-form checks (Jenkins P2, flat lift-off speeds) and
:func:`.resolution.defect_resolution` warns when dt or the element length cannot resolve a source.
"""

from .base import Source, TrackSource, WheelSource, wheel_profile
from .compose import irregularity_matrix
from .build import EXCITATIONS, SCHEMAS, BuildContext, build_source
from .oracles import (jenkins_p2, new_flat_kink_angle, new_flat_liftoff_speed, new_flat_p2,
                      new_flat_velocity_jump, p2_frequency, rounded_flat_liftoff_speed)
from .rail_defects import CorrugationParams, DippedJointParams, RailStepParams, SquatParams
from .resolution import ResolutionWarning, defect_resolution
from .roughness_file import RoughnessFileParams, read_roughness_table, table_psd, table_sample
from .irregularity_spectra import (ChineseParams, GermanParams, SNCFParams, chinese_psd, german_psd, sncf_psd,
                                   spectrum_psd, spectrum_sample, spectrum_variance)
from .wheel_defects import OutOfRoundParams, WheelFlatParams, new_flat_depth, new_flat_drop
from .wheel_roughness import WheelRoughnessParams, WheelRoughnessSource

__all__ = ["Source", "TrackSource", "WheelSource", "irregularity_matrix", "EXCITATIONS", "SCHEMAS", "BuildContext", "build_source",
           "jenkins_p2", "p2_frequency", "rounded_flat_liftoff_speed", "new_flat_kink_angle",
           "new_flat_liftoff_speed", "new_flat_velocity_jump", "new_flat_p2", "DippedJointParams",
           "SquatParams", "CorrugationParams", "RailStepParams", "ResolutionWarning", "defect_resolution",
           "RoughnessFileParams", "read_roughness_table", "table_psd", "table_sample", "GermanParams",
           "ChineseParams", "SNCFParams", "german_psd", "chinese_psd", "sncf_psd", "spectrum_psd",
           "spectrum_sample", "spectrum_variance", "WheelFlatParams", "OutOfRoundParams", "new_flat_depth",
           "new_flat_drop", "wheel_profile", "WheelRoughnessParams", "WheelRoughnessSource"]
