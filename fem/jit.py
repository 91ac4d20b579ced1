"""Compiled element kernels: numba's ``njit`` with an on-disk cache, and a notice while compiling.

Element groups and materials evaluate all their elements in one compiled call per iteration
(`kernel`), instead of dozens of small numpy calls whose per-call overhead dominates small
models. Kernels are compiled on their first call and cached on disk (numba's ``cache=True``,
beside the module in ``__pycache__``, or under ``NUMBA_CACHE_DIR``), so later runs load them in
milliseconds. A first call that takes longer than `NOTICE_AFTER` seconds (a compilation, not a
cache load) says so once on stderr, so a first run does not look hung.

Kernels take and return plain float64/int64 arrays and scalars; they never raise for a failed
local solve (numba's exceptions carry no state): they return a status that the calling Python
code turns into an `ElementError` naming the element. `inner` compiles a function that
kernels call (a per-point material step, say) with the same options.
"""

from __future__ import annotations

import functools
import sys
import threading

import numba

NOTICE_AFTER = 0.5  # seconds
_noticed = threading.Event()


def _notice() -> None:
    if not _noticed.is_set():
        _noticed.set()
        print("fem: compiling element kernels (first run only; cached afterwards) ...",
              file=sys.stderr, flush=True)


def kernel(func=None, **options):
    """``@kernel``: numba ``njit(cache=True, nogil=True, error_model="numpy")`` plus the
    compile notice on the first call. `options` go to ``njit``."""
    if func is None:
        return functools.partial(kernel, **options)
    options = {"cache": True, "nogil": True, "error_model": "numpy", **options}
    compiled = numba.njit(**options)(func)
    first = [True]

    @functools.wraps(func)
    def call(*args):
        if first[0]:
            timer = threading.Timer(NOTICE_AFTER, _notice)
            timer.daemon = True
            timer.start()
            try:
                out = compiled(*args)
            finally:
                timer.cancel()
            first[0] = False
            return out
        return compiled(*args)

    call.compiled = compiled  # the numba dispatcher (for benchmarks)
    return call


def inner(func=None, **options):
    """``@inner``: a compiled function called from kernels only (no notice; same options)."""
    if func is None:
        return functools.partial(inner, **options)
    return numba.njit(**{"cache": True, "nogil": True, "error_model": "numpy", **options})(func)
