"""Reading results files: ``res = fem.results.open("run.h5")`` (layout: docs/results.md).

A `Results` opens the file read-only (in SWMR mode unless it is finished), so it reads finished
files, files still being written by another process (`refresh` to see new steps), files of runs
that were killed and files cut short (a full disk, a file-size limit, a partial copy: `truncated`;
what lies beyond the end is left out). After a crash, datasets may differ in length by up to one
flush; every accessor here uses the rows that all of them hold, counting only rows whose chunks
are in the file. `complete` says whether the file is a finished, complete run. Declared sizes
are checked against the file before anything is read (a damaged or crafted file cannot make the
reader allocate more than the file could hold). Histories come back as `History` (time,
values, label, units); `peak` is the signed value of max |x| and its time.
"""

from __future__ import annotations

import builtins
import ctypes
import functools
import json
import os
import re
import socket
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from fem.errors import FEMError
from fem.responses import SAFE_NAME_TEXT, is_safe_name
from fem.results.format import FORMAT, FORMAT_VERSION

STEP_DATASETS = ("time", "step", "stage", "dt", "iterations", "substeps", "retries")
DEFLATE_RATIO = 1100  # above the largest expansion of deflate (1032:1)
SLACK_BYTES = 1 << 20



def process_alive(attrs: dict) -> bool | None:
    """Whether the process named by the attributes ``pid`` and ``host`` of a file still runs
    (None: unknown - another host, or no pid recorded)."""
    if attrs.get("host") != socket.gethostname() or "pid" not in attrs:
        return None
    try:
        os.kill(int(attrs["pid"]), 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True

class ResultsFileError(FEMError):
    """A file is missing, not HDF5, not a fem results file, truncated or damaged."""


@dataclass(frozen=True)
class Peak:
    """Signed value of max |x| (None when there is no finite value) and its time."""

    value: float | None
    time: float | None
    units: str = ""

    def as_dict(self) -> dict:
        return {"value": self.value, "time": self.time, "units": self.units}


def peak(values, time, units: str = "") -> Peak:
    """The `Peak` of `values` (1-D) at times `time`; NaN values are ignored."""
    values, time = np.asarray(values, dtype=float), np.asarray(time, dtype=float)
    finite = np.isfinite(values)
    if not finite.any():
        return Peak(None, None, units)
    i = int(np.argmax(np.where(finite, np.abs(values), -1.0)))
    return Peak(float(values[i]), float(time[i]), units)


@dataclass(frozen=True)
class History:
    """A recorded history: `values` (steps,) or (steps, ...) at `time` (steps,)."""

    time: np.ndarray
    values: np.ndarray
    label: str
    units: str = ""

    def __array__(self, dtype=None, copy=None):
        return np.asarray(self.values, dtype=dtype)

    def __len__(self) -> int:
        return len(self.time)

    def peak(self) -> Peak:
        return peak(self.values, self.time, self.units)


@dataclass(frozen=True)
class Stage:
    name: str
    settings: dict
    first_row: int
    rows: int


@dataclass(frozen=True)
class RecorderInfo:
    """A recorder group: its quantities, each with its item `tags` and `components`."""

    name: str
    kind: str
    every: int
    element_type: str | None
    quantities: dict[str, tuple[np.ndarray, tuple[str, ...]]]
    rows: int


def _text(value) -> str:
    if isinstance(value, bytes):
        return value.rstrip(b"\0").decode("utf-8", errors="replace")
    if isinstance(value, np.ndarray) and value.shape == ():
        return _text(value.item())
    return str(value)


def _texts(values) -> tuple[str, ...]:
    return tuple(_text(v) for v in np.atleast_1d(values))


def _hdf5_library():
    """The HDF5 C library h5py uses (ctypes), for what h5py does not wrap; None if unknown."""
    try:
        with builtins.open("/proc/self/maps", encoding="utf-8") as maps:
            paths = set(re.findall(r"(/\S*/libhdf5[-.][^/\s]*)", maps.read()))
        return ctypes.CDLL(next(p for p in sorted(paths) if "_hl" not in Path(p).name))
    except (OSError, StopIteration):
        return None


def _open_without_retries(p: Path):
    """Open `p` in SWMR mode with one metadata read attempt (H5Pset_metadata_read_attempts),
    so that metadata beyond the end of a truncated file fails at once; None if not possible."""
    lib = _hdf5_library()
    if lib is None or not hasattr(lib, "H5Pset_metadata_read_attempts"):
        return None
    fapl = h5py.h5p.create(h5py.h5p.FILE_ACCESS)
    setter = lib.H5Pset_metadata_read_attempts
    setter.argtypes, setter.restype = [ctypes.c_int64, ctypes.c_uint], ctypes.c_int
    if setter(fapl.id, 1) < 0:
        return None
    try:
        fid = h5py.h5f.open(os.fsencode(p), h5py.h5f.ACC_RDONLY | h5py.h5f.ACC_SWMR_READ,
                            fapl=fapl)
    except (OSError, RuntimeError) as exc:
        raise ResultsFileError(f"{p}: truncated file, unreadable ({exc})") from None
    return h5py.File(fid)


def _reading(method):
    """`method` of `Results` with the errors h5py raises on a damaged or truncated file (an
    object missing or beyond the end) as a `ResultsFileError` naming the file and saying
    which it is."""
    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        try:
            return method(self, *args, **kwargs)
        except ResultsFileError:
            raise
        except (OSError, RuntimeError, KeyError) as exc:
            what = " ".join(str(exc).strip("'\"").split())
            if self.truncated:
                raise ResultsFileError(f"{self.path}: truncated file ({self._size} bytes of "
                                       f"{self._h5.id.get_filesize()}) and the part it holds "
                                       f"cannot be read ({what})") from None
            raise ResultsFileError(f"{self.path}: damaged file ({what})") from None
    return wrapper


class Results:
    """A fem results file, read-only. Use as a context manager or call `close`.

    `group` names the HDF5 group that holds the run when it is not the file's root (a variant
    of a study file, `/variants/<name>`)."""

    def __init__(self, path, group: str | None = None):
        self.path = Path(path)
        self.group = group
        self._h5 = self._file = None  # the open h5py.File; the run's root group in it
        self.truncated = False
        self._open()

    # ------------------------------------------------------------------ opening
    def _open(self) -> None:
        p = self.path
        if not p.exists():
            part = p.with_name(p.name + ".part")
            raise ResultsFileError(f"{p}: no such file" + (
                f" (a run writing it, or killed, left {part.name}: open that)"
                if part.exists() else ""))
        if p.is_dir():
            raise ResultsFileError(f"{p}: is a directory, not a results file")
        if not h5py.is_hdf5(p):
            raise ResultsFileError(f"{p}: not an HDF5 file")
        self._h5 = self._open_hdf5(p)
        self._size = os.path.getsize(p)
        try:
            if self.group is not None and not isinstance(self._h5.get(self.group), h5py.Group):
                raise ResultsFileError(f"{p}: no group {self.group}")
            self._file = f = self._h5[self.group] if self.group is not None else self._h5
            try:
                if self.truncated and "format" not in f.attrs:
                    raise OSError("its root attributes lie beyond its end")
                kind = _text(f.attrs.get("format", ""))
                if kind != FORMAT and self.truncated:
                    what = "study file" if kind == "fem-study" else "file"
                    raise ResultsFileError(f"{p}: truncated {what} ({self._size} bytes of "
                                           f"{self._h5.id.get_filesize()}): cannot be read")
                if kind != FORMAT:
                    raise ResultsFileError(f"{p}: an HDF5 file but not a fem results file (no "
                                           f"format={FORMAT!r} attribute)")
                version = int(f.attrs.get("format_version", -1))
                if version > FORMAT_VERSION:
                    raise ResultsFileError(f"{p}: results format version {version} is newer "
                                           f"than this fem reads ({FORMAT_VERSION}); update fem")
                self._scan()
            except (OSError, RuntimeError, KeyError, ValueError, TypeError) as exc:
                what = " ".join(str(exc).split())
                if not self.truncated:
                    raise ResultsFileError(f"{p}: damaged file ({what})") from None
                raise ResultsFileError(f"{p}: truncated file ({self._size} bytes of "
                                       f"{self._h5.id.get_filesize()}) and the part it holds "
                                       f"cannot be read ({what})") from None
        except BaseException:
            self._h5.close()
            self._h5 = self._file = None
            raise

    def _open_hdf5(self, p: Path):
        """A plain read-only open for a finished file (HDF5 checks it is complete); SWMR mode
        for one still being written, left by a killed run or cut short (HDF5 refuses a plain
        open of those); then `truncated` says whether the file is shorter than it says."""
        try:
            f = h5py.File(p, "r")
        except OSError as exc:
            self.truncated = "truncated file" in str(exc)
            f = None
        if f is not None:
            try:
                running = "status" in f and _text(f["status"][()]) == "running"
            except (OSError, KeyError, TypeError):
                running = True
            if not running:
                return f
            f.close()
        try:
            f = h5py.File(p, "r", swmr=True)
        except OSError as exc:
            raise ResultsFileError(f"{p}: cannot open HDF5 file ({exc})") from None
        self.truncated = f.id.get_filesize() > os.path.getsize(p)
        if self.truncated:  # an SWMR reader retries a read beyond the end for up to an hour
            f.close()
            f = _open_without_retries(p)
            if f is None:
                raise ResultsFileError(f"{p}: truncated file ({os.path.getsize(p)} bytes) and "
                                       "this HDF5 library cannot read it safely")
        return f

    def _held_rows(self, ds) -> int:
        """Rows of the per-step dataset `ds` that the file holds: its length, less the rows
        whose chunks are missing or lie beyond the end of the file."""
        n = len(ds)
        chunks = ds.chunks
        if n == 0 or chunks is None:
            return n if self._fits(ds, n) else 0
        per = chunks[0]
        try:
            count = ds.id.get_num_chunks()
            if not self.truncated and count * per >= n:
                return n
            spans = []
            for i in range(count):
                info = ds.id.get_chunk_info(i)
                if info.byte_offset is not None and info.byte_offset + info.size <= self._size:
                    spans.append(info.chunk_offset[0])
        except (OSError, RuntimeError):
            if not self.truncated:
                raise
            return 0  # its chunk index lies beyond the end: none of its rows can be trusted
        held = 0
        for start in sorted(spans):
            if start != held:
                break
            held = min(start + per, n)
        return held

    def _fits(self, ds, rows: int | None = None) -> bool:
        """Whether reading `rows` rows (all) of `ds` stays within what the file can hold."""
        rows = len(ds) if rows is None and ds.shape else (rows or 1)
        one = ds.dtype.itemsize * int(np.prod(ds.shape[1:], dtype=np.int64)) if ds.shape \
            else ds.dtype.itemsize
        limit = self._size * (DEFLATE_RATIO if ds.compression else 1) + SLACK_BYTES
        return rows * one <= limit

    def _read(self, name: str, sel=()):
        try:
            ds = self._file[name]
            rows = sel.stop if isinstance(sel, slice) else (
                sel[0].stop if isinstance(sel, tuple) and sel and isinstance(sel[0], slice)
                else None)
            if not self._fits(ds, rows):
                raise ResultsFileError(
                    f"{self.path}: dataset {name} declares {ds.shape} x {ds.dtype.itemsize} "
                    f"bytes, more than a file of {self._size} bytes holds: damaged or crafted "
                    "file")
            return ds[sel]
        except KeyError:
            raise ResultsFileError(f"{self.path}: no dataset {name}") from None
        except OSError as exc:
            raise ResultsFileError(f"{self.path}: cannot read {name} ({exc}); the file is "
                                   "truncated or damaged") from None

    def _scan(self) -> None:
        f = self._file
        self.attrs = {}
        for k in f.attrs:  # one by one: in a truncated file some may lie beyond its end
            try:
                v = f.attrs[k]
            except (OSError, RuntimeError):
                if not self.truncated:
                    raise
                continue
            self.attrs[k] = _text(v) if isinstance(v, (bytes, str)) else v
        row_sets = [f[n] for n in STEP_DATASETS if n in f]
        responses = f["responses"] if "responses" in f else {}
        row_sets += [responses[n] for n in responses]
        self.rows = min(self._held_rows(d) for d in row_sets)
        if isinstance(self.attrs.get("rows"), (int, np.integer)):  # written at close
            self.rows = max(0, min(self.rows, int(self.attrs["rows"])))
        self._time = self._read("time", slice(0, self.rows)) if "time" in f else np.zeros(0)
        self._time.flags.writeable = False  # shared by every History of this file
        self.responses = {n: _text(responses[n].attrs.get("units", "")) for n in responses}
        self.recorders = {}
        groups = f["recorders"] if "recorders" in f else {}
        for name in [*self.responses, *groups]:
            if not is_safe_name(name):
                raise ResultsFileError(f"{self.path}: response or recorder name {name!r} is not "
                                       f"{SAFE_NAME_TEXT}: damaged or crafted file")
        for name, g in groups.items():
            quantities = {q: (np.asarray(g[q].attrs["tags"]), _texts(g[q].attrs["components"]))
                          for q in g if q not in ("time", "row")}
            for q in quantities:
                if not is_safe_name(q):
                    raise ResultsFileError(f"{self.path}: recorder {name!r} quantity {q!r} is "
                                           f"not {SAFE_NAME_TEXT}: damaged or crafted file")
            n = min(self._held_rows(g[d]) for d in g)
            rows = int(np.searchsorted(self._read(f"recorders/{name}/row", slice(0, n)),
                                       self.rows))
            self.recorders[name] = RecorderInfo(
                name, _text(g.attrs["kind"]), int(g.attrs["every"]),
                _text(g.attrs["element_type"]) if "element_type" in g.attrs else None,
                quantities, rows)

    def refresh(self) -> None:
        """Re-read the file (to see new steps of a run that is still writing it); a run's
        ``<file>.part`` that has been renamed onto ``<file>`` since is followed there."""
        self.close()
        p = self.path
        if p.suffix == ".part" and not p.exists() and p.with_suffix("").exists():
            self.path = p.with_suffix("")
        self._open()

    def close(self) -> None:
        if self._h5 is not None:
            self._h5.close()
            self._h5 = self._file = None

    def __enter__(self) -> Results:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ run information
    @property
    def status(self) -> str:
        """running, complete, failed or interrupted (a killed run stays ``running``)."""
        return _text(self._read("status"))

    @property
    def complete(self) -> bool:
        """Whether the file holds a complete run: status ``complete`` and not truncated."""
        return self.incomplete_reason() is None

    def incomplete_reason(self) -> str | None:
        """Why the file is not a complete run (None when it is), in a few words."""
        if self.truncated:
            return (f"truncated ({self._size} bytes of {self._h5.id.get_filesize()}; it "
                    f"holds {self.rows} steps, status {self.status!r})")
        if self.status != "complete":
            return f"status {self.status!r} ({self.rows} steps)"
        return None

    @property
    def message(self) -> str:
        return _text(self._read("message"))

    @property
    def units(self) -> str:
        return self.attrs.get("units", "")

    @property
    def parameters(self) -> dict:
        text = self.attrs.get("parameters")
        return json.loads(text) if text else {}

    def writer_alive(self) -> bool | None:
        """Whether the process that writes a ``running`` file still runs (None: unknown, e.g.
        another host)."""
        return process_alive(self.attrs)

    @property
    @_reading
    def stages(self) -> list[Stage]:
        if not isinstance(self._file.get("stages"), h5py.Group):
            raise ResultsFileError(f"{self.path}: damaged file (no group /stages)")
        n = min(self._held_rows(self._file["stages"][d])
                for d in ("name", "settings", "first_row"))
        names = self._read("stages/name", slice(0, n))
        settings = self._read("stages/settings", slice(0, n))
        first = [int(x) for x in self._read("stages/first_row", slice(0, n))]
        ends = [*first[1:], self.rows]
        return [Stage(_text(names[i]), json.loads(_text(settings[i]) or "{}"), first[i],
                      max(0, min(ends[i], self.rows) - first[i])) for i in range(n)]

    # ------------------------------------------------------------------ per step
    @property
    @_reading
    def time(self) -> np.ndarray:
        """Time of every recorded step (pseudo-time, i.e. the load factor, in static stages)."""
        return self._time

    @_reading
    def steps(self) -> dict[str, np.ndarray]:
        """Per recorded step: time, step (within its stage), stage (index), dt, iterations,
        substeps and retries (-1: not reported by the analysis)."""
        return {n: self._read(n, slice(0, self.rows)) for n in STEP_DATASETS}

    @_reading
    def response(self, name: str) -> History:
        """The named response `name`."""
        if name not in self.responses:
            raise ResultsFileError(f"{self.path}: no named response {name!r} (it has "
                                   f"{', '.join(self.responses) or 'none'})")
        return History(self.time, self._read(f"responses/{name}", slice(0, self.rows)), name,
                       self.responses[name])

    @_reading
    def peaks(self) -> dict[str, Peak]:
        """Peak of every named response."""
        return {name: self.response(name).peak() for name in self.responses}

    # ------------------------------------------------------------------ recorders
    @_reading
    def recorder(self, name: str) -> RecorderInfo:
        if name not in self.recorders:
            raise ResultsFileError(f"{self.path}: no recorder {name!r} (it has "
                                   f"{', '.join(self.recorders) or 'none'})")
        return self.recorders[name]

    @_reading
    def recorder_time(self, name: str) -> np.ndarray:
        return self._read(f"recorders/{name}/time", slice(0, self.recorder(name).rows))

    @_reading
    def get(self, recorder: str, quantity: str, tags=None, components=None) -> np.ndarray:
        """Recorded `quantity` of `recorder`, shape (rows, items, components), optionally only
        the items `tags` and the `components` (names), in the order given."""
        info = self.recorder(recorder)
        if quantity not in info.quantities:
            raise ResultsFileError(f"{self.path}: recorder {recorder!r} has no quantity "
                                   f"{quantity!r} (it has {', '.join(info.quantities)})")
        all_tags, all_comps = info.quantities[quantity]
        items = slice(None) if tags is None else self._index(
            [int(t) for t in np.atleast_1d(tags)], [int(t) for t in all_tags],
            f"recorder {recorder!r} has no {'node' if info.kind == 'node' else 'element'}")
        comps = slice(None) if components is None else self._index(
            [components] if isinstance(components, str) else list(components), list(all_comps),
            f"recorder {recorder!r} quantity {quantity!r} has no component")
        name = f"recorders/{recorder}/{quantity}"
        if isinstance(items, slice):
            data = self._read(name, slice(0, info.rows))
        else:  # read only the items asked for (HDF5 wants them increasing and unique)
            unique, inverse = np.unique(items, return_inverse=True)
            data = self._read(name, (slice(0, info.rows), unique.tolist()))[:, inverse]
        return data[:, :, comps]

    def _index(self, wanted: list, available: list, what: str) -> list[int]:
        missing = [w for w in wanted if w not in available]
        if missing:
            shown = ", ".join(str(a) for a in available[:20])
            raise ResultsFileError(f"{self.path}: {what} {missing[0]!r} (it has {shown}"
                                   f"{', ...' if len(available) > 20 else ''})")
        return [available.index(w) for w in wanted]

    def _find(self, kind: str, tag: int, quantity: str, recorder: str | None) -> str:
        if recorder is not None:
            return recorder
        for name, info in sorted(self.recorders.items(), key=lambda kv: kv[1].every):
            if (info.kind == kind and quantity in info.quantities
                    and int(tag) in [int(t) for t in info.quantities[quantity][0]]):
                return name
        raise ResultsFileError(f"{self.path}: no {kind} recorder holds {quantity!r} of "
                               f"{kind} {tag}")

    def _history(self, recorder, quantity, tag, component) -> History:
        comps = self.recorder(recorder).quantities.get(quantity, (None, ()))[1]
        if component is None and len(comps) == 1:
            component = comps[0]
        data = self.get(recorder, quantity, [tag], None if component is None else [component])
        values = data[:, 0, 0] if component is not None else data[:, 0, :]
        label = f"{recorder}/{quantity}/{tag}" + (f"/{component}" if component else "")
        return History(self.recorder_time(recorder), values, label)

    def node(self, tag: int, quantity: str = "displacement", dof: str | None = None,
             recorder: str | None = None) -> History:
        """Nodal `quantity` of node `tag`: one DOF by name, or all recorded DOFs."""
        return self._history(self._find("node", tag, quantity, recorder), quantity, tag, dof)

    def element(self, tag: int, response: str, component: str | None = None,
                recorder: str | None = None) -> History:
        """Element `response` of element `tag`: one component by name, or all of them."""
        name = self._find("element", tag, response, recorder)
        return self._history(name, response, tag, component)

    @_reading
    def series(self, spec: str) -> History:
        """A history named by `spec`: a named response (``roof_drift``) or
        ``RECORDER/QUANTITY/TAG[/COMPONENT]`` (``nodes/displacement/3/ux``)."""
        parts = spec.split("/")
        if len(parts) == 1:
            return self.response(spec)
        if len(parts) not in (3, 4):
            raise ResultsFileError(f"series {spec!r}: use a response name or "
                                   "RECORDER/QUANTITY/TAG[/COMPONENT]")
        try:
            tag = int(parts[2])
        except ValueError:
            raise ResultsFileError(f"series {spec!r}: tag {parts[2]!r} is not an integer") \
                from None
        history = self._history(parts[0], parts[1], tag, parts[3] if len(parts) == 4 else None)
        if history.values.ndim != 1:
            comps = ", ".join(self.recorder(parts[0]).quantities[parts[1]][1])
            raise ResultsFileError(f"series {spec!r}: give a component ({comps})")
        return history

    # ------------------------------------------------------------------ model
    @property
    @_reading
    def nodes(self) -> tuple[np.ndarray, np.ndarray]:
        """Node tags (n,) and coordinates (n, ndm) of the model."""
        return self._read("model/nodes/tags"), self._read("model/nodes/coords")

    @property
    @_reading
    def elements(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Element type -> (tags (e,), node tags (e, nodes per element))."""
        g = self._file.get("model/elements", {})
        return {t: (self._read(f"model/elements/{t}/tags"),
                    self._read(f"model/elements/{t}/nodes")) for t in g}

    # ------------------------------------------------------------------ summary
    @_reading
    def summary(self) -> str:
        """What the file holds, as `fem info` prints it."""
        a, status, rows = self.attrs, self.status, self.rows
        lines = [f"{self.path}: fem results (format {a.get('format_version')}), written by fem "
                 f"{a.get('fem_version', '?')}"]
        state = status
        if status == "running":
            alive = self.writer_alive()
            state += {True: f" (process {a.get('pid')} is still writing it)",
                      False: f" (process {a.get('pid')} is gone: the run was killed or crashed;"
                             " the file holds the steps up to its last flush)",
                      None: f" (written on {a.get('host')}, or killed)"}[alive]
        lines.append(f"  status:     {state}")
        if self.truncated:
            lines.append(f"  incomplete: truncated, {self._size} bytes of "
                         f"{self._h5.id.get_filesize()} (disk full, file-size limit or a "
                         "partial copy); the steps below are those it holds")
        if self.message:
            lines.append(f"  message:    {self.message}")
        if a.get("script"):
            lines.append(f"  script:     {a['script']}")
        if a.get("parameters"):
            lines.append(f"  parameters: {a['parameters']}")
        lines.append(f"  units:      {a.get('units') or '(not declared)'}")
        when = a.get("start_time", "?")
        if "end_time" in a:
            when += f" to {a['end_time']} ({a.get('elapsed_seconds', '?')} s)"
        lines.append(f"  run:        {when}")
        t = self.time
        span = f", time {t[0]:g} to {t[-1]:g}" if rows else ""
        lines.append(f"  steps:      {rows}{span}")
        for s in self.stages:
            kind = s.settings.get("type", "")
            lines.append(f"    stage {s.name!r}: {s.rows} steps" + (f" ({kind})" if kind
                                                                        else "")
                         + _solver_note(s.settings))
        if "model" in self._file:
            m = self._file["model"]
            types = ", ".join(f"{t} x {len(tags)}" for t, (tags, _) in self.elements.items())
            lines.append(f"  model:      {len(m['nodes/tags'])} nodes (ndm {m.attrs['ndm']}, "
                         f"{m.attrs['ndf']} DOFs/node); elements: {types or 'none'}")
        units = ", ".join(f"{n} [{u}]" if u else n for n, u in self.responses.items())
        lines.append(f"  responses:  {units or 'none'}")
        for name, info in self.recorders.items():
            what = "node" if info.kind == "node" else f"element {info.element_type}"
            qty = "; ".join(f"{q} ({len(tags)} x {len(comps)})"
                            for q, (tags, comps) in info.quantities.items())
            lines.append(f"  recorder {name!r} ({what}, every {info.every}, {info.rows} rows): "
                         f"{qty}")
        return "\n".join(lines)


def _solver_note(settings: dict) -> str:
    """"; linear solver: ..." for a stage whose settings record the solver's path (the whole
    system factorized, or condensed onto the nonlinear elements' DOFs: `fem.condensation`) and
    the path of Newton's iterations (`fem.interface_newton.describe`)."""
    solver = settings.get("solver")
    solver = solver.get("base", solver) if isinstance(solver, dict) else None
    newton = settings.get("newton_path")
    newton = f"; Newton on the {newton}" if isinstance(newton, str) else ""
    if not isinstance(solver, dict) or "path" not in solver:
        return newton
    if solver["path"] == "condensed":
        return (f"; linear solver: condensed onto {solver.get('interface')} of "
                f"{solver.get('equations')} equations, {solver.get('backend')}" + newton)
    why = f" ({solver['reason']})" if solver.get("reason") else ""
    return f"; linear solver: whole system{why}" + newton
