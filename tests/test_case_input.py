"""Case input at the boundary: every bad input is one CaseError that names the key and what is
allowed; good input is resolved (defaults filled in) and round-trips through TOML."""

from __future__ import annotations

import copy
import re
import tomllib
from pathlib import Path

import pytest

import metrovib
from metrovib import CaseError, case_from_dict, load_case

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
BASE = tomllib.loads((EXAMPLES / "paper_40ms.toml").read_text(encoding="utf-8"))
SECTION_KEYS = ["name", "plugins", "track", "vehicle", "contact", "irregularity", "run", "output", "assessment",
                "tunnel", "soil", "receivers", "propagation", "criteria"]
TRACK_COMMON = ["ends", "absorbing", "sections"]
SLAB3_KEYS = ["model", "length", "element_length", "rayleigh", "rail", "slab", "base", "pad", "mortar", "hbl",
              *TRACK_COMMON]
BEAM_KEYS = ["model", "length", "element_length", "rayleigh", "rail", "foundation", "supports", *TRACK_COMMON]
RUN_KEYS = ["speed", "dt", "x_start", "x_end", "gravity", "newmark", "engine"]


def base():
    return copy.deepcopy(BASE)


def get(data, dotted):
    node = data
    for part in dotted.split("."):
        node = node[int(part)] if isinstance(node, list) else node[part]
    return node


def with_value(dotted, value, data=None):
    """``data`` (default: the 40 m/s example) with ``dotted`` set, creating tables on the way."""
    data = base() if data is None else data
    *parents, last = dotted.split(".")
    node = data
    for part in parents:
        node = node[int(part)] if isinstance(node, list) else node.setdefault(part, {})
    if isinstance(node, list):
        node[int(last)] = value
    else:
        node[last] = value
    return data


def without(dotted, data=None):
    data = base() if data is None else data
    *parents, last = dotted.split(".")
    node = get(data, ".".join(parents)) if parents else data
    del node[last]
    return data


def error_of(data, base_dir=EXAMPLES) -> CaseError:
    with pytest.raises(CaseError) as info:
        case_from_dict(data, base_dir)
    return info.value


def single(err: CaseError, key: str) -> str:
    """The one message of ``err``; it starts with ``key`` and ``err.key`` is ``key``."""
    assert len(err.messages) == 1, err.messages
    msg = err.messages[0]
    assert err.key == key, (err.key, msg)
    assert msg.startswith(key + ":"), msg
    assert str(err) == msg
    return msg


def listed(msg: str) -> list[str]:
    """The comma-separated names after 'allowed:' (quotes stripped)."""
    tail = msg.split("allowed:", 1)[1]
    return [s.strip().strip("'\"") for s in tail.split(";")[0].split(",")]


# ------------------------------------------------------------------ the good input itself
def test_the_examples_are_valid():
    for f in ("paper_40ms.toml", "paper_10ms.toml"):
        case = load_case(EXAMPLES / f)
        assert case.run.speed in (10.0, 40.0)
        assert case.contact.hertz_constant == pytest.approx(4.57 * 0.46 ** -0.149 * 1e-8)


# ------------------------------------------------------------------ missing
@pytest.mark.parametrize("section", ["track", "vehicle", "run"])
def test_missing_section(section):
    msg = single(error_of(without(section)), section)
    assert "required section missing" in msg


@pytest.mark.parametrize("key", ["run.speed", "run.dt", "run.x_start", "run.x_end", "track.length",
                                 "track.element_length", "track.rail", "track.rail.E", "track.pad",
                                 "vehicle.wheel_mass", "vehicle.primary_stiffness", "contact.model"])
def test_missing_key(key):
    msg = single(error_of(without(key)), key)
    assert "required key missing" in msg


@pytest.mark.parametrize("section, models", [("track", ["slab3", "beam"]), ("vehicle", ["quarter_car", "moving_force"]),
                                             ("contact", ["hertz", "linear"]),
                                             ("irregularity", ["none", "fra", "profile"])])
def test_missing_model_lists_the_models(section, models):
    msg = single(error_of(without(f"{section}.model")), f"{section}.model")
    assert set(models) <= set(listed(msg))


# ------------------------------------------------------------------ unknown keys
@pytest.mark.parametrize("dotted, allowed", [
    ("foo", SECTION_KEYS),
    ("run.sped", RUN_KEYS),
    ("track.lenght", SLAB3_KEYS),
    ("track.rail.EI", ["E", "I", "mass_per_length", "theory", "shear_modulus", "shear_coefficient", "area"]),
    ("track.rayleigh.gamma", ["alpha", "beta"]),
    ("track.pad.stifness", ["stiffness", "damping", "spacing"]),
    ("run.newmark.alpha", ["beta", "gamma"]),
    ("vehicle.axle_mass", ["model", "car_body_mass", "bogie_mass", "wheel_mass", "secondary_stiffness",
                           "secondary_damping", "primary_stiffness", "primary_damping"]),
    ("irregularity.class", ["model", "grade", "seed", "wavelength_min", "wavelength_max", "fade_in",
                            "n_harmonics"]),
    ("output.probe", ["probes", "every", "invert_force"]),
])
def test_unknown_key_lists_the_allowed_keys(dotted, allowed):
    msg = single(error_of(with_value(dotted, 1.0)), dotted)
    assert "unknown" in msg
    assert sorted(listed(msg)) == sorted(allowed)


def test_unknown_key_inside_a_probe():
    data = base()
    data["output"]["probes"][0]["lyr"] = "rail"
    err = error_of(data)
    assert len(err.messages) == 1
    assert re.match(r"output\.probes(\.0|\[0\])\.lyr: unknown key", err.messages[0]), err.messages
    assert sorted(listed(err.messages[0])) == ["layer", "x"]


def test_a_slab3_key_in_a_beam_track_is_unknown():
    data = base()
    data["track"]["model"] = "beam"
    del data["track"]["base"], data["track"]["pad"], data["track"]["mortar"], data["track"]["hbl"]
    data["output"]["probes"] = [{"layer": "rail", "x": 60.0}]
    msg = single(error_of(data), "track.slab")
    assert sorted(listed(msg)) == sorted(BEAM_KEYS)


# ------------------------------------------------------------------ wrong types
@pytest.mark.parametrize("dotted, value, expect", [
    ("run.speed", "fast", "valid number"),
    ("run.speed", [40.0], "valid number"),
    ("run.dt", {"value": 1e-4}, "valid number"),
    ("output.every", 1.5, "valid integer"),
    ("irregularity.seed", 1.5, "valid integer"),
    ("irregularity.grade", "six", "valid integer"),
    ("track.rail", 5, "valid dictionary"),
    ("output.probes", "rail", "valid list"),
    ("track.rayleigh", [0.5, 2e-5], "valid dictionary"),
])
def test_wrong_type(dotted, value, expect):
    msg = single(error_of(with_value(dotted, value)), dotted)
    assert expect in msg
    if not isinstance(value, dict):
        assert repr(value) in msg                           # shows what it got


@pytest.mark.parametrize("section", ["track", "run", "output"])
def test_a_section_that_is_not_a_table(section):
    msg = single(error_of(with_value(section, 5)), section)
    assert "table" in msg or "dictionary" in msg


def test_name_must_be_a_string():
    assert "string" in single(error_of(with_value("name", 5)), "name")


@pytest.mark.parametrize("dotted, value", [("run.speed", True), ("run.speed", "40"), ("irregularity.grade", "6")])
def test_booleans_and_numeric_strings_are_not_numbers(dotted, value):
    single(error_of(with_value(dotted, value)), dotted)


# ------------------------------------------------------------------ values out of range
@pytest.mark.parametrize("dotted, value", [
    ("vehicle.car_body_mass", 0.0), ("vehicle.bogie_mass", -800.0), ("vehicle.wheel_mass", 0.0),
    ("vehicle.secondary_stiffness", 0.0), ("vehicle.primary_stiffness", -1.0),
    ("track.pad.stiffness", 0.0), ("track.mortar.stiffness", -9e8), ("track.hbl.stiffness", 0.0),
    ("track.rail.E", 0.0), ("track.slab.I", -1.0), ("track.base.mass_per_length", 0.0),
    ("track.length", 0.0), ("track.length", -120.0), ("track.element_length", 0.0),
    ("track.element_length", -0.6), ("run.dt", 0.0), ("run.dt", -1e-4), ("run.speed", 0.0),
    ("contact.wheel_radius", 0.0), ("run.x_end", -1.0),
])
def test_non_positive_values(dotted, value):
    msg = single(error_of(with_value(dotted, value)), dotted)
    assert "greater than 0" in msg
    assert repr(value) in msg


@pytest.mark.parametrize("dotted, value, allowed", [
    ("vehicle.primary_damping", -1.0, "greater than or equal to 0"),
    ("track.rayleigh.alpha", -0.5, "greater than or equal to 0"),
    ("run.x_start", -1.0, "greater than or equal to 0"),
    ("output.every", 0, "greater than or equal to 1"),
    ("irregularity.grade", 7, "less than or equal to 6"),
    ("irregularity.grade", 0, "greater than or equal to 1"),
    ("contact.tolerance", 2.0, "less than 1"),
    ("contact.relaxation", 1.5, "less than or equal to 1"),
    ("run.newmark.beta", 0.0, "greater than 0"),
    ("run.newmark.gamma", 0.4, "greater than or equal to 0.5"),
    ("run.dt", float("nan"), "finite"),
    ("run.dt", float("inf"), "finite"),
])
def test_values_outside_their_range(dotted, value, allowed):
    assert allowed in single(error_of(with_value(dotted, value)), dotted)


@pytest.mark.parametrize("dotted, value, allowed", [
    ("contact.solver", "newton", ["exact", "fixed_point"]),
    ("contact.tread", "flat", ["conical", "worn"]),
    ("run.engine", "gpu", ["compiled", "reference"]),
])
def test_unknown_choice_lists_the_choices(dotted, value, allowed):
    msg = single(error_of(with_value(dotted, value)), dotted)
    assert all(f"'{a}'" in msg for a in allowed) and repr(value) in msg


# ------------------------------------------------------------------ model names
@pytest.mark.parametrize("section, bad, models", [
    ("track", "slab2", ["slab3", "beam"]),
    ("vehicle", "full car", ["quarter_car", "moving_force"]),
    ("contact", "kalker", ["hertz", "linear"]),
    ("irregularity", "sato", ["none", "fra", "profile"]),
    ("track", 5, ["slab3", "beam"]),
])
def test_unknown_model_lists_the_models(section, bad, models):
    msg = single(error_of(with_value(f"{section}.model", bad)), f"{section}.model")
    assert repr(bad) in msg
    assert set(models) <= set(listed(msg))


@pytest.mark.parametrize("bad", [["slab3"], {"name": "slab3"}])
def test_unhashable_model_name_is_a_case_error(bad):
    single(error_of(with_value("track.model", bad)), "track.model")


# ------------------------------------------------------------------ ranges inside the track
@pytest.mark.parametrize("x", [130.0, 120.5])
def test_probe_outside_the_track(x):
    err = error_of(with_value("output.probes.1.x", x))
    assert len(err.messages) == 1
    assert re.match(r"output\.probes(\.1|\[1\])\.x:", err.messages[0]), err.messages
    assert "0 <= x <= 120" in err.messages[0]


def test_probe_with_negative_x():
    err = error_of(with_value("output.probes.1.x", -1.0))
    assert len(err.messages) == 1
    assert re.match(r"output\.probes(\.1|\[1\])\.x:", err.messages[0]), err.messages


def test_probe_on_a_layer_the_track_does_not_have():
    err = error_of(with_value("output.probes.2.layer", "ballast"))
    assert len(err.messages) == 1
    assert re.match(r"output\.probes(\.2|\[2\])\.layer:", err.messages[0])
    assert "'ballast'" in err.messages[0]
    assert sorted(listed(err.messages[0])) == ["base", "rail", "slab"]


def test_run_beyond_the_track_end():
    msg = single(error_of(with_value("run.x_end", 125.0)), "run.x_end")
    assert "125.0" in msg and "120" in msg and "track.length" in msg


def test_run_that_ends_before_it_starts():
    err = error_of(with_value("run.x_end", 4.0))
    assert len(err.messages) == 1
    assert err.key.startswith("run")
    assert "x_end" in err.messages[0] and "x_start" in err.messages[0]


def test_run_shorter_than_one_step():
    err = error_of(with_value("run.x_end", 5.0 + 1e-6))
    assert len(err.messages) == 1 and err.key.startswith("run")
    assert "one time step" in err.messages[0]


@pytest.mark.parametrize("element_length", [0.7, 0.25 * 1.0001, 120.0])
def test_element_length_that_does_not_divide_the_track(element_length):
    err = error_of(with_value("track.element_length", element_length))
    assert len(err.messages) == 1
    assert err.key.startswith("track")
    msg = err.messages[0]
    assert "element_length" in msg and "length = 120.0" in msg and "whole number" in msg


def test_an_element_length_that_divides_is_fine():
    assert case_from_dict(with_value("track.element_length", 0.5), EXAMPLES).track.element_length == 0.5


# ------------------------------------------------------------------ profile files
def profile_case(tmp_path, rows, name="profile.csv", header="x,r"):
    text = header + "\n" + "".join(f"{x},{r}\n" for x, r in rows)
    (tmp_path / name).write_text(text)
    return with_value("irregularity", {"model": "profile", "file": name})


def test_profile_that_covers_the_run_is_read_relative_to_base_dir(tmp_path):
    case = case_from_dict(profile_case(tmp_path, [(0.0, 0.0), (60.0, 1e-3), (120.0, 0.0)]), tmp_path)
    model = metrovib.build_model(case.updated({"run.x_end": 6.0}))
    assert model.profile(30.0) == pytest.approx(0.5e-3)


@pytest.mark.parametrize("rows", [[(0.0, 0.0), (50.0, 0.0)], [(6.0, 0.0), (120.0, 0.0)]],
                         ids=["ends-early", "starts-late"])
def test_profile_that_does_not_cover_the_run(tmp_path, rows):
    msg = single(error_of(profile_case(tmp_path, rows), tmp_path), "irregularity.file")
    assert "covering the run" in msg and "5.0" in msg and "115.0" in msg


@pytest.mark.parametrize("rows, row", [([(0.0, 0.0), (60.0, 0.0), (50.0, 0.0), (120.0, 0.0)], "row 3"),
                                       ([(0.0, 0.0), (60.0, 0.0), (60.0, 1e-3), (120.0, 0.0)], "row 3")],
                         ids=["decreasing", "repeated"])
def test_profile_that_is_not_sorted(tmp_path, rows, row):
    msg = single(error_of(profile_case(tmp_path, rows), tmp_path), "irregularity.file")
    assert "strictly increasing" in msg and row in msg


def test_profile_that_does_not_exist(tmp_path):
    data = with_value("irregularity", {"model": "profile", "file": "missing.csv"})
    msg = single(error_of(data, tmp_path), "irregularity.file")
    assert "missing.csv" in msg and "does not exist" in msg


def test_profile_that_is_not_numbers(tmp_path):
    msg = single(error_of(profile_case(tmp_path, [(0.0, "a"), (120.0, 0.0)]), tmp_path), "irregularity.file")
    assert "CSV" in msg


def test_profile_without_file_key():
    msg = single(error_of(with_value("irregularity", {"model": "profile"})), "irregularity.file")
    assert "required key missing" in msg


# ------------------------------------------------------------------ case files
def test_invalid_toml(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('name = "x"\n[track\nmodel = "slab3"\n')
    with pytest.raises(CaseError) as info:
        load_case(path)
    assert len(info.value.messages) == 1
    msg = info.value.messages[0]
    assert "bad.toml" in msg and "not valid TOML" in msg and "line 2" in msg


def test_case_file_that_does_not_exist(tmp_path):
    with pytest.raises(CaseError, match="does not exist"):
        load_case(tmp_path / "nope.toml")


def test_errors_from_a_case_file_name_the_key(tmp_path):
    text = (EXAMPLES / "paper_40ms.toml").read_text().replace("dt = 1.0e-4", "dt = -1.0e-4")
    (tmp_path / "case.toml").write_text(text)
    with pytest.raises(CaseError) as info:
        load_case(tmp_path / "case.toml")
    single(info.value, "run.dt")


def test_load_case_resolves_the_profile_next_to_the_case_file(tmp_path, monkeypatch):
    sub = tmp_path / "cases"
    sub.mkdir()
    (sub / "bump.csv").write_text("x,r\n0,0\n120,0.001\n")
    data = with_value("irregularity", {"model": "profile", "file": "bump.csv"})
    (sub / "case.toml").write_text(case_from_dict(data, sub).to_toml())
    monkeypatch.chdir(tmp_path)                                       # not the case folder
    case = load_case(Path("cases") / "case.toml")
    assert case.irregularity.file == "bump.csv"
    assert metrovib.build_model(case.updated({"run.x_end": 6.0})).profile(60.0) == pytest.approx(0.5e-3)


def test_all_problems_are_reported_at_once():
    data = with_value("run.dt", 0.0, with_value("vehicle.wheel_mass", -1.0))
    err = error_of(data)
    assert len(err.messages) == 2
    keys = sorted(m.split(":")[0] for m in err.messages)
    assert keys == ["run.dt", "vehicle.wheel_mass"]
    assert err.key in keys


# ------------------------------------------------------------------ resolution and round trip
def beam_moving_force():
    return {"name": "beam", "track": {"model": "beam", "length": 30.0, "element_length": 0.5,
                                      "rail": {"E": 2.059e11, "I": 3.217e-5, "mass_per_length": 60.64},
                                      "foundation": {"stiffness": 5e7}},
            "vehicle": {"model": "moving_force", "force": 1e5},
            "run": {"speed": 30.0, "dt": 1e-4, "x_start": 5.0, "x_end": 10.0}}


def round_trip_cases(tmp_path):
    (tmp_path / "p.csv").write_text("x,r\n0,0\n120,0.001\n")
    yield load_case(EXAMPLES / "paper_40ms.toml")
    yield load_case(EXAMPLES / "paper_10ms.toml")
    yield case_from_dict(beam_moving_force())
    yield case_from_dict(with_value("contact", {"model": "linear", "stiffness": 1.2e9, "solver": "fixed_point",
                                                "tolerance": 1e-9, "relaxation": 0.7}))
    yield case_from_dict(with_value("contact", {"model": "hertz", "G": 5.18e-8}))
    yield case_from_dict(with_value("irregularity", {"model": "profile", "file": "p.csv", "fade_in": 2.0}),
                         tmp_path)


def test_resolved_case_round_trips_through_toml(tmp_path):
    for case in round_trip_cases(tmp_path):
        text = case.to_toml()
        again = case_from_dict(tomllib.loads(text), case.base_dir)
        assert again == case
        assert again.to_toml() == text                              # a fixed point
        assert again.to_dict() == case.to_dict()


def test_round_trip_is_exact_for_awkward_floats():
    case = case_from_dict(with_value("run.dt", 1 / 12345.0, with_value("track.rail.I", 3.217e-5 / 3)))
    again = case_from_dict(tomllib.loads(case.to_toml()))
    assert again.run.dt == case.run.dt and again.track.rail.I == case.track.rail.I


def test_defaults_are_filled_in():
    data = base()
    del data["contact"], data["irregularity"], data["output"], data["name"]
    del data["run"]["gravity"], data["track"]["rayleigh"]
    case = case_from_dict(data)
    assert case.name == ""
    assert case.contact.model == "hertz" and case.contact.wheel_radius == 0.43
    assert case.contact.tread == "conical" and case.contact.solver == "exact"
    assert case.contact.tolerance == 1e-10 and case.contact.relaxation == 1.0
    assert case.irregularity.model == "none"
    assert case.output.probes == [] and case.output.every == 1
    assert case.run.gravity == 9.81 and case.run.engine == "compiled"
    assert (case.run.newmark.beta, case.run.newmark.gamma) == (0.25, 0.5)
    assert (case.track.rayleigh.alpha, case.track.rayleigh.beta) == (0.0, 0.0)
    assert case.track.pad.damping == 47700.0
    resolved = tomllib.loads(case.to_toml())
    assert resolved["contact"]["wheel_radius"] == 0.43
    assert resolved["run"]["newmark"] == {"beta": 0.25, "gamma": 0.5}
    assert resolved["irregularity"] == {"model": "none"}
    fra = case_from_dict(with_value("irregularity", {"model": "fra"}))
    assert (fra.irregularity.grade, fra.irregularity.seed) == (6, 1)
    assert (fra.irregularity.wavelength_min, fra.irregularity.wavelength_max) == (1.524, 120.0)
    assert fra.irregularity.fade_in == 5.0
    sd = case_from_dict(with_value("track.pad", {"stiffness": 6e7}))
    assert sd.track.pad.damping == 0.0


def test_updated_revalidates():
    case = load_case(EXAMPLES / "paper_40ms.toml")
    faster = case.updated({"run.speed": 20.0, "irregularity.seed": 3})
    assert faster.run.speed == 20.0 and faster.irregularity.seed == 3
    assert case.run.speed == 40.0 and case.irregularity.seed == 1            # the original is unchanged
    assert faster.updated({"run.speed": 40.0, "irregularity.seed": 1}) == case
    single(_updated_error(case, {"run.dt": -1e-4}), "run.dt")
    msg = single(_updated_error(case, {"track.rail.EI": 1.0}), "track.rail.EI")
    assert sorted(listed(msg)) == sorted(["E", "I", "mass_per_length", "theory", "shear_modulus", "shear_coefficient",
                                          "area"])
    single(_updated_error(case, {"run.x_end": 130.0}), "run.x_end")         # whole-case checks too
    single(_updated_error(case, {"contact.model": "kalker"}), "contact.model")
    err = _updated_error(case, {"run.speed.value": 1.0})                     # through a value
    assert err.key == "run.speed.value"
    beam = case.updated({"track": beam_moving_force()["track"], "output.probes": [], "run.x_end": 20.0})
    assert beam.track.model == "beam" and beam.track.foundation.stiffness == 5e7
    with pytest.raises(Exception):
        faster.run.speed = 1.0                                               # frozen


def _updated_error(case, changes) -> CaseError:
    with pytest.raises(CaseError) as info:
        case.updated(changes)
    return info.value


# ------------------------------------------------------------------ schema and cross-section problems together
def test_schema_and_cross_section_problems_come_in_one_error():
    data = with_value("contact.wheel_radius", -0.46, with_value("run.x_end", 125.0))   # contact: schema
    data = with_value("output.probes.1.x", 130.0, data)                                 # run, probe: cross
    err = error_of(data)
    keys = [m.split(":")[0] for m in err.messages]
    assert keys == ["contact.wheel_radius", "run.x_end", "output.probes[1].x"], err.messages
    assert err.key == "contact.wheel_radius"
    assert "beyond the track end" in err.messages[1] and "0 <= x <= 120" in err.messages[2]


def test_cross_checks_that_need_a_failed_section_are_skipped():
    # run.dt fails its schema: the run-range check needs [run] and is skipped; the probe check
    # needs only [track] and [output] and still runs
    data = with_value("run.dt", 0.0, with_value("run.x_end", 125.0))
    data = with_value("output.probes.2.layer", "ballast", data)
    err = error_of(data)
    assert [m.split(":")[0] for m in err.messages] == ["run.dt", "output.probes[2].layer"], err.messages


def test_profile_cover_is_checked_beside_schema_problems(tmp_path):
    data = with_value("vehicle.bogie_mass", "heavy", profile_case(tmp_path, [(0.0, 0.0), (50.0, 0.0)]))
    err = error_of(data, tmp_path)
    assert [m.split(":")[0] for m in err.messages] == ["vehicle.bogie_mass"]      # cover needs [vehicle]
    data = with_value("output.every", 0, profile_case(tmp_path, [(0.0, 0.0), (50.0, 0.0)]))
    err = error_of(data, tmp_path)
    assert [m.split(":")[0] for m in err.messages] == ["output.every", "irregularity.file"], err.messages
    assert "covering the run" in err.messages[1]


def _bad_case_file(tmp_path) -> Path:
    text = (EXAMPLES / "paper_40ms.toml").read_text()
    text = text.replace("dt = 1.0e-4", "dt = -1.0e-4").replace("length = 120.0", "length = 54.0")
    path = tmp_path / "case.toml"
    path.write_text(text)
    return path


def test_a_case_file_with_schema_and_cross_section_problems(tmp_path):
    with pytest.raises(CaseError) as info:
        load_case(_bad_case_file(tmp_path))
    keys = [m.split(":")[0] for m in info.value.messages]
    assert keys == ["run.dt"] + [f"output.probes[{i}].x" for i in range(3)], info.value.messages


@pytest.mark.parametrize("command", ["run", "check"])
def test_the_command_line_reports_them_together_with_status_2(tmp_path, command):
    from typer.testing import CliRunner

    from metrovib.cli import app

    path = _bad_case_file(tmp_path)
    args = ["run", str(path), "-o", str(tmp_path / "out.nc"), "-q"] if command == "run" else ["check", str(path)]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 2, res.output
    assert isinstance(res.exception, SystemExit)
    assert "Traceback" not in res.output and "invalid input" in res.output
    assert "run.dt" in res.output and "output.probes[2].x" in res.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case.toml"]
