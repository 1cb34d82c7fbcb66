"""Tunnel in a layered half-space (fictitious-force method): physics checks of each step.

Soil of the classic PiP studies (c_s 309, c_p 944 m/s, 2000 kg/m^3, eta 0.1) unless stated.
Tolerances refer to the solver's ``tol`` (relative, per receiver) or to closed-form limits.
"""

from __future__ import annotations

import numpy as np
import pytest

import metrovib.ground.halfspace_tunnel as ht
import metrovib.ground.hs_wavenumber as hw
from metrovib.errors import CaseError
from metrovib.ground import System, line_receptance, point_receptance
from metrovib.ground.ground_params import soil_params
from metrovib.ground.soil_presets import CLASSIC_SOIL, CLASSIC_THIN
from metrovib.halfspace import LayeredSoilParams, point_load_response

FS = soil_params(CLASSIC_SOIL)
LAYER = dict(shear_wave_speed=FS.cs, compression_wave_speed=FS.cp, density=2000.0, loss_factor=0.1)


def homogeneous(depth, n_split=0, h=2.0):
    return LayeredSoilParams(axis_depth=depth, layers=[dict(LAYER, thickness=h)] * n_split + [LAYER])


def db(x):
    return 20 * np.log10(np.abs(x))


# ------------------------------------------------------------------ step 1 (+2) in a full space

def test_fictitious_forces_reproduce_pip_field_in_full_space():
    """Circle forces in a cavity-free full space give the PiP exterior field (point and line).

    green='full_space' uses closed-form Stokes kernels of the tunnel layer instead of the
    half-space, so the difference to ``point_receptance`` is only the fictitious-force step
    (tractions, circle sampling, (xi, eta) quadrature). Both sides converge to 3e-3.
    """
    rec = np.array([[0.0, 0.0, 10.0], [0.0, 5.0, 10.0], [3.0, 8.0, -12.0]])
    f = [10.0, 40.0]
    soil = homogeneous(30.0)
    H0 = point_receptance(CLASSIC_THIN, CLASSIC_SOIL, rec, f, tol=1e-3)
    H1, info = point_receptance(CLASSIC_THIN, soil, rec, f, tol=3e-3, green="full_space",
                                          return_info=True)
    assert np.all(info["converged"])
    assert np.max(np.abs(H1 / H0 - 1)) < 3e-3
    L0 = line_receptance(CLASSIC_THIN, CLASSIC_SOIL, rec, f, tol=1e-3)
    L1 = line_receptance(CLASSIC_THIN, soil, rec, f, tol=3e-3, green="full_space")
    assert np.max(np.abs(L1 / L0 - 1)) < 3e-3


def test_fictitious_tractions_are_the_load_without_tunnel():
    """No tunnel (soil inside the imaginary cylinder): the fictitious force is the applied load."""
    sysff = System.free_field(FS, 3.0)
    xi = np.linspace(0.0, 2.0, 7)
    q, _ = ht.fictitious_tractions(sysff, 8, xi, 2 * np.pi * 30.0)
    n = np.arange(9)
    expected = np.where(n == 0, 1.0, 2.0) / (2 * np.pi * 3.0)
    assert np.allclose(q[..., 2], expected[:, None], rtol=1e-9, atol=1e-12)
    assert np.allclose(q[..., :2], 0.0, atol=1e-9 * expected.max())


# ------------------------------------------------------------------------- step 3: the half-space

def test_point_force_via_circle_equals_layered_green_function():
    """Without a tunnel there is nothing to back-scatter: the method must give the layered
    half-space's point-force response (Hankel route of metrovib.halfspace, independent code),
    here for a three-layer profile with receivers on the surface and in another layer."""
    D = 20.0
    soil = LayeredSoilParams(axis_depth=D, layers=[
        dict(LAYER, thickness=5.0),
        dict(shear_wave_speed=200.0, compression_wave_speed=600.0, density=1900.0, loss_factor=0.05,
             thickness=10.0),
        LAYER])
    rec = np.array([[0.0, 0.0, D], [0.0, 10.0, D], [5.0, 5.0, D], [0.0, 0.0, 10.0]])
    f = [10.0, 40.0]
    H = point_receptance(System.free_field(FS, 3.0), soil, rec, f, tol=3e-3)
    rr = np.column_stack([rec[:, 0], rec[:, 1], D - rec[:, 2]])
    ref = point_load_response(soil, D + 3.0, rr, f, tol=1e-5).displacement[..., 2]
    assert np.max(np.abs(H / ref - 1)) < 3e-3


def test_split_layers_equal_homogeneous_half_space():
    """Homogeneous soil cut into 8 identical 2 m layers above the tunnel = one half-space."""
    rec = np.array([[0.0, 0.0, 20.0], [0.0, 12.0, 20.0], [4.0, 6.0, 10.0]])
    H1 = point_receptance(CLASSIC_THIN, homogeneous(20.0), rec, [30.0], tol=1e-2)
    H8 = point_receptance(CLASSIC_THIN, homogeneous(20.0, 8), rec, [30.0], tol=1e-2)
    assert np.max(np.abs(H8 / H1 - 1)) < 1e-7


def test_deep_tunnel_approaches_full_space():
    """Receivers 10 m above the axis: the surface reflection fades with depth.

    Estimate of the reflected wave at 40 Hz: geometric 10 / (2 D - 10) times the P-wave damping
    exp(-eta k_p (D - 10)) -> 2.4e-2 (0.2 dB) at D = 60 m, 2e-3 (0.02 dB) at D = 120 m.
    """
    rec = np.array([[0.0, 0.0, 10.0], [0.0, 5.0, 10.0]])
    f = [40.0]
    H0 = point_receptance(CLASSIC_THIN, CLASSIC_SOIL, rec, f, tol=1e-3)
    dev = {}
    for D in (30.0, 120.0):
        H = point_receptance(CLASSIC_THIN, homogeneous(D), rec, f, tol=3e-3)
        dev[D] = np.max(np.abs(db(H / H0)))
    assert dev[120.0] < 0.1
    assert dev[30.0] > 3 * dev[120.0]


def test_surface_static_limit_mindlin_over_kelvin():
    """At the surface above the tunnel, statics: half-space / full-space = Mindlin / Kelvin.

    For a buried vertical point force at depth c, at the epicentre, Mindlin's surface
    displacement is (3 - 2 nu) / (4 pi mu c) and Kelvin's at distance c is 1 / (4 pi mu c):
    the ratio is 3 - 2 nu = 2.12. A tunnel at D = 20 m (D / a = 6.7) at 0.5 Hz (k_p D = 0.07):
    its full-space far field is Kelvin-like, so the ratio must approach 2.12; allowed 2 %
    (the dynamic correction is ~0.5 % for the point force, cf. the point-force check).
    """
    D = 20.0
    rec = np.array([[0.0, 0.0, D]])
    H0 = point_receptance(CLASSIC_THIN, CLASSIC_SOIL, rec, [0.5], tol=1e-3)
    H = point_receptance(CLASSIC_THIN, homogeneous(D), rec, [0.5], tol=3e-3)
    ratio = abs(H[0, 0] / H0[0, 0])
    assert abs(ratio / (3 - 2 * FS.nu) - 1) < 0.02


# --------------------------------------------------------------------------------- convergence

def test_convergence_with_tolerance_and_circle_points(monkeypatch):
    """Tighter tol: more modes / wavenumber nodes, and the coarse result within its tol; doubling
    the circle points changes the result by less than tol / 10 (the a-priori rule's target)."""
    soil = homogeneous(15.0)
    rec = np.array([[0.0, 0.0, 15.0], [0.0, 15.0, 15.0], [5.0, 5.0, 15.0]])
    f = [40.0]
    Hc, ic = point_receptance(CLASSIC_THIN, soil, rec, f, tol=1e-2, return_info=True)
    Hf, jf = point_receptance(CLASSIC_THIN, soil, rec, f, tol=1e-3, return_info=True)
    assert np.all(ic["converged"]) and np.all(jf["converged"])
    assert np.max(np.abs(Hc / Hf - 1)) < 1e-2
    assert jf["n_xi"][0] >= ic["n_xi"][0] and jf["n_modes"][0] >= ic["n_modes"][0]
    rule = ht._circle_for
    monkeypatch.setattr(ht, "_circle_for", lambda *a: 2 * rule(*a))
    H2, i2 = point_receptance(CLASSIC_THIN, soil, rec, f, tol=1e-3, return_info=True)
    assert i2["n_circle"][0] == 2 * jf["n_circle"][0]
    assert np.max(np.abs(H2 / Hf - 1)) < 1e-4


# ------------------------------------------------------------------------ input and the cache

def test_inputs_are_checked():
    with pytest.raises(CaseError, match="cuts the tunnel"):
        point_receptance(CLASSIC_THIN, homogeneous(20.0, 1, h=18.0), [[0, 0, 20.0]], [10.0])
    with pytest.raises(CaseError, match="inside the tunnel or its lining"):
        point_receptance(CLASSIC_THIN, homogeneous(20.0), [[0, 1.0, 0.0]], [10.0])
    with pytest.raises(CaseError, match="above the surface"):
        point_receptance(CLASSIC_THIN, homogeneous(20.0), [[0, 0, 21.0]], [10.0])
    with pytest.raises(CaseError, match="below the surface"):
        point_receptance(CLASSIC_THIN, homogeneous(2.0), [[0, 0, 2.0]], [10.0])


def test_cache_round_trip(tmp_path):
    soil = dict(model="half_space", axis_depth=15.0, layers=[LAYER])
    rec = [[0.0, 0.0, 15.0], [0.0, 10.0, 15.0]]
    H1 = point_receptance(CLASSIC_THIN, soil, rec, [20.0], tol=1e-2, cache_dir=tmp_path)
    H2, info = point_receptance(CLASSIC_THIN, soil, rec, [20.0], tol=1e-2,
                                          cache_dir=tmp_path, return_info=True)
    assert info.get("cached") and np.array_equal(H1, H2)


def test_free_surface_doubles_near_vertical_arrivals():
    """Deep enough for plane-wave-like arrivals at the epicentre (k_p D = 16-32 at D = 60 m):
    a plane wave at normal incidence doubles at a free surface. The tunnel's ratio is within
    0.1 of 2, like the buried point force's (metrovib.halfspace Hankel route over Stokes)."""
    D = 60.0
    soil = homogeneous(D)
    f = [40.0, 80.0]
    H0 = point_receptance(CLASSIC_THIN, CLASSIC_SOIL, [[0.0, 0.0, D]], f, tol=1e-3)
    H = point_receptance(CLASSIC_THIN, soil, [[0.0, 0.0, D]], f, tol=3e-3)
    ratio = np.abs(H / H0)[:, 0]
    assert np.all(np.abs(ratio - 2.0) < 0.1)


def test_reflected_field_at_the_tunnel_fades_with_depth():
    """The method's neglected term scales with the surface-reflected field at the tunnel: 1 m
    above the crown at 10 Hz it is 57 % of the PiP field at 4 a depth and 3.5 % at 13 a."""
    rec = [[0.0, 0.0, 4.0]]
    H0 = point_receptance(CLASSIC_THIN, CLASSIC_SOIL, rec, [10.0], tol=1e-3)
    eps = {}
    for D in (12.0, 40.0):
        H = point_receptance(CLASSIC_THIN, homogeneous(D), rec, [10.0], tol=1e-2)
        eps[D] = abs(H[0, 0] / H0[0, 0] - 1)
    assert eps[12.0] > 0.3 and eps[40.0] < 0.05


def test_eta_quadrature_matches_transfer_2p5d_at_one_wavenumber():
    """At one xi (not 0: the x-force coupling and the odd entries matter), the circle forces
    applied through this module's eta quadrature equal the same forces applied through
    metrovib.halfspace.transfer_2p5d (adaptive xi_y integral), summed over the circle points."""
    from metrovib.halfspace import transfer_2p5d

    soil = LayeredSoilParams(axis_depth=16.0, layers=[
        dict(thickness=8.0, shear_wave_speed=180.0, compression_wave_speed=400.0, density=1850.0,
             loss_factor=0.05), dict(LAYER, loss_factor=0.05)])
    freq, xi0 = 30.0, np.array([0.35])
    omega = 2 * np.pi * freq
    y_rec = np.array([0.0, 7.0, 15.0])
    rec = np.column_stack([0 * y_rec, y_rec, np.full(3, 16.0)])
    _, _, case = ht.resolve_halfspace(CLASSIC_THIN, soil, rec)
    a, n_pts, n_max = case.system.a_soil, 24, 9
    q, _ = ht.fictitious_tractions(case.system, n_max, xi0, omega)
    circle = ht.circle_forces(q, a, n_pts)
    depth = soil.axis_depth + circle.depth
    nodes = hw.grid(case, omega, 1e-4, 2)
    table = hw.KernelTable(case, omega, nodes, depth, np.array([0.0]), False)
    Q = hw.projections(table, circle.y, circle.paired, nodes, xi0, y_rec, np.zeros(3, int))
    mine = hw.synthesize_receivers(Q, circle.force, nodes, np.zeros(3), True)[1][0]
    # reference: every point force (mirrors included) through transfer_2p5d
    ys, ds, Fs = [], [], []
    for j in range(circle.y.size):
        F = circle.force[0, 0, j]
        ys.append(circle.y[j]), ds.append(j), Fs.append(F)
        if circle.paired[j]:
            ys.append(-circle.y[j]), ds.append(j), Fs.append(F * np.array([1, -1, 1]))
    ys, ds, Fs = np.array(ys), np.array(ds), np.array(Fs)
    offs = (y_rec[:, None] - ys[None, :])
    G, _ = transfer_2p5d(soil, xi0, offs.ravel(), freq, depth, 0.0, tol=1e-5)
    G = G[0].reshape(depth.size, 3, ys.size, 3, 3)                 # (src depth, rec, point, a, b)
    ref = np.array([sum(G[ds[p], r, p, 2] @ Fs[p] for p in range(ys.size)) for r in range(3)])
    assert np.max(np.abs(mine / ref - 1)) < 2e-3


def test_point_receptance_dispatches_on_the_soil_model_and_the_old_names_warn():
    """One public function per concept: a half-space soil reaches the half-space solution, the
    0.1 names give the same numbers with a DeprecationWarning, bad combinations name the key."""
    import metrovib.ground as g
    from metrovib.ground.halfspace_tunnel import halfspace_point_receptance as hs_point
    from metrovib.ground.transfer import fullspace_point_receptance

    soil = homogeneous(20.0)
    rec = [[0.0, 4.0, 20.0]]
    H = g.point_receptance(CLASSIC_THIN, soil, rec, [10.0], tol=1e-2)
    np.testing.assert_array_equal(H, hs_point(CLASSIC_THIN, soil, rec, [10.0], tol=1e-2))
    H_dict = g.point_receptance(CLASSIC_THIN, soil.model_dump(), rec, [10.0], tol=1e-2)
    np.testing.assert_array_equal(H_dict, H)
    with pytest.warns(DeprecationWarning, match="point_receptance"):
        np.testing.assert_array_equal(g.halfspace_point_receptance(CLASSIC_THIN, soil, rec, [10.0], tol=1e-2), H)
    with pytest.warns(DeprecationWarning, match="line_receptance"):
        g.halfspace_line_receptance(CLASSIC_THIN, soil, rec, [10.0], tol=1e-2)
    Hf = g.point_receptance(CLASSIC_THIN, CLASSIC_SOIL, [[0.0, 4.0, 6.0]], [10.0])
    np.testing.assert_array_equal(Hf, fullspace_point_receptance(CLASSIC_THIN, CLASSIC_SOIL, [[0.0, 4.0, 6.0]], [10.0]))
    with pytest.raises(CaseError, match="component"):
        g.point_receptance(CLASSIC_THIN, soil, rec, [10.0], component="horizontal")
    with pytest.raises(CaseError, match="green"):
        g.point_receptance(CLASSIC_THIN, CLASSIC_SOIL, rec, [10.0], green="layered")
    with pytest.raises(CaseError, match="soil.model"):
        g.point_receptance(CLASSIC_THIN, {"model": "rock"}, rec, [10.0])
