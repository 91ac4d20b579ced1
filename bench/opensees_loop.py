"""CPU of an openseespy-style step loop under `fem.opensees`: ``analyze(1, dt)`` in a Python loop
reading ``nodeDisp`` after each step, against one ``analyze(n, dt)`` of the same steps.

The model is `bench/opensees_building.py`'s building (constant friction at the fast values,
El Centro 180 x 2.15, HHT 0.9, NormDispIncr 1e-8 / 25, Newton), built through `fem.opensees`.
Each run is a fresh process (numba kernels cached); the two ways alternate, `--repeats` times;
the CPU (``time.process_time``) of the earthquake stage only; medians and their ratio.

    python bench/opensees_loop.py [--repeats 5] [--duration 40]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def one(way: str, duration: float, dt: float = 0.005) -> dict:
    sys.path.insert(0, str(HERE))
    import opensees_building as building
    from fem.models.buildings import G
    from fem.models.ground_motions import el_centro

    import fem.opensees as ops

    building.build(ops, "fast")
    building.apply_gravity(ops)
    motion = el_centro("180")
    ops.timeSeries("Path", 2, "-dt", motion.dt, "-values", *motion.values, "-factor",
                   2.15 * G)
    ops.pattern("UniformExcitation", 2, 1, "-accel", 2)
    beta_k0 = 2 * 0.0025 / (2 * math.pi / 0.20)
    ops.region(1, "-ele", *range(101, 105), "-rayleigh", 0.0, 0.0, beta_k0, 0.0)
    ops.test(*building.TEST)
    ops.algorithm("Newton")
    ops.integrator("HHT", 0.9)
    ops.analysis("Transient")
    steps = int(math.ceil(duration / dt - 1e-9))
    peak = 0.0
    cpu = time.process_time()
    if way == "loop":
        for _ in range(steps):
            if ops.analyze(1, dt) != 0:
                raise RuntimeError(f"step failed at t = {ops.getTime()}")
            peak = max(peak, abs(ops.nodeDisp(building.BASE, 1)))
    else:
        if ops.analyze(steps, dt) != 0:
            raise RuntimeError(f"analysis failed at t = {ops.getTime()}")
        peak = abs(ops.nodeDisp(building.BASE, 1))  # the last value only
    return {"way": way, "cpu": time.process_time() - cpu, "steps": steps, "peak": peak}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--duration", type=float, default=40.0)
    parser.add_argument("--one", choices=("loop", "once"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        print(json.dumps(one(args.one, args.duration)))
        return
    cpu = {"loop": [], "once": []}
    for _ in range(args.repeats):
        for way in ("loop", "once"):
            out = subprocess.run([sys.executable, __file__, "--one", way, "--duration",
                                  str(args.duration)], capture_output=True, text=True,
                                 check=True).stdout.strip().splitlines()[-1]
            record = json.loads(out)
            cpu[way].append(record["cpu"])
            print(f"{way:5s} {record['cpu']:.3f} s CPU, {record['steps']} steps", flush=True)
    loop, once = statistics.median(cpu["loop"]), statistics.median(cpu["once"])
    print(f"median CPU: loop {loop:.3f} s, one analyze {once:.3f} s, ratio {loop / once:.2f}")


if __name__ == "__main__":
    main()
