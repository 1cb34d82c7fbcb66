"""Mitigation study: the force into the tunnel invert for four track forms under the same train.

The Delhi-Metro-type 6-car train (preset ``delhi_metro_6car``) at 45 km/h over

1. ``slab3`` with the paper's stiff pads (60 MN/m) - the reference;
2. ``slab3`` with resilient pads (17 MN/m, examples/delhi_resilient.toml);
3. steel-spring floating slab (track preset ``fst_steel_spring``, f0 = 7.3 Hz);
4. floating slab on an elastomer mat (track preset ``fst_elastomer_mat``, f0 = 15.1 Hz),

all with the rail meshed at two elements per 0.6 m bay and the same FRA class 6 irregularity.
The insertion loss of each form is the one-third-octave level of the total force into the
invert (``ground_force``, dynamic part; for slab3 the force through the HBL under the support
layer, for the FST the force through the bearings or mat) re the reference:
``IL = L_ref - L_form`` [dB] (positive: less force into the structure).

Run:  python examples/mitigation_fst.py            (6-car train, 170 m run: several minutes)
      python examples/mitigation_fst.py --quick    (quarter car, 60 m track: a smoke test)
Writes the figure mitigation_fst.png to the current directory.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import metrovib
from metrovib.report.insertion_loss import fig_insertion_loss, insertion_loss

HERE = Path(__file__).resolve().parent
FORMS = {
    "slab3, stiff pads": {},
    "slab3, resilient pads": {"track.pad.stiffness": 1.7e7},
    "FST steel springs": "fst_steel_spring",
    "FST elastomer mat": "fst_elastomer_mat",
}


def cases(quick=False):
    base = metrovib.load_case(HERE / ("paper_40ms.toml" if quick else "delhi_metro_train.toml"))
    data = base.to_dict()
    run = dict(data["run"], speed=12.5)
    if quick:
        data["track"]["length"] = 60.0
        run.update(x_start=10.0, x_end=50.0, dt=2e-4)
        data["output"] = {"probes": [], "every": 1}
    data["run"] = run
    data["track"].update(element_length=0.3, pad=dict(data["track"]["pad"], spacing=0.6))
    out = {}
    for name, form in FORMS.items():
        d = {k: (dict(v) if isinstance(v, dict) else v) for k, v in data.items()}
        if isinstance(form, str):
            d["track"] = {"preset": form, "length": data["track"]["length"],
                          "rayleigh": data["track"].get("rayleigh", {})}
            d["output"] = {"probes": [{"layer": "rail", "x": p["x"]} for p in data["output"]["probes"]],
                           "every": data["output"]["every"]}
        case = metrovib.case.config.case_from_dict(d, HERE)
        out[name] = case.updated(form) if isinstance(form, dict) and form else case
    return out


def insertion_losses(results, reference, fmin=4.0, fmax=200.0):
    """Band centres [Hz], levels [dB re 1 N] and insertion loss [dB] re ``reference`` of the dynamic
    ground force of every result (:func:`metrovib.report.insertion_loss.insertion_loss`)."""
    ref = results[reference]
    levels, il = {}, {}
    for name, r in results.items():
        centres, il[name], levels[name], _ = insertion_loss(r.time, r["ground_force"], ref.time, ref["ground_force"],
                                                            fmin, fmax)
    return centres, levels, il


def main(quick=False, figure=True):
    cs = cases(quick)
    results = {name: metrovib.simulate(c) for name, c in cs.items()}
    ref = next(iter(results))
    fmin = 8.0 if quick else 4.0
    centres, levels, il = insertion_losses(results, ref, fmin=fmin)
    print("insertion loss of the force into the invert [dB] re", ref)
    print("band [Hz] " + " ".join(f"{n:>22s}" for n in il))
    for i, f in enumerate(centres):
        print(f"{f:9.1f} " + " ".join(f"{il[n][i]:22.1f}" for n in il))
    if figure:
        fig_insertion_loss(centres, il, ref).savefig("mitigation_fst.png", dpi=120)
        print("wrote mitigation_fst.png")
    return centres, levels, il


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
