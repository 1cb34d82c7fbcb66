"""Full cars, trains and multi-wheel contact (vehicles_full.py, presets.py).

The physics checks: static wheel loads by statics (lever rule), fixed-wheel bounce and pitch
frequencies against closed forms, steady-state wheel forces of a four-wheel car under a harmonic
irregularity against an independent moving-frame frequency-domain solution (residues of the
infinite damped Winkler beam), a train of one car against the car alone, the zero-geometry full
car against four quarter cars, exact against fixed-point contact through lift-off at two wheels,
and the compiled against the reference engine for a mixed train.
"""

import tomllib
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad

import metrovib
from metrovib.case.config import case_from_dict, load_case
from metrovib.errors import CaseError
from metrovib.excitation.irregularity import FadedProfile
from metrovib.model import build_model
from metrovib.case.presets import PRESETS, apply_presets, preset_summary
from metrovib.simulate import run_model
from metrovib.vehicle.full_car import (FullCarParams, TrainParams, build_full_car, build_train,
                                       fixed_wheel_frequencies, full_car_closed_form_frequencies,
                                       quarter_car_values, required_track_length)

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
G = 9.81
RAIL = {"E": 2.059e11, "I": 3.217e-5, "mass_per_length": 60.64}
CRH3 = PRESETS["crh3_car"].table()


def beam_track(length=60.0, element_length=0.5, **springs):
    springs = springs or {"supports": {"stiffness": 1.0e8, "damping": 5.0e4}}
    return {"model": "beam", "length": length, "element_length": element_length, "rail": RAIL,
            "rayleigh": {"alpha": 0.0, "beta": 0.0}, **springs}


def make_case(vehicle, track=None, contact=None, irregularity=None, **run):
    run = {"speed": 20.0, "dt": 2e-4, "x_start": 25.0, "x_end": 40.0, **run}
    return case_from_dict({"track": track or beam_track(), "vehicle": vehicle,
                           "contact": contact or {"model": "hertz", "wheel_radius": 0.46},
                           "irregularity": irregularity or {"model": "none"}, "run": run})


def fra(seed=3):
    return {"model": "fra", "grade": 5, "seed": seed, "wavelength_min": 1.0, "wavelength_max": 30.0,
            "fade_in": 2.0}


# ------------------------------------------------------------------ assembly and statics
def test_full_car_matrices_symmetric_with_rigid_body_modes():
    veh = build_full_car(FullCarParams.model_validate(CRH3))
    for mat in (veh.M, veh.C, veh.K):
        np.testing.assert_array_equal(mat, mat.T)
    # rigid vertical translation of the whole car: no spring force
    np.testing.assert_allclose(veh.K @ (veh.gravity_mass > 0), 0.0, atol=1e-6)
    # rigid pitch of the whole car by theta (nose down): body/bogie pitch theta, points z = s theta
    p = FullCarParams.model_validate(CRH3)
    lc, lt = p.bogie_spacing / 2, p.wheelbase / 2
    u = np.array([0, 1, lc, 1, -lc, 1, lc + lt, lc - lt, -lc + lt, -lc - lt], dtype=float)
    np.testing.assert_allclose(veh.K @ u, 0.0, atol=1e-6)
    assert veh.dof_names[0] == "car0.body_bounce" and veh.dof_names[-1] == "car0.wheel3"
    np.testing.assert_allclose(veh.wheel_offsets, [0, 2.5, 17.375, 19.875])


def test_static_wheel_loads_follow_weight_distribution_and_sum_to_train_weight():
    offset = 2.0                                        # car body CG 2 m ahead of mid-bogies
    car = dict(CRH3, car_body_cg_offset=offset)
    q = quarter_car_values(FullCarParams.model_validate(CRH3))
    train = {"model": "train", "cars": [{"count": 1, "length": 25.0, "car": car},
                                        {"count": 2, "length": 3.0, "car": q}]}
    case = make_case(train, x_start=30.0, x_end=31.0)
    model = build_model(case)
    p = model.static.contact_force
    lc = car["bogie_spacing"] / 2
    body = car["car_body_mass"] / 2 * G                 # one rail's half of the car
    front, rear = body * (lc + offset) / (2 * lc), body * (lc - offset) / (2 * lc)
    own = (car["bogie_mass"] / 2 * G) / 2 + car["wheelset_mass"] / 2 * G
    expect = [front / 2 + own] * 2 + [rear / 2 + own] * 2
    expect += [G * (q["car_body_mass"] + q["bogie_mass"] + q["wheel_mass"])] * 2
    np.testing.assert_allclose(p, expect, rtol=1e-9)
    total = (car["car_body_mass"] + 2 * car["bogie_mass"] + 4 * car["wheelset_mass"]) / 2 * G
    total += 2 * G * (q["car_body_mass"] + q["bogie_mass"] + q["wheel_mass"])
    assert p.sum() == pytest.approx(total, rel=1e-10)
    assert model.vehicle.total_mass * G == pytest.approx(total, rel=1e-12)


def test_delhi_train_preset_loads_and_geometry():
    system = build_train(TrainParams.model_validate(apply_presets({"preset": "delhi_metro_6car"})))
    assert system.n_wheels == 24 and system.n_dof == 60
    assert 2 * system.total_mass == pytest.approx(6 * 64000.0)          # 6 cars x 4 axles x 16 t
    s = preset_summary(PRESETS["delhi_metro_6car"])
    assert s["axle_load_t"] == pytest.approx(16.0) and s["wheels"] == 24
    # consecutive cars: same wheel pattern shifted by the car length over couplers
    off = system.wheel_offsets.reshape(6, 4)
    np.testing.assert_allclose(np.diff(off, axis=0), 22.42, atol=1e-12)
    np.testing.assert_allclose(off[0], [0, 2.3, 15.0, 17.3])
    assert system.dof_names[10] == "car1.body_bounce" and system.dof_names[-1] == "car5.wheel3"


# ------------------------------------------------------------------ natural frequencies
@pytest.mark.parametrize("name", ["crh3_car", "delhi_metro_car"])
def test_fixed_wheel_frequencies_match_closed_forms(name):
    p = FullCarParams.model_validate(PRESETS[name].table())
    computed = fixed_wheel_frequencies(build_full_car(p))
    cf = full_car_closed_form_frequencies(p)
    expect = np.sort([cf["body_bounce"], cf["body_pitch"], cf["bogie_bounce"], cf["bogie_antiphase"],
                      cf["bogie_pitch"], cf["bogie_pitch"]])
    np.testing.assert_allclose(computed, expect, rtol=1e-10)
    # massless-bogie approximations are close but not equal (the test would notice a swap)
    assert cf["bounce_approx"] == pytest.approx(cf["body_bounce"], rel=0.01)
    assert cf["pitch_approx"] == pytest.approx(cf["body_pitch"], rel=0.01)
    # the car body bounce of the §4 quarter car with fixed wheel equals the full car's
    q = quarter_car_values(p)
    from metrovib.vehicle import build_quarter_car
    from metrovib.vehicle.vehicle_params import QuarterCarParams
    fq = fixed_wheel_frequencies(build_quarter_car(QuarterCarParams.model_validate(q)))
    np.testing.assert_allclose(fq, [cf["body_bounce"], cf["bogie_bounce"]], rtol=1e-10)


# ------------------------------------------------------------------ frequency domain
def moving_receptance(EI, m, k, c, v, omega):
    """R(s): rail displacement at s (moving frame, + ahead) per unit harmonic load at s = 0,
    (1/2pi) ∫ e^{i xi s} / (EI xi^4 - m (w - v xi)^2 + k + i c (w - v xi)) d xi, by residues."""
    poly = np.array([EI, 0.0, -m * v**2, 2 * m * omega * v - 1j * c * v, k - m * omega**2 + 1j * c * omega])
    roots, dpoly = np.roots(poly), np.polyder(poly)

    def R(s):
        up = roots.imag > 0 if s >= 0 else roots.imag < 0
        sign = 1j if s >= 0 else -1j
        rk = roots[up]
        return sign * np.sum(np.exp(1j * rk * s) / np.polyval(dpoly, rk))

    return R, poly


def test_steady_state_wheel_forces_match_frequency_domain_solution():
    EI, m, kf, cf = RAIL["E"] * RAIL["I"], RAIL["mass_per_length"], 2.0e7, 6.0e4
    kc, v, lam, amp = 1.0e9, 20.0, 1.0, 1e-4
    car = dict(CRH3, bogie_spacing=8.0, wheelbase=1.8, secondary_damping=8e4)
    track = beam_track(100.0, 0.2, foundation={"stiffness": kf, "damping": cf})
    case = make_case(car, track, {"model": "linear", "stiffness": kc}, x_start=30.0, x_end=85.0)
    kap = 2 * np.pi / lam
    omega = kap * v
    model = build_model(case, profile=FadedProfile(lambda x: amp * np.cos(kap * np.asarray(x)), 30.0, 4.0))
    res = run_model(model)
    assert res.counters["liftoff_wheel_steps"] == 0
    t, p = res.time, res["contact_force"]
    last = t >= t[-1] - 1.0                             # 20 periods, after ~1.75 s of settling
    basis = np.column_stack([np.ones(last.sum()), np.cos(omega * t[last]), np.sin(omega * t[last])])
    coef, *_ = np.linalg.lstsq(basis, p[last], rcond=None)
    p_time = coef[1] - 1j * coef[2]                     # P = P0 + Re(p e^{i w t})
    fit = basis @ coef
    # harmonic steady state; what is left is mainly element passing (v / l = 100 Hz), ~1 %
    assert np.max(np.abs(fit - p[last])) < 2.5e-2 * np.max(np.abs(p_time))

    # independent solution: vehicle dynamic stiffness + contact springs + moving-frame receptances
    veh = build_full_car(FullCarParams.model_validate(car))
    dyn = veh.K - omega**2 * veh.M + 1j * omega * veh.C
    E = np.zeros((veh.n_dof, 4))
    E[veh.wheel_dofs, np.arange(4)] = 1.0
    wheel_compliance = E.T @ np.linalg.solve(dyn, E)    # wheel displacement per unit upward force
    R, poly = moving_receptance(EI, m, kf, cf, v, omega)
    o = veh.wheel_offsets
    rail = np.array([[R(o[j] - o[i]) for j in range(4)] for i in range(4)])   # x_i - x_j = o_j - o_i
    r_hat = amp * np.exp(1j * kap * model.x0)          # r at wheel i: Re(r_hat e^{i w t})
    p_freq = np.linalg.solve(np.eye(4) / kc + wheel_compliance + rail, r_hat)
    err = np.abs(p_time - p_freq) / np.abs(p_freq)      # amplitude and phase together
    assert np.max(err) < 2e-3, err
    # the residue integral is right (against quadrature) and the track coupling matters
    q = [quad(lambda x, f=f: f(1 / np.polyval(poly, x)), -np.inf, np.inf, limit=400)[0]
         for f in (np.real, np.imag)]
    assert R(0.0) == pytest.approx((q[0] + 1j * q[1]) / (2 * np.pi), rel=1e-4)
    uncoupled = np.linalg.solve(np.eye(4) / kc + wheel_compliance + np.diag(np.diag(rail)), r_hat)
    assert np.max(np.abs(uncoupled - p_freq) / np.abs(p_freq)) > 10 * np.max(err)


# ------------------------------------------------------------------ equivalences
def test_train_of_one_car_equals_the_car_alone():
    irr = fra()
    alone = run_model(build_model(make_case(CRH3, irregularity=irr)))
    train = run_model(build_model(make_case({"model": "train", "cars": [{"length": 25.0, "car": CRH3}]},
                                            irregularity=irr)))
    assert alone.vehicle_dofs == train.vehicle_dofs
    for key in ("contact_force", "wheel_position", "irregularity_at_wheel", "vehicle_displacement",
                "vehicle_acceleration", "rail_displacement_at_wheel"):
        np.testing.assert_allclose(train[key], alone[key], rtol=1e-12, atol=1e-15 * np.abs(alone[key]).max())


def test_zero_geometry_full_car_behaves_like_four_quarter_cars():
    eps = 1e-4                                          # m: wheelbase and bogie spacing -> 0
    car = dict(CRH3, bogie_spacing=eps, wheelbase=eps)
    q = quarter_car_values(FullCarParams.model_validate(CRH3))
    quarters = {"model": "train", "cars": [{"count": 4, "length": 0.0, "car": q}]}
    irr = fra(5)
    full = run_model(build_model(make_case(car, irregularity=irr)))
    four = run_model(build_model(make_case(quarters, irregularity=irr)))
    pf, pq = full["contact_force"], four["contact_force"]
    dyn = np.ptp(pq[:, 0])
    assert dyn > 0.05 * pq[0, 0]                        # the irregularity excites the wheels
    np.testing.assert_allclose(pf, pq, rtol=0, atol=2e-3 * dyn)
    vf, vq = full["vehicle_displacement"], four["vehicle_displacement"]
    names = full.vehicle_dofs
    for dof, qdof in (("car0.body_bounce", "car0.car_body"), ("car0.bogie0_bounce", "car0.bogie"),
                      ("car0.bogie1_bounce", "car2.bogie"), ("car0.wheel3", "car3.wheel")):
        a, b = vf[:, names.index(dof)], vq[:, four.vehicle_dofs.index(qdof)]
        np.testing.assert_allclose(a, b, rtol=0, atol=2e-3 * np.ptp(b) + 1e-12)


def write_dips(path, xs, depth=2e-3, width=0.3):
    """A profile CSV with cosine dips (r < 0) of ``depth`` and ``width`` centred at ``xs``."""
    x = np.arange(0.0, 60.0 + 1e-9, 0.005)
    r = np.zeros_like(x)
    for xc in xs:
        inside = np.abs(x - xc) < width / 2
        r[inside] -= depth / 2 * (1 + np.cos(2 * np.pi * (x[inside] - xc) / width))
    np.savetxt(path, np.column_stack([x, r]), delimiter=",", header="x,r", comments="")


def test_exact_and_fixed_point_agree_through_liftoff_at_two_wheels(tmp_path):
    # dips 2.5 m apart (the wheelbase): wheels 0 and 1 enter them together and lift off together
    write_dips(tmp_path / "dips.csv", [35.0, 32.5], depth=1e-3)
    irr = {"model": "profile", "file": "dips.csv"}
    results = {}
    for solver in ("exact", "fixed_point"):
        data = make_case(CRH3, x_start=30.0, x_end=39.0).to_dict()
        data["irregularity"] = irr
        data["contact"]["solver"] = solver
        data["contact"]["tolerance"] = 1e-12
        results[solver] = run_model(build_model(case_from_dict(data, tmp_path)))
    p = results["exact"]["contact_force"]
    lifted = p <= 0.0
    assert np.any(lifted[:, 0] & lifted[:, 1])          # simultaneous loss of contact at two wheels
    assert not np.any(lifted[:, 2:])                    # rear bogie's wheels have not reached the dips
    assert np.all(p[-100:] > 0.0)                       # and contact is regained
    np.testing.assert_allclose(results["fixed_point"]["contact_force"], p, rtol=0, atol=1e-6 * p[0, 0])
    np.testing.assert_allclose(results["fixed_point"]["vehicle_displacement"],
                               results["exact"]["vehicle_displacement"], rtol=1e-9, atol=1e-12)


def test_compiled_and_reference_engines_agree_for_a_mixed_train():
    q = quarter_car_values(FullCarParams.model_validate(CRH3))
    train = {"model": "train", "cars": [{"length": 25.0, "car": CRH3}, {"count": 2, "length": 5.0, "car": q}]}
    case = make_case(train, beam_track(50.0, 0.5), irregularity=fra(7), x_start=31.0, x_end=33.0)
    model = build_model(case)
    fast, slow = run_model(model, "compiled"), run_model(model, "reference")
    assert fast["contact_force"].shape == (model.n_steps + 1, 6)
    np.testing.assert_allclose(fast["contact_force"], slow["contact_force"], rtol=1e-8)
    np.testing.assert_allclose(fast["vehicle_displacement"], slow["vehicle_displacement"],
                               rtol=1e-8, atol=1e-14)
    # every wheel sees the irregularity at its own position
    np.testing.assert_allclose(fast["irregularity_at_wheel"], model.profile(fast["wheel_position"]),
                               atol=1e-9)
    first_quarter = 19.875 / 2 + 25 / 2 + 5 / 2         # car centres (L_i + L_i+1) / 2 apart
    np.testing.assert_allclose(fast["wheel_position"][0, 0] - fast["wheel_position"][0],
                               [0, 2.5, 17.375, 19.875, first_quarter, first_quarter + 5])
    ds = fast.to_xarray()
    assert ds.sizes["wheel"] == 6 and ds.sizes["vehicle_dof"] == 16
    assert "car2.wheel" in list(ds["vehicle_dof"].values)


# ------------------------------------------------------------------ case checks and presets
def test_track_length_check_reports_the_needed_length():
    case = load_case(EXAMPLES / "delhi_metro_train.toml")
    span = float(build_train(case.vehicle).wheel_offsets.max())
    assert span == pytest.approx(129.4)
    needed = required_track_length(case.vehicle, case.run.x_end - case.run.x_start,
                                   case.run.x_start - span)
    assert needed == pytest.approx(case.run.x_end) and needed <= case.track.length
    assert case_from_dict(tomllib.loads(case.to_toml()), case.base_dir) == case   # resolved train
    x_probe = case.output.probes[0].x                  # the whole train passes the probes
    assert case.run.x_start < x_probe < case.run.x_end - span
    with pytest.raises(CaseError, match=r"run.x_end: .* track.length >= 310.000 m"):
        case.updated({"track.length": 300.0})
    with pytest.raises(CaseError, match=r"run.x_start: .*x_start >= 129.400 m.* >= 229.400 m"):
        case.updated({"run.x_start": 100.0, "run.x_end": 200.0})


def test_presets_expand_with_overrides_and_round_trip():
    data = load_case(EXAMPLES / "crh3_full_car.toml").to_dict()
    assert data["vehicle"] == {**CRH3, "primary_damping": CRH3["primary_damping"], "car_body_cg_offset": 0.0}
    data["vehicle"] = {"preset": "crh3_car", "car_body_mass": 50000.0}
    case = case_from_dict(data)
    assert case.vehicle.car_body_mass == 50000.0 and case.vehicle.wheelbase == 2.5
    assert case_from_dict(case.to_dict()) == case        # the resolved case carries every value
    # train entries: preset at the entry (length from the preset) or in the car table, overrides
    v = apply_presets({"model": "train", "cars": [
        {"count": 2, "preset": "delhi_metro_car", "car": {"wheelset_mass": 1400.0}},
        {"length": 25.0, "car": {"preset": "crh3_quarter_car"}}]})
    assert v["cars"][0]["length"] == 22.42 and v["cars"][0]["car"]["wheelset_mass"] == 1400.0
    assert v["cars"][0]["car"]["bogie_mass"] == 3800.0 and v["cars"][1]["car"]["model"] == "quarter_car"
    assert TrainParams.model_validate(v).n_cars == 3
    with pytest.raises(CaseError, match=r"vehicle.preset: 'ice9' is not a known preset; allowed: 'crh3_car'"):
        case_from_dict({**data, "vehicle": {"preset": "ice9"}})
    with pytest.raises(CaseError, match=r"vehicle.model: 'quarter_car' contradicts preset 'crh3_car'"):
        case_from_dict({**data, "vehicle": {"preset": "crh3_car", "model": "quarter_car"}})
    with pytest.raises(CaseError, match=r"vehicle.wheelbaze: unknown key"):
        case_from_dict({**data, "vehicle": {"preset": "crh3_car", "wheelbaze": 2.0}})


def test_every_preset_value_has_a_flagged_source():
    flags = ("[V]", "[V-code]", "[C", "[U", "[GUESS")
    for p in PRESETS.values():
        for key, val in p.values.items():
            assert any(f in val.source for f in flags), (p.name, key)
        s = preset_summary(p)
        assert s["wheels"] >= 1 and s["axle_load_t"] > 0
    assert PRESETS["crh3_quarter_car"].table() == quarter_car_values(FullCarParams.model_validate(CRH3))
    guessed = [k for k, v in PRESETS["delhi_metro_car"].values.items() if "GUESS" in v.source]
    assert "wheelbase" in guessed and "primary_stiffness" in guessed


def test_presets_command_lists_presets():
    import typer
    from typer.testing import CliRunner

    from metrovib.cli.preset_commands import presets

    app = typer.Typer()
    app.command()(presets)
    app.callback()(lambda: None)
    out = CliRunner().invoke(app, ["presets"])
    assert out.exit_code == 0, out.output
    for name in PRESETS:
        assert name[:12] in out.output
    assert "16.00 t" in out.output and "24" in out.output
    one = CliRunner().invoke(app, ["presets", "delhi_metro_car"])
    assert one.exit_code == 0 and "GUESS" in one.output and "22.42" in one.output
    bad = CliRunner().invoke(app, ["presets", "nope"])
    assert bad.exit_code == 2


def test_crh3_full_car_example_runs():
    case = load_case(EXAMPLES / "crh3_full_car.toml").updated({"run.x_end": 30.0})
    res = metrovib.simulate(case)
    p = res["contact_force"]
    assert p.shape[1] == 4 and res.counters["static_contact_force"] == pytest.approx(76.0e3, rel=1e-3)
    assert np.all(p > 0.5 * p[0]) and np.all(p < 1.5 * p[0])
