"""Ground motions: the PEER AT2 reader, acceleration records, and uniform excitation.

A `GroundMotion` is an acceleration record sampled at a constant step ``dt``, sample i at time
``i * dt`` (the first sample at t = 0, as OpenSees's ``Path -dt``), linearly interpolated in
between, so an analysis may take steps smaller than the record's (or not aligned with it), and
zero after the last sample (free vibration). Values are in the record's ``units`` ("g" for an
AT2 file); `GroundMotion.scaled` multiplies them and `GroundMotion.in_model_units` converts a
record in g to model units with the value of g in those units (9806.65 mm/s^2 for kN, mm, s).

Uniform excitation (`UniformExcitation`, declared with `Model.uniform_excitation`) moves every
support rigidly along one global axis. The analysis works in coordinates relative to the
ground: the equations of motion get the effective force ``-M r a_g(t)``, with ``r`` the
influence vector of that direction in reduced coordinates (`influence_vector`); several
excitations (X, Y and Z at once) add up. Absolute acceleration = relative + ``r a_g``.
"""

from __future__ import annotations

import logging
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fem.errors import ModelError
from fem.loads import TimeSeries

log = logging.getLogger(__name__)

G_MM = 9806.65  # standard gravity in mm/s^2 (kN, mm, s)
G_M = 9.80665  # standard gravity in m/s^2
DIRECTIONS = ("x", "y", "z")

# older PEER and NGA-West2: "NPTS=  4000, DT= .01000 SEC"; NGA-West1: "4000  0.0100  NPTS, DT"
_NPTS_DT = (
    re.compile(r"NPTS\s*=\s*(?P<npts>\d+)\s*,?\s*DT\s*=\s*(?P<dt>[-+0-9.Ee]+)", re.IGNORECASE),
    re.compile(r"^\s*(?P<npts>\d+)\s+(?P<dt>[-+0-9.Ee]+)\s+NPTS\s*,\s*DT", re.IGNORECASE),
)
_UNITS = re.compile(r"UNITS\s+OF\s+(\S+)", re.IGNORECASE)


class GroundMotion(TimeSeries):
    """An acceleration record: ``values`` (npts,) at step ``dt`` (s), in ``units``.

    Calling it, ``motion(t)``, gives the interpolated acceleration (zero before 0 and after the
    end). `name`, `header` and `source` describe where it came from.
    """

    def __init__(self, values, dt: float, *, units: str = "g", name: str = "",
                 header: tuple[str, ...] = (), source: str = ""):
        values = np.asarray(values, dtype=float)
        if values.ndim != 1 or len(values) < 2:
            raise ValueError(f"ground motion {name!r}: needs at least 2 samples in a 1-D array")
        if not np.all(np.isfinite(values)):
            raise ValueError(f"ground motion {name!r}: values must be finite")
        dt = float(dt)
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"ground motion {name!r}: dt must be positive, got {dt!r}")
        self.values, self.dt, self.units = values, dt, str(units)
        self.name, self.header, self.source = name, tuple(header), source
        self._times = np.arange(len(values)) * dt

    # ------------------------------------------------------------------ properties
    @property
    def npts(self) -> int:
        return len(self.values)

    @property
    def times(self) -> np.ndarray:
        return self._times.copy()

    @property
    def duration(self) -> float:
        """Time of the last sample."""
        return float(self._times[-1])

    @property
    def pga(self) -> float:
        """Peak absolute acceleration, in `units`."""
        return float(np.max(np.abs(self.values)))

    @property
    def pga_time(self) -> float:
        return float(self._times[int(np.argmax(np.abs(self.values)))])

    # ------------------------------------------------------------------ transformations
    def _with(self, values, units=None, note="") -> GroundMotion:
        name = f"{self.name} {note}".strip()
        return GroundMotion(values, self.dt, units=units or self.units, name=name,
                            header=self.header, source=self.source)

    def scaled(self, factor: float) -> GroundMotion:
        """The record multiplied by `factor` (a new object)."""
        factor = float(factor)
        if not math.isfinite(factor):
            raise ValueError(f"ground motion {self.name!r}: scale factor must be finite")
        return self._with(self.values * factor, note=f"x {factor:g}")

    def in_model_units(self, g: float) -> GroundMotion:
        """The record converted from g to model units; `g` is standard gravity in those units
        (`G_MM` = 9806.65 for mm/s^2)."""
        if self.units.lower() != "g":
            raise ValueError(f"ground motion {self.name!r} is in {self.units!r}, not in g")
        g = float(g)
        if not (math.isfinite(g) and g > 0):
            raise ValueError(f"ground motion {self.name!r}: g must be positive, got {g!r}")
        return self._with(self.values * g, units="model")

    # ------------------------------------------------------------------ TimeSeries
    def __call__(self, t):
        return np.interp(t, self._times, self.values, left=0.0, right=0.0)

    def derivative(self, t):
        slopes = np.diff(self.values) / self.dt
        i = np.floor(np.asarray(t, dtype=float) / self.dt).astype(np.int64)
        inside = (i >= 0) & (i < len(slopes))
        return np.where(inside, slopes[np.clip(i, 0, len(slopes) - 1)], 0.0)

    def __repr__(self) -> str:
        return (f"GroundMotion({self.name!r}, npts={self.npts}, dt={self.dt:g} s, "
                f"PGA={self.pga:.4g} {self.units})")


def read_at2(path) -> GroundMotion:
    """Read a PEER AT2 acceleration file (values in g).

    Formats: the older PEER database (line 4 ``NPTS=  4000, DT= .01000 SEC``), NGA-West2 (the
    same ``NPTS=, DT=`` line) and NGA-West1 (``4000  0.0100  NPTS, DT``). Four header lines,
    then the values, any number to a line. Raises `ModelError` naming the file for a missing
    file, a header without NPTS/DT, a value that is not a number, units other than g, or a
    count of values that does not match NPTS.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="ascii", errors="replace")
    except OSError as exc:
        raise ModelError(f"AT2 file {path}: cannot read it ({exc.strerror or exc})") from None
    lines = text.splitlines()
    if len(lines) < 4:
        raise ModelError(f"AT2 file {path}: too short for a header ({len(lines)} lines; an AT2 "
                         "file has 4 header lines, then the values)")
    header = tuple(line.rstrip() for line in lines[:4])
    match = None
    for regex in _NPTS_DT:
        match = regex.search(header[3])
        if match:
            break
    if match is None:
        raise ModelError(f"AT2 file {path}: line 4 should give NPTS and DT (as "
                         f"'NPTS=  4000, DT= .01000 SEC'), found {header[3].strip()!r}")
    npts = int(match["npts"])
    try:
        dt = float(match["dt"])
    except ValueError:
        raise ModelError(f"AT2 file {path}: DT {match['dt']!r} is not a number") from None
    if not dt > 0:
        raise ModelError(f"AT2 file {path}: DT must be positive, got {dt!r}")
    units = _UNITS.search(" ".join(header[:3]))
    if units is None:
        log.warning("AT2 file %s: the header does not state units; taking g", path)
    elif units[1].rstrip(".,").upper() != "G":
        raise ModelError(f"AT2 file {path}: acceleration is in {units[1]!r}; this reader "
                         "expects units of g")
    values = []
    for number, line in enumerate(lines[4:], start=5):
        for token in line.split():
            try:
                values.append(float(token))
            except ValueError:
                raise ModelError(f"AT2 file {path}, line {number}: {token!r} is not a "
                                 "number") from None
    if len(values) != npts:
        raise ModelError(f"AT2 file {path}: the header says NPTS={npts} but the file holds "
                         f"{len(values)} values")
    name = header[1].strip()
    return GroundMotion(values, dt, units="g", name=name, header=header, source=str(path))


@dataclass(frozen=True)
class UniformExcitation:
    """Rigid ground motion along global axis `direction` (0 = X, 1 = Y, 2 = Z); `series`
    gives the ground acceleration in model units."""

    direction: int
    series: TimeSeries


def direction_index(direction, ndm: int) -> int:
    """0, 1 or 2 from ``"x"``, ``"y"``, ``"z"`` (or the index itself), checked against ndm."""
    if isinstance(direction, str) and direction.lower() in DIRECTIONS:
        index = DIRECTIONS.index(direction.lower())
    elif isinstance(direction, (int, np.integer)) and not isinstance(direction, bool):
        index = int(direction)
    else:
        raise ModelError(f"uniform excitation: direction must be one of "
                         f"{', '.join(DIRECTIONS[:ndm])}, got {direction!r}")
    if not 0 <= index < ndm:
        raise ModelError(f"uniform excitation: direction {direction!r} does not exist in a "
                         f"{ndm}D model (use {', '.join(DIRECTIONS[:ndm])})")
    return index


def excitation(direction, motion, ndm: int, g: float | None = None,
               factor: float = 1.0) -> UniformExcitation:
    """Build a `UniformExcitation`; a `GroundMotion` in g needs `g` (model units)."""
    index = direction_index(direction, ndm)
    if not isinstance(motion, TimeSeries):
        raise ModelError(f"uniform excitation along {DIRECTIONS[index]}: the motion must be a "
                         f"GroundMotion or a TimeSeries, got {type(motion).__name__}")
    if isinstance(motion, GroundMotion) and motion.units.lower() == "g":
        if g is None:
            raise ModelError(f"uniform excitation along {DIRECTIONS[index]}: the record "
                             f"{motion.name!r} is in g; give g= standard gravity in model "
                             "units (9806.65 for mm/s^2)")
        motion = motion.in_model_units(g)
    elif g is not None:
        raise ModelError(f"uniform excitation along {DIRECTIONS[index]}: g= converts a record "
                         "in g, but this motion is already in model units")
    if float(factor) != 1.0:
        motion = motion.scaled(factor) if isinstance(motion, GroundMotion) else \
            _Scaled(motion, float(factor))
    return UniformExcitation(index, motion)


class _Scaled(TimeSeries):
    def __init__(self, series: TimeSeries, factor: float):
        self.series, self.factor = series, factor

    def __call__(self, t):
        return self.factor * self.series(t)

    def derivative(self, t):
        return self.factor * self.series.derivative(t)


def influence_vector(domain, direction: int) -> np.ndarray:
    """Reduced influence vector r of a rigid unit translation along `direction`.

    The free DOFs are independent DOFs (no slaves), so a rigid translation gives them 1 on the
    translations along `direction` and 0 elsewhere; through ``T_f`` the slaves of rigid beams
    and equal-DOF constraints then follow the same rigid translation exactly.
    """
    free = domain.dofmap.free
    return (free % domain.ndf == direction).astype(float)


def ground_acceleration(domain, time: float) -> np.ndarray:
    """Sum of the excitations' accelerations at `time`, per global direction, shape (ndm,)."""
    out = np.zeros(domain.ndm)
    for exc in domain.model.excitations:
        out[exc.direction] += float(exc.series(time))
    return out


def effective_force(domain, time: float) -> np.ndarray:
    """Reduced effective earthquake force -M r a_g(time) of every excitation."""
    out = np.zeros(domain.nfree)
    for d, a in enumerate(domain.ground_acceleration_at(time).tolist()):
        if a:
            out -= a * domain.mass_influence(d)
    return out
