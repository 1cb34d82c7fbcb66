"""Regression tests of the bad input the fuzzing (tests/test_fuzz_inputs.py) found: each class of
value once, with the CaseError (and key) it must give instead of a deep exception."""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path

import pytest
from typer.testing import CliRunner

import metrovib
from metrovib import CaseError, case_from_dict, load_case
from metrovib.cli import app
from metrovib.errors import key_text
from metrovib.case.params import MAX_ELEMENTS, MAX_STEPS

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def parsed(name):
    return tomllib.loads((EXAMPLES / name).read_text(encoding="utf-8"))


def error(data, base_dir=EXAMPLES) -> CaseError:
    with pytest.raises(CaseError) as info:
        case_from_dict(data, base_dir)
    return info.value


def test_a_spacing_whose_ratio_to_the_element_overflows():
    # 1e308 / 0.25 = inf: OverflowError from round() before
    data = parsed("fst_transition.toml")
    data["track"]["slab"]["segment_length"] = 1e308
    err = error(data)
    assert err.key == "track.slab.segment_length"
    assert err.messages == ["track.slab.segment_length: 1e+308 m is not an integer multiple of "
                            "track.element_length = 0.3 m"]


@pytest.mark.parametrize("length, element_length", [(1e16, 0.3), (30.0, 1e-300)])
def test_a_track_of_too_many_elements(length, element_length):
    # 3e16 elements: MemoryError (728 TiB) in the assembly before; 3e301: OverflowError
    data = parsed("bench_winkler_static.toml")
    data["track"].update(length=length, element_length=element_length)
    err = error(data)
    assert err.key == "track.element_length"
    assert f"at most {MAX_ELEMENTS:,} elements per layer" in err.messages[0]


@pytest.mark.parametrize("changes", [{"dt": 1e-300}, {"speed": 1e-308}, {"speed": 1e-200, "dt": 1e-200}],
                         ids=["dt", "speed", "underflow"])
def test_a_run_of_too_many_steps(changes):
    # ValueError "Maximum allowed size exceeded", OverflowError (int(inf)) or ZeroDivisionError before
    data = parsed("bench_fryba.toml")
    data["run"].update(changes)
    err = error(data)
    assert err.key == "run.dt"
    assert f"at most {MAX_STEPS:,}" in err.messages[0] and "time steps" in err.messages[0]


def test_values_whose_products_overflow_are_a_case_error_when_assembled(tmp_path):
    # rayleigh.alpha x mass = inf: ValueError "array must not contain infs or NaNs" in the banded engine
    data = parsed("bench_winkler_static.toml")
    data["track"]["rayleigh"]["alpha"] = 1e308
    case = case_from_dict(data, EXAMPLES)                  # every value on its own is fine
    with pytest.raises(CaseError) as info:
        metrovib.build_model(case)
    assert info.value.key == "track"
    assert "damping matrix C has non-finite entries" in info.value.messages[0]
    path = tmp_path / "case.toml"
    path.write_text(case.to_toml())
    for args in (["run", str(path), "-o", str(tmp_path / "out.nc"), "-q"], ["check", str(path)]):
        res = CliRunner().invoke(app, args)
        assert res.exit_code == 2 and isinstance(res.exception, SystemExit), res.output
        assert "damping matrix C" in res.output and "Traceback" not in res.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case.toml"]


def test_gravity_times_mass_that_overflows():
    data = parsed("paper_40ms.toml")
    data["run"]["gravity"] = 1e306                      # x 5975 kg of car body
    with pytest.raises(CaseError) as info:
        metrovib.build_model(case_from_dict(data, EXAMPLES))
    assert info.value.messages == ["run.gravity: gravity x the vehicle's masses overflows; allowed: values "
                                   "whose product stays below 1.8e308"]


@pytest.mark.parametrize("content", [b"x,r\n0,0\n120,0.\xc3", b"\xff\xfe x,r\n"], ids=["cut-utf8", "utf16-bom"])
def test_a_profile_file_that_is_not_utf8(tmp_path, content):
    # UnicodeDecodeError before
    (tmp_path / "p.csv").write_bytes(content)
    data = parsed("paper_40ms.toml")
    data["irregularity"] = {"model": "profile", "file": "p.csv"}
    err = error(data, tmp_path)
    assert err.key == "irregularity.file"
    assert err.messages[0].startswith("irregularity.file: p.csv is not readable UTF-8 text")


def test_every_number_problem_of_a_profile_in_one_error(tmp_path):
    (tmp_path / "p.csv").write_text("x,r\n0,0\n60,nan\n50,0\n120,inf\n")
    data = parsed("paper_40ms.toml")
    data["irregularity"] = {"model": "profile", "file": "p.csv"}
    err = error(data, tmp_path)
    assert err.messages == ["irregularity.file: p.csv contains non-finite values (row 2, 4)",
                            "irregularity.file: x must be strictly increasing; row 3 (x = 50.0) follows x = 60.0"]


def test_a_file_error_names_the_file_as_its_key(tmp_path):
    path = tmp_path / "case.toml"
    text = (EXAMPLES / "paper_40ms.toml").read_bytes()
    path.write_bytes(text[:text.index(b'name = "') + 10])           # inside the name string
    with pytest.raises(CaseError) as info:
        load_case(path)
    assert info.value.key == "case.toml"                      # None before
    with pytest.raises(CaseError) as info:
        load_case(tmp_path / "missing.toml")
    assert info.value.key == str(tmp_path / "missing.toml")


@pytest.mark.parametrize("name, shown", [("run", "run"), ("run.speed", "run.speed"), ("a b", "'a b'"),
                                         ("irregularity[1].x", "irregularity[1].x"),
                                         (":I", "'\\x3aI'"), ("", "''")])
def test_unusual_key_names_are_quoted(name, shown):
    assert key_text(name) == shown
    data = copy.deepcopy(parsed("paper_40ms.toml"))
    data[name] = 1 if name else 2
    if name in ("run", "irregularity[1].x"):
        return
    err = error(data)
    assert err.messages[0].startswith(shown + ": unknown section or key")
    assert err.key == shown.split(":")[0] and err.key


@pytest.mark.parametrize("section, table, key, limit", [
    ("output", {"every": 2 ** 70}, "output.every", "100000000"),
    ("contact", {"model": "hertz", "wheel_radius": 0.43, "max_iterations": 2 ** 70}, "contact.max_iterations",
     "1000000"),
    ("irregularity", {"model": "fra", "seed": 2 ** 63}, "irregularity.seed", str(2 ** 63 - 1)),
])
def test_integers_beyond_64_bits(section, table, key, limit):
    # OverflowError "int too big to convert" in the compiled engine before
    data = parsed("paper_40ms.toml")
    data[section] = table
    err = error(data)
    assert err.messages == [f"{key}: Input should be less than or equal to {limit} (got {table[key.split('.')[1]]})"]


def test_a_train_of_too_many_cars():
    data = parsed("delhi_metro_train.toml")
    data["vehicle"] = {"preset": "delhi_metro_6car", "cars": [{"count": 10 ** 9, "preset": "delhi_metro_car"}]}
    err = error(data)
    assert err.key == "vehicle.cars[0].count" and "less than or equal to 1000" in err.messages[0]


def test_a_mass_whose_time_step_matrix_overflows():
    # M / (beta dt^2) = inf with mass_per_length = 1e308: ValueError in the banded Cholesky before
    data = parsed("bench_winkler_static.toml")
    data["track"]["rail"]["mass_per_length"] = 1e308
    with pytest.raises(CaseError) as info:
        metrovib.build_model(case_from_dict(data, EXAMPLES))
    assert info.value.key == "track"
    assert info.value.messages[0].startswith("track: the effective matrix M / (beta dt^2) + C gamma / (beta dt) + K "
                                             "of the time step overflows (run.dt = 0.001 s)")
