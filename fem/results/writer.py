"""Streaming an analysis into an HDF5 results file, as it runs (layout: docs/results.md).

The file is written in HDF5's single-writer/multiple-reader (SWMR) mode. Every dataset is
created before the first step (SWMR allows no new objects afterwards); rows are buffered in
bounded numpy buffers and appended to resizable, chunked, compressed datasets; the file is
flushed and fsync'ed every `flush_every` rows or `flush_seconds` seconds. So memory does not
grow with the number of steps, another process can read the file while it is written, and after
a crash (SIGKILL, power cut) the file opens (``h5py.File(path, "r", swmr=True)``) and holds every
row up to the last flush.

The live status is the scalar dataset ``/status`` (with ``/message``), updated in place; when
the writer closes, it reopens the file outside SWMR mode and also writes them as the root
attributes ``status`` and ``message`` (if another process holds the file open then, the
datasets alone carry them, and a warning is logged).

Safe replacement: the writer holds the lock ``<file>.lock`` (`fem.results.lock`) for its whole
life, writes the sibling ``<file>.part`` and, when it closes, renames that onto ``<file>``
(atomically), so an existing file is never touched before the new run has something to put in
its place; a run that ends not complete without a single recorded step removes its ``.part``
and leaves ``<file>`` as it was, and one that ends not complete with steps keeps them in
``<file>.part`` when ``<file>`` holds a complete run (a complete run is never replaced by a
lesser one). Running out of space: before every write the writer reserves the file space it
can need (`os.posix_fallocate`, with a margin for closing), so a full disk or a file-size limit
stops it with `ResultsWriteError` while HDF5 can still close the file cleanly, as ``failed``,
holding every step written before.
"""

from __future__ import annotations

import errno
import itertools
import json
import logging
import math
import os
import socket
import stat
import time as _time
import zlib
from datetime import UTC, datetime
from pathlib import Path

import h5py
import numpy as np

from fem._version import __version__
from fem.constraints import EqualDOF, RigidBeam, RigidDiaphragm
from fem.errors import AnalysisError, FEMError, ModelError
from fem.expressions import BulkResponses, Channel, Expression
from fem.recorders import ElementRecorder, NodeRecorder, Recorder
from fem.responses import StateView, check_name
from fem.results import lock
from fem.results.format import FORMAT, FORMAT_VERSION, LIBVER, STATUSES, STUDY_FORMAT
from fem.results.reader import Results, ResultsFileError, _text

log = logging.getLogger(__name__)

STATUS_BYTES, MESSAGE_BYTES = 16, 4096
STAGE_NAME_BYTES, SETTINGS_BYTES = 64, 16384
BUFFER_BYTES = 4 << 20  # largest buffer of one table (all its datasets)
# Filters, chosen by measurement (the paper's building, 8000 steps, 39 datasets, 10 MB raw):
# gzip 4 + shuffle on everything cost 0.24 s of CPU (30 us a step) for a file of 6.1 MB; the
# float values of responses and recorders compress only to 0.5-0.9 of their size (a third of
# that CPU for gzip 1), while times, step counters and flags compress a hundredfold for next to
# nothing. So the float values are stored unfiltered (`_Table`'s `plain` columns) and the rest
# with gzip 1 + shuffle: 0.03 s, 10 MB. ``ResultsWriter(compress_values=True)`` compresses the
# values too.
COMPRESSION = {"compression": "gzip", "compression_opts": 1, "shuffle": True}
RESERVE_MARGIN = 32 << 10  # file space kept free beyond each flush, for closing cleanly
_NO_SPACE = (errno.ENOSPC, errno.EFBIG, errno.EDQUOT)


class ResultsWriteError(FEMError):
    """The results file cannot grow (disk full, file-size limit): the run must stop."""


class ResultsPathError(FEMError):
    """A results file cannot be written at this path (empty, a device, a FIFO, a folder)."""


def temporary_path(path) -> Path:
    """The sibling file a run writes before it is renamed onto `path`."""
    path = Path(path)
    return path.with_name(path.name + ".part")


def target_path(path) -> Path:
    """The file a run writing results to `path` replaces: `path` itself, or for a symbolic link
    the file it points to (the run writes through the link, which stays). Raises
    `ResultsPathError` for an empty path and for one that exists and is not a regular file
    (a device, FIFO, socket or folder), which renaming the finished run onto would destroy."""
    if not str(path).strip():
        raise ResultsPathError("results file '': give a file name")
    given = Path(path)
    target = Path(os.path.realpath(given)) if given.is_symlink() else given
    if target.name in ("", ".", ".."):
        raise ResultsPathError(f"results file {given}: give a file name, not a folder")
    try:
        mode = os.stat(target).st_mode
    except FileNotFoundError:
        return target
    except OSError as exc:
        raise ResultsPathError(f"results file {given}: cannot check it ({exc.strerror})") \
            from None
    if not stat.S_ISREG(mode):
        kind = ("a folder" if stat.S_ISDIR(mode) else "a device" if stat.S_ISCHR(mode)
                or stat.S_ISBLK(mode) else "a FIFO (named pipe)" if stat.S_ISFIFO(mode)
                else "a socket" if stat.S_ISSOCK(mode) else "not a regular file")
        via = f" (a link to {target})" if target != given else ""
        raise ResultsPathError(f"results file {given}{via} is {kind}: a run replaces its "
                               "results file, so give a regular file or a new name")
    return target


def keep_aside(part: Path) -> Path | None:
    """Rename the unfinished results file `part` (``<file>.part``, left by a killed, failed or
    interrupted run) to the first free ``<file>.N.part``, so a new run does not overwrite its
    steps; returns the new path (None if there was nothing to keep)."""
    if not part.is_file() and not part.is_symlink():
        return None
    base = part.name[: -len(".part")]
    for n in itertools.count(1):
        kept = part.with_name(f"{base}.{n}.part")
        if not kept.exists() and not kept.is_symlink():
            os.rename(part, kept)
            return kept
    return None  # pragma: no cover


def to_json(value) -> str:
    """JSON of `value`; numpy values as numbers or lists, anything else as its repr."""
    def default(x):
        if isinstance(x, np.generic):
            return x.item()
        if isinstance(x, np.ndarray):
            return x.tolist()
        if isinstance(x, (set, frozenset, tuple)):
            return list(x)
        return repr(x)
    return json.dumps(value, default=default, allow_nan=True)


# references and running state, not settings
_SKIP = {"model", "domain", "recorders", "label", "iterations", "norms", "step", "substeps"}
_PACKAGES = ("fem", "integrators", "elements", "materials", "models")


def describe(obj, depth: int = 0):
    """Settings of an analysis object as a JSON-able dict: its type, public scalar attributes
    and, nested, those of the framework objects it holds (integrator, algorithm, test ...).
    An object with a ``settings()`` method describes itself."""
    if hasattr(obj, "settings") and callable(obj.settings):
        return {"type": type(obj).__name__, **obj.settings()}
    out = {"type": type(obj).__name__}
    for key, value in vars(obj).items() if hasattr(obj, "__dict__") else ():
        if key.startswith("_") or key in _SKIP:
            continue
        if value is None or isinstance(value, (bool, int, float, str)):
            out[key] = value
        elif isinstance(value, np.generic):
            out[key] = value.item()
        elif isinstance(value, np.ndarray):
            out[key] = value.tolist() if value.size <= 64 else {
                "shape": list(value.shape), "min": float(np.min(value)),
                "max": float(np.max(value))}
        elif isinstance(value, (list, tuple)) and len(value) <= 64 and all(
                isinstance(v, (bool, int, float, str)) for v in value):
            out[key] = list(value)
        elif (depth < 3 and hasattr(value, "__dict__")
              and type(value).__module__.split(".")[0] in _PACKAGES):
            out[key] = describe(value, depth + 1)
    return out


def strings(items) -> np.ndarray:
    """A sequence of str as an array h5py stores as UTF-8 strings."""
    return np.array([str(x) for x in items], dtype=h5py.string_dtype())


def _count(value) -> int:
    """A per-step count from ``domain.step_info``; -1 when the driver does not report it."""
    return -1 if value is None else int(value)


def fixed_bytes(text: str, size: int) -> np.bytes_:
    """`text` as UTF-8 of at most `size` bytes (cut at a character boundary)."""
    data = text.encode("utf-8")[:size]
    return np.bytes_(data.decode("utf-8", errors="ignore").encode("utf-8"))


class _Table:
    """Datasets that grow together by rows, filled through one bounded buffer.

    `append` fills every buffer at the same row and then commits the row by one counter
    increment, so an interruption midway leaves no partial row; `write_out` can be repeated
    after an interruption with the same result. The buffer and a chunk hold the rows of one
    flush (`rows_per_flush`, fewer if that would take more than `BUFFER_BYTES`), so chunks
    are written whole, once: a compressed chunk rewritten with more rows moves to new file
    space, the old space is not reused, and chunks spanning flushes would bloat the file. (A
    flush triggered by time rather than by rows still writes a partial chunk.)
    """

    def __init__(self, group, columns: dict, rows_per_flush: int, reserve=None, *,
                 scratch=None, in_place=(), derive=None, plain=(), packed=False):
        self.reserve = reserve  # called with the bytes a write-out needs, before it
        self.datasets, self.buffers = {}, {}
        scratch = scratch or {}  # name -> (shape, dtype): buffered per row, not stored
        row_bytes = sum(max(1, int(np.prod(s))) * np.dtype(t).itemsize
                        for s, t, *_ in (*columns.values(), *scratch.values()))
        capacity = int(np.clip(BUFFER_BYTES // max(row_bytes, 1), 1, rows_per_flush))
        for name, (shape, dtype) in scratch.items():
            self.buffers[name] = np.zeros((capacity, *shape), dtype)
        # columns `in_place` are not given to `append`: filled before it (`next_row`) or at
        # write-out, by derive(buffers, rows); columns `plain` are stored without a filter
        self.direct = [name for name in (*columns, *scratch) if name not in in_place]
        self.derive = derive
        for name, (shape, dtype, attrs) in columns.items():
            dtype = np.dtype(dtype)
            one = max(1, int(np.prod(shape))) * dtype.itemsize
            chunk = int(min(capacity, max(BUFFER_BYTES // one, 1)))
            filters = {} if name in plain else COMPRESSION
            ds = group.create_dataset(name, shape=(0, *shape), maxshape=(None, *shape),
                                      chunks=(chunk, *shape), dtype=dtype, **filters)
            for k, v in (attrs or {}).items():
                ds.attrs[k] = v
            self.datasets[name] = _Rows(ds, chunk)
            self.buffers[name] = np.zeros((capacity, *shape), dtype)
        self._direct = [self.buffers[name] for name in self.direct]  # their own (a table whose
        # buffers `ResultsWriter._share_rows` swaps is filled without `append_row` meanwhile)
        self.capacity, self.n, self.written = capacity, 0, 0
        # `packed`: a row is one tuple of every column's value (numbers), put at `tuples[n]`
        # before `append_row` and split into the columns at write-out: a step stores one
        # tuple, where numpy would convert it (1-2 us a step)
        self.tuples = [None] * capacity if packed else None

    @property
    def rows(self) -> int:
        return self.written + self.n

    @property
    def pending_bytes(self) -> int:
        """Uncompressed bytes of the buffered rows (a bound on what `write_out` writes)."""
        return sum(self.buffers[name][: self.n].nbytes for name in self.datasets)

    def next_row(self, name: str) -> np.ndarray:
        """The buffer row the next `append` commits, of column or scratch `name` (to fill in
        place before that `append`)."""
        return self.buffers[name][self.n]

    def append(self, values: dict) -> None:
        self.append_row(*(values[name] for name in self.direct))

    def append_row(self, *values) -> None:
        """`append` of the values of the columns not filled in place, in their order."""
        n = self.n
        for buffer, value in zip(self._direct, values, strict=True):
            buffer[n] = value
        self.n = n = n + 1
        if n == self.capacity:
            self.write_out()

    def write_out(self, reserve: bool = True) -> None:
        if not self.n:
            return
        if reserve and self.reserve is not None:
            self.reserve(self.pending_bytes)
        if self.tuples is not None:
            packed = np.array(self.tuples[: self.n], np.float64)
            for k, name in enumerate(self.datasets):
                self.buffers[name][: self.n] = packed[:, k]
        if self.derive is not None:
            self.derive(self.buffers, self.n)
        for name, rows in self.datasets.items():
            rows.write(self.written, self.buffers[name][: self.n])
        self.written, self.n = self.written + self.n, 0


class _Rows:
    """Writes blocks of rows into the chunked dataset `ds` (chunks of `chunk` rows), through
    h5py's low-level interface: whole chunks from a chunk boundary as they are stored
    (``H5Dwrite_chunk``: no filter pipeline; the filters of `COMPRESSION`, shuffle and deflate,
    applied here with zlib), the rest through HDF5's pipeline (a hyperslab). Measured on the
    paper's building, 40 datasets, 8 blocks of 1000 rows: 60-100 us a block unfiltered and
    130 us compressed through the pipeline, 15-20 and ~35 us written whole."""

    def __init__(self, ds, chunk: int):
        self.id, self.chunk = ds.id, int(chunk)
        plist = ds.id.get_create_plist()
        filters = [plist.get_filter(i) for i in range(plist.get_nfilters())]  # (id, flags,
        # values, name): none (level None), shuffle then deflate (the deflate level), or other
        # filters, which only HDF5 applies (level False: every row through the pipeline)
        if not filters:
            self.level = None
        elif [f[0] for f in filters] == [h5py.h5z.FILTER_SHUFFLE, h5py.h5z.FILTER_DEFLATE]:
            self.level = int(filters[1][2][0])
        else:
            self.level = False

    def write(self, start: int, rows: np.ndarray) -> None:
        """Grow the dataset to ``start + len(rows)`` rows and write `rows` (C-ordered, of its
        dtype) from row `start`."""
        n, chunk, dsid = len(rows), self.chunk, self.id
        dsid.set_extent((start + n, *rows.shape[1:]))
        done = n // chunk * chunk if self.level is not False and start % chunk == 0 else 0
        zeros = (0,) * (rows.ndim - 1)
        for a in range(0, done, chunk):
            dsid.write_direct_chunk((start + a, *zeros), self._encode(rows[a:a + chunk]))
        if done < n:
            space = dsid.get_space()
            space.select_hyperslab((start + done, *zeros), rows[done:].shape)
            dsid.write(h5py.h5s.create_simple(rows[done:].shape), space, rows[done:])

    def _encode(self, rows: np.ndarray):
        """A chunk as stored: the raw bytes, or shuffled (byte k of every value together, as
        HDF5's shuffle filter) and deflated (a zlib stream, as HDF5's deflate filter)."""
        if self.level is None:
            return rows
        size = rows.dtype.itemsize
        return zlib.compress(np.ascontiguousarray(rows.view(np.uint8).reshape(-1, size).T),
                             self.level)


def reserve(f, need: int) -> bool:
    """Reserve file space for writing `need` more bytes into the open h5py file `f`
    (`os.posix_fallocate` from its end), so that a full disk or a file-size limit is met here,
    while HDF5 can still close the file cleanly. Returns False when the platform or file system
    cannot reserve (then nothing is reserved, and callers stop asking); raises
    `ResultsWriteError` (saying which limit) when there is no room."""
    try:
        fd = f.id.get_vfd_handle()
        os.posix_fallocate(fd, 0, f.id.get_filesize() + need)
    except (AttributeError, ValueError, TypeError):  # no descriptor, no fallocate
        return False
    except OSError as exc:
        if exc.errno not in _NO_SPACE:
            return False
        raise ResultsWriteError({errno.EFBIG: "the file-size limit is reached"}.get(
            exc.errno, "no space left on the device")) from None
    return True


class ResultsWriter:
    """Write the steps of an analysis of `model` into the HDF5 file `path`.

    Use it as a recorder (``record(domain)`` after every committed step): it stores the time
    and step data, every named response of the model (``model.responses``) and the samples of
    `recorders`. `units` (e.g. ``"kN, mm, s"``) and `attrs` (name -> str, number or JSON-able
    value) become root attributes. As a context manager it closes with the status that the
    way the block ends implies (complete; failed on an exception; interrupted on
    KeyboardInterrupt). ``model=None`` writes a file without model, steps or recorders (for a
    run that failed before its analysis started). `compress_values`: gzip the float values of
    responses and recorders too (a smaller file for more CPU; `COMPRESSION`).
    """

    def __init__(self, path, model=None, recorders=(), *, units: str = "", attrs=None,
                 flush_every: int = 1000, flush_seconds: float = 5.0,
                 compress_values: bool = False):
        if int(flush_every) < 1 or not flush_seconds > 0:
            raise ValueError(f"flush_every must be >= 1 and flush_seconds > 0, got "
                             f"{flush_every!r}, {flush_seconds!r}")
        self.path = target_path(path)
        self.temp_path = temporary_path(self.path)
        self.model = model
        self.recorders = list(recorders)
        self.flush_every, self.flush_seconds = int(flush_every), float(flush_seconds)
        self.compress_values = bool(compress_values)  # see COMPRESSION
        self.responses = list(model.responses) if model is not None else []
        # expressions (fem.expressions) are evaluated per block at write-out; functions
        # per step
        self._bulk_responses = [r for r in self.responses if isinstance(r.function, Expression)]
        self._step_responses = [r for r in self.responses
                                if not isinstance(r.function, Expression)]
        self._bulk = None
        self._limited = [r for r in self._step_responses if r.limit is not None]
        self._check(model)
        self._node_plans: dict[str, BulkResponses] = {}  # node recorder -> its channels
        self._element_plans: dict[str, tuple] = {}  # element recorder -> `_element_plan`
        self._shared: dict[str, dict] = {}  # recorder -> its own buffers, while shared
        self._fast = None if not self._step_responses and all(  # (domain, `_fast_step`)
            rec.every == 1 and type(rec) in (NodeRecorder, ElementRecorder)
            for rec in self.recorders) else False  # False: never
        self._t0 = _time.monotonic()
        self._last_flush = self._t0
        self._rows_at_flush = 0
        self._stage = -1
        self._last_view = None
        self.last_time = math.nan
        self.status, self.message = "running", ""
        self.saved_path: Path | None = None  # where the file is once closed (None: removed)
        self.warnings: list[str] = []
        self._warned: set[str] = set()
        self._write_error: str | None = None
        self._reserve = True
        self._lock = lock.acquire(self.path)
        try:
            self._open(units, attrs or {})
        except BaseException:
            lock.release(self._lock)
            raise

    # ------------------------------------------------------------------ creation
    def _check(self, model) -> None:
        names = [r.name for r in self.recorders]
        for r in self.recorders:
            if not isinstance(r, Recorder):
                raise ModelError(f"recorders must be fem.recorders objects, got {r!r}")
            check_name(r.name, "recorder")
            if names.count(r.name) > 1:
                raise ModelError(f"two recorders are named {r.name!r}")
        if model is None:
            if self.recorders:
                raise ModelError("recorders need a model")
            return
        domain = self._domain = model.domain()
        for r in self.recorders:  # check nodes, elements and components before any file exists
            r.layouts(domain)
        view = StateView(domain)
        for response in self.responses:  # fails early, naming the response
            check_name(response.name, "response")
        self._bulk = self._bulk_plan(domain) if self._bulk_responses else None
        for response in self._step_responses:
            response.evaluate(view)

    def _bulk_plan(self, domain) -> BulkResponses:
        """The expression responses compiled for `domain`."""
        return BulkResponses(domain, [r.function for r in self._bulk_responses],
                             [r.name for r in self._bulk_responses])

    def _open(self, units: str, attrs: dict) -> None:
        kept = keep_aside(self.temp_path)  # we hold the lock: no live run writes it
        if kept is not None:
            self.warn(f"kept the unfinished results of an earlier run ({self.temp_path.name}) "
                      f"as {kept}")
        try:
            # no chunk cache: chunks are written whole, once; a cache (1 MB per dataset by
            # default) would only keep copies of written rows, memory growing with the run
            f = h5py.File(self.temp_path, "w", libver=LIBVER, track_order=True,
                          rdcc_nbytes=0)
        except OSError as exc:
            raise OSError(f"cannot create results file {self.temp_path}: {exc}") from None
        self._file = f
        try:
            self._create(f, units, attrs)
        except BaseException:
            f.close()
            self.temp_path.unlink(missing_ok=True)
            raise

    def _create(self, f, units: str, attrs: dict) -> None:
        root = {
            "format": FORMAT, "format_version": FORMAT_VERSION, "fem_version": __version__,
            "hdf5_version": h5py.version.hdf5_version, "units": units,
            "start_time": datetime.now(UTC).isoformat(timespec="seconds"),
            "host": socket.gethostname(), "pid": os.getpid(), "status": "running",
            "message": "",
        }
        for key, value in {**root, **attrs}.items():
            f.attrs[key] = value if isinstance(value, (str, int, float, np.number)) \
                else to_json(value)
        f.create_dataset("status", shape=(), dtype=f"S{STATUS_BYTES}")
        f.create_dataset("message", shape=(), dtype=f"S{MESSAGE_BYTES}")
        self._set_status("running", "")
        stages = f.create_group("stages")
        self._stages = _Table(stages, {
            "name": ((), f"S{STAGE_NAME_BYTES}", None),
            "settings": ((), f"S{SETTINGS_BYTES}", None),
            "first_row": ((), np.int64, None)}, 1, self._make_room)
        columns = {
            "time": ((), np.float64, None), "step": ((), np.int64, None),
            "stage": ((), np.int32, None), "iterations": ((), np.int32, None),
            "dt": ((), np.float64, None), "substeps": ((), np.int32, None),
            "retries": ((), np.int32, None)}
        # a step's seven values go into one tuple (counts and step numbers are exact in the
        # float64 it becomes), split into the typed columns at write-out
        self._main = _Table(f, columns, self.flush_every, self._make_room, in_place=columns,
                            packed=True)
        group = f.create_group("responses", track_order=True)
        bulk = [r.name for r in self._bulk_responses]
        self._response_table = _Table(group, {
            r.name: ((), np.float64, {"units": r.units, "description": r.description})
            for r in self.responses}, self.flush_every, self._make_room,
            scratch={"_raw": ((self._bulk.width if bulk else 0,), np.float64),
                     "_time": ((), np.float64), "_row": ((), np.int64)},
            in_place=(*bulk, "_raw"), derive=self._derive_responses,
            plain=() if self.compress_values else [r.name for r in self.responses])
        self._tables = {}
        recorders = f.create_group("recorders", track_order=True)
        for rec in self.recorders:
            layouts = rec.layouts(self._domain)
            g = recorders.create_group(rec.name, track_order=True)
            g.attrs["kind"] = rec.kind
            g.attrs["every"] = rec.every
            if rec.kind == "element":
                g.attrs["element_type"] = rec.bound_type
            columns = {"time": ((), np.float64, None), "row": ((), np.int64, None)}
            for q, lay in layouts.items():
                columns[q] = (lay.shape, lay.dtype, {
                    "tags": lay.tags, "components": strings(lay.components)})
            plain = () if self.compress_values else [
                q for q, lay in layouts.items() if lay.dtype.kind == "f"]
            bulk = {"in_place": tuple(layouts)}  # filled by _append_sample
            if isinstance(rec, NodeRecorder):  # nodal values: linear in the state, per block
                plan = self._node_plans[rec.name] = _node_plan(rec, layouts, self._domain)
                bulk = dict(scratch={"_raw": ((plan.width,), np.float64)},
                            in_place=(*layouts, "_raw"),
                            derive=lambda buffers, n, rec=rec: self._derive_nodal(rec, buffers,
                                                                                 n))
            self._tables[rec.name] = _Table(g, columns, -(-self.flush_every // rec.every),
                                            self._make_room, plain=plain, **bulk)
        if self.model is not None:
            write_model(f.create_group("model"), self.model)
        f.swmr_mode = True
        self.flush()

    # ------------------------------------------------------------------ writing
    @property
    def rows(self) -> int:
        """Committed steps recorded so far."""
        return self._main.rows

    @property
    def rows_saved(self) -> int:
        """Steps written into the file (all of them once it is closed, unless a write failed
        for lack of space)."""
        return min(self._main.written, self._response_table.written) if self.responses \
            else self._main.written

    def begin_stage(self, name: str, settings: dict | None = None) -> None:
        """Start a new analysis stage (``/stages``); recorders count steps from zero again."""
        self._require_open()
        self._stage += 1
        text = to_json(settings or {})
        if len(text.encode("utf-8")) > SETTINGS_BYTES:
            log.warning("stage %r: settings longer than %d bytes are cut", name, SETTINGS_BYTES)
        self._stages.append({"name": fixed_bytes(str(name), STAGE_NAME_BYTES),
                             "settings": fixed_bytes(text, SETTINGS_BYTES),
                             "first_row": self.rows})  # capacity 1: written at once
        for rec in self.recorders:
            rec.restart()
        self._drop_fast()

    def end_stage(self) -> None:
        """Give every recorder that skipped the stage's last step (``every`` > 1) that step."""
        self._require_open()
        self._drop_fast()
        view = self._last_view  # the state and time of the last recorded step
        if view is None or self.rows == 0:
            return
        for rec in self.recorders:
            if rec.skipped_last:
                self._append_sample(rec, view, self.rows - 1)
                rec.skipped_last = False

    def _append_sample(self, rec, view, row: int) -> None:
        """A row of recorder `rec`: its raw state (node recorders; values at write-out), the
        element group's arrays (element recorders) or its sample."""
        table = self._tables[rec.name]
        plan = self._node_plans.get(rec.name)
        if plan is not None:
            if plan.domain is not view.domain:  # refused if what it records changed
                plan = self._node_plans[rec.name] = _replan(
                    table, lambda: _node_plan(rec, rec.layouts(view.domain), view.domain))
            plan.capture(table.next_row("_raw"))
        elif type(rec) is ElementRecorder:
            domain, copies = self._element_plans.get(rec.name, (None, ()))
            if domain is not view.domain:
                domain, copies = self._element_plans[rec.name] = _element_plan(
                    rec, view.domain, table.buffers)
            n = table.n
            for buffer, read, arg, rows in copies:  # cast to the column's dtype here
                buffer[n] = read(arg) if rows is None else read(arg)[rows]
        else:
            for q, values in rec._sample(view).items():
                table.next_row(q)[...] = values
        table.append_row(view.time, row)

    def _derive_nodal(self, rec, buffers: dict, n: int) -> None:
        if n:
            values = self._node_plans[rec.name].evaluate(buffers["_raw"][:n])
            start = 0
            for q, lay in rec.layouts(self._node_plans[rec.name].domain).items():
                size = lay.shape[0] * lay.shape[1]
                buffers[q][:n] = values[:, start:start + size].reshape(n, *lay.shape)
                start += size

    def record(self, domain) -> None:
        """Append the committed state of `domain` (call after every committed step)."""
        fast = self._fast
        if fast and fast[0] is domain:
            fast[1](domain)
            return
        self._require_open()
        if self._stage < 0:
            self.begin_stage("analysis")
        view = StateView(domain)
        info, time = view.step_info, view.time
        row = self._record_rows(view)
        main = self._main
        dt, step = info.get("dt"), info.get("step")
        main.tuples[main.n] = (
            time, row + 1 if step is None else step, self._stage, _count(info.get("iterations")),
            math.nan if dt is None else dt, _count(info.get("substeps")),
            _count(info.get("retries")))
        main.append_row()
        self._last_view, self.last_time = view, time
        if (row + 1 - self._rows_at_flush >= self.flush_every
                or _time.monotonic() - self._last_flush >= self.flush_seconds):
            self.flush()
        if self._fast is not False:
            self._fast = (domain, self._fast_step())

    def _record_rows(self, view) -> int:
        """The rows of the responses and recorders of one step (`record`), any kind of
        either; returns the step's row."""
        domain, time = view.domain, view.time
        table = self._response_table
        self._drop_fast()
        if self._bulk is not None:
            if self._bulk.domain is not domain:
                self._bulk = _replan(table, lambda: self._bulk_plan(domain))
            self._bulk.capture(table.next_row("_raw"))
        if self._step_responses:
            values = {r.name: r.evaluate(view) for r in self._step_responses}
            for r in self._limited:
                if abs(values[r.name]) > r.limit and r.name not in self._warned:
                    self._limit_warning(r, values[r.name], time)
        due = [rec for rec in self.recorders if rec.every == 1 or rec.due()]
        row = self._main.rows
        if self._step_responses:
            table.append({**values, "_time": time, "_row": row})
        else:
            table.append_row(time, row)
        for rec in due:
            self._append_sample(rec, view, row)
        return row

    def _fast_step(self):
        """``step(domain)``: what `record` does for the domain it last recorded, after the
        first step, as one generated straight-line function (the per-step cost of a results
        file is these copies), when every response is an expression and every recorder a node
        or element recorder of every step (`__init__` sets ``_fast`` False otherwise:
        `record` then records every step through `_record_rows`). The stage is fixed in it,
        and tables share buffers (`_share_rows`): `begin_stage`, `end_stage`, `close` and the
        general path drop it (`_drop_fast`)."""
        t0 = self._response_table
        names = {"writer": self, "main": self._main, "mrows": self._main.tuples,
                 "monotonic": _time.monotonic, "nan": math.nan, "t0": t0}
        lines = ["def step(d):", "    c = d.committed", "    time = c.time",
                 "    row = main.written + main.n"]
        lockstep = self._share_rows()
        fills: dict[int, list[str]] = {}
        for k, rec in enumerate(self.recorders, 1):
            names[f"t{k}"] = self._tables[rec.name]
            if type(rec) is NodeRecorder:
                names[f"plan{k}"] = self._node_plans[rec.name]
                fills[k] = [] if "_raw" in self._shared.get(rec.name, ()) else [
                    f'    plan{k}.capture(t{k}.buffers["_raw"][n])']
            else:
                fills[k] = []
                for j, (buffer, read, arg, rows) in enumerate(
                        self._element_plans[rec.name][1]):
                    names[f"buf{k}_{j}"], names[f"read{k}_{j}"] = buffer, read
                    names[f"arg{k}_{j}"], names[f"rows{k}_{j}"] = arg, rows
                    fills[k].append(f"    buf{k}_{j}[n] = read{k}_{j}(arg{k}_{j})"
                                    + ("" if rows is None else f"[rows{k}_{j}]"))
        # the responses' table and the recorders' in lock step with it: one count, the time
        # and row (and a node recorder's raw row) written once, in the responses' buffers
        together = [k for k, rec in enumerate(self.recorders, 1) if rec.name in lockstep]
        lines.extend(["    n = t0.n", "    b = t0.buffers"])
        if self._bulk is not None:  # the raw row's copies, inlined
            code, objects = self._bulk.capture_code("raw", "bulk_")
            names.update(objects)
            lines.extend(['    raw = b["_raw"][n]', *(f"    {line}" for line in code)])
        lines.append('    b["_time"][n], b["_row"][n] = time, row')
        for k in together:
            lines.extend(fills[k])
        lines.extend(["    n = n + 1", "    " + " = ".join(
            f"t{k}.n" for k in [0, *together]) + " = n", "    if n == t0.capacity:",
            *(f"        t{k}.write_out()" for k in [0, *together])])
        for k in fills:  # the others, each with its own count
            if k not in together:
                lines.extend([f"    n = t{k}.n", f"    b = t{k}.buffers", *fills[k],
                              '    b["time"][n], b["row"][n] = time, row',
                              f"    t{k}.n = n = n + 1", f"    if n == t{k}.capacity:",
                              f"        t{k}.write_out()"])
        # the step table's row (`record`), its counts -1 and its dt NaN where not reported
        lines.extend([
            "    info = d.step_info", "    n = main.n", "    step = info.get('step')",
            "    dt = info.get('dt')", "    its = info.get('iterations')",
            "    sub = info.get('substeps')", "    ret = info.get('retries')",
            f"    mrows[n] = (time, row + 1 if step is None else step, {self._stage}, "
            "-1 if its is None else its, nan if dt is None else dt, "
            "-1 if sub is None else sub, -1 if ret is None else ret)",
            "    main.n = n = n + 1", "    if n == main.capacity:", "        main.write_out()",
            "    writer.last_time = time",
            "    if (row + 1 - writer._rows_at_flush >= writer.flush_every"
            " or monotonic() - writer._last_flush >= writer.flush_seconds):",
            "        writer.flush()"])
        exec("\n".join(lines), names)  # noqa: S102 - our own text: names and slices above
        return names["step"]

    def _share_rows(self) -> set[str]:
        """The recorders whose tables are filled in lock step with the responses' (one row
        each step, the same capacity, as many rows buffered): their time and row columns
        become views of the responses' ``_time`` and ``_row``, and a node recorder's raw row,
        when it is a leading part of the responses' (the same state read alike: q, qdd, the
        ground acceleration ...), a view of that, so that a step writes them once
        (`_fast_step`). `_drop_fast` gives each table its own buffers back."""
        bulk, t0 = self._bulk, self._response_table
        for rec in self.recorders:
            table = self._tables[rec.name]
            if table.capacity != t0.capacity or table.n != t0.n:
                continue
            views = {"time": t0.buffers["_time"], "row": t0.buffers["_row"]}
            plan = self._node_plans.get(rec.name)
            if (bulk is not None and plan is not None and plan.domain is bulk.domain
                    and plan.reads_leading(bulk)):
                views["_raw"] = t0.buffers["_raw"][:, :plan.width]
            self._shared[rec.name] = {key: table.buffers[key] for key in views}
            table.buffers.update(views)
        return set(self._shared)

    def _drop_fast(self) -> None:
        """The next step records through `record`'s general path (and makes `_fast_step`
        again); each table gets its own buffers back, holding its buffered rows."""
        for name, own in self._shared.items():
            table = self._tables[name]
            for key, buffer in own.items():
                buffer[: table.n] = table.buffers[key][: table.n]
                table.buffers[key] = buffer
        self._shared.clear()
        if self._fast is not False:
            self._fast = None

    def _derive_responses(self, buffers: dict, n: int) -> None:
        """The expression responses of the `n` buffered rows, from their raw state; the first
        step passing a response's limit is warned about as `record` does."""
        if self._bulk is None or n == 0:
            return
        values = self._bulk.evaluate(buffers["_raw"][:n])
        for k, r in enumerate(self._bulk_responses):
            buffers[r.name][:n] = values[:, k]
            if r.limit is not None and r.name not in self._warned:
                over = np.flatnonzero(np.abs(values[:, k]) > r.limit)
                if over.size:
                    i = over[0]
                    self._limit_warning(r, values[i, k], buffers["_time"][i])

    def _limit_warning(self, r, value: float, time: float) -> None:
        self._warned.add(r.name)
        units = f" {r.units}" if r.units else ""
        self.warn(f"named response {r.name!r} = {value:.6g}{units} at time {time:g} passes its "
                  f"limit {r.limit:g}{units}{f' ({r.description})' if r.description else ''}: "
                  "the results beyond it are physically meaningless")

    def warn(self, message: str) -> None:
        """Log the warning `message` (once) and keep it for the file's ``warnings``."""
        if message not in self.warnings:
            self.warnings.append(message)
            log.warning("%s", message)

    def _make_room(self, data_bytes: int) -> None:
        """Reserve the space of writing `data_bytes` more (and closing), or raise
        `ResultsWriteError`."""
        if self._write_error is not None:
            raise ResultsWriteError(self._write_error)
        if not self._reserve:
            return
        try:
            self._reserve = reserve(self._file, data_bytes + RESERVE_MARGIN)
        except ResultsWriteError as exc:
            self._write_error = (f"cannot write results file {self.path}: {exc} after "
                                 f"{self.rows_saved} steps")
            raise ResultsWriteError(self._write_error) from None

    def flush(self) -> None:
        """Write out every buffered row and flush the file to disk."""
        self._require_open()
        if self._write_error is not None:
            raise ResultsWriteError(self._write_error)
        tables = (self._response_table, *self._tables.values(), self._main)
        self._make_room(sum(t.pending_bytes for t in tables))
        for table in tables:
            table.write_out(reserve=False)
        self._file.flush()
        try:
            os.fsync(self._file.id.get_vfd_handle())
        except (OSError, ValueError, TypeError):  # a driver without a file descriptor
            pass
        self._rows_at_flush = self.rows
        self._last_flush = _time.monotonic()

    def _set_status(self, status: str, message: str) -> None:
        self._file["status"][()] = fixed_bytes(status, STATUS_BYTES)
        self._file["message"][()] = fixed_bytes(message, MESSAGE_BYTES)

    def _require_open(self) -> None:
        if self.status != "running" or self._file is None:
            raise ModelError(f"results file {self.path} is already closed ({self.status})")

    # ------------------------------------------------------------------ closing
    def close(self, status: str = "complete", message: str = "") -> None:
        """Flush, set the final `status` (complete, failed, interrupted) and `message`, and
        put the file in place (see the module docstring); a write that fails for lack of
        space makes the status ``failed`` with a message saying so."""
        if self.status != "running":
            return
        if status not in STATUSES[1:]:
            raise ValueError(f"final status must be one of {', '.join(STATUSES[1:])}, got "
                             f"{status!r}")
        self._drop_fast()
        try:
            try:
                self.flush()
            except ResultsWriteError:
                pass
            if self._write_error is not None:
                status = "failed"
                message = self._write_error if not message or self._write_error in message \
                    else f"{self._write_error} ({message})"
            self._set_status(status, message)
            self._file.flush()
        finally:
            self._file.close()
            self.status, self.message = status, message
            self._finish(status, message)

    def _finish(self, status: str, message: str) -> None:
        """Final attributes, then the ``.part`` file onto the target, kept beside a complete
        target, or removed (module docstring); `saved_path` says where it is. Unlock."""
        try:
            if self.rows_saved == 0 and status != "complete":
                self.temp_path.unlink(missing_ok=True)  # nothing better than what is there
                return
            if self._write_error is None:  # no room for more: /status holds the outcome
                self._final_attrs(status, message)
            self.saved_path = put_in_place(self.temp_path, self.path, status == "complete")
        finally:
            lock.release(self._lock)

    def _final_attrs(self, status: str, message: str) -> None:
        final = {"status": status, "message": message, "rows": self.rows_saved,
                 "end_time": datetime.now(UTC).isoformat(timespec="seconds"),
                 "elapsed_seconds": round(_time.monotonic() - self._t0, 3)}
        if self.warnings:
            final["warnings"] = to_json(self.warnings)
        try:
            with h5py.File(self.temp_path, "r+", libver=LIBVER) as f:
                for key, value in final.items():
                    f.attrs[key] = value
                if self.model is not None:  # excitations may be declared after the start
                    _write_excitations(f["model"], self.model)
        except OSError as exc:
            log.warning("%s: could not write the final status attributes (%s); the /status "
                        "dataset holds %r", self.path, exc, status)

    def __enter__(self) -> ResultsWriter:
        return self

    def __exit__(self, kind, exc, tb) -> bool:
        if exc is None:
            self.close("complete")
        elif isinstance(exc, KeyboardInterrupt):
            self.close("interrupted", str(exc) or "interrupted")
        elif isinstance(exc, AnalysisError):
            self.close("failed", str(exc))
        else:
            self.close("failed", f"{type(exc).__name__}: {exc}")
        return False


def put_in_place(temp: Path, target: Path, complete: bool) -> Path:
    """Rename the finished ``.part`` file `temp` onto `target` (atomically), trimmed of its
    reserved space - unless the run is not `complete` and `target` holds a complete run or
    study, which a lesser one never replaces: then `temp` stays. Returns where the file is."""
    _trim(temp)
    if not complete and _holds_a_complete_run(target):
        return temp
    os.replace(temp, target)
    return target


def _replan(table: _Table, make_plan) -> BulkResponses:
    """The model changed (a new domain): the rows `table` buffered are written out with the
    plan that captured them, then the new plan ``make_plan()`` is made, the raw buffer fitted
    to it."""
    table.write_out()
    plan = make_plan()
    if table.buffers["_raw"].shape[1] != plan.width:
        table.buffers["_raw"] = np.zeros((table.capacity, plan.width))
    return plan


def _node_plan(rec, layouts: dict, domain) -> BulkResponses:
    """The channels of node recorder `rec` (quantity, node, DOF, in its datasets' order)."""
    channels = [Expression({Channel(q, int(t), d): 1.0})
                for q, lay in layouts.items() for t in lay.tags for d in lay.components]
    return BulkResponses(domain, channels, [f"node recorder {rec.name!r}"] * len(channels))


def _element_plan(rec: ElementRecorder, domain, buffers: dict) -> tuple:
    """(domain, [(buffer, read, arg, rows)]) of element recorder `rec`: each step copies
    ``read(arg)`` (the group's values of one response) at `rows` (None: all, in order) into the
    next row of `buffer`, that response's in `buffers`."""
    layouts = rec.layouts(domain)
    group = domain.group_by_type[rec.bound_type]
    rows = None if np.array_equal(rec._rows, np.arange(group.n)) else rec._rows
    return domain, [(buffers[q], *_reader(group, q), rows) for q in layouts]


def _reader(group, response: str) -> tuple:
    """(read, arg): ``read(arg)`` are the values of `response` of element `group`
    (``group.response_values``), through the type's own reader when it has one (no lookup
    per step)."""
    read = group.response_readers.get(response)
    return (group.response_values, response) if read is None else (read, group)


def _holds_a_complete_run(path: Path) -> bool:
    """Whether `path` is a complete results file or a complete study file (`fem study`)."""
    if not path.is_file():
        return False
    try:
        with h5py.File(path, "r") as f:  # a study file: its status attribute says
            if _text(f.attrs.get("format", "")) == STUDY_FORMAT:
                return _text(f.attrs.get("status", "")) == "complete"
    except OSError:  # not plain HDF5, or a run still open for SWMR writing: ask the reader
        pass
    try:
        with Results(path) as res:
            return res.complete
    except (ResultsFileError, OSError):
        return False


def _trim(path: Path) -> None:
    """Give back the space reserved beyond the end of the HDF5 file at `path`."""
    try:
        with h5py.File(path, "r") as f:
            end = f.id.get_filesize()
        if os.path.getsize(path) > end:
            os.truncate(path, end)
    except OSError:  # a reader holds it, or it cannot be opened plainly: leave it
        pass


def _params_dataset(group, name: str, values: list) -> None:
    try:
        arr = np.array([np.nan if v is None else v for v in values], dtype=float)
        group.create_dataset(name, data=arr)
    except (TypeError, ValueError):  # objects, or shapes that do not stack
        group.create_dataset(name, data=strings(to_json(v) for v in values))


def _write_excitations(g, model) -> None:
    if getattr(model, "excitations", None):
        g.attrs["excitations"] = to_json([describe(x) for x in model.excitations])


def write_model(g, model) -> None:
    """The model (nodes, elements and their parameters, constraints, loads) into group `g`."""
    g.attrs["ndm"], g.attrs["ndf"] = model.ndm, model.ndf
    g.attrs["dof_names"] = strings(model.dof_names)
    g.attrs["force_names"] = strings(model.force_names)
    tags = np.array(list(model.nodes.keys()), dtype=np.int64)
    pos = {int(t): i for i, t in enumerate(tags)}
    nodes = g.create_group("nodes")
    nodes["tags"] = tags
    nodes["coords"] = np.array(list(model.nodes.values()), dtype=float).reshape(-1, model.ndm)
    mass, fixed = np.zeros((len(tags), model.ndf)), np.zeros((len(tags), model.ndf), np.int8)
    for t, vec in model.masses.items():
        mass[pos[t]] = vec
    for t, comps in model.fixities.items():
        fixed[pos[t], sorted(comps)] = 1
    nodes["mass"], nodes["fixed"] = mass, fixed
    elements = g.create_group("elements", track_order=True)
    by_type: dict[str, list] = {}
    for tag, rec in model.elements.items():
        by_type.setdefault(rec.type_name, []).append((tag, rec))
    for type_name, items in by_type.items():
        e = elements.create_group(type_name)
        e["tags"] = np.array([t for t, _ in items], dtype=np.int64)
        e["nodes"] = np.array([r.nodes for _, r in items], dtype=np.int64)
        params = e.create_group("params", track_order=True)
        for name in items[0][1].params:
            _params_dataset(params, name, [r.params[name] for _, r in items])
    cons = g.create_group("constraints")
    equal = [k for k in model.constraints if isinstance(k, EqualDOF)]
    rigid = [k for k in model.constraints if isinstance(k, RigidBeam)]
    cons["equal_dof_nodes"] = np.array([(k.master, k.slave) for k in equal],
                                       np.int64).reshape(-1, 2)
    mask = np.zeros((len(equal), model.ndf), np.int8)
    for i, k in enumerate(equal):
        mask[i, list(k.dofs)] = 1
    cons["equal_dof_dofs"] = mask
    cons["rigid_beam_nodes"] = np.array([(k.master, k.slave) for k in rigid],
                                        np.int64).reshape(-1, 2)
    diaphragms = [k for k in model.constraints if isinstance(k, RigidDiaphragm)]
    if diaphragms:  # written only when there are some (files without keep their layout)
        cons["rigid_diaphragm_nodes"] = np.array([(k.master, k.slave, k.perp)
                                                  for k in diaphragms], np.int64)
    patterns = g.create_group("patterns", track_order=True)
    for name, pattern in model.patterns.items():
        p = patterns.create_group(str(name).replace("/", "_"))
        p.attrs["name"] = str(name)
        p.attrs["series"] = to_json(describe(pattern.series))
        p["load_nodes"] = np.array(list(pattern.loads), dtype=np.int64)
        p["loads"] = np.array(list(pattern.loads.values()), float).reshape(-1, model.ndf)
        p["imposed_nodes"] = np.array([n for n, _ in pattern.imposed], dtype=np.int64)
        p["imposed_dofs"] = strings(model.dof_names[c] for _, c in pattern.imposed)
        p["imposed_values"] = np.array(list(pattern.imposed.values()), dtype=float)
    _write_excitations(g, model)
