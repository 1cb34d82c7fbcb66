"""Track receptance and the P2 resonance against time integration and analytical solutions."""

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import metrovib
from metrovib.assess import receptance as R, resonance as RS
from metrovib.engine.newmark import integrate
from metrovib.track.track_params import BeamTrackParams
from metrovib.track import build_beam, build_track

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture(scope="module")
def paper_case():
    return metrovib.load_case(EXAMPLES / "paper_40ms.toml")


@pytest.fixture(scope="module")
def paper_track(paper_case):
    return build_track(paper_case.track)


def _steady_amplitude(track, layer, x, f, resp, periods=(0.2, 12)):
    """Complex amplitude per unit force of a Newmark run under F(t) = ramp(t) sin(2 pi f t).

    The force is ramped in over 3 periods (half cosine); the response ``u = Re(H) sin + Im(H) cos``
    is fitted by least squares over the last 4 periods, after at least ``periods[0]`` s or
    ``periods[1]`` periods (the transient decays in ~0.05 s on the paper's track).
    """
    dt = 1.0 / (f * 100)
    t_end = max(periods[0], periods[1] / f)
    n = int(round(t_end / dt))
    load = track.load_vector(layer, x)
    t_ramp = 3.0 / f

    def force(t):
        ramp = 0.5 - 0.5 * np.cos(np.pi * min(t / t_ramp, 1.0))
        return load * ramp * np.sin(2 * np.pi * f * t)

    zero = np.zeros(track.n_dof)
    t, u, _, _ = integrate(track.M, track.C, track.K, force, zero, zero, dt, n)
    out = []
    for lay, xr in resp:
        y = u @ track.load_vector(lay, xr)
        keep = t >= t[-1] - 4.0 / f
        basis = np.column_stack([np.sin(2 * np.pi * f * t[keep]), np.cos(2 * np.pi * f * t[keep])])
        (a, b), *_ = np.linalg.lstsq(basis, y[keep], rcond=None)
        out.append(a + 1j * b)
    return np.array(out)


@pytest.mark.parametrize("f", [8.0, 55.0, 118.0, 300.0])
def test_receptance_matches_steady_state_of_time_run(paper_track, f):
    x = 60.3                                     # mid-bay: exercises the Hermite load vector
    resp = [("rail", x), ("slab", 60.0), ("base", 62.4)]
    h_fd = R.receptances(paper_track, "rail", x, [f], resp)[0]
    h_td = _steady_amplitude(paper_track, "rail", x, f, resp)
    err = np.abs(h_td - h_fd) / np.abs(h_fd)
    print(f"f = {f} Hz: |H| = {np.abs(h_fd)}, relative error {err}")
    assert np.all(err < 0.02), err


def test_transfer_receptances_are_reciprocal(paper_track):
    f = [0.0, 20.0, 117.0, 640.0, 1500.0]
    h12 = R.receptance(paper_track, "rail", 50.3, f, "slab", 53.1)
    h21 = R.receptance(paper_track, "slab", 53.1, f, "rail", 50.3)
    np.testing.assert_allclose(h12, h21, rtol=1e-9)
    h13 = R.receptance(paper_track, "rail", 44.0, f, "base", 47.9)
    h31 = R.receptance(paper_track, "base", 47.9, f, "rail", 44.0)
    np.testing.assert_allclose(h13, h31, rtol=1e-9)
    assert np.max(np.abs(h12 - h13) / np.abs(h12)) > 0.1       # different pairs do differ


def test_low_frequency_limit_is_static_compliance(paper_track):
    tr = paper_track
    x = 61.1
    f_load = tr.load_vector("rail", x)
    u = spla.spsolve(sp.csc_matrix(tr.K), f_load)
    static = np.array([f_load @ u, tr.load_vector("slab", 58.0) @ u])
    h0 = R.receptances(tr, "rail", x, [0.0, 1e-3], [("rail", x), ("slab", 58.0)])
    np.testing.assert_allclose(h0[0].real, static, rtol=1e-10)
    np.testing.assert_allclose(h0[1].real, static, rtol=1e-6)
    assert 0 < -h0[1, 0].imag < 1e-4 * static[0]  # damping gives a (tiny) phase lag
    assert R.static_stiffness(tr, "rail", x) == pytest.approx(1 / static[0], rel=1e-12)


def test_banded_and_sparse_lu_agree(paper_track):
    f = np.geomspace(1, 2000, 7)
    np.testing.assert_allclose(R.receptance(paper_track, "rail", 60.3, f),
                               R.receptance(paper_track, "rail", 60.3, f, method="splu"), rtol=1e-9)


def test_receptance_rejects_bad_input(paper_track):
    with pytest.raises(ValueError, match="freqs"):
        R.receptance(paper_track, "rail", 60.0, [-1.0])
    with pytest.raises(ValueError, match="method"):
        R.receptance(paper_track, "rail", 60.0, [1.0], method="dense")


# ---------------------------------------------------------------- infinite beam on Winkler
EI, M_RAIL, K_F, C_F = 2.059e11 * 3.217e-5, 60.64, 1.0e8, 1.0e5


def infinite_beam_receptance(f, s):
    """``w(s) / F`` of an infinite Euler beam on a damped Winkler foundation under ``F e^{i w t}``:

    ``EI w'''' + (k + i w c - m w^2) w = F delta``; with ``4 lam^4 = (k + i w c - m w^2) / EI``
    (principal root, Re lam > 0) ``w = F exp(-lam s)(cos lam s + sin lam s) / (8 EI lam^3)``,
    the analytic continuation of the static (Zimmermann) solution.
    """
    w = 2 * np.pi * np.asarray(f, dtype=float)
    lam = ((K_F + 1j * w * C_F - M_RAIL * w ** 2) / (4 * EI)) ** 0.25
    return np.exp(-lam * s) * (np.cos(lam * s) + np.sin(lam * s)) / (8 * EI * lam ** 3)


def test_winkler_beam_matches_infinite_beam_away_from_the_ends():
    p = BeamTrackParams(length=60.0, element_length=0.1,
                        rail={"E": 2.059e11, "I": 3.217e-5, "mass_per_length": M_RAIL},
                        foundation={"stiffness": K_F, "damping": C_F})
    tr = build_beam(p)
    f = np.array([0.0, 20.0, 150.0, 204.0, 260.0, 600.0, 1500.0])   # cut-on sqrt(k/m)/2pi = 204 Hz
    for s in (0.0, 0.35, 1.2):
        h = R.receptance(tr, "rail", 30.0, f, response_x=30.0 + s)
        ref = infinite_beam_receptance(f, s)
        err = np.abs(h - ref) / np.abs(infinite_beam_receptance(f, 0.0))
        assert np.all(err < 2e-3), (s, err)


# ---------------------------------------------------------------- P2 resonance
def _coupled_poles(track, m_w, k_c, x):
    """Eigenvalues of the track with a mass m_w on a spring k_c at x (dense quadratic eigenproblem)."""
    n = track.n_dof
    b = np.concatenate([-track.load_vector("rail", x), [1.0]])     # delta = z_w - z_r
    K = sla.block_diag(track.K.toarray(), 0.0) + k_c * np.outer(b, b)
    C = sla.block_diag(track.C.toarray(), 0.0)
    M = sla.block_diag(track.M.toarray(), m_w)
    N = n + 1
    A = np.block([[np.zeros((N, N)), np.eye(N)], [-K, -C]])
    B = np.block([[np.eye(N), np.zeros((N, N))], [np.zeros((N, N)), M]])
    return sla.eig(A, B, right=False)


def test_p2_pole_is_an_eigenvalue_of_the_coupled_system(paper_case):
    short = paper_case.updated({"track.length": 12.0, "run.x_start": 1.0, "run.x_end": 11.0,
                                "output.probes": []})
    tr = build_track(short.track)
    m_w, k_c, x = 900.0, 1.2e9, 6.0
    res = RS.wheel_track_resonance(tr, m_w, k_c, x)
    poles = _coupled_poles(tr, m_w, k_c, x)
    s_star = -res.damping_ratio * 2 * np.pi * res.frequency + 1j * 2 * np.pi * res.damped_frequency
    nearest = poles[np.argmin(np.abs(poles - s_star))]
    assert abs(nearest - s_star) / abs(s_star) < 1e-7
    assert 30 < res.frequency < 90 and 0 < res.damping_ratio < 0.5
    assert res.frequency < res.lumped_frequency               # the track mass lowers it


def test_p2_of_the_paper_case(paper_case, paper_track):
    veh = metrovib.vehicle.build_vehicle(paper_case.vehicle)
    k_c = 1.5 * 76027.5 ** (1 / 3) / paper_case.contact.hertz_constant
    full = RS.wheel_track_resonance(paper_track, veh, k_c, 60.0)
    mass = RS.wheel_track_resonance(paper_track, 900.0, k_c, 60.0)
    print(f"P2: vehicle {full.frequency:.2f} Hz zeta {full.damping_ratio:.3f}; free mass "
          f"{mass.frequency:.2f} Hz zeta {mass.damping_ratio:.3f}; lumped {mass.lumped_frequency:.2f} Hz")
    assert full.frequency == pytest.approx(mass.frequency, rel=0.02)   # primary spring is soft
    assert full.damping_ratio > mass.damping_ratio                     # primary damper adds damping
    k = np.argmin(np.abs(full.freqs - full.peak_frequency))
    assert np.abs(full.force_per_roughness[k]) == pytest.approx(full.peak_force_per_roughness, rel=0.01)


def test_track_resonances_find_the_layer_modes(paper_track):
    peaks = RS.track_resonances(paper_track, "rail", 60.0, 20.0, 500.0, n=300, response_layer="base")
    f = [p[0] for p in peaks]
    assert any(100 < x < 135 for x in f)          # slab + base bouncing on mortar and HBL
