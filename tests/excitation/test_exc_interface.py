"""The shared source interface, the registry of schemas, and the resolution helper."""

import numpy as np
import pytest

from metrovib.excitation import (EXCITATIONS, SCHEMAS, DippedJointParams, Source, TrackSource, WheelFlatParams,
                                 WheelRoughnessSource, WheelSource, build_source, defect_resolution)
from metrovib.case.registry import IRREGULARITIES
from metrovib.case.params import Params

MINIMAL = {"german": {}, "chinese": {}, "sncf": {}, "dipped_joint": {"x": 5.0, "depth": 2e-3, "length": 1.0},
           "squat": {"x": 5.0, "depth": 1e-3, "length": 0.04},
           "corrugation": {"wavelength": 0.05, "amplitude": 2e-5, "x_start": 1.0, "x_end": 2.0},
           "rail_step": {"x": 5.0, "height": 1e-3}, "wheel_flat": {"wheel": 0, "length": 0.05, "first_contact": 0.5},
           "out_of_round": {"wheel": "all", "order": 5, "amplitude": 1e-5},
           "wheel_roughness": {"spectrum": "disc"}}


def test_every_schema_is_closed_frozen_documented_and_registered():
    assert set(EXCITATIONS) == set(SCHEMAS) and set(SCHEMAS) <= set(IRREGULARITIES.names())
    for name, schema in SCHEMAS.items():
        assert issubclass(schema, Params) and schema.model_config["extra"] == "forbid"
        assert schema.model_config["frozen"] and schema.model_config["strict"]
        assert schema.model_fields["model"].default == name
        for key, f in schema.model_fields.items():
            if key != "model":
                assert f.description, f"{name}.{key} has no description"


@pytest.mark.parametrize("name", sorted(MINIMAL))
def test_every_source_follows_the_interface(name):
    p = SCHEMAS[name].model_validate({"model": name, **MINIMAL[name]})
    src = build_source(p, wheel_radius=0.43, x_start=0.0, x_end=50.0)
    assert isinstance(src, Source) and src.kind in ("track", "wheel") and src.name == name
    expected = {"wheel_flat": WheelSource, "out_of_round": WheelSource,
                "wheel_roughness": WheelRoughnessSource}.get(name, TrackSource)
    assert isinstance(src, expected) and src.feature_length > 0
    x = np.linspace(0.0, 10.0, 12).reshape(3, 4)
    r = src(x)
    assert r.shape == x.shape and np.all(np.isfinite(r))
    assert np.allclose(src.sampled(0.0, 10.0)(x), r, atol=1e-4 * max(np.abs(r).max(), 1e-6))


def test_resolution_helper_names_what_it_needs():
    joint = build_source(DippedJointParams.model_validate({"model": "dipped_joint", "x": 5.0, "depth": 2e-3,
                                                           "length": 1.0}))
    assert defect_resolution(joint, speed=20.0, dt=1e-4, element_length=0.25) == []
    (w,) = defect_resolution(joint, speed=20.0, dt=1e-4, element_length=0.6)
    assert w.what == "element_length" and w.need == pytest.approx(0.25) and "element_length <= 0.25" in str(w)
    flat = build_source(WheelFlatParams.model_validate({"model": "wheel_flat", "wheel": 0, "length": 0.05,
                                                        "first_contact": 0.5}), wheel_radius=0.43)
    ws = defect_resolution(flat, speed=20.0, dt=2e-4, element_length=0.6)
    assert [w.what for w in ws] == ["dt", "element_length"]
    assert ws[0].need == pytest.approx(flat.feature_length / (20 * 20.0))       # 1.25e-4 s
    assert ws[1].need == pytest.approx(flat.feature_length / 4)


def test_resolution_helper_warns_when_the_wheel_bridges_a_sharp_dip():
    sharp = build_source(DippedJointParams.model_validate({"model": "dipped_joint", "x": 5.0, "depth": 2e-3,
                                                           "length": 0.05}))
    ws = defect_resolution(sharp, speed=1.0, dt=1e-5, element_length=0.01, wheel_radius=0.43)
    assert [w.what for w in ws] == ["curvature"] and "bridges" in str(ws[0])


def test_irregularity_matrix_sums_track_sources_at_x_and_wheel_sources_at_each_wheels_travel():
    from metrovib.excitation import irregularity_matrix
    joint = build_source(DippedJointParams.model_validate({"model": "dipped_joint", "x": 6.0, "depth": 2e-3,
                                                           "length": 1.0}))
    flat = build_source(WheelFlatParams.model_validate({"model": "wheel_flat", "wheel": 1, "length": 0.05,
                                                        "first_contact": 0.5}), wheel_radius=0.43)
    t = np.arange(0.0, 0.5, 1e-4)
    x = np.stack([5.0 + 20.0 * t, 2.5 + 20.0 * t], axis=1)          # two wheels 2.5 m apart, 20 m/s
    r = irregularity_matrix([joint, flat], x)
    assert r.shape == x.shape
    assert np.array_equal(r[:, 0], joint(x[:, 0]))                   # wheel 0: the joint only
    assert np.allclose(r[:, 1], joint(x[:, 1]) + flat(x[:, 1] - 2.5))
    i = np.argmin(np.abs(x[:, 1] - 3.0))                             # wheel 1 has travelled 0.5 m
    assert r[i, 1] == pytest.approx(-flat.feature_length**2 / (8 * 0.43), rel=0.01)


@pytest.mark.parametrize("name", sorted(MINIMAL))
def test_sources_pickle(name):
    import pickle
    p = SCHEMAS[name].model_validate({"model": name, **MINIMAL[name]})
    src = build_source(p, wheel_radius=0.43, x_start=0.0, x_end=50.0)
    back = pickle.loads(pickle.dumps(src))
    x = np.linspace(0.0, 10.0, 7)
    assert np.array_equal(back(x), src(x))
