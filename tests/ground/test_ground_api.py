"""Public API: schema validation at the boundary, cache, parallel evaluation, FTA quantities."""

import os

import numpy as np
import pytest

from metrovib.errors import CaseError
from metrovib.ground import (BUILDINGS, SoilParams, band_lines, building_adjustment,
                             force_density, line_transfer_mobility, point_receptance,
                             third_octave_bands, velocity_levels)
from metrovib.ground.soil_presets import CLASSIC_SOIL, CLASSIC_THIN


# ------------------------------------------------------------------ schemas
def _error(fn, data):
    with pytest.raises(CaseError) as info:
        fn(data)
    return info.value


@pytest.mark.parametrize("data, key", [
    (dict(CLASSIC_SOIL, E=-1.0), "soil.E"),
    (dict(CLASSIC_SOIL, colour="red"), "soil.colour"),
    (dict(CLASSIC_SOIL, shear_wave_speed=300.0), "soil.E"),                    # both pairs
    ({k: v for k, v in CLASSIC_SOIL.items() if k != "poisson"}, "soil.poisson"),
    (dict(model="full_space", shear_wave_speed=300.0, density=2000.0), "soil.compression_wave_speed"),
    (dict(model="full_space", shear_wave_speed=300.0, compression_wave_speed=340.0, density=2000.0),
     "soil.compression_wave_speed"),                                           # nu >= 0.5
    (dict(model="full_space", density=2000.0), "soil.E"),                      # no pair
    (dict(CLASSIC_SOIL, model="half_space"), "soil.model"),
    (dict(CLASSIC_SOIL, poisson=0.5), "soil.poisson"),
])
def test_soil_errors_name_the_key(data, key):
    from metrovib.ground import soil_params
    err = _error(soil_params, data)
    assert err.key == key, err.messages
    assert err.messages[0].startswith(key)


@pytest.mark.parametrize("data, key", [
    (dict(CLASSIC_THIN, thickness=0.0), "tunnel.thickness"),
    (dict(CLASSIC_THIN, thickness=3.5), "tunnel.thickness"),                   # thin: h < a
    (dict(CLASSIC_THIN, model="pip_thicc"), "tunnel.model"),
    (dict(CLASSIC_THIN, radius="3"), "tunnel.radius"),                         # strict: no strings
    (dict(CLASSIC_THIN, load_width=30.0), "tunnel.load_width"),
    (dict(CLASSIC_THIN, lining="concrete"), "tunnel.lining"),
])
def test_tunnel_errors_name_the_key(data, key):
    from metrovib.ground import tunnel_params
    err = _error(tunnel_params, data)
    assert err.key == key, err.messages
    if key == "tunnel.lining":
        assert "allowed:" in err.messages[0] and "radius" in err.messages[0]


def test_soil_pairs_are_equivalent():
    a = SoilParams(**CLASSIC_SOIL)
    b = SoilParams(model="full_space", shear_wave_speed=a.cs, compression_wave_speed=a.cp,
                   density=2000.0, loss_factor=0.1)
    assert abs(a.cp - 944.0) < 0.1 and abs(a.cs - 309.0) < 0.1          # notes §2
    assert abs(b.nu - 0.44) < 1e-12 and abs(b.youngs_modulus / 550e6 - 1) < 1e-12
    with pytest.raises(Exception):
        a.density = 1.0                                                   # frozen


def test_api_rejects_bad_arguments():
    with pytest.raises(CaseError, match="freqs"):
        point_receptance(CLASSIC_THIN, CLASSIC_SOIL, [[0, 0, 10.0]], [0.0, 10.0])
    with pytest.raises(CaseError, match="receivers.1"):
        point_receptance(CLASSIC_THIN, CLASSIC_SOIL, [[0, 0, 10.0], [0, 1.0, 1.0]], [10.0])
    with pytest.raises(CaseError, match="tol"):
        point_receptance(CLASSIC_THIN, CLASSIC_SOIL, [[0, 0, 10.0]], [10.0], tol=0.9)
    with pytest.raises(CaseError, match="soil.E"):
        point_receptance(CLASSIC_THIN, dict(CLASSIC_SOIL, E=0.0), [[0, 0, 10.0]], [10.0])


# ------------------------------------------------------------------ cache and workers
REC = [[0, 0, 10.0], [4.0, 6.0, 8.0], [0, 15.0, 0]]
FREQS = [8.0, 31.5, 63.0]


def test_parallel_equals_serial_and_cache_round_trips(tmp_path):
    serial, info = point_receptance(CLASSIC_THIN, CLASSIC_SOIL, REC, FREQS, return_info=True)
    par = point_receptance(CLASSIC_THIN, CLASSIC_SOIL, REC, FREQS, workers=2, cache_dir=tmp_path)
    assert np.array_equal(serial, par)                          # same code per frequency: bitwise
    files = os.listdir(tmp_path)
    assert len(files) == 1 and files[0].endswith(".npz")         # no temporary left behind
    again, info2 = point_receptance(CLASSIC_THIN, CLASSIC_SOIL, REC, FREQS, cache_dir=tmp_path,
                                    return_info=True)
    assert info2.get("cached") and np.array_equal(again, serial)
    assert np.array_equal(info2["n_modes"], info["n_modes"])
    # any input change is a different key
    other = point_receptance(CLASSIC_THIN, CLASSIC_SOIL, REC, FREQS, tol=5e-4, cache_dir=tmp_path)
    assert len(os.listdir(tmp_path)) == 2 and not np.array_equal(other, serial)
    # a corrupt file is ignored (recomputed), not trusted
    for name in os.listdir(tmp_path):
        (tmp_path / name).write_bytes(b"garbage")
    fresh = point_receptance(CLASSIC_THIN, CLASSIC_SOIL, REC, FREQS, cache_dir=tmp_path)
    assert np.array_equal(fresh, serial)


def test_info_reports_counts_per_frequency():
    _, info = point_receptance(CLASSIC_THIN, CLASSIC_SOIL, REC, FREQS, return_info=True)
    assert info["n_modes"].shape == (3,) and np.all(info["converged"])
    assert info["n_modes"][-1] >= info["n_modes"][0]              # more ring modes as k_s a grows


# ------------------------------------------------------------------ FTA
def test_third_octave_bands_and_lines():
    b = third_octave_bands(4, 250)
    assert b.size == 19 and abs(b[0] - 3.981) < 1e-3 and abs(b[-1] - 251.19) < 1e-2
    lines = band_lines(b, 4)
    assert np.all(lines[:, 0] > b * 10 ** -0.05) and np.all(lines[:, -1] < b * 10 ** 0.05)


def test_force_density_of_incoherent_equal_forces():
    # N forces of rms F in one band, spread over L: FD = F sqrt(N / L) (Parseval). The record is
    # continued evenly (no leakage of a passage's ends): a sine that does not end with zero slope
    # kinks at the joins and leaks a little out of its band (here 0.044 dB; the plain periodogram
    # was exact for these whole periods, but leaks a passage's ends into every band)
    dt, n, N, L = 1e-3, 4000, 4, 20.0
    t = np.arange(n) * dt
    freqs = [31.0, 32.0, 33.0, 34.0]                       # all inside the 31.6 Hz band, on lines
    F = np.column_stack([100.0 * np.sqrt(2) * np.sin(2 * np.pi * f * t + k) for k, f in enumerate(freqs)])
    LF = force_density(F, dt, L, [10 ** 1.5, 100.0])
    assert abs(LF[0] - 20 * np.log10(100.0 * np.sqrt(N / L))) < 0.05
    assert LF[1] < LF[0] - 40                                # nothing in the 100 Hz band (-47 dB: the kinks)


def test_line_transfer_mobility_is_the_energy_sum_of_point_mobilities():
    rec = (0.0, 0.0, 15.0)
    bands = [16.0, 50.0]
    TM, info = line_transfer_mobility(CLASSIC_THIN, CLASSIC_SOIL, rec, 20.0, bands, spacing=2.0,
                                      lines_per_band=2, return_info=True)
    xs = np.linspace(-10, 10, info["n_sources"])
    H = point_receptance(CLASSIC_THIN, CLASSIC_SOIL, [[0 - x, 0, 15.0] for x in xs], info["freqs"].ravel())
    M2 = (2 * np.pi * info["freqs"].ravel()[:, None]) ** 2 * np.abs(H) ** 2
    ref = 10 * np.log10(np.mean((M2.sum(axis=1) * 2.0).reshape(2, 2), axis=1))
    np.testing.assert_allclose(TM, ref, atol=0.02)          # 0.02 dB: both at tol 1e-3
    longer = line_transfer_mobility(CLASSIC_THIN, CLASSIC_SOIL, rec, 60.0, bands, spacing=2.0,
                                    lines_per_band=2)
    assert np.all(longer > TM)                              # more incoherent sources, more energy


def test_building_adjustment_and_levels():
    b = third_octave_bands(8, 80)
    adj = building_adjustment("large_masonry_on_spread_footings", b, floors_above_grade=2)
    np.testing.assert_array_equal(adj.total, -13.0 - 4.0 + 6.0)
    assert building_adjustment("foundation_in_rock", b, resonance=False).total.max() == 0.0
    vdb, si = velocity_levels(np.array([20 * np.log10(25.4e-9), -160.0]))
    np.testing.assert_allclose(vdb[0], 0.0, atol=1e-12)
    np.testing.assert_allclose(si[1], 0.0, atol=1e-12)
    v = np.full(b.size, 1e-5)                                # 1e-5 m/s rms in every band
    L_vdb, L_si = adj.floor_levels(v)
    np.testing.assert_allclose(L_si - L_vdb, 20 * np.log10(2.54), rtol=1e-12)   # 8.1 dB
    np.testing.assert_allclose(L_si, 60.0 - 11.0)
    with pytest.raises(CaseError, match="allowed: " + ", ".join(BUILDINGS)[:20]):
        building_adjustment("igloo", b)


def test_a_dask_client_gives_the_serial_transfer_functions(dask_scheduler):
    """``workers`` may be a distributed.Client (``metrovib propagate --dask``): same numbers."""
    from distributed import Client

    from metrovib.ground import point_receptance
    from metrovib.ground.soil_presets import CLASSIC_SOIL, CLASSIC_THIN

    rec = [(0.0, 0.0, 12.0), (5.0, 10.0, 0.0)]
    freqs = [10.0, 25.0, 40.0]
    serial = point_receptance(CLASSIC_THIN, CLASSIC_SOIL, rec, freqs)
    with Client(dask_scheduler) as client:                     # the session's cluster (tests/conftest.py)
        distributed = point_receptance(CLASSIC_THIN, CLASSIC_SOIL, rec, freqs, workers=client)
    np.testing.assert_array_equal(serial, distributed)
