"""Benchmark (run by hand): friction that heats in the native `triple_fp` element.

    .venv/bin/python bench/bench_heating.py [record] [scale] [repeats] [plot] [parts]

`parts`: "all" (default), "peaks" (1 only) or "cost" (2 only).

1. The paper's 3D building on four native bearings (`models/scripts/shear_building.py`'s model,
   velocity-dependent friction, HHT alpha = -0.1, dt = 0.004 s: the record's) under a
   long-duration record along X (default `models/data/CHY034-N.AT2`, Chi-Chi 1999, 197 s;
   its source is in models/data/README.md) x `scale` (default 1.0): peak isolator displacement, roof
   acceleration and drift with heating off and on (`heating=True`: k_T of Kumar et al. 2015 on
   every surface, `fem.models.native_bearing.CONTACT_RADIUS`), the peak temperature of each
   surface of bearing 1, and the plot `plot` (default docs/heating_temperatures.png) of the
   four surfaces' temperatures of bearing 1 over the record with the isolator displacement.
2. Cost: CPU seconds per step of the whole earthquake analysis, and of the element's
   compiled update alone (four bearings, one call: kinematics, local solves with the
   temperatures, tangent; the record's own isolator displacements of the first 40 s replayed,
   three calls a step), heating off and on, interleaved `repeats` times (default 5); medians
   and their ratio, with the load average (timings on a shared machine are noisy: read the
   ratios).
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np
from fem.integrators.hht import HHT
from fem.models.buildings import G
from fem.models.isolated_building import first_newton

from fem.groundmotion import read_at2
from fem.transient import TransientAnalysis, static_gravity

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "models" / "scripts"))
import shear_building  # noqa: E402

RECORD = ROOT / "models" / "data" / "CHY034-N.AT2"
DT = 0.004  # s, the record's own step


class Trace:
    """Records, per step, the isolator displacement along X, and the four surfaces'
    temperatures and friction of bearing 1, plus the peaks."""

    def __init__(self, building):
        self.building = building
        self.t, self.u, self.T, self.mu = [], [], [], []

    def record(self, domain):
        from fem.responses import StateView

        view = StateView(domain)
        model = self.building.model
        self.t.append(domain.committed.time)
        self.u.append(model.responses["isolator_displacement_x"].evaluate(view))
        group = next(g for g in domain.groups if g.type_name == "triple_fp")
        self.T.append(group.surfaces.T[0].copy())
        self.mu.append(group.get_response("friction")[0].copy())
        self.roof = max(getattr(self, "roof", 0.0),
                        abs(model.responses["roof_acceleration_x"].evaluate(view)))
        self.drift = max(getattr(self, "drift", 0.0),
                         abs(model.responses["drift_x"].evaluate(view)))


def earthquake(record: Path, scale: float, heating: bool, trace: bool = True):
    """(seconds, steps, Trace or None) of the earthquake stage."""
    building = shear_building.build("x", None, "velocity", "triple", 1.0, heating)
    static_gravity(building.model, steps=1, patterns=["gravity"])
    motion = read_at2(record)
    building.model.uniform_excitation("x", motion.scaled(scale), g=G)
    out = Trace(building) if trace else None
    analysis = TransientAnalysis(building.model, HHT(-0.1), first_newton("triple"),
                                 damping=shear_building.superstructure_damping(),
                                 recorders=[out] if out else [])
    duration = motion.dt * len(motion.values)
    start = time.process_time()
    analysis.analyze(duration, DT)
    return time.process_time() - start, int(round(duration / DT)), out


def element_cost(record: Path, scale: float, repeats: int) -> dict:
    """Seconds per compiled update of four bearings, replaying the building's isolator
    displacements of the first 40 s (heating on) through groups with heating off and on,
    interleaved."""
    from fem.models.bearings import paper_bearing
    from fem.models.native_bearing import triple_fp_params

    from fem import testing
    from fem.context import StepContext

    _, _, trace = earthquake(record, scale, True)
    u = np.array(trace.u[:int(40.0 / DT)])
    coords = np.repeat(np.array([[[0.0, 0, 0], [0, 0, 125.0]]]), 4, axis=0)
    groups = {}
    for heating in (False, True):
        params = triple_fp_params(paper_bearing("velocity"), heating=heating)
        groups[heating] = testing.make_group("triple_fp", coords, params, 3)
    times = {False: [], True: []}
    for _ in range(repeats):
        for heating, g in groups.items():
            g.revert_to_start()
            previous = np.zeros((4, 12))
            spent = 0.0
            for k, x in enumerate(u):
                g.begin_step(StepContext(time=(k + 1) * DT, dt=DT, c_v=1.0 / DT))
                kernel, args, *_ = g.compiled_update()
                nodes = np.zeros((4, 12))
                nodes[:, 6] = x + 0.01 * np.arange(4)  # four slightly different bearings
                nodes[:, 8] = -50.0 / 1600.0
                v = (nodes - previous) / DT
                start = time.process_time()
                for _ in range(3):  # three iterations a step: the compiled call alone
                    kernel(nodes, v, args)
                spent += time.process_time() - start
                g.commit_state()
                previous = nodes
            times[heating].append(spent / (3 * len(u)))
    return times


def plot(trace_on, trace_off, path: Path, record_name: str, scale: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.array(trace_on.t)
    T = np.array(trace_on.T)
    fig, (a, b) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for i in range(4):
        a.plot(t, T[:, i], lw=1, label=f"surface {i + 1}")
    a.set_ylabel("temperature at the surface's centre (C)")
    a.legend(loc="upper left", fontsize=8)
    a.set_title(f"Native triple FP, 3D building, {record_name} x {scale:g}: bearing 1")
    b.plot(np.array(trace_off.t), trace_off.u, lw=0.8, color="0.6", label="heating off")
    b.plot(t, trace_on.u, lw=0.8, label="heating on")
    b.set_ylabel("isolator displacement X (mm)")
    b.set_xlabel("time (s)")
    b.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv):
    record = Path(argv[0]) if argv else RECORD
    scale = float(argv[1]) if len(argv) > 1 else 1.0
    repeats = int(argv[2]) if len(argv) > 2 else 5
    path = Path(argv[3]) if len(argv) > 3 else ROOT / "docs" / "heating_temperatures.png"
    parts = argv[4] if len(argv) > 4 else "all"
    print(f"load average before: {os.getloadavg()}")
    if parts in ("all", "peaks"):
        peaks(record, scale, path)
    if parts in ("all", "cost"):
        cost(record, scale, repeats)
    print(f"load average after: {os.getloadavg()}")


def peaks(record: Path, scale: float, path: Path) -> None:
    runs = {}
    for heating in (False, True):
        seconds, steps, trace = earthquake(record, scale, heating)
        runs[heating] = trace
        u = np.abs(trace.u)
        print(f"heating={heating}: peak isolator displacement {u.max():.2f} mm at "
              f"t = {trace.t[int(np.argmax(u))]:.2f} s, roof acceleration {trace.roof:.3f} g, "
              f"drift {trace.drift:.3f} mm ({steps} steps)")
        if heating:
            T = np.array(trace.T)
            mu = np.array(trace.mu)
            print("  bearing 1 peak temperatures (C): "
                  + ", ".join(f"{x:.1f}" for x in T.max(axis=0))
                  + "; lowest friction: " + ", ".join(f"{x:.4f}" for x in mu.min(axis=0)))
    plot(runs[True], runs[False], path, record.name, scale)
    print(f"plot: {path}")


def cost(record: Path, scale: float, repeats: int) -> None:
    whole = {False: [], True: []}
    for _ in range(repeats):
        for heating in (False, True):
            seconds, steps, _ = earthquake(record, scale, heating, trace=False)
            whole[heating].append(seconds / steps)
    per_update = element_cost(record, scale, repeats)
    for name, times in (("whole analysis, s/step", whole),
                        ("compiled element update (4 bearings), s/call", per_update)):
        off, on = np.median(times[False]), np.median(times[True])
        print(f"{name}: off {off:.3e}, on {on:.3e}, ratio {on / off:.3f} "
              f"(medians of {repeats}; ratios per repeat "
              f"{[round(b / a, 3) for a, b in zip(times[False], times[True], strict=True)]})")


if __name__ == "__main__":
    main(sys.argv[1:])
