"""The engines: Newmark time stepping of an assembled model, compiled (numba) and plain (scipy).

The engines take the named records of :mod:`metrovib.engine.records` (the kernel contract) and
never a case, a schema or a registry; nothing here imports pydantic, the configuration, the model
registries or matplotlib (a test walks the imports). Modules:

- :mod:`~metrovib.engine.records`: the kernel contract (NamedTuples) and its invariants;
- :mod:`~metrovib.engine.newmark`: Newmark constants and a plain reference integrator;
- :mod:`~metrovib.engine.banded`: banded storage, factor-once Cholesky, compiled solves/mat-vecs;
- :mod:`~metrovib.engine.contact_solvers`: per-step contact solvers (compiled and reference);
- :mod:`~metrovib.engine.kernel`: the compiled time loops (single run and ensemble);
- :mod:`~metrovib.engine.failure`: why an engine stopped, and the growth test between chunks;
- :mod:`~metrovib.engine.driver`: prepares the records and calls the compiled loops in chunks;
- :mod:`~metrovib.engine.reference`: the scipy reference engine;
- :mod:`~metrovib.engine.floor`: the hardware floor of a step, for benchmarks.
"""

from .driver import EngineFailure, run_compiled, run_compiled_ensemble
from .records import KernelInput, Series
from .reference import run_reference

__all__ = ["EngineFailure", "KernelInput", "Series", "run_compiled", "run_compiled_ensemble", "run_reference"]
