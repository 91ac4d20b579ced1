"""Benchmark runner (by hand): CPU and wall time of the Figure 4 assembly models, one table.

    .venv/bin/python bench/run.py [--quick] [--repeats N] [--duration S] [--only NAME ...]

Cases (a case whose script or element type is missing on this branch is skipped and listed):

* ``sdof``: models/scripts/isolated_sdof.py (one bearing, El Centro 180 x 2.15, dt 0.005 s);
  ``sdof-triple``: the same on the native ``triple_fp`` element;
* ``building-x``, ``building-xy-8``, ``building-xy-64``, ``building-xy-circle``:
  models/scripts/shear_building.py (four series bearings) along X, and along X and Y with 8 or
  64 restrainer gaps or the circular gap;
* ``building-x-triple``: the same building on the native ``triple_fp`` element;
* ``cyclic``: models/scripts/cyclic_test.py (displacement-controlled, 140 mm, 2 cycles);
* ``opensees-x``: the building on four OpenSees ``TripleFrictionPendulum`` elements (constant
  friction) when ``openseespy`` is importable (the optional ``bench`` extra, Python >= 3.12).

Every repeat of every case runs in a fresh Python process (so the peak resident memory,
``ru_maxrss``, is that case's), cases interleaved within each round of repeats; the table gives
medians. The scripts run with an in-memory session (no results file): the times are those of the
model, its gravity stage and its analysis. "CPU" is the process CPU time of the analysis
stages (``time.process_time``; on a loaded shared machine wall time includes waiting for a
core). Newton iterations count every iteration of every solve, failed attempts included;
``fail`` is the number of failed attempts (each retried by the next fallback).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCRIPTS = ROOT / "models" / "scripts"

# name -> (script, parameters, peak responses (the first is the table's), needs element type)
ALONG_X = ("isolator_displacement_x", "roof_acceleration_x", "drift_x")
PLAN = ("isolator_displacement", "roof_acceleration", "drift")
CASES = {
    "sdof": ("isolated_sdof.py", {}, ALONG_X, None),
    "sdof-triple": ("isolated_sdof.py", {"bearing": "triple"}, ALONG_X, "triple_fp"),
    "building-x": ("shear_building.py", {"direction": "x"}, ALONG_X, None),
    "building-x-triple": ("shear_building.py", {"direction": "x", "bearing": "triple"},
                          ALONG_X, "triple_fp"),
    "building-xy-8": ("shear_building.py", {"direction": "xy", "gaps": 8}, PLAN, None),
    "building-xy-64": ("shear_building.py", {"direction": "xy", "gaps": 64}, PLAN, None),
    "building-xy-circle": ("shear_building.py", {"direction": "xy", "gaps": "circle"}, PLAN,
                           None),
    "cyclic": ("cyclic_test.py", {}, ("bearing_displacement", "bearing_force_ratio"), None),
}
DYNAMIC = {"isolated_sdof.py", "shear_building.py"}  # scripts with a `duration` parameter


class BenchSession:
    """The session an input script receives (docs/scripts.md), keeping nothing but the counts:
    steps, CPU and wall time of each stage, and the signed peaks (largest magnitude) of a few
    named responses."""

    def __init__(self, peak_names):
        self.peaks = dict.fromkeys(peak_names, 0.0)
        self.stages, self.analyses = [], []

    def start(self, model, recorders=(), **_):
        self.responses = [model.responses[n] for n in self.peaks if n in model.responses]
        return [self]

    def record(self, domain) -> None:
        from fem.responses import StateView

        view = StateView(domain)
        for response in self.responses:
            value = float(response.evaluate(view))
            if abs(value) > abs(self.peaks[response.name]):
                self.peaks[response.name] = value

    @contextlib.contextmanager
    def stage(self, name, analysis=None, **_):
        cpu, wall = time.process_time(), time.perf_counter()
        yield lambda fraction: None
        self.stages.append((name, time.process_time() - cpu, time.perf_counter() - wall))
        if analysis is not None:
            self.analyses.append(analysis)


def newton_counts(analysis) -> tuple[int, int]:
    """(iterations, failed solves) of every algorithm of a `TransientAnalysis`."""
    its = fails = 0
    for algorithm in [analysis.algorithm, *analysis.fallbacks]:
        its += getattr(algorithm, "iterations_total", 0)
        fails += getattr(algorithm, "failures", 0)
    return its, fails


def missing(name: str) -> str | None:
    """Why case `name` cannot run here, or None."""
    if name == "opensees-x":
        try:
            import openseespy.opensees  # noqa: F401
        except ImportError:
            return "openseespy not importable (needs Python >= 3.12; `pip install .[bench]`)"
        return "the OpenSees model is not written yet"
    script, _, _, element = CASES[name]
    if not (SCRIPTS / script).is_file():
        return f"models/scripts/{script} not on this branch"
    if element is not None:
        from fem import registry

        try:
            registry.get(element)
        except Exception:  # noqa: BLE001 - any lookup failure means "not available"
            return f"element type {element!r} not on this branch"
    return None


def line_search_first() -> None:
    """Make Newton with a line search the default algorithm of `TransientAnalysis` in this
    process (the fallbacks stay the default ones), to measure that choice on the scripts."""
    import fem.transient
    from fem.algorithms import Newton

    init = fem.transient.TransientAnalysis.__init__

    def patched(self, model, integrator=None, algorithm=None, *args, **kwargs):
        init(self, model, integrator, algorithm or Newton(line_search=True), *args, **kwargs)

    fem.transient.TransientAnalysis.__init__ = patched


def worker(name: str, duration: float | None, profile: str | None,
           line_search: bool = False) -> dict:
    """One run of case `name` in this process; the measurements as a dict."""
    from fem.script import load_script

    if line_search:
        line_search_first()

    script_name, params, peak_names, _ = CASES[name]
    script = load_script(SCRIPTS / script_name)
    params = dict(params)
    if duration is not None:
        if script_name in DYNAMIC:
            params["duration"] = float(duration)
        elif script_name == "cyclic_test.py":
            params["cycles"] = max(1, round(duration / 10.0))
    values = script.resolve(params)
    session = BenchSession(peak_names)
    cpu, wall = time.process_time(), time.perf_counter()
    if profile:
        import cProfile

        cProfile.runctx("script.module.run(session, **values)", globals(),
                        {"script": script, "session": session, "values": values}, profile)
    else:
        script.module.run(session, **values)
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    last = session.stages[-1]
    analysis = session.analyses[-1]
    its, fails = newton_counts(analysis)
    steps = analysis.step
    return {
        "case": name, "steps": steps, "iterations": its, "failed": fails,
        "cpu_total": cpu, "wall_total": wall, "cpu": last[1], "wall": last[2],
        "maxrss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        "peak": session.peaks[peak_names[0]], "peaks": session.peaks,
    }


def run_case(name: str, duration: float | None, line_search: bool) -> dict:
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", name]
    if duration is not None:
        cmd += ["--duration", repr(duration)]
    if line_search:
        cmd += ["--line-search-first"]
    out = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    if out.returncode != 0:
        raise RuntimeError(f"case {name} failed:\n{out.stderr[-3000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def table(results: dict[str, list[dict]]) -> str:
    head = ("| case | steps | Newton its | its/step | failed | CPU s | wall s | CPU us/step | "
            "CPU us/it | peak RSS MB | peak displacement mm |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for name, runs in results.items():
        med = {k: statistics.median(r[k] for r in runs)
               for k in ("cpu", "wall", "maxrss_mb")}
        r = runs[0]
        steps, its = r["steps"], r["iterations"]
        lines.append(
            f"| {name} | {steps} | {its} | {its / max(steps, 1):.2f} | {r['failed']} | "
            f"{med['cpu']:.2f} | {med['wall']:.2f} | {1e6 * med['cpu'] / max(steps, 1):.0f} | "
            f"{1e6 * med['cpu'] / max(its, 1):.0f} | {med['maxrss_mb']:.0f} | "
            f"{r['peak']:.3f} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="5 s of record (1 cycle of the cyclic test), 3 repeats")
    ap.add_argument("--repeats", type=int, default=None, help="repeats per case (default 5)")
    ap.add_argument("--duration", type=float, default=None, help="seconds of record")
    ap.add_argument("--only", nargs="*", default=None, help="case names to run")
    ap.add_argument("--line-search-first", action="store_true",
                    help="Newton with a line search as the transient default (fallbacks as "
                         "they are)")
    ap.add_argument("--profile", default=None, help="with --worker: write cProfile stats here")
    ap.add_argument("--worker", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        print(json.dumps(worker(args.worker, args.duration, args.profile,
                                args.line_search_first)))
        return 0
    duration = args.duration if args.duration is not None else (5.0 if args.quick else None)
    repeats = args.repeats or (3 if args.quick else 5)
    names = args.only or [*CASES, "opensees-x"]
    unknown = [n for n in names if n not in CASES and n != "opensees-x"]
    if unknown:
        ap.error(f"unknown case {unknown[0]!r} (cases: {', '.join(CASES)}, opensees-x)")
    skipped = {n: why for n in names if (why := missing(n))}
    runnable = [n for n in names if n not in skipped]
    results: dict[str, list[dict]] = {n: [] for n in runnable}
    for k in range(repeats):  # rounds: every case once per round, so load changes hit all
        for name in runnable:
            results[name].append(run_case(name, duration, args.line_search_first))
            print(f"round {k + 1}/{repeats} {name}: CPU {results[name][-1]['cpu']:.2f} s",
                  file=sys.stderr)
    load = ", ".join(f"{x:.1f}" for x in _loadavg())
    print(f"python {sys.version.split()[0]}; {repeats} repeats (median), record "
          f"{'full' if duration is None else f'{duration:g} s'}; load average {load}"
          + ("; Newton with line search first" if args.line_search_first else ""))
    print(table(results))
    for name, why in skipped.items():
        print(f"skipped {name}: {why}")
    return 0


def _loadavg():
    try:
        import os

        return os.getloadavg()
    except OSError:
        return (math.nan,) * 3


if __name__ == "__main__":
    sys.exit(main())
