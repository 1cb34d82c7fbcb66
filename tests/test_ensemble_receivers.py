"""Ensembles of a case with receivers: every seed carries its receivers, the transfer functions and
the substructure correction are computed once, each member equals its single run bit for bit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import metrovib
from metrovib.cli.main import app
from metrovib.ensemble import ensemble_receivers
from metrovib.model import build_model
from metrovib.propagation import with_receivers
from metrovib.results import open_result

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SEEDS = [1, 2, 3]


def _case():
    """The paper track (60 m, one wheel on FRA class 6) over 24 m, one receiver, a few frequencies."""
    base = metrovib.load_case(EXAMPLES / "paper_40ms.toml").to_dict()
    base["track"]["length"] = 60.0
    base["irregularity"]["wavelength_max"] = 60.0
    base["run"].update(speed=20.0, dt=5e-4, x_start=18.0, x_end=42.0)
    base["output"] = {"probes": [{"layer": "base", "x": 30.0}], "every": 2}
    base.update(tunnel=dict(model="pip_thin", radius=3.0, thickness=0.25, E=50e9, poisson=0.3, density=2500.0),
                soil=dict(model="full_space", shear_wave_speed=250.0, compression_wave_speed=700.0,
                          density=1900.0, loss_factor=0.1),
                propagation=dict(fmax=14.0, freq_step=2.0, coupling_freq_step=7.0, x_window=4.0),
                assessment=dict(vibration_bands=[4.0, 10.0]),      # fmax 14 Hz: levels up to the 10 Hz band
                receivers=[dict(name="above", x=30.0, y=0.0, z=15.0, building="wood_frame_house",
                                building_method="detailed")])
    return metrovib.case_from_dict(base)


class _Counter:
    def __init__(self, fn):
        self.fn, self.calls = fn, 0

    def __call__(self, *args, **kwargs):
        self.calls += 1
        return self.fn(*args, **kwargs)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Seeds 1-3 with receivers (disk cache), seed 2 alone without cache, and the computation counts
    (transfer tables, substructure corrections) after each."""
    import metrovib.ground.timedomain as td
    import metrovib.propagation.invert_force as prop

    cache = tmp_path_factory.mktemp("ground-cache")
    case = _case()
    with pytest.MonkeyPatch.context() as mp:
        tables, foot = _Counter(td.map_frequencies), _Counter(prop.track_foot_stiffness)
        mp.setattr(td, "map_frequencies", tables)
        mp.setattr(prop, "track_foot_stiffness", foot)
        members = ensemble_receivers(case, metrovib.simulate_ensemble(case, SEEDS), cache_dir=cache)
        counts = [(tables.calls, foot.calls)]
        single_case = case.updated({"irregularity.seed": 2})
        single = with_receivers(metrovib.simulate(single_case), case.ground, build_model(single_case).track)
        counts.append((tables.calls, foot.calls))
    return dict(case=case, members=members, single=single, counts=counts, cache=cache)


def test_ensemble_members_carry_their_receivers_equal_to_single_runs(runs):
    assert runs["counts"] == [(1, 1), (2, 2)]         # once for the three seeds; the single run afresh
    member, single = runs["members"][SEEDS.index(2)], runs["single"]
    assert set(member.series) == set(single.series) and "floor_vdb" in member.series
    for name, value in single.series.items():
        nan = np.asarray(value).dtype.kind == "f"                      # NaN: the noise of no building
        assert np.array_equal(member[name], value, equal_nan=nan), name        # bit for bit
    members = runs["members"]
    assert not np.array_equal(members[0]["receiver_velocity"], members[1]["receiver_velocity"])
    assert member.attrs["propagation_building_sources"].startswith("detailed: FTA 2018 detailed assessment")


def test_run_seeds_writes_the_receivers_into_every_seed_file(runs, tmp_path, monkeypatch):
    """One file per seed with its receivers; the tables come from the cache the API wrote."""
    import metrovib.ground.timedomain as td
    from metrovib.cli.common import console

    monkeypatch.setattr(console, "width", 160)
    tables = _Counter(td.map_frequencies)
    monkeypatch.setattr(td, "map_frequencies", tables)
    (tmp_path / "case.toml").write_text(runs["case"].to_toml())
    out = CliRunner().invoke(app, ["run", str(tmp_path / "case.toml"), "-o", str(tmp_path / "ens.nc"), "-q",
                                   "--seeds", "2-3", "--cache", str(runs["cache"]), "--no-csv"])
    assert out.exit_code == 0, out.output
    assert tables.calls == 0
    assert "receiver above: floor FTA level (VdB)" in out.output
    ds = open_result(tmp_path / "ens_seed2.nc")
    for name in ("receiver_velocity", "floor_vdb", "floor_fta_vdb", "floor_vlz_db", "invert_force_per_metre"):
        np.testing.assert_array_equal(ds[name].values, runs["single"][name])
    assert list(ds["receiver_building_method"].values) == ["detailed"]
    assert "floor_vdb" in open_result(tmp_path / "ens_seed3.nc")


def test_sweeps_carry_the_receiver_levels_in_their_summary(runs, tmp_path, monkeypatch):
    import pandas as pd

    from metrovib import sweep as ms
    from metrovib.assess.metrics import metric_units

    monkeypatch.setenv("METROVIB_CACHE", str(runs["cache"]))
    (tmp_path / "case.toml").write_text(runs["case"].to_toml())
    (tmp_path / "sweep.toml").write_text('base = "case.toml"\n[axes]\n"irregularity.seed" = [1, 2]\n')
    ms.run_sweep(ms.load_sweep(tmp_path / "sweep.toml"), tmp_path / "out", ms.SerialBackend())
    summary = pd.read_csv(tmp_path / "out" / "summary.csv")
    for seed, row in zip((1, 2), summary.to_dict("records")):
        member = runs["members"][SEEDS.index(seed)]
        assert row["receiver_above_floor_fta_vdb"] == float(member["floor_fta_vdb"][0])
        assert row["receiver_above_floor_vdb_max"] == float(member["floor_vdb_max"][0])
        assert row["receiver_above_fta_vdb"] == float(member["receiver_fta_vdb"][0])
        assert row["receiver_above_floor_vlz_db"] == float(member["floor_vlz_db"][0])
    assert metric_units("receiver_above_floor_vdb_max") == ("VdB", "highest one-third-octave floor level of the "
                                                                   "vibration bands (floor_vdb_max)")
    assert metric_units("receiver_a_b_floor_fta_vdb_mean")[0] == "VdB"


def test_the_in_memory_cache_lives_for_its_block_and_hands_out_copies(tmp_path):
    from metrovib.ground import cache

    key = cache.cache_key("table", x=np.arange(3.0))
    with cache.in_memory():
        assert cache.load(None, "table", key) is None
        cache.save(None, "table", key, H=np.array([1.0, 2.0]))
        got = cache.load(None, "table", key)
        got["H"][0] = 99.0                                       # the caller's change stays its own
        with cache.in_memory():                                  # nested: the same store
            np.testing.assert_array_equal(cache.load(None, "table", key)["H"], [1.0, 2.0])
        assert list(tmp_path.iterdir()) == []                    # nothing on disk without a folder
    assert cache.load(None, "table", key) is None                # gone after the block
