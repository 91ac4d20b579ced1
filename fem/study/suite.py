"""A record suite scaled to a target spectrum, run in both orientations and at bounding bearing
properties, every run labelled (`fem study suite`; the summary is `fem.study.summary`).

Suite files: a JSON list of ``{"name", "x", "y", "scale"}`` - a unique name, the PEER AT2 files
of the two horizontal components (paths relative to the suite file; ``y`` optional: a single
component), and ``scale`` (optional, default 1), the pair's factor when no target is given.

Target spectra (Sa in g against T in s): a CSV file of rows ``period, Sa`` (increasing
periods, linear in between, no extrapolation; a first row of text is a header), or the code
parameters ``SMS,SM1,TL`` giving the two-parameter shape of ASCE 7-22 section 11.4.6:
Sa = SMS (0.4 + 0.6 T / T0) below T0 = 0.2 SM1 / SMS, SMS up to TS = SM1 / SMS, SM1 / T up to
TL, SM1 TL / T^2 beyond.

The scaling rule (`scale_factors`; interfaces.md "fem study suite --json"): the spectra are
evaluated at the periods LO, LO + 0.01 s, ..., HI (`range_periods`); S_j is pair j's RotD100
spectrum (``combine="srss"``: its SRSS spectrum; a single component: its own Sa) at 5 %
damping. Step 1: f_j = mean(target) / mean(S_j) over those periods (each scaled pair matches the
target on average over the range). Step 2: c = max(1, max over the periods of target /
mean_j(f_j S_j)); the factors are F_j = c f_j, so the suite's mean scaled spectrum nowhere falls
below the target in the range and touches it at one period at least when c > 1. The factors,
the spectra, the target and the rule are stored in the study file (root attribute ``suite``).

Orientation 1 applies ``x`` along X and ``y`` along Y; orientation 2 swaps them. Each bound is
a factor on every friction coefficient of the bearing (the script's ``friction_factor``);
``nominal`` is 1.0 unless named otherwise. ``--scales`` multiply every pair's factor (an
incremental dynamic analysis).

Labels (`label`): ``ok`` - the run is complete and every limit its script declares (``LIMITS =
{response: (lower, upper, what)}``) is respected; ``limit`` - a declared limit was reached (a
value <= lower or >= upper), whether the run completed or stopped there (its converged steps
show it); ``failed`` - the run did not complete and no limit was reached: a numerical failure,
with its message.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fem.errors import FEMError
from fem.groundmotion import read_at2
from fem.study.runner import Study
from fem.study.variants import Variant

PERIOD_STEP = 0.01  # s, the sampling of the period range
DAMPING = 0.05
NEEDED = ("record_x", "record_y", "scale", "friction_factor", "direction")


class SuiteError(FEMError):
    """A suite, target, period range or bound that cannot be used as given."""


# ---------------------------------------------------------------------- suite files
@dataclass(frozen=True)
class SuiteEntry:
    """One pair of a suite: its name, the files of its X and Y components (y None: one
    component) and its own scale factor (used when no target is given)."""

    name: str
    x: Path
    y: Path | None = None
    scale: float = 1.0

    def motions(self):
        return [read_at2(self.x)] + ([read_at2(self.y)] if self.y is not None else [])


def read_suite(path) -> list[SuiteEntry]:
    """The entries of the suite file `path` (format in the module docstring)."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise SuiteError(f"suite file {path}: cannot read it ({exc})") from None
    if not isinstance(data, list) or not data:
        raise SuiteError(f"suite file {path}: expected a non-empty JSON list of "
                         '{"name", "x", "y", "scale"} objects')
    out, seen = [], set()
    for i, item in enumerate(data):
        where = f"suite file {path}, entry {i}"
        if not isinstance(item, dict) or not isinstance(item.get("name"), str) \
                or not isinstance(item.get("x"), str):
            raise SuiteError(f"{where}: needs \"name\" and \"x\" (strings), got {item!r}")
        unknown = set(item) - {"name", "x", "y", "scale"}
        if unknown:
            raise SuiteError(f"{where} ({item['name']}): unknown key {sorted(unknown)[0]!r} "
                             "(valid: name, x, y, scale)")
        name = item["name"]
        if not name or "/" in name or name in seen:
            raise SuiteError(f"{where}: name {name!r} must be non-empty, unique, without '/'")
        seen.add(name)
        scale = item.get("scale", 1.0)
        if isinstance(scale, bool) or not isinstance(scale, (int, float)) \
                or not (math.isfinite(scale) and scale > 0):
            raise SuiteError(f"{where} ({name}): scale must be a positive number, got "
                             f"{scale!r}")
        files = []
        for key in ("x", "y"):
            value = item.get(key)
            if value is None:
                files.append(None)
                continue
            if not isinstance(value, str):
                raise SuiteError(f"{where} ({name}): {key} must be a path, got {value!r}")
            file = (path.parent / value).resolve()
            if not file.is_file():
                raise SuiteError(f"{where} ({name}): record file {file} does not exist")
            files.append(file)
        out.append(SuiteEntry(name, files[0], files[1], float(scale)))
    return out


# ---------------------------------------------------------------------- target spectra
@dataclass(frozen=True)
class Target:
    """A target spectrum: Sa (g) at T (s) by `__call__`; `text` says what it is."""

    text: str
    periods: tuple = ()
    values: tuple = ()
    code: tuple = ()  # (SMS, SM1, TL)

    def __call__(self, T) -> np.ndarray:
        T = np.asarray(T, dtype=float)
        if self.code:
            sms, sm1, tl = self.code
            t0, ts = 0.2 * sm1 / sms, sm1 / sms
            with np.errstate(divide="ignore"):
                return np.where(T < t0, sms * (0.4 + 0.6 * T / t0),
                                np.where(T <= ts, sms,
                                         np.where(T <= tl, sm1 / T, sm1 * tl / T ** 2)))
        lo, hi = self.periods[0], self.periods[-1]
        if np.any(T < lo - 1e-12) or np.any(T > hi + 1e-12):
            raise SuiteError(f"target {self.text}: defined from {lo:g} to {hi:g} s, asked "
                             f"for {T.min():g} to {T.max():g} s")
        return np.interp(T, self.periods, self.values)

    def as_dict(self) -> dict:
        return {"text": self.text, "code": list(self.code), "periods_s": list(self.periods),
                "sa_g": list(self.values)}


def parse_target(text: str) -> Target:
    """``SMS,SM1,TL`` (three numbers) or the path of a CSV file of ``period, Sa`` rows."""
    parts = text.split(",")
    if len(parts) == 3 and not Path(text).exists():
        try:
            sms, sm1, tl = (float(p) for p in parts)
        except ValueError:
            raise SuiteError(f"--target {text!r}: expected SMS,SM1,TL (numbers, g, g, s) or a "
                             "CSV file of period (s), Sa (g)") from None
        if not all(math.isfinite(v) and v > 0 for v in (sms, sm1, tl)):
            raise SuiteError(f"--target {text!r}: SMS, SM1 and TL must be positive")
        return Target(f"ASCE 7 shape SMS={sms:g} g, SM1={sm1:g} g, TL={tl:g} s",
                      code=(sms, sm1, tl))
    return read_target_csv(text)


def read_target_csv(path) -> Target:
    path = Path(path)
    try:
        rows = list(csv.reader(path.read_text(encoding="utf-8").splitlines()))
    except (OSError, UnicodeDecodeError) as exc:
        raise SuiteError(f"target file {path}: cannot read it ({exc})") from None
    periods, values = [], []
    for number, row in enumerate(rows, start=1):
        if not row or not "".join(row).strip():
            continue
        try:
            T, sa = (float(x) for x in row[:2])
        except ValueError:
            if number == 1 and not periods:
                continue  # a header
            raise SuiteError(f"target file {path}, line {number}: expected 'period, Sa' "
                             f"(numbers), got {','.join(row)!r}") from None
        if not (math.isfinite(T) and math.isfinite(sa) and T >= 0 and sa > 0) \
                or (periods and T <= periods[-1]):
            raise SuiteError(f"target file {path}, line {number}: periods must increase and "
                             f"Sa be positive, got {T:g}, {sa:g}")
        periods.append(T)
        values.append(sa)
    if len(periods) < 2:
        raise SuiteError(f"target file {path}: needs at least two rows of period, Sa")
    return Target(f"file {path}", tuple(periods), tuple(values))


# ---------------------------------------------------------------------- period range
def effective_period(displacement: float, friction_factor: float = 1.0) -> float:
    """Effective period (s) of the paper's isolation system at the design displacement D (mm):
    T = 2 pi sqrt(D / (g F(D) / W)), F(D) on the bearing's monotonic loading curve (the
    paper's Table 1, `fem.models.oracle.LoadingCurve`) with its fast friction values, i.e. the
    secant stiffness at D (ASCE 7 eq. 17.5-2 with K_eff = F(D) / D)."""
    from fem.groundmotion import G_MM
    from fem.models.bearings import paper_bearing
    from fem.models.oracle import LoadingCurve, OracleError

    bearing = paper_bearing("velocity", W=1.0, friction_factor=friction_factor)
    curve = LoadingCurve.from_bearing(bearing, friction="fast")
    if not 0 < displacement < curve.u_end:
        raise SuiteError(f"design displacement {displacement:g} mm: must be between 0 and the "
                         f"bearing's capacity {curve.u_end:g} mm")
    try:
        force = float(curve.force(displacement))  # per unit weight (W = 1)
    except OracleError as exc:
        raise SuiteError(f"design displacement {displacement:g} mm: {exc}") from None
    return 2.0 * math.pi * math.sqrt(displacement / (G_MM * force))


def parse_period_range(text: str) -> tuple[float, float, str]:
    """``LO,HI`` (s), or ``D=<mm>``: 0.75 and 1.25 times `effective_period` at D. Returns
    (LO, HI, how)."""
    if text.strip().upper().startswith("D="):
        try:
            d = float(text.split("=", 1)[1])
        except ValueError:
            raise SuiteError(f"--period-range {text!r}: D=<design displacement, mm>") from None
        T = effective_period(d)
        return (round(0.75 * T, 2), round(1.25 * T, 2),
                f"0.75 and 1.25 x T_eff = {T:.3f} s of the paper's bearing at D = {d:g} mm "
                "(secant stiffness, fast friction), rounded to 0.01 s")
    try:
        lo, hi = (float(p) for p in text.split(","))
    except ValueError:
        raise SuiteError(f"--period-range {text!r}: expected LO,HI in s (or D=<mm>)") from None
    if not (0 < lo < hi and math.isfinite(hi)):
        raise SuiteError(f"--period-range {text!r}: needs 0 < LO < HI")
    return lo, hi, "given"


def range_periods(lo: float, hi: float) -> np.ndarray:
    """LO, LO + 0.01, ..., HI: the range sampled every `PERIOD_STEP` s, both ends included."""
    n = int(math.floor((hi - lo) / PERIOD_STEP + 1e-9))
    periods = lo + PERIOD_STEP * np.arange(n + 1)
    if hi - periods[-1] > 1e-9:
        periods = np.append(periods, hi)
    return np.round(periods, 10)


# ---------------------------------------------------------------------- scaling
def pair_spectrum(entry: SuiteEntry, periods, combine: str = "rotd100") -> np.ndarray:
    """The spectrum of `entry` the rule scales: RotD100 or SRSS (a single record: its Sa)."""
    from fem import spectrum

    values = spectrum.peaks(entry.motions(), periods, DAMPING)
    if len(values) == 1:
        return values[0]
    return values[2] if combine == "rotd100" else np.hypot(values[0], values[1])


def scale_factors(spectra: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, float]:
    """The rule of the module docstring: `spectra` (pairs, periods), `target` (periods) ->
    (F_j, c), with f_j = mean(target) / mean(S_j) and c the common raise."""
    spectra, target = np.asarray(spectra, float), np.asarray(target, float)
    f = target.mean() / spectra.mean(axis=1)
    mean = (f[:, None] * spectra).mean(axis=0)
    c = max(1.0, float(np.max(target / mean)))
    return c * f, c


# ---------------------------------------------------------------------- bounds
def parse_bounds(text: str | None) -> dict[str, float]:
    """``lower=0.8,upper=1.3`` -> {"lower": 0.8, "nominal": 1.0, "upper": 1.3}: nominal 1.0
    unless named; None -> {"nominal": 1.0}."""
    bounds = {}
    for item in (text or "").split(","):
        if not item.strip():
            continue
        name, sep, value = item.partition("=")
        name = name.strip()
        try:
            factor = float(value)
        except ValueError:
            factor = math.nan
        if not sep or not name.isidentifier() or not (math.isfinite(factor) and factor > 0):
            raise SuiteError(f"--bounds: expected name=factor (a positive number), got "
                             f"{item.strip()!r}")
        if name in bounds:
            raise SuiteError(f"--bounds: {name} given twice")
        bounds[name] = factor
    if "nominal" not in bounds and 1.0 not in bounds.values():
        bounds = {"nominal": 1.0, **bounds}
    return dict(sorted(bounds.items(), key=lambda kv: kv[1]))


# ---------------------------------------------------------------------- the study
@dataclass
class Scaling:
    """What the rule gave: the periods (s), target values (g), each entry's spectrum (g), the
    unscaled-rule factors f_j, the raise c and the final factors F_j."""

    periods: np.ndarray
    target: np.ndarray
    spectra: dict
    matched: dict
    raised: float
    factors: dict


def scale_suite(entries, target: Target | None, lo: float, hi: float,
                combine: str = "rotd100") -> Scaling:
    """Spectra and factors of `entries` (no target: each entry's own ``scale``)."""
    periods = range_periods(lo, hi)
    spectra = {e.name: pair_spectrum(e, periods, combine) for e in entries}
    if target is None:
        factors = {e.name: e.scale for e in entries}
        return Scaling(periods, np.full(len(periods), math.nan), spectra, factors, 1.0,
                       factors)
    values = target(periods)
    final, c = scale_factors(np.array(list(spectra.values())), values)
    names = list(spectra)
    return Scaling(periods, values, spectra, {n: float(f / c) for n, f in zip(names, final,
                                                                              strict=True)},
                   c, {n: float(f) for n, f in zip(names, final, strict=True)})


def suite_variants(entries, factors: dict, bounds: dict, orientations: int = 2,
                   scales=None) -> tuple[list[Variant], dict]:
    """The variants (pair x orientation x bound x scale) and, by variant name, what each is:
    record, bound, orientation, scale (of --scales, None without) and scale_factor."""
    variants, about = [], {}
    for e in entries:
        for orientation in range(1, orientations + 1):
            if e.y is None:
                files = {"direction": "x" if orientation == 1 else "y",
                         "record_x": str(e.x) if orientation == 1 else None,
                         "record_y": str(e.x) if orientation == 2 else None}
            else:
                a, b = (e.x, e.y) if orientation == 1 else (e.y, e.x)
                files = {"direction": "xy", "record_x": str(a), "record_y": str(b)}
            for bound, friction in bounds.items():
                for s in (scales or [None]):
                    factor = factors[e.name] * (1.0 if s is None else s)
                    name = f"{e.name}_o{orientation}_{bound}" + ("" if s is None
                                                                  else f"_s{s:g}")
                    variants.append(Variant(name, {**files, "scale": factor,
                                                   "friction_factor": friction}))
                    about[name] = {"record": e.name, "bound": bound,
                                   "orientation": orientation, "scale": s,
                                   "scale_factor": factor}
    return variants, about


def suite_study(script, entries, scaling: Scaling, bounds: dict, orientations: int = 2,
                scales=None, fixed: dict | None = None, *, target: Target | None = None,
                period_range=(None, None, ""), combine: str = "rotd100") -> Study:
    """The `Study` of a suite; its root attribute ``suite`` stores the scaling and labels'
    inputs (`suite_record`)."""
    from fem.script import load_script

    loaded = load_script(script)
    missing = [p for p in NEEDED if p not in loaded.parameters]
    if missing:
        raise SuiteError(f"script {script}: fem study suite needs the parameters "
                         f"{', '.join(NEEDED)}; it has no {', '.join(missing)}")
    fixed = dict(fixed or {})
    variants, about = suite_variants(entries, scaling.factors, bounds, orientations, scales)
    if "duration" in loaded.parameters and "duration" not in fixed:
        lengths = {e.name: max(m.duration for m in e.motions()) for e in entries}
        variants = [Variant(v.name, {**v.parameters,
                                     "duration": round(lengths[about[v.name]["record"]], 6)})
                    for v in variants]
    record = {"rule": RULE, "combine": combine, "damping": DAMPING,
              "target": target.as_dict() if target else None,
              "period_range": list(period_range), "periods_s": scaling.periods.tolist(),
              "target_g": scaling.target.tolist(),
              "spectra_g": {k: v.tolist() for k, v in scaling.spectra.items()},
              "matched_factors": scaling.matched, "raise": scaling.raised,
              "factors": scaling.factors, "bounds": bounds, "orientations": orientations,
              "scales": list(scales) if scales else None,
              "entries": {e.name: {"x": str(e.x), "y": str(e.y) if e.y else None,
                                   "scale": e.scale} for e in entries},
              "limits": limits_of(loaded.module), "variants": about}
    return Study(Path(script), variants, fixed, preset="suite",
                 attrs={"suite": json.dumps(_json_safe(record))})


RULE = ("each pair's spectrum (combine) at the periods LO, LO + 0.01, ..., HI: f_j = "
        "mean(target) / mean(S_j); c = max(1, max(target / mean_j(f_j S_j))); factor F_j = "
        "c f_j (times the --scales value)")


def _json_safe(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    return x


# ---------------------------------------------------------------------- labels
def limits_of(module) -> dict:
    """The script's ``LIMITS`` ({response: (lower, upper, what)}), checked."""
    limits = getattr(module, "LIMITS", {})
    out = {}
    if not isinstance(limits, dict):
        raise SuiteError("the script's LIMITS must be a dict {response: (lower, upper, what)}")
    for name, value in limits.items():
        try:
            lower, upper, what = value
        except (TypeError, ValueError):
            raise SuiteError(f"LIMITS[{name!r}]: expected (lower, upper, what), got "
                             f"{value!r}") from None
        out[name] = [lower, upper, str(what)]
    return out


def passed_limits(results, limits: dict) -> list[str]:
    """The limits that the run `results` (a `Results`) reached: "what (response = value)"."""
    found = []
    names = results.responses
    for name, (lower, upper, what) in limits.items():
        if name not in names:
            continue
        values = np.asarray(results.series(name).values, dtype=float)
        values = values[np.isfinite(values)]
        if not len(values):
            continue
        if upper is not None and values.max() >= upper:
            found.append(f"{what} ({name} = {values.max():.4g} >= {upper:g})")
        elif lower is not None and values.min() <= lower:
            found.append(f"{what} ({name} = {values.min():.4g} <= {lower:g})")
    return found


def label(status: str, passed: list[str]) -> str | None:
    """ok, limit or failed (None: not run to an end, e.g. pending or interrupted)."""
    if passed:
        return "limit"
    if status == "complete":
        return "ok"
    return "failed" if status == "failed" else None
