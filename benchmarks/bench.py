"""Speed of metrovib's time loop against the hardware floor and the scipy reference, in one run.

    python benchmarks/bench.py            # full table (a few minutes)
    python benchmarks/bench.py --quick    # fewer repetitions, shorter reference run

Columns: case, track DOF, wheels, realisations, steps, wall time [s] of ``simulate`` (after a
warm-up, best of ``--repeat``), steps/s (per realisation), ratio to the floor loop (the same
factor-once banded solve and banded mat-vecs with a fixed load, no contact and no output, timed in
the same process) and, for single runs, the speed-up over the plain scipy reference engine
(timed on the first ``--ref-steps`` steps). The machine is shared and noisy: compare ratios
within one run, not absolute times across runs.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import numpy as np

import metrovib
from metrovib.engine.banded import BandedCholesky, half_bandwidth, history_rows
from metrovib.engine.floor import floor_loop
from metrovib.model import build_model
from metrovib.engine.newmark import effective_matrix

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


#: the clock of every timing (``--cpu``: this process's CPU time, steadier on a shared machine)
CLOCK = [time.perf_counter]


def best_of(fn, repeat):
    times = []
    out = None
    for _ in range(repeat):
        t0 = CLOCK[0]()
        out = fn()
        times.append(CLOCK[0]() - t0)
    return min(times), out


def floor_time(model, repeat):
    """Seconds per step of :func:`metrovib.engine.floor.floor_loop` for the model's track."""
    tr, co = model.track, model.coefficients
    kd = half_bandwidth(tr.M, tr.C, tr.K)
    chol = BandedCholesky(effective_matrix(tr.M, tr.C, tr.K, co), kd)
    n = tr.n_dof
    f = tr.load_vector("rail", 0.5 * tr.length)
    args = (*history_rows(tr.M, tr.C, kd), *chol.arrays, co.values)
    floor_loop(*args, np.zeros(n), np.zeros(n), np.zeros(n), f, 10)
    steps = model.n_steps
    t, _ = best_of(lambda: floor_loop(*args, np.zeros(n), np.zeros(n), np.zeros(n), f, steps), repeat)
    return t / steps


def track_length_case(base, length):
    """The 40 m/s paper case on a longer track (run over all of it but 5 m at each end)."""
    return base.updated({"track.length": length, "run.x_end": length - 5.0,
                         "irregularity.wavelength_max": min(120.0, length),
                         "output.probes": [{"layer": "rail", "x": length / 2}, {"layer": "slab", "x": length / 2}]})


def form_cases(base):
    """The 40 m/s paper case over each track form (120 m, 2 rail elements per 0.6 m bay)."""
    out = {"slab3, 0.3 m elements": base.updated({"track.element_length": 0.3, "track.pad.spacing": 0.6})}
    probes = [{"layer": "rail", "x": 60.0}]
    data = base.to_dict()
    data["output"] = {"probes": probes, "every": 1}
    for name, over in (("FST steel springs", {"preset": "fst_steel_spring"}),
                       ("FST precast 6 m", {"preset": "fst_steel_spring",
                                            "slab": {"segment_length": 6.0}}),
                       ("FST elastomer mat", {"preset": "fst_elastomer_mat"}),
                       ("ballasted (Zhai)", {"preset": "zhai_ballasted"}),
                       ("FST, Timoshenko rail", {"preset": "fst_steel_spring",
                                                 "rail": {"theory": "timoshenko", "shear_modulus": 7.919e10,
                                                          "shear_coefficient": 0.5329, "area": 7.745e-3}})):
        d = dict(data, track={"length": 120.0, "rayleigh": data["track"]["rayleigh"], **over})
        out[name] = metrovib.case.config.case_from_dict(d, EXAMPLES)
    return out


def row(name, model, n_real, wall, floor, ref=None):
    steps = model.n_steps
    per_real = wall / n_real
    return (name, model.track.n_dof, model.vehicle.n_wheels, n_real, steps, wall, steps / per_real,
            per_real / (floor * steps), ref)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="1 repetition, short reference run")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--ref-steps", type=int, default=3000)
    ap.add_argument("--no-lengths", action="store_true", help="skip the track-length series")
    ap.add_argument("--no-ensembles", action="store_true", help="skip the ensemble series")
    ap.add_argument("--no-forms", action="store_true", help="skip the track-form series")
    ap.add_argument("--only-forms", action="store_true", help="only the paper 40 m/s case and the track forms")
    ap.add_argument("--only-ensembles", action="store_true", help="only the paper 40 m/s case and the ensembles")
    ap.add_argument("--stacked-outputs", action="store_true",
                    help="also time the ensembles the way before 2026-12-16: member outputs stacked into one "
                         "block before the loop and copied back after it")
    ap.add_argument("--cpu", action="store_true", help="time with the process's CPU time instead of the wall "
                    "clock (one thread: the same on an idle machine, steadier on a loaded one)")
    args = ap.parse_args(argv)
    if args.cpu:
        CLOCK[0] = time.process_time
    repeat = 1 if args.quick else args.repeat
    ref_steps = 1000 if args.quick else args.ref_steps

    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"python {platform.python_version()}, numpy {np.__version__}, metrovib {metrovib.__version__}, "
          f"clock {'CPU' if args.cpu else 'wall'}, load average {os.getloadavg()[0]:.1f}")
    p40 = metrovib.load_case(EXAMPLES / "paper_40ms.toml")
    p10 = metrovib.load_case(EXAMPLES / "paper_10ms.toml")
    metrovib.simulate(p40.updated({"run.x_end": 10.0}))              # JIT warm-up (cached)
    metrovib.simulate_ensemble(p40.updated({"run.x_end": 10.0}), [1, 2])
    rows = []
    if args.only_forms:
        args.no_lengths = args.no_ensembles = True
    if args.only_ensembles:
        args.no_lengths = args.no_forms = True
    one = args.only_forms or args.only_ensembles
    for name, case in (("paper 40 m/s", p40),) + ((("paper 10 m/s", p10),) if not one else ()):
        model = build_model(case)
        fl = floor_time(model, repeat)
        wall, res = best_of(lambda: metrovib.simulate(case), repeat)
        short = case.updated({"run.x_end": case.run.x_start + ref_steps * case.run.speed * case.run.dt})
        t_ref, r_ref = best_of(lambda: metrovib.simulate(short, engine="reference"), 1)
        ref_per_step = t_ref / r_ref.counters["n_steps"]
        rows.append(row(name, model, 1, wall, fl, ref_per_step * model.n_steps / wall))
    if not args.no_lengths:
        for length in (120.0, 240.0, 480.0, 960.0):
            case = track_length_case(p40, length)
            model = build_model(case)
            fl = floor_time(model, repeat)
            wall, _ = best_of(lambda: metrovib.simulate(case), repeat)
            rows.append(row(f"40 m/s, L = {length:g} m", model, 1, wall, fl))
    if not args.no_forms:
        for name, case in form_cases(p40).items():
            model = build_model(case)
            fl = floor_time(model, repeat)
            wall, _ = best_of(lambda: metrovib.simulate(case), repeat)
            rows.append(row(f"form: {name}", model, 1, wall, fl))
    if not args.no_ensembles:
        model = build_model(p40)
        fl = floor_time(model, repeat)
        for n_real in (1, 8, 64):
            seeds = list(range(1, n_real + 1))
            wall, _ = best_of(lambda: metrovib.simulate_ensemble(p40, seeds), 1 if n_real > 8 else repeat)
            rows.append(row(f"ensemble x{n_real}", model, n_real, wall, fl))
            if args.stacked_outputs and n_real >= metrovib.ensemble.MIN_MULTI:
                block = metrovib.ensemble.output_block
                metrovib.ensemble.output_block = lambda outs: outs       # stacked and copied back
                try:
                    wall, _ = best_of(lambda: metrovib.simulate_ensemble(p40, seeds), 1)
                finally:
                    metrovib.ensemble.output_block = block
                rows.append(row(f"ensemble x{n_real}, stacked outputs", model, n_real, wall, fl))
    print()
    head = ("case", "DOF", "wheels", "real.", "steps", "wall [s]", "steps/s", "x floor", "x scipy")
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for r in rows:
        ref = "" if r[8] is None else f"{r[8]:.1f}"
        print(f"| {r[0]} | {r[1]} | {r[2]} | {r[3]} | {r[4]:,} | {r[5]:.3f} | {r[6]:,.0f} | {r[7]:.2f} | {ref} |")
    single = rows[0]                          # simulate() of the paper's 40 m/s case
    for r in rows:
        if r[0].startswith("ensemble"):
            print(f"{r[0]}: per-realisation throughput {r[6] / single[6]:.2f}x the single run "
                  f"(simulate of the 40 m/s case)")
    for r in rows:
        if r[0].startswith("form: "):
            per_dof = r[5] / r[4] / r[1] / (single[5] / single[4] / single[1])
            print(f"{r[0]}: time per step per DOF {1e9 * r[5] / r[4] / r[1]:.1f} ns = {per_dof:.2f}x slab3 "
                  f"(paper 40 m/s), {r[7]:.2f}x its floor loop")
    lengths = [r for r in rows if r[0].startswith("40 m/s, L")]
    if lengths:
        base = lengths[0]
        for r in lengths:
            per = r[5] / r[4] / (base[5] / base[4])
            print(f"{r[0]}: time per step {1e6 * r[5] / r[4]:.1f} us = {per:.2f}x the 120 m case for "
                  f"{r[1] / base[1]:.2f}x the DOFs")


if __name__ == "__main__":
    main()
