"""The k x k x S grid building family (by hand): CPU per step against equations and bearings.

    .venv/bin/python bench/grid_family.py [--sizes 2x1,4x1,...] [--window 1.0] [--repeats 1]
                                          [--solvers condensed,full] [--no-plot]

Each case is `fem.models.grid_building` (k x k bays, S storeys, a native triple_fp bearing,
the paper's scaled to its column's load, under each of the (k+1)^2 columns; constant friction
at the fast values), static gravity, then El Centro 180 x 2.15 along X at dt = 0.005 s with
HHT(-0.1) and Rayleigh damping 0.25 % at 0.20 s proportional to the frame's initial
stiffness. Full-length records at the large sizes take hours on the 2-core machine, so each
case runs a WINDOW of the record, `--window` s centred on its peak ground acceleration,
starting from rest after gravity: the strong-motion cycles, where Newton iterates most.
`--solvers`: "condensed" is the default solver of a transient analysis
(`fem.condensation.default_solver`: the linear frame condensed onto the bearings' DOFs where
that applies), "full" factorizes the whole system every iteration (`fem.linsolve`).

Each run is a fresh process; CPU is `time.process_time` of the earthquake stage (the one-time
condensation included); the cases and solvers are interleaved within each repeat, medians
over the repeats. Cost per step is fitted as a power law against equations and, at S = 1,
against bearings (k = 2 ... 10). The plot goes to docs/grid_family.png.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SIZES = "2x1,4x1,6x1,8x1,10x1,2x5,4x5,6x5,8x5,16x5"
DT = 0.005
NAMES = {"condensed": "default solver", "full": "full factorization"}


def window_record(seconds: float):
    """El Centro 180, `seconds` of it centred on its peak acceleration."""
    from fem.models.ground_motions import el_centro

    from fem.groundmotion import GroundMotion

    motion = el_centro("180")
    values = np.asarray(motion.values, float)
    centre = int(round(motion.pga_time / motion.dt))
    half = int(round(seconds / 2 / motion.dt))
    start = max(0, centre - half)
    return GroundMotion(values[start:start + 2 * half], motion.dt, units="g",
                        name=f"El Centro 180, {seconds:g} s from {start * motion.dt:g} s")


def worker(bays: int, storeys: int, window: float, solver_name: str) -> dict:
    from fem.integrators.hht import HHT
    from fem.models.buildings import G
    from fem.models.grid_building import PEAK, build_grid_building

    from fem.condensation import default_solver
    from fem.damping import Rayleigh
    from fem.linsolve import LinearSolver
    from fem.transient import TransientAnalysis, static_gravity

    building = build_grid_building(bays, storeys)
    model = building.model
    static_gravity(model, steps=1, patterns=["gravity"])
    model.uniform_excitation("x", window_record(window).scaled(2.15), g=G)
    d = model.domain()
    solver = default_solver(d) if solver_name == "condensed" else LinearSolver(d.label)
    beta_k = 2 * 0.0025 / (2 * np.pi / 0.20)
    analysis = TransientAnalysis(model, HHT(-0.1), solver=solver,
                                 damping=Rayleigh(beta_k=beta_k, groups=["elastic_beam_3d"]))
    first = building.levels[0][0]
    peak = 0.0
    steps = int(round(window / DT))
    cpu = time.process_time()
    for _ in range(steps):
        analysis.analyze(steps=1, dt=DT)
        peak = max(peak, float(np.hypot(*d.node_values("disp", first)[:2])))
    cpu = time.process_time() - cpu
    settings = solver.settings() if hasattr(solver, "settings") else {}
    return {"bays": bays, "storeys": storeys, "bearings": (bays + 1) ** 2,
            "equations": d.nfree, "steps": steps, "iterations": sum(analysis.iterations),
            "cpu": cpu, "solver": solver_name, "path": settings.get("path", "full"),
            "reason": settings.get("reason"), "peak": peak, "response": PEAK}


def run_case(bays, storeys, window, solver) -> dict:
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", f"{bays}x{storeys}",
           "--window", repr(window), "--solvers", solver]
    out = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    if out.returncode != 0:
        raise RuntimeError(f"case {bays}x{storeys} {solver} failed:\n{out.stderr[-3000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def power_law(x, y) -> tuple[float, float]:
    """(c, p) of y = c x^p, least squares in logs."""
    p, logc = np.polyfit(np.log(np.asarray(x, float)), np.log(np.asarray(y, float)), 1)
    return float(np.exp(logc)), float(p)


def table(rows: list[dict]) -> str:
    lines = ["| k, S (bearings) | equations | solver path | steps | Newton its/step | "
             "CPU s | CPU ms/step | peak isolator displacement mm |", "|---" * 8 + "|"]
    for r in rows:
        lines.append(f"| {r['bays']}, {r['storeys']} ({r['bearings']}) | {r['equations']} | "
                     f"{r['path']} | {r['steps']} | {r['iterations'] / r['steps']:.2f} | "
                     f"{r['cpu']:.2f} | {1e3 * r['cpu'] / r['steps']:.1f} | {r['peak']:.3f} |")
    return "\n".join(lines)


def plot(rows: list[dict], path: Path, note: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10.0, 4.0))
    for solver, marker in (("condensed", "o"), ("full", "s")):
        mine = [r for r in rows if r["solver"] == solver]
        if not mine:
            continue
        for ax, key in zip(axes, ("equations", "bearings"), strict=True):
            for storeys in sorted({r["storeys"] for r in mine}):
                pts = sorted((r[key], 1e3 * r["cpu"] / r["steps"]) for r in mine
                             if r["storeys"] == storeys)
                x, y = np.array(pts).T
                label = f"{NAMES[solver]}, S = {storeys}"
                if len(pts) > 1:
                    c, p = power_law(x, y)
                    label += f" (~ {key}^{p:.2f})"
                ax.loglog(x, y, marker + "-", label=label)
    for ax, key in zip(axes, ("equations", "bearings"), strict=True):
        ax.set_xlabel(key)
        ax.set_ylabel("CPU per step (ms)")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    fig.suptitle("k x k x S grid building on triple_fp bearings, El Centro 180 x 2.15 " + note,
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default=SIZES)
    ap.add_argument("--window", type=float, default=1.0)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--solvers", default="condensed,full")
    ap.add_argument("--worker")
    ap.add_argument("--no-plot", action="store_true")
    ap.add_argument("--replot", metavar="LOG", help="only the plot, from the JSON lines (one "
                    "per run) that an earlier run printed into LOG")
    args = ap.parse_args(argv)
    if args.replot:
        lines = Path(args.replot).read_text().splitlines()
        rows = [json.loads(line) for line in lines if line.startswith("{")]
        plot(rows, ROOT / "docs" / "grid_family.png", f"({rows[0]['steps'] * DT:g} s window, "
             f"dt {DT} s)")
        return 0
    if args.worker:
        bays, storeys = (int(v) for v in args.worker.split("x"))
        print(json.dumps(worker(bays, storeys, args.window, args.solvers)))
        return 0
    sizes = [tuple(int(v) for v in s.split("x")) for s in args.sizes.split(",")]
    solvers = args.solvers.split(",")
    runs: dict = {}
    for _ in range(args.repeats):
        for bays, storeys in sizes:
            for solver in solvers:
                r = run_case(bays, storeys, args.window, solver)
                print(json.dumps(r), flush=True)
                runs.setdefault((bays, storeys, solver), []).append(r)
    rows = []
    for group in runs.values():
        row = dict(group[0])
        row["cpu"] = statistics.median(r["cpu"] for r in group)
        rows.append(row)
    print(table(rows))
    for solver in solvers:
        mine = [r for r in rows if r["solver"] == solver]
        if len(mine) > 1:
            c, p = power_law([r["equations"] for r in mine],
                             [r["cpu"] / r["steps"] for r in mine])
            print(f"{solver}: CPU per step ~ equations^{p:.2f} (all sizes)")
        flat = [r for r in mine if r["storeys"] == 1 and 2 <= r["bays"] <= 10]
        if len(flat) > 1:
            c, p = power_law([r["bearings"] for r in flat], [r["cpu"] / r["steps"] for r in flat])
            print(f"{solver}: at S = 1, CPU per step ~ bearings^{p:.2f} (k = 2 ... 10)")
    if not args.no_plot:
        plot(rows, ROOT / "docs" / "grid_family.png",
             f"({args.window:g} s window, dt {DT} s; CPU median of {args.repeats})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
