"""Benchmark (by hand): the per-step cost of the parts of a transient step, in microseconds.

    .venv/bin/python bench/step_parts.py [case ...]     (cases of bench/run.py; default
                                                         building-x-triple-fast)
    .venv/bin/python bench/step_parts.py --demo [--set NAME=VALUE ...]

Runs the whole case (its in-memory session, as bench/run.py) or ``fem demo`` (the HDF5 results
file every named response and recorder of models/scripts/shear_building.py goes to) with a
thread CPU timer (``time.thread_time``, unlike wall time not inflated by other load) around the
driver's step (`TransientAnalysis._advance`) and its parts: the Newton solves, the predictor
(``new_step``, with the external load), the commit, the recording. A timer costs ~0.4 us per
reading, which falls on the part and the parts around it; the parts run as in a real
analysis (caches cold after the Newton iterations), so they cost more than each repeated on
its own.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import run as bench  # noqa: E402

PARTS = [  # (module, class or None, attribute, label)
    ("fem.transient", "TransientAnalysis", "_advance", "step"),
    ("fem.algorithms", "Newton", "solve", "newton"),
    ("fem.integrators.newmark", "Newmark", "new_step", "new_step"),
    ("fem.integrators.base", "DynamicIntegrator", "external", "external load"),
    ("fem.integrators.newmark", "Newmark", "commit", "commit"),
    ("fem.domain", "Domain", "commit", "domain commit"),
    ("fem.results.writer", "ResultsWriter", "record", "results record"),
    ("fem.results.writer", "ResultsWriter", "flush", "results flush"),
    ("fem.results.writer", "_Table", "write_out", "results write-out"),
]


def instrument(parts=PARTS, clock=time.thread_time) -> tuple[dict, dict]:
    """Wrap each part with a timer: (seconds, calls) by label, filled as the run goes."""
    import importlib

    seconds: dict[str, float] = {}
    calls: dict[str, int] = {}

    def wrap(owner, name, label):
        function = getattr(owner, name)

        def timed(*args, **kwargs):
            t = clock()
            try:
                return function(*args, **kwargs)
            finally:
                seconds[label] = seconds.get(label, 0.0) + clock() - t
                calls[label] = calls.get(label, 0) + 1
        setattr(owner, name, timed)

    for module, owner, name, label in parts:
        wrap(getattr(importlib.import_module(module), owner), name, label)
    wrap(bench.BenchSession, "record", "bench record")
    return seconds, calls


def report(title: str, seconds: dict, calls: dict) -> str:
    steps = calls.get("step", 0)
    parts = ", ".join(f"{k} {1e6 * v / max(steps, 1):.1f}" for k, v in seconds.items())
    return f"{title}: {steps} steps; us per step: {parts}"


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    seconds, calls = instrument()
    if argv[:1] == ["--demo"]:
        import tempfile

        from fem.cli import main as fem

        with tempfile.TemporaryDirectory() as folder:
            fem(["demo", "-o", str(Path(folder) / "demo.h5"), "--quiet", *argv[1:]],
                standalone_mode=False)
        print(report("fem demo " + " ".join(argv[1:]), seconds, calls))
        return 0
    for case in argv or ["building-x-triple-fast"]:
        for d in (seconds, calls):
            d.clear()
        result = bench.worker(case, None, None)
        print(report(f"{case} (CPU {result['cpu']:.2f} s)", seconds, calls))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
