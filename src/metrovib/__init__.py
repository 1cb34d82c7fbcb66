"""metrovib: metro train-induced vibration from vehicle-track interaction, solved in time by FE.

Public API::

    case = metrovib.load_case("examples/paper_40ms.toml")
    result = metrovib.simulate(case)
    result.save("out.nc")
    ds = result.to_xarray()

The package is laid out by stage of the chain (``docs/architecture.md``): :mod:`.case` →
:mod:`.track`, :mod:`.vehicle`, :mod:`.excitation` → :mod:`.engine`, :mod:`.model` →
:mod:`.results` → :mod:`.assess` → :mod:`.propagation` (with :mod:`.ground`, :mod:`.halfspace`)
→ the drivers (:mod:`.simulate`, :mod:`.ensemble`, :mod:`.dt_study`) → :mod:`.sweep` →
:mod:`.report` → :mod:`.cli`; :mod:`.fem` and :mod:`.errors` underlie them all.
"""

from ._version import __version__

# the built-in models and case sections register themselves when their modules are imported
from .excitation import irregularity, roughness  # noqa: E402,F401  (FRA, profile; measured roughness)
from .track import forms  # noqa: E402,F401  (slab3, beam, floating_slab, ballasted)
from .vehicle import contact, full_car, quarter_car  # noqa: E402,F401  (contact laws; vehicles and trains)
from . import excitation  # noqa: E402,F401  (the spectra, measured roughness and defects)
from .propagation import ground_keys  # noqa: E402,F401  ([tunnel], [soil], [[receivers]], [propagation]; pip)
from .case.config import Case, case_from_dict, load_case  # noqa: E402
from .errors import CaseError, SimulationError  # noqa: E402
from .model.builder import build_model  # noqa: E402
from .case.registry import CONTACTS, IRREGULARITIES, TRACKS, VEHICLES  # noqa: E402
from .results.result import Result, open_result  # noqa: E402
from .simulate import simulate  # noqa: E402
from .ensemble import simulate_ensemble  # noqa: E402
from . import _compat  # noqa: E402,F401  (the module paths of release 0.1, deprecated)

__all__ = ["Case", "CaseError", "SimulationError", "Result", "load_case", "case_from_dict",
           "simulate", "simulate_ensemble", "build_model", "open_result", "TRACKS", "VEHICLES", "CONTACTS",
           "IRREGULARITIES", "__version__"]


def __getattr__(name: str):
    """``metrovib.params`` and the other module paths of release 0.1 (deprecated, :mod:`._compat`)."""
    mod = _compat.old_module(name)
    if mod is None:
        raise AttributeError(f"module 'metrovib' has no attribute {name!r}")
    return mod
