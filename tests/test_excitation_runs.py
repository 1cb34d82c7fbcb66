"""Local defects and several sources in the time domain: sums, engines, Jenkins P2, wheel flats.

- several ``[[irregularity]]`` sources give exactly the run of their sum given as one ``profile``
  source (bit for bit), and each source's share is in the result;
- compiled vs reference engine on a case with a wheel flat, a dipped joint and lift-off;
- the P2 force after a dipped joint against Jenkins et al.'s formula with the equivalent track
  mass, stiffness and damping fitted to the model's own receptance;
- a rounded wheel flat on a very stiff track loses contact near the rigid-track estimate from its
  curvature; a new flat (a kink in the wheel-centre path) at a far lower speed; impact forces grow
  with flat length and, above the low-speed range, with speed.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

import metrovib
from metrovib.assess import receptance as R
from metrovib.excitation import jenkins_p2, rounded_flat_liftoff_speed
from metrovib.model import build_model

RAIL = {"E": 2.059e11, "I": 3.217e-5, "mass_per_length": 60.64}
VEHICLE = {"model": "quarter_car", "car_body_mass": 5975.0, "bogie_mass": 1240.0, "wheel_mass": 900.0,
           "secondary_stiffness": 1.6e5, "secondary_damping": 1.5e4, "primary_stiffness": 1.3e6,
           "primary_damping": 1.5e4}
MU = 900.0                                            # unsprung mass [kg]: the wheel under a soft primary spring


def case(track_length=40.0, foundation=(1.0e8, 4.0e4), irregularity=None, **run):
    data = {"track": {"model": "beam", "length": track_length, "element_length": 0.1, "rail": RAIL,
                      "foundation": {"stiffness": foundation[0], "damping": foundation[1]}},
            "vehicle": VEHICLE, "contact": {"model": "hertz", "wheel_radius": 0.43},
            "irregularity": irregularity or {"model": "none"},
            "run": {"speed": 20.0, "dt": 2e-5, "x_start": 10.0, "x_end": 16.0, **run},
            "output": {"probes": [{"layer": "rail", "x": 0.5 * track_length}]}}
    return metrovib.case_from_dict(data)


JOINT = {"model": "dipped_joint", "x": 12.0, "shape": "cosine", "depth": 1.5e-3, "length": 0.3}
FLAT = {"model": "wheel_flat", "wheel": 0, "length": 0.05, "kind": "new", "first_contact": 1.2}
FRA = {"model": "fra", "grade": 6, "seed": 3, "wavelength_max": 30.0, "fade_in": 1.0}


def test_several_sources_equal_their_sum_as_one_profile_bit_for_bit(tmp_path):
    multi = case(irregularity=[FRA, JOINT, FLAT], x_end=13.5)
    a = metrovib.simulate(multi)
    parts = a["irregularity_by_source"]
    assert parts.shape == a["irregularity_at_wheel"].shape + (3,)
    assert a.source_names == ["irregularity[0]: fra", "irregularity[1]: dipped_joint", "irregularity[2]: wheel_flat"]
    np.testing.assert_array_equal(parts[:, :, 0] + parts[:, :, 1] + parts[:, :, 2], a["irregularity_at_wheel"])
    # the joint's share is its cosine dip, the flat's is zero before its first contact
    x = a["wheel_position"][:, 0]
    dip = np.where(np.abs(x - 12.0) <= 0.15, -0.75e-3 * (1 + np.cos(2 * np.pi * (x - 12.0) / 0.3)), 0.0)
    np.testing.assert_allclose(parts[:, 0, 1], dip, atol=1e-15)
    assert np.all(parts[x - x[0] < 1.2 - 0.05, 0, 2] == 0.0) and parts[:, 0, 2].min() < -1e-4
    # the same r(x) as one tabulated profile (at the wheel's own positions: interpolation is exact there)
    model = build_model(multi)
    xw = model.x0[0] + multi.run.speed * multi.run.dt * np.arange(model.n_steps + 1)     # as the model samples r
    np.savetxt(tmp_path / "sum.csv", np.column_stack([xw, model.r_wheels[:, 0]]), delimiter=",", fmt="%.17g",
               header="x,r", comments="")
    single = metrovib.case_from_dict({**multi.to_dict(), "irregularity": {"model": "profile", "file": "sum.csv",
                                                                          "fade_in": 0.0}}, tmp_path)
    b = metrovib.simulate(single)
    np.testing.assert_array_equal(a["irregularity_at_wheel"], b["irregularity_at_wheel"])
    np.testing.assert_array_equal(a["contact_force"], b["contact_force"])
    np.testing.assert_array_equal(a["displacement"], b["displacement"])


def test_compiled_and_reference_engines_agree_with_a_flat_a_joint_and_lift_off():
    c = case(track_length=14.0, irregularity=[JOINT, {**FLAT, "first_contact": 0.1}], x_start=11.6, x_end=12.3,
             speed=15.0, dt=5e-5)
    fast, slow = metrovib.simulate(c), metrovib.simulate(c, engine="reference")
    assert fast.counters["liftoff_wheel_steps"] > 0 and slow.counters["liftoff_wheel_steps"] == \
        fast.counters["liftoff_wheel_steps"]
    p0 = fast.counters["static_contact_force"]
    assert np.max(np.abs(fast["contact_force"] - slow["contact_force"])) <= 1e-9 * p0
    assert np.max(np.abs(fast["displacement"] - slow["displacement"])) <= 1e-9 * np.max(np.abs(slow["displacement"]))


def _equivalent_track(track, x, fmax=60.0):
    """Kt, Mt, Ct of a single-DOF fit 1/H = Kt - w^2 Mt + i w Ct to the rail receptance below fmax."""
    f = np.linspace(0.5, fmax, 120)
    d = 1.0 / R.receptance(track, "rail", x, f)
    w = 2 * np.pi * f
    kt, mt = np.linalg.lstsq(np.column_stack([np.ones_like(w), -w ** 2]), d.real, rcond=None)[0]
    ct = np.linalg.lstsq(w[:, None], d.imag, rcond=None)[0][0]
    return kt, mt, ct


@pytest.mark.parametrize("speed", [10.0, 20.0, 30.0])
def test_dipped_joint_p2_force_follows_jenkins(speed):
    """P2 (the contact force low-passed at 150 Hz, below the ~400 Hz P1 ringing) against Jenkins.

    The formula lumps the track into one mass-spring-dashpot and neglects the contact spring and
    the beam's frequency-dependent dynamic stiffness; the ramps of the angled dip are 2 m long so
    the wheel reaches the kink in steady state, as the formula assumes. Measured: the FE P2
    increment is 10-17 % below the formula (a lumped track with the same mass lets the wheel keep
    more momentum), so the test allows 20 % of the dynamic increment; it is linear in the dip angle
    to 5 %.
    """
    incr = {}
    for angle in (0.01, 0.02):
        joint = {"model": "dipped_joint", "x": 15.0, "shape": "angle", "dip_angle": angle, "length": 4.0}
        c = case(irregularity=joint, speed=speed)
        m = build_model(c)
        kt, mt, ct = _equivalent_track(m.track, 15.0)
        res = metrovib.simulate(c)
        p0 = res.counters["static_contact_force"]
        lp = signal.sosfiltfilt(signal.butter(4, 150.0, fs=1 / c.run.dt, output="sos"), res["contact_force"][:, 0])
        formula = jenkins_p2(p0, MU, mt, kt, ct, angle, speed)
        assert abs(lp.max() - formula) <= 0.2 * (formula - p0), (speed, angle, lp.max(), formula)
        incr[angle] = lp.max() - p0
    assert 50.0 < mt < 80.0 and 1.3e8 < kt < 1.6e8            # the Winkler beam's equivalent (3/4 K0 m / k ~ 65 kg)
    assert incr[0.02] / incr[0.01] == pytest.approx(2.0, rel=0.05)


def _lifts(c, v):
    return metrovib.simulate(c.updated({"run.speed": v})).counters["liftoff_wheel_steps"] > 0


STIFF = dict(track_length=20.0, foundation=(2.0e10, 1.0e5), x_start=8.0, x_end=9.6)


def test_a_rounded_flat_on_a_stiff_track_loses_contact_near_the_rigid_track_estimate():
    """Rigid track: contact is lost where the path's convex curvature (d/2)(2 pi/L)^2 needs more than
    P0/Mu of downward acceleration, v_c = (L/2 pi) sqrt(2 P0/(Mu d)). The haversine's curvature jumps
    at the flat's edges, which makes the wheel overshoot on the contact spring (up to twice the
    demand, undamped): the elastic track loses contact between v_c / sqrt(2) and v_c."""
    c = case(irregularity={"model": "wheel_flat", "wheel": 0, "length": 0.1, "kind": "rounded", "depth": 0.9e-3,
                           "first_contact": 1.0}, **STIFF)
    p0 = build_model(c).static.contact_force[0]
    vc = rounded_flat_liftoff_speed(0.1, 0.9e-3, p0, MU)
    lo, hi = vc / np.sqrt(2) * 0.98, vc * 1.02
    assert not _lifts(c, lo) and _lifts(c, hi)
    for _ in range(4):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if not _lifts(c, mid) else (lo, mid)
    assert vc / np.sqrt(2) <= hi <= vc
    # a new flat of the same length: the kink at its centre makes the wheel jump off at a fraction of it
    new = case(irregularity={"model": "wheel_flat", "wheel": 0, "length": 0.1, "kind": "new", "first_contact": 1.0},
               **STIFF)
    assert _lifts(new, 0.25 * hi)


def test_wheel_flat_impact_grows_with_length_and_speed():
    peaks = {}
    for length in (0.03, 0.05, 0.08):
        c = case(track_length=20.0, irregularity={**FLAT, "length": length, "first_contact": 1.0}, x_start=8.0,
                 x_end=9.6)
        for v in (10.0, 20.0, 30.0):
            peaks[length, v] = metrovib.simulate(c.updated({"run.speed": v})).counters["contact_force_max"]
    for v in (20.0, 30.0):
        assert peaks[0.03, v] < peaks[0.05, v] < peaks[0.08, v]
    assert peaks[0.05, 10.0] < peaks[0.05, 20.0] < peaks[0.05, 30.0]
    assert peaks[0.05, 20.0] > 2.5 * metrovib.simulate(case(track_length=20.0, x_start=8.0, x_end=8.5)).counters[
        "static_contact_force"]


@pytest.mark.parametrize("irregularity, key", [
    ([JOINT, {**FLAT, "wheel": 3}], "irregularity[1].wheel"),
    ([{**JOINT, "x": 35.0}], "irregularity.x"),              # a list of one is the single source
    ({**FLAT, "length": 0.5}, "irregularity.length"),
])
def test_bad_sources_name_their_key(irregularity, key):
    with pytest.raises(metrovib.CaseError) as err:
        case(irregularity=irregularity)
    assert any(m.startswith(key) for m in err.value.messages), err.value.messages


@pytest.mark.parametrize("change, key", [
    ({"wheel": 7}, "irregularity[1].wheel"),
    ({"length": 0.9}, "irregularity[1].length"),
])
def test_the_command_line_refuses_bad_sources_with_exit_2_and_no_file(tmp_path, change, key):
    import tomli_w
    from typer.testing import CliRunner

    from metrovib.cli import app

    data = case(irregularity=[JOINT, FLAT]).to_dict()
    data["irregularity"][1].update(change)
    (tmp_path / "c.toml").write_text(tomli_w.dumps(data))
    (tmp_path / "rough.csv").write_text("wavelength_m,level_db\n0.1,3.0\n0.05,1.0\n0.1,2.0\n")
    res = CliRunner().invoke(app, ["run", str(tmp_path / "c.toml"), "-o", str(tmp_path / "out.nc")])
    assert res.exit_code == 2 and key in res.output, res.output
    assert not (tmp_path / "out.nc").exists()
    rough = {**case().to_dict(), "irregularity": {"model": "roughness_file", "file": "rough.csv"}}
    (tmp_path / "r.toml").write_text(tomli_w.dumps(rough))
    res = CliRunner().invoke(app, ["run", str(tmp_path / "r.toml"), "-o", str(tmp_path / "out.nc")])
    assert res.exit_code == 2 and "irregularity.file" in res.output and not (tmp_path / "out.nc").exists()


def test_wheel_roughness_runs_with_a_rail_source_and_the_force_scales_with_the_roughness():
    """A short run with FRA + wheel roughness (disc brakes, CNOSSOS-EU): finite; the wheel's share of
    r is its own realisation at its own travel, the total the sum; the dynamic contact force varies,
    and with the wheel roughness alone it grows by 10^(10/20) = 3.16 for offset_db + 10 dB (the
    contact stays closed, so the response is nearly linear in r: measured ratio 3.16)."""
    from metrovib.excitation import WheelRoughnessParams, build_source, wheel_profile

    wheel = {"model": "wheel_roughness", "spectrum": "disc", "seed": 2, "wavelength_min": 0.02}
    res = metrovib.simulate(case(irregularity=[FRA, wheel], x_end=13.0))
    p = res["contact_force"][:, 0]
    assert np.all(np.isfinite(p)) and p.min() > 0
    x = res["wheel_position"][:, 0]
    src = build_source(WheelRoughnessParams.model_validate(wheel), wheel_radius=0.43)
    parts = res["irregularity_by_source"]
    np.testing.assert_allclose(parts[:, 0, 1], wheel_profile(src, 0)(x - x[0]), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(parts[:, 0, 0] + parts[:, 0, 1], res["irregularity_at_wheel"][:, 0])
    std = {}
    for offset in (0.0, 10.0):
        r = metrovib.simulate(case(irregularity={**wheel, "offset_db": offset}, x_end=13.0))["contact_force"][:, 0]
        std[offset] = np.std(r[r.size // 4:])                        # after the start-up transient
    assert std[0.0] > 100.0                                           # N, the wheel roughness alone moves the force
    assert std[10.0] / std[0.0] == pytest.approx(10 ** 0.5, rel=0.05)
