"""Every example runs (short where needed) and gives one number that is checked (scikit-fem style).

- every case file ``examples/*.toml``: a short window of the run on the compiled engine; the static
  wheel loads carry the vehicle's weight exactly (sum of wheel loads = g x vehicle mass per rail, or
  the prescribed forces), and the paper cases give the paper's static wheel load;
- every sweep file ``examples/sweep_*.toml``: expands to the documented number of cases; the small
  one runs in full;
- every script ``examples/*.py``: runs in its quick mode and prints/returns the number it is about;
- every ground file (``metrovib propagate``): validates;
- every gallery script ``examples/gallery/plot_*.py``: run by ``tests/test_gallery.py`` (marker
  ``gallery``), each with its own number.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

import metrovib
from metrovib import sweep as ms
from metrovib.model import build_model

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
#: ground files for ``metrovib propagate`` ([tunnel], [soil], [[receivers]]) -> their receivers
GROUND_FILES = {"delhi_ground_rigid.toml": ["above", "y10", "y20", "y30"]}
CASES = sorted(p for p in EXAMPLES.glob("*.toml") if not p.name.startswith("sweep_") and p.name not in GROUND_FILES)
SWEEPS = {"sweep_small.toml": 8, "sweep_paper.toml": 400}
SCRIPTS = sorted(EXAMPLES.glob("*.py"))
#: cases with [[receivers]] -> (receiver, FTA floor level [VdB] of a 1 s window of the passage, over the
#: 5-40 Hz bands). History of the pinned value at y10: 37.78 VdB from 1 Hz up to fmax = 40 Hz; 35.84
#: band-limited, leakage-free, with a steady passage; 35.67 with the CNOSSOS-EU ISO 3095 row (no
#: extrapolation); 33.04 with the example's in-service rail and wheel roughness (-9.0 dB in this
#: 1 s window), two elements per fastener bay (+0.6 dB) and the half-space (+6.4 dB),
#: all measured with the default 2 s roll (the shorter-track test continues 0.5 s)
#: example -> (pinned receiver, its FTA floor level [VdB] over the first 1 s: the example's track,
#: and the shorter variant of the default suite: a 201 m track, roll 0.5 s, coarser transfer tables)
RECEIVER_CASES = {"delhi_receivers.toml": ("y10", {"full": 33.04, "short": 33.96})}
STEPS = 400


def test_every_example_file_is_covered():
    assert {p.name for p in EXAMPLES.glob("sweep_*.toml")} == set(SWEEPS)
    assert {p.name for p in SCRIPTS} == {"delhi_band.py", "mitigation_fst.py", "delhi_ground_models.py"}
    with_receivers = {p.name for p in CASES if metrovib.load_case(p).ground is not None}
    assert with_receivers == set(RECEIVER_CASES) | {"delhi_receivers_fst.toml"}
    from test_gallery import CHECKS

    assert {p.name for p in (EXAMPLES / "gallery").glob("*.py")} == set(CHECKS)     # run by test_gallery.py
    assert {p.parent.name for p in EXAMPLES.rglob("*.py")} <= {"examples", "gallery"}


@pytest.mark.parametrize("name", sorted(GROUND_FILES))
def test_ground_files_validate(name):
    from metrovib.propagation import load_ground

    ground = load_ground(EXAMPLES / name)
    assert [r.name for r in ground.receivers] == GROUND_FILES[name]


@pytest.mark.parametrize("path", CASES, ids=lambda p: p.stem)
def test_example_case_runs_and_its_wheels_carry_the_weight(path):
    case = metrovib.load_case(path)
    r = case.run
    short = case.updated({"run.x_end": min(r.x_end, r.x_start + STEPS * r.speed * r.dt)})
    res = metrovib.simulate(short)
    assert np.all(np.isfinite(res["contact_force"]))
    veh = build_model(short).vehicle
    total = np.sum(res["contact_force"][0])
    expected = np.sum(veh.prescribed_force) if veh.prescribed_force is not None else r.gravity * veh.total_mass
    assert total == pytest.approx(expected, rel=1e-9)
    if path.stem.startswith("paper_"):
        assert res.counters["static_contact_force"] == pytest.approx(76028.0, abs=1.0)    # 6.2 t x 9.81... / wheel


@pytest.mark.parametrize("name", sorted(SWEEPS))
def test_example_sweeps_expand_to_their_cases(name):
    sw = ms.load_sweep(EXAMPLES / name)
    assert len(sw.cases) == SWEEPS[name]


def test_the_small_example_sweep_runs(tmp_path):
    sw = ms.load_sweep(EXAMPLES / "sweep_small.toml")
    rep = ms.run_sweep(sw, tmp_path / "out", ms.SerialBackend())
    assert rep.n_failed == 0 and rep.n_run == 8
    import pandas as pd

    df = pd.read_csv(tmp_path / "out" / "summary.csv")
    assert np.allclose(df["contact_force_static"], 76028.0, atol=1.0)
    assert (df["contact_force_max"] > df["contact_force_static"]).all()


def _load_script(path):
    spec = importlib.util.spec_from_file_location(path.stem, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_delhi_band_script_runs_and_finds_p2_of_the_paper_track(delhi_band_quick):
    """examples/delhi_band.py in its smoke-test mode (one test: under xdist each worker would run the
    session fixture again): the mechanisms and the P2 band hold."""
    mod, results, out = delhi_band_quick            # main(quick=True), run once (tests/conftest.py)
    assert results and "P2 = " in out
    p2 = float(out.split("P2 = ")[1].split()[0])
    assert p2 == pytest.approx(55.6, abs=0.2)          # the coupled P2 pole of the paper's 60 MN/m pads
    base = metrovib.load_case(EXAMPLES / "delhi_resilient.toml")
    stiff = mod.track_mechanisms(base.updated({"track.pad.stiffness": 6.0e7}))
    soft = mod.track_mechanisms(base)
    assert stiff["p2"] == pytest.approx(55.6, abs=1.0) and 35.0 < soft["p2"] < 40.0
    assert any(110 < f < 125 for f in soft["track"])
    for kmh in (40.0, 45.0, 50.0):
        force = results[("resilient pads 17 MN/m", "FRA + roughness", kmh)]["wheel-rail force"]
        assert force["band"] == 40.0 and "P2" in force["cause"]


def _first_second(case, **changes):
    """The first 1 s of the run (the leading bogie approaching the receivers 8-20 m ahead).

    ``changes`` may shorten the track to ``track_length`` (its end 20 m beyond the x_window of the
    receivers at 160.5 m: the invert force and the tunnel-soil correction are local, the levels of
    ``delhi_receivers.toml`` at y10 agree to 0.01 dB with the 321 m track), keep only some
    ``receivers`` (each receiver's history is its own sum over the nodes), and set other keys."""
    r = case.run
    out = {"run.x_end": r.x_start + 1.0 * r.speed}
    length = changes.pop("track_length", None)
    if length is not None:
        out["track.length"] = length
    names = changes.pop("receivers", None)
    if names is not None:
        out["receivers"] = [d for d in case.to_dict()["receivers"] if d["name"] in names]
    out.update(changes)
    return case.updated(out)


def _receiver_example(name, variant="full", **changes):
    from metrovib.propagation import with_receivers

    short = _first_second(metrovib.load_case(EXAMPLES / name), **{
        "propagation.fmax": 56.0, "propagation.freq_step": 1.0, "propagation.x_window": 20.0,
        "assessment.vibration_bands": [4.0, 40.0], **changes})
    res = with_receivers(metrovib.simulate(short), short.ground)
    receiver, expected = RECEIVER_CASES[name]
    expected = expected[variant]
    i = res.coords["receiver"].index(receiver)
    assert np.all(np.isfinite(res["receiver_velocity"]))
    print(f"{name}: floor FTA level at {receiver} = {res['floor_fta_vdb'][i]:.2f} VdB")
    assert res["floor_fta_vdb"][i] == pytest.approx(expected, abs=0.5)
    return res


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(RECEIVER_CASES))
def test_receiver_example_runs_to_the_building(name):
    # the first 1 s of the run, levels over the 4-40 Hz bands (fmax 56 Hz, 10 lines above 44.7 Hz), every receiver, the example's 321 m track
    res = _receiver_example(name)
    assert res["receiver_velocity"].shape[1] == len(metrovib.load_case(EXAMPLES / name).ground.receivers)


@pytest.mark.parametrize("name", sorted(RECEIVER_CASES))
def test_receiver_example_runs_to_the_building_on_a_shorter_track(name):
    """As test_receiver_example_runs_to_the_building (slow) for the pinned receiver alone, on a
    201 m track, the force record continued 0.5 s before and after the run instead of 2 s
    (propagation.roll), the transfer functions to a tolerance of 1e-2 and the substructure
    correction every 5 Hz (62 s -> 10 s here; the level moves by 0.04 dB): the pinned FTA floor
    level of this variant within 0.5 dB (0.9 dB above the full variant's: the shorter roll)."""
    receiver, _ = RECEIVER_CASES[name]
    res = _receiver_example(name, "short", track_length=201.0, receivers=[receiver], **{
        "propagation.roll": 0.5, "propagation.tol": 1e-2, "propagation.coupling_freq_step": 5.0})
    assert res.coords["receiver"] == [receiver]


def test_mitigation_script_finds_the_floating_slabs_isolate_above_their_cut_on(mitigation_quick):
    """Quick mode: quarter car on 60 m. Above ~sqrt(2) f0 (f0 7.3 / 15.1 Hz) both floating slabs put
    less force into the invert than the stiff-pad slab track (positive insertion loss), and the
    elastomer mat amplifies near its own f0 (16 Hz band)."""
    centres, _, il = mitigation_quick               # main(quick=True), run once (tests/conftest.py)
    centres = np.asarray(centres)
    high = (centres >= 40.0) & (centres <= 160.0)
    assert np.all(np.asarray(il["FST steel springs"])[high] > 5.0)
    assert np.all(np.asarray(il["FST elastomer mat"])[high] > 10.0)
    assert np.asarray(il["FST elastomer mat"])[list(centres).index(16.0)] < -10.0


def _free_surface_gain(levels):
    for band in (31.5, 40.0):
        gain = levels["half-space"][band][0] - levels["full space"][band][0]
        assert 2.0 < gain < 10.0, (band, gain)
        assert np.isfinite(levels["layered"][band][0])


@pytest.mark.slow
def test_ground_models_script_shows_the_free_surface_amplification():
    """Quick mode (0.6 s, one receiver above the axis at the surface height, up to 45 Hz): the
    half-space puts the receiver on a free surface, which roughly doubles near-vertical arrivals
    (+6 dB; +5 to +6.5 dB measured) against the full space of the same soil."""
    mod = _load_script(EXAMPLES / "delhi_ground_models.py")
    _free_surface_gain(mod.main(quick=True))


def test_ground_models_script_shows_the_free_surface_amplification_with_coarser_tables(monkeypatch):
    """The script's quick mode as above, its case (``delhi_receivers.toml``) loaded with a 201 m track
    (the run to 180 m), the substructure correction every 5 Hz and the transfer functions to a
    tolerance of 1e-2: the same free-surface gain (+6.0 / +5.0 dB in the 31.5 / 40 Hz bands
    against +5.8 / +4.9 dB with the example's settings)."""
    mod = _load_script(EXAMPLES / "delhi_ground_models.py")
    load_case = metrovib.load_case

    def coarser(path, *args, **kwargs):
        return load_case(path, *args, **kwargs).updated({
            "track.length": 201.0, "run.x_end": 180.0, "propagation.coupling_freq_step": 5.0,
            "propagation.tol": 1e-2, "propagation.roll": 0.5})

    monkeypatch.setattr(metrovib, "load_case", coarser)
    _free_surface_gain(mod.main(quick=True))


def _floor_level_reduction_of_the_fst(**changes):
    """Floor level at y10 in the 40 Hz band, slab track minus steel-spring FST, first 1 s [dB]."""
    from metrovib.propagation import with_receivers

    level = {}
    for name in ("delhi_receivers.toml", "delhi_receivers_fst.toml"):
        short = _first_second(metrovib.load_case(EXAMPLES / name), **{
            "propagation.fmax": 56.0, "propagation.freq_step": 2.0, "propagation.x_window": 20.0,
            "assessment.vibration_bands": [4.0, 40.0], **changes})
        res = with_receivers(metrovib.simulate(short), short.ground)
        bands = list(np.round(res.coords["band"], 1))
        level[name] = res["floor_vdb"][bands.index(40.0), res.coords["receiver"].index("y10")]
    print(f"floor level at y10, 40 Hz band: slab {level['delhi_receivers.toml']:.1f} VdB, "
          f"FST {level['delhi_receivers_fst.toml']:.1f} VdB")
    return level["delhi_receivers.toml"] - level["delhi_receivers_fst.toml"]


@pytest.mark.slow
def test_the_floating_slab_lowers_the_floor_level_at_the_delhi_buildings():
    """The Delhi receivers with the slab track and with a steel-spring FST (f0 7.3 Hz), first 1 s of
    the passage: in the 40 Hz band (5.5 f0, deep in the isolation range) the floor level 10 m aside is
    lower by more than 6 dB (printed; the FST's weak 40 Hz band is sensitive to the interpolation
    of coarse lines, freq_step 2 Hz here where `metrovib check` asks for 0.5 Hz at this 1 s record,
    and to the ringing at fmax, docs/case-format.md)."""
    assert _floor_level_reduction_of_the_fst() > 6.0


#: the examples' soil as a full space: the same soil without the free surface, for a cheaper comparison
#: of two tracks (both see the same path; the half-space costs several times more per frequency)
FULL_SPACE = {"model": "full_space", "shear_wave_speed": 250.0, "compression_wave_speed": 700.0,
              "density": 1900.0, "loss_factor": 0.06}


def test_the_floating_slab_lowers_the_floor_level_at_the_delhi_buildings_on_a_shorter_track():
    """As above (slow) for the receiver y10 alone, on 201 m tracks, with the substructure correction
    every 4 Hz instead of 1 Hz (its cost is frequencies x wavenumbers of the track's node grid), the
    transfer functions to a tolerance of 1e-2 (31 s -> 14 s, the same 17.35 dB reduction) and the
    examples' soil as a full space (the comparison of two tracks over one path; the slow test
    keeps the half-space): the FST lowers the 40 Hz band floor level by more than 6 dB."""
    assert _floor_level_reduction_of_the_fst(track_length=201.0, receivers=["y10"], soil=FULL_SPACE, **{
        "propagation.coupling_freq_step": 4.0, "propagation.roll": 0.5, "propagation.tol": 1e-2}) > 6.0
