"""Element physics of the tunnel-soil model against closed forms (ground notes §3, checks 3-5)."""

import numpy as np
import pytest
from scipy.special import iv, ivp, kv, kvp

from metrovib.ground.bessel import i_ratios, k_ratios
from metrovib.ground.cavity import cavity_stiffness
from metrovib.ground.coupled import System, interface_displacement, soil_field
from metrovib.ground.media import Medium, soil_medium
from metrovib.ground.ground_params import SoilParams, TunnelParams
from metrovib.ground.shell import flugge_stiffness, in_vacuo_frequencies
from metrovib.ground.soil_presets import CLASSIC_SOIL
from metrovib.ground.stokes import kelvin, stokes

Z = np.array([0.05 + 0.02j, 0.9 + 2.0j, 35.0 + 4.0j, 0.01 + 0.3j])


@pytest.fixture
def soil():
    return SoilParams(**CLASSIC_SOIL)


def test_bessel_ratios_match_scipy():
    # the recurrences must agree with scipy's unscaled functions to rounding (1e-12: forward
    # recurrence for K is stable, I uses ive directly)
    v, d = k_ratios(25, Z, 0.7 * Z)
    vi, di = i_ratios(25, 0.7 * Z, Z)
    for n in (0, 1, 7, 25):
        np.testing.assert_allclose(v[n], kv(n, Z) / kv(n, 0.7 * Z), rtol=1e-12)
        np.testing.assert_allclose(d[n], kvp(n, Z) / kv(n, Z), rtol=1e-12)
        np.testing.assert_allclose(vi[n], iv(n, 0.7 * Z) / iv(n, Z), rtol=1e-12)
        np.testing.assert_allclose(di[n], ivp(n, 0.7 * Z) / iv(n, 0.7 * Z), rtol=1e-12)


def test_bessel_ratios_do_not_overflow_at_large_argument():
    v, d = k_ratios(40, np.array([900.0 + 1j]), np.array([600.0 + 1j]))
    assert np.all(np.isfinite(v)) and np.all(np.isfinite(d))
    np.testing.assert_allclose(v[0], np.exp(-300.0) * np.sqrt(600 / 900), rtol=1e-3)


def test_cavity_n0_xi0_static_and_dynamic(soil):
    # notes §3 check 3: static 2 mu / a; dynamic 2 mu*/a + (lambda* + 2 mu*) alpha K0(alpha a)/K1(alpha a)
    m, a = soil_medium(soil), 3.0
    k_static = cavity_stiffness(0, np.zeros(1), 2 * np.pi * 1e-5, a, m)[0, 0, 2, 2]
    assert abs(k_static / (2 * m.mu / a) - 1) < 1e-6            # O((k a)^2 log) from omega > 0
    assert abs(2 * m.mu.real / a - 1.273e8) < 1e5                # the notes' number
    for f in (10.0, 40.0, 125.0):
        w = 2 * np.pi * f
        alpha = np.sqrt(-m.kp2(w) + 0j)
        exact = 2 * m.mu / a + (m.lam + 2 * m.mu) * alpha * kv(0, alpha * a) / kv(1, alpha * a)
        K = cavity_stiffness(0, np.zeros(1), w, a, m)[0, 0]
        assert abs(K[2, 2] / exact - 1) < 1e-12
        assert abs(K[0, 2]) < 1e-6 * abs(K[2, 2])                 # xi = 0: no x-r coupling


def test_cavity_stiffness_is_symmetric_at_xi_zero_and_dissipative(soil):
    # reciprocity: the (x, r) and (theta, r) blocks of a ring mode at xi = 0 are symmetric; the
    # imaginary part (radiation + hysteresis) of the radial entry is positive for exp(+i w t)
    K = cavity_stiffness(6, np.array([0.0, 0.3]), 2 * np.pi * 40, 3.0, soil_medium(soil))
    np.testing.assert_allclose(K[1:, 0, 1, 2], K[1:, 0, 2, 1], rtol=1e-10)
    assert np.all(K[:, :, 2, 2].imag > 0)


SHELL = dict(a=3.0, h=0.25, E=50e9, nu=0.3, rho=2500.0)


def test_flugge_in_vacuo_checks():
    a, h, E, nu, rho = SHELL.values()
    breathing = in_vacuo_frequencies(0, 0.0, a, h, E, nu, rho)[-1] / (2 * np.pi)
    assert abs(breathing - np.sqrt(E / (rho * (1 - nu ** 2))) / (2 * np.pi * a)) < 0.2   # 248.7 Hz, + bending
    # inextensional ring mode: w^2 = E I n^2 (n^2 - 1)^2 / (rho A a^4 (n^2 + 1)) with I/A = h^2/12
    # per unit length of a plate (plane strain: E / (1 - nu^2))
    n = 2
    ring = np.sqrt(E / (1 - nu ** 2) * h ** 2 / 12 * n ** 2 * (n ** 2 - 1) ** 2
                   / (rho * a ** 4 * (n ** 2 + 1))) / (2 * np.pi)
    f2 = in_vacuo_frequencies(2, 0.0, a, h, E, nu, rho)[0] / (2 * np.pi)
    assert abs(f2 / ring - 1) < 2e-3 and abs(f2 - 16.05) < 0.01
    # n = 1, long wave: Euler beam of a thin tube, w = xi^2 sqrt(E I / rho A), I/A = a^2 / 2
    xi = 0.01
    beam = xi ** 2 * a * np.sqrt(E / (2 * rho))
    w1 = in_vacuo_frequencies(1, xi, a, h, E, nu, rho)[0]
    assert abs(w1 / beam - 1) < 2e-3                              # 0.948 vs 0.949 rad/s
    # n = 0, long wave: rod wave sqrt(E / rho) (free Poisson contraction), torsion sqrt(G / rho)
    w0 = in_vacuo_frequencies(0, xi, a, h, E, nu, rho)
    assert abs(w0[1] / xi / np.sqrt(E / rho) - 1) < 1e-4
    assert abs(w0[0] / xi / np.sqrt(E / (2 * (1 + nu)) / rho) - 1) < 1e-3


def test_flugge_operator_is_hermitian():
    # K12, K13 are imaginary and antisymmetric: the undamped shell conserves energy
    a, h, E, nu, rho = SHELL.values()
    D = flugge_stiffness(np.arange(5)[:, None], np.linspace(0, 3, 7), 0.0, a, h, E, nu, rho)
    np.testing.assert_allclose(D, np.conj(np.swapaxes(D, -1, -2)), rtol=1e-14, atol=1e-9 * abs(D).max())


def test_massless_shell_is_the_loaded_cavity(soil):
    # a shell with (almost) no stiffness and no mass transmits the load straight to the cavity
    tun = TunnelParams(model="pip_thin", radius=3.0, thickness=0.25, E=1e-3, poisson=0.3, density=1e-12)
    s = System.from_params(tun, soil)
    xi, w = np.linspace(0.0, 2.0, 9), 2 * np.pi * 30
    u = interface_displacement(s, 8, xi, w)
    K = cavity_stiffness(8, xi, w, 3.0, soil_medium(soil))
    q = np.zeros(u.shape, complex)
    q[..., 2] = (np.where(np.arange(9) == 0, 1, 2) / (6 * np.pi))[:, None]
    ref = np.linalg.solve(K[1:], q[1:, ..., None])[..., 0]
    np.testing.assert_allclose(u[1:], ref, rtol=1e-8, atol=1e-12 * abs(ref).max())
    np.testing.assert_allclose(u[0][:, [0, 2]], np.linalg.solve(K[0][:, ::2, ::2], q[0][:, ::2, None])[..., 0],
                               rtol=1e-8)


def test_soil_lining_is_independent_of_its_outer_radius(soil):
    # a thick 'lining' of the soil's own material is no interface at all: the soil field at
    # 12 m must not depend on where the lining ends (notes check 5, 4e-15 in the prototype)
    xi, w = np.linspace(0.0, 3.0, 31), 2 * np.pi * 40
    out = []
    for ao in (1.0, 2.5):
        tun = TunnelParams(model="pip_thick", radius=0.5, thickness=ao - 0.5, E=soil.youngs_modulus,
                           poisson=soil.nu, density=soil.density, loss_factor=soil.loss_factor)
        s = System.from_params(tun, soil)
        out.append(soil_field(s, interface_displacement(s, 10, xi, w), xi, w, [12.0])[0])
    np.testing.assert_allclose(out[0], out[1], rtol=1e-9, atol=1e-9 * abs(out[0]).max())


def test_stokes_static_limit_is_kelvin_and_reciprocal(soil):
    m = soil_medium(soil)
    dx = np.array([[3.0, -4.0, 12.0], [0.0, 0.0, 10.0]])
    K = kelvin(dx, soil.shear_modulus, soil.nu)
    G = stokes(dx, Medium(m.lam.real, m.mu.real, m.rho), 2 * np.pi * 1e-4)
    np.testing.assert_allclose(G.real, K, rtol=1e-6)
    np.testing.assert_allclose(G, np.swapaxes(G, -1, -2))
    # far field of the z-force straight above: shear part vanishes, P-wave 1/(4 pi (lam+2mu) R)
    w = 2 * np.pi * 500.0
    el = Medium(m.lam.real, m.mu.real, m.rho)
    R = 2000.0
    gzz = stokes(np.array([0.0, 0.0, R]), el, w)[2, 2]
    assert abs(abs(gzz) * 4 * np.pi * (el.lam + 2 * el.mu).real * R - 1) < 1e-2
