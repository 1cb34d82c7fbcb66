"""Notice of kernel compilation: tell a caller when numba compiles the time loops and how long it took.

The kernels are compiled with ``cache=True``: the first run on a fresh install (or after the
cache folder, ``NUMBA_CACHE_DIR`` or ``__pycache__``, was removed) compiles them, which takes
several seconds; later runs load them from the cache. :func:`watch_compilation` listens to numba's
``numba:compile`` events, which fire only when a function is really compiled (not when it is
loaded from the cache), so the notice appears exactly on a cache miss. Nested compilations (the
helpers a kernel calls) are folded into the outermost one.
"""

from __future__ import annotations

import contextlib
import logging
import time
from typing import Callable

from numba.core import event

__all__ = ["watch_compilation", "COMPILE_MESSAGE"]

#: what a caller may say while the kernels compile
COMPILE_MESSAGE = "compiling the time-stepping kernels (first run only)"

log = logging.getLogger(__name__)


class _Listener(event.Listener):
    """Calls ``on_start()`` at the first outermost compilation and ``on_end(seconds)`` at its end."""

    def __init__(self, on_start, on_end):
        self.on_start_cb, self.on_end_cb = on_start, on_end
        self.depth = 0
        self.t0 = 0.0

    def on_start(self, ev):
        if self.depth == 0:
            self.t0 = time.perf_counter()
            log.info("%s...", COMPILE_MESSAGE)
            if self.on_start_cb is not None:
                self.on_start_cb()
        self.depth += 1

    def on_end(self, ev):
        self.depth -= 1
        if self.depth == 0:
            seconds = time.perf_counter() - self.t0
            log.info("%s: done in %.1f s", COMPILE_MESSAGE, seconds)
            if self.on_end_cb is not None:
                self.on_end_cb(seconds)


@contextlib.contextmanager
def watch_compilation(on_start: Callable[[], None] | None = None,
                      on_end: Callable[[float], None] | None = None):
    """Within the context, report every numba compilation (cache misses only).

    Parameters
    ----------
    on_start : callable, optional
        ``on_start()``, called when an outermost compilation begins.
    on_end : callable, optional
        ``on_end(seconds)``, called when it ends, with its wall time [s].

    Both are also logged at INFO level on the logger ``metrovib.engine.jit``.
    """
    with event.install_listener("numba:compile", _Listener(on_start, on_end)):
        yield
