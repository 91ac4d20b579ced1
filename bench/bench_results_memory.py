"""Benchmark (run by hand): memory and time of writing results, against the number of steps.

    .venv/bin/python bench/bench_results_memory.py [max_steps]

Each case runs in a fresh process and reports that process's peak resident memory (ru_maxrss,
HDF5's own allocations included), so a writer that kept its rows would show memory growing with
the steps. Two cases:

* ``writer``: `ResultsWriter.record` alone on a 200-node 2D chain, every nodal quantity of every
  node (24 kB per step), plus a named response;
* ``fem run``: the example script models/scripts/portal_pushover.py with ``--set steps=N``
  (analysis included).
"""

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NODES = 200


def writer_child(steps: int, out: str) -> None:
    from fem import Linear, Model
    from fem.recorders import NodeRecorder
    from fem.responses import NODAL
    from fem.results import ResultsWriter

    m = Model(ndm=2)
    for i in range(NODES):
        m.node(i + 1, 100.0 * i, 0.0)
    m.fix(1)
    for i in range(1, NODES):
        m.element("elastic_beam_2d", i, (i, i + 1), E=200.0, A=1e4, Iz=1e8)
    m.pattern("p", series=Linear()).load(NODES, fy=1.0)
    m.response("tip", lambda s: s.disp(NODES, "uy"), units="mm")
    d = m.domain()
    with ResultsWriter(out, m, [NodeRecorder("all", NODAL)]) as w:
        for k in range(1, steps + 1):
            d.committed.time = 1e-3 * k
            d.step_info = {"step": k, "time": d.committed.time, "dt": None, "iterations": 1}
            w.record(d)


def measure(cmd: list[str], out: Path) -> tuple[float, float, float]:
    """(seconds, peak RSS in MB, file size in MB) of the process running `cmd`."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    elapsed = time.perf_counter() - t0
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"{' '.join(cmd)} failed")
    return elapsed, usage.ru_maxrss / 1024, out.stat().st_size / 2**20


def main(max_steps: int) -> None:
    counts = [n for n in (1000, 10000, 100000, 300000) if n <= max_steps] or [max_steps]
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "bench.h5"
        print(f"{'case':<9} {'steps':>8} {'time s':>8} {'us/step':>8} {'peak RSS MB':>12} "
              f"{'file MB':>8}")
        for case in ("writer", "fem run"):
            for n in counts:
                if case == "writer":
                    cmd = [sys.executable, __file__, "--child", str(n), str(out)]
                else:
                    cmd = [sys.executable, "-c", "from fem.cli import main; main()", "run",
                           str(ROOT / "models/scripts/portal_pushover.py"), "-q", "--out",
                           str(out), "--set", f"steps={n}"]
                elapsed, rss, size = measure(cmd, out)
                print(f"{case:<9} {n:>8} {elapsed:>8.2f} {1e6 * elapsed / n:>8.1f} "
                      f"{rss:>12.1f} {size:>8.1f}", flush=True)


if __name__ == "__main__":
    if sys.argv[1:2] == ["--child"]:
        writer_child(int(sys.argv[2]), sys.argv[3])
    else:
        main(int(sys.argv[1]) if len(sys.argv) > 1 else 100000)
