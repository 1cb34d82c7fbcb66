"""Half-space tunnel: receivers level with the tunnel (full space + reflected split, hs_split).

Soil of the classic PiP studies (c_s 309, c_p 944 m/s, 2000 kg/m^3, eta 0.1) unless stated.
"""

from __future__ import annotations

import numpy as np
import pytest

import metrovib.ground.halfspace_tunnel as ht
import metrovib.ground.hs_split as hs
from metrovib.errors import CaseError
from metrovib.ground import System, line_receptance, point_receptance
from metrovib.ground.ground_params import soil_params
from metrovib.ground.soil_presets import CLASSIC_SOIL, CLASSIC_THIN
from metrovib.halfspace import LayeredSoilParams, point_load_response

FS = soil_params(CLASSIC_SOIL)
LAYER = dict(shear_wave_speed=FS.cs, compression_wave_speed=FS.cp, density=2000.0, loss_factor=0.1)
SOFT = dict(shear_wave_speed=200.0, compression_wave_speed=600.0, density=1900.0, loss_factor=0.1)


def homogeneous(depth):
    return LayeredSoilParams(axis_depth=depth, layers=[LAYER])


def test_level_receivers_without_tunnel_equal_the_layered_point_force():
    """No tunnel (a point force on the imaginary circle r = 3 m): exact reference by the Hankel
    route of metrovib.halfspace. Receivers at y = 10 m cross the band of source depths
    (z = -6 .. 6 m, a = 3 m): split (|z| < 6) and direct (|z| = 6) routes, two-layer profile,
    tunnel layer below an 8 m soft layer. Measured: <= 8e-4."""
    D = 20.0
    soil = LayeredSoilParams(axis_depth=D, layers=[dict(SOFT, thickness=8.0), LAYER])
    z = np.array([-6.0, -3.0, -1.0, 0.0, 2.0, 3.0, 4.5, 6.0])
    rec = np.column_stack([0 * z, np.full(z.size, 10.0), z])
    H, info = point_receptance(System.free_field(FS, 3.0), soil, rec, [30.0], tol=1e-2,
                                         return_info=True)
    assert np.all(info["converged"])
    rr = np.column_stack([rec[:, 0], rec[:, 1], D - z])
    ref = point_load_response(soil, D + 3.0, rr, [30.0], tol=1e-5).displacement[..., 2]
    assert np.max(np.abs(H / ref - 1)) < 3e-3


def test_deep_tunnel_receiver_level_with_the_axis_approaches_full_space():
    """Tunnel, receivers beside it at z = 0, y = 10 m (x = 0 and 4 m), 40 Hz: the half-space
    result tends to the full-space PiP result as the axis deepens (measured max |H / H_PiP - 1|:
    0.065 at 15 m, 0.0037 at 60 m, 0.0002 at 120 m), within the solver tolerance at 120 m."""
    rec = [[0.0, 10.0, 0.0], [4.0, 10.0, 0.0]]
    H0 = point_receptance(CLASSIC_THIN, CLASSIC_SOIL, rec, [40.0], tol=1e-3)
    dev = {}
    for D in (15.0, 60.0, 120.0):
        H = point_receptance(CLASSIC_THIN, homogeneous(D), rec, [40.0], tol=3e-3)
        dev[D] = np.max(np.abs(H / H0 - 1))
    assert dev[15.0] > dev[60.0] > dev[120.0]
    assert dev[15.0] > 0.02 and dev[120.0] < 3e-3
    L0 = line_receptance(CLASSIC_THIN, CLASSIC_SOIL, rec[:1], [40.0], tol=1e-3)
    L = line_receptance(CLASSIC_THIN, homogeneous(120.0), rec[:1], [40.0], tol=3e-3)
    assert abs(L[0, 0] / L0[0, 0] - 1) < 1e-2


def test_no_jump_across_the_source_depth_band(monkeypatch):
    """Receiver at y = 10 m moving from z = -2a to +2a (a = 3 m), tunnel at 15 m, 20 Hz.

    - at |z| = 2a the default takes the direct route; the split route forced there agrees
      within the tolerance (the two routes meet there);
    - the reflected field H - H_PiP varies smoothly across the band: on a 1 m step its fourth
      differences are below 1 % of its largest value (measured 0.4 %; a jump d at one receiver,
      at the switch or at a circle depth, would add up to 6 d).
    """
    D, a = 15.0, 3.0
    z = np.arange(-2 * a, 2 * a + 1e-9, 1.0)
    rec = np.column_stack([0 * z, np.full(z.size, 10.0), z])
    f, tol = [20.0], 3e-3
    H0 = point_receptance(CLASSIC_THIN, CLASSIC_SOIL, rec, f, tol=1e-4)[0]
    H = point_receptance(CLASSIC_THIN, homogeneous(D), rec, f, tol=tol)[0]
    ends = [0, z.size - 1]
    monkeypatch.setattr(hs, "SPLIT_GAP", 1.5)
    Hs = point_receptance(CLASSIC_THIN, homogeneous(D), rec[ends], f, tol=tol)[0]
    scale = np.max(np.abs(H))
    assert np.max(np.abs(Hs - H[ends])) < 2 * tol * scale
    refl = H - H0
    assert np.max(np.abs(np.diff(refl, 4))) < 0.01 * np.max(np.abs(refl))


def test_level_receiver_converges_in_both_wavenumbers(monkeypatch):
    """Receiver at (x, y, z) = (5, 10, 0) m (the x and y transforms both matter), 40 Hz: a grid
    of half the spacing in xi and eta (shared nodes) and twice the range gives the same result
    within tol / 3; a tighter tol takes more nodes and agrees with the coarse result within its
    tol."""
    soil = homogeneous(15.0)
    rec = [[5.0, 10.0, 0.0], [0.0, 10.0, 1.0]]
    H, info = point_receptance(CLASSIC_THIN, soil, rec, [40.0], tol=1e-2, return_info=True)
    Ht, it = point_receptance(CLASSIC_THIN, soil, rec, [40.0], tol=1e-3, return_info=True)
    assert np.all(info["converged"]) and np.all(it["converged"])
    assert it["n_xi"][0] > info["n_xi"][0]
    assert np.max(np.abs(H / Ht - 1)) < 1e-2
    grid = ht.grid

    def finer(case, omega, tol, refine, line=False):
        nodes = grid(case, omega, tol, 2 * refine, line)
        h = nodes[-1] - nodes[-2]
        return np.concatenate([nodes, nodes[-1] + h * np.arange(1, 4 * (nodes.size // 4) + 1)])

    monkeypatch.setattr(ht, "grid", finer)
    Hf, jf = point_receptance(CLASSIC_THIN, soil, rec, [40.0], tol=1e-3, return_info=True)
    assert jf["xi_max"][0] > 1.9 * it["xi_max"][0]
    assert np.max(np.abs(Hf / Ht - 1)) < 1e-3 / 3


def test_receivers_inside_the_lining_are_refused():
    with pytest.raises(CaseError, match=r"receivers.0: \(y, z\) = \(2.0, 1.0\) m is at 2.236 m from "
                                        r"the tunnel axis, inside the tunnel or its lining; allowed: "
                                        r"distance > 3.0 m"):
        point_receptance(CLASSIC_THIN, homogeneous(20.0), [[0, 2.0, 1.0]], [10.0])
    with pytest.raises(CaseError, match="inside the tunnel or its lining"):
        point_receptance(CLASSIC_THIN, homogeneous(20.0), [[0, 0.0, -3.0]], [10.0])


def test_split_only_near_the_tunnel_in_its_layer():
    """Which receivers are split: within a_soil of the circle depths and in the tunnel layer."""
    soil = LayeredSoilParams(axis_depth=20.0, layers=[dict(SOFT, thickness=15.5), LAYER])
    rec = [[0, 10, 0.0], [0, 10, 5.5], [0, 10, 4.0], [0, 10, -5.9], [0, 10, -6.0], [0, 0, 20.0]]
    _, _, case = ht.resolve_halfspace(CLASSIC_THIN, soil, rec)
    assert case.layer == 1
    assert hs.split_mask(case, 1).tolist() == [True, False, True, True, False, False]
    # shortest reflected path from the circle (top 17 m) via the interface at 15.5 m
    assert hs.reflection_gap(case.subset(hs.split_mask(case, 1)), 1) == pytest.approx(1.5 + 0.5)
