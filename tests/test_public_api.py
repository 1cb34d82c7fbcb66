"""Every public name of release 0.1 is still importable from where users imported it.

``tests/public_api_0_1.json`` lists, for every module of metrovib 0.1 (the command line aside),
the names of its ``__all__``. After the layout by stage (``docs/architecture.md``):

- a module that still exists at its 0.1 path exports each of its 0.1 names without a warning,
  or, for a name that moved to a sibling module, its package does;
- a module that moved (``metrovib.params``, ``metrovib.receptance``, ...) is a deprecated alias:
  importing it warns once with the new place, and every 0.1 name is read through it.
"""

from __future__ import annotations

import importlib
import importlib.util
import json
import sys
import warnings
from pathlib import Path

import pytest

import metrovib
from metrovib._compat import MOVED

OLD = json.loads((Path(__file__).parent / "public_api_0_1.json").read_text())
STILL_THERE = sorted(m for m in OLD if m not in MOVED)
#: names of an engine module that moved to a sibling module (the compiled kernels, not re-exported:
#: a re-export would import the sibling back)
MOVED_NAMES = {("metrovib.engine.kernel", "ensemble_loop"): "metrovib.engine.ensemble_kernel"}


@pytest.mark.parametrize("module", STILL_THERE)
def test_a_module_at_its_0_1_path_exports_its_0_1_names_without_warning(module):
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        mod = importlib.import_module(module)
    parent = importlib.import_module(module.rpartition(".")[0]) if "." in module else mod
    missing = [n for n in OLD[module] if not hasattr(mod, n) and not hasattr(parent, n)
               and not hasattr(importlib.import_module(MOVED_NAMES.get((module, n), module)), n)]
    assert not missing, f"{module}: {missing}"


@pytest.mark.parametrize("module", sorted(m for m in OLD if m in MOVED))
def test_a_moved_module_is_a_deprecated_alias_with_every_0_1_name(module):
    sys.modules.pop(module, None)
    with pytest.warns(DeprecationWarning, match=MOVED[module][0].replace(".", r"\.")):
        mod = importlib.import_module(module)
    missing = [n for n in OLD[module] if not hasattr(mod, n)]
    assert not missing, f"{module}: {missing}"


def test_every_moved_module_was_a_module_of_0_1_and_points_to_modules_that_exist():
    assert set(MOVED) <= set(OLD) | {"metrovib.case_checks"}          # case_checks had no __all__
    for targets in MOVED.values():
        for t in targets:
            assert importlib.util.find_spec(t) is not None, t


def test_the_old_paths_work_as_attributes_and_in_from_imports():
    with pytest.warns(DeprecationWarning):
        sys.modules.pop("metrovib.params", None)
        from metrovib.params import BeamSection, Params, QuarterCarParams, RunParams  # noqa: F401
    from metrovib.case.params import Params as P
    from metrovib.track import BeamSection as B

    assert Params is P and BeamSection is B
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        assert metrovib.receptance.wheel_track_resonance is importlib.import_module(
            "metrovib.assess.resonance").wheel_track_resonance
    with pytest.raises(AttributeError, match="no attribute 'not_a_name'"):
        metrovib.params.not_a_name  # noqa: B018
    with pytest.raises(AttributeError):
        metrovib.not_a_module  # noqa: B018
