"""Benchmark runner (by hand): CPU and wall time of the building models, one table.

    .venv/bin/python bench/run.py [--quick] [--repeats N] [--duration S] [--only NAME ...]
                                  [--reference]
    .venv/bin/python bench/run.py --end-to-end [--repeats N] [--only NAME ...]

Cases (a case whose script or element type is missing on this branch is skipped and listed):

* ``sdof``: models/scripts/isolated_sdof.py (one bearing, El Centro 180 x 2.15, dt 0.005 s);
  ``sdof-triple``: the same on the native ``triple_fp`` element;
* ``building-x``, ``building-xy-8``, ``building-xy-64``, ``building-xy-circle``:
  models/scripts/shear_building.py (four series bearings) along X, and along X and Y with 8 or
  64 restrainer gaps or the circular gap;
* ``building-x-triple``: the same building on the native ``triple_fp`` element;
* ``cyclic``: models/scripts/cyclic_test.py (displacement-controlled, 140 mm, 2 cycles);
* ``building-x-dt001``, ``building-x-triple-dt001``: ``building-x`` and ``building-x-triple``
  at dt = 0.001 s;
* ``building-x-fast``, ``building-x-triple-fast``: ``building-x`` and ``building-x-triple``
  with constant friction at the fast values (friction=fast), the problem OpenSees is timed on;
* ``opensees-x``: that building on four OpenSees ``TripleFrictionPendulum`` elements (constant
  friction, bench/opensees_building.py) when ``openseespy`` is importable (the optional
  ``bench`` extra); ``opensees-x-velocity``: the same with velocity-dependent friction, which
  is reported as not converging rather than timed when it fails. (With constant friction at
  the slow values, friction=single, El Centro x 2.15 drives the bearing past its 166 mm
  capacity: the real bearing, ``triple_fp`` and OpenSees alike, hits its full stop near
  5.8 s, bearings uplift and neither program reaches 40 s; the series model, inner element
  unlimited, goes on to 218 mm.)
* ``reference`` (with ``--reference``, run once): ``building-x-triple-fast`` at
  dt = REFERENCE_DT, the converged value each case's peak is compared with (``|peak - ref|``).

Every repeat of every case runs in a fresh Python process (so the peak resident memory,
``ru_maxrss``, is that case's), cases interleaved within each round of repeats; the table gives
medians. The scripts run with an in-memory session (no results file): the times are those of the
model, its gravity stage and its analysis. "CPU" is the process CPU time of the analysis
stages (``time.process_time``; on a loaded shared machine wall time includes waiting for a
core). Newton iterations count every iteration of every solve, failed attempts included;
``fail`` is the number of failed attempts (each retried by the next fallback).

``--end-to-end`` (`end_to_end`) times whole processes instead, as a user runs them: for each
case, the CPU (user + system, of the child process) of ``fem run SCRIPT --out FILE`` (every
named response and recorder of the script written), of the same run over 0.01 s of record (the
fixed start-up: imports, model, kernels loaded from the cache, gravity, file), and of the
analysis stage alone recording nothing (the in-memory worker above, no peaks kept); per step,
the recording run's CPU beyond the start-up against the analysis alone; beside them the CPU of
``fem --version``, of ``python -c "import numpy, scipy, h5py, numba"`` and, for the paper
building, of OpenSees's whole process (``--worker opensees-x``: Python, openseespy, the model,
gravity and the earthquake). Warm caches: the package's bytecode is compiled first
(``compileall``, as an installed package has it), and a first round, not counted, fills the
kernel cache. Repeats are interleaved, medians reported, with the load average before and
after.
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
for _name in ("building-x", "building-x-triple"):
    _script, _params, _peaks, _element = CASES[_name]
    CASES[_name + "-dt001"] = (_script, _params | {"dt": 0.001}, _peaks, _element)
    CASES[_name + "-fast"] = (_script, _params | {"friction": "fast"}, _peaks, _element)
OPENSEES = {"opensees-x": "fast", "opensees-x-velocity": "velocity"}  # name -> friction
RATIOS = {"building-x-fast": "opensees-x", "building-x-triple-fast": "opensees-x"}
REFERENCE_DT = 0.0005  # s
CASES["reference"] = (*CASES["building-x-triple-fast"][:1],
                      CASES["building-x-triple-fast"][1] | {"dt": REFERENCE_DT},
                      *CASES["building-x-triple-fast"][2:])
DYNAMIC = {"isolated_sdof.py", "shear_building.py"}  # scripts with a `duration` parameter


class BenchSession:
    """The session an input script receives (docs/scripts.md), keeping nothing but the counts:
    steps, CPU and wall time of each stage, and the signed peaks (largest magnitude) of a few
    named responses."""

    def __init__(self, peak_names):
        self.peaks = dict.fromkeys(peak_names, 0.0)  # none: the analysis records nothing
        self.stages, self.analyses = [], []

    def start(self, model, recorders=(), **_):
        from fem.responses import StateView

        self.view = StateView
        self.responses = [model.responses[n] for n in self.peaks if n in model.responses]
        return [self] if self.responses else []

    def record(self, domain) -> None:
        view, peaks = self.view(domain), self.peaks
        for response in self.responses:
            value = float(response.evaluate(view))
            if abs(value) > abs(peaks[response.name]):
                peaks[response.name] = value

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
    if name in OPENSEES:
        from opensees_building import OpenSeesMissing, import_opensees

        try:
            import_opensees()
        except OpenSeesMissing as exc:
            return f"{exc} (`pip install .[bench]`)"
        return None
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


def worker(name: str, duration: float | None, profile: str | None, peaks: bool = True) -> dict:
    """One run of case `name` in this process; the measurements as a dict."""
    if name in OPENSEES:
        from opensees_building import run

        out = run(OPENSEES[name], duration=40.0 if duration is None else float(duration))
        return out | {"case": name, "maxrss_mb": _maxrss_mb()}
    from fem.script import load_script

    script_name, params, peak_names, _ = CASES[name]
    script = load_script(SCRIPTS / script_name)
    params = dict(params)
    if duration is not None:
        if script_name in DYNAMIC:
            params["duration"] = float(duration)
        elif script_name == "cyclic_test.py":
            params["cycles"] = max(1, round(duration / 10.0))
    values = script.resolve(params)
    session = BenchSession(peak_names if peaks else ())
    cpu, wall = time.process_time(), time.perf_counter()
    if profile:
        import cProfile

        cProfile.runctx("script.module.run(session, **values)", globals(),
                        {"script": script, "session": session, "values": values}, profile)
    else:
        script.module.run(session, **values)
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    if script_name == "shear_building.py":
        stages = {stage[0]: stage[1] for stage in session.stages}
        extra = {"cpu_gravity": stages["gravity"], "cpu_build": cpu - sum(stages.values())}
    else:
        extra = {}
    last = session.stages[-1]
    analysis = session.analyses[-1]
    its, fails = newton_counts(analysis)
    steps = analysis.step
    return {
        "case": name, "steps": steps, "iterations": its, "failed": fails,
        "cpu_total": cpu, "wall_total": wall, "cpu": last[1], "wall": last[2],
        "maxrss_mb": _maxrss_mb(), "peak": session.peaks.get(peak_names[0], math.nan),
        "peaks": session.peaks,
    } | extra


def _maxrss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def run_case(name: str, duration: float | None, peaks: bool = True) -> dict:
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", name]
    if duration is not None:
        cmd += ["--duration", repr(duration)]
    if not peaks:
        cmd += ["--no-peaks"]
    out = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    lines = [line for line in out.stdout.splitlines() if line.startswith("{")]
    if out.returncode != 0 or not lines:
        return {"case": name, "error": _last_error(out.stderr)}
    result = json.loads(lines[-1])
    if name in OPENSEES:  # the element's own warning: its internal iteration did not converge
        result["element_warnings"] = out.stderr.count("has not converged")
    return result


def _last_error(stderr: str) -> str:
    """The last line of a failed worker's traceback (the exception), shortened."""
    lines = [line for line in stderr.strip().splitlines() if line.strip()]
    return (lines[-1] if lines else "no output")[:400]


def table(results: dict[str, list[dict]], reference: float | None = None) -> str:
    head = ("| case | steps | Newton its | its/step | failed | CPU s | wall s | CPU us/step | "
            "CPU us/it | peak RSS MB | peak displacement mm | abs(peak - ref) mm |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for name, runs in results.items():
        runs = [r for r in runs if "error" not in r]
        if not runs:
            lines.append(f"| {name} | did not run to the end: {results[name][0]['error']} |")
            continue
        med = {k: statistics.median(r[k] for r in runs)
               for k in ("cpu", "wall", "maxrss_mb")}
        r = runs[0]
        steps, its = r["steps"], r["iterations"]
        lines.append(
            f"| {name} | {steps} | {its} | {its / max(steps, 1):.2f} | {r['failed']} | "
            f"{med['cpu']:.2f} | {med['wall']:.2f} | {1e6 * med['cpu'] / max(steps, 1):.0f} | "
            f"{1e6 * med['cpu'] / max(its, 1):.0f} | {med['maxrss_mb']:.0f} | "
            f"{r['peak']:.3f} | "
            + (f"{abs(abs(r['peak']) - abs(reference)):.3f} |" if reference else "- |"))
    return "\n".join(lines)


END_TO_END = ("building-x-triple-fast", "building-x-fast", "sdof")  # scripts with a duration
FEM = Path(sys.executable).with_name("fem")


def _child_cpu(cmd: list[str]) -> tuple[float, str]:
    """(user + system CPU s, stdout) of running `cmd` to its end; ValueError if it fails."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if out.returncode != 0:
        raise ValueError(f"{' '.join(cmd)}: {_last_error(out.stderr)}")
    return (after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime), out.stdout


def _fem_run(name: str, folder: Path, duration: float | None) -> list[str]:
    script, params, _, _ = CASES[name]
    params = dict(params) | ({} if duration is None else {"duration": duration})
    sets = [arg for k, v in params.items() for arg in ("--set", f"{k}={v}")]
    return [str(FEM), "run", str(SCRIPTS / script), *sets, "--out", str(folder / f"{name}.h5"),
            "-q"]


def end_to_end(names: list[str], repeats: int) -> list[str]:
    """The whole-process table (module docstring, ``--end-to-end``); its lines."""
    import tempfile

    names = [n for n in names if n in CASES and CASES[n][0] in DYNAMIC] or list(END_TO_END)
    fixed = {"fem --version": [str(FEM), "--version"],
             "import numpy, scipy, h5py, numba": [sys.executable, "-c",
                                                  "import numpy, scipy, h5py, numba"]}
    opensees = missing("opensees-x") is None
    if opensees:
        fixed["OpenSees whole process (opensees-x)"] = [
            sys.executable, str(Path(__file__).resolve()), "--worker", "opensees-x"]
    # bytecode as an installed package has it (pip compiles it; an editable install writes it
    # on first import, unless PYTHONDONTWRITEBYTECODE is set, as on the project's machine,
    # where every process would otherwise compile the package's sources: about 0.3 s CPU)
    subprocess.run([sys.executable, "-m", "compileall", "-q", *(str(ROOT / d) for d in (
        "fem", "elements", "materials", "integrators", "models"))], check=True,
        capture_output=True)
    cpu: dict = {}
    steps: dict = {}
    load_before = ", ".join(f"{x:.1f}" for x in _loadavg())
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for k in range(repeats + 1):  # round 0 warms the kernel cache, not counted
            for label, cmd in fixed.items():
                cpu.setdefault(label, []).append(_child_cpu(cmd)[0])
            for name in names:
                full, text = _child_cpu(_fem_run(name, folder, None))
                steps[name] = int(text.rsplit(",", 1)[-1].split()[0])
                start, _ = _child_cpu(_fem_run(name, folder, 0.01))
                alone = run_case(name, None, peaks=False)
                if "error" in alone:
                    raise ValueError(f"{name}: {alone['error']}")
                for key, value in (("run", full), ("start", start), ("alone", alone["cpu"])):
                    cpu.setdefault((name, key), []).append(value)
                print(f"round {k}/{repeats} {name}: fem run {full:.2f} s, start-up {start:.2f} s,"
                      f" analysis alone {alone['cpu']:.2f} s", file=sys.stderr)
    med = {key: statistics.median(v[1:]) for key, v in cpu.items()}
    lines = ["| process | CPU s |", "|---|---|"]
    lines += [f"| {label} | {med[label]:.2f} |" for label in fixed]
    imports = med["import numpy, scipy, h5py, numba"]
    lines += ["", "| case | steps | fem run CPU s | start-up (0.01 s run) CPU s | "
              "start-up - imports s | analysis alone CPU s | recording run us/step | "
              "analysis alone us/step | ratio | fem run / OpenSees |", "|" + "---|" * 10]
    for name in names:
        run, start, alone = (med[(name, k)] for k in ("run", "start", "alone"))
        n = steps[name]
        per_step, alone_step = (run - start) / n, alone / n
        versus = (f"{run / med['OpenSees whole process (opensees-x)']:.2f}"
                  if opensees and name in RATIOS else "-")
        lines.append(f"| {name} | {n} | {run:.2f} | {start:.2f} | {start - imports:.2f} | "
                     f"{alone:.2f} | "
                     f"{1e6 * per_step:.0f} | {1e6 * alone_step:.0f} | "
                     f"{per_step / alone_step:.2f} | {versus} |")
    load = ", ".join(f"{x:.1f}" for x in _loadavg())
    return [f"python {sys.version.split()[0]}; {repeats} repeats (median, after a warm-up "
            f"round); load average {load_before} before, {load} after", *lines]


def ratios(results: dict[str, list[dict]]) -> list[str]:
    """CPU ours / OpenSees (medians) where both ran, with both peaks."""
    out = []
    for ours, theirs in RATIOS.items():
        a = [r for r in results.get(ours, []) if "error" not in r]
        b = [r for r in results.get(theirs, []) if "error" not in r]
        if a and b:
            ca, cb = (statistics.median(r["cpu"] for r in x) for x in (a, b))
            pa, pb = a[0]["peaks"], b[0]["peaks"]
            out.append(f"CPU {ours} / {theirs}: {ca / cb:.2f} ({ca:.2f} s / {cb:.2f} s); peaks "
                       + ", ".join(f"{k} {pa[k]:.3f} / {pb[k]:.3f}" for k in ALONG_X))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="5 s of record (1 cycle of the cyclic test), 3 repeats")
    ap.add_argument("--repeats", type=int, default=None, help="repeats per case (default 5)")
    ap.add_argument("--duration", type=float, default=None, help="seconds of record")
    ap.add_argument("--only", nargs="*", default=None, help="case names to run")
    ap.add_argument("--reference", action="store_true",
                    help=f"also run `reference` once (dt = {REFERENCE_DT} s) and print "
                         "abs(peak - ref)")
    ap.add_argument("--profile", default=None, help="with --worker: write cProfile stats here")
    ap.add_argument("--end-to-end", action="store_true",
                    help="whole `fem run` processes (CPU) against the analysis alone, "
                         "start-up, `fem --version` and OpenSees's whole process")
    ap.add_argument("--worker", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--no-peaks", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        print(json.dumps(worker(args.worker, args.duration, args.profile,
                                peaks=not args.no_peaks)))
        return 0
    if args.end_to_end:
        print("\n".join(end_to_end(args.only or [], args.repeats or 3)))
        return 0
    duration = args.duration if args.duration is not None else (5.0 if args.quick else None)
    repeats = args.repeats or (3 if args.quick else 5)
    known = [n for n in CASES if n != "reference"] + list(OPENSEES)
    names = args.only or known
    unknown = [n for n in names if n not in known]
    if unknown:
        ap.error(f"unknown case {unknown[0]!r} (cases: {', '.join(known)})")
    skipped = {n: why for n in names if (why := missing(n))}
    runnable = [n for n in names if n not in skipped]
    results: dict[str, list[dict]] = {n: [] for n in runnable}
    reference = None
    if args.reference:
        ref = run_case("reference", duration)
        if "error" in ref:
            print(f"reference (dt = {REFERENCE_DT} s) did not run to the end: {ref['error']}")
        else:
            reference = ref["peak"]
            print(f"reference (dt = {REFERENCE_DT} s): peak isolation displacement "
                  f"{reference:.3f} mm, CPU {ref['cpu']:.1f} s", file=sys.stderr)
    for k in range(repeats):  # rounds: every case once per round, so load changes hit all
        for name in runnable:
            if results[name] and "error" in results[name][0]:
                continue  # a case that failed is reported once, not repeated
            result = run_case(name, duration)
            results[name].append(result)
            print(f"round {k + 1}/{repeats} {name}: "
                  + (f"CPU {result['cpu']:.2f} s" if "cpu" in result else result["error"]),
                  file=sys.stderr)
    load = ", ".join(f"{x:.1f}" for x in _loadavg())
    print(f"python {sys.version.split()[0]}; {repeats} repeats (median), record "
          f"{'full' if duration is None else f'{duration:g} s'}; load average {load}")
    print(table(results, reference))
    if reference is not None:
        print(f"ref: peak isolation displacement of `reference` (dt = {REFERENCE_DT} s) "
              f"{reference:.3f} mm")
    for line in ratios(results):
        print(line)
    for name in OPENSEES:
        for r in results.get(name, [])[:1]:
            if "error" in r:
                continue
            print(f"{name}: fallbacks needed {r.get('fallbacks', {})}, element warnings "
                  f"{r.get('element_warnings', 0)}, build {r.get('cpu_build', 0):.4f} s, "
                  f"gravity {r.get('cpu_gravity', 0):.4f} s CPU")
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
