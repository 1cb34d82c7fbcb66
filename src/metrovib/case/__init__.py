"""The case: what a user writes (TOML) and what every later stage reads, validated once.

:mod:`~metrovib.case.config`
    :class:`Case`, :func:`load_case`, :func:`case_from_dict`: reading, validating and writing a case.
:mod:`~metrovib.case.params`
    the base of every schema (:class:`Params`), the constrained number types, ``[run]`` and ``[output]``.
:mod:`~metrovib.case.registry`
    the model registries (tracks, vehicles, contact laws, irregularities, propagation models) and
    the case sections owned by later stages.
:mod:`~metrovib.case.cross_checks`
    checks that involve several sections (run range on the track, probes, profile cover).
:mod:`~metrovib.case.presets`
    named vehicle and track parameter sets (``preset = "..."``), with their sources.
:mod:`~metrovib.case.plugins`
    user model packages (entry points, ``[plugins] modules``).

The case stage imports nothing of the later stages: the models and the ground sections reach it
through the registries, which the stages fill when :mod:`metrovib` is imported.
"""

from .config import Case, case_from_dict, case_key, load_case
from .params import Finite, NonNegative, OutputParams, Params, Positive, ProbeParams, RunParams
from .registry import CONTACTS, IRREGULARITIES, PROPAGATION, REGISTRIES, TRACKS, VEHICLES

__all__ = ["Case", "load_case", "case_from_dict", "case_key", "Params", "Positive", "NonNegative", "Finite",
           "RunParams", "OutputParams", "ProbeParams", "TRACKS", "VEHICLES", "CONTACTS", "IRREGULARITIES",
           "PROPAGATION", "REGISTRIES"]
