"""From the track run to receivers in the soil: case keys, the force into the tunnel, levels.

:mod:`~metrovib.propagation.ground_keys`
    the case keys ``[tunnel]``, ``[soil]``, ``[[receivers]]``, ``[propagation]`` (one
    :class:`GroundSpec`), and the pipe-in-pipe model registered as ``"pip"``.
:mod:`~metrovib.propagation.invert_force`
    :func:`coupled_invert_force`: the run's blocked invert force corrected for the tunnel's compliance.
:mod:`~metrovib.propagation.chain`
    :func:`propagate`, :func:`with_receivers`, :func:`propagate_dataset`: receiver histories and
    their levels as result variables.
:mod:`~metrovib.propagation.receiver_metrics`
    one-third-octave levels, FTA levels, VLz and building adjustments at the receivers.
:mod:`~metrovib.propagation.resolution_checks`
    warnings of ``metrovib check`` on ``fmax`` and ``freq_step``.

The transfer functions themselves are :mod:`metrovib.ground` (tunnel in a full space or a layered
half-space) and :mod:`metrovib.halfspace` (the layered soil's Green's functions).
"""

from ..ground.cache import default_cache_dir
from .chain import load_ground, propagate, propagate_dataset, with_receivers
from .ground_keys import (GROUND_SECTIONS, RECEIVER_VARIABLES, GroundSpec, PipModel, PipParams, PropagationParams,
                          ReceiverParams, ground_from_dict)
from .invert_force import CoupledForce, coupled_invert_force, track_foot_stiffness
from .receiver_metrics import BAND_RANGE, building_sources, level_bands, receiver_levels, receiver_vlz

__all__ = ["coupled_invert_force", "CoupledForce", "propagate", "receiver_levels", "level_bands",
           "with_receivers", "propagate_dataset", "load_ground", "default_cache_dir", "track_foot_stiffness",
           "GroundSpec", "ReceiverParams", "PropagationParams", "PipParams", "PipModel", "ground_from_dict",
           "GROUND_SECTIONS", "RECEIVER_VARIABLES", "BAND_RANGE", "building_sources", "receiver_vlz"]
