"""First run, warm run and peak memory of ``metrovib run examples/paper_40ms.toml`` as a user sees them.

    python benchmarks/bench_startup.py              # first run + 2 warm runs (about a minute)
    python benchmarks/bench_startup.py --warm 5

The first run of a fresh install compiles the numba kernels. A fresh virtualenv is stood in for
by an empty ``NUMBA_CACHE_DIR`` (numba then neither reads nor writes ``__pycache__``): the Python
bytecode is already compiled, so a really fresh install is slower by the bytecode compile
(~1-2 s). Each run is a separate process ``metrovib run CASE -o OUT.nc -q`` (NetCDF and CSV);
wall time is measured around the process; CPU time (user + system) and peak RSS (``ru_maxrss``)
are the process's own (``os.wait4``); the compile time (wall) is the one the command prints. On a
shared machine the CPU time is the steadier figure.
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
METROVIB = Path(sys.executable).with_name("metrovib")


def run(args, env):
    """(wall [s], CPU [s], peak RSS [MB], stderr) of one ``metrovib`` process."""
    t0 = time.perf_counter()
    with tempfile.TemporaryFile("w+") as err:
        proc = subprocess.Popen([str(METROVIB), *args], stdout=subprocess.DEVNULL, stderr=err, env=env)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)
        err.seek(0)
        text = err.read()
    if proc.returncode:
        raise SystemExit(f"metrovib {' '.join(args)} failed:\n{text}")
    return wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024, text


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--case", type=Path, default=ROOT / "examples" / "paper_40ms.toml")
    ap.add_argument("--warm", type=int, default=2, help="warm runs (best and worst are printed)")
    args = ap.parse_args(argv)
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"python {platform.python_version()}, load average {os.getloadavg()[0]:.1f}")
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "NUMBA_CACHE_DIR": str(Path(tmp) / "numba")}
        out = str(Path(tmp) / "out.nc")
        wall, cpu, rss, err = run(["run", str(args.case), "-o", out, "-q"], env)
        m = re.search(r"done in (\d+\.\d) s", err)
        rows = [("first run (empty numba cache)", wall, cpu, rss, m.group(1) + " s" if m else "not announced")]
        for label, extra in (("warm run", []), ("warm run, --no-csv", ["--no-csv"])):
            best = None
            for _ in range(args.warm):
                wall, cpu, rss, err = run(["run", str(args.case), "-o", out, "-q", *extra], env)
                if "compiling" in err:
                    raise SystemExit("a warm run compiled again: the cache is not used")
                best = (wall, cpu, rss) if best is None or wall < best[0] else best
            rows.append((label, *best, "-"))
    print(f"\ncase: {args.case.name}, load average after: {os.getloadavg()[0]:.1f}\n")
    print("| run | wall [s] | CPU [s] | peak RSS [MB] | compile (printed, wall) |")
    print("|---|---|---|---|---|")
    for label, wall, cpu, rss, comp in rows:
        print(f"| {label} | {wall:.2f} | {cpu:.2f} | {rss:.0f} | {comp} |")


if __name__ == "__main__":
    main()
