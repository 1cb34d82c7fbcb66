"""The tunnel in a layered half-space through the case file: `[soil] model = "half_space"`.

- the time-domain receiver histories of a deep tunnel in a half-space approach those of the full
  space (the surface is far: its reflection arrives weak and late);
- a case with a layered soil validates, keeps its soil in the resolved case and refuses receivers
  above the surface;
- a short run with a layered soil gives surface receiver histories, real and finite, larger than in
  the full space of the tunnel layer (the free surface amplifies).
"""

from __future__ import annotations

import numpy as np
import pytest

import metrovib
from metrovib.ground import receiver_response
from metrovib.ground.soil_presets import CLASSIC_THIN

LAYER = dict(shear_wave_speed=309.0, compression_wave_speed=944.0, density=2000.0, loss_factor=0.1)
FULL = dict(model="full_space", **LAYER)


def test_a_deep_tunnel_in_a_half_space_gives_the_full_space_histories():
    """Axis 60 m deep, receivers 10 m above it: the surface reflection travels ~100 m further and
    is weaker by about 10/110 geometric spreading times e^{-pi eta f t} damping, so the
    peaks agree within 5 % (measured +1.1 / +1.5 %)."""
    dt, n = 2e-3, 400
    x = np.linspace(-8, 8, 17)
    t = np.arange(n) * dt
    f = 1e4 * np.exp(-((t[:, None] - 0.25) / 0.02) ** 2) * np.exp(-(x[None, :] / 3) ** 2)
    rec = [(0.0, 0.0, 10.0), (4.0, 5.0, 10.0)]
    half = dict(model="half_space", axis_depth=60.0, layers=[LAYER])
    kw = dict(fmax=30.0, freq_step=3.0, tol=3e-3)
    a = receiver_response(f, x, dt, CLASSIC_THIN, half, rec, **kw)
    b = receiver_response(f, x, dt, CLASSIC_THIN, FULL, rec, **kw)
    assert np.all(np.isfinite(a.displacement)) and a.displacement.dtype.kind == "f"
    peak_a, peak_b = np.abs(a.displacement).max(0), np.abs(b.displacement).max(0)
    np.testing.assert_allclose(peak_a, peak_b, rtol=0.05)
    assert np.all(np.abs(a.displacement[: int(0.15 / dt)]) < 0.05 * peak_a)      # causal: quiet before the pulse


def _case_dict(soil, receivers, **propagation):
    from test_receivers import _case

    # fmax 20 Hz carries the bands up to 16 Hz (upper edge 17.8 Hz): the levels are over those
    return _case(soil=soil, receivers=receivers,
                 propagation=dict(dict(fmax=20.0, freq_step=2.0, x_window=6.0, roll=0.5), **propagation),
                 assessment=dict(vibration_bands=[4.0, 16.0], noise_bands=[16.0, 16.0]))


def test_a_layered_soil_validates_and_refuses_receivers_above_the_surface():
    soil = dict(model="half_space", axis_depth=15.0, layers=[dict(LAYER, thickness=6.0), dict(LAYER, shear_wave_speed=400.0,
                                                                                              compression_wave_speed=1100.0)])
    case = _case_dict(soil, [dict(name="s0", x=30.0, y=0.0, z=15.0)])
    assert case.ground.soil.axis_depth == 15.0
    again = metrovib.case_from_dict(case.to_dict())
    assert again.ground.soil == case.ground.soil
    with pytest.raises(metrovib.CaseError, match=r"receivers\[0\].z: 16.0 m is above the ground surface"):
        _case_dict(soil, [dict(name="sky", x=30.0, y=0.0, z=16.0)])


def _surface_receivers_of_a_run_over_a_layered_soil(**propagation):
    from metrovib.propagation import with_receivers

    half = dict(model="half_space", axis_depth=12.0, layers=[LAYER])
    rec = [dict(name="surface", x=30.0, y=0.0, z=12.0)]
    case = _case_dict(half, rec, **propagation)
    res = metrovib.simulate(case)
    r_half = with_receivers(res, case.ground)
    case_full = _case_dict(FULL, rec, **propagation)
    r_full = with_receivers(res, case_full.ground)
    u_half, u_full = r_half["receiver_displacement"][:, 0], r_full["receiver_displacement"][:, 0]
    assert np.all(np.isfinite(u_half)) and np.abs(u_half).max() > 0
    # the free surface roughly doubles near-vertical arrivals (1.8-2.1 measured for 12-60 m depths)
    assert 1.4 < np.abs(u_half).max() / np.abs(u_full).max() < 2.6
    from metrovib.report.html import report_html

    html = report_html(r_half.to_xarray())
    assert "At the receivers" in html and "Rayleigh-wave dispersion of the layered soil" in html
    assert "layered half-space (fictitious forces" in html
    assert "Rayleigh-wave dispersion" not in report_html(r_full.to_xarray())


@pytest.mark.slow
def test_surface_receivers_of_a_run_over_a_layered_soil():
    _surface_receivers_of_a_run_over_a_layered_soil()


def test_surface_receivers_of_a_run_over_a_layered_soil_with_coarser_tables():
    """As above (slow) with the substructure correction every 4 Hz instead of 1 Hz and the transfer
    functions to a tolerance of 1e-2: the same free-surface doubling."""
    _surface_receivers_of_a_run_over_a_layered_soil(coupling_freq_step=4.0, tol=1e-2)


def test_check_prints_the_layers_wave_speeds_and_the_rayleigh_dispersion(tmp_path):
    from typer.testing import CliRunner

    from metrovib.cli import app
    from metrovib.halfspace import rayleigh_speed

    soil = dict(model="half_space", axis_depth=16.0, layers=[dict(LAYER, thickness=8.0), dict(LAYER)])
    case = _case_dict(soil, [dict(name="s", x=30.0, y=0.0, z=16.0)])
    (tmp_path / "c.toml").write_text(case.to_toml())
    res = CliRunner().invoke(app, ["check", str(tmp_path / "c.toml")], terminal_width=200)
    assert res.exit_code == 0, res.output
    nu = (944.0 ** 2 - 2 * 309.0 ** 2) / (2 * (944.0 ** 2 - 309.0 ** 2))
    assert f"{float(rayleigh_speed(nu, 309.0)):.1f}" in res.output and "Rayleigh" in res.output
