"""Receiver histories from a ground-force record: quasi-static limit, causality, spectrum."""

import numpy as np
import pytest
from scipy.fft import rfft, rfftfreq

from metrovib.errors import CaseError
from metrovib.ground import System, kelvin, point_receptance, receiver_response
from metrovib.ground.ground_params import SoilParams
from metrovib.ground.soil_presets import CLASSIC_SOIL, CLASSIC_THIN


def _moving_force(F0, v, x0, dt, n, x_nodes):
    """A point force moving at v, shared between the two nodes around it (hat functions) [N/m]."""
    dx = x_nodes[1] - x_nodes[0]
    xl = x0 + v * np.arange(n) * dt
    j = np.floor((xl - x_nodes[0]) / dx).astype(int)
    s = (xl - x_nodes[0]) / dx - j
    f = np.zeros((n, x_nodes.size))
    f[np.arange(n), j] += F0 * (1 - s) / dx
    f[np.arange(n), j + 1] += F0 * s / dx
    return f


@pytest.fixture(scope="module")
def moving_run():
    # notes check 7: 100 kN at 11.1 m/s, receiver 12 m above the load line, no tunnel (the
    # force on an imaginary soil cylinder of radius 1 m, receiver 11 m above the axis)
    soil = dict(CLASSIC_SOIL, loss_factor=0.02)
    S = SoilParams(**soil)
    v, F0, dt = 11.1, 1e5, 0.05
    x_nodes = np.arange(-250.0, 251.0, 2.0)
    n = int(round(39.6 / dt))
    f = _moving_force(F0, v, -220.0, dt, n, x_nodes)
    system = System.free_field(S, 1.0)
    res = receiver_response(f, x_nodes, dt, system, soil, [[0, 0, 11.0]], fmax=2.0, freq_step=0.05)
    return dict(S=S, v=v, F0=F0, dt=dt, res=res, system=system)


def test_slowly_moving_force_gives_the_quasi_static_kelvin_response(moving_run):
    # the passage peak is the static Kelvin displacement. The finite record (force appearing at
    # -220 m, T = 40 s) leaks part of the 1/R tail: the notes report 1-2 % for such windows;
    # 1.5 % here. The peak must occur at the passage (+- 1.5 steps).
    m = moving_run
    u = m["res"].displacement[:, 0]
    static = m["F0"] * kelvin(np.array([0, 0, 12.0]), m["S"].shear_modulus, m["S"].nu)[2, 2]
    assert abs(u.max() / static - 1) < 0.015
    assert abs(m["res"].time[np.argmax(u)] - 220.0 / m["v"]) <= 1.5 * m["dt"]
    assert np.all(m["res"].attrs["converged"])


def test_moving_force_spectrum_samples_one_wavenumber(moving_run):
    # notes §1.6 (b): for F0 delta(x - v t), |U(omega)| = F0 / v |H~(xi = omega / v, omega)|: each
    # receiver frequency samples one wavenumber of the 2.5D solution. An independent route
    # (no x-synthesis, no superposition over nodes). The record's finite window (the force
    # appears at -220 m, where its static field is still 5 % of the peak) ripples the spectrum
    # by +-2-3 % with a period of 1/T in frequency; averaged over one ripple period the match is
    # 1 % (the notes: 0.5-0.9 %).
    from metrovib.ground.synthesis import modal_integrand
    m = moving_run
    u, dt, v = m["res"].displacement[:, 0], m["dt"], m["v"]
    n_fft = 4 * u.size
    U = np.abs(np.fft.rfft(u, n_fft)) * dt
    lines = np.fft.rfftfreq(n_fft, dt)
    # energy averages over +-0.025 Hz (one period of the window's ripple, 1 / 40 s)
    for f in (0.05, 0.1, 0.15, 0.2):
        ks = np.flatnonzero(np.abs(lines - f) <= 0.025)
        w = 2 * np.pi * lines[ks]
        Ht = np.array([modal_integrand(m["system"], 12, np.array([wk / v]), wk, np.array([11.0]),
                                       np.array([np.pi]))[:, 0, 0].sum() for wk in w])
        ratio = np.sqrt(np.mean(U[ks] ** 2) / np.mean((m["F0"] / v * np.abs(Ht)) ** 2))
        assert abs(ratio - 1) < 0.01, (f, ratio)


@pytest.fixture(scope="module")
def pulse_run():
    # a Hann force pulse (0.08 s, 10 kN/m over one 1 m node) at x = 0, t0 = 0.1 s; receiver
    # 12 m above and 5 m along. 0.5 s record, zero-padded x 2; content below ~40 Hz. Soil loss
    # factor 0.02: constant hysteretic damping is not causal, its precursor grows with eta
    # (measured: 2 % of the peak at eta = 0.1, 0.18 % at 0.01).
    dt, n, t0, T = 0.004, 125, 0.1, 0.08
    t = np.arange(n) * dt
    x_nodes = np.arange(-3.0, 3.5, 1.0)
    f = np.zeros((n, x_nodes.size))
    on = (t >= t0) & (t <= t0 + T)
    f[on, 3] = 1e4 * 0.5 * (1 - np.cos(2 * np.pi * (t[on] - t0) / T))
    rec = [[5.0, 0.0, 12.0]]
    soil = dict(CLASSIC_SOIL, loss_factor=0.02)
    res = receiver_response(f, x_nodes, dt, CLASSIC_THIN, soil, rec, fmax=60.0)
    return dict(dt=dt, n=n, t0=t0, f=f, x_nodes=x_nodes, rec=rec, res=res, soil=soil)


def test_history_is_real_and_causal(pulse_run):
    res, t0 = pulse_run["res"], pulse_run["t0"]
    u = res.displacement[:, 0]
    assert u.dtype == float and np.all(np.isfinite(u))
    # nothing before the force starts plus the P-wave travel time (13 m / 944 m/s = 14 ms); the
    # band limit (60 Hz) and the constant-hysteretic damping (not strictly causal) leave a small
    # precursor (~eta / 5 of the peak, see the fixture): 1 % at eta = 0.02
    before = res.time < t0 + 13.0 / 944.0 - 0.004
    assert np.max(np.abs(u[before])) < 0.01 * np.max(np.abs(u))
    # velocity is the time derivative of displacement (spectral vs central difference)
    dudt = np.gradient(u, pulse_run["dt"])
    assert np.max(np.abs(dudt - res.velocity[:, 0])) < 0.03 * np.max(np.abs(res.velocity))


def test_history_spectrum_is_force_spectrum_times_receptance(pulse_run):
    # the spectrum of the returned record (response has died out within it) equals
    # F_j(omega) * w_j * H(x_r - x_j, omega) summed over nodes, H computed independently by
    # point_receptance; 2 % (receptances at tol 1e-3; the record is cut at 0.5 s, whose leakage
    # matters only where the pulse spectrum is small: it has a zero at 2 / 0.08 s = 25 Hz)
    p, res = pulse_run, pulse_run["res"]
    n_fft = res.attrs["n_fft"]
    lines = rfftfreq(n_fft, p["dt"])
    pick = np.array([4, 8, 12])                                      # 4, 8, 12 Hz
    U = rfft(res.displacement[:, 0], n=n_fft)[pick] * p["dt"]
    F = rfft(p["f"][:, 3], n=n_fft)[pick] * p["dt"] * 1.0              # node weight 1 m
    H = point_receptance(CLASSIC_THIN, p["soil"], [[5.0, 0.0, 12.0]], lines[pick])[:, 0]
    np.testing.assert_allclose(U, F * H, rtol=0.02)


def test_input_errors_name_the_argument():
    with pytest.raises(CaseError, match="force_per_metre"):
        receiver_response(np.zeros((10, 3)), [0.0, 1.0], 0.01, CLASSIC_THIN, CLASSIC_SOIL, [[0, 0, 10.0]])
    with pytest.raises(CaseError, match="x_nodes"):
        receiver_response(np.zeros((10, 2)), [1.0, 0.0], 0.01, CLASSIC_THIN, CLASSIC_SOIL, [[0, 0, 10.0]])
    with pytest.raises(CaseError, match="receivers.0"):
        receiver_response(np.zeros((10, 2)), [0.0, 1.0], 0.01, CLASSIC_THIN, CLASSIC_SOIL, [[0, 0, 1.0]])


def test_interpolated_transfer_workers_and_cache(pulse_run, tmp_path):
    # freq_step = 2 Hz (about every other FFT line, then complex linear interpolation): for a
    # receiver at 13 m the phase turns by 2 pi 2 Hz 13 m / 309 m/s = 0.53 rad per step, so the
    # interpolation error is ~ 0.53^2 / 8 = 3.5 % (measured 2.6 % of the peak): 5 %. Two processes
    # and the cache must give the same numbers as one process without it.
    p = pulse_run
    args = (p["f"], p["x_nodes"], p["dt"], CLASSIC_THIN, p["soil"], p["rec"])
    coarse = receiver_response(*args, fmax=60.0, freq_step=2.0, workers=2, cache_dir=tmp_path)
    u, uc = p["res"].displacement[:, 0], coarse.displacement[:, 0]
    assert np.max(np.abs(uc - u)) < 0.05 * np.max(np.abs(u))
    cached = receiver_response(*args, fmax=60.0, freq_step=2.0, cache_dir=tmp_path)
    assert np.array_equal(cached.acceleration, coarse.acceleration)
    # (workers = 2 against 1, bitwise: test_ground_api.test_parallel_equals_serial...)
    assert len(list(tmp_path.iterdir())) == 1
