"""Receivers of a run: case keys, the invert force, the substructure correction, histories, levels,
the propagate command (metrovib.propagation; the transfer functions are tested in tests/ground)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import metrovib
from metrovib.case.params import AssessmentParams
from metrovib.cli.main import app
from metrovib.errors import CaseError
from metrovib.ground import point_receptance
from metrovib.ground.ground_params import SoilParams, TunnelParams
from metrovib.propagation import (GroundSpec, PropagationParams, ReceiverParams, propagate, propagate_dataset,
                                  with_receivers)
from metrovib.propagation.invert_force import _correction_table
from metrovib.results import open_result
from metrovib.track import build_track

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
TUNNEL = dict(model="pip_thin", radius=3.0, thickness=0.25, E=50e9, poisson=0.3, density=2500.0)
SOIL = dict(model="full_space", shear_wave_speed=250.0, compression_wave_speed=700.0, density=1900.0,
            loss_factor=0.1)
#: the force record continued 0.5 s before and after the 1.2 s run (propagation.roll; default 2 s:
#: 4.4x the record, the cost of the short runs grows with it)
PROP = dict(fmax=30.0, freq_step=1.0, x_window=12.0, roll=0.5)
#: the levels of these short, cheap runs (fmax 30 Hz) over the bands up to 25 Hz: an fmax below the
#: upper edge of the highest vibration band is an error of the case
ASSESS = dict(vibration_bands=[4.0, 25.0], noise_bands=[16.0, 25.0])
ASSESSMENT = AssessmentParams(**ASSESS)
RECEIVERS = [dict(name="above", x=30.0, y=0.0, z=12.0, building="2-4_story_masonry"),
             dict(name="side", x=30.0, y=10.0, z=12.0)]


def _case(**ground):
    """The paper track, 60 m, a moving 100 kN force crossing x = 30 m in 1.2 s, with a tunnel."""
    base = metrovib.load_case(EXAMPLES / "paper_40ms.toml").to_dict()
    base["track"]["length"] = 60.0
    base["vehicle"] = {"model": "moving_force", "force": 1.0e5}
    base["irregularity"] = {"model": "none"}
    base["run"].update(speed=20.0, dt=5e-4, x_start=18.0, x_end=42.0)
    base["output"] = {"probes": [{"layer": "base", "x": 30.0}], "every": 2}
    base.update({"tunnel": TUNNEL, "soil": SOIL, "propagation": PROP, "receivers": RECEIVERS, "assessment": ASSESS})
    base.update(ground)
    return metrovib.case_from_dict({k: v for k, v in base.items() if v is not None})


@pytest.fixture(scope="module")
def run_with_receivers(transfer_cache):
    case = _case()
    res = metrovib.simulate(case)
    return case, res, with_receivers(res, case.ground, cache_dir=transfer_cache)


@pytest.fixture(scope="module")
def receivers_report(run_with_receivers):
    """The HTML report of the run with its receivers."""
    from metrovib.report.html import report_html

    return report_html(run_with_receivers[2].to_xarray())


def _ground(soil=SOIL, receivers=(), **prop):
    return GroundSpec(TunnelParams(**TUNNEL), SoilParams(**soil), tuple(ReceiverParams(**r) for r in receivers),
                      PropagationParams(**{**PROP, **prop}))


# ---------------------------------------------------------------- case keys
def test_a_case_without_ground_sections_is_unchanged():
    case = metrovib.load_case(EXAMPLES / "paper_40ms.toml")
    assert case.ground is None
    text = case.to_toml()
    for key in ("tunnel", "soil", "receivers", "propagation", "invert_force"):
        assert key not in text
    short = case.updated({"run.x_end": case.run.x_start + 20 * case.run.speed * case.run.dt})
    assert "blocked_invert_force_per_metre" not in metrovib.simulate(short).series


def test_ground_sections_round_trip_through_the_resolved_case():
    case = _case()
    again = metrovib.case_from_dict(case.to_dict())
    assert again.ground == case.ground
    assert [r.name for r in again.ground.receivers] == ["above", "side"]
    assert again.ground.propagation.coupling == "substructure"


@pytest.mark.parametrize("change, key", [
    ({"receivers": [dict(RECEIVERS[0], building="castle")]}, "receivers[0].building"),
    ({"receivers": [dict(RECEIVERS[0], y=1.0, z=1.0)]}, "receivers[0].z"),
    ({"soil": None}, "soil"),
    ({"tunnel": dict(TUNNEL, colour="red")}, "tunnel.colour"),
    ({"receivers": [dict(RECEIVERS[0], horizontal=True)]}, "receivers[0].horizontal"),
    ({"propagation": dict(PROP, coupling="glued")}, "propagation.coupling"),
])
def test_bad_ground_input_is_one_case_error_naming_the_key(change, key):
    with pytest.raises(CaseError) as exc:
        _case(**change)
    assert exc.value.key == key
    assert str(exc.value).count("\n") == 0 or key in str(exc.value).splitlines()[0]


# ---------------------------------------------------------------- the source
def test_the_blocked_invert_force_carries_the_moving_load(run_with_receivers):
    case, res, _ = run_with_receivers
    f = res["blocked_invert_force_per_metre"]
    x = res.coords["x_node"]
    assert f.shape == (res.time.size, x.size)
    # statics: the ground carries the whole moving force (ends carry a little)
    total = f[0] @ np.full(x.size, case.track.element_length)
    assert total == pytest.approx(1.0e5, rel=0.02)
    # and it equals the existing total ground-force observer at every step
    np.testing.assert_allclose(f.sum(1) * case.track.element_length, res["ground_force"], rtol=0.02)


def test_stiff_soil_makes_substructure_equal_rigid_and_soft_soil_damps_the_track_resonance():
    track = build_track(_case().track)
    xi = np.array([0.0, 0.5, 1.0])
    stiff = _ground(soil=dict(SOIL, shear_wave_speed=30000.0, compression_wave_speed=60000.0))
    C = _correction_table(track, stiff, np.array([20.0, 40.0, 80.0, 117.0]), xi, None)
    assert np.max(np.abs(C - 1)) < 0.05
    # classic soil (c_s 309 m/s): near the 117 Hz base-on-HBL resonance of the rigid-base track the
    # compliant tunnel takes > 15 dB off the force; at 20-40 Hz it changes it by < 3 dB
    classic = _ground(soil=dict(SOIL, shear_wave_speed=309.0, compression_wave_speed=944.0, density=2000.0))
    C = _correction_table(track, classic, np.array([20.0, 40.0, 117.0]), xi, None)
    assert np.all(np.abs(C[2]) < 10 ** (-15 / 20))
    assert np.all(np.abs(20 * np.log10(np.abs(C[:2]))) < 3.0)


def test_rigid_coupling_keeps_the_blocked_force(run_with_receivers):
    case, res, _ = run_with_receivers
    g = _ground(coupling="rigid", track_factor=2.0)
    new, _, attrs = propagate({"blocked_invert_force_per_metre": res["blocked_invert_force_per_metre"]},
                              res.time, build_track(case.track), g, assessment=ASSESSMENT)
    np.testing.assert_array_equal(new["invert_force_per_metre"], 2.0 * res["blocked_invert_force_per_metre"])
    assert attrs["coupling"] == "rigid" and np.all(new["substructure_force_change"] == 0)


# ---------------------------------------------------------------- receiver histories
def _pulse(track, n_time=1024, dt=2e-3, t0=0.6):
    """A smooth 30 ms force pulse at t0 on the nodes within 3 m of x = 30 m [N/m]."""
    t = np.arange(n_time) * dt
    x = track.x_nodes
    f = np.zeros((n_time, x.size))
    shape = np.exp(-0.5 * ((t - t0) / 0.01) ** 2)
    near = np.abs(x - 30.0) <= 3.0
    f[:, near] = 1.0e4 * shape[:, None]
    return t, f


def test_receiver_history_is_real_causal_and_its_spectrum_is_force_times_transfer():
    track = build_track(_case().track)
    g = _ground(receivers=RECEIVERS[:1], coupling="rigid", track_factor=1.0, fmax=60.0, freq_step=0.25)
    t, f = _pulse(track)
    new, _, _ = propagate({"blocked_invert_force_per_metre": f}, t, track, g, assessment=ASSESSMENT)
    u = new["receiver_displacement"][:, 0]
    assert u.dtype == float and np.all(np.isfinite(u))
    # causal: nothing (beyond the hysteretic precursor, ~eta/5 of the peak) before the P wave
    # from the nearest loaded point (12 m + 3 m at 700 m/s) leaves the pulse's 3-sigma start
    peak = np.max(np.abs(u))
    before = t < 0.6 - 0.03 - 0.0
    assert np.max(np.abs(u[before])) < 0.03 * peak
    # spectrum = sum_j H(x_r - x_j) F_j w_j on two lines (transfer functions directly)
    dt = t[1] - t[0]
    U = np.fft.rfft(u) * dt
    F = np.fft.rfft(f, axis=0) * dt
    lines = np.fft.rfftfreq(t.size, dt)
    x = track.x_nodes
    near = np.flatnonzero(np.abs(x - 30.0) <= 3.0)
    w = np.full(near.size, track.element_length)
    rec = [[30.0 - xj, 0.0, 12.0] for xj in x[near]]
    for k in (np.argmin(np.abs(lines - 10.0)), np.argmin(np.abs(lines - 31.5))):
        H = point_receptance(TUNNEL, SOIL, rec, [lines[k]])[0]
        np.testing.assert_allclose(U[k], np.sum(H * F[k, near] * w), rtol=0.02)


def test_receivers_of_a_run_have_levels_and_buildings(run_with_receivers):
    _, _, r = run_with_receivers
    v = r["receiver_velocity"]
    assert v.shape == (r.time.size, 2) and np.all(np.isfinite(v))
    # the force record is continued steadily before t = 0 and after the run (propagation.roll, 0.5 s here;
    # tests/test_levels.py measures that start against an abrupt one). Here the force enters and leaves
    # the x_window of the receivers (18-42 m) at t = 0 and 1.2 s, so the histories start and end with
    # its steps at the window's edges: this short run checks the bookkeeping, not a passage's shape.
    assert r.attrs["propagation_roll_s"] == pytest.approx(PROP["roll"])
    bands = r.coords["band"]
    assert bands[0] >= 4.0 and bands[-1] <= 30.0
    adj = r["building_adjustment"]
    np.testing.assert_allclose(adj[:, 0], -10.0 + 6.0)     # 2-4 storey masonry + floor resonance
    np.testing.assert_allclose(adj[:, 1], 0.0)
    np.testing.assert_allclose(r["floor_vdb"], r["receiver_vdb"] + adj)
    np.testing.assert_allclose(r["receiver_velocity_level"] - r["receiver_vdb"], 20 * np.log10(2.54e-8 / 1e-8))
    ds = r.to_xarray()
    assert ds["receiver_vdb"].dims == ("band", "receiver") and list(ds["receiver"].values) == ["above", "side"]
    assert ds["invert_force_per_metre"].dims == ("time", "x_node")
    assert ds.attrs["propagation_coupling"] == "substructure"
    df = r.to_pandas()
    assert "receiver_velocity_above" in df and not any(c.startswith("invert_force") for c in df)


def test_receivers_of_a_run_have_their_ground_borne_noise_and_the_fta_general_assessment(run_with_receivers):
    """The building's room (above: the FTA rule; side: no building, NaN) over the case's noise bands
    (16-25 Hz here), and the FTA general assessment at the slant distance from the invert."""
    from metrovib.assess.noise import velocity_to_pressure_db
    from metrovib.ground.fta_general import base_curve, speed_adjustment

    case, _, r = run_with_receivers
    bands = np.round(r.coords["band"], 1)
    noise = (bands >= 16.0) & (bands <= 25.0)
    np.testing.assert_allclose(r["floor_noise_db"][noise, 0], r["floor_vdb"][noise, 0] + velocity_to_pressure_db(),
                               atol=1e-9)                                              # -5.56 dB
    assert np.all(np.isnan(r["floor_noise_db"][~noise, 0])) and np.all(np.isnan(r["floor_noise_db"][:, 1]))
    assert np.isfinite(r["floor_gbn_dba"][0]) and np.isnan(r["floor_gbn_dba"][1])
    assert r["floor_gbn_fta_dba"][0] == pytest.approx(r["floor_fta_vdb"][0] - 50.0)    # peak below 30 Hz
    d = np.hypot([0.0, 10.0], 12.0 + TUNNEL["radius"])
    np.testing.assert_allclose(r["receiver_fta_general_distance"], d)
    np.testing.assert_allclose(r["receiver_fta_general_vdb"], base_curve(d) + speed_adjustment(case.run.speed))
    assert r["floor_fta_general_vdb"][0] == pytest.approx(r["receiver_fta_general_vdb"][0] - 10.0 + 6.0)
    assert "16-25 Hz" in r.attrs["propagation_noise_bands_used"]
    from metrovib.assess.metrics import case_metrics

    m = case_metrics(r)
    assert m["receiver_above_floor_gbn_dba"] == r["floor_gbn_dba"][0]


def test_propagate_on_the_saved_result_equals_the_receivers_of_the_run(run_with_receivers, tmp_path, transfer_cache):
    # the tables from the session's cache (their keys hold the track rebuilt from the file: a track
    # that differed from the run's would compute its own)
    case, res, r = run_with_receivers
    res.save(tmp_path / "run.nc")
    out = propagate_dataset(open_result(tmp_path / "run.nc"), case.ground, cache_dir=transfer_cache)
    for k in ("invert_force_per_metre", "receiver_velocity", "floor_vdb"):
        np.testing.assert_allclose(out[k].values, r[k], rtol=1e-12, atol=1e-300)


def _propagate_command_with_cache_and_workers(res, ground, r, tmp_path, dask="local", unreachable=True):
    """`metrovib propagate` of the saved run: in 2 processes into an empty cache, again from the
    cache in one, with Dask workers (``--dask``) and no cache; each gives the receivers ``r`` of the
    API. ``unreachable``: also ``--dask`` with an address nobody listens on (exit 2 after the 30 s
    connection timeout)."""
    res.save(tmp_path / "run.nc")
    import tomli_w

    g = ground.to_dict()
    (tmp_path / "ground.toml").write_text(tomli_w.dumps(g))
    args = ["propagate", str(tmp_path / "run.nc"), str(tmp_path / "ground.toml"), "-o", str(tmp_path / "rec.nc"),
            "--cache", str(tmp_path / "cache")]
    out = CliRunner().invoke(app, args + ["--workers", "2"])
    assert out.exit_code == 0, out.output
    assert any((tmp_path / "cache").iterdir())
    np.testing.assert_allclose(open_result(tmp_path / "rec.nc")["receiver_velocity"].values, r["receiver_velocity"],
                               rtol=1e-12, atol=1e-300)
    from metrovib.cli.common import console

    width, console.width = console.width, 250                       # one line per receiver in the table
    try:
        again = CliRunner().invoke(app, args)                       # from the cache, serial
    finally:
        console.width = width
    assert again.exit_code == 0
    # the table: the FTA general assessment and the ground-borne noise beside the model's levels
    assert "FTA general assessment free field / floor" in again.output and "ground-borne noise" in again.output
    general = f"{float(r['receiver_fta_general_vdb'][0]):.1f} / {float(r['floor_fta_general_vdb'][0]):.1f} VdB"
    noise = f"{float(r['floor_gbn_dba'][0]):.1f} dBA ({float(r['floor_gbn_fta_dba'][0]):.1f})"
    assert general in again.output and noise in again.output, again.output
    a = open_result(tmp_path / "rec.nc")
    np.testing.assert_allclose(a["receiver_velocity"].values, r["receiver_velocity"], rtol=1e-12, atol=1e-300)
    if unreachable:
        bad = CliRunner().invoke(app, args[:3] + ["-o", str(tmp_path / "x.nc"), "--dask", "tcp://x:1"])
        assert bad.exit_code == 2 and "--dask" in bad.output
    out = CliRunner().invoke(app, args[:3] + ["-o", str(tmp_path / "d.nc"), "--no-cache", "--dask", dask,
                                              "--workers", "2"])
    assert out.exit_code == 0, out.output
    np.testing.assert_array_equal(open_result(tmp_path / "d.nc")["receiver_velocity"].values, a["receiver_velocity"].values)


@pytest.mark.slow
def test_propagate_command_with_cache_and_workers(run_with_receivers, tmp_path):
    case, res, r = run_with_receivers
    _propagate_command_with_cache_and_workers(res, case.ground, r, tmp_path)


def test_propagate_command_with_cache_and_workers_on_a_few_frequencies(run_with_receivers, tmp_path, dask_scheduler):
    """As above (slow) with the tables on a few frequencies (up to 30 Hz, the top of the case's
    4-25 Hz vibration bands; the transfer functions every 3 Hz, the correction every 6 Hz):
    processes, cache and Dask against the API on the same ground;
    the Dask workers those of the session's cluster (``--dask ADDRESS``; slow: ``--dask local``, and
    the unreachable scheduler, which takes the 30 s connection timeout)."""
    import dataclasses

    case, res, _ = run_with_receivers
    few = dataclasses.replace(case.ground, propagation=case.ground.propagation.model_copy(
        update=dict(fmax=30.0, freq_step=3.0, coupling_freq_step=6.0)))
    r = with_receivers(res, few)
    assert r.coords["band"][-1] <= 25.0 and np.max(np.abs(r["receiver_velocity"])) > 0
    _propagate_command_with_cache_and_workers(res, few, r, tmp_path, dask=dask_scheduler, unreachable=False)


def test_the_report_has_an_at_the_receivers_section(run_with_receivers, receivers_report):
    from metrovib.report.html import report_html

    _, res, r = run_with_receivers
    text = receivers_report
    assert "<h2>At the receivers</h2>" in text
    sec = text.split("<h2>At the receivers</h2>")[1]
    assert sec.count("<figure>") == 3 and "±15 %" in sec and "substructure" in sec
    assert "At the receivers" not in report_html(res.to_xarray())


def test_run_command_writes_the_receivers(tmp_path, transfer_cache):
    """... and judges the case's own [[criteria]] (the tables of run_with_receivers: from the session's
    cache if it ran; the criteria do not enter the tables' key)."""
    spec = dict(name="spec", quantity="floor_fta_vdb", limit=1000.0, receivers=["above"], source="spec 4.2")
    case = _case(criteria=[spec])
    (tmp_path / "case.toml").write_text(case.to_toml())
    from metrovib.cli.common import console

    width, console.width = console.width, 250
    try:
        out = CliRunner().invoke(app, ["run", str(tmp_path / "case.toml"), "-o", str(tmp_path / "out.nc"), "-q",
                                       "--cache", str(transfer_cache)])
    finally:
        console.width = width
    assert out.exit_code == 0, out.output
    assert "receiver above: FTA level" in out.output
    assert "the case's criteria at the receivers" in out.output and "meets" in out.output and "spec 4.2" in out.output
    ds = open_result(tmp_path / "out.nc")
    assert ds["receiver_velocity"].dims == ("time", "receiver") and "floor_vdb" in ds
    import pandas as pd

    cols = pd.read_csv(tmp_path / "out.csv", nrows=1).columns
    assert "receiver_velocity_side" in cols


def test_receivers_carry_the_gb10070_level_of_their_acceleration(run_with_receivers, receivers_report):
    """receiver_vlz_db is the whole-record VLz (GB 10071 Z weights) of the receiver acceleration,
    the floor value adds the flat building adjustment; the report judges it against GB 10070."""
    from metrovib.assess.metrics import record_vlz

    _, _, r = run_with_receivers
    a = r["receiver_acceleration"]
    dt = float(r.time[1] - r.time[0])
    for i in range(a.shape[1]):
        assert r["receiver_vlz_db"][i] == pytest.approx(record_vlz(a[:, i] - a[:, i].mean(), 1 / dt), abs=1e-9)
    np.testing.assert_allclose(r["floor_vlz_db"] - r["receiver_vlz_db"], r["building_adjustment"][0])
    assert "GB 10070 zones met" in receivers_report


def test_the_report_shows_the_detailed_building_adjustment_and_its_sources(run_with_receivers):
    """Receivers recomputed with building_method = 'detailed' for 'above': the table names the method
    and the sources, the path figure is drawn per band; the floor levels add the per-band values."""
    import dataclasses

    import tomli_w

    from metrovib.ground.buildings import SOURCES
    from metrovib.propagation.receiver_metrics import receiver_levels, vibration_range
    from metrovib.report.receiver_section import _adjustment_parts, _table, receivers_section

    case, _, r = run_with_receivers
    rec = (case.ground.receivers[0].model_copy(update={"building_method": "detailed"}), case.ground.receivers[1])
    g = dataclasses.replace(case.ground, receivers=rec)
    dt = float(r.time[1] - r.time[0])
    bands = r.coords["band_exact"]
    new = receiver_levels(r["receiver_velocity"], dt, g, bands, vibration_range(bands, ASSESSMENT))
    ds = r.to_xarray()
    for k, v in new.items():
        ds[k] = (ds[k].dims, v, ds[k].attrs)
    ds.attrs["ground"] = tomli_w.dumps(g.to_dict())
    # 2-4 storey masonry, ground floor, at the 4-25 Hz bands of this run: -loss + ANC amplification
    loss = {4: 5, 5: 5, 6.3: 6, 8: 6, 10: 7, 12.5: 9, 16: 11, 20: 11, 25: 12}
    amp = {4: 10, 5: 10, 6.3: 10, 8: 10, 10: 10, 12.5: 10, 16: 10, 20: 10, 25: 11}
    expected = [-loss[float(b)] + amp[float(b)] for b in ds["band"].values]
    np.testing.assert_array_equal(ds["building_adjustment"].values[:, 0], expected)
    np.testing.assert_array_equal(ds["floor_vdb"].values[:, 0], ds["receiver_vdb"].values[:, 0] + expected)
    coupling, amplification, general = _adjustment_parts(ds, 0)
    np.testing.assert_array_equal(coupling + amplification, expected)
    np.testing.assert_array_equal(general.total, -4.0)
    assert _adjustment_parts(ds, 1) is None
    table = _table(ds)
    assert "<td>detailed</td>" in table and "<td>—</td>" in table
    assert html_escape(SOURCES["detailed"]) in table and "UMTA-MA-06-0049-83-4" in table
    sec = receivers_section(ds, 1, lambda png, n, caption: f"<figure>{n}: {caption}</figure>")
    assert sec.count("<figure>") == 3 and "per-band detailed-assessment coupling curves" in sec


def html_escape(text):
    import html

    return html.escape(text)
