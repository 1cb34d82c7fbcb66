"""The table of every case-file key, generated from the registered schemas.

``python -m metrovib.report.key_table`` prints it (Markdown); ``docs/case-format.md`` carries a copy and a
test checks that it lists every key, so the documentation cannot drift from the code.
"""

from __future__ import annotations

from pydantic import BaseModel

from ..case.params import AssessmentParams, NewmarkParams, OutputParams, ProbeParams, RunParams
from ..case.registry import CONTACTS, IRREGULARITIES, TRACKS, VEHICLES
from ..track.track_params import (AbsorbingParams, BallastSection, BeamSection, DiscreteSupport, MassSection,
                                  Rayleigh, SlabSection, SpringDashpot, SpringOverride, TrackSection)

__all__ = ["key_rows", "keys_table"]


def _default(field) -> str:
    if field.is_required():
        return "required"
    if field.default_factory is not None:
        return repr(field.default_factory())
    return "(table)" if isinstance(field.default, BaseModel) else repr(field.default)


def key_rows(schema, prefix: str) -> list[tuple[str, str, str]]:
    """(dotted key, default, description) of every field of ``schema`` except ``model``."""
    return [(f"{prefix}{name}", _default(f), f.description or "")
            for name, f in schema.model_fields.items() if name != "model"]


def _sections():
    from ..vehicle import full_car as vehicles_full  # noqa: F401  (registers full_car and train)

    for registry, section in ((TRACKS, "track"), (VEHICLES, "vehicle"), (CONTACTS, "contact"),
                              (IRREGULARITIES, "irregularity")):
        for name in registry.names():
            schema = registry.get(name).params
            title = (schema.__doc__ or "").strip().splitlines()[0]
            yield f'`{section}.model = "{name}"`', title, key_rows(schema, f"{section}.")
    yield "`[run]`", "", key_rows(RunParams, "run.") + key_rows(NewmarkParams, "run.newmark.")
    yield "`[output]`", "", key_rows(OutputParams, "output.") + key_rows(ProbeParams, "output.probes[].")
    yield "`[assessment]`", (AssessmentParams.__doc__ or "").strip().splitlines()[0], \
        key_rows(AssessmentParams, "assessment.")
    train_car = getattr(vehicles_full, "TrainCarParams", None)
    if train_car is not None:
        yield "`vehicle.cars[]` (train entries)", "", key_rows(train_car, "vehicle.cars[].")
    from ..ground.ground_params import SoilParams, TunnelParams
    from ..propagation.ground_keys import PropagationParams, ReceiverParams

    yield "`[tunnel]`", (TunnelParams.__doc__ or "").strip().splitlines()[0], key_rows(TunnelParams, "tunnel.")
    yield "`[soil]`", (SoilParams.__doc__ or "").strip().splitlines()[0], key_rows(SoilParams, "soil.")
    yield "`[[receivers]]`", (ReceiverParams.__doc__ or "").strip().splitlines()[0], \
        key_rows(ReceiverParams, "receivers[].")
    yield "`[propagation]`", (PropagationParams.__doc__ or "").strip().splitlines()[0], \
        key_rows(PropagationParams, "propagation.")
    from ..assess.criteria import CriterionParams

    yield "`[[criteria]]`", (CriterionParams.__doc__ or "").strip().splitlines()[0], \
        key_rows(CriterionParams, "criteria[].")
    from ..propagation.ground_keys import RoomParams

    yield "`receivers[].room`", (RoomParams.__doc__ or "").strip().splitlines()[0], \
        key_rows(RoomParams, "receivers[].room.")
    yield "sub-tables", "beam layers, springs and damping", (
        key_rows(BeamSection, "<beam>.") + key_rows(SpringDashpot, "<spring>.") + key_rows(Rayleigh, "track.rayleigh."))
    yield "track-form sub-tables", "discrete supports, slabs, masses, ballast, sections, absorbing ends", (
        key_rows(DiscreteSupport, "<support>.") + key_rows(SlabSection, "track.slab.")
        + key_rows(MassSection, "track.sleeper.") + key_rows(BallastSection, "track.ballast.")
        + key_rows(TrackSection, "track.sections[].") + key_rows(SpringOverride, "track.sections[].<layer>.")
        + key_rows(AbsorbingParams, "track.absorbing."))


def keys_table() -> str:
    """Markdown table of every case key, section by section."""
    lines = ["| key | default | meaning |", "|---|---|---|"]
    for head, title, rows in _sections():
        lines.append(f"| **{head}** | | {title} |")
        lines += [f"| `{k}` | {d} | {m} |" for k, d, m in rows]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":  # pragma: no cover
    print(keys_table(), end="")
