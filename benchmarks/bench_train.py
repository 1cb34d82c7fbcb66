"""Benchmark: the 6-car Delhi-Metro-type train (24 wheels) passing at 45 km/h, compiled engine.

Runs ``examples/delhi_metro_train.toml`` (slab3 track of the needed length, FRA class 6, Hertz
contact, dt = 1e-4 s) after a short warm-up run (numba compilation / cache load), and prints the
model size, the track length the passage needs, steps, wall time and steps/s. For comparison it
also times the same track with a single quarter car (``--no-single`` to skip)::

    /work/venv/bin/python benchmarks/bench_train.py [--every N] [--dt DT] [--no-single]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import metrovib
from metrovib.model import build_model
from metrovib.simulate import run_model
from metrovib.vehicle.full_car import required_track_length

CASE = Path(__file__).resolve().parents[1] / "examples" / "delhi_metro_train.toml"


def timed(case) -> tuple[float, object, object, float]:
    """Wall time [s], model, result and CPU time [s] of this process (less sensitive to a shared
    machine) of one compiled run."""
    model = build_model(case)
    t0, c0 = time.perf_counter(), time.process_time()
    result = run_model(model, engine="compiled")
    return time.perf_counter() - t0, model, result, time.process_time() - c0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dt", type=float, default=None, help="override run.dt [s]")
    ap.add_argument("--every", type=int, default=None, help="override output.every")
    ap.add_argument("--no-single", action="store_true", help="skip the single quarter car comparison")
    args = ap.parse_args()
    case = metrovib.load_case(CASE)
    changes = {}
    if args.dt:
        changes["run.dt"] = args.dt
    if args.every:
        changes["output.every"] = args.every
    case = case.updated(changes) if changes else case
    run = case.run
    # warm-up: the same case over 0.2 s (compiles or loads the numba cache)
    timed(case.updated({"run.x_end": run.x_start + 0.2 * run.speed}))
    wall, model, result, cpu = timed(case)
    veh, tr = model.vehicle, model.track
    lead_in = run.x_start - float(veh.wheel_offsets.max())
    need = required_track_length(case.vehicle, run.x_end - run.x_start, lead_in, tr.length - run.x_end)
    print(f"case               {CASE.name}: {case.name}")
    print(f"track              {case.track.model}, {tr.length:g} m (needed: {need:.2f} m incl. lead-in "
          f"{lead_in:.2f} m, lead-out {tr.length - run.x_end:.2f} m), {tr.n_dof} DOF")
    print(f"vehicle            {veh.n_dof} DOF, {veh.n_wheels} wheels, span {veh.wheel_offsets.max():.2f} m")
    print(f"speed, dt          {run.speed * 3.6:.1f} km/h, {run.dt:g} s")
    print(f"steps              {model.n_steps:,} ({model.n_steps * run.dt:.2f} s of passage)")
    print(f"wall time          {wall:.2f} s  (run_model, compiled)")
    print(f"cpu time           {cpu:.2f} s  (this process; one thread)")
    print(f"steps/s            {model.n_steps / wall:,.0f} (wall), {model.n_steps / cpu:,.0f} (cpu)")
    print(f"column solves      {result.counters['column_solves']:,}; contact iterations "
          f"{result.counters['contact_iterations']:,}")
    if not args.no_single:
        from metrovib.case.presets import PRESETS
        from metrovib.vehicle.full_car import FullCarParams, quarter_car_values

        q = quarter_car_values(FullCarParams.model_validate(PRESETS["delhi_metro_car"].table()))
        single = metrovib.case_from_dict({**case.to_dict(), "vehicle": q}, case.base_dir)
        w1, m1, _, c1 = timed(single)
        print(f"one quarter car    {m1.n_steps / c1:,.0f} steps/s (cpu) on the same track: the train "
              f"costs {cpu / c1:.2f} x")


if __name__ == "__main__":
    main()
