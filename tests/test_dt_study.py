"""The time-step study: Richardson arithmetic, the observed order of the average-acceleration rule
on the paper's case (about 2), extrapolation towards a dt/8 run, and the ``check`` output."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import metrovib
from metrovib.cli import app
from metrovib.dt_study import dt_study, richardson, study_window, window_values

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
#: the paper's 40 m/s case on a 30 m track, probes at 15 m (the window: wheel at 12 .. 18 m)
SHORT = {"track.length": 30.0, "run.x_end": 25.0,
         "output.probes": [{"layer": "rail", "x": 15.0}, {"layer": "slab", "x": 15.0}]}


def short_case():
    return metrovib.load_case(EXAMPLES / "paper_40ms.toml").updated(SHORT)


def test_richardson_of_an_exact_second_order_sequence():
    q = [1.0 + 0.1 * h ** 2 for h in (1.0, 0.5, 0.25)]
    p_obs, p, q_r, dt_tol = richardson(q, 0.25, 0.01, 2.0)
    assert p_obs == pytest.approx(2.0) and p == p_obs and q_r == pytest.approx(1.0)
    assert dt_tol == pytest.approx(np.sqrt(0.1))           # 0.1 dt^2 = 0.01
    p_obs, p, q_r, dt_tol = richardson([2.0, 2.0, 2.0], 0.25, 0.01, 2.0)   # no change at all
    assert np.isnan(p_obs) and p == 2.0 and q_r == 2.0 and dt_tol == np.inf
    p_obs, p, _, _ = richardson([1.0, 1.1, 1.05], 0.25, 0.01, 1.0)        # oscillating: formal order
    assert p_obs == pytest.approx(1.0) and p == 1.0


def test_window_is_around_the_probes():
    w = study_window(short_case())
    assert (w.x_start, w.x_first, w.x_last) == pytest.approx((8.0, 12.0, 18.0))
    assert (w.start, w.first, w.last, w.n_steps) == (750, 1750, 3250, 5000)


def test_the_irregularity_is_the_same_realisation_at_every_dt():
    from metrovib.model import build_model

    case = short_case()
    x_end = case.run.x_start + 5000 * (case.run.speed * case.run.dt)
    r = [build_model(case.updated({"run.dt": 1e-4 / m, "run.x_end": x_end})).r_wheels for m in (1, 2, 4)]
    assert r[0].shape == (5001, 1) and np.ptp(r[0]) > 1e-3
    np.testing.assert_array_equal(r[1][::2], r[0])
    np.testing.assert_array_equal(r[2][::4], r[0])


@pytest.fixture(scope="module")
def study():
    case = short_case()
    return case, dt_study(case)


def test_average_acceleration_is_second_order_and_richardson_approaches_dt8(study):
    case, st = study
    assert st.dts == (1e-4, 5e-5, 2.5e-5) and st.formal_order == 2.0
    q = {x.name: x for x in st.quantities}
    assert list(q) == ["contact force peak", "rail under wheel peak", "rail @ 15 m acc. peak",
                       "rail @ 15 m acc. RMS", "slab @ 15 m acc. peak", "slab @ 15 m acc. RMS"]
    for name in ("contact force peak", "rail under wheel peak"):
        assert 1.5 < q[name].order < 2.5, (name, q[name].order)
    fine = window_values(case, st.window, 3)                  # dt/8
    for name in ("contact force peak", "rail under wheel peak", "rail @ 15 m acc. RMS"):
        x = q[name]
        assert abs(x.extrapolated - fine[name][0]) < abs(x.values[-1] - fine[name][0]), name
    assert q["contact force peak"].values[0] == pytest.approx(q["contact force peak"].extrapolated, rel=1e-4)
    assert st.dt_needed > 1e-4                                # the paper's dt meets 1 %


def test_check_prints_the_table_and_the_output_resolution(tmp_path):
    case_file = tmp_path / "case.toml"
    case_file.write_text(short_case().updated({"output.every": 20}).to_toml(), encoding="utf-8")
    res = CliRunner().invoke(app, ["check", str(case_file), "--dt-study", "--tol", "0.005", "--window", "2"])
    assert res.exit_code == 0, res.output
    out = " ".join(res.stdout.split())
    assert "time-step study" in out and "window: leading wheel from x = 14 m to 16 m" in out
    assert "dt/4" in out and "Richardson" in out and "dt for 0.5%" in out and "contact force peak" in out
    assert "highest output frequency" in out and "250 Hz (Nyquist of dt x output.every" in out
    assert ("warning: the output resolves up to 250 Hz, below the 250 Hz band's upper edge 281.8 Hz the assessment "
            "reports: lower output.every to <= 17") in out
    bad = CliRunner().invoke(app, ["check", str(case_file), "--dt-study", "--tol", "0"])
    assert bad.exit_code == 2 and "--tol" in bad.stderr
