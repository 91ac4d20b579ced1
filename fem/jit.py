"""Compiled element kernels: numba's ``njit`` with an on-disk cache, and a notice while compiling.

Element groups and materials evaluate all their elements in one compiled call per iteration
(`kernel`), instead of dozens of small numpy calls whose per-call overhead dominates small
models. Kernels are compiled on their first call and cached on disk (numba's ``cache=True``,
beside the module in ``__pycache__``, or under ``NUMBA_CACHE_DIR``), so later runs load them in
milliseconds. The first compilation of a run says so once on stderr (numba's compile event,
which a cache load does not raise), so a first run does not look hung.

Kernels take and return plain float64/int64 arrays and scalars; they never raise for a failed
local solve (numba's exceptions carry no state): they return a status that the calling Python
code turns into an `ElementError` naming the element. Kernels may call other kernels.
"""

from __future__ import annotations

import functools
import sys

import numba
from numba.core import event

OPTIONS = {"cache": True, "nogil": True, "error_model": "numpy"}


class _CompileNotice(event.Listener):
    """Prints one line the first time a kernel of this package is compiled in this process."""

    shown = False

    def on_start(self, ev) -> None:
        if self.shown:
            return
        dispatcher = (ev.data or {}).get("dispatcher")
        module = getattr(getattr(dispatcher, "py_func", None), "__module__", "") or ""
        if module.startswith("fem."):
            type(self).shown = True
            print("fem: compiling element kernels (first run only; cached afterwards) ...",
                  file=sys.stderr, flush=True)

    def on_end(self, ev) -> None:
        pass


event.register("numba:compile", _CompileNotice())


def kernel(func=None, **options):
    """``@kernel``: numba ``njit`` with `OPTIONS` (cache on disk, no GIL, numpy's error model:
    inf/nan instead of exceptions); `options` override them."""
    if func is None:
        return functools.partial(kernel, **options)
    return numba.njit(**{**OPTIONS, **options})(func)


inner = kernel  # a kernel that only other kernels call (a per-point material step, say)
