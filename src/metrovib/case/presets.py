"""Named vehicle and track parameter sets with their literature sources.

A case selects one with ``preset = "name"`` in its ``[vehicle]`` table (or in a train's car
entry); any other key in that table overrides the preset's value::

    [vehicle]
    preset = "delhi_metro_car"
    car_body_mass = 45000.0          # override (e.g. a lighter payload)

    [vehicle]                        # a train: whole preset, or cars built from car presets
    model = "train"
    cars = [ { count = 6, preset = "delhi_metro_car" },          # length from the preset
             { count = 1, length = 25.0, car = { preset = "crh3_car", wheelset_mass = 2000.0 } } ]

:func:`apply_presets` expands this before validation (``config.case_from_dict``), so the
resolved case (and every result file) carries all the values, not the preset name. Overrides
merge into nested tables; a list (``cars``) is replaced as a whole. A car entry that uses a car
preset and gives no ``length`` takes the preset's car length.

Every value carries its source and a flag, as in ``docs/reference-values.md`` (RV):
[V] read in the source, [V-code] read in public code, [C] computed, [U] unverified,
[GUESS] no source found: a typical value, flagged.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any, Mapping

from ..errors import CaseError

__all__ = ["Value", "Preset", "PRESETS", "TRACK_PRESETS", "get_preset", "apply_presets", "apply_track_presets",
           "preset_summary"]


@dataclass(frozen=True)
class Value:
    """A preset value and where it comes from (source text with its flag)."""

    value: Any
    source: str


@dataclass(frozen=True)
class Preset:
    """A named vehicle table.

    Attributes
    ----------
    name, model : str
        Preset name and the vehicle model it is a table of.
    description, source : str
        One line each: what it is, where the values come from (short).
    values : dict of str -> Value
        The vehicle keys (without ``model``).
    car_length : Value or None
        Length over couplers [m], used by a train's car entry that gives no ``length``.
    notes : tuple of str
        Data that are not vehicle keys (wheel radius, gauge, ...).
    """

    name: str
    model: str
    description: str
    source: str
    values: dict
    car_length: Value | None = None
    notes: tuple = field(default_factory=tuple)

    def table(self) -> dict:
        """The plain vehicle table ``{"model": ..., key: value, ...}`` (car presets expanded)."""
        out = {"model": self.model}
        out.update({k: copy.deepcopy(v.value) for k, v in self.values.items()})
        return apply_presets(out, f"preset {self.name!r}")


_AVE = "ICE3/Velaro E (AVE S-103), CRH3 platform proxy: TTB-2D TrainProp_AVE_S103, Goicolea 2014 (RV 3.1)"
_CRH3 = {
    "car_body_mass": Value(47800.0, f"{_AVE} [V-code]"),
    "car_body_pitch_inertia": Value(1957888.0, f"{_AVE} [V-code]"),
    "bogie_mass": Value(3500.0, f"{_AVE} [V-code]"),
    "bogie_pitch_inertia": Value(1715.0, f"{_AVE} [V-code]"),
    "wheelset_mass": Value(1800.0, f"{_AVE} [V-code]"),
    "primary_stiffness": Value(1.2e6, f"{_AVE}: 1200 kN/m per axle box [V-code]"),
    "primary_damping": Value(1.0e4, f"{_AVE}: 10 kN s/m per axle box [V-code]"),
    "secondary_stiffness": Value(3.5e5, f"{_AVE}: 350 kN/m per bogie side [V-code]"),
    "secondary_damping": Value(2.0e4, f"{_AVE}: 20 kN s/m per bogie side [V-code]"),
    "bogie_spacing": Value(17.375, f"{_AVE} [V-code]"),
    "wheelbase": Value(2.5, f"{_AVE} [V-code]"),
}

# Delhi Metro: RV 3.3. Only the facts in the first rows are sourced; everything else is a typical
# metro value (flagged). Mass split: design axle load 16 t x 4 axles = 64 t per car at design load.
_DMRC_AXLE = "DMRC design axle load 16 t (fastening tender DT-09, railanalysis.com, RV 3.3) [V]"
_DELHI_CAR = {
    "car_body_mass": Value(50400.0, "64 t (4 x 16 t design axle load) - 2 bogies - 4 wheelsets [C] "
                                    f"from {_DMRC_AXLE}; = ~24 t body + 390 passengers x 68 kg "
                                    "[C, GUESS split]"),
    "car_body_pitch_inertia": Value(1.85e6, "uniform body 50.4 t over ~21 m: m L^2 / 12 [C, GUESS]"),
    "bogie_mass": Value(3800.0, "typical metro motor bogie frame incl. traction motors, without "
                                "wheelsets [GUESS]"),
    "bogie_pitch_inertia": Value(2800.0, "3.8 t over ~3 m: m L^2 / 12 [C, GUESS]"),
    "wheelset_mass": Value(1500.0, "typical metro wheelset, ~860 mm wheels [GUESS]"),
    "primary_stiffness": Value(1.0e6, "typical metro primary spring, per axle box [GUESS]"),
    "primary_damping": Value(1.0e4, "typical metro primary damper, per axle box [GUESS]"),
    "secondary_stiffness": Value(4.0e5, "air suspension (RV 3.3 [V]); typical laden air-spring vertical "
                                        "stiffness per bogie side [GUESS]"),
    "secondary_damping": Value(4.0e4, "typical secondary vertical damper per bogie side [GUESS]"),
    "bogie_spacing": Value(15.0, "typical for a ~22 m metro car [GUESS]"),
    "wheelbase": Value(2.3, "typical metro bogie (FLEXX Metro 3000 on MOVIA, RV 3.3: value unknown) [GUESS]"),
}

PRESETS: dict[str, Preset] = {p.name: p for p in (
    Preset("crh3_car", "full_car", "CRH3 (Siemens Velaro CN) car, ICE3/Velaro E data",
           "ICE3/Velaro E, Goicolea 2014 via TTB-2D [V-code]", _CRH3,
           car_length=Value(25.0, "CRH3C: 200 m train / 8 cars [C] from Wikipedia (RV 3.1) [V]"),
           notes=("mean axle load 15.5 t [C]; CRH3C 447 t / 32 axles = 14.0 t [C, U service mass]",
                  "CRH3 suspension data used by Lei et al. are UNKNOWN: Velaro E values are a proxy [U]",
                  "contact: wheel_radius = 0.46 m (920 mm new wheel) [U]")),
    Preset("crh3_quarter_car", "quarter_car", "CRH3 car reduced to one wheel (docs/model.md §4, as the paper)",
           "crh3_car reduced: M_c/8, M_b/4, M_w/2, k1, k2/2 [C]",
           {"car_body_mass": Value(47800.0 / 8, "crh3_car M_c / 8 [C]"),
            "bogie_mass": Value(3500.0 / 4, "crh3_car M_b / 4 [C]"),
            "wheel_mass": Value(1800.0 / 2, "crh3_car M_w / 2 [C]"),
            "secondary_stiffness": Value(3.5e5 / 2, "crh3_car k2 / 2 [C]"),
            "secondary_damping": Value(2.0e4 / 2, "crh3_car c2 / 2 [C]"),
            "primary_stiffness": Value(1.2e6, "crh3_car k1 [C]"),
            "primary_damping": Value(1.0e4, "crh3_car c1 [C]")},
           car_length=Value(25.0, "as crh3_car [C]"),
           notes=("the paper's quarter car (examples/paper_40ms.toml)",)),
    Preset("delhi_metro_car", "full_car", "Delhi-Metro-type broad-gauge stainless-steel metro car, "
           "16 t design axle load", "DMRC 16 t design axle load [V]; the rest typical metro values [GUESS]",
           _DELHI_CAR,
           car_length=Value(22.42, "Bombardier MOVIA Delhi 4-car set 89.68 m / 4 [C] (RV 3.3 [V]); cab cars "
                                   "are longer"),
           notes=("1676 mm broad gauge, 3.2 m wide stainless-steel cars, air suspension, max 80 km/h "
                  "(Phase I stock, RV 3.3) [V]; the one-rail model does not use the gauge",
                  "RS1/RS2 masses, suspension and bogie geometry are UNKNOWN (RV 3.3): [GUESS] values",
                  "contact: wheel_radius = 0.43 m (860 mm wheel) [GUESS]")),
    Preset("delhi_metro_6car", "train", "Delhi-Metro-type 6-car train of delhi_metro_car",
           "6 identical cars [GUESS: DT/M/T cars differ]; car data as delhi_metro_car",
           {"cars": Value([{"count": 6, "preset": "delhi_metro_car"}],
                          "6-car sets (Phase I 4-car sets extended, RV 3.3) [U]; all cars at design "
                          "load [GUESS]")},
           notes=("train weight 6 x 64 t = 384 t at design load [C]",)),
)}


def get_preset(name: Any, key: str = "vehicle.preset") -> Preset:
    """The preset ``name`` or a :class:`CaseError` listing the known names."""
    if not isinstance(name, str) or name not in PRESETS:
        raise CaseError(f"{key}: {name!r} is not a known preset; allowed: "
                        + ", ".join(repr(n) for n in PRESETS), key=key)
    return PRESETS[name]


def _merge(base: dict, over: Mapping) -> dict:
    out = dict(base)
    for k, v in over.items():
        out[k] = _merge(out[k], v) if isinstance(v, Mapping) and isinstance(out.get(k), dict) else v
    return out


def apply_presets(vehicle: Any, where: str = "vehicle") -> Any:
    """Expand ``preset = "name"`` (plus override keys) in a vehicle table into a full table.

    Also expands car presets inside a train's ``cars`` entries (``preset`` at the entry or inside
    its ``car`` table). Anything that is not a table is returned unchanged (the schema reports it).

    Raises
    ------
    CaseError
        For an unknown preset name or a ``model`` that contradicts the preset's.
    """
    if not isinstance(vehicle, Mapping):
        return vehicle
    out = dict(vehicle)
    if "preset" in out:
        preset = get_preset(out.pop("preset"), f"{where}.preset")
        if "model" in out and out["model"] != preset.model:
            raise CaseError(f"{where}.model: {out['model']!r} contradicts preset {preset.name!r}, a "
                            f"{preset.model!r}; allowed: {preset.model!r} or no model key",
                            key=f"{where}.model")
        out = _merge(preset.table(), out)
    if out.get("model") == "train" and isinstance(out.get("cars"), list):
        out["cars"] = [_expand_entry(e, f"{where}.cars[{i}]") for i, e in enumerate(out["cars"])]
    return out


def _expand_entry(entry: Any, where: str) -> Any:
    if not isinstance(entry, Mapping):
        return entry
    out = dict(entry)
    car = out.get("car", {})
    name = out.pop("preset", None)
    if name is not None:
        if not isinstance(car, Mapping):
            return out
        car = {"preset": name, **car}
    if isinstance(car, Mapping) and "preset" in car:
        preset = get_preset(car["preset"], f"{where}.preset" if name is not None else f"{where}.car.preset")
        if "length" not in out and preset.car_length is not None:
            out["length"] = preset.car_length.value
        out["car"] = apply_presets(car, f"{where}.car")
    return out


def preset_summary(preset: Preset) -> dict:
    """Name, model, wheels per rail, mean axle load [t] and total mass [t] of a preset."""
    from .registry import VEHICLES

    params = VEHICLES.get(preset.model).params.model_validate(preset.table())
    system = VEHICLES.build(params)
    per_rail = system.total_mass
    return {"name": preset.name, "model": preset.model, "wheels": system.n_wheels,
            "axle_load_t": 2 * per_rail / system.n_wheels / 1e3, "mass_t": 2 * per_rail / 1e3,
            "source": preset.source, "description": preset.description}


# --------------------------------------------------------------------------- track presets
# A case selects one with ``preset = "name"`` in [track]; other keys override (tables merge).
# Values per rail (one rail, half the slab), per track-forms-notes.md (TFN) and RV.
_UIC60 = {"E": 2.059e11, "I": 3.217e-5, "mass_per_length": 60.64}
_UIC60_SRC = "UIC60-class rail, RV 4.1 / TFN §2 (Zhai 2004 via TTB-2D) [V-code]"
_FST_SLAB = {"E": 3.5e10, "I": 3.0 * 0.35 ** 3 / 12 / 2, "mass_per_length": 2150.0}
_FST_SLAB_SRC = ("4.3 t/m trackbed, GERB Stuttgart-Ruit (TFN §1) [V], halved per rail [C]; E 35 GPa and a "
                 "3.0 x 0.35 m section for EI [GUESS]")

TRACK_PRESETS: dict[str, Preset] = {p.name: p for p in (
    Preset("fst_steel_spring", "floating_slab",
           "steel-spring floating slab, cast in situ (continuous), f0 = 7.3 Hz with the rail",
           "GERB trackbed mass [V]; Chinese SSFST isolator 6.9 kN/mm, 75 kN s/m [V]; spacing [GUESS]",
           {"element_length": Value(0.3, "2 rail elements per 0.6 m bay (TFN §3) [C]"),
            "rail": Value(_UIC60, _UIC60_SRC),
            "pad": Value({"stiffness": 6.0e7, "damping": 4.77e4, "spacing": 0.6},
                         "RV 4.2 Set A fastener [V]; 0.6 m fastener spacing [V]"),
            "slab": Value(_FST_SLAB, _FST_SLAB_SRC),
            "bearing": Value({"stiffness": 6.9e6, "damping": 7.5e4, "spacing": 1.5},
                             "isolator 6.9 kN/mm, 75 kN s/m, Hindawi SV 2022/4814039 Table 6 [V]; one "
                             "isolator per rail every 1.5 m [GUESS] -> k' = 4.6 MN/m^2, "
                             "f0 = sqrt(k'/(2150 + 60.64)) / 2 pi = 7.3 Hz [C]")},
           notes=("Delhi Phase 3 underground uses steel-spring mass-spring systems (TFN §1) [V]; their "
                  "f0 and slab data are UNKNOWN",
                  "give length (and the run) in the case; add slab.segment_length for precast slabs")),
    Preset("fst_elastomer_mat", "floating_slab",
           "floating slab on a continuous elastomer mat, f0 = 15.1 Hz with the rail",
           "rubber FST mat 2e4 kN/m per m^2 [V]; mat width per rail and damping [GUESS]",
           {"element_length": Value(0.3, "2 rail elements per 0.6 m bay (TFN §3) [C]"),
            "rail": Value(_UIC60, _UIC60_SRC),
            "pad": Value({"stiffness": 6.0e7, "damping": 4.77e4, "spacing": 0.6},
                         "RV 4.2 Set A fastener [V]; 0.6 m fastener spacing [V]"),
            "slab": Value(_FST_SLAB, _FST_SLAB_SRC),
            "mat": Value({"stiffness": 2.0e7, "damping": 2.1e4},
                         "mat 2e4 kN/m per m^2, Hindawi SV 2022/4814039 Table 6 [V], 1.0 m wide per rail "
                         "[GUESS] -> 2e7 N/m^2; f0 = 15.1 Hz [C]; damping = loss factor 0.1 at f0 [GUESS]")},
           notes=("give length (and the run) in the case",)),
    Preset("zhai_ballasted", "ballasted", "Zhai's ballasted track per rail seat (sleepers at 0.6 m)",
           "Zhai, Wang & Lin 2004 (JSV 270:673) as transcribed by TTB-2D [V-code]; shear coupling from "
           "the VTCD code [V-code]",
           {"element_length": Value(0.3, "2 rail elements per 0.6 m bay (TFN §3) [C]"),
            "rail": Value(_UIC60, _UIC60_SRC),
            "pad": Value({"stiffness": 6.5e7, "damping": 7.5e4, "spacing": 0.6},
                         "Zhai 2004 via TTB-2D TrackProp_Zhai_et_al_NoBallastOnBridge.m [V-code]"),
            "sleeper": Value({"mass": 125.5}, "half sleeper, Zhai 2004 via TTB-2D [V-code]"),
            "ballast": Value({"mass": 531.4, "stiffness": 137.75e6, "damping": 5.88e4,
                              "shear_stiffness": 7.8e7, "shear_damping": 8.0e4},
                             "mass, stiffness, damping: Zhai 2004 via TTB-2D [V-code]; shear 7.8e7 N/m, "
                             "8e4 N s/m: VTCD MATLAB code [V-code] (book values 7.84e7 [U])"),
            "subgrade": Value({"stiffness": 77.5e6, "damping": 3.115e4}, "Zhai 2004 via TTB-2D [V-code]")},
           notes=("wavenumber-0 cut-ons 52.2, 157.1, 262.7 Hz; static point stiffness 81.3 MN/m without "
                  "shear coupling (TFN §2) [C]", "give length (and the run) in the case")),
)}


def apply_track_presets(track: Any) -> Any:
    """Expand ``preset = "name"`` (plus override keys) in a track table (:data:`TRACK_PRESETS`).

    Raises
    ------
    CaseError
        For an unknown preset name or a ``model`` that contradicts the preset's.
    """
    if not isinstance(track, Mapping) or "preset" not in track:
        return track
    out = dict(track)
    name = out.pop("preset")
    if not isinstance(name, str) or name not in TRACK_PRESETS:
        raise CaseError(f"track.preset: {name!r} is not a known track preset; allowed: "
                        + ", ".join(repr(n) for n in TRACK_PRESETS), key="track.preset")
    preset = TRACK_PRESETS[name]
    if "model" in out and out["model"] != preset.model:
        raise CaseError(f"track.model: {out['model']!r} contradicts track preset {name!r}, a {preset.model!r}; "
                        f"allowed: {preset.model!r} or no model key", key="track.model")
    table = {"model": preset.model, **{k: copy.deepcopy(v.value) for k, v in preset.values.items()}}
    return _merge(table, out)
