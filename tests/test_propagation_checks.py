"""The propagation checks of ``metrovib check`` (metrovib.propagation.resolution_checks): the cut at fmax rings
and its ringing leaks into the bands next to fmax of a short record; freq_step against c_s / (20 R)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import metrovib
from metrovib.assess import third_octave_levels
from metrovib.assess.bands import bin_power
from metrovib.propagation.resolution_checks import GIBBS_LINES, propagation_warnings

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _short(name, fmax, step):
    """1 s of the example with levels up to the 40 Hz band (an fmax below the upper edge of the
    highest [assessment] vibration band is an error of the case)."""
    case = metrovib.load_case(EXAMPLES / name)
    r = case.run
    return case.updated({"run.x_end": r.x_start + 1.0 * r.speed, "propagation.fmax": fmax,
                         "propagation.freq_step": step, "propagation.x_window": 20.0,
                         "assessment.vibration_bands": [4.0, 40.0]}), r.dt * case.output.every


def _cut_record(fmax, dt=1e-3, n=1000):
    """A 1 s record as the receiver synthesis makes it: a signal that starts and stops abruptly
    (padded to 2 s), its lines above fmax zeroed, the first n samples kept. Content: a strong 7 Hz
    line (whole periods: no leakage of its own) and a weak 40 Hz line."""
    t = np.arange(2 * n) * dt
    x = np.where(t < n * dt, 1.0 + np.sin(2 * np.pi * 7.0 * t) + 1e-2 * np.sin(2 * np.pi * 40.0 * t), 0.0)
    X = np.fft.rfft(x)
    f = np.fft.rfftfreq(2 * n, dt)
    return np.fft.irfft(np.where(f <= fmax, X, 0.0), 2 * n)[:n]


def test_the_cut_at_fmax_rings_at_fmax_and_lifts_the_band_below_it():
    levels = []
    for fmax in (45.0, 56.0, 63.0, 100.0):
        v = _cut_record(fmax)
        p, f = bin_power(v - v.mean()), np.fft.rfftfreq(v.size, 1e-3)
        above = f > 41.0                     # the strongest line above the 40 Hz tone is the cut itself
        assert f[above][np.argmax(p[above])] == pytest.approx(fmax, abs=1.0)
        levels.append(third_octave_levels(v - v.mean(), 1e3, 40.0, 40.0, ref=1.0).level_db[0])
    tone = 20 * np.log10(1e-2 / np.sqrt(2))                                    # -43.0 dB: the 40 Hz line alone
    assert np.all(np.diff(levels) < 0)                                           # converges from above
    assert levels[0] - tone > 8.0 and levels[-1] - tone < 2.0                    # fmax 0.3 Hz above the edge: +8 dB


def test_check_warns_for_a_cut_next_to_the_top_band_and_a_coarse_transfer_step():
    case, dt = _short("delhi_receivers_fst.toml", 45.0, 2.0)
    w = propagation_warnings(case.ground, 1.0, dt)
    assert len(w) == 2
    assert w[0].startswith("propagation.fmax = 45 Hz is within 0.3 lines (of 1/T = 1 Hz for the 1 s record) "
                           "of the upper edge 44.67 Hz of the 40 Hz band")
    assert w[0].endswith(f"use propagation.fmax >= {44.668 + GIBBS_LINES:.4g} Hz (or a longer record)")
    assert w[1].startswith("propagation.freq_step = 2 Hz exceeds c_s / (20 R) = 0.368 Hz (c_s = 250 m/s, "
                           "receiver 34 m from the tunnel axis)")


@pytest.mark.parametrize("name", ["delhi_receivers.toml", "delhi_receivers_fst.toml"])
def test_check_is_quiet_for_the_examples_and_for_a_cut_ten_lines_above_the_band(name):
    case = metrovib.load_case(EXAMPLES / name)
    r = case.run
    assert propagation_warnings(case.ground, (r.x_end - r.x_start) / r.speed, r.dt * case.output.every) == []
    short, dt = _short(name, 56.0, 0.5)            # 11.3 lines above 44.7 Hz; 0.5 Hz: the FFT lines themselves
    assert propagation_warnings(short.ground, 1.0, dt) == []


def test_check_names_every_receiver_of_a_full_space_and_none_of_a_half_space():
    from metrovib.propagation.resolution_checks import free_surface_warnings

    case = metrovib.load_case(EXAMPLES / "delhi_receivers.toml")          # a half-space
    assert case.ground.soil.model == "half_space" and free_surface_warnings(case.ground) == []
    layer = case.ground.soil.layers[0]
    full = case.updated({"soil": {"model": "full_space", "shear_wave_speed": float(layer.shear_wave_speed),
                                  "compression_wave_speed": float(layer.compression_wave_speed),
                                  "density": float(layer.density), "loss_factor": float(layer.loss_factor)}})
    w = free_surface_warnings(full.ground)
    assert len(w) == len(full.ground.receivers) > 0
    assert all("full space, which has no free surface" in m and 'model = "half_space"' in m for m in w)
    assert w[0].startswith(f"receivers[0] ({full.ground.receivers[0].name!r}")
