"""The Delhi receivers three ways: full space, homogeneous half-space, layered alluvium.

One run of ``examples/delhi_receivers.toml`` (the Delhi-type train at 45 km/h over the paper's
slab track in a single-track TBM tunnel) and its invert force propagated to the same building
positions (above the axis and 10 / 20 / 30 m aside, at the height of the ground surface) in

1. a full space of the same soil, for comparison (no free surface: the receivers are points in the
   soil, about 6 dB low at the ground surface; ``metrovib check`` warns of it);
2. the homogeneous half-space of the example, tunnel axis 16 m deep (free surface at the receivers);
3. a layered profile: 8 m of soft alluvium (c_s 180 m/s) over stiffer alluvium (c_s 320 m/s) on
   a half-space — values typical of Delhi's Indo-Gangetic alluvium, flagged [GUESS] (no site
   survey at hand).

The half-space models use the fictitious-force method (``metrovib.ground.halfspace_tunnel``:
the full-space pipe-in-pipe field turned into forces on the cavity and applied to the layered
half-space; back-scattering from the surface onto the tunnel neglected, good for axis depths of
about 6 tunnel radii or more — here 16 m / 3.3 m = 4.9, so the half-space results are estimates).

Run:  python examples/delhi_ground_models.py           (1.5 s of passage, up to 63 Hz: minutes)
      python examples/delhi_ground_models.py --quick   (0.6 s, one receiver, up to 45 Hz: a smoke test)
      python examples/delhi_ground_models.py --report ground.html   (also the side-by-side report)

Prints the free-field one-third-octave velocity levels [VdB re 1 micro-inch/s] in the 31.5-50 Hz
bands for each model side by side; ``--report FILE`` writes the HTML comparison (FTA levels at the
building offsets per model, figure + table; :mod:`metrovib.report.ground_comparison`). The same
from the command line, for a saved run and one ground file per model:
``metrovib compare-ground OUT.nc full.toml half.toml layered.toml -o ground.html``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import metrovib
from metrovib.propagation import with_receivers
from metrovib.propagation.ground_keys import GroundSpec

HERE = Path(__file__).resolve().parent
ALLUVIUM = dict(density=1900.0, loss_factor=0.06)
SOILS = {
    "full space": {"model": "full_space", "shear_wave_speed": 250.0, "compression_wave_speed": 700.0,
                   **ALLUVIUM},                                       # for comparison: no free surface
    "half-space": None,                                               # the example's own [soil]
    "layered": {"model": "half_space", "axis_depth": 16.0,
                "layers": [dict(thickness=8.0, shear_wave_speed=180.0, compression_wave_speed=600.0, **ALLUVIUM),
                           dict(shear_wave_speed=320.0, compression_wave_speed=900.0, **ALLUVIUM)]},
}
BANDS = (31.5, 40.0, 50.0)


def ground_with(case, soil) -> GroundSpec:
    """The case's ground sections with another soil (validated like a case file)."""
    data = case.to_dict()
    if soil is not None:
        data["soil"] = soil
    return metrovib.case_from_dict(data, case.base_dir).ground


def main(quick: bool = False, report=None) -> dict:
    case = metrovib.load_case(HERE / "delhi_receivers.toml")
    r = case.run
    # a cut at 45 / 63 Hz for speed: the overall levels then cover the bands up to 40 / 50 Hz
    changes = {"run.x_end": r.x_start + (0.6 if quick else 1.5) * r.speed, "propagation.fmax": 45.0 if quick else 63.0,
               "propagation.freq_step": 6.0 if quick else 1.0, "propagation.x_window": 6.0 if quick else 30.0,
               "assessment.vibration_bands": [4.0, 40.0 if quick else 50.0]}
    if quick:
        changes["receivers"] = case.to_dict()["receivers"][:1]
    case = case.updated(changes)
    res = metrovib.simulate(case)
    levels, datasets = {}, []
    for name, soil in SOILS.items():
        out = with_receivers(res, ground_with(case, soil))
        datasets.append((name, out.to_xarray()))
        band = list(np.round(out.coords["band"], 1)) if "band" in out.coords else None
        vdb = out["receiver_vdb"]
        levels[name] = {b: vdb[band.index(b)] for b in BANDS if band and b in band}
    names = [rc.name for rc in case.ground.receivers]
    print("free-field velocity level [VdB re 1 micro-inch/s] at the building positions")
    print("band [Hz]  receiver  " + "  ".join(f"{n:>12s}" for n in SOILS))
    for b in (b for b in BANDS if all(b in levels[n] for n in SOILS)):
        for i, rec in enumerate(names):
            print(f"{b:8.1f}  {rec:>8s}  " + "  ".join(f"{levels[n][b][i]:12.1f}" for n in SOILS))
    if report is not None:
        from metrovib.report.ground_comparison import ground_comparison_html

        Path(report).write_text(ground_comparison_html(datasets, source="delhi_receivers.toml"), encoding="utf-8")
        print(f"wrote {report}")
    return levels


if __name__ == "__main__":
    out = sys.argv[sys.argv.index("--report") + 1] if "--report" in sys.argv else None
    main(quick="--quick" in sys.argv, report=out)
