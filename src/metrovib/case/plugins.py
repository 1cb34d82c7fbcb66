"""User models from other packages: entry points and the ``[plugins]`` table of case and sweep files.

A user package registers its models when it is imported (``TRACKS.register(...)`` at module
level, see :mod:`metrovib.case.registry`). metrovib imports it

- through the entry-point group ``metrovib.models`` of an installed distribution (each entry
  point names a module, or a callable that registers the models and is called once), loaded the
  first time a model name is not found; or
- through ``[plugins] modules = ["mypkg.models"]`` in a case or sweep file, imported before the
  case is validated. The resolved case keeps the list, so every process that rebuilds the case
  from its TOML (``--workers N`` processes, Dask workers) imports the same modules.
"""

from __future__ import annotations

import importlib
import logging
from importlib.metadata import entry_points

from ..errors import CaseError

__all__ = ["ENTRY_POINT_GROUP", "load_entry_points", "load_modules"]

ENTRY_POINT_GROUP = "metrovib.models"

log = logging.getLogger(__name__)
_entry_points_loaded = False


def load_entry_points(force: bool = False) -> list[str]:
    """Import every ``metrovib.models`` entry point once (again with ``force``); returns their names.

    Raises
    ------
    CaseError
        If an entry point cannot be loaded (its name and the error are given).
    """
    global _entry_points_loaded
    if _entry_points_loaded and not force:
        return []
    _entry_points_loaded = True
    names = []
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        try:
            obj = ep.load()
            if callable(obj):
                obj()
        except CaseError:
            raise
        except Exception as exc:       # a broken plugin: say which one and why
            raise CaseError(f"plugins: the entry point {ep.name!r} ({ep.value}) of group "
                            f"{ENTRY_POINT_GROUP!r} failed to load: {type(exc).__name__}: {exc}") from exc
        names.append(ep.name)
        log.debug("loaded metrovib plugin %s (%s)", ep.name, ep.value)
    return names


def load_modules(modules, key: str = "plugins.modules") -> None:
    """Import the user modules ``modules`` (dotted names) so that they register their models.

    Raises
    ------
    CaseError
        Naming ``key`` and the module that could not be imported.
    """
    if isinstance(modules, str) or not all(isinstance(m, str) and m for m in modules):
        raise CaseError(f"{key}: must be a list of module names, e.g. [\"mypkg.models\"] (got {modules!r})", key=key)
    for i, name in enumerate(modules):
        try:
            importlib.import_module(name)
        except CaseError:
            raise
        except Exception as exc:
            raise CaseError(f"{key}[{i}]: module {name!r} could not be imported ({type(exc).__name__}: {exc}); "
                            f"allowed: an importable module on the Python path that registers metrovib models",
                            key=f"{key}[{i}]") from exc
