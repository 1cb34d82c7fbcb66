"""Point-force Green's functions: static limits, Rayleigh far field, layering, 2.5D consistency."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import hankel2

from hs_profiles import homogeneous, two_layer
from metrovib.errors import CaseError
from metrovib.halfspace import (LayeredSoilParams, discretise, kernels, point_load_response,
                                rayleigh_speed, static_asymptote, transfer_2p5d)

ETA = 0.02


def _moduli(soil):
    layer = soil.layers[0]
    return layer.mu * (1 + 1j * layer.loss_factor), layer.nu


def _mindlin_uz(mu, nu, r, z, c):
    """Mindlin: vertical displacement (down) at depth z, radius r, unit downward force at depth c."""
    r1, r2 = np.sqrt(r ** 2 + (z - c) ** 2), np.sqrt(r ** 2 + (z + c) ** 2)
    return (((3 - 4 * nu) / r1 + (8 * (1 - nu) ** 2 - (3 - 4 * nu)) / r2 + (z - c) ** 2 / r1 ** 3
             + ((3 - 4 * nu) * (z + c) ** 2 - 2 * c * z) / r2 ** 3 + 6 * c * z * (z + c) ** 2 / r2 ** 5)
            / (16 * np.pi * mu * (1 - nu)))


def test_static_asymptote_is_the_large_k_limit():
    """C = lim k G(k): closed forms (surface: Boussinesq–Cerruti, interior: Kelvin) vs the kernels
    at k = 300 k_s, where the dynamic correction is ~(k_s/k)^2 ~ 1e-5."""
    prof = discretise(homogeneous(), [0.0, 5.0])
    omega = 2 * np.pi * 5.0
    kbig = 300 * omega / 200.0
    for node in (0, 1):
        c = static_asymptote(prof, node, omega)
        kern = kernels(prof, omega, np.array([kbig]), node, [node])
        for key, value in kern.items():
            got = kbig * value[0, 0]
            scale = abs(c["zz"])
            assert abs(got - c[key]) < 1e-4 * scale, (node, key)


def _boussinesq_errors(f, soil):
    mu, nu = _moduli(soil)
    r = np.array([2.0, 5.0, 10.0])
    rec = np.stack([r, 0 * r, 0 * r], -1)
    res = point_load_response(soil, 0.0, rec, [f], "z", tol=1e-7)
    assert res.converged
    uz = (1 - nu) / (2 * np.pi * mu * r)
    ur = -(1 - 2 * nu) / (4 * np.pi * mu * r)
    u = res.displacement[0]
    return np.abs(u[:, 2] / uz - 1), np.abs(u[:, 0] / ur - 1), np.abs(u[:, 1]).max()


def test_surface_point_force_tends_to_boussinesq():
    """Unit downward force on the surface at 0.01 and 0.03 Hz (k_s r <= 0.01) vs Boussinesq with the
    complex modulus mu*: the relative error is the dynamic correction, first order in k_s r (an
    imaginary, near-rigid-body term, ~1.2 k_s r), so it must fall by ~3 when f falls by 3."""
    soil = homogeneous(ETA)
    ez_lo, er_lo, uy = _boussinesq_errors(0.01, soil)
    ez_hi, er_hi, _ = _boussinesq_errors(0.03, soil)
    assert ez_lo.max() < 5e-3 and er_lo.max() < 1e-4
    assert uy == 0.0
    np.testing.assert_allclose(ez_hi / ez_lo, 3.0, rtol=0.02)


def test_surface_horizontal_force_tends_to_cerruti():
    """Unit force along y on the surface, 0.01 Hz, vs Cerruti (theta from the force):
    u_t = [(1 - nu) + nu cos^2 t] / (2 pi mu r) along the force, nu sin t cos t / (2 pi mu r) across,
    u_z = (1 - 2 nu) cos t / (4 pi mu r), down ahead of the force."""
    soil = homogeneous(ETA)
    mu, nu = _moduli(soil)
    r, t = 6.0, np.deg2rad([0.0, 30.0, 75.0, 120.0])
    rec = np.stack([-r * np.sin(t), r * np.cos(t), 0 * t], -1)    # t measured from +y
    u = point_load_response(soil, 0.0, rec, [0.01], "y", tol=1e-7).displacement[0]
    along = ((1 - nu) + nu * np.cos(t) ** 2) / (2 * np.pi * mu * r)
    across = nu * np.sin(t) * np.cos(t) / (2 * np.pi * mu * r)
    uz = (1 - 2 * nu) * np.cos(t) / (4 * np.pi * mu * r)
    scale = abs(along).max()
    assert np.abs(u[:, 1] - along).max() < 5e-3 * scale
    assert np.abs(-u[:, 0] - across).max() < 5e-3 * scale        # "across" = -x for t from +y
    assert np.abs(u[:, 2] - uz).max() < 5e-3 * scale


def test_buried_point_force_tends_to_mindlin():
    """Downward force at 5 m depth, 0.01 Hz (k_s R < 0.004): vertical displacement at the surface
    and at depth (above, below, beside the force) vs Mindlin; the real part carries the static
    solution with an error O((k_s R)^2) < 1e-4, the imaginary part the O(k_s R) dynamic term."""
    soil = homogeneous(ETA)
    mu, nu = _moduli(soil)
    c = 5.0
    rec = np.array([[0, 0, 0.0], [5, 0, 0], [0, 10, 0], [3, 0, 5.0], [5, 0, 10.0], [0, 0, 8],
                    [4, 0, 2.0]])
    res = point_load_response(soil, c, rec, [0.01], "z", tol=1e-7)
    assert res.converged
    ref = _mindlin_uz(mu, nu, np.hypot(rec[:, 0], rec[:, 1]), rec[:, 2], c)
    err = res.displacement[0, :, 2] / ref - 1
    assert np.abs(err.real).max() < 1e-4
    assert np.abs(err).max() < 5e-3


def test_far_field_is_a_rayleigh_wave():
    """Surface force on a homogeneous half-space, 50 Hz, receivers 10-16 Rayleigh wavelengths
    away: the phase slope gives c_R within 0.2 %; the response is A H0(k_R* r) (amplitude
    ~ r^-1/2 exp(-Im k_R* r), k_R* from the damped c_R) plus body waves ~ 1/r^2 (a 3-term least
    squares fit leaves < 0.5 %), and |u| e^{-Im k r} r^(1/2) is flat to 5 %."""
    soil = homogeneous(ETA)
    layer = soil.layers[0]
    f = 50.0
    omega = 2 * np.pi * f
    c_r = rayleigh_speed(layer.nu, layer.cs)
    k_r = omega / rayleigh_speed(layer.nu, layer.cs * np.sqrt(1 + 1j * ETA))
    lam = c_r / f
    r = np.linspace(10 * lam, 16 * lam, 25)
    res = point_load_response(soil, 0.0, np.stack([r, 0 * r, 0 * r], -1), [f], "z", tol=1e-6)
    u = res.displacement[0, :, 2]
    slope = np.polyfit(r, np.unwrap(np.angle(u)), 1)[0]
    assert -omega / slope == pytest.approx(c_r, rel=2e-3)
    k_p, k_s = omega / (layer.cp * np.sqrt(1 + 1j * ETA)), omega / (layer.cs * np.sqrt(1 + 1j * ETA))
    basis = np.stack([hankel2(0, k_r * r), np.exp(-1j * k_s * r) / r ** 2,
                      np.exp(-1j * k_p * r) / r ** 2], -1)
    coef, *_ = np.linalg.lstsq(basis, u, rcond=None)
    assert np.abs(basis @ coef - u).max() < 5e-3 * np.abs(u).max()
    flat = np.abs(u) * np.sqrt(r) * np.exp(-k_r.imag * r)
    assert flat.std() / flat.mean() < 0.05


def test_split_half_space_gives_the_same_response():
    """The homogeneous half-space cut into 8 layers of 1.5 m: same response at the surface and at
    depth (the integrals see the same kernels to rounding, so agree far below tol)."""
    rec = np.array([[3.0, 4.0, 0.0], [10.0, 0.0, 0.0], [2.0, 0.0, 7.0]])
    one = point_load_response(homogeneous(ETA), 5.0, rec, [20.0], "x", tol=1e-6).displacement
    many = point_load_response(homogeneous(ETA, n_split=8), 5.0, rec, [20.0], "x",
                               tol=1e-6).displacement
    assert np.abs(many - one).max() < 1e-8 * np.abs(one).max()


@pytest.mark.parametrize("direction", ["z", "x"])
def test_hankel_integral_converges_with_tolerance(direction):
    """Tightening tol: counts grow and the error against a tol = 1e-9 reference shrinks; the error
    at each tol stays below ~10 tol (the Kronrod estimate is conservative)."""
    soil = two_layer()
    rec = np.array([[0.0, 0.0, 0.0], [5.0, 0.0, 0.0], [20.0, 10.0, 0.0]])
    ref = point_load_response(soil, 6.0, rec, [40.0], direction, tol=1e-9).displacement
    errs, counts = [], []
    for tol in (1e-2, 1e-4, 1e-6):
        res = point_load_response(soil, 6.0, rec, [40.0], direction, tol=tol)
        errs.append(np.abs(res.displacement - ref).max() / np.abs(ref).max())
        counts.append(res.info[0][0].n_evals)
        assert errs[-1] < 10 * tol
    assert counts[0] < counts[1] < counts[2]
    assert errs[2] < errs[0]


def test_2p5d_integral_converges_with_tolerance():
    """The xi_y integral of the 2.5D transfer: same behaviour as the Hankel integral."""
    soil = two_layer()
    xi = np.array([0.0, 0.3, 1.2])
    y = np.array([0.0, 4.0, 15.0])
    ref, _ = transfer_2p5d(soil, xi, y, 40.0, 6.0, 0.0, tol=1e-9)
    counts, errs = [], []
    for tol in (1e-2, 1e-4, 1e-6):
        g, info = transfer_2p5d(soil, xi, y, 40.0, 6.0, 0.0, tol=tol)
        errs.append(np.abs(g - ref).max() / np.abs(ref).max())
        counts.append(sum(q.n_evals for q in info))
        assert all(q.converged for q in info)
        assert errs[-1] < 10 * tol
    assert counts[0] < counts[1] < counts[2]


def test_2p5d_transfer_inverts_to_the_point_load_response():
    """Independent routes: the inverse x-transform of the 2.5D transfer (Cartesian kernels, xi_y
    then xi_x integrals) equals the Hankel-route response for all 9 force/displacement pairs, on
    the two-layer soil, source at 6 m, receiver on the surface at (3, 6)."""
    from metrovib.halfspace.adaptive_quadrature import integrate_to_infinity

    soil = two_layer()
    f, zs, x, y = 20.0, 6.0, 3.0, 6.0
    odd_x = np.array([[0, 1, 1], [1, 0, 0], [1, 0, 0]], bool)

    def integrand(xi):
        g = transfer_2p5d(soil, xi, [y], f, zs, 0.0, tol=1e-6)[0][:, 0]
        phase = np.where(odd_x, 1j * np.sin(xi * x)[:, None, None], np.cos(xi * x)[:, None, None])
        return (g * phase / np.pi).reshape(xi.size, 9)

    k_top = 2 * np.pi * f / 140.0
    u, info = integrate_to_infinity(integrand, np.linspace(0, 3 * k_top, 25), 1e-4, np.pi / x)
    assert info.converged
    u = u.reshape(3, 3)
    ref = np.stack([point_load_response(soil, zs, [[x, y, 0.0]], [f], d, tol=1e-7)
                    .displacement[0, 0] for d in "xyz"], -1)
    assert np.abs(u - ref).max() < 1e-4 * np.abs(ref).max()
    # reciprocity-type symmetry of the surface field: G_xy = G_yx
    assert abs(ref[0, 1] - ref[1, 0]) < 1e-6 * np.abs(ref).max()


def test_kernel_peak_sits_on_the_dispersion_curve():
    """Lightly damped two-layer soil: |G_zz(k)| at the surface peaks at k = omega / c_1(f), the
    fundamental Rayleigh mode of ``rayleigh_dispersion`` (two independent computations)."""
    from metrovib.halfspace import rayleigh_dispersion

    soil = two_layer(eta=1e-4)
    f = 30.0
    c1 = rayleigh_dispersion(soil, [f])[0, 0]
    omega = 2 * np.pi * f
    prof = discretise(soil, [0.0])
    k = np.linspace(0.9, 1.1, 4001) * omega / c1
    gz = np.abs(kernels(prof, omega, k, 0, [0])["zz"][:, 0])
    assert k[np.argmax(gz)] == pytest.approx(omega / c1, rel=2e-4)


def test_undamped_soil_is_rejected_with_its_key():
    soil = homogeneous(eta=0.0)
    with pytest.raises(CaseError) as err:
        point_load_response(soil, 0.0, [[5.0, 0, 0]], [10.0])
    assert err.value.key == "soil.layers[0].loss_factor"


def test_reciprocity_between_depths():
    """Maxwell–Betti: u_i at B due to a unit force j at A equals u_j at A due to force i at B.
    A = (0, 0, 6 m) inside the stiff half-space, B = (4, 7, 0) on the surface; by horizontal
    translation, force at B -> receiver at A - B = (-4, -7, 6)."""
    soil = two_layer()
    f = 25.0
    ab = np.stack([point_load_response(soil, 6.0, [[4.0, 7.0, 0.0]], [f], d, tol=1e-8)
                   .displacement[0, 0] for d in "xyz"], -1)
    ba = np.stack([point_load_response(soil, 0.0, [[-4.0, -7.0, 6.0]], [f], d, tol=1e-8)
                   .displacement[0, 0] for d in "xyz"], -1)
    assert np.abs(ab - ba.T).max() < 1e-7 * np.abs(ab).max()


def test_result_converts_to_xarray():
    res = point_load_response(two_layer(), 6.0, [[4.0, 0.0, 0.0], [8.0, 1.0, 0.0]], [10.0, 20.0])
    da = res.to_xarray()
    assert da.dims == ("freq", "receiver", "component")
    assert da.attrs["units"] == "m/N"
    np.testing.assert_array_equal(da.sel(component="z_down").values, res.displacement[..., 2])


@pytest.mark.parametrize("depth", [0.0, 2.0])
def test_2p5d_same_depth_matches_the_limit_of_nearby_depths(depth):
    """Same source and receiver depth (static asymptote subtracted and added back with K0, K1 and
    exp) vs the independent dz > 0 route at dz = 2, 4, 6 cm, extrapolated to dz = 0 by the
    three-point rule 3 G(h) - 3 G(2h) + G(3h) (error O((h/y)^3) ~ 1e-6 for y >= 3 m; the plain
    h = 2 cm value differs by ~3 %): agreement to 1e-4 of the largest entry at each offset
    (measured ~2e-5)."""
    soil = two_layer()
    xi, y = np.array([0.0, 1.5]), np.array([-3.0, 6.0])
    g0, info = transfer_2p5d(soil, xi, y, 30.0, depth, depth, tol=1e-5)
    assert all(q.converged for q in info)
    g = [transfer_2p5d(soil, xi, y, 30.0, depth, depth + 0.02 * j, tol=1e-6)[0] for j in (1, 2, 3)]
    scale = np.abs(g0).max(axis=(0, 2, 3))                      # per offset
    err = np.abs(3 * g[0] - 3 * g[1] + g[2] - g0).max(axis=(0, 2, 3)) / scale
    assert np.all(err < 1e-4)
    with pytest.raises(ValueError):
        transfer_2p5d(soil, xi, [0.0], 30.0, depth, depth)


def test_transfer_xy_is_a_rotation_of_the_k_kernels():
    """Rotating the wavenumber by phi rotates the horizontal block of G like a tensor."""
    from metrovib.halfspace import transfer_xy

    soil = two_layer()
    k, phi = 0.7, np.deg2rad(35.0)
    g0 = transfer_xy(soil, k, 0.0, 20.0, 6.0, 0.0)[0]
    g1 = transfer_xy(soil, k * np.cos(phi), k * np.sin(phi), 20.0, 6.0, 0.0)[0]
    rot = np.array([[np.cos(phi), -np.sin(phi), 0], [np.sin(phi), np.cos(phi), 0], [0, 0, 1]])
    np.testing.assert_allclose(g1, rot @ g0 @ rot.T, atol=1e-12 * np.abs(g0).max())
    assert g0[0, 1] == 0 and g0[1, 2] == 0                     # SH decoupled along the x axis


def test_layer_on_bedrock_does_not_propagate_below_its_cut_off():
    """An 8 m layer on rigid bedrock (cut-off c_s / 4H = 6.25 Hz): below it only evanescent waves
    exist, so from 10 to 40 m the surface response falls far faster than 1/r (static half-space:
    0.25) and than at twice the cut-off, where surface waves carry it (measured 0.025 vs 0.59)."""
    soil = LayeredSoilParams(axis_depth=3.0, bedrock=True, layers=[
        dict(shear_wave_speed=200.0, compression_wave_speed=460.0, density=1800.0, thickness=8.0,
             loss_factor=0.02)])
    rec = [[10.0, 0.0, 0.0], [40.0, 0.0, 0.0]]
    res = point_load_response(soil, 0.0, rec, [3.0, 12.5], "z", tol=1e-6)
    assert res.converged
    u = np.abs(res.displacement[:, :, 2])
    below, above = u[0, 1] / u[0, 0], u[1, 1] / u[1, 0]
    assert below < 0.1 * above and below < 0.05


def test_2p5d_several_source_depths_in_one_call():
    """Batched source depths (one solve, several right-hand sides; one of them at the receiver
    depth, integrated on its own) equal separate calls, to the integration tolerance."""
    soil = two_layer()
    xi, y, depths = np.array([0.2, 0.9]), np.array([-2.0, 7.0]), [3.0, 0.0, 6.5]
    g, info = transfer_2p5d(soil, xi, y, 25.0, depths, 0.0, tol=1e-7)
    assert g.shape == (2, 3, 2, 3, 3) and len(info) == 2 * 2
    for j, z in enumerate(depths):
        ref, _ = transfer_2p5d(soil, xi, y, 25.0, z, 0.0, tol=1e-7)
        assert np.abs(g[:, j] - ref).max() < 1e-6 * np.abs(ref).max()
