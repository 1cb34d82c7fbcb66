"""A test-only plugin whose model kills the worker process running it (tests/test_sweep_faults.py).

``kill_sine`` is the phased sine of ``mv_userplug`` under another name. When its irregularity is
built (in the worker, as the case starts) it reads ``$MV_KILL_DIR/rules.json`` ({seed: "once" or
"always"}) and, for a listed seed, appends a line to ``$MV_KILL_DIR/kills-<seed>`` and sends
SIGKILL to its own process ("once": only if that file did not exist yet). The process whose pid
is ``$MV_KILL_SPARE_PID`` (the test process) is never killed.
"""

import json
import os
import signal
from pathlib import Path
from typing import Literal

from mv_userplug import PhasedSine, build_sine
from metrovib.case.registry import IRREGULARITIES


class KillSine(PhasedSine):
    """The phased sine; building it may kill this process (see the module docstring)."""

    model: Literal["kill_sine"] = "kill_sine"


def build_kill_sine(p: KillSine, ctx):
    folder = os.environ.get("MV_KILL_DIR")
    spared = os.environ.get("MV_KILL_SPARE_PID") == str(os.getpid())
    rules = json.loads((Path(folder) / "rules.json").read_text()) if folder and not spared else {}
    rule = rules.get(str(p.seed))
    if rule:
        log = Path(folder) / f"kills-{p.seed}"
        if rule == "always" or not log.exists():
            with open(log, "a") as fh:
                fh.write(f"{os.getpid()}\n")
            os.kill(os.getpid(), signal.SIGKILL)
    return build_sine(p, ctx)


if "kill_sine" not in IRREGULARITIES:
    IRREGULARITIES.register("kill_sine", KillSine, build_kill_sine)
