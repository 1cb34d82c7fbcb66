"""`metrovib compare-ground`: one run through several ground models, levels side by side."""

from __future__ import annotations

import re

import numpy as np
import pytest
import tomli_w
from typer.testing import CliRunner

import metrovib
from metrovib.cli import app
from metrovib.errors import CaseError
from metrovib.report.ground_comparison import ground_comparison_html, soil_summary
from metrovib.results import open_result

LAYER = dict(shear_wave_speed=250.0, compression_wave_speed=700.0, density=1900.0, loss_factor=0.1)
FULL = dict(model="full_space", **LAYER)
HALF = dict(model="half_space", axis_depth=12.0, layers=[LAYER])
LAYERED = dict(model="half_space", axis_depth=12.0,
               layers=[dict(LAYER, thickness=5.0, shear_wave_speed=150.0, compression_wave_speed=450.0), LAYER])
RECEIVERS = [dict(name="above", x=30.0, y=0.0, z=12.0, building="2-4_story_masonry"),
             dict(name="aside", x=30.0, y=10.0, z=0.0)]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A 100 kN force crossing x = 30 m (0.4 s), and three ground files with two receivers (one on
    the surface above the axis, one level with the axis 10 m aside)."""
    from test_receivers import _case

    tmp = tmp_path_factory.mktemp("cmp")
    case = _case(propagation=dict(fmax=16.0, freq_step=8.0, x_window=4.0, tol=1e-2, roll=0.5), receivers=RECEIVERS,
                 assessment=dict(vibration_bands=[4.0, 12.5], noise_bands=[16.0, 25.0]))   # fmax 16 Hz
    case = case.updated({"run.x_start": 26.0, "run.x_end": 34.0})
    metrovib.simulate(case).save(tmp / "run.nc")
    ground = case.ground.to_dict()
    for name, soil in (("full", FULL), ("half", HALF), ("layered", LAYERED)):
        (tmp / f"{name}.toml").write_text(tomli_w.dumps(dict(ground, soil=soil)))
    return tmp


@pytest.fixture(scope="module")
def compared(run):
    """`metrovib compare-ground` of the run with the three ground files: its output, the HTML and
    the propagated results saved (models/)."""
    args = ["compare-ground", run / "run.nc", run / "full.toml", run / "half.toml", run / "layered.toml",
            "-o", run / "cmp.html", "--labels", "full space,half-space,layered", "--save", run / "models",
            "--no-cache"]
    return CliRunner().invoke(app, [str(a) for a in args])


def test_compare_ground_writes_the_levels_side_by_side(run, compared):
    out = compared
    assert out.exit_code == 0, out.output
    text = (run / "cmp.html").read_text()
    assert text.count("<figure>") == 2 and "back-scattering" in text
    assert "homogeneous half-space, tunnel axis 12 m deep, c_s = 250 m/s" in text
    assert "2 layers, tunnel axis 12 m deep, c_s = 150, 250 m/s" in text
    models = {k: open_result(run / "models" / f"{k}.nc") for k in ("full space", "half-space", "layered")}
    # the table holds each model's FTA levels and the differences to the first model
    for i, name in enumerate(("above", "aside")):
        row = re.search(rf"<tr><td>{name}</td>(.*?)</tr>", text).group(1)
        cells = re.findall(r"<td>(.*?)</td>", row)
        ff = [float(models[k]["receiver_fta_vdb"][i]) for k in models]
        assert cells[2] == f"{ff[0]:.1f}" and cells[4] == f"{ff[1]:.1f}" and cells[6] == f"{ff[1] - ff[0]:+.1f}"
        assert cells[7] == f"{ff[2]:.1f}"
    # the free surface above the tunnel amplifies the full-space field
    assert float(models["half-space"]["receiver_fta_vdb"][0]) > float(models["full space"]["receiver_fta_vdb"][0]) + 2


def test_compare_ground_refuses_mismatched_inputs(run, compared):
    assert compared.exit_code == 0, compared.output
    a = open_result(run / "models" / "full space.nc")
    other = a.isel(receiver=[0])
    with pytest.raises(CaseError, match=r"b: receivers \['above'\] differ from those of a \['above', 'aside'\]"):
        ground_comparison_html([("a", a), ("b", other)])
    with pytest.raises(CaseError, match="at least two"):
        ground_comparison_html([("a", a)])
    bad = CliRunner().invoke(app, ["compare-ground", str(run / "run.nc"), str(run / "full.toml"),
                                   str(run / "half.toml"), "--labels", "x", "-o", str(run / "c.html")])
    assert bad.exit_code == 2 and "--labels: 1 labels for 2 ground files" in bad.output
    assert soil_summary(a) == "full space, c_s = 250 m/s"
