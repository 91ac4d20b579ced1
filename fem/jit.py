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

A cache that cannot be used never stops a run: a damaged cache file (a truncated or corrupt
pickle), a full disk or a folder that cannot be written warns once on stderr, naming the folder
to delete, and the kernels concerned are compiled in memory instead. A read-only cache folder
(filled beforehand, e.g. by ``fem compile`` in a Docker build) is read as usual.

Kernels take and return plain float64/int64 arrays and scalars; they never raise for a failed
local solve (numba's exceptions carry no state): they return a status that the calling Python
code turns into an `ElementError` naming the element. Kernels may call other kernels.
"""

from __future__ import annotations

import atexit
import functools
import hashlib
import os
import sys
import time
from collections import namedtuple
from pathlib import Path

import numba
from numba.core import caching, event
from numba.core.runtime import rtsys

OPTIONS = {"cache": True, "nogil": True, "error_model": "numpy"}


# what a compilation is, and roughly how long it takes (CPU on the project's 2-core machine, cold
# cache, idle: `fem compile` 105 s in all, its building entries, element kernels and Newton
# step, 28.3 s on the series bearings and 40.1 s on the native one, the native 2D bearing 36.7 s,
# the others then at most 1 s; a Newton step alone 17-18 s, so the building's kernels 11 s
# (series) and 22 s (native); at load average 15 all of it about 1.3 times more). At exit the
# process says how long it compiled (measured).
NOTICES = {
    "kernels": "fem: compiling the element kernels of this model into the cache {folder} (once "
               "per installation and element type; about 10-25 s of CPU for the paper's building, "
               "a few seconds for a frame; `fem compile` does every shipped script's ahead) ...",
    "step": "fem: compiling the Newton step of this model's combination of element types (once "
            "per combination; about 15-20 s of CPU; `fem compile` does every shipped one "
            "ahead) ...",
}


class _CompileNotice(event.Listener):
    """Prints one line the first time an element kernel, and the first time a generated
    Newton step (`fem.compiled_newton`), is compiled in this process, and at exit how long the
    process spent compiling them (`compile_seconds`)."""

    shown: set = set()
    depth, started, seconds = 0, 0.0, 0.0

    @staticmethod
    def _kind(ev) -> str | None:
        dispatcher = (ev.data or {}).get("dispatcher")
        module = getattr(getattr(dispatcher, "py_func", None), "__module__", "") or ""
        return "step" if module.startswith("fem_step_") else (
            "kernels" if module.startswith("fem.") else None)

    def on_start(self, ev) -> None:
        kind = self._kind(ev)
        if kind is None:
            return
        if self.depth == 0:  # kernels compile the kernels they call inside their own event
            type(self).started = time.process_time()
        type(self).depth += 1
        if kind not in self.shown:
            self.shown.add(kind)
            print(NOTICES[kind].format(folder=cache_folder()), file=sys.stderr, flush=True)

    def on_end(self, ev) -> None:
        if self._kind(ev) is None:
            return
        type(self).depth -= 1
        if self.depth == 0:
            type(self).seconds += time.process_time() - self.started


def compile_seconds() -> float:
    """CPU seconds this process has spent compiling element kernels and Newton steps."""
    return _CompileNotice.seconds


@atexit.register
def _compile_report() -> None:
    seconds = compile_seconds()
    if seconds >= 1.0:
        where = ("in memory (the cache could not be used)" if _warned_cache else
                 f"into the cache {cache_folder()}; later runs load them")
        print(f"fem: compiled for {seconds:.0f} s of CPU, {where}", file=sys.stderr,
              flush=True)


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


def cache_folder() -> str:
    """The kernel cache folder of this process (numba's CACHE_DIR)."""
    return str(numba.config.CACHE_DIR or "(numba's default, beside the sources)")


_warned_cache = []


def cache_trouble(what: str, exc: BaseException) -> None:
    """Warn once per process that the kernel cache cannot be used (`what`: what failed)."""
    if _warned_cache:
        return
    _warned_cache.append(what)
    folder = cache_folder()
    print(f"fem: warning: the kernel cache {folder} {what} ({type(exc).__name__}: "
          f"{' '.join(str(exc).split())}); compiling the kernels concerned in memory instead, "
          f"which costs time on every run. Delete the folder {folder} (it is rebuilt), free "
          "space or make it writable, or set NUMBA_CACHE_DIR to another folder.",
          file=sys.stderr, flush=True)


class _ReadableLocator(caching.UserProvidedCacheLocator):
    """numba's locator of ``CACHE_DIR``, also for a folder that exists but cannot be written
    (numba's own skips such a folder, and the kernels cached in it)."""

    @classmethod
    def from_function(cls, py_func, py_file):
        if not numba.config.CACHE_DIR or not os.path.exists(py_file):
            return None
        self = cls(py_func, py_file)
        try:
            self.ensure_cache_path()
        except OSError:
            if not os.path.isdir(self.get_cache_path()):
                return None  # nothing to read: numba's other locators
        return self


class _Impl(caching.CompileResultCacheImpl):
    _locator_classes = [_ReadableLocator, *caching.CompileResultCacheImpl._locator_classes]


class SafeCache(caching.FunctionCache):
    """numba's on-disk function cache, whose failures (a damaged file, a full disk, a folder
    that cannot be written) warn once (`cache_trouble`) instead of failing the run: a kernel
    that cannot be loaded is compiled, one that cannot be saved stays in memory."""

    _impl_class = _Impl

    def load_overload(self, sig, target_context):
        # numba's own load refreshes the target's registries of typing and lowering
        # implementations first: importing most of numba.np and numba.cpython, 0.15 s of CPU at
        # a run's first kernel. A loaded kernel is machine code and needs only the runtime (NRT)
        # it allocates arrays with; a compilation refreshes the registries itself
        # (numba.core.compiler.CompilerBase).
        try:
            rtsys.initialize(target_context)
            with self._guard_against_spurious_io_errors():
                return self._load_overload(sig, target_context)
        except Exception as exc:  # noqa: BLE001 - unpickling raises many kinds
            cache_trouble("cannot be read", exc)
            return None

    def save_overload(self, sig, data):
        try:
            super().save_overload(sig, data)
        except Exception as exc:  # noqa: BLE001 - an I/O or pickling failure
            cache_trouble("cannot be written", exc)


def kernel(func=None, **options):
    """``@kernel``: numba ``njit`` with `OPTIONS` (cache on disk through `SafeCache`, no GIL,
    numpy's error model: inf/nan instead of exceptions); `options` override them."""
    if func is None:
        return functools.partial(kernel, **options)
    options = {**OPTIONS, **options}
    cache = options.pop("cache")
    dispatcher = numba.njit(**options)(func)
    if cache:
        try:
            dispatcher._cache = SafeCache(dispatcher.py_func)
        except RuntimeError as exc:  # numba finds no folder at all to cache in
            cache_trouble("cannot be used", exc)
    return dispatcher


inner = kernel  # a kernel that only other kernels call (a per-point material step, say)


def record(name: str, fields: str, doc: str):
    """A named tuple class for the data a kernel receives, with ``plain(**fields)``: the same
    values as a plain tuple in the class's order (keywords only, each field once). Python hands
    kernels plain tuples - numba types a tuple in C, a named one costs ~6 us more per call, and
    building one ~1 us more than ``plain`` - and the kernel names them again, ``Cls(*values)``
    (free: a compile-time repacking), then reads ``values.field``."""
    cls = namedtuple(name, fields)
    cls.__doc__ = doc
    names = ", ".join(cls._fields)
    namespace: dict = {}
    exec(f"def plain(*, {names}):\n    return ({names},)\n", namespace)
    cls.plain = staticmethod(namespace["plain"])
    return cls
