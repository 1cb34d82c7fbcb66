"""Wheel-rail contact: the laws, the per-step contact solvers, the static start and whole runs.

Conventions (docs/model.md §1, §5): displacements + downward, irregularity r + upward,
``delta = z_w - z_r + r``, Hertz ``P = (delta / G)^1.5`` for delta > 0 and P = 0 otherwise.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import metrovib
from metrovib.vehicle.contact import ContactLaw, build_contact
from metrovib.engine.contact_solvers import (solve_exact, solve_exact_reference, solve_fixed_point,
                                             solve_fixed_point_reference)
from metrovib.vehicle.vehicle_params import HertzParams, LinearParams

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
G_N = 9.81


def paper(speed: int = 40):
    return metrovib.load_case(EXAMPLES / f"paper_{speed}ms.toml")


def static_load(case) -> float:
    v = case.vehicle
    return (v.car_body_mass + v.bogie_mass + v.wheel_mass) * case.run.gravity


def rel_err(a, b, axis=0):
    """max |a - b| / max |b| (per column)."""
    a, b = np.asarray(a), np.asarray(b)
    return np.max(np.abs(a - b), axis=axis) / np.max(np.abs(b), axis=axis)


def near_probes(x):
    return [{"layer": lay, "x": x} for lay in ("rail", "slab", "base")]


# ------------------------------------------------------------------ 1. contact laws
def test_hertz_static_compression_and_stiffness_of_model_notes():
    """docs/model.md §5: P0 = 70 kN, R = 0.43 m conical -> delta0 ~ 0.088 mm, k_H ~ 1.2e9 N/m."""
    p0 = 70e3
    params = HertzParams(wheel_radius=0.43, tread="conical")
    g = params.hertz_constant
    law = build_contact(params)
    assert law.exponent == 1.5
    assert law.coefficient == pytest.approx(g ** -1.5, rel=1e-14)
    delta0 = law.compression(p0)
    assert delta0 == pytest.approx(g * p0 ** (2 / 3), rel=1e-13)
    assert delta0 == pytest.approx(0.088e-3, rel=0.01)                      # 0.08802 mm
    k_h = law.stiffness(delta0)
    assert k_h == pytest.approx(1.5 * p0 ** (1 / 3) / g, rel=1e-12)
    assert k_h == pytest.approx(1.2e9, rel=0.01)                            # 1.193e9 N/m
    h = 1e-9 * delta0                                                       # central difference
    dfdd = (law.force(delta0 + h) - law.force(delta0 - h)) / (2 * h)
    assert dfdd == pytest.approx(k_h, rel=1e-6)
    assert law.force(delta0) == pytest.approx(p0, rel=1e-13)


@pytest.mark.parametrize("tread, a, b", [("conical", 4.57, 0.149), ("worn", 3.86, 0.115)])
@pytest.mark.parametrize("radius", [0.3, 0.43, 0.46, 0.5])
def test_hertz_constant_from_wheel_radius(tread, a, b, radius):
    params = HertzParams(wheel_radius=radius, tread=tread)
    assert params.hertz_constant == pytest.approx(a * radius ** -b * 1e-8, rel=1e-14)
    law = build_contact(params)
    assert law.coefficient == pytest.approx(params.hertz_constant ** -1.5, rel=1e-14)
    # a larger wheel is stiffer (smaller G); a worn (conformal) tread is stiffer than a new one
    assert HertzParams(wheel_radius=1.1 * radius, tread=tread).hertz_constant < params.hertz_constant
    assert HertzParams(wheel_radius=radius, tread="worn").hertz_constant < \
        HertzParams(wheel_radius=radius, tread="conical").hertz_constant


def test_hertz_constant_given_directly_and_values_at_043():
    assert HertzParams(G=5.18e-8).hertz_constant == 5.18e-8
    assert HertzParams(wheel_radius=0.43).hertz_constant == pytest.approx(5.1824e-8, rel=1e-4)
    assert HertzParams(wheel_radius=0.43, tread="worn").hertz_constant == pytest.approx(4.2534e-8, rel=1e-4)


@pytest.mark.parametrize("law", [ContactLaw(5.18e-8 ** -1.5, 1.5), build_contact(LinearParams(stiffness=1.2e9))],
                         ids=["hertz", "linear"])
def test_inverse_law_round_trip_and_loss_of_contact(law):
    forces = np.concatenate([[0.0, 1e-3, 1.0], np.geomspace(10.0, 5e5, 50)])
    np.testing.assert_allclose(law.force(law.compression(forces)), forces, rtol=1e-13, atol=0)
    deltas = np.geomspace(1e-9, 1e-3, 40)
    np.testing.assert_allclose(law.compression(law.force(deltas)), deltas, rtol=1e-13, atol=0)
    # loss of contact: no tension, no stiffness
    assert np.all(law.force([-1e-3, -1e-12, 0.0]) == 0.0)
    assert np.all(law.stiffness([-1e-3, -1e-12, 0.0]) == 0.0)
    assert np.all(np.diff(law.force(deltas)) > 0)


# ------------------------------------------------------------------ 2. per-step solvers
HERTZ = ContactLaw(5.18e-8 ** -1.5, 1.5)
P_SCALE = 7e4


def random_problem(rng, n, lifted, scale=2e-10):
    """A random SPD compliance ``C`` [m/N] (eigenvalues in ~[1, 5] x scale) and free compressions
    ``d0`` [m] of the size of a Hertz static compression; ``lifted`` sends ~30 % of the wheels (at
    least one) off the rail with d0 < 0."""
    a = rng.normal(size=(n, n))
    cm = scale * (a @ a.T / n + np.eye(n))
    d0 = rng.uniform(0.3, 1.5, n) * 1e-4
    if lifted:
        off = rng.random(n) < 0.3
        off[rng.integers(n)] = True
        d0[off] = -rng.uniform(1e-6, 1e-4, off.sum())
    return d0, cm


def check_contact_solution(p, d0, cm, law, rtol):
    """Residual of ``P = f(d0 - C P)`` and complementarity (P = 0 exactly iff delta <= 0)."""
    delta = d0 - cm @ p
    scale = max(np.max(p), 1.0)
    assert np.max(np.abs(p - law.force(delta))) <= rtol * scale
    assert np.all(p >= 0.0)
    assert np.all(delta[p == 0.0] <= 0.0)
    assert np.all(delta[p > 0.0] > 0.0)


@pytest.mark.parametrize("lifted", [False, True], ids=["all-in-contact", "some-lifted"])
@pytest.mark.parametrize("n", [1, 2, 3, 5, 8, 13, 24])
def test_solve_exact_matches_brentq_reference(n, lifted):
    rng = np.random.default_rng(1000 * n + lifted)
    worst = 0.0
    for _ in range(4):
        d0, cm = random_problem(rng, n, lifted)
        p = np.zeros(n)
        it = solve_exact(d0, cm, *HERTZ.per_wheel(d0.size), p)
        ref = solve_exact_reference(d0, cm, *HERTZ.per_wheel(d0.size))
        assert it >= 0                                  # converged (a negative count = not converged)
        if np.any(ref > 0):
            assert it > 0
        worst = max(worst, np.max(np.abs(p - ref)) / max(np.max(ref), 1.0))
        check_contact_solution(p, d0, cm, HERTZ, rtol=1e-14)           # measured <= 1.1e-15
        np.testing.assert_array_equal(p == 0.0, ref == 0.0)
        if lifted:
            assert np.any(p == 0.0)
        else:
            assert np.all(p > 0.0)
    assert worst <= 1e-12                                                # measured <= 8e-16


def test_solve_exact_linear_law_and_warm_start():
    """The same solver for the linear unilateral spring, from a cold and from a warm start."""
    law = build_contact(LinearParams(stiffness=1.2e9))
    rng = np.random.default_rng(7)
    for n in (1, 4, 16):
        d0, cm = random_problem(rng, n, lifted=True)
        cold = np.zeros(n)
        solve_exact(d0, cm, *law.per_wheel(d0.size), cold)
        warm = cold * (1 + 0.1 * rng.standard_normal(n))
        warm[warm < 0] = 0.0
        solve_exact(d0, cm, *law.per_wheel(d0.size), warm)
        ref = solve_exact_reference(d0, cm, *law.per_wheel(d0.size))
        for p in (cold, warm):
            np.testing.assert_allclose(p, ref, rtol=0, atol=1e-12 * ref.max())
            check_contact_solution(p, d0, cm, law, rtol=1e-14)


@pytest.mark.parametrize("n", [1, 3, 12, 24])
def test_fixed_point_converges_to_the_exact_solution_within_tolerance(n):
    rng = np.random.default_rng(n)
    tol = 1e-10
    for lifted in (False, True):
        d0, cm = random_problem(rng, n, lifted, scale=5e-11)   # k_H * lambda_max(C) ~ 0.3 < 1
        exact = solve_exact_reference(d0, cm, *HERTZ.per_wheel(d0.size))
        p = np.zeros(n)
        it = solve_fixed_point(d0, cm, *HERTZ.per_wheel(d0.size), p, tol, 500, 1.0, P_SCALE)
        assert 1 <= it <= 500
        if np.any(exact > 0):
            assert it > 1
        scale = max(exact.max(), P_SCALE)
        assert np.max(np.abs(p - exact)) <= 10 * tol * scale
        p_ref, it_ref = solve_fixed_point_reference(d0, cm, *HERTZ.per_wheel(d0.size), np.zeros(n), tol, 500, 1.0, P_SCALE)
        assert it_ref == it
        np.testing.assert_allclose(p, p_ref, rtol=0, atol=1e-12 * scale)


def stiff_scalar_problem(ck=1.5, p_star=7e4):
    """One wheel whose compliance times the Hertz tangent stiffness at the root is ``ck``: the
    plain iteration's error is multiplied by ~ -ck per iteration (diverges for ck > 1)."""
    k_h = HERTZ.stiffness(HERTZ.compression(p_star))
    c = ck / k_h
    d0 = HERTZ.compression(p_star) + c * p_star
    return np.array([d0]), np.array([[c]]), p_star


def test_fixed_point_diverges_without_relaxation_and_reports_negative_count():
    d0, cm, p_star = stiff_scalar_problem()
    p = np.array([0.9 * p_star])
    it = solve_fixed_point(d0, cm, *HERTZ.per_wheel(d0.size), p, 1e-10, 200, 1.0, P_SCALE)
    assert it == -200
    _, it_ref = solve_fixed_point_reference(d0, cm, *HERTZ.per_wheel(d0.size), np.array([0.9 * p_star]), 1e-10, 200, 1.0, P_SCALE)
    assert it_ref == -200
    # the same problem: relaxation 0.5 makes the map a contraction (factor 0.5 - 0.5 * 1.5 = -0.25)
    p = np.array([0.9 * p_star])
    it = solve_fixed_point(d0, cm, *HERTZ.per_wheel(d0.size), p, 1e-10, 200, 0.5, P_SCALE)
    assert 0 < it < 60
    assert p[0] == pytest.approx(p_star, rel=1e-9)
    # and the exact solver does not care
    p = np.zeros(1)
    assert solve_exact(d0, cm, *HERTZ.per_wheel(d0.size), p) > 0
    assert p[0] == pytest.approx(p_star, rel=1e-13)


def test_fixed_point_divergence_in_a_run_raises():
    """dt = 5e-4 s makes the step compliance large enough for the plain iteration to diverge;
    relaxation 0.5 rescues it and then agrees with the exact solver."""
    case = paper(40).updated({"run.dt": 5e-4, "run.x_end": 7.0, "contact.solver": "fixed_point"})
    for engine in ("compiled", "reference"):
        with pytest.raises(metrovib.SimulationError, match="did not converge"):
            metrovib.simulate(case, engine=engine)
    relaxed = metrovib.simulate(case.updated({"contact.relaxation": 0.5}))
    exact = metrovib.simulate(case.updated({"contact.solver": "exact"}))
    p0 = static_load(case)
    assert np.max(np.abs(relaxed["contact_force"] - exact["contact_force"])) <= 1e-8 * p0
    assert relaxed.counters["contact_iterations_max"] > 5


# ------------------------------------------------------------------ 3. static equilibrium
def test_static_equilibrium_of_the_paper_case():
    case = paper(40).updated({"run.x_end": 6.0, "output.probes": near_probes(5.0)})
    model = metrovib.build_model(case)
    st = model.static
    v = case.vehicle
    p0 = static_load(case)
    assert p0 == pytest.approx((5975.0 + 875.0 + 900.0) * G_N)
    assert st.contact_force[0] == pytest.approx(p0, rel=1e-9)
    zc, zb, zw = st.vehicle
    # spring forces carry the weight above them
    assert v.secondary_stiffness * (zc - zb) == pytest.approx(v.car_body_mass * G_N, rel=1e-9)
    assert v.primary_stiffness * (zb - zw) == pytest.approx((v.car_body_mass + v.bogie_mass) * G_N, rel=1e-9)
    # Hertz compression carries the wheel load: delta = z_w - z_r + r = G P0^(2/3)
    tr = model.track
    x_w = case.run.x_start
    n_w = tr.load_vector("rail", x_w)
    z_r = n_w @ st.track
    delta = zw - z_r + model.r_wheels[0, 0]
    assert delta == pytest.approx(case.contact.hertz_constant * p0 ** (2 / 3), rel=1e-9)
    # track equilibrium K u = N P0 and downward (positive) deflection of every layer under the wheel
    res = tr.K @ st.track - n_w * p0
    assert np.max(np.abs(res)) <= 1e-9 * p0
    assert 0.3e-3 < z_r < 1.0e-3                                  # 0.587 mm for this track
    for layer in ("slab", "base"):
        assert tr.load_vector(layer, x_w) @ st.track > 0
    assert zc > zb > zw > z_r > 0
    # the result starts from that state
    res_run = metrovib.simulate(case)
    assert res_run["contact_force"][0, 0] == pytest.approx(p0, rel=1e-9)
    assert res_run["displacement"][0, 0] == pytest.approx(z_r, rel=1e-9)
    np.testing.assert_allclose(res_run["vehicle_displacement"][0], st.vehicle, rtol=1e-12)
    assert np.all(res_run["velocity"][0] == 0) and np.all(res_run["acceleration"][0] == 0)


def test_start_from_equilibrium_has_no_start_up_transient():
    """Smooth rail: the wheel load departs from P0 only by the O(speed) damping effect of motion
    (measured 1.35e-4 P0 per m/s over 500 steps); a start from zero would be off by ~P0."""
    devs = {}
    for speed in (1.0, 0.01):
        case = paper(40).updated({"irregularity": {"model": "none"}, "run.speed": speed,
                                  "run.x_end": 5.0 + 500 * speed * 1e-4})
        p0 = static_load(case)
        res = metrovib.simulate(case)
        assert res.counters["n_steps"] == 500
        devs[speed] = np.max(np.abs(res["contact_force"][:, 0] - p0)) / p0
    assert devs[1.0] < 1e-3
    assert devs[0.01] < 1e-5
    assert devs[0.01] < 0.02 * devs[1.0]            # vanishes with the speed: no jump at t = 0


# ------------------------------------------------------------------ 4. exact vs fixed point in a run
def test_exact_and_fixed_point_runs_agree():
    case = paper(40).updated({"run.x_end": 17.0})                    # 3000 steps
    exact = metrovib.simulate(case)
    tol = 1e-10
    fp = metrovib.simulate(case.updated({"contact.solver": "fixed_point", "contact.tolerance": tol}))
    n = exact.counters["n_steps"]
    assert n >= 3000
    p0 = static_load(case)
    diff = np.max(np.abs(fp["contact_force"] - exact["contact_force"])) / p0
    assert diff <= 10 * tol                                           # measured 2.3e-11
    assert fp.counters["contact_iterations"] > n                       # measured ~8 per step
    assert fp.counters["contact_iterations_max"] >= 2
    assert exact.counters["contact_iterations"] > 0
    # the history is not trivially constant (so the comparison means something)
    assert np.ptp(exact["contact_force"]) > 0.05 * p0


# ------------------------------------------------------------------ 5. loss of contact
BUMP_X = 8.0


@pytest.fixture(scope="module")
def bump_case(tmp_path_factory):
    """A 1 mm, 0.3 m long triangular bump at x = 8 m, 40 m/s: the wheel flies after it."""
    d = tmp_path_factory.mktemp("bump")
    x = [0.0, BUMP_X, BUMP_X + 0.15, BUMP_X + 0.3, 120.0]
    r = [0.0, 0.0, 1.0e-3, 0.0, 0.0]
    (d / "bump.csv").write_text("x,r\n" + "".join(f"{a},{b}\n" for a, b in zip(x, r)))
    data = paper(40).to_dict()
    data["irregularity"] = {"model": "profile", "file": "bump.csv"}     # relative to base_dir
    data["run"]["x_end"] = 11.0                                          # 1500 steps
    data["output"]["probes"] = near_probes(8.4)
    return metrovib.case_from_dict(data, d)


@pytest.fixture(scope="module")
def bump_runs(bump_case):
    fp = bump_case.updated({"contact.solver": "fixed_point", "contact.tolerance": 1e-10})
    return {("exact", "compiled"): metrovib.simulate(bump_case),
            ("exact", "reference"): metrovib.simulate(bump_case, engine="reference"),
            ("fixed_point", "compiled"): metrovib.simulate(fp),
            ("fixed_point", "reference"): metrovib.simulate(fp, engine="reference")}


def test_loss_of_contact_force_is_zero_exactly_when_lifted(bump_case, bump_runs):
    res = bump_runs[("exact", "compiled")]
    p = res["contact_force"][:, 0]
    lifted = p == 0.0
    n_lift = res.counters["liftoff_wheel_steps"]
    assert n_lift > 5                                               # measured 25 steps (0.1 m)
    assert np.count_nonzero(lifted) == n_lift                        # every = 1, step 0 in contact
    assert np.all(p[~lifted] > 0.0)
    assert res.counters["contact_force_min"] == 0.0
    assert res.counters["contact_force_max"] > 1.5 * static_load(bump_case)      # 161 kN on the bump
    x_lift = res["wheel_position"][lifted, 0]
    assert BUMP_X < x_lift.min() and x_lift.max() < BUMP_X + 1.0         # just after the bump
    # the compression from the recorded state: <= 0 while lifted, Hertz law while in contact
    delta = (res["vehicle_displacement"][:, 2] - res["rail_displacement_at_wheel"][:, 0]
             + res["irregularity_at_wheel"][:, 0])
    assert np.all(delta[lifted] <= 0.0)
    assert np.all(delta[~lifted] > 0.0)
    g = bump_case.contact.hertz_constant
    hertz = np.maximum(delta, 0.0) ** 1.5 / g ** 1.5
    assert np.max(np.abs(p - hertz)) <= 1e-9 * static_load(bump_case)


@pytest.mark.parametrize("key", [("exact", "reference"), ("fixed_point", "compiled"), ("fixed_point", "reference")])
def test_loss_of_contact_solvers_and_engines_agree(bump_case, bump_runs, key):
    base, other = bump_runs[("exact", "compiled")], bump_runs[key]
    p0 = static_load(bump_case)
    assert other.counters["liftoff_wheel_steps"] == base.counters["liftoff_wheel_steps"]
    np.testing.assert_array_equal(other["contact_force"] == 0, base["contact_force"] == 0)
    assert np.max(np.abs(other["contact_force"] - base["contact_force"])) <= 1e-9 * p0   # ~6e-11
    for name in ("displacement", "velocity", "acceleration"):
        assert np.all(rel_err(other[name], base[name]) <= 1e-9), name


def test_loss_of_contact_with_linear_contact_spring(bump_case):
    case = bump_case.updated({"contact": {"model": "linear", "stiffness": 1.2e9}})
    res = metrovib.simulate(case)
    ref = metrovib.simulate(case, engine="reference")
    p = res["contact_force"][:, 0]
    assert res.counters["liftoff_wheel_steps"] > 0
    assert res.counters["liftoff_wheel_steps"] == np.count_nonzero(p == 0.0)
    assert np.all(p[p != 0] > 0)
    np.testing.assert_array_equal(p == 0, ref["contact_force"][:, 0] == 0)
    assert np.max(np.abs(p - ref["contact_force"][:, 0])) <= 1e-9 * static_load(case)
    delta = (res["vehicle_displacement"][:, 2] - res["rail_displacement_at_wheel"][:, 0]
             + res["irregularity_at_wheel"][:, 0])
    np.testing.assert_allclose(p, 1.2e9 * np.maximum(delta, 0), rtol=0, atol=1e-9 * static_load(case))


# ------------------------------------------------------------------ 6. compiled vs reference engine
def compare_engines(case, rtol=1e-9):
    fast = metrovib.simulate(case, engine="compiled")
    slow = metrovib.simulate(case, engine="reference")
    assert fast.counters["engine"] == "compiled" and slow.counters["engine"] == "reference"
    np.testing.assert_array_equal(fast.time, slow.time)
    errs = {"contact_force": float(np.max(rel_err(fast["contact_force"], slow["contact_force"])))}
    for name in ("displacement", "velocity", "acceleration"):
        errs[name] = float(np.max(rel_err(fast[name], slow[name])))
        assert np.all(np.max(np.abs(slow[name]), axis=0) > 0), name        # probes see the load
    for name, e in errs.items():
        assert e <= rtol, (name, errs)
    return fast, slow, errs


def test_engines_agree_on_the_paper_case():
    case = paper(40).updated({"run.x_end": 11.0, "output.probes": near_probes(8.0)})   # 1500 steps
    fast, _, errs = compare_engines(case)                                # measured <= 1.5e-10
    assert fast.counters["n_steps"] == 1500
    assert np.max(np.abs(fast["acceleration"][:, 0])) > 1.0          # the rail rings as the wheel passes


def test_engines_agree_on_the_loss_of_contact_case(bump_runs):
    fast, slow = bump_runs[("exact", "compiled")], bump_runs[("exact", "reference")]
    assert np.max(rel_err(fast["contact_force"], slow["contact_force"])) <= 1e-9
    for name in ("displacement", "velocity", "acceleration"):
        assert np.all(rel_err(fast[name], slow[name]) <= 1e-9), name


def test_engines_agree_on_a_beam_with_a_moving_force():
    case = metrovib.case_from_dict({
        "name": "beam-moving-force",
        "track": {"model": "beam", "length": 30.0, "element_length": 0.5,
                  "rayleigh": {"alpha": 0.5, "beta": 2e-5},
                  "rail": {"E": 2.059e11, "I": 3.217e-5, "mass_per_length": 60.64},
                  "foundation": {"stiffness": 5e7, "damping": 5e4},
                  "supports": {"stiffness": 6e7, "damping": 4.77e4}},
        "vehicle": {"model": "moving_force", "force": 1e5},
        "run": {"speed": 30.0, "dt": 1e-4, "x_start": 5.0, "x_end": 10.0},
        "output": {"probes": [{"layer": "rail", "x": 7.5}, {"layer": "rail", "x": 9.25}]}})
    fast, slow, _ = compare_engines(case)
    assert np.all(fast["contact_force"] == 1e5) and np.all(slow["contact_force"] == 1e5)
    assert fast["vehicle_displacement"].shape == (fast.time.size, 0)
    assert fast.counters["liftoff_wheel_steps"] == 0


# ------------------------------------------------------------------ 7. the paper's speed trend
@pytest.fixture(scope="module")
def full_paper_runs():
    """The full paper cases (110,000 and 27,500 steps), same FRA class-6 sample (seed 1)."""
    return {v: metrovib.simulate(paper(v)) for v in (10, 40)}


def midpoint_rail_probe(res):
    k = [i for i, (lay, x) in enumerate(zip(res.probe_layer, res.probe_x)) if lay == "rail" and x == 60.0]
    assert k, "the paper cases probe the rail at x = 60 m"
    return k[0]


def test_full_paper_runs_use_the_same_irregularity(full_paper_runs):
    r10, r40 = full_paper_runs[10], full_paper_runs[40]
    assert r10.counters["n_steps"] == 110_000 and r40.counters["n_steps"] == 27_500
    np.testing.assert_allclose(r10["wheel_position"][::4], r40["wheel_position"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(r10["irregularity_at_wheel"][::4], r40["irregularity_at_wheel"],
                               rtol=0, atol=1e-12)
    assert r10.counters["liftoff_wheel_steps"] == r40.counters["liftoff_wheel_steps"] == 0


def test_wheel_rail_force_and_rail_response_grow_with_speed(full_paper_runs):
    r10, r40 = full_paper_runs[10], full_paper_runs[40]
    p10, p40 = r10["contact_force"][:, 0], r40["contact_force"][:, 0]
    # measured: peak 77.17 -> 81.35 kN, std 0.37 -> 1.9 kN (P0 = 76.03 kN)
    assert p40.max() > p10.max() > p10[0]
    assert r40.counters["contact_force_max"] == pytest.approx(p40.max(), rel=1e-12)
    assert np.std(p40) > 2 * np.std(p10)
    assert p40.min() < p10.min()
    # the peak rail deflection under the moving wheel: 0.600 -> 0.628 mm
    assert r40["rail_displacement_at_wheel"].max() > r10["rail_displacement_at_wheel"].max()
    # rail mid-point acceleration: 0.22 -> 3.1 m/s^2
    k = midpoint_rail_probe(r10)
    assert np.abs(r40["acceleration"][:, k]).max() > 5 * np.abs(r10["acceleration"][:, k]).max()


def test_relaxed_fixed_point_gives_exact_zero_in_lift_off():
    """With relaxation the iterate only decays towards 0; the returned force is the law's value."""
    from metrovib.vehicle.contact import ContactLaw
    from metrovib.engine.contact_solvers import solve_fixed_point, solve_fixed_point_reference

    law = ContactLaw(5.18e-8 ** -1.5, 1.5)
    d0 = np.array([-1e-5, 2e-4])
    cm = np.array([[1e-10, 1e-12], [1e-12, 1e-10]])
    p = np.array([5e4, 5e4])
    it = solve_fixed_point(d0, cm, *law.per_wheel(d0.size), p, 1e-10, 500, 0.5, 7e4)
    assert it > 0 and p[0] == 0.0 and p[1] > 0
    q, it_ref = solve_fixed_point_reference(d0, cm, *law.per_wheel(d0.size), np.array([5e4, 5e4]), 1e-10, 500, 0.5, 7e4)
    assert it_ref == it and q[0] == 0.0
    np.testing.assert_allclose(q, p, rtol=1e-12)
