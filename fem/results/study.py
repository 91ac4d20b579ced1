"""Study files (`fem study`): one HDF5 file per study, every variant's run in its own group.

Layout (the contract is docs/results.md, "Study files"): root attributes ``format =
"fem-study"``, ``format_version``, the script and the study's settings; ``/variants/<name>``
holds the complete layout of a ``fem run`` results file (its root attributes on the group);
``/summary`` is a table with one row per variant (parameters, status, chosen peaks, run time).
Only the study's client process writes the file (`StudyWriter`: under its lock, into
``<file>.part``, renamed onto ``<file>`` at the end, as a run file), opening it for each
finished variant and closing it again, so the file is consistent whenever the client is
stopped.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import shutil
import signal
import socket
import threading
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

import h5py
import numpy as np

from fem._version import __version__
from fem.results import lock
from fem.results.format import LIBVER, STUDY_FORMAT
from fem.results.reader import Peak, Results, ResultsFileError, _text, process_alive
from fem.results.writer import (
    RESERVE_MARGIN,
    ResultsWriteError,
    put_in_place,
    reserve,
    temporary_path,
)

STUDY_FORMAT_VERSION = 1


def is_study_file(path) -> bool:
    """Whether `path` is a study file (False for anything else, including unreadable files)."""
    try:
        if not h5py.is_hdf5(path):
            return False
        with h5py.File(path, "r") as f:
            return _text(f.attrs.get("format", "")) == STUDY_FORMAT
    except (OSError, ValueError):
        return False


@dataclass
class Row:
    """One variant in the summary: its overrides, status, chosen values (None: no value), run
    time (s; NaN until it ran) and message (the error of a failed variant)."""

    variant: str
    parameters: dict
    status: str = "pending"
    values: dict = field(default_factory=dict)
    runtime_s: float = math.nan
    message: str = ""


# ---------------------------------------------------------------------- writing
class StudyWriteError(ResultsWriteError):
    """The study file cannot grow (disk full, file-size limit): the study must stop."""


class StudyWriter:
    """Writes a study file as `ResultsWriter` writes a run file: it holds the lock
    ``<file>.lock`` for its whole life, writes ``<file>.part`` and, when it closes, renames that
    onto ``<file>`` - unless the study did not complete and ``<file>`` holds a complete run or
    study, which is never replaced by a lesser one (the ``.part`` is then kept). To resume, it
    continues the ``.part`` of an earlier study of the same script that did not finish (one
    killed, or kept beside a complete file), else a copy of ``<file>``.

    Each stored variant reserves its space first (`fem.results.writer.reserve`), so a full
    disk stops the study with `StudyWriteError` while the file still closes cleanly with every
    variant stored before; its summary row is written in place (``/summary`` is rewritten
    whole only when a new summary column appears), so the file grows linearly with the
    variants."""

    def __init__(self, path, attrs: dict, resume: bool = False):
        self.path = Path(path)
        self.temp_path = temporary_path(self.path)
        self.saved_path: Path | None = None  # where the file is once closed (None: removed)
        if not self.path.parent.is_dir():
            raise ResultsFileError(f"study file {self.path}: folder {self.path.parent} does "
                                   "not exist")
        self._lock = lock.acquire(self.path)
        try:
            mode = self._prepare(attrs.get("script_source", ""), resume)
            with self._file(mode) as f:
                if mode == "w":
                    f.attrs.update({"format": STUDY_FORMAT,
                                    "format_version": STUDY_FORMAT_VERSION,
                                    "start_time": _now()})
                    f.create_group("variants", track_order=True)
                f.attrs.update({**attrs, "fem_version": __version__, "status": "running",
                                "message": "", "pid": os.getpid(),
                                "host": socket.gethostname()})
        except BaseException:
            lock.release(self._lock)
            raise
        self._index: dict[str, int] = {}
        self._layout: _Layout | None = None  # the columns of /summary
        self.stored_count = 0
        self._closed = False

    def _prepare(self, source: str, resume: bool) -> str:
        """Where the study starts: "w" (a new ``.part``) or "a" (continue the ``.part``, made
        from ``<file>`` if need be)."""
        part, target = self.temp_path, self.path
        if part.exists() and not resume:
            if is_study_file(part):
                raise ResultsFileError(
                    f"{part} holds the variants of an earlier study into {target.name} that did "
                    f"not finish ({_holding(part)}): continue it with --resume, or delete "
                    f"{part.name}")
            if h5py.is_hdf5(part):
                raise ResultsFileError(f"{part} holds the steps of an earlier run into "
                                       f"{target.name} that did not finish: open it, or delete "
                                       "it")
            return "w"  # not HDF5: nothing anyone could read
        if not resume:
            return "w"
        for source_file in (part, target):
            if not source_file.exists():
                continue
            if not is_study_file(source_file):
                raise ResultsFileError(f"{source_file}: --resume needs a study file, and this "
                                       "is not one")
            with h5py.File(source_file, "r") as f:
                old = _text(f.attrs.get("script_source", ""))
            if old != source:
                raise ResultsFileError(f"{source_file}: the script changed since this study "
                                       "was run; run it without --resume (or use another --out)")
            if source_file == target:
                shutil.copyfile(target, part)
            return "a"
        return "w"

    @contextlib.contextmanager
    def _file(self, mode="a"):
        """The ``.part`` open in `mode`; Ctrl-C and SIGTERM wait until it is closed again."""
        held = {signal.SIGINT, signal.SIGTERM}
        main = threading.current_thread() is threading.main_thread()
        if main:
            signal.pthread_sigmask(signal.SIG_BLOCK, held)
        try:
            try:
                f = h5py.File(self.temp_path, mode, libver=LIBVER, track_order=True)
            except OSError as exc:
                raise OSError(f"cannot {'read' if mode == 'r' else 'write'} study file "
                              f"{self.temp_path}: {exc}") from None
            with f:
                yield f
        finally:
            if main:
                signal.pthread_sigmask(signal.SIG_UNBLOCK, held)

    def _room(self, f, need: int) -> None:
        """Reserve `need` bytes (and a margin for closing) or raise `StudyWriteError`."""
        try:
            reserve(f, need + RESERVE_MARGIN)
        except ResultsWriteError as exc:
            raise StudyWriteError(f"cannot write study file {self.temp_path}: {exc}") from None

    def stored(self, name: str) -> tuple[str, str] | None:
        """(status, parameters JSON) of the run stored for variant `name`, or None."""
        with self._file("r") as f:
            g = f.get(f"variants/{name}")
            if g is None or "status" not in g:
                return None
            return _text(g["status"][()]), _text(g.attrs.get("parameters", ""))

    def begin(self, rows: list[Row]) -> None:
        """Write the summary of every variant of the study (`rows`: in its order), the ones
        already done and the pending ones; `store` then updates them in place."""
        self._index = {r.variant: i for i, r in enumerate(rows)}
        with self._file() as f:
            self.stored_count = sum(r.variant in f["variants"] for r in rows)
            self._room(f, len(rows) * 256)
            self._layout = _write_summary(f, rows)

    def store(self, name: str, data: bytes | None, attrs: dict, row: Row,
              rows: list[Row]) -> None:
        """Store variant `name` (the bytes of its results file, None if it has none) with
        `attrs` set on its group, and its summary `row` (`rows`: all of them, written whole
        when `row` brings a new summary column). On `StudyWriteError` nothing of it is
        stored."""
        with self._file() as f:
            self._room(f, 2 * len(data or b"") + 4096)
            variants = f["variants"]
            existed = name in variants
            if existed:
                del variants[name]
            if data is not None:
                with h5py.File(io.BytesIO(data), "r") as src:
                    src.copy(src, variants, name=name)  # the whole file, attributes and all
                variants[name].attrs.update(attrs)
            self.stored_count += (data is not None) - existed
            if self._layout is None or not set(row.values) <= set(self._layout.values):
                self._layout = _write_summary(f, rows)
            else:
                f["summary"][self._index[name]] = _table([row], self._layout)[0]

    def close(self, status: str, message: str, rows: list[Row]) -> None:
        """Write the final summary and `status`, and put the file in place (class
        docstring); `saved_path` says where it is. Unlock. (Once: later calls do nothing.)"""
        if self._closed:
            return
        self._closed = True
        try:
            with contextlib.suppress(StudyWriteError):
                with self._file() as f:
                    self._room(f, len(rows) * 256)
                    _write_summary(f, rows)
            with self._file() as f:
                f.attrs.update({"status": status, "message": message, "end_time": _now()})
            if self.stored_count == 0 and status != "complete":
                self.temp_path.unlink(missing_ok=True)  # nothing better than what is there
                return
            self.saved_path = put_in_place(self.temp_path, self.path, status == "complete")
        finally:
            lock.release(self._lock)


def _holding(path: Path) -> str:
    """How many variants the study file `path` holds, for a message."""
    try:
        with h5py.File(path, "r") as f:
            return f"{len(f.get('variants', {}))} variants stored, status " \
                   f"{_text(f.attrs.get('status', '?'))}"
    except OSError:
        return "unreadable"


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


@dataclass
class _Layout:
    """The columns of a ``/summary`` table: its dtype, (parameter, column) pairs, and the
    value columns."""

    dtype: np.dtype
    params: list[tuple[str, str]]
    values: list[str]


def _layout(rows: list[Row]) -> _Layout:
    """The ``/summary`` columns of `rows`: variant, status, parameters (JSON), one column per
    parameter (float64 when every value is a number, else text), runtime_s, one float64 column
    per chosen value (NaN: none), message."""
    params = list(dict.fromkeys(k for r in rows for k in r.parameters))
    values = list(dict.fromkeys(k for r in rows for k in r.values))
    fixed = {"variant", "status", "parameters", "runtime_s", "message", *values}
    text = h5py.string_dtype()
    numeric = {p: all(_is_number(r.parameters.get(p, math.nan)) for r in rows) for p in params}
    pairs = [(p, p if p not in fixed else f"parameter_{p}") for p in params]
    columns = [("variant", text), ("status", text), ("parameters", text)]
    columns += [(c, np.float64 if numeric[p] else text) for p, c in pairs]
    columns += [("runtime_s", np.float64)] + [(v, np.float64) for v in values]
    columns += [("message", text)]
    return _Layout(np.dtype(columns), pairs, values)


def _table(rows: list[Row], layout: _Layout) -> np.ndarray:
    """`rows` as a ``/summary`` table of `layout`."""
    table = np.zeros(len(rows), dtype=layout.dtype)
    for i, r in enumerate(rows):
        table[i]["variant"], table[i]["status"] = r.variant, r.status
        table[i]["parameters"] = json.dumps(r.parameters)
        for p, col in layout.params:
            v = r.parameters.get(p)
            table[i][col] = (float(v) if v is not None else math.nan) \
                if layout.dtype[col] == np.float64 else (v if isinstance(v, str)
                                                         else json.dumps(v))
        table[i]["runtime_s"] = r.runtime_s
        for v in layout.values:
            x = r.values.get(v)
            table[i][v] = math.nan if x is None else x
        table[i]["message"] = r.message
    return table


def _write_summary(f, rows: list[Row]) -> _Layout:
    """(Re)write the whole ``/summary`` table of `rows`; returns its layout."""
    layout = _layout(rows)
    if "summary" in f:
        del f["summary"]
    d = f.create_dataset("summary", data=_table(rows, layout))
    d.attrs["parameter_columns"] = json.dumps([c for _, c in layout.params])
    d.attrs["value_columns"] = json.dumps(layout.values)
    return layout


# ---------------------------------------------------------------------- reading
def read_rows(f) -> list[Row]:
    """The summary rows of the open study file `f` (h5py), which has a ``/summary``; raises
    ValueError (or KeyError, IndexError, TypeError) when it is not a table of variants."""
    d = f["summary"]
    missing = {"variant", "parameters", "status", "runtime_s", "message"} - set(
        d.dtype.names or ())
    if missing:
        raise ValueError(f"no column {', '.join(sorted(missing))}")
    values = json.loads(_text(d.attrs.get("value_columns", "[]")))
    table = d[()]

    def number(x):
        return None if math.isnan(x) else float(x)

    return [Row(_text(r["variant"]), json.loads(_text(r["parameters"])), _text(r["status"]),
                {v: number(r[v]) for v in values}, float(r["runtime_s"]), _text(r["message"]))
            for r in table]


class StudyResults:
    """A study file, read-only: `rows` (the summary), `variant(name)` (a `Results` of one
    variant's run); `summary`, `peaks`, `responses` and `series` so that ``fem info``,
    ``fem peaks`` and ``fem plot`` work on it, naming a variant's response
    ``<variant>/<name>``."""

    def __init__(self, path):
        self.path = Path(path)
        try:
            with h5py.File(self.path, "r") as f:
                self.attrs = {k: (_text(v) if isinstance(v, (bytes, str)) else v)
                              for k, v in f.attrs.items()}
                if not isinstance(f.get("summary"), h5py.Dataset):
                    raise ResultsFileError(f"{self.path}: damaged study file (no /summary)")
                try:
                    self.rows = read_rows(f)
                except (KeyError, IndexError, ValueError, TypeError) as exc:
                    raise ResultsFileError(
                        f"{self.path}: damaged study file (its /summary cannot be read: "
                        f"{type(exc).__name__}: {exc})") from None
                stored = set(f["variants"]) if "variants" in f else set()
                self.names = [r.variant for r in self.rows if r.variant in stored]
        except OSError as exc:
            raise ResultsFileError(f"{self.path}: damaged or truncated study file, cannot "
                                   f"read it ({' '.join(str(exc).split())})") from None
        if int(self.attrs.get("format_version", -1)) > STUDY_FORMAT_VERSION:
            raise ResultsFileError(f"{self.path}: study format version "
                                   f"{self.attrs['format_version']} is newer than this fem "
                                   f"reads ({STUDY_FORMAT_VERSION}); update fem")

    def __enter__(self) -> StudyResults:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:  # every read opens and closes the file itself
        pass

    @property
    def status(self) -> str:
        return self.attrs.get("status", "")

    @property
    def message(self) -> str:
        return self.attrs.get("message", "")

    truncated = False  # (each store closes the file whole)

    @property
    def complete(self) -> bool:
        return self.incomplete_reason() is None

    def incomplete_reason(self) -> str | None:
        """Why the study is not complete (None when it is), as `Results.incomplete_reason`."""
        if self.status == "complete":
            return None
        done = sum(r.status == "complete" for r in self.rows)
        return (f"status {self.status!r}{self._writer_state()} ({done} of {len(self.rows)} "
                "variants complete)")

    def writer_alive(self) -> bool | None:
        """Whether the client of a ``running`` study still runs (None: unknown, e.g. another
        host), as `Results.writer_alive`."""
        return process_alive(self.attrs)

    def _writer_state(self) -> str:
        if self.status != "running":
            return ""
        pid = self.attrs.get("pid")
        return {True: f" (its client, process {pid}, is still running it)",
                False: f" (killed: its client, process {pid}, is gone; the file holds the "
                       "variants stored before, and --resume continues it)",
                None: f" (run on {self.attrs.get('host')}, or killed)"}[self.writer_alive()]

    @property
    def parameters(self) -> dict:
        """The parameters every variant shares (the ones not varied)."""
        return json.loads(self.attrs.get("fixed", "{}"))

    def variant(self, name: str) -> Results:
        """The run of variant `name` (close it after use)."""
        if name not in self.names:
            raise ResultsFileError(f"{self.path}: no stored variant {name!r} (it has "
                                   f"{', '.join(self.names) or 'none'})")
        return Results(self.path, f"variants/{name}")

    @property
    def responses(self) -> dict[str, str]:
        out = {}
        for name in self.names:
            with self.variant(name) as res:
                out.update({f"{name}/{n}": u for n, u in res.responses.items()})
        return out

    def peaks(self) -> dict[str, Peak]:
        """Peak of every named response of every stored variant, as ``<variant>/<name>``."""
        out = {}
        for name in self.names:
            with self.variant(name) as res:
                out.update({f"{name}/{n}": p for n, p in res.peaks().items()})
        return out

    def series(self, spec: str):
        """``<variant>/<series>``: a series of one variant's run (see `Results.series`)."""
        name, sep, rest = spec.partition("/")
        if not sep:
            raise ResultsFileError(f"series {spec!r}: in a study file name it "
                                   "<variant>/<response> (variants: "
                                   f"{', '.join(self.names) or 'none'})")
        with self.variant(name) as res:
            return res.series(rest)

    def _not_a_run(self, *args, **kwargs):
        raise ResultsFileError(f"{self.path}: a study file holds one run per variant; read one "
                               "with fem.results.open(path).variant(name)")

    steps = stages = _not_a_run

    def summary(self) -> str:
        """What the file holds, as `fem info` prints it: the study, then one line per
        variant."""
        a = self.attrs
        done = sum(r.status == "complete" for r in self.rows)
        failed = sum(r.status == "failed" for r in self.rows)
        lines = [f"{self.path}: fem study (format {a.get('format_version')}), written by fem "
                 f"{a.get('fem_version', '?')}",
                 f"  status:     {self.status}{self._writer_state()}"]
        if self.message:
            lines.append(f"  message:    {self.message}")
        lines += [f"  script:     {a.get('script', '')}" + (f" (preset {a['preset']})"
                                                           if a.get("preset") else ""),
                  f"  fixed:      {a.get('fixed', '{}')}",
                  f"  run:        {a.get('start_time', '?')} to {a.get('end_time', '?')}",
                  f"  variants:   {len(self.rows)} ({done} complete, {failed} failed); "
                  "each in /variants/<name>, `fem info` of one: fem.results.open(path)"
                  ".variant(name).summary()"]
        width = max((len(r.variant) for r in self.rows), default=0)
        for r in self.rows:
            params = ", ".join(f"{k}={v!r}" for k, v in r.parameters.items())
            time = "" if math.isnan(r.runtime_s) else f" in {r.runtime_s:.1f} s"
            lines.append(f"    {r.variant:<{width}}  {r.status}{time}: {params}"
                         + (f"; {r.message}" if r.message else ""))
        return "\n".join(lines)
