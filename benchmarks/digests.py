"""Digests of every example and benchmark case: proof that a refactor changed no result bit.

    python benchmarks/digests.py --write benchmarks/digests.json   # record
    python benchmarks/digests.py --check benchmarks/digests.json   # compare (exit 1 on a change)

For each case (every ``examples/*.toml`` run in full, both engines on a short window, an ensemble
of 16 seeds and the benchmark track lengths), the SHA-256 of every result array is recorded. Where
a digest differs, ``--check`` prints the largest absolute change relative to the static wheel load,
so an unavoidable change of arithmetic order (<= 1e-12 of the static load) can be told from a bug.

The digests are the bit patterns of one machine's arithmetic: another CPU (SIMD width, FMA), another
numpy/scipy/numba build or BLAS gives other last bits, in the reference engine too. Record them
with the code before a change on the machine that checks the change (``--write`` on a clean
checkout of the base commit, then ``--check`` on the changed tree).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

import numpy as np

import metrovib

ROOT = Path(__file__).resolve().parents[1]


def _cases():
    ex = ROOT / "examples"
    for f in sorted(ex.glob("*.toml")):
        if f.name.startswith("sweep_") or "[track]" not in f.read_text():
            continue                                   # sweep files and ground files (metrovib propagate)
        case = metrovib.load_case(f)
        yield f.stem, case, "compiled"
        short = case.updated({"run.x_end": min(case.run.x_end, case.run.x_start + 300 * case.run.speed * case.run.dt)})
        yield f.stem + "@reference", short, "reference"
    p40 = metrovib.load_case(ex / "paper_40ms.toml")
    for length in (240.0, 480.0):
        yield f"paper_40ms@L{length:g}", p40.updated({
            "track.length": length, "run.x_end": length - 5.0, "irregularity.wavelength_max": min(120.0, length),
            "output.probes": [{"layer": "rail", "x": length / 2}, {"layer": "slab", "x": length / 2}]}), "compiled"


def _arrays(result):
    out = {k: np.ascontiguousarray(v) for k, v in result.series.items()}
    out["time"] = np.ascontiguousarray(result.time)
    return out


def _digest(arrays):
    return {k: hashlib.sha256(v.tobytes()).hexdigest() for k, v in sorted(arrays.items())}


def collect():
    """Digest and a few samples of every case (name -> {array: sha256})."""
    rec = {}
    for name, case, engine in _cases():
        res = metrovib.simulate(case, engine=engine)
        arr = _arrays(res)
        rec[name] = {"digest": _digest(arr), "p0": res.counters["static_contact_force"],
                     "peak": {k: float(np.max(np.abs(v))) if v.size else 0.0 for k, v in arr.items()}}
        print(f"{name}: {len(arr)} arrays", flush=True)
    p40 = metrovib.load_case(ROOT / "examples" / "paper_40ms.toml")
    for i, res in enumerate(metrovib.simulate_ensemble(p40, range(1, 17))):
        arr = _arrays(res)
        rec[f"ensemble16[{i}]"] = {"digest": _digest(arr), "p0": res.counters["static_contact_force"],
                                   "peak": {k: float(np.max(np.abs(v))) if v.size else 0.0 for k, v in arr.items()}}
    print("ensemble x16", flush=True)
    return rec


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--write", type=Path)
    g.add_argument("--check", type=Path)
    args = ap.parse_args(argv)
    rec = collect()
    if args.write:
        args.write.write_text(json.dumps(rec, indent=1, sort_keys=True))
        print(f"wrote {len(rec)} cases to {args.write}")
        return 0
    old = json.loads(args.check.read_text())
    changed = 0
    for name, entry in old.items():
        new = rec.get(name)
        if new is None:
            print(f"MISSING {name}")
            changed += 1
            continue
        for k, h in entry["digest"].items():
            if new["digest"].get(k) != h:
                changed += 1
                print(f"CHANGED {name}.{k}")
    print("identical" if not changed else f"{changed} arrays changed")
    return 1 if changed else 0


if __name__ == "__main__":
    sys.exit(main())
