"""Synthesis over ring modes and wavenumber: against Stokes, the prototype's table, and itself."""

import numpy as np
import pytest

from metrovib.ground import System, point_receptance, line_receptance, stokes
from metrovib.ground.media import soil_medium
from metrovib.ground.ground_params import SoilParams, TunnelParams
from metrovib.ground.receiver_groups import group_receivers
from metrovib.ground.synthesis import synthesize
from metrovib.ground.soil_presets import CLASSIC_SOIL, CLASSIC_THICK, CLASSIC_THIN

# (x, y, z) [m]: above, above and along, side, below-side, straight below
RECEIVERS = np.array([[0, 0, 10.0], [5, 0, 10], [0, 10, 0], [0, -6, -8.0], [0, 0, -20]])


@pytest.fixture
def soil():
    return SoilParams(**CLASSIC_SOIL)


def _synth(system, receivers, f, tol, scale="each"):
    g = group_receivers(receivers, system.a_soil)
    return synthesize(system, 2 * np.pi * f, g.r, g.theta, g.x, g.gidx, tol=tol, scale=scale)


@pytest.mark.parametrize("f", [10.0, 40.0, 80.0])
def test_free_field_cylinder_reproduces_stokes(soil, f):
    # notes check 2: the load on an imaginary cylinder r = a of soil inside soil (I_n inside,
    # K_n outside) is the point force itself. At tol = 1e-4 the control is conservative: the
    # error must be far below tol (1e-5 allows for its factor ~10-100 of margin).
    a = 1.0
    u, info = _synth(System.free_field(soil, a), RECEIVERS, f, 1e-4)
    G = stokes(RECEIVERS - np.array([0, 0, -a]), soil_medium(soil), 2 * np.pi * f)[:, 2, 2]
    assert info["converged"]
    np.testing.assert_allclose(u, G, rtol=1e-5)     # u_z per F_z: + down per + down alike


def test_small_soil_bore_tends_to_stokes(soil):
    # a thick 'lining' of the soil's own material around a bore of radius a_i: the only
    # difference from Stokes is the bore, whose effect must vanish linearly as a_i -> 0
    # (a force on a hole's surface: dipole ~ F a_i). Beside the tunnel the shadow of the bore
    # is absent and the match is tight.
    f, w = 20.0, 2 * np.pi * 20.0
    errs = []
    for ai in (0.05, 0.01):
        tun = TunnelParams(model="pip_thick", radius=ai, thickness=0.5, E=soil.youngs_modulus,
                           poisson=soil.nu, density=soil.density, loss_factor=soil.loss_factor)
        u, info = _synth(System.from_params(tun, soil), RECEIVERS, f, 1e-4)
        G = stokes(RECEIVERS - np.array([0, 0, -ai]), soil_medium(soil), w)[:, 2, 2]
        errs.append(np.abs(u / G - 1))
        assert info["converged"]
    ratio = errs[1] / errs[0]
    assert np.all((ratio[[0, 1, 3, 4]] > 0.15) & (ratio[[0, 1, 3, 4]] < 0.25))  # 0.01/0.05: linear
    assert ratio[2] < 0.1                                   # beside: no dipole term, faster
    assert errs[1][2] < 2e-4 and errs[1].max() < 1e-2       # side: tight; all: within 1 %


# ground notes §3, classic tunnel, |u_v| [m/N] (prototype [C] values, 4 significant digits)
TABLE = {
    "thin": {10: (1.368e-11, 5.368e-12, 1.296e-11), 40: (6.818e-12, 2.189e-12, 7.983e-12),
             80: (1.829e-12, 9.020e-13, 2.933e-12)},
    "thick": {10: (1.388e-11, 5.448e-12, None), 40: (7.174e-12, 2.153e-12, None),
              80: (2.475e-12, 8.510e-13, None)},
}
TABLE_RECEIVERS = [[0, 0, 10.0], [0, 0, 20.0], [0, 20.0, 0]]   # 10 m above, 20 m above, 20 m side


@pytest.mark.parametrize("model", ["thin", "thick"])
def test_classic_tunnel_matches_the_prototype_table(model):
    # an independent prototype (same equations, fixed 25 modes x 3001 xi to 20 /m): agreement to
    # 0.5 % checks geometry, signs and both lining models (the table has 4 digits)
    tunnel = CLASSIC_THIN if model == "thin" else CLASSIC_THICK
    freqs = [10.0, 40.0, 80.0]
    H = point_receptance(tunnel, CLASSIC_SOIL, TABLE_RECEIVERS, freqs)
    for i, f in enumerate(freqs):
        for j, ref in enumerate(TABLE[model][int(f)]):
            if ref is not None:
                assert abs(abs(H[i, j]) / ref - 1) < 5e-3, (model, f, j)


def test_thin_and_thick_linings_agree_within_a_few_db():
    # same tunnel, thin shell at the mean radius vs annulus 2.875-3.125 m. Spot values at the
    # notes' frequencies: up to 2.6 dB (10 m, 80 Hz) in the prototype, so 3 dB; <= 1 dB at 20 m
    # above (notes: <= 0.8 dB). Spot values at other frequencies can differ by 10 dB or more
    # where one model has an interference null (e.g. 45 Hz at x = 10 m), so farther receivers
    # are compared as band energies (3 lines per one-third octave), also within 3 dB.
    rec = [[0, 0, 10.0], [0, 0, 20.0], [0, 20.0, 0]]
    freqs = [10.0, 40.0, 80.0]
    d = 20 * np.log10(np.abs(point_receptance(CLASSIC_THIN, CLASSIC_SOIL, rec, freqs))
                      / np.abs(point_receptance(CLASSIC_THICK, CLASSIC_SOIL, rec, freqs)))
    assert np.max(np.abs(d)) < 3.0
    assert np.max(np.abs(d[:, 1])) < 1.0
    from metrovib.ground import band_lines
    lines = band_lines([50.0], 3)
    far = [[0, 0, 30.0], [10.0, 0, 20.0]]
    e = [np.mean(np.abs(point_receptance(t, CLASSIC_SOIL, far, lines.ravel())).reshape(1, 3, 2) ** 2, axis=1)
         for t in (CLASSIC_THIN, CLASSIC_THICK)]
    assert np.max(np.abs(10 * np.log10(e[0] / e[1]))) < 3.0


def test_invert_driving_point_receptance_of_the_thin_shell():
    # notes §3: 6.0e-10 m/N at 10 Hz (2 digits); needs ~40 ring modes, which the control must find
    H, info = point_receptance(CLASSIC_THIN, CLASSIC_SOIL, [[0, 0, -3.0]], [10.0], return_info=True)
    assert abs(abs(H[0, 0]) / 6.0e-10 - 1) < 0.01
    assert info["n_modes"][0] >= 35 and info["converged"].all()


def test_refining_the_tolerance_changes_levels_by_less_than_it(soil):
    # the controlled result at tol must be within tol of a 10x tighter one (and the tighter one
    # must use more modes or samples: the control really reacts)
    system = System.from_params(TunnelParams(**CLASSIC_THIN), soil)
    for f in (16.0, 63.0):
        u1, i1 = _synth(system, RECEIVERS, f, 1e-3)
        u2, i2 = _synth(system, RECEIVERS, f, 1e-4)
        assert np.all(np.abs(u1 / u2 - 1) < 1e-3)
        assert i2["n_xi"] > i1["n_xi"]


def test_vertical_response_is_symmetric_in_y_and_horizontal_antisymmetric():
    rec = [[3.0, 8.0, 5.0], [3.0, -8.0, 5.0]]
    v = point_receptance(CLASSIC_THIN, CLASSIC_SOIL, rec, [30.0])
    h = point_receptance(CLASSIC_THIN, CLASSIC_SOIL, rec, [30.0], component="horizontal")
    np.testing.assert_allclose(v[0, 0], v[0, 1], rtol=1e-6)
    np.testing.assert_allclose(h[0, 0], -h[0, 1], rtol=1e-6)


def test_narrow_arc_load_equals_the_point_load():
    # sin(n phi0)/(n phi0) -> 1: a 2 cm wide load is a point load for receivers >= 10 m;
    # a 2 m wide one (phi0 = 0.33 rad) must change the response (it filters higher modes)
    rec = [[0, 0, 10.0], [0, 10.0, 0]]
    p = point_receptance(CLASSIC_THIN, CLASSIC_SOIL, rec, [60.0])
    narrow = point_receptance(dict(CLASSIC_THIN, load_width=0.02), CLASSIC_SOIL, rec, [60.0])
    wide = point_receptance(dict(CLASSIC_THIN, load_width=2.0), CLASSIC_SOIL, rec, [60.0])
    np.testing.assert_allclose(narrow, p, rtol=1e-4)
    assert np.max(np.abs(wide / p - 1)) > 1e-3


def test_line_receptance_is_the_xi_zero_term_and_independent_of_x():
    # a uniform line load: u = u~(xi = 0), same at every x; it must equal the integral over x of
    # the point receptance, checked against the same synthesis at xi = 0 through x-symmetry:
    # here simply against a direct modal sum with many more modes
    rec = [[0, 0, 12.0], [40.0, 0, 12.0], [0, 12.0, 0]]
    H, info = line_receptance(CLASSIC_THIN, CLASSIC_SOIL, rec, [20.0], return_info=True)
    np.testing.assert_allclose(H[0, 0], H[0, 1], rtol=1e-12)
    from metrovib.ground.synthesis import modal_integrand
    s = System.from_params(TunnelParams(**CLASSIC_THIN), SoilParams(**CLASSIC_SOIL))
    ref = modal_integrand(s, 40, np.zeros(1), 2 * np.pi * 20, np.array([12.0, 12.0]),
                          np.array([np.pi, np.pi / 2]))[:, 0].sum(0)
    np.testing.assert_allclose(H[0, [0, 2]], ref, rtol=1e-3)
    assert info["n_modes"][0] < 41


def test_invert_line_dynamic_stiffness_matches_the_notes():
    # notes §1.7 [C]: K_inv(xi = 0) = 4.6e8 + 6.5e8i N/m^2 at 40 Hz and 3.7e8 + 1.9e9i at 125 Hz
    # (2 digits): 1 / line receptance at the invert of the thin shell; a slowly converging
    # ring-mode series (the remainder estimate must add modes well beyond k_s a + 4)
    H, info = line_receptance(CLASSIC_THIN, CLASSIC_SOIL, [[0, 0, -3.0]], [40.0, 125.0],
                              return_info=True)
    K = 1 / H[:, 0]
    np.testing.assert_allclose(K.real, [4.6e8, 3.7e8], rtol=0.015)
    np.testing.assert_allclose(K.imag, [6.5e8, 1.9e9], rtol=0.01)
    assert np.all(info["n_modes"] > 30)
