"""Case files: read TOML, validate every section, check the case as a whole, write it back.

Validation happens here, at the boundary: a bad case raises one :class:`CaseError` listing every
problem as ``dotted.key: what is wrong (what is allowed)``. Nothing downstream sees raw dicts.
"""

from __future__ import annotations

import copy
import hashlib
import re
import tomllib
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import tomli_w
from pydantic import BaseModel, ValidationError

from ..errors import CaseError, key_text
from .cross_checks import cross_section_errors, source_keys_of
from .params import AssessmentParams, OutputParams, RunParams
from .registry import CONTACTS, IRREGULARITIES, SECTION_PARSERS, TRACKS, VEHICLES

__all__ = ["Case", "load_case", "case_from_dict", "case_key", "SECTIONS"]

SECTIONS = ("name", "plugins", "track", "vehicle", "contact", "irregularity", "run", "output", "assessment",
            "tunnel", "soil", "receivers", "propagation", "criteria")
_MODEL_SECTIONS = ("track", "vehicle", "contact", "irregularity", "run", "output", "assessment")
_DEFAULTS = {"contact": {"model": "hertz", "wheel_radius": 0.43}, "irregularity": {"model": "none"},
             "output": {}, "assessment": {}}


@dataclass(frozen=True)
class Case:
    """A validated case: one frozen parameter object per section, plus where it came from.

    Attributes
    ----------
    name : str
        Label copied into results.
    track, vehicle, contact, irregularity, run, output : pydantic models
        Validated parameters (see :mod:`metrovib.case.params`).
    base_dir : pathlib.Path
        Directory that relative paths in the case (profile files) are resolved against.
    plugins : tuple of str
        User modules imported before validation (``[plugins] modules``, :mod:`metrovib.case.plugins`).
    ground : GroundSpec or None
        ``[tunnel]``, ``[soil]``, ``[[receivers]]``, ``[propagation]`` (:mod:`metrovib.propagation.ground_keys`);
        None when the case has none of them.
    more_irregularities : tuple of pydantic models
        Further excitation sources of a ``[[irregularity]]`` list (the first is ``irregularity``);
        every wheel sees the sum of all (:attr:`irregularities`).
    assessment : AssessmentParams
        ``[assessment]``: the band ranges of the levels compared with criteria.
    """

    name: str
    track: Any
    vehicle: Any
    contact: Any
    irregularity: Any
    run: RunParams
    output: OutputParams
    base_dir: Path = field(default=Path("."), compare=False)
    plugins: tuple = ()
    ground: Any = None
    more_irregularities: tuple = ()
    assessment: AssessmentParams = AssessmentParams()

    @property
    def irregularities(self) -> tuple:
        """Every excitation source, the primary one (``irregularity``) first."""
        return (self.irregularity,) + tuple(self.more_irregularities)

    def to_dict(self) -> dict:
        """The fully resolved case (defaults filled in) as plain data (``plugins`` only if any;
        ``irregularity`` a table for one source, a list of tables for several)."""
        out = {"name": self.name}
        if self.plugins:
            out["plugins"] = {"modules": list(self.plugins)}
        for s in _MODEL_SECTIONS:
            out[s] = getattr(self, s).model_dump(mode="json", exclude_none=True)
        if self.ground is not None:
            out.update(self.ground.to_dict())
        if self.more_irregularities:
            out["irregularity"] = [p.model_dump(mode="json", exclude_none=True) for p in self.irregularities]
        return out

    def to_toml(self) -> str:
        """The fully resolved case as TOML text (round-trips through :func:`case_from_dict`)."""
        return tomli_w.dumps(self.to_dict())

    def updated(self, changes: Mapping[str, Any]) -> "Case":
        """A new, re-validated case with dotted keys replaced, e.g. ``{"run.speed": 20.0}``."""
        data = self.to_dict()
        for key, value in changes.items():
            if key.endswith(".preset"):          # a new preset replaces the whole table it names
                set_dotted(data, key.rsplit(".", 1)[0], {})
            set_dotted(data, key, value)
        return case_from_dict(data, self.base_dir)


def case_key(case: Case, ignore=("name",)) -> str:
    """Identity of a case: the first 20 hex digits of SHA-256 of its resolved TOML without ``ignore``.

    ``ignore`` lists dotted keys left out of the identity (default the name: a label, two cases
    that differ only in it are the same run). Sweeps key their stored cases by it and group the
    seeds of one case into ensembles by ``ignore=("name", "irregularity.seed")``. A profile file
    is identified by its path, not its content.
    """
    data = case.to_dict()
    for key in ignore:
        *parents, last = key.split(".")
        node = data
        for p in parents:
            node = node.get(p, {})
        if isinstance(node, dict):
            node.pop(last, None)
    return hashlib.sha256(tomli_w.dumps(data).encode("utf-8")).hexdigest()[:20]


def set_dotted(data: dict, key: str, value: Any) -> None:
    """Set ``data["a"]["b"] = value`` for ``key = "a.b"``, creating tables as needed.

    A list of tables is indexed as ``irregularity[1].seed``; a key without an index into a list
    (``irregularity.seed``) addresses its first table (the primary source).
    """
    parts = [p for p in re.split(r"\.|(\[\d+\])", key) if p]
    node = data
    for i, p in enumerate(parts):
        last = i == len(parts) - 1
        if p.startswith("["):
            k = int(p[1:-1])
            if not isinstance(node, list) or k >= len(node):
                raise CaseError(f"{key}: {p} does not exist", key=key)
            if last:
                node[k] = value
                return
            node = node[k]
            continue
        if isinstance(node, list):                  # a key into a list: its first table
            node = node[0]
        if last:
            node[p] = value
            return
        nxt = node.get(p, {})
        if not isinstance(nxt, (dict, list)):
            raise CaseError(f"{key}: {p!r} is a value, not a table", key=key)
        node = node.setdefault(p, nxt)


def load_case(path) -> Case:
    """Read and validate a case file (TOML).

    Parameters
    ----------
    path : str or pathlib.Path
        The case file; relative paths inside it are resolved against its directory.

    Raises
    ------
    CaseError
        If the file cannot be read or any key is missing, unknown, of the wrong type or value.
    """
    path = Path(path)
    return case_from_dict(read_toml(path, "case file"), path.parent)


def read_toml(path, what: str) -> dict:
    """Parse a TOML file, or raise :class:`CaseError` saying that ``what`` is missing or invalid."""
    path = Path(path)
    if not path.is_file():
        raise CaseError(f"{what} {str(path)!r} does not exist", key=str(path))
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise CaseError(f"{path.name}: not valid TOML ({exc})", key=path.name) from None


def case_from_dict(data: Mapping[str, Any], base_dir=".") -> Case:
    """Validate a case given as nested dicts (the parsed TOML).

    Parameters
    ----------
    data : mapping
        The case's sections and keys as in a case file (docs/case-format.md): ``name``,
        ``plugins``, ``track``, ``vehicle``, ``contact``, ``irregularity``, ``run``, ``output``;
        values in SI units. Missing ``contact``, ``irregularity`` and ``output`` take defaults.
    base_dir : str or pathlib.Path
        Directory that relative paths in the case (profile files) are resolved against.

    Returns
    -------
    Case

    Raises
    ------
    CaseError
        If any section or key is missing, unknown, of the wrong type or value, or the sections
        are inconsistent (e.g. a probe off the track, a run beyond the track end).
    """
    data = copy.deepcopy(dict(data))
    errors: list[str] = []
    unknown = [k for k in data if k not in SECTIONS]
    if unknown:
        errors += [f"{key_text(k)}: unknown section or key; allowed: {', '.join(SECTIONS)}" for k in unknown]
    for s, d in _DEFAULTS.items():
        data.setdefault(s, dict(d))
    name = data.get("name", "")
    if not isinstance(name, str):
        errors.append(f"name: must be a string (got {name!r})")
    plugins = _load_plugins(data.get("plugins"), errors)
    # --- presets (metrovib.case.presets): expand `preset = "name"` + override keys in [vehicle] ---
    if "vehicle" in data:
        from .presets import apply_presets
        try:
            data["vehicle"] = apply_presets(data["vehicle"])
        except CaseError as exc:
            errors.extend(exc.messages)
    if "track" in data:
        from .presets import apply_track_presets
        try:
            data["track"] = apply_track_presets(data["track"])
        except CaseError as exc:
            errors.extend(exc.messages)
    # --- end presets ---
    sections = {}
    for s, registry in (("track", TRACKS), ("vehicle", VEHICLES), ("contact", CONTACTS)):
        sections[s] = _validate_model_section(s, data.get(s), registry, errors)
    sources = _validate_sources(data.get("irregularity"), errors)
    sections["irregularity"] = sources[0] if sources else None
    sections["more_irregularities"] = tuple(sources[1:])
    sections["run"] = _validate(RunParams, data.get("run"), "run", errors)
    sections["output"] = _validate(OutputParams, data.get("output"), "output", errors)
    sections["assessment"] = _validate(AssessmentParams, data.get("assessment"), "assessment", errors)
    ground = _owned_sections("ground", data, errors)
    errors += cross_section_errors(sections["track"], sections["vehicle"], sections["contact"], sources,
                                   sections["run"], sections["output"], Path(base_dir))
    if errors:
        raise CaseError(errors, key=errors[0].split(":")[0])
    return Case(name=name, base_dir=Path(base_dir), plugins=plugins, ground=ground, **sections)


def _owned_sections(group: str, data, errors: list):
    """The spec of the sections a later stage owns (:data:`metrovib.case.registry.SECTION_PARSERS`)."""
    sections, parse = SECTION_PARSERS[group]
    return parse(data, errors, _format_errors)


def _load_plugins(raw, errors) -> tuple:
    """Import the ``[plugins] modules`` of a case; returns their names (problems into ``errors``)."""
    from .plugins import load_modules

    if raw is None:
        return ()
    if not isinstance(raw, dict) or set(raw) - {"modules"}:
        errors.append(f"plugins: must be a table with the one key 'modules' (got {raw!r})")
        return ()
    modules = raw.get("modules", [])
    try:
        load_modules(modules)
    except CaseError as exc:
        errors.extend(exc.messages)
        return ()
    return tuple(modules)


def _validate_sources(raw, errors) -> list:
    """``[irregularity]`` (one source) or ``[[irregularity]]`` (a list): validated parameters."""
    if not isinstance(raw, list):
        return [_validate_model_section("irregularity", raw, IRREGULARITIES, errors)]
    if not raw:
        errors.append("irregularity: an empty list; give one or more [[irregularity]] tables")
        return [None]
    return [_validate_model_section(f"irregularity[{i}]", item, IRREGULARITIES, errors) for i, item in enumerate(raw)]


def _validate_model_section(section, raw, registry, errors):
    if raw is None:
        errors.append(f"{section}: required section missing")
        return None
    if not isinstance(raw, dict):
        errors.append(f"{section}: must be a table (got {raw!r})")
        return None
    if "model" not in raw:
        errors.append(f"{section}.model: required key missing; allowed: "
                      + ", ".join(repr(n) for n in registry.names()))
        return None
    try:
        entry = registry.get(raw["model"])
    except CaseError as exc:
        errors.extend(exc.messages)
        return None
    return _validate(entry.params, raw, section, errors)


def _validate(schema, raw, prefix, errors):
    if raw is None:
        errors.append(f"{prefix}: required section missing")
        return None
    if not isinstance(raw, dict):
        errors.append(f"{prefix}: must be a table (got {raw!r})")
        return None
    try:
        return schema.model_validate(raw)
    except ValidationError as exc:
        errors.extend(_format_errors(exc, schema, prefix))
        return None


def _format_errors(exc: ValidationError, schema, prefix) -> list[str]:
    out = []
    for err in exc.errors(include_url=False):
        loc = list(err["loc"])
        msg = err["msg"].removeprefix("Value error, ")
        if msg.startswith("@"):                      # a model validator naming its key
            field, msg = msg[1:].split(":", 1)
            loc, msg = loc + [field], msg.strip()
        key = _dotted([prefix] + loc)
        kind = err["type"]
        if kind == "extra_forbidden":
            allowed = _allowed_keys(schema, err["loc"][:-1])
            out.append(f"{key}: unknown key; allowed: {', '.join(allowed)}")
        elif kind == "missing":
            out.append(f"{key}: required key missing")
        else:
            got = err.get("input")
            shown = "" if isinstance(got, dict) else f" (got {got!r})"
            out.append(f"{key}: {msg}{shown}")
    return out


def _dotted(parts) -> str:
    """``["output", "probes", 0, "x"]`` -> ``"output.probes[0].x"``."""
    out = ""
    for p in parts:
        p = p if isinstance(p, int) else key_text(p)
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else p)
    return out


def _allowed_keys(schema, loc) -> list[str]:
    """Field names of the (nested) schema at ``loc``; union members are picked by their tag."""
    models = [schema]
    for part in loc:
        if isinstance(part, int) or not models:
            continue
        tagged = [m for m in models if _tag(m) == part]
        if tagged:                               # pydantic puts a union member's tag in the path
            models = tagged
            continue
        nxt = []
        for m in models:
            fld = m.model_fields.get(part)
            if fld is not None:
                nxt.extend(_models_of(fld.annotation))
        models = nxt
    return list(models[0].model_fields) if len(models) == 1 else []


def _tag(model):
    fld = model.model_fields.get("model")
    return fld.default if fld is not None else None


def _models_of(annotation) -> list:
    """The pydantic models inside an annotation (Optional, list, unions)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    out = []
    for arg in typing.get_args(annotation):
        out.extend(_models_of(arg))
    return out


def check_consistency(case: Case) -> None:
    """Checks that involve several sections (ranges inside the track, probes, profile cover) of a
    validated case; raises one :class:`CaseError` listing every problem
    (:func:`metrovib.case.cross_checks.cross_section_errors`)."""
    errors = cross_section_errors(case.track, case.vehicle, case.contact, case.irregularities, case.run,
                                  case.output, case.base_dir)
    if errors:
        raise CaseError(errors, key=errors[0].split(":")[0])


def source_keys(case: Case) -> list[str]:
    """The dotted case key of every excitation source (``irregularity`` or ``irregularity[i]``)."""
    return source_keys_of(len(case.irregularities))
