"""Input scripts and the run session behind ``fem run`` (contract: docs/scripts.md).

An input script is a Python file that defines

* ``PARAMETERS`` (optional): a dict of parameter names and their defaults (Python literals);
  ``fem run --set name=value`` overrides them;
* ``CHECKS`` (optional): a dict of parameter names to a declared range or choice set
  (`positive`, `at_least`, `greater_than`, `at_most`, `between`, `one_of` below), e.g.
  ``{"dt": between(1e-5, 0.1), "gaps": one_of(2, 4, 8, "circle")}``;
* ``UNITS`` (optional): the model's units, e.g. ``"kN, mm, s"``;
* ``run(session, **parameters)``: builds the model, declares its named responses, starts
  recording with ``recorders = session.start(model, [NodeRecorder(...), ...])`` and runs its
  analysis stages, each inside ``with session.stage(name, analysis) as progress:``, passing
  ``recorders=recorders`` to the analysis and ``progress=progress`` to its ``analyze``.

`run_script` runs one and writes everything into one results file (`fem.results`); it returns a
`RunResult` whatever happened (complete, failed, interrupted), and raises `ScriptError` only when
the script cannot be run at all (missing file, bad parameters). ``--set`` values are read with
`ast.literal_eval` (a bare word such as ``velocity`` is taken as a string); nothing given on the
command line is ever evaluated as code. Every value is checked (`check_value`) against the type
of its default and the script's ``CHECKS`` before anything is built or written.

SIGINT (Ctrl-C), SIGTERM, SIGHUP and SIGQUIT stop a run cleanly: the first one stops it after
the step in progress (so that step is recorded), a second one at once; the file then says
``interrupted``. SIGXFSZ is ignored during a run, so that a file-size limit fails a write
(status ``failed``) instead of killing the process.

The results file is never replaced by a run that has nothing better (`fem.results.writer`): the
run holds the lock ``<file>.lock`` from before the script runs, writes ``<file>.part`` and
renames it onto ``<file>`` at the end; a run that is not complete and recorded no step leaves
no file, and one that recorded steps leaves them in ``<file>.part`` if ``<file>`` holds a
complete run. A ``<file>.part`` left by an earlier run that did not finish (killed, failed,
interrupted) is renamed aside to ``<file>.N.part`` (a warning names it), never overwritten. A
results file that exists and is not a regular file (device, FIFO), an empty name and the script
itself are refused before the script runs; a symbolic link is written through (its target is
replaced, the link stays). Warnings logged by `fem` (or Python warnings) during a run are
printed once and stored in the file's ``warnings`` attribute.
"""

from __future__ import annotations

import ast
import contextlib
import importlib.machinery
import importlib.util
import inspect
import itertools
import logging
import math
import os
import re
import signal
import sys
import threading
import traceback
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType

from fem.errors import AnalysisError, FEMError, ModelError
from fem.parameter_checks import (  # noqa: F401  (re-exported: the scripts' vocabulary)
    Check,
    Choice,
    Either,
    Range,
    at_least,
    at_most,
    between,
    either,
    greater_than,
    one_of,
    positive,
)
from fem.results import lock
from fem.results.writer import (
    ResultsPathError,
    ResultsWriteError,
    ResultsWriter,
    describe,
    target_path,
    to_json,
)

log = logging.getLogger(__name__)

_BARE_WORD = re.compile(r"[A-Za-z_./~][A-Za-z0-9_.+\-/:~]*\Z")  # words and file paths
_module_ids = itertools.count(1)


class ScriptError(FEMError):
    """An input script cannot be run: missing, broken, or given bad parameters."""


# ---------------------------------------------------------------------- parameters
_NON_FINITE = {"nan": math.nan, "inf": math.inf, "+inf": math.inf, "-inf": -math.inf,
               "infinity": math.inf, "+infinity": math.inf, "-infinity": -math.inf}


def parse_value(text: str):
    """A ``--set`` value: a Python literal (number, string, bool, None, list, dict ...),
    ``nan`` / ``inf`` / ``-inf`` (numbers, so that checks refuse them as non-finite), or a bare
    word (letters, digits, ``_ . + - / : ~``, starting with a letter, ``_``, ``.``, ``/`` or
    ``~``, so that file paths work) taken as a string. Never evaluated as code."""
    if text.strip().lower() in _NON_FINITE:
        return _NON_FINITE[text.strip().lower()]
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError, TypeError, MemoryError, RecursionError):
        if _BARE_WORD.match(text):
            return text
        raise ScriptError(f"value {text!r} is not a Python literal (numbers, 'quoted strings', "
                          "True/False/None, lists, tuples, dicts) nor a bare word") from None


def parse_assignments(items) -> dict:
    """``["name=value", ...]`` -> {name: parsed value}; a later name wins."""
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or not name.isidentifier():
            raise ScriptError(f"--set expects name=value with a parameter name, got {item!r}")
        try:
            out[name] = parse_value(value.strip())
        except ScriptError as exc:
            raise ScriptError(f"--set {name}: {exc}") from None
    return out


_KINDS = ((bool, "True or False"), (int, "an integer"), (float, "a number"), (str, "a string"),
          (list, "a list"), (tuple, "a list or tuple"), (dict, "a dict"))


def check_value(name: str, value, default, check: Check | None = None, *, prefix="--set"):
    """`value` for the parameter `name` whose default is `default`, made to the default's type
    (an int for a float default becomes a float, an integral float for an int default an int,
    an int for a str default its text) and checked against `check`; raises `ScriptError`
    ``--set name: expected ... (default ...), got ...`` otherwise. Numbers must be finite. With
    a `Choice` the choices alone decide; with a None default any type passes the type check."""
    def refuse(what: str):
        raise ScriptError(f"{prefix} {name}: expected {what} (default {default!r}), got "
                          f"{value!r}")

    if isinstance(check, Either):
        wanted = []
        for one in check.checks:
            try:
                return check_value(name, value, default, one, prefix=prefix)
            except ScriptError as exc:
                wanted.append(str(exc).split(": expected ", 1)[1].rsplit(" (default ", 1)[0])
        refuse(" or ".join(wanted))
    if isinstance(check, Choice):
        if isinstance(value, int) and not isinstance(value, bool) and check.ok(str(value)):
            value = str(value)
        if not check.ok(value):
            refuse(check.text)
        return value
    kind, what = next(((k, w) for k, w in _KINDS if isinstance(default, k)), (None, "a value"))
    numeric = isinstance(value, (int, float)) and not isinstance(value, bool)
    if kind is float or kind is int:
        if not numeric:
            refuse(f"{what} {check.text}" if check else what)
        if not math.isfinite(value):
            refuse(f"a finite number {check.text}" if check else "a finite number")
        if kind is float:
            value = float(value)
        elif isinstance(value, float):
            if not value.is_integer():
                refuse(f"{what} {check.text}" if check else what)
            value = int(value)
    elif kind is str and isinstance(value, int) and not isinstance(value, bool):
        value = str(value)
    elif kind in (list, tuple):
        if not isinstance(value, (list, tuple)):
            refuse(what)
        value = kind(value)
    elif kind is not None and not isinstance(value, kind):
        refuse(what)
    elif kind is None and numeric and not math.isfinite(value):
        refuse("a finite number")
    if check is not None and value is not None and not check.ok(value):
        refuse(f"{what if kind is not None else 'a value'} {check.text}")
    return value


# ---------------------------------------------------------------------- loading
@dataclass
class Script:
    """A loaded input script."""

    path: Path
    module: ModuleType
    parameters: dict
    units: str
    title: str
    source: str
    checks: dict = field(default_factory=dict)  # parameter name -> Check (``CHECKS``)

    def resolve(self, overrides: dict) -> dict:
        """The defaults with `overrides` applied, each checked by `check_value` against its
        default's type and the script's ``CHECKS``. Unknown names are an error that lists the
        valid ones."""
        unknown = sorted(set(overrides) - set(self.parameters))
        if unknown:
            valid = ", ".join(self.parameters) or "none: this script has no parameters"
            raise ScriptError(f"unknown parameter {unknown[0]!r} for script {self.path.name} "
                              f"(valid: {valid})")
        out = dict(self.parameters)
        for name, value in overrides.items():
            out[name] = check_value(name, value, self.parameters[name], self.checks.get(name))
        return out


def _line_in(exc: BaseException, path: Path) -> str:
    frames = [f for f in traceback.extract_tb(exc.__traceback__)
              if Path(f.filename).resolve() == path.resolve()]
    return f" ({path.name}, line {frames[-1].lineno})" if frames else ""


def _imports_openseespy(source: str) -> bool:
    from fem.opensees.run import is_opensees_script  # fem.opensees: only for such scripts

    return is_opensees_script(source)


def load_script(path, opensees: bool = False) -> Script:
    """Load (execute) the input script at `path` and check its contract. An openseespy script
    (one that imports openseespy, or any with `opensees`) is not executed here: it runs under
    `fem.opensees` when the run starts (`fem.opensees.run`); its parameters are those of its
    top-level ``PARAMETERS`` dict literal."""
    path = Path(path)
    if not path.is_file():
        raise ScriptError(f"script {path}: no such file")
    try:
        source = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ScriptError(f"script {path}: cannot read it ({exc})") from None
    if opensees or ("openseespy" in source and _imports_openseespy(source)):
        from fem.opensees.run import script_module

        try:
            module = script_module(path, source)
        except SyntaxError as exc:
            raise ScriptError(f"script {path}: syntax error at line {exc.lineno}: {exc.msg}") \
                from None
        except ValueError as exc:  # its PARAMETERS
            raise ScriptError(str(exc)) from None
        return Script(path, module, module.PARAMETERS, "", module.__doc__, source)
    stem = re.sub(r"\W", "_", path.stem)
    name = f"fem_script_{stem}_{next(_module_ids)}"
    loader = importlib.machinery.SourceFileLoader(name, str(path))
    spec = importlib.util.spec_from_loader(name, loader)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        with _script_context(path):
            loader.exec_module(module)
    except ProcessExit as exc:
        raise ScriptError(f"script {path}: called os._exit({exc.code!r}) while loading"
                          f"{_line_in(exc, path)}; a script only defines run()") from None
    except SystemExit as exc:
        raise ScriptError(f"script {path}: exited with sys.exit({exc.code!r}) while loading"
                          f"{_line_in(exc, path)}; a script only defines run()") from None
    except SyntaxError as exc:
        raise ScriptError(f"script {path}: syntax error at line {exc.lineno}: {exc.msg}") \
            from None
    except Exception as exc:
        raise ScriptError(f"script {path}: {type(exc).__name__} while loading: {exc}"
                          f"{_line_in(exc, path)}") from exc
    parameters = getattr(module, "PARAMETERS", {})
    if not isinstance(parameters, dict) or not all(
            isinstance(k, str) and k.isidentifier() for k in parameters):
        raise ScriptError(f"script {path}: PARAMETERS must be a dict of parameter names "
                          "(identifiers) to default values")
    units = getattr(module, "UNITS", "")
    if not isinstance(units, str):
        raise ScriptError(f"script {path}: UNITS must be a string such as 'kN, mm, s'")
    run = getattr(module, "run", None)
    if not callable(run):
        raise ScriptError(f"script {path}: defines no run(session, **parameters) function")
    try:
        inspect.signature(run).bind(None, **parameters)
    except TypeError as exc:
        raise ScriptError(f"script {path}: run() must take the session and the parameters "
                          f"{', '.join(parameters) or '(none)'} as keywords ({exc})") from None
    checks = getattr(module, "CHECKS", {})
    if not isinstance(checks, dict) or not all(
            k in parameters and isinstance(c, Check) for k, c in checks.items()):
        raise ScriptError(f"script {path}: CHECKS must be a dict of parameter names (of "
                          "PARAMETERS) to checks of fem.script (positive(), between(a, b), "
                          "one_of(...) ...)")
    for name, check in checks.items():
        try:
            check_value(name, parameters[name], parameters[name], check, prefix="default of")
        except ScriptError as exc:
            raise ScriptError(f"script {path}: {exc}") from None
    title = (module.__doc__ or "").strip().splitlines()[0] if module.__doc__ else ""
    return Script(path, module, dict(parameters), units, title, source, dict(checks))


class ProcessExit(BaseException):
    """A script called ``os._exit(code)``: while a script runs, that stops the script instead
    of the whole process (which would end without closing its results file)."""

    def __init__(self, code):
        super().__init__(code)
        self.code = code


def _raise_process_exit(code):
    raise ProcessExit(code)


@contextlib.contextmanager
def _script_context(path: Path):
    """While a script loads or runs: its folder first on sys.path, as ``python script.py``
    does; ``os._exit`` raising `ProcessExit`; and the working folder put back if the script
    changes it (with a warning)."""
    folder = str(path.resolve().parent)
    sys.path.insert(0, folder)
    cwd, os_exit = os.getcwd(), os._exit
    os._exit = _raise_process_exit
    try:
        yield
    finally:
        os._exit = os_exit
        with contextlib.suppress(ValueError):
            sys.path.remove(folder)
        if os.getcwd() != cwd:
            log.warning("script %s changed the working folder to %s; fem changed it back to "
                        "%s (results file paths are taken from where fem was started)",
                        path.name, os.getcwd(), cwd)
            os.chdir(cwd)


# ---------------------------------------------------------------------- signals
class Interrupted(KeyboardInterrupt):
    """The run was stopped by a signal (SIGINT, SIGTERM, SIGHUP or SIGQUIT)."""


STOP_SIGNALS = tuple(getattr(signal, name) for name in
                     ("SIGINT", "SIGTERM", "SIGHUP", "SIGQUIT") if hasattr(signal, name))


class _Signals:
    """Turn SIGINT, SIGTERM, SIGHUP (the terminal closed) and SIGQUIT (Ctrl-\\) into
    `Interrupted`: the first one at the next safe point (the session checks after every
    recorded step), a second one at once."""

    def __init__(self, enabled: bool):
        self.enabled, self.pending, self.closing = enabled, None, False
        self._old = {}

    def __enter__(self):
        if self.enabled:
            for sig in STOP_SIGNALS:
                self._old[sig] = signal.signal(sig, self._handle)
            if hasattr(signal, "SIGXFSZ"):
                self._old[signal.SIGXFSZ] = signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        return self

    def __exit__(self, *exc):
        for sig, handler in self._old.items():
            signal.signal(sig, handler)

    def _handle(self, signum, frame):
        if self.closing:
            return
        name = signal.Signals(signum).name
        if self.pending is not None:
            raise Interrupted(f"interrupted by {name} (second signal: stopped at once)")
        self.pending = name

    def check(self) -> None:
        if self.pending is not None and not self.closing:
            raise Interrupted(f"interrupted by {self.pending}")


# ---------------------------------------------------------------------- warnings
class _Warnings(logging.Handler):
    """Collect the warnings of a run: `fem` log records of level WARNING and up, and Python
    warnings (logged through this module's logger, so printed once as ``warning: ...``)."""

    def __init__(self):
        super().__init__(logging.WARNING)
        self.messages: list[str] = []
        self._catch = warnings.catch_warnings()

    def emit(self, record) -> None:
        text = " ".join(record.getMessage().split())
        if text not in self.messages:
            self.messages.append(text)

    def _show(self, message, category, filename, lineno, file=None, line=None) -> None:
        log.warning("%s", message)

    def __enter__(self):
        logging.getLogger("fem").addHandler(self)
        self._catch.__enter__()
        warnings.simplefilter("default")  # each distinct warning once
        warnings.showwarning = self._show
        return self

    def __exit__(self, *exc):
        self._catch.__exit__(*exc)
        logging.getLogger("fem").removeHandler(self)


# ---------------------------------------------------------------------- the session
class Session:
    """What an input script's ``run`` receives: parameters, recording and analysis stages.

    `progress`, if given, is an object with ``start(stage_name)``, ``update(fraction)`` and
    ``finish()`` (the command line shows a progress bar with it).
    """

    def __init__(self, script: Script, params: dict, path: Path, progress=None,
                 signals: _Signals | None = None):
        self.script, self.params, self.path = script, params, Path(path)
        self.units = script.units
        self.writer: ResultsWriter | None = None
        self.recorders: list = []
        self._progress = progress
        self._signals = signals or _Signals(False)
        self._stage = None
        self.warnings: list[str] = []  # filled by run_script while the script runs

    def start(self, model, recorders=(), *, flush_every: int = 1000,
              flush_seconds: float = 5.0) -> list:
        """Create the results file for `model` with `recorders` (`fem.recorders`) and the
        model's named responses; returns the recorder list to give to every analysis.
        Everything to be recorded must be declared here, before the first step."""
        if self.writer is not None:
            raise ModelError("session.start was called twice; a run writes one results file")
        self.writer = ResultsWriter(self.path, model, recorders, units=self.units,
                                    attrs=self._attrs(), flush_every=flush_every,
                                    flush_seconds=flush_seconds)
        self.recorders = [self]
        return self.recorders

    def _attrs(self) -> dict:
        s = self.script
        return {"script": str(s.path), "script_source": s.source, "title": s.title,
                "parameters": to_json(self.params), "defaults": to_json(s.parameters)}

    def record(self, domain) -> None:
        """The recorder analyses call: write the committed step, then honour a pending stop."""
        self.writer.record(domain)
        self._signals.check()

    @contextlib.contextmanager
    def stage(self, name: str, analysis=None, **settings):
        """An analysis stage named `name`; `analysis` (and `settings`) are described in the
        file's ``/stages``. Yields the progress callback ``progress(fraction)``."""
        if self.writer is None:
            raise ModelError(f"stage {name!r}: call session.start(model, recorders) first")
        self.writer.begin_stage(name, {**(describe(analysis) if analysis is not None
                                          else {}), **settings})
        self._stage, rows = name, self.writer.rows
        if self._progress is not None:
            self._progress.start(name)

        def progress(fraction: float) -> None:
            if self._progress is not None:
                self._progress.update(fraction)
            self._signals.check()

        try:
            yield progress
            self.writer.end_stage()
            if self.writer.rows == rows and analysis is not None:
                log.warning("stage %r recorded no steps; give recorders=session.recorders "
                            "to its analysis", name)
        finally:
            if self._progress is not None:
                self._progress.finish()
        self._signals.check()

    def where(self) -> str:
        """Where the run is: the last recorded time and stage."""
        if self.writer is None or self.writer.rows == 0:
            return "before the first step"
        stage = f" in stage {self._stage!r}" if self._stage else ""
        return f"at time {self.writer.last_time:g}{stage}, after {self.writer.rows} steps"

    def finish(self, status: str, message: str) -> None:
        """Close the results file with `status` and the run's warnings. A script that ends
        before `start` leaves no file unless it completed (then a file without steps)."""
        if self.writer is None:
            if status != "complete":
                return
            log.warning("script %s never called session.start: nothing was recorded",
                        self.script.path.name)
            self.writer = ResultsWriter(self.path, None, units=self.units, attrs=self._attrs())
        for text in self.warnings:
            if text not in self.writer.warnings:
                self.writer.warnings.append(text)
        self.writer.close(status, message)

    @property
    def saved_path(self) -> Path | None:
        """Where the run left its results file (None: nowhere; see `finish`)."""
        return self.writer.saved_path if self.writer is not None else None


@dataclass
class RunResult:
    """How a run ended: results file `path`, status, message, recorded steps, the exception
    (for a failed run), whether a file was written (`saved`; not when the run recorded nothing
    and did not complete: an earlier file is then left as it was) and the warnings. `path` is
    ``<out>.part`` when a run that did not complete kept its steps beside a complete ``<out>``."""

    path: Path
    status: str
    message: str
    rows: int
    exception: BaseException | None = None
    saved: bool = True
    warnings: tuple[str, ...] = ()
    threads: tuple = ()  # non-daemon threads the script started and left running


def run_script(script, out=None, params: dict | None = None, *, progress=None,
               handle_signals: bool | None = None, opensees: bool = False) -> RunResult:
    """Run the input script `script` (a path or a `Script`) with parameter overrides `params`
    (Python values), writing the results file `out` (default: the script's name with .h5, in
    the current folder). `handle_signals` (default: in the main thread) installs the SIGINT /
    SIGTERM handling of the module docstring for the duration of the run. Raises
    `fem.results.lock.ResultsFileLocked` at once if another process writes `out`.
    `opensees`: run `script` as an openseespy script (`load_script`)."""
    s = script if isinstance(script, Script) else load_script(script, opensees)
    values = s.resolve(params or {})
    if out is not None and not str(out).strip():
        raise ScriptError("results file '': give a file name (--out)")
    path = Path(out) if out is not None else Path.cwd() / f"{s.path.stem}.h5"
    if not path.parent.is_dir():
        raise ScriptError(f"results file {path}: folder {path.parent} does not exist")
    try:
        target = target_path(path)
    except ResultsPathError as exc:
        raise ScriptError(str(exc)) from None
    if target.resolve() == s.path.resolve():
        raise ScriptError(f"results file {path} is the script itself: give another name "
                          "(--out)")
    path = path.absolute()  # the script may change the working folder
    if handle_signals is None:
        handle_signals = threading.current_thread() is threading.main_thread()
    threads = set(threading.enumerate())
    with lock.held(path), _Signals(handle_signals) as signals, _Warnings() as caught:
        session = Session(s, values, path, progress, signals)
        session.warnings = caught.messages
        status, message, error = "complete", "", None
        try:
            with _script_context(s.path):
                s.module.run(session, **values)
            signals.check()
        except KeyboardInterrupt as exc:
            signals.closing = True
            status = "interrupted"
            message = f"{str(exc) or 'interrupted (KeyboardInterrupt)'} {session.where()}"
        except (AnalysisError, ResultsWriteError) as exc:
            signals.closing = True
            status, message, error = "failed", str(exc), exc
        except ProcessExit as exc:
            signals.closing = True
            status, error = "failed", exc
            message = (f"the script called os._exit({exc.code!r}){_line_in(exc, s.path)}, "
                       "which would end fem without closing the results file; end run() "
                       "with return instead")
        except SystemExit as exc:  # sys.exit() in the script
            signals.closing = True
            if exc.code not in (None, 0):
                status, error = "failed", exc
                message = f"the script exited with sys.exit({exc.code!r}){_line_in(exc, s.path)}"
        except Exception as exc:
            signals.closing = True
            status, error = "failed", exc
            message = f"{type(exc).__name__}: {exc}{_line_in(exc, s.path)}"
        signals.closing = True
        try:
            session.finish(status, message)
        except OSError as exc:
            raise ScriptError(str(exc)) from exc
        if session.writer is not None:
            status, message = session.writer.status, session.writer.message or message
    strays = tuple(t for t in threading.enumerate()
                   if t not in threads and t.is_alive() and not t.daemon)
    if strays:
        log.warning("script %s left %d thread(s) running (%s)", s.path.name, len(strays),
                    ", ".join(t.name for t in strays))
    rows = session.writer.rows_saved if session.writer is not None else 0
    saved = session.saved_path
    if saved is not None and out is not None and not Path(out).is_absolute():
        saved = Path(os.path.relpath(saved))  # as it was given
    return RunResult(saved or Path(out or path), status, message, rows, error,
                     saved is not None, tuple(caught.messages), strays)
