"""Model registries: case-file model names -> parameter schemas and builders, with a contract.

A new track, vehicle, contact law, irregularity or propagation model is added by registering
it; the engines never change::

    from metrovib.case.registry import TRACKS
    TRACKS.register("my_track", MyTrackParams, build_my_track)

User models live in the user's own package and are loaded by entry points (group
``metrovib.models``) or by ``[plugins] modules = ["mypkg.models"]`` in a case or sweep file
(:mod:`metrovib.case.plugins`), so the command line, ``--workers N`` processes and Dask workers all
see them. See ``docs/extending.md`` for a worked example.

The contract of every kind
--------------------------
``params``
    A pydantic model class (subclass :class:`metrovib.case.params.Params` to get this for free):
    frozen, unknown keys forbidden, with a field ``model`` whose default is the registered name
    (annotate it ``Literal["my_track"]``). Units belong in every field's description.
``build``
    A callable with the kind's signature below; it must be deterministic (workers rebuild the
    model from the resolved case) and must not keep state between calls.

================ ======================= =====================================================
kind             builder signature       returns (invariants checked on every build)
================ ======================= =====================================================
``track``        ``build(params)``       a :class:`metrovib.track.track_system.TrackSystem`: square
                                         symmetric M, C, K of one size; its ``contact_layer``
                                         is one of its layers
``vehicle``      ``build(params)``       :class:`metrovib.vehicle.quarter_car.VehicleSystem`: square
                                         M, C, K; one DOF per wheel (or prescribed forces);
                                         offsets >= 0
``contact``      ``build(params)``       :class:`metrovib.vehicle.contact.ContactLaw`:
                                         coefficient > 0, exponent >= 1
``irregularity`` ``build(params, ctx)``  a track source ``r(x)``: callable on an array of
                                         positions [m], elevations [m] (+ upward) of the
                                         same shape; or a wheel source (``kind == "wheel"``,
                                         :mod:`metrovib.excitation`); ``ctx`` is an
                                         :class:`~metrovib.excitation.irregularity.IrregularityContext`
``propagation``  ``build(params)``       an object with ``point_receptance(receivers,
                                         freqs)`` -> complex (n_freq, n_receiver) [m/N]
================ ======================= =====================================================

:meth:`Registry.register` checks the schema and the builder's signature when a model is
registered, refuses to replace a registered model unless ``replace=True`` is given, and
:meth:`Registry.build` checks what the builder returns (by its attributes and invariants, so this
module imports no model module).
"""

from __future__ import annotations

import inspect
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from ..errors import CaseError

__all__ = ["Registry", "Entry", "RegistryError", "TRACKS", "VEHICLES", "IRREGULARITIES", "CONTACTS", "PROPAGATION",
           "REGISTRIES", "SECTION_PARSERS", "register_sections", "IrregularityContext"]

_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_\-]*$")


class RegistryError(TypeError):
    """A model was registered against its kind's contract, or its builder broke it."""


@dataclass(frozen=True)
class Entry:
    """One registered model: its name, parameter schema, builder and where it came from."""

    name: str
    params: type
    build: Callable[..., Any]
    builtin: bool = False


class Registry:
    """A mapping from model names to :class:`Entry` objects, for one kind of model.

    Parameters
    ----------
    kind : str
        The case-file section the models belong to (``"track"``, ...).
    n_args : int
        Positional arguments of the builder.
    check : callable, optional
        ``check(name, obj)`` raising :class:`RegistryError` when a built object breaks the kind's
        invariants.
    """

    def __init__(self, kind: str, n_args: int = 1, check: Callable[[str, Any], None] | None = None):
        self.kind = kind
        self.n_args = n_args
        self._check = check
        self._entries: dict[str, Entry] = {}

    def register(self, name: str, params: type, build: Callable[..., Any], *, replace: bool = False,
                 builtin: bool = False) -> None:
        """Register the model ``name`` with its schema and builder.

        Raises
        ------
        RegistryError
            If the name, schema or builder break the contract (module docstring), or ``name`` is
            registered already and ``replace`` is not given.
        """
        if not isinstance(name, str) or not _NAME.match(name):
            raise RegistryError(f"{self.kind} model name {name!r}: use letters, digits, '_' or '-', "
                                f"starting with a letter")
        if name in self._entries and not replace:
            what = "a built-in" if self._entries[name].builtin else "an already registered"
            raise RegistryError(f"{self.kind} model {name!r} is {what} model; pass replace=True to replace it")
        _check_schema(self.kind, name, params)
        _check_builder(self.kind, name, build, self.n_args)
        self._entries[name] = Entry(name, params, build, builtin)

    def unregister(self, name: str) -> None:
        """Remove a user model (built-in models cannot be removed)."""
        entry = self._entries.get(name)
        if entry is not None and entry.builtin:
            raise RegistryError(f"{self.kind} model {name!r} is built in and cannot be removed")
        self._entries.pop(name, None)

    def names(self) -> list[str]:
        """Registered model names, in registration order."""
        return list(self._entries)

    def get(self, name: Any) -> Entry:
        """Return the entry for ``name`` or raise :class:`CaseError` listing the known names.

        An unknown name first loads the installed plugins (entry points ``metrovib.models``).
        """
        if isinstance(name, str) and name not in self._entries:
            from .plugins import load_entry_points

            load_entry_points()
        if not isinstance(name, str) or name not in self._entries:
            allowed = ", ".join(repr(n) for n in self._entries)
            raise CaseError(f"{self.kind}.model: {name!r} is not a known {self.kind} model (user models load "
                            f"through [plugins] modules or the 'metrovib.models' entry points); allowed: {allowed}",
                            key=f"{self.kind}.model")
        return self._entries[name]

    def build(self, params, *args):
        """Build the model of validated ``params`` and check the result against the contract."""
        entry = self.get(params.model)
        obj = entry.build(params, *args)
        if self._check is not None:
            self._check(entry.name, obj)
        return obj

    def __contains__(self, name: str) -> bool:
        return name in self._entries


def _check_schema(kind: str, name: str, params: type) -> None:
    from pydantic import BaseModel

    where = f"{kind} model {name!r}: params"
    if not (isinstance(params, type) and issubclass(params, BaseModel)):
        raise RegistryError(f"{where} must be a pydantic model class (subclass metrovib.case.params.Params)")
    cfg = params.model_config
    if cfg.get("extra") != "forbid" or not cfg.get("frozen"):
        raise RegistryError(f"{where} must be frozen and forbid unknown keys "
                            f"(model_config = ConfigDict(extra='forbid', frozen=True), as metrovib.case.params.Params)")
    field = params.model_fields.get("model")
    if field is None or field.default != name:
        raise RegistryError(f"{where} needs a field model: Literal[{name!r}] = {name!r}")


def _check_builder(kind: str, name: str, build, n_args: int) -> None:
    if not callable(build):
        raise RegistryError(f"{kind} model {name!r}: build must be callable")
    try:
        sig = inspect.signature(build)
    except (TypeError, ValueError):          # builtins without a signature: trust them
        return
    try:
        sig.bind(*range(n_args))
    except TypeError:
        raise RegistryError(f"{kind} model {name!r}: build{sig} must accept {n_args} positional "
                            f"argument(s), see the contract in metrovib.case.registry") from None


# ---------------------------------------------------------------- invariants of the built objects
def _square(name, what, *mats):
    n = mats[0].shape[0]
    for m in mats:
        if m.ndim != 2 or m.shape != (n, n):
            raise RegistryError(f"{name}: {what} matrices must be square and of one size")
    return n


def _missing(obj, names) -> list:
    return [n for n in names if not hasattr(obj, n)]


def _check_track(name, tr) -> None:
    miss = _missing(tr, ("M", "C", "K", "layers", "contact_layer", "interpolation", "contact_mesh", "parts"))
    if miss:
        raise RegistryError(f"track model {name!r}: build returned {type(tr).__name__} without {', '.join(miss)}; "
                            f"return a metrovib.track.track_system.TrackSystem")
    _square(f"track model {name!r}", "M, C, K", tr.M, tr.C, tr.K)
    if abs(tr.K - tr.K.T).max() > 1e-9 * abs(tr.K).max() or abs(tr.M - tr.M.T).max() > 1e-9 * abs(tr.M).max():
        raise RegistryError(f"track model {name!r}: M and K must be symmetric")
    if tr.contact_layer not in tr.layers:
        raise RegistryError(f"track model {name!r}: contact_layer {tr.contact_layer!r} is not one of {tr.layers}")


def _check_vehicle(name, veh) -> None:
    import numpy as np

    miss = _missing(veh, ("M", "C", "K", "gravity_mass", "wheel_dofs", "wheel_offsets", "dof_names",
                          "prescribed_force"))
    if miss:
        raise RegistryError(f"vehicle model {name!r}: build returned {type(veh).__name__} without {', '.join(miss)}; "
                            f"return a metrovib.vehicle.quarter_car.VehicleSystem")
    n = _square(f"vehicle model {name!r}", "M, C, K", veh.M, veh.C, veh.K) if veh.M.size else 0
    nw = veh.wheel_offsets.size
    if nw < 1 or np.any(veh.wheel_offsets < 0):
        raise RegistryError(f"vehicle model {name!r}: needs >= 1 wheel with offsets >= 0")
    if veh.prescribed_force is None and (veh.wheel_dofs.shape != (nw,) or np.any(veh.wheel_dofs >= n)
                                         or np.any(veh.wheel_dofs < 0)):
        raise RegistryError(f"vehicle model {name!r}: wheel_dofs must give one vehicle DOF per wheel")


def _check_contact(name, law) -> None:
    import numpy as np

    miss = _missing(law, ("coefficient", "exponent", "force", "stiffness", "compression", "per_wheel"))
    if miss:
        raise RegistryError(f"contact model {name!r}: build returned {type(law).__name__} without {', '.join(miss)}; "
                            f"return a metrovib.vehicle.contact.ContactLaw")
    if not (np.all(np.asarray(law.coefficient) > 0) and np.all(np.asarray(law.exponent) >= 1)):
        raise RegistryError(f"contact model {name!r}: needs coefficient > 0 and exponent >= 1")


def _check_profile(name, profile) -> None:
    if not callable(profile):
        raise RegistryError(f"irregularity model {name!r}: build must return a callable profile r(x)")
    if getattr(profile, "kind", "track") == "wheel" and not callable(getattr(profile, "wheels", None)):
        raise RegistryError(f"irregularity model {name!r}: a wheel source needs wheels(n_wheels)")


def _check_propagation(name, model) -> None:
    if not callable(getattr(model, "point_receptance", None)):
        raise RegistryError(f"propagation model {name!r}: build must return an object with point_receptance()")


TRACKS = Registry("track", 1, _check_track)
VEHICLES = Registry("vehicle", 1, _check_vehicle)
CONTACTS = Registry("contact", 1, _check_contact)
IRREGULARITIES = Registry("irregularity", 2, _check_profile)
PROPAGATION = Registry("propagation", 1, _check_propagation)

#: every registry by kind
REGISTRIES = {r.kind: r for r in (TRACKS, VEHICLES, CONTACTS, IRREGULARITIES, PROPAGATION)}

#: case sections owned by a later stage: group name -> (section names, parse); the case reads them
#: through this table, so :mod:`metrovib.case` imports no later stage (:func:`register_sections`)
SECTION_PARSERS: dict[str, tuple[tuple[str, ...], Callable]] = {}


def register_sections(group: str, sections, parse: Callable) -> None:
    """Let a later stage validate case sections of its own.

    Parameters
    ----------
    group : str
        Name of the group, the :class:`~metrovib.case.config.Case` attribute it fills (``"ground"``).
    sections : sequence of str
        The top-level case sections the group owns (``tunnel``, ``soil``, ...).
    parse : callable
        ``parse(data, errors, format_errors) -> spec or None``: validates the sections of the raw
        case ``data`` (a mapping), appends one message per problem to ``errors`` and returns the
        validated spec (None when the case has none of the sections). ``format_errors(exc, schema,
        prefix)`` turns a pydantic error into the case's messages.
    """
    SECTION_PARSERS[group] = (tuple(sections), parse)


@dataclass(frozen=True)
class IrregularityContext:
    """What an irregularity builder may need besides its own parameters (its ``ctx`` argument).

    Attributes
    ----------
    x_start : float or None
        Leading wheel's position at t = 0 [m] (start of the fade-in); None: no fade-in.
    x_end : float or None
        Leading wheel's last position [m] (detrending range), None if not known.
    base_dir : pathlib.Path
        Folder that file names in the case are relative to.
    wheel_radius : float or None
        Nominal wheel radius of the case's contact [m] (wheel defects, abrupt steps), if known.
    key : str
        Dotted case key of the source (``irregularity`` or ``irregularity[i]``), for messages.
    """

    x_start: float | None
    x_end: float | None = None
    base_dir: Path = Path(".")
    wheel_radius: float | None = None
    key: str = "irregularity"
