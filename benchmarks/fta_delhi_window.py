"""The Delhi receivers against the FTA 2018 general-assessment base curve, on a window of the passage.

    python benchmarks/fta_delhi_window.py [SECONDS] [WORKERS]

Runs ``examples/delhi_receivers.toml`` for the first SECONDS (default 3: the first car passing the
receivers) with the transfer functions to 95 Hz (the 4-80 Hz vibration bands plus the check's
margin), tol 1e-2, x_window 30 m, the force continued 0.5 s (``propagation.roll``), and prints
the table: receiver, slant distance, FTA base curve (rapid transit, bored tunnel in soil, Table
6-10: L = 85.88 - 1.06 x - 2.32 x^2 - 0.87 x^3, x = log10(D / ft), 50 mph; speed adjustment
20 lg(v / 50 mph)), metrovib free field and floor levels, and per band the force density L_F and
the transfer mobility TM = L_v - L_F of each receiver.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

import metrovib
from metrovib.propagation import with_receivers

HERE = Path(__file__).resolve().parents[1] / "examples"


def fta_base_curve(distance_m, speed_kmh):
    """FTA 2018 Table 6-10 rapid-transit base curve at ``distance_m`` [m], speed-adjusted [VdB]."""
    x = np.log10(np.asarray(distance_m) / 0.3048)
    return 85.88 - 1.06 * x - 2.32 * x**2 - 0.87 * x**3 + 20 * np.log10(speed_kmh / 3.6 / (50 * 0.44704))


def main(seconds=3.0, workers=1):
    case = metrovib.load_case(HERE / "delhi_receivers.toml")
    r = case.run
    case = case.updated({"run.x_end": r.x_start + seconds * r.speed, "track.length": 231.0,
                         "propagation.fmax": 95.0, "propagation.freq_step": 0.25, "propagation.x_window": 30.0,
                         "propagation.roll": 0.5, "propagation.tol": 1e-2})
    t = time.perf_counter()
    out = with_receivers(metrovib.simulate(case), case.ground, workers=workers)
    print(f"{seconds:g} s of passage, {time.perf_counter() - t:.0f} s wall")
    d = np.hypot(out["receiver_y"], out["receiver_z"])
    curve = fta_base_curve(d, case.run.speed * 3.6)
    print("| receiver | slant distance [m] | FTA base curve [VdB] | metrovib free field [VdB] | difference [dB] | floor [VdB] |")
    print("|---|---|---|---|---|---|")
    for i, name in enumerate(out.coords["receiver"]):
        ff = out["receiver_fta_vdb"][i]
        print(f"| {name} | {d[i]:.1f} | {curve[i]:.1f} | {ff:.1f} | {ff - curve[i]:+.1f} | {out['floor_fta_vdb'][i]:.1f} |")
    lv = out["receiver_velocity_level"] + 20 * np.log10(1e-8)                     # dB re 1 m/s
    print("band [Hz], L_F [dB re 1 N/m^0.5], TM per receiver [dB re 1 (m/s)/(N/m^0.5)]")
    for k, b in enumerate(out.coords["band"]):
        lf = out["force_density"][k]
        print(f"{b:6g} {lf:7.1f} " + " ".join(f"{lv[k, i] - lf:8.1f}" for i in range(lv.shape[1])))


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 3.0, int(sys.argv[2]) if len(sys.argv) > 2 else 1)
