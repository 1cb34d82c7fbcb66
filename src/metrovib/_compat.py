"""The module paths of metrovib 0.1, kept importable for one release with a DeprecationWarning.

Release 0.2 grouped the package by stage of the chain (``docs/architecture.md``): ``metrovib.params``
became :mod:`metrovib.case.params` (the base types and ``[run]``/``[output]``) with the model
schemas beside their models, ``metrovib.receptance`` became :mod:`metrovib.assess.receptance`
and :mod:`metrovib.assess.resonance`, and so on (:data:`MOVED`). Importing an old path gives a
module that looks every name up in its new home(s) and warns once; nothing else changes.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import types
import warnings

__all__ = ["MOVED"]

#: old module -> the module(s) its names live in now (looked up in this order)
MOVED = {
    "metrovib.config": ("metrovib.case.config",),
    "metrovib.params": ("metrovib.case.params", "metrovib.track.track_params", "metrovib.vehicle.vehicle_params",
                        "metrovib.excitation.irregularity_params"),
    "metrovib.registry": ("metrovib.case.registry",),
    "metrovib.plugins": ("metrovib.case.plugins",),
    "metrovib.case_checks": ("metrovib.case.cross_checks",),
    "metrovib.presets": ("metrovib.case.presets",),
    "metrovib.schema_doc": ("metrovib.report.key_table",),
    "metrovib.beam": ("metrovib.fem.elements",),
    "metrovib.track_forms": ("metrovib.track.forms",),
    "metrovib.track_checks": ("metrovib.track.mesh_checks",),
    "metrovib.receptance": ("metrovib.assess.receptance", "metrovib.assess.resonance"),
    "metrovib.vehicles_full": ("metrovib.vehicle.full_car",),
    "metrovib.contact": ("metrovib.vehicle.contact",),
    "metrovib.irregularity": ("metrovib.excitation.irregularity",),
    "metrovib.roughness": ("metrovib.excitation.roughness",),
    "metrovib.excitation.spectra": ("metrovib.excitation.irregularity_spectra",),
    "metrovib.static": ("metrovib.model.static",),
    "metrovib.observers": ("metrovib.model.observers",),
    "metrovib.diagnosis": ("metrovib.model.diagnosis",),
    "metrovib.result_files": ("metrovib.results.writers",),
    "metrovib.result_format": ("metrovib.results.result_format",),
    "metrovib.safeio": ("metrovib.results.safe_output",),
    "metrovib.receivers": ("metrovib.propagation.ground_keys",),
    "metrovib.receiver_levels": ("metrovib.propagation.receiver_metrics",),
    "metrovib.propagation_checks": ("metrovib.propagation.resolution_checks",),
    "metrovib.ground.receivers": ("metrovib.ground.receiver_groups",),
    "metrovib.ground.params": ("metrovib.ground.ground_params",),
    "metrovib.ground.presets": ("metrovib.ground.soil_presets",),
    "metrovib.ground.quadrature": ("metrovib.ground.wavenumber_quadrature",),
    "metrovib.halfspace.params": ("metrovib.halfspace.layered_params",),
    "metrovib.halfspace.quadrature": ("metrovib.halfspace.adaptive_quadrature",),
    "metrovib.report.receivers": ("metrovib.report.receiver_section",),
}


class _MovedModule(types.ModuleType):
    """An old module path: every attribute is read from the module(s) it moved to."""

    def __init__(self, name: str, targets: tuple[str, ...]):
        super().__init__(name, f"Deprecated alias of {', '.join(targets)} (metrovib 0.1 layout).")
        self.__dict__["_targets"] = targets

    def _modules(self):
        return [importlib.import_module(t) for t in self.__dict__["_targets"]]

    def __getattr__(self, attr: str):
        if attr.startswith("__"):
            raise AttributeError(attr)
        for mod in self._modules():
            if hasattr(mod, attr):
                return getattr(mod, attr)
        raise AttributeError(f"module {self.__name__!r} (now {', '.join(self.__dict__['_targets'])}) has no "
                             f"attribute {attr!r}")

    def __dir__(self):
        return sorted({n for m in self._modules() for n in dir(m)})


class _MovedFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds the old module paths (after the real modules: a path that exists again wins)."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname in MOVED:
            return importlib.util.spec_from_loader(fullname, self)
        return None

    def create_module(self, spec):
        targets = MOVED[spec.name]
        warnings.warn(f"{spec.name} is deprecated since metrovib 0.2 and will be removed in the next release: "
                      f"import from {' / '.join(targets)}", DeprecationWarning, stacklevel=2)
        return _MovedModule(spec.name, targets)

    def exec_module(self, module):
        return None


def old_module(name: str):
    """The alias module of ``metrovib.<name>`` for attribute access on the package, or None."""
    full = f"metrovib.{name}"
    return importlib.import_module(full) if full in MOVED else None


if not any(isinstance(f, _MovedFinder) for f in sys.meta_path):
    sys.meta_path.append(_MovedFinder())
