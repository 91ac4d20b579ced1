"""Scaling benchmark (by hand): CPU time per step against the size of the 3D building.

    .venv/bin/python bench/scaling.py [--repeats N] [--duration S] [--no-plots]

(a) gaps: models/scripts/shear_building.py with direction=xy and N = 4 ... 128 restrainer gaps
    per FP element 2 and 3 (series bearings, El Centro 180/270 x 2.15, dt 0.005 s);
(b) bearings: a k x k-bay building, k = 1 ... 6, one series bearing (8 gaps) under each of its
    (k+1)^2 columns, same record. Built here (`grid_building`) from the pieces of
    `fem.models.isolated_building` (`series_bearing`, i.e. `add_triple_fp`): the 11 m bays,
    story height, column section and rigid roof and basemat of `add_superstructure`, and the
    same weight per bearing (and per column) as the 1 x 1 building, 50 kN (1/3 at the basemat
    joint, 2/3 at the roof joint), so the column inertia and the fixed-base period (0.20 s) are
    those of the 1 x 1 building. k = 1 is the same model as the script's (same elements,
    equations and peak displacement; printed side by side).

Each repeat runs in a fresh process (bench/run.py's runner pieces: `BenchSession`,
`newton_counts`); CPU is `time.process_time` of the earthquake stage, medians over the
repeats, cases interleaved within a round. Cost per step is fitted against the number of
elements: a straight line (us = a + b n) and a power law (us = c n^p); p <= 1 means the cost
grows at most linearly. Plots go to docs/scaling_gaps.png and docs/scaling_bearings.png.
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
from run import ROOT, SCRIPTS, BenchSession, _loadavg, newton_counts

GAPS = (4, 8, 16, 32, 64, 128)
BAYS = (1, 2, 3, 4, 5, 6)
PEAK = "isolator_displacement"


class CountingSession(BenchSession):
    """A `BenchSession` that also keeps the model it was started with."""

    def start(self, model, recorders=(), **kwargs):
        self.model = model
        return super().start(model, recorders, **kwargs)


def grid_building(bays: int, *, gaps=8, friction: str = "velocity", period: float = 0.20):
    """The building of `add_superstructure` widened to `bays` x `bays` bays, one series bearing
    under each column, its gravity pattern and one response (`PEAK`); returns the model."""
    from fem.models.buildings import BAY, COLUMN_E, STIFF, STORY_HEIGHT, G, column_inertia
    from fem.models.isolated_building import BEARING_HEIGHT, PLAN, TOTAL_WEIGHT, series_bearing

    from fem import Constant, Model

    share = TOTAL_WEIGHT / len(PLAN)  # kN per bearing and per column, as the 1 x 1 building
    plan = [(i * BAY, j * BAY) for j in range(bays + 1) for i in range(bays + 1)]
    if bays == 1:
        plan = PLAN  # the 1 x 1 building's column order
    n = len(plan)
    inertia = column_inertia(period, share * n * 2 / 3, columns=n)
    section = dict(E=COLUMN_E, G=COLUMN_E / 2.6, A=STIFF * inertia / STORY_HEIGHT**2,
                   Iy=inertia, Iz=inertia, J=STIFF * inertia)
    model = Model(ndm=3)
    gravity = model.pattern("gravity", Constant())
    ground, base, roof = [], [], []
    for i, (x, y) in enumerate(plan):
        ground.append(model.node(i + 1, x, y, 0.0))
        model.fix(ground[-1])
        for joints, level, z, weight in ((base, 1, BEARING_HEIGHT, share / 3),
                                         (roof, 2, BEARING_HEIGHT + STORY_HEIGHT,
                                          share * 2 / 3)):
            joints.append(model.node(100 * level + i + 1, x, y, z))
            model.mass(joints[-1], weight / G)
            gravity.load(joints[-1], fz=-weight)
        model.element("elastic_beam_3d", 101 + i, (base[-1], roof[-1]), **section)
    for joints in (base, roof):
        for joint in joints[1:]:
            model.rigid_beam(joints[0], joint)
    for g, b in zip(ground, base, strict=True):
        series_bearing(model, g, b, friction=friction, gaps=gaps, axis=0.0)
    model.response(PEAK, lambda s: float(np.hypot(*s.disp(base[0])[:2])), units="mm",
                   description="isolation-system displacement, plan resultant")
    return model


def worker(kind: str, size: int, duration: float) -> dict:
    """One run in this process: `kind` "gaps" (N = `size`) or "bays" (k = `size`)."""
    session = CountingSession([PEAK])
    cpu = time.process_time()
    if kind == "gaps":
        from fem.script import load_script

        script = load_script(SCRIPTS / "shear_building.py")
        values = script.resolve({"direction": "xy", "gaps": size, "duration": duration})
        script.module.run(session, **values)
    else:
        _earthquake_on_grid(session, size, duration)
    cpu_total = time.process_time() - cpu
    analysis = session.analyses[-1]
    its, fails = newton_counts(analysis)
    return {"kind": kind, "size": size, "elements": len(session.model.elements),
            "equations": analysis.domain.nfree, "steps": analysis.step, "iterations": its,
            "failed": fails, "cpu": session.stages[-1][1], "cpu_total": cpu_total,
            "peak": session.peaks[PEAK]}


def _earthquake_on_grid(session, bays: int, duration: float) -> None:
    """Static gravity, then El Centro 180 (X) and 270 (Y) x 2.15 at dt 0.005 s with HHT(-0.1)
    and the script's superstructure damping: the stages of shear_building.py."""
    from fem.integrators.hht import HHT
    from fem.models.buildings import G
    from fem.models.ground_motions import el_centro

    from fem.script import load_script
    from fem.transient import TransientAnalysis, static_gravity

    script = load_script(SCRIPTS / "shear_building.py").module
    model = grid_building(bays)
    recorders = session.start(model)
    with session.stage("gravity"):
        static_gravity(model, steps=1, patterns=["gravity"])
    for axis, component in script.RECORDS["xy"]:
        model.uniform_excitation(axis, el_centro(component).scaled(2.15), g=G)
    analysis = TransientAnalysis(model, HHT(-0.1), damping=script.superstructure_damping(),
                                 recorders=recorders)
    with session.stage("earthquake", analysis):
        analysis.analyze(duration, 0.005)


def run_case(kind: str, size: int, duration: float) -> dict:
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", kind, str(size),
           "--duration", repr(duration)]
    out = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    if out.returncode != 0:
        raise RuntimeError(f"case {kind}={size} failed:\n{out.stderr[-3000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def fits(elements, us_per_step) -> dict:
    """Straight line us = a + b n and power law us = c n^p through the points."""
    n, t = np.asarray(elements, float), np.asarray(us_per_step, float)
    b, a = np.polyfit(n, t, 1)
    p, logc = np.polyfit(np.log(n), np.log(t), 1)
    line = a + b * n
    r2 = 1.0 - np.sum((t - line) ** 2) / np.sum((t - t.mean()) ** 2)
    return {"a": a, "b": b, "r2": r2, "p": p, "c": float(np.exp(logc))}


def summarize(kind: str, rows: list[dict]) -> tuple[str, dict]:
    label = "N gaps" if kind == "gaps" else "k bays (bearings)"
    head = (f"| {label} | elements | equations | steps | Newton its/step | CPU s | "
            f"CPU us/step | CPU us/it | peak displacement mm |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        size = r["size"] if kind == "gaps" else f"{r['size']} ({(r['size'] + 1) ** 2})"
        lines.append(f"| {size} | {r['elements']} | {r['equations']} | {r['steps']} | "
                     f"{r['iterations'] / r['steps']:.2f} | {r['cpu']:.2f} | "
                     f"{r['us_step']:.0f} | {r['us_it']:.0f} | {r['peak']:.3f} |")
    f = fits([r["elements"] for r in rows], [r["us_step"] for r in rows])
    lines.append(f"fit vs elements: us/step = {f['a']:.0f} + {f['b']:.2f} n (R^2 {f['r2']:.3f});"
                 f" power law us/step = {f['c']:.0f} n^{f['p']:.2f} -> "
                 + ("at most linear" if f["p"] <= 1.0 else "faster than linear"))
    return "\n".join(lines), f


def plot(kind: str, rows: list[dict], f: dict, path: Path, note: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = np.array([r["elements"] for r in rows], float)
    t = np.array([r["us_step"] for r in rows])
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    ax.plot(n, t, "o", label="measured (median)")
    grid = np.linspace(n.min(), n.max(), 200)
    ax.plot(grid, f["a"] + f["b"] * grid, "-", label=f"linear: {f['a']:.0f} + {f['b']:.2f} n")
    ax.plot(grid, f["c"] * grid ** f["p"], "--", label=f"power law: n^{f['p']:.2f}")
    for r, x, y in zip(rows, n, t, strict=True):
        text = f"N={r['size']}" if kind == "gaps" else f"k={r['size']}"
        ax.annotate(text, (x, y), textcoords="offset points", xytext=(4, -12), fontsize=8)
    ax.set_xlabel("elements")
    ax.set_ylabel("CPU per step (us)")
    what = ("restrainer gaps per FP element 2 and 3 (4 bearings)" if kind == "gaps"
            else "k x k bays, (k+1)^2 bearings (8 gaps)")
    ax.set_title(f"3D building, direction xy: {what}", fontsize=9)
    ax.text(0.02, 0.97, note, transform=ax.transAxes, va="top", fontsize=7)
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.legend(loc="lower right", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="repeats per case (default 3)")
    ap.add_argument("--duration", type=float, default=3.0, help="s of record (default 3)")
    ap.add_argument("--no-plots", action="store_true", help="print the tables only")
    ap.add_argument("--worker", nargs=2, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        print(json.dumps(worker(args.worker[0], int(args.worker[1]), args.duration)))
        return 0
    cases = [("gaps", n) for n in GAPS] + [("bays", k) for k in BAYS]
    runs: dict[tuple, list[dict]] = {c: [] for c in cases}
    for k in range(args.repeats):
        for case in cases:
            runs[case].append(run_case(*case, args.duration))
            print(f"round {k + 1}/{args.repeats} {case[0]}={case[1]}: "
                  f"CPU {runs[case][-1]['cpu']:.2f} s", file=sys.stderr)
    rows = {"gaps": [], "bays": []}
    for (kind, _), rs in runs.items():
        row = dict(rs[0], cpu=statistics.median(r["cpu"] for r in rs))
        row["us_step"] = 1e6 * row["cpu"] / row["steps"]
        row["us_it"] = 1e6 * row["cpu"] / row["iterations"]
        rows[kind].append(row)
    load = ", ".join(f"{x:.1f}" for x in _loadavg())
    note = (f"python {sys.version.split()[0]}; {args.repeats} repeats (median); "
            f"{args.duration:g} s of record; load average {load}")
    print(note)
    for kind, name in (("gaps", "scaling_gaps.png"), ("bays", "scaling_bearings.png")):
        text, f = summarize(kind, rows[kind])
        print(text)
        if not args.no_plots:
            plot(kind, rows[kind], f, ROOT / "docs" / name, note)
    return 0


if __name__ == "__main__":
    sys.exit(main())
