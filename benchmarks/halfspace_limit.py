"""How large is the term the fictitious-force method neglects? A study over axis depth / radius.

    python benchmarks/halfspace_limit.py              # depth/R = 2, 3, 5, 10; 10, 40, 80 Hz
    python benchmarks/halfspace_limit.py --tol 3e-3

The method lets the tunnel radiate as in a full space: the field reflected back onto the tunnel by
the free surface is not scattered again. The scattered part of that field is at most of the order
of the reflected field *at the tunnel*, so the ratio

    eps = rms(u_half - u_full) / rms(u_full)     on the ring r = 1.25 a around the tunnel

(vertical displacement, 16 points over the half ring 0 <= theta <= pi by symmetry; u_half - u_full
is the reflected field, u_full the full-space PiP field) measures the reflected field against the
tunnel's own boundary motion (the ring average is weighted towards the loaded invert, whose near
field does not radiate far: a low estimate), and ``eps_crown``, the same ratio at one point 1 m
above the crown (where the PiP field is weakest: a high estimate), brackets it from above;
20 lg(1 + eps) [dB] bounds the effect on levels. The receivers on the ring are
level with the tunnel: they use the split into full space + reflected part of
``metrovib.ground.hs_split``. Classic PiP tunnel (thin shell, a = 3 m) in the homogeneous classic
soil (c_s 309, c_p 944 m/s, eta 0.1). Also printed: the surface receiver above the axis, half-space
over full space |H_half / H_full| (the free-surface amplification, 2 for plane waves at normal
incidence). Prints one table; the numbers are in docs/ground.md.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from metrovib.ground import point_receptance
from metrovib.ground.soil_presets import CLASSIC_SOIL, CLASSIC_THIN
from metrovib.halfspace import LayeredSoilParams

LAYER = dict(shear_wave_speed=309.0, compression_wave_speed=944.0, density=2000.0, loss_factor=0.1)
A = 3.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tol", type=float, default=1e-2)
    ap.add_argument("--ratios", default="2,3,5,10")
    ap.add_argument("--freqs", default="10,40,80")
    args = ap.parse_args()
    ratios = [float(r) for r in args.ratios.split(",")]
    freqs = [float(f) for f in args.freqs.split(",")]
    theta = np.linspace(0.0, np.pi, 16)
    r = 1.25 * A
    ring = np.column_stack([0 * theta, r * np.sin(theta), -r * np.cos(theta)])
    ring = np.vstack([ring, [[0.0, 0.0, A + 1.0]]])                     # last: 1 m above the crown
    t0 = time.perf_counter()
    # the same full-space solve as the split inside the half-space point_receptance: H - H0 is exactly
    # the reflected part
    H0 = point_receptance(CLASSIC_THIN, CLASSIC_SOIL, ring, freqs, tol=args.tol)
    print(f"{'depth/R':>8} {'depth [m]':>9} " + " ".join(f"{'eps ' + format(f, 'g') + ' Hz':>11}" for f in freqs)
          + "   " + " ".join(f"{'dB ' + format(f, 'g'):>7}" for f in freqs)
          + "   " + " ".join(f"{'crown ' + format(f, 'g'):>9}" for f in freqs)
          + "   " + " ".join(f"{'surf ' + format(f, 'g'):>8}" for f in freqs))
    for q in ratios:
        D = q * A
        soil = LayeredSoilParams(axis_depth=D, layers=[LAYER])
        H = point_receptance(CLASSIC_THIN, soil, ring, freqs, tol=args.tol)
        eps = np.sqrt(np.sum(np.abs(H - H0)[:, :-1] ** 2, 1) / np.sum(np.abs(H0[:, :-1]) ** 2, 1))
        crown = np.abs(H[:, -1] / H0[:, -1] - 1)
        top = [[0.0, 0.0, D]]
        S = np.abs(point_receptance(CLASSIC_THIN, soil, top, freqs, tol=args.tol)
                   / point_receptance(CLASSIC_THIN, CLASSIC_SOIL, top, freqs, tol=1e-3))[:, 0]
        print(f"{q:8g} {D:9g} " + " ".join(f"{e:11.3f}" for e in eps) + "   "
              + " ".join(f"{20 * np.log10(1 + e):7.2f}" for e in eps) + "   "
              + " ".join(f"{c:9.3f}" for c in crown) + "   " + " ".join(f"{s:8.2f}" for s in S))
    print(f"({time.perf_counter() - t0:.0f} s, tol {args.tol:g})")


if __name__ == "__main__":
    main()
