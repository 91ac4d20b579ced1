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
Making a new folder removes those of other digests that no process has used for `UNUSED_DAYS`
days (`prune_unused`).

A cached kernel is loaded as its machine code (`_CachedLibrary`): its LLVM bitcode is parsed
only when a new compilation links it, the environments of the numba functions it inlined do not
import their modules (`_environment`), and numba's runtime library is cached beside the kernels
(`_runtime_library`), so a run's kernels load in about 0.02 s of CPU instead of 0.13.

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
import pickle
import shutil
import sys
import time
from collections import namedtuple
from pathlib import Path

import numba
from llvmlite import binding as llvm
from numba.core import caching, compiler, event
from numba.core.codegen import JITCodeLibrary
from numba.core.environment import Environment, lookup_environment
from numba.core.runtime import nrtdynmod, rtsys

OPTIONS = {"cache": True, "nogil": True, "error_model": "numpy"}


# what a compilation is, and roughly how long it takes (CPU on the project's 2-core machine, cold
# cache, idle: `fem compile` 98 s in all, its building entries, element kernels and Newton
# step, 28.7 s on the series bearings and 35.8 s on the native one, the native 2D bearing 33.7 s,
# the others then at most 1 s; a Newton step alone 17-18 s, so the building's kernels 11 s
# (series) and 18 s (native); at load average 15 all of it about 1.3 times more). At exit the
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


UNUSED_DAYS = 30  # a kernel folder of other sources no process used for as long is removed


def _set_cache_dir() -> None:
    base = Path(os.environ.get("NUMBA_CACHE_DIR") or Path(
        os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "fem")
    folder = base / f"kernels-{_kernel_sources_digest()}"
    new = not folder.is_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:  # not writable: numba's default (beside the sources)
        return
    numba.config.CACHE_DIR = str(folder)
    try:
        os.utime(folder)  # in use (`prune_unused` keeps it)
    except OSError:  # a read-only cache, filled beforehand
        pass
    if new:
        prune_unused(base, folder)


def prune_unused(base: Path, keep: Path) -> list[Path]:
    """Remove the kernel folders under `base` (``kernels-<digest>``, but `keep`) that no process
    has used for `UNUSED_DAYS` days (a process touches its folder when it starts): each upgrade
    or change of the kernel sources leaves one behind, about 18 MB. Run when a new folder is
    made; returns the folders removed."""
    limit, removed = time.time() - UNUSED_DAYS * 86400.0, []
    for other in base.glob("kernels-*"):
        try:
            if (other != keep and other.is_dir() and not other.is_symlink()
                    and other.stat().st_mtime < limit):
                shutil.rmtree(other, ignore_errors=True)
                removed.append(other)
        except OSError:  # gone meanwhile, or not ours to read
            pass
    return removed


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


_LAZY_OBJECT = "fem-object"  # a cache entry's library: machine code, symbols, lazy bitcode


class _CachedLibrary(JITCodeLibrary):
    """A kernel's machine code loaded from the cache. numba's own load also parses the
    library's LLVM bitcode - kept only to link the kernel into a new kernel that calls it - and
    lists the symbols it defines from it: two thirds of a cached kernel's load (0.06-0.1 s of
    CPU for a run's eight). Here the names are stored in the cache entry (`_Impl.reduce`) and the
    bitcode is parsed when a compilation first links the library."""

    _bitcode = None

    @classmethod
    def load(cls, codegen, libdata):
        name, _, (object_code, bitcode, symbols) = libdata
        self = cls(codegen, name)
        self.enable_object_caching()
        self._set_compiled_object(object_code)
        self._bitcode = bitcode
        self._finalize_final_module()
        codegen._engine._defined_symbols.update(symbols)
        return self

    def _get_module_for_linking(self):
        if self._bitcode is not None:
            self._shared_module, self._bitcode = llvm.parse_bitcode(self._bitcode), None
        return super()._get_module_for_linking()


def _lazy_libdata(libdata: tuple, library) -> tuple:
    """numba's serialized `library` (name, "object", (machine code, bitcode)) as
    `_CachedLibrary.load` reads it: with the names of the symbols the library defines."""
    name, _, data = libdata
    module = library._get_module_for_linking()
    symbols = tuple(g.name for group in (module.functions, module.global_variables)
                    for g in group if not g.is_declaration)
    return (name, _LAZY_OBJECT, (*data, symbols))


def _environment(module: str | None, consts: list, name: str) -> Environment:
    """The environment `name` of a function a cached kernel inlined (numba's, unpickled, would
    import its module: numba.np.arrayobj and numba.cpython.unicode for most kernels, 0.03 s of
    CPU). Compiled nopython code reads only an environment's constants; its globals (the
    module's) serve object mode, so a module not imported yet gets a stand-in."""
    env = lookup_environment(name)
    if env is None:
        env = Environment(vars(sys.modules[module]) if module in sys.modules else
                          {"__name__": module})
        env.consts[:] = consts
        env.env_name = name
        Environment._memo[name] = env
    return env


class _Impl(caching.CompileResultCacheImpl):
    """numba's cache entry of a compiled kernel, its library stored as `_CachedLibrary` loads
    it."""

    _locator_classes = [_ReadableLocator, *caching.CompileResultCacheImpl._locator_classes]

    def reduce(self, cres):
        libdata, *rest, envs = super().reduce(cres)
        if libdata[1] != "object":
            return (libdata, *rest, envs)
        envs = tuple((e.globals.get("__name__"), e.consts, e.env_name) for e in envs)
        return (_lazy_libdata(libdata, cres.library), *rest, envs)

    def rebuild(self, target_context, payload):
        if payload[0][1] != _LAZY_OBJECT:
            return super().rebuild(target_context, payload)
        # numba's CompileResult._rebuild, with the library loaded by `_CachedLibrary`
        libdata, fndesc, env, signature, objectmode, lifted, typeann, reload_init, envs = payload
        for init in reload_init or ():
            init()
        envs = tuple(_environment(*state) for state in envs)
        library = _CachedLibrary.load(target_context.codegen(), libdata)
        cres = compiler.CompileResult(
            target_context=target_context, typing_context=target_context.typing_context,
            library=library, environment=env,
            entry_point=target_context.get_executable(library, fndesc, env), fndesc=fndesc,
            type_annotation=typeann, signature=signature, objectmode=objectmode, lifted=lifted,
            typing_error=None, call_helper=None, metadata=None, reload_init=reload_init,
            referenced_envs=envs)
        for referenced in envs:
            library.codegen.set_env(referenced.env_name, referenced)
        return cres


def _start_runtime(target_context) -> None:
    """numba's runtime (NRT) initialised, its LLVM library (which numba compiles in every
    process: 0.025 s of CPU) loaded from the cache folder (`_runtime_library`)."""
    compile_nrt = nrtdynmod.compile_nrt_functions
    nrtdynmod.compile_nrt_functions = _runtime_library
    try:
        rtsys.initialize(target_context)  # calls it only the first time
    finally:
        nrtdynmod.compile_nrt_functions = compile_nrt


def _runtime_library(target_context):
    """NRT's library (numba's nrtdynmod.compile_nrt_functions) from ``nrt-<machine>.nbc`` in the
    cache folder, else compiled and saved there; the machine is numba's key of a cache entry
    (the host's triple, CPU and features)."""
    codegen = target_context.codegen()
    folder = numba.config.CACHE_DIR
    machine = hashlib.sha1(repr(codegen.magic_tuple()).encode()).hexdigest()[:16]
    path = Path(folder) / f"nrt-{machine}.nbc" if folder else None
    if path is not None:
        try:
            return _CachedLibrary.load(codegen, pickle.loads(path.read_bytes()))
        except FileNotFoundError:
            pass
        except Exception as exc:  # noqa: BLE001 - unpickling raises many kinds
            cache_trouble("cannot be read", exc)
    module, library = nrtdynmod.create_nrt_module(target_context)
    library.enable_object_caching()  # so that its machine code can be saved
    library.add_ir_module(module)
    library.finalize()
    if path is not None:
        part = path.with_name(f"{path.name}.{os.getpid()}")
        try:
            part.write_bytes(pickle.dumps(_lazy_libdata(
                library.serialize_using_object_code(), library), pickle.HIGHEST_PROTOCOL))
            os.replace(part, path)  # whole or not at all, for a process reading it meanwhile
        except OSError as exc:
            part.unlink(missing_ok=True)
            cache_trouble("cannot be written", exc)
    return library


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
        # (numba.core.compiler.CompilerBase), and initialises NRT itself if it must.
        try:
            _start_runtime(target_context)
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
