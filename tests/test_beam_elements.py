"""Element and assembly properties of the Hermite beam (docs/model.md §2–3).

Every check here is one that a wrong entry, a sign error or a mixed rotation convention fails:
symmetry, rigid-body modes, exact integrals of polynomial fields, and the spring layers of the
three-layer slab track tested one at a time through the assembled matrices.
"""

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla

import metrovib
from metrovib.fem.elements import beam_mass, beam_stiffness, hermite_shape, hermite_shape_dx, layer_matrix
from metrovib.track import build_track

EI, RHO_A, K_LAYER = 6.6238e6, 60.64, 1.3e9
LENGTHS = [0.6, 0.25, 1.7]

# Gauss-Legendre rule on [0, 1], exact for polynomials of degree <= 9 (integrands here are <= 6).
_GX, _GW = np.polynomial.legendre.leggauss(5)
GAUSS_XI, GAUSS_W = 0.5 * (_GX + 1.0), 0.5 * _GW


def shape_dxx(xi, l):
    """Second derivative d2N/dx2, by a central difference of ``hermite_shape_dx``.

    dN/dx is quadratic in x, so the central difference is exact up to rounding.
    """
    h = 1e-3
    return (hermite_shape_dx(xi + h, l) - hermite_shape_dx(xi - h, l)) / (2 * h * l)


# ---------------------------------------------------------------- element matrices
@pytest.mark.parametrize("l", LENGTHS)
def test_element_matrices_symmetric(l):
    for mat in (beam_stiffness(EI, l), beam_mass(RHO_A, l), layer_matrix(K_LAYER, l)):
        np.testing.assert_array_equal(mat, mat.T)


@pytest.mark.parametrize("l", LENGTHS)
@pytest.mark.parametrize("x_i", [0.0, 3.0, -7.5])
def test_stiffness_rigid_body_modes(l, x_i):
    ke = beam_stiffness(EI, l)
    scale = EI / l**3
    translation = np.array([1.0, 0.0, 1.0, 0.0])
    theta0 = 2.5e-3  # rad: v = theta0 x, theta = dv/dx = theta0 at both nodes
    rotation = theta0 * np.array([x_i, 1.0, x_i + l, 1.0])
    np.testing.assert_allclose(ke @ translation, 0.0, atol=1e-12 * scale)
    np.testing.assert_allclose(ke @ rotation, 0.0, atol=1e-12 * scale * (abs(x_i) + l))
    # the kernel is exactly these two modes: the other two eigenvalues are positive
    eig = np.linalg.eigvalsh(ke)
    assert np.sum(eig > 1e-9 * eig.max()) == 2


@pytest.mark.parametrize("l", LENGTHS)
def test_stiffness_is_bending_energy_of_shape_functions(l):
    """K_e = EI ∫ N''^T N'' dx with the same N the interpolation uses (one convention)."""
    b = shape_dxx(GAUSS_XI, l)
    expected = EI * l * np.einsum("q,qi,qj->ij", GAUSS_W, b, b)
    np.testing.assert_allclose(beam_stiffness(EI, l), expected, rtol=1e-6, atol=1e-9 * EI / l**3)
    # a pure-curvature field v = x^2 / 2 (v'' = 1): energy EI l / 2
    x_i = 1.3
    curv = np.array([x_i**2 / 2, x_i, (x_i + l) ** 2 / 2, x_i + l])
    assert 0.5 * curv @ beam_stiffness(EI, l) @ curv == pytest.approx(EI * l / 2, rel=1e-12)


@pytest.mark.parametrize("l", LENGTHS)
def test_mass_is_consistent_integral(l):
    """M_e = rhoA ∫ N^T N dx (sign errors in the 22l / 13l entries fail this)."""
    n = hermite_shape(GAUSS_XI, l)
    expected = RHO_A * l * np.einsum("q,qi,qj->ij", GAUSS_W, n, n)
    np.testing.assert_allclose(beam_mass(RHO_A, l), expected, rtol=1e-12, atol=1e-14 * RHO_A * l)


@pytest.mark.parametrize("l", LENGTHS)
def test_translational_mass_and_layer_totals(l):
    me, kl = beam_mass(RHO_A, l), layer_matrix(K_LAYER, l)
    t = np.array([1.0, 0.0, 1.0, 0.0])
    idx = np.ix_([0, 2], [0, 2])
    assert me[idx].sum() == pytest.approx(RHO_A * l, rel=1e-14)
    assert t @ me @ t == pytest.approx(RHO_A * l, rel=1e-14)
    assert kl[idx].sum() == pytest.approx(K_LAYER * l, rel=1e-14)
    # a rigid translation of a layer gives the consistent load of a uniform pressure k:
    # k l/2 on each node and end moments +-k l^2/12 (they cancel between neighbouring elements)
    np.testing.assert_allclose(kl @ t, K_LAYER * l * np.array([0.5, l / 12, 0.5, -l / 12]),
                               rtol=1e-13)
    # rigid rotation: ∫ (theta0 x)^2 rhoA dx over [x_i, x_i + l]
    x_i, th = 2.0, 1e-3
    r = th * np.array([x_i, 1.0, x_i + l, 1.0])
    exact = RHO_A * th**2 * ((x_i + l) ** 3 - x_i**3) / 3
    assert r @ me @ r == pytest.approx(exact, rel=1e-12)


# ---------------------------------------------------------------- shape functions
@pytest.mark.parametrize("l", LENGTHS)
def test_shape_functions_nodal_values_and_partition_of_unity(l):
    xi = np.linspace(0.0, 1.0, 41)
    n, dn = hermite_shape(xi, l), hermite_shape_dx(xi, l)
    np.testing.assert_allclose(n[:, 0] + n[:, 2], 1.0, atol=1e-14)
    np.testing.assert_allclose(dn[:, 0] + dn[:, 2], 0.0, atol=1e-13 / l)
    # rigid rotation v = x reproduced with theta = dv/dx = +1 (standard, not the paper's -dv/dx)
    np.testing.assert_allclose(n @ np.array([0.0, 1.0, l, 1.0]), xi * l, atol=1e-14 * l)
    np.testing.assert_allclose(hermite_shape(0.0, l), [1, 0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(hermite_shape(1.0, l), [0, 0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(hermite_shape_dx(0.0, l), [0, 1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(hermite_shape_dx(1.0, l), [0, 0, 0, 1], atol=1e-15)


@pytest.mark.parametrize("l", LENGTHS)
def test_hermite_interpolation_of_cubic_is_exact(l):
    coef = [0.7, -1.3, 0.45, 2.2]  # p(x) = c0 + c1 x + c2 x^2 + c3 x^3
    p = np.polynomial.Polynomial(coef)
    dp = p.deriv()
    x_i = 4.2
    nodal = np.array([p(x_i), dp(x_i), p(x_i + l), dp(x_i + l)])
    xi = np.linspace(0.0, 1.0, 23)
    x = x_i + xi * l
    np.testing.assert_allclose(hermite_shape(xi, l) @ nodal, p(x), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(hermite_shape_dx(xi, l) @ nodal, dp(x), rtol=1e-11, atol=1e-11)


# ---------------------------------------------------------------- assembled slab3 track
EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _slab3_case():
    """The paper's slab track, shortened to 12 m (20 elements) to keep dense checks cheap."""
    case = metrovib.load_case(EXAMPLES / "paper_40ms.toml")
    return case.updated({"track.length": 12.0, "run.x_start": 1.0, "run.x_end": 11.0,
                         "output.probes": []})


@pytest.fixture(scope="module")
def slab3():
    case = _slab3_case()
    return case.track, build_track(case.track)


def _field(track, layer_values, func):
    """Free-DOF vector with v = func(x) * layer_values[layer] and theta = func'(x) * ... ."""
    f, df = func
    u = np.zeros(track.n_dof)
    x = track.x_nodes
    for li, w in enumerate(layer_values):
        for d, g in ((0, f), (1, df)):
            dofs = track.dof_map[:, li, d]
            ok = dofs >= 0
            u[dofs[ok]] = w * g(x[ok])
    return u


def test_slab3_dof_map_and_end_constraints(slab3):
    p, tr = slab3
    n_nodes = int(round(p.length / p.element_length)) + 1
    assert tr.dof_map.shape == (n_nodes, 3, 2)
    assert tr.layers == ("rail", "slab", "base")
    # simply supported: every layer's v fixed at both end nodes, rotations free
    assert np.all(tr.dof_map[[0, -1], :, 0] == -1)
    assert np.all(tr.dof_map[:, :, 1] >= 0) and np.all(tr.dof_map[1:-1, :, 0] >= 0)
    assert tr.n_dof == n_nodes * 6 - 6
    free = np.sort(tr.dof_map[tr.dof_map >= 0])
    np.testing.assert_array_equal(free, np.arange(tr.n_dof))


def test_slab3_total_mass(slab3):
    """Layer masses from the kinetic energy of admissible fields.

    A rigid translation violates the end supports, so two checks that respect them:
    (1) the parabola v = x (L - x), which the Hermite mesh represents exactly and which vanishes at
    the supports: u^T M u = m ∫ v^2 dx = m L^5 / 30 for each layer;
    (2) a unit translation of the free v-DOFs of one layer: u^T M u = m (L - 2 l + 2 * 156 l/420)
    (the two end nodes are missing: each removes its row sum m l/2 twice and its diagonal 156 m l/420
    once).
    """
    p, tr = slab3
    L, l = p.length, p.element_length
    masses = [p.rail.mass_per_length, p.slab.mass_per_length, p.base.mass_per_length]
    parabola = (lambda x: x * (L - x), lambda x: L - 2 * x)
    total = 0.0
    for li, m in enumerate(masses):
        w = np.zeros(3)
        w[li] = 1.0
        u = _field(tr, w, parabola)
        assert u @ tr.M @ u == pytest.approx(m * L**5 / 30, rel=1e-12)
        t = _field(tr, w, (np.ones_like, np.zeros_like))
        assert t @ tr.M @ t == pytest.approx(m * (L - 2 * l + 2 * 156 * l / 420), rel=1e-12)
        total += m * L**5 / 30
    u = _field(tr, np.ones(3), parabola)
    assert u @ tr.M @ u == pytest.approx(total, rel=1e-12)


def test_slab3_bending_energy(slab3):
    """v = x (L - x) has v'' = -2: bending energy u^T K_beam u = 4 EI L per layer."""
    p, tr = slab3
    L = p.length
    parabola = (lambda x: x * (L - x), lambda x: L - 2 * x)
    springs = _total(_kc(part)[0] for part in tr.parts.values())
    k_beams = tr.K - springs
    for li, sec in enumerate((p.rail, p.slab, p.base)):
        w = np.zeros(3)
        w[li] = 1.0
        u = _field(tr, w, parabola)
        expected = 4 * sec.E * sec.I * L
        # the spring layers are taken out: only the beam of this layer is strained
        assert u @ k_beams @ u == pytest.approx(expected, rel=1e-10)


def _kc(part):
    """(K, C) of one spring layer of ``TrackSystem.parts`` (a SpringLayer or a (K, C) pair)."""
    return (part.K, part.C) if hasattr(part, "K") else tuple(part)


def _total(mats):
    mats = list(mats)
    out = mats[0]
    for m in mats[1:]:
        out = out + m
    return out


def _interior_rows(tr, layer, d, margin=2):
    """Free-DOF indices of (layer, d) at nodes not coupled to the constrained end nodes."""
    return tr.dof_map[margin:-margin, tr.layer_index(layer), d]


def test_slab3_springs_under_rigid_translations(slab3):
    """Force K u at interior DOFs for rigid vertical translations of layers.

    All three layers together: only the HBL (to rigid ground) resists, k_hbl l per node of the
    base; rail, slab and every rotation row carry no force. Rail alone: the discrete pads give
    +k_pad on rail nodes and -k_pad on slab nodes. Slab and rail together: the mortar gives k_m l.
    """
    p, tr = slab3
    l = p.element_length
    one = (np.ones_like, np.zeros_like)
    f_all = tr.K @ _field(tr, [1.0, 1.0, 1.0], one)
    rows = {(lay, d): _interior_rows(tr, lay, d) for lay in tr.layers for d in (0, 1)}
    k_hbl, k_m, k_pad = p.hbl.stiffness, p.mortar.stiffness, p.pad.stiffness
    tol = 1e-9 * k_hbl * l
    np.testing.assert_allclose(f_all[rows["base", 0]], k_hbl * l, rtol=1e-12)
    for key in [("rail", 0), ("slab", 0), ("rail", 1), ("slab", 1), ("base", 1)]:
        np.testing.assert_allclose(f_all[rows[key]], 0.0, atol=tol)
    # without the HBL, a rigid translation of the whole track is force-free
    k_hbl_mat = _kc(tr.parts["hbl"])[0]
    f_nohbl = (tr.K - k_hbl_mat) @ _field(tr, [1.0, 1.0, 1.0], one)
    for key in rows:
        np.testing.assert_allclose(f_nohbl[rows[key]], 0.0, atol=tol)

    f_rail = tr.K @ _field(tr, [1.0, 0.0, 0.0], one)
    np.testing.assert_allclose(f_rail[rows["rail", 0]], k_pad, rtol=1e-12)
    np.testing.assert_allclose(f_rail[rows["slab", 0]], -k_pad, rtol=1e-12)
    np.testing.assert_allclose(f_rail[rows["base", 0]], 0.0, atol=tol)

    f_top = tr.K @ _field(tr, [1.0, 1.0, 0.0], one)
    np.testing.assert_allclose(f_top[rows["rail", 0]], 0.0, atol=tol)
    np.testing.assert_allclose(f_top[rows["slab", 0]], k_m * l, rtol=1e-12)
    np.testing.assert_allclose(f_top[rows["base", 0]], -k_m * l, rtol=1e-12)


def test_slab3_damping_parts(slab3):
    """The dashpots follow the same patterns as the springs; C = Rayleigh on the beams + parts."""
    p, tr = slab3
    l = p.element_length
    one = (np.ones_like, np.zeros_like)
    c_springs = _total(_kc(part)[1] for part in tr.parts.values())
    k_springs = _total(_kc(part)[0] for part in tr.parts.values())
    c_beams = tr.C - c_springs
    k_beams = tr.K - k_springs
    expected = p.rayleigh.alpha * tr.M + p.rayleigh.beta * k_beams
    assert abs(c_beams - expected).max() <= 1e-9 * abs(expected).max()
    g = tr.C @ _field(tr, [1.0, 1.0, 1.0], one) - p.rayleigh.alpha * tr.M @ _field(tr, [1.0, 1.0, 1.0], one)
    np.testing.assert_allclose(g[_interior_rows(tr, "base", 0)], p.hbl.damping * l, rtol=1e-9)
    g = c_springs @ _field(tr, [1.0, 0.0, 0.0], one)
    np.testing.assert_allclose(g[_interior_rows(tr, "rail", 0)], p.pad.damping, rtol=1e-12)


def test_slab3_matrices_symmetric_and_definite(slab3):
    _, tr = slab3
    for mat in (tr.M, tr.C, tr.K):
        assert abs(mat - mat.T).max() <= 1e-12 * abs(mat).max()
    # Cholesky succeeds only for symmetric positive definite matrices
    sla.cholesky(tr.K.toarray())
    sla.cholesky(tr.M.toarray())
    lam = sla.eigh(tr.K.toarray(), tr.M.toarray(), eigvals_only=True, subset_by_index=[0, 0])[0]
    assert lam > 0


def test_beam_without_foundation_is_definite_and_exact():
    """A simply supported beam alone is positive definite (the end supports remove the rigid
    modes), and its first eigenvalue converges to (pi/L)^4 EI / m from above."""
    case = metrovib.case_from_dict({
        "track": {"model": "beam", "length": 10.0, "element_length": 0.5,
                  "rail": {"E": 2.0e11, "I": 3.0e-5, "mass_per_length": 60.0}},
        "vehicle": {"model": "moving_force", "force": 1.0},
        "run": {"speed": 10.0, "dt": 1e-3, "x_start": 0.0, "x_end": 10.0},
    })
    tr = build_track(case.track)
    sla.cholesky(tr.K.toarray())
    lam = sla.eigh(tr.K.toarray(), tr.M.toarray(), eigvals_only=True, subset_by_index=[0, 1])
    exact = (np.pi / 10.0) ** 4 * 2.0e11 * 3.0e-5 / 60.0 * np.array([1.0, 16.0])
    assert np.all(lam >= exact * (1 - 1e-12))
    np.testing.assert_allclose(lam, exact, rtol=3e-5)
