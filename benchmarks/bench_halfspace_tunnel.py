"""Wall time of the tunnel in a layered half-space (fictitious-force method), Delhi-like case.

    python benchmarks/bench_halfspace_tunnel.py                  # tol 3e-3, 3 lines per band
    python benchmarks/bench_halfspace_tunnel.py --tol 1e-2 --lines 5 --workers 2

The classic PiP tunnel (thin Flügge shell, a = 3 m, 0.25 m concrete) with its axis 16 m deep in
a two-layer alluvium: 8 m of soft silty sand (c_s 180 m/s, c_p 400 m/s, 1850 kg/m^3) over stiffer
sandy silt (c_s 320 m/s, c_p 700 m/s, 1950 kg/m^3), loss factor 0.05 in both. The profile is
**illustrative, flagged [U]**: Delhi alluvium of that order, not a measured site profile. Ten
surface receivers at offsets 0-30 m above the load (x = 0), one-third-octave bands 4-250 Hz with
a few lines per band (``band_lines``). Prints the cold wall time, the cached wall time, the
counts per frequency and the band levels of |H| at 0, 10, 20, 30 m. The machine is shared:
compare within one run. OPENBLAS_NUM_THREADS defaults to 1 here (set it to override): with
several worker processes on 2 cores, threaded BLAS oversubscribes them.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")     # one BLAS thread per worker process

import argparse  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from metrovib.ground import band_lines, point_receptance, third_octave_bands
from metrovib.ground.soil_presets import CLASSIC_THIN

SOIL = dict(model="half_space", axis_depth=16.0, layers=[
    dict(thickness=8.0, shear_wave_speed=180.0, compression_wave_speed=400.0, density=1850.0,
         loss_factor=0.05),
    dict(shear_wave_speed=320.0, compression_wave_speed=700.0, density=1950.0, loss_factor=0.05),
])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tol", type=float, default=3e-3)
    ap.add_argument("--lines", type=int, default=3, help="frequency lines per band")
    ap.add_argument("--workers", type=int, default=1)
    args = ap.parse_args()
    offsets = np.linspace(0.0, 30.0, 10)
    rec = np.stack([0 * offsets, offsets, np.full_like(offsets, SOIL["axis_depth"])], -1)
    bands = third_octave_bands(4.0, 250.0)
    lines = band_lines(bands, args.lines)
    freqs = np.ravel(lines)
    with tempfile.TemporaryDirectory() as cache_dir:
        t0 = time.perf_counter()
        H, info = point_receptance(CLASSIC_THIN, SOIL, rec, freqs, tol=args.tol,
                                             return_info=True, workers=args.workers,
                                             cache_dir=cache_dir)
        cold = time.perf_counter() - t0
        t0 = time.perf_counter()
        point_receptance(CLASSIC_THIN, SOIL, rec, freqs, tol=args.tol, cache_dir=cache_dir)
        cached = time.perf_counter() - t0
    print(f"{len(freqs)} frequencies ({args.lines} per band, {len(bands)} bands 4-250 Hz) x "
          f"{len(offsets)} surface receivers, tol {args.tol:g}, workers {args.workers}")
    print(f"{'f [Hz]':>8} {'modes':>6} {'circle':>7} {'n_xi':>6} {'xi_max':>7} {'conv':>5} "
          + " ".join(f"{'|H| ' + str(int(o)) + ' m':>11}" for o in offsets[::3]))
    for i, f in enumerate(freqs):
        print(f"{f:8.2f} {info['n_modes'][i]:6d} {info['n_circle'][i]:7d} {info['n_xi'][i]:6d} "
              f"{info['xi_max'][i]:7.3g} {str(bool(info['converged'][i])):>5} "
              + " ".join(f"{abs(H[i, j]):11.3e}" for j in range(0, 10, 3)))
    print(f"converged: {bool(np.all(info['converged']))}; cold wall time {cold:.1f} s "
          f"({cold / len(freqs):.2f} s per frequency); cached {cached:.3f} s")


if __name__ == "__main__":
    main()
