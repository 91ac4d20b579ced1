"""Compiled element kernels: numba's ``njit`` with an on-disk cache, and a notice while compiling.

Element groups and materials evaluate all their elements in one compiled call per iteration
(`kernel`), instead of dozens of small numpy calls whose per-call overhead dominates small
models. Kernels are compiled on their first call and cached on disk, so later runs load them in
milliseconds. The first compilation of a run says so once on stderr (numba's compile event,
which a cache load does not raise), so a first run does not look hung.

Cache location: ``<cache>/kernels-<digest>``, `<cache>` being ``$NUMBA_CACHE_DIR`` or else
``$XDG_CACHE_HOME/fem`` (``~/.cache/fem``), and the digest a hash of every package module that
uses this one (and of numba's version). numba checks only the time stamp of the file that
defines a cached function, so a kernel would otherwise keep calling the old version of a kernel
it imports from another module (a Bouc-Wen step, say) after that module changed. numba's
``CACHE_DIR`` setting is process-wide: other numba code run in the same process caches there too.

Kernels take and return plain float64/int64 arrays and scalars; they never raise for a failed
local solve (numba's exceptions carry no state): they return a status that the calling Python
code turns into an `ElementError` naming the element. Kernels may call other kernels.
"""

from __future__ import annotations

import functools
import hashlib
import os
import sys
from pathlib import Path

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
        if module.startswith(("fem.", "fem_step_")):  # fem_step_*: fem.compiled_newton
            type(self).shown = True
            print("fem: compiling element kernels (first run only; cached afterwards) ...",
                  file=sys.stderr, flush=True)

    def on_end(self, ev) -> None:
        pass


event.register("numba:compile", _CompileNotice())


def _kernel_sources_digest(folders=None) -> str:
    """Hash of numba's version, this module and every module under `folders` that imports it
    (default: the package - installed, all under fem/; editable, fem/ and its sibling source
    folders)."""
    if folders is None:
        here = Path(__file__).resolve().parent
        folders = [here] + [here.parent / name for name in ("elements", "materials",
                                                            "integrators")]
    digest = hashlib.sha1(numba.__version__.encode() + Path(__file__).read_bytes())
    for folder in folders:
        for path in sorted(folder.rglob("*.py")) if folder.is_dir() else ():
            text = path.read_bytes()
            if b"fem.jit import" in text:
                digest.update(path.name.encode() + b"\0" + text)
    return digest.hexdigest()[:16]


def _set_cache_dir() -> None:
    base = os.environ.get("NUMBA_CACHE_DIR") or Path(
        os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "fem"
    folder = Path(base) / f"kernels-{_kernel_sources_digest()}"
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:  # not writable: numba's default (beside the sources)
        return
    numba.config.CACHE_DIR = str(folder)


_set_cache_dir()


def kernel(func=None, **options):
    """``@kernel``: numba ``njit`` with `OPTIONS` (cache on disk, no GIL, numpy's error model:
    inf/nan instead of exceptions); `options` override them."""
    if func is None:
        return functools.partial(kernel, **options)
    return numba.njit(**{**OPTIONS, **options})(func)


inner = kernel  # a kernel that only other kernels call (a per-point material step, say)
