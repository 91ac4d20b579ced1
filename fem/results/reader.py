"""Reading results files: ``res = fem.results.open("run.h5")`` (layout: docs/results.md).

A `Results` opens the file read-only (in SWMR mode unless it is finished), so it reads finished
files, files still being written by another process (`refresh` to see new steps) and files of
runs that were killed. After a crash, datasets may differ in length by up to one flush; every
accessor here uses the rows that all of them hold. Histories come back as `History` (time,
values, label, units); `peak` is the signed value of max |x| and its time.
"""

from __future__ import annotations

import json
import os
import socket
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from fem.errors import FEMError
from fem.results.writer import FORMAT, FORMAT_VERSION

STEP_DATASETS = ("time", "step", "stage", "dt", "iterations", "substeps", "retries")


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


class Results:
    """A fem results file, read-only. Use as a context manager or call `close`.

    `group` names the HDF5 group that holds the run when it is not the file's root (a variant
    of a study file, `/variants/<name>`)."""

    def __init__(self, path, group: str | None = None):
        self.path = Path(path)
        self.group = group
        self._h5 = self._file = None  # the open h5py.File; the run's root group in it
        self._open()

    # ------------------------------------------------------------------ opening
    def _open(self) -> None:
        p = self.path
        if not p.exists():
            raise ResultsFileError(f"{p}: no such file")
        if p.is_dir():
            raise ResultsFileError(f"{p}: is a directory, not a results file")
        if not h5py.is_hdf5(p):
            raise ResultsFileError(f"{p}: not an HDF5 file")
        self._h5 = self._open_hdf5(p)
        try:
            if self.group is not None and not isinstance(self._h5.get(self.group), h5py.Group):
                raise ResultsFileError(f"{p}: no group {self.group}")
            self._file = f = self._h5[self.group] if self.group is not None else self._h5
            if _text(f.attrs.get("format", "")) != FORMAT:
                raise ResultsFileError(f"{p}: an HDF5 file but not a fem results file (no "
                                       f"format={FORMAT!r} attribute)")
            version = int(f.attrs.get("format_version", -1))
            if version > FORMAT_VERSION:
                raise ResultsFileError(f"{p}: results format version {version} is newer than "
                                       f"this fem reads ({FORMAT_VERSION}); update fem")
            self._scan()
        except BaseException:
            self._h5.close()
            self._h5 = self._file = None
            raise

    @staticmethod
    def _open_hdf5(p: Path):
        """A plain read-only open for a finished file (HDF5 checks it is complete); SWMR mode
        for one still being written or left by a killed run (HDF5 refuses a plain open of
        those), after checking its size, since an SWMR reader retries failed reads for long."""
        try:
            f = h5py.File(p, "r")
        except OSError as exc:
            if "truncated file" in str(exc):
                raise ResultsFileError(f"{p}: truncated file ({exc})") from None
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
        size, expected = os.path.getsize(p), f.id.get_filesize()
        if expected > size:
            f.close()
            raise ResultsFileError(f"{p}: truncated file ({size} bytes of {expected})")
        return f

    def _read(self, name: str, sel=()):
        try:
            return self._file[name][sel]
        except KeyError:
            raise ResultsFileError(f"{self.path}: no dataset {name}") from None
        except OSError as exc:
            raise ResultsFileError(f"{self.path}: cannot read {name} ({exc}); the file is "
                                   "truncated or damaged") from None

    def _scan(self) -> None:
        f = self._file
        self.attrs = {k: (_text(v) if isinstance(v, (bytes, str)) else v)
                      for k, v in f.attrs.items()}
        row_sets = [f[n] for n in STEP_DATASETS if n in f]
        responses = f["responses"] if "responses" in f else {}
        row_sets += [responses[n] for n in responses]
        self.rows = min(len(d) for d in row_sets)
        self._time = self._read("time", slice(0, self.rows)) if "time" in f else np.zeros(0)
        self._time.flags.writeable = False  # shared by every History of this file
        self.responses = {n: _text(responses[n].attrs.get("units", "")) for n in responses}
        self.recorders = {}
        for name, g in (f["recorders"].items() if "recorders" in f else ()):
            quantities = {q: (np.asarray(g[q].attrs["tags"]), _texts(g[q].attrs["components"]))
                          for q in g if q not in ("time", "row")}
            n = min(len(g[d]) for d in g)
            rows = int(np.searchsorted(self._read(f"recorders/{name}/row", slice(0, n)),
                                       self.rows))
            self.recorders[name] = RecorderInfo(
                name, _text(g.attrs["kind"]), int(g.attrs["every"]),
                _text(g.attrs["element_type"]) if "element_type" in g.attrs else None,
                quantities, rows)

    def refresh(self) -> None:
        """Re-read the file (to see new steps of a run that is still writing it)."""
        self.close()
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
        if self.attrs.get("host") != socket.gethostname() or "pid" not in self.attrs:
            return None
        try:
            os.kill(int(self.attrs["pid"]), 0)
        except ProcessLookupError:
            return False
        except PermissionError:
            return True
        return True

    @property
    def stages(self) -> list[Stage]:
        n = min(len(self._file["stages"][d]) for d in ("name", "settings", "first_row"))
        names = self._read("stages/name", slice(0, n))
        settings = self._read("stages/settings", slice(0, n))
        first = [int(x) for x in self._read("stages/first_row", slice(0, n))]
        ends = [*first[1:], self.rows]
        return [Stage(_text(names[i]), json.loads(_text(settings[i]) or "{}"), first[i],
                      max(0, min(ends[i], self.rows) - first[i])) for i in range(n)]

    # ------------------------------------------------------------------ per step
    @property
    def time(self) -> np.ndarray:
        """Time of every recorded step (pseudo-time, i.e. the load factor, in static stages)."""
        return self._time

    def steps(self) -> dict[str, np.ndarray]:
        """Per recorded step: time, step (within its stage), stage (index), dt, iterations,
        substeps and retries (-1: not reported by the analysis)."""
        return {n: self._read(n, slice(0, self.rows)) for n in STEP_DATASETS}

    def response(self, name: str) -> History:
        """The named response `name`."""
        if name not in self.responses:
            raise ResultsFileError(f"{self.path}: no named response {name!r} (it has "
                                   f"{', '.join(self.responses) or 'none'})")
        return History(self.time, self._read(f"responses/{name}", slice(0, self.rows)), name,
                       self.responses[name])

    def peaks(self) -> dict[str, Peak]:
        """Peak of every named response."""
        return {name: self.response(name).peak() for name in self.responses}

    # ------------------------------------------------------------------ recorders
    def recorder(self, name: str) -> RecorderInfo:
        if name not in self.recorders:
            raise ResultsFileError(f"{self.path}: no recorder {name!r} (it has "
                                   f"{', '.join(self.recorders) or 'none'})")
        return self.recorders[name]

    def recorder_time(self, name: str) -> np.ndarray:
        return self._read(f"recorders/{name}/time", slice(0, self.recorder(name).rows))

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
    def nodes(self) -> tuple[np.ndarray, np.ndarray]:
        """Node tags (n,) and coordinates (n, ndm) of the model."""
        return self._read("model/nodes/tags"), self._read("model/nodes/coords")

    @property
    def elements(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Element type -> (tags (e,), node tags (e, nodes per element))."""
        g = self._file.get("model/elements", {})
        return {t: (g[t]["tags"][()], g[t]["nodes"][()]) for t in g}

    # ------------------------------------------------------------------ summary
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
                                                                        else ""))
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

