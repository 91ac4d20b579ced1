"""The k x k x S grid building family (by hand): CPU per step against equations and bearings,
fem against OpenSees.

    .venv/bin/python bench/grid_family.py [--sizes 2x1,4x1,...] [--window 1.0] [--repeats 1]
        [--solvers condensed,full,opensees] [--check] [--no-plot] [--replot LOG]
        [--memory 0.5,1,2,4]

Each case is `fem.models.grid_building` (k x k bays, S storeys, a native triple_fp bearing,
the paper's scaled to its column's load, under each of the (k+1)^2 columns; constant friction
at the fast values), static gravity, then El Centro 180 x 2.15 along X at dt = 0.005 s with
HHT(-0.1) and Rayleigh damping 0.25 % at 0.20 s proportional to the frame's initial
stiffness. Full-length records at the large sizes take hours on the 2-core machine, so each
case runs a WINDOW of the record, `--window` s centred on its peak ground acceleration,
starting from rest after gravity: the strong-motion cycles, where Newton iterates most.
`--solvers`: "condensed" is the default solver of a transient analysis
(`fem.condensation.default_solver`: the linear frame condensed onto the bearings' DOFs where
that applies), "full" factorizes the whole system every iteration (`fem.linsolve`),
"opensees" runs the same model built independently in OpenSees (`bench/opensees_grid.py`:
elasticBeamColumn members, a TripleFrictionPendulum under each column, UmfPack) up to k, S =
`OPENSEES_MAX`, when openseespy is installed. `--check` first compares the two models input
by input at those sizes (`check_inputs`: masses, gravity reactions, fixed-base periods, the
bearings' parameters, damping, integrator, convergence test). `--memory`: fem's peak resident
memory against the number of steps instead.

Each run is a fresh process; CPU is `time.process_time` of the earthquake stage (fem: the
one-time condensation included; OpenSees: from its Path series to the last step, fallbacks
included); the cases and solvers are interleaved within each repeat, medians over the
repeats. Cost per step is fitted as a power law against equations and, at S = 1, against
bearings (k = 2 ... 10). The plot goes to docs/grid_family.png.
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
NAMES = {"condensed": "fem, default solver", "full": "fem, full factorization",
         "opensees": "OpenSees (UmfPack)"}
OPENSEES_MAX = (8, 5)  # the largest k, S timed against OpenSees
ALPHA = -0.1  # HHT
BETA_K = 2 * 0.0025 / (2 * np.pi / 0.20)  # Rayleigh, stiffness-proportional: 0.25 % at 0.20 s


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
    if solver_name == "opensees":
        return opensees_worker(bays, storeys, window)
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
    analysis = TransientAnalysis(model, HHT(ALPHA), solver=solver,
                                 damping=Rayleigh(beta_k=BETA_K, groups=["elastic_beam_3d"]))
    first = building.levels[0][0]
    peak = 0.0
    steps = int(round(window / DT))
    cpu, wall = time.process_time(), time.perf_counter()
    for _ in range(steps):
        analysis.analyze(steps=1, dt=DT)
        peak = max(peak, float(np.hypot(*d.node_values("disp", first)[:2])))
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    settings = solver.settings() if hasattr(solver, "settings") else {}
    return {"bays": bays, "storeys": storeys, "bearings": (bays + 1) ** 2,
            "equations": d.nfree, "steps": steps, "iterations": sum(analysis.iterations),
            "cpu": cpu, "wall": wall, "solver": solver_name,
            "path": settings.get("path", "full"), "reason": settings.get("reason"),
            "newton": analysis.newton_path,
            "peak": peak, "response": PEAK, "max_rss_mb": max_rss_mb()}


def max_rss_mb() -> float:
    """Peak resident set size of this process so far (MB; Linux reports kB, macOS bytes)."""
    import resource

    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return rss / 2**20 if sys.platform == "darwin" else rss / 2**10


def opensees_worker(bays: int, storeys: int, window: float) -> dict:
    """The same case in OpenSees (`bench/opensees_grid.py`): CPU of the earthquake stage."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import opensees_grid as og
    from opensees_building import import_opensees

    ops = import_opensees()
    built = og.build(ops, bays, storeys)
    og.gravity(ops, bays, storeys)
    record = window_record(window)
    steps = int(round(window / DT))
    peak, stepper, cpu = og.earthquake(ops, built, np.asarray(record.values), record.dt, DT,
                                       steps, alpha=ALPHA, beta_k=BETA_K)
    equations = 6 * (bays + 1) ** 2 * (storeys + 1)
    ops.wipe()
    return {"bays": bays, "storeys": storeys, "bearings": (bays + 1) ** 2,
            "equations": equations, "steps": steps, "iterations": stepper.iterations,
            "cpu": cpu, "solver": "opensees", "path": "UmfPack", "reason": None,
            "peak": peak, "response": "isolator_displacement", "failed": stepper.failed,
            "fallbacks": {k: v for k, v in stepper.used.items() if v}, "opensees": ops.version()}


def check_inputs(bays: int, storeys: int) -> dict:
    """Input by input, the fem model against the OpenSees one: total mass per translation,
    the ground nodes' vertical reactions after gravity, the fixed-base frame's three lowest
    periods, the bearings' radii, capacities and friction (the OpenSees arguments mapped onto
    the native element by `fem.opensees.triple_fp.triple_fp_params`), and the settings
    (damping, integrator, convergence test) both runs use. Largest relative differences."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import opensees_grid as og
    from fem.models.bearings import paper_bearing
    from fem.models.grid_building import SHARE, build_grid_building
    from fem.models.native_bearing import K_ROT, KV
    from opensees_building import import_opensees

    from fem.modal import modal_analysis
    from fem.opensees.triple_fp import triple_fp_params
    from fem.transient import static_gravity

    ops = import_opensees()
    out = {"bays": bays, "storeys": storeys}
    building = build_grid_building(bays, storeys)
    model = building.model
    fem_mass = np.sum([m[:3] for m in model.masses.values()], axis=0)
    og.build(ops, bays, storeys)
    ops_mass = np.array(og.total_mass(ops, bays, storeys))
    out["mass"] = {"fem": fem_mass.tolist(), "opensees": ops_mass.tolist(),
                   "rel": float(np.max(np.abs(fem_mass / ops_mass - 1)))}
    ops_react = og.gravity(ops, bays, storeys)
    static_gravity(model, steps=1, patterns=["gravity"])
    d = model.domain()
    fem_react = np.array([float(d.node_values("reaction", g, "uz")) for g in building.ground])
    out["gravity_reactions"] = {"fem_total": float(fem_react.sum()),
                                "opensees_total": float(ops_react.sum()),
                                "rel": float(np.max(np.abs(fem_react / ops_react - 1)))}
    params = model.elements[building.bearings[0]].params
    bearing = paper_bearing("fast", W=SHARE * (1 / 3 + 2 / 3 * storeys))
    R, dd, f = bearing.R_eff, bearing.d, bearing.friction
    coulomb = [{"mu_slow": s.mu_slow, "mu_fast": s.mu_slow, "rate": 0.0}
               for s in (f[1], f[0], f[3])]  # OpenSees's Coulomb models 1, 2, 3
    mapped = triple_fp_params(coulomb, KV, K_ROT, (R[1], R[0], R[3]), (dd[1], dd[0], dd[3]),
                              bearing.W, og.UY)
    diffs = {}
    for key in ("R_eff", "d", "mu_slow", "mu_fast", "uy", "kv", "k_rot", "k_stop"):
        a, b = np.atleast_1d(np.asarray(params[key], float)), np.atleast_1d(mapped[key])
        diffs[key] = float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300)))
    out["bearing"] = {"rel": max(diffs.values()), "per_parameter": diffs,
                      "mu_fem": list(map(float, params["mu_slow"]))}
    fixed = build_grid_building(bays, storeys).model
    for j in fixed.nodes:
        if 1000 <= j < 2000:
            fixed.fix(j)
    fem_t = np.array(modal_analysis(fixed, 3).periods)
    ops_t = np.array(og.frame_periods(ops, bays, storeys))
    out["frame_periods"] = {"fem": fem_t.tolist(), "opensees": ops_t.tolist(),
                            "rel": float(np.max(np.abs(fem_t / ops_t - 1)))}
    out["settings"] = {"damping": f"Rayleigh beta_k = {BETA_K:.6g} s on the frame members' "
                       "initial stiffness, both", "integrator": f"HHT alpha = {ALPHA} "
                       f"(OpenSees {1 + ALPHA})", "test": "NormDispIncr 1e-8, 25 iterations, both",
                       "dt": DT}
    ops.wipe()
    return out


def run_case(bays, storeys, window, solver) -> dict:
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", f"{bays}x{storeys}",
           "--window", repr(window), "--solvers", solver]
    out = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    if out.returncode != 0:
        raise RuntimeError(f"case {bays}x{storeys} {solver} failed:\n{out.stderr[-3000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def against_opensees(bays: int, storeys: int) -> bool:
    return bays <= OPENSEES_MAX[0] and storeys <= OPENSEES_MAX[1]


def opensees_missing() -> str | None:
    """Why OpenSees cannot be timed here, or None."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from opensees_building import OpenSeesMissing, import_opensees

    try:
        import_opensees()
    except OpenSeesMissing as exc:
        return str(exc)
    return None


def power_law(x, y) -> tuple[float, float]:
    """(c, p) of y = c x^p, least squares in logs."""
    p, logc = np.polyfit(np.log(np.asarray(x, float)), np.log(np.asarray(y, float)), 1)
    return float(np.exp(logc)), float(p)


def path(row: dict) -> str:
    """The solver's path and, when Newton iterated on the interface, that."""
    newton = row.get("newton") or ""
    return row["path"] + (", Newton on the interface" if newton.startswith("interface") else "")


def table(rows: list[dict]) -> str:
    lines = ["| k, S (bearings) | equations | solver path | steps | Newton its/step | "
             "CPU s | CPU ms/step | peak isolator displacement mm |", "|---" * 8 + "|"]
    for r in rows:
        lines.append(f"| {r['bays']}, {r['storeys']} ({r['bearings']}) | {r['equations']} | "
                     f"{path(r)} | {r['steps']} | {r['iterations'] / r['steps']:.2f} | "
                     f"{r['cpu']:.2f} | {1e3 * r['cpu'] / r['steps']:.1f} | {r['peak']:.3f} |")
    return "\n".join(lines)


def comparison(rows: list[dict]) -> str:
    """fem's default solver against OpenSees at each size both ran: CPU per step and peaks."""
    fem = {(r["bays"], r["storeys"]): r for r in rows if r["solver"] == "condensed"}
    lines = ["| k, S (bearings) | equations | fem path | fem ms/step | OpenSees ms/step | "
             "fem / OpenSees CPU | fem peak mm | OpenSees peak mm | difference |",
             "|---" * 9 + "|"]
    for o in rows:
        r = fem.get((o["bays"], o["storeys"]))
        if o["solver"] != "opensees" or r is None:
            continue
        a, b = 1e3 * r["cpu"] / r["steps"], 1e3 * o["cpu"] / o["steps"]
        lines.append(f"| {r['bays']}, {r['storeys']} ({r['bearings']}) | {r['equations']} | "
                     f"{path(r)} | {a:.2f} | {b:.2f} | {a / b:.2f} | {r['peak']:.2f} | "
                     f"{o['peak']:.2f} | {100 * (r['peak'] / o['peak'] - 1):+.2f} % |")
    return "\n".join(lines)


def fits(rows: list[dict], solvers) -> list[str]:
    out = []
    for solver in solvers:
        mine = [r for r in rows if r["solver"] == solver]
        if len(mine) > 1:
            c, p = power_law([r["equations"] for r in mine],
                             [r["cpu"] / r["steps"] for r in mine])
            out.append(f"{solver}: CPU per step ~ equations^{p:.2f} (all sizes)")
        flat = [r for r in mine if r["storeys"] == 1 and 2 <= r["bays"] <= 10]
        if len(flat) > 1:
            c, p = power_law([r["bearings"] for r in flat], [r["cpu"] / r["steps"] for r in flat])
            out.append(f"{solver}: at S = 1, CPU per step ~ bearings^{p:.2f} "
                       f"(k = {min(r['bays'] for r in flat)} ... {max(r['bays'] for r in flat)})")
    return out


def plot(rows: list[dict], path: Path, note: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10.0, 4.0))
    for solver, marker in (("condensed", "o"), ("full", "s"), ("opensees", "^")):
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


def memory(sizes, windows) -> int:
    """Peak RSS of fem's default solver against the number of steps (one fresh process per
    run): flat when nothing grows with the steps."""
    print("| k, S | equations | solver path | steps | peak RSS MB |\n|---|---|---|---|---|")
    for bays, storeys in sizes:
        for window in windows:
            r = run_case(bays, storeys, window, "condensed")
            print(f"| {bays}, {storeys} | {r['equations']} | {r['path']} | {r['steps']} | "
                  f"{r['max_rss_mb']:.0f} |", flush=True)
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default=SIZES)
    ap.add_argument("--window", type=float, default=1.0)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--solvers", default="condensed,opensees",
                    help="of condensed (fem's default solver), full (fem, the whole system "
                    "factorized), opensees (up to k, S = 8, 5, when openseespy is installed)")
    ap.add_argument("--check", action="store_true", help="first compare the fem and OpenSees "
                    "models input by input at each size timed against OpenSees")
    ap.add_argument("--memory", metavar="WINDOWS", help="instead: peak resident memory of fem "
                    "at each size against the number of steps, windows (s) e.g. 0.5,1,2,4")
    ap.add_argument("--worker")
    ap.add_argument("--no-plot", action="store_true")
    ap.add_argument("--replot", metavar="LOG", help="only the plot, from the JSON lines (one "
                    "per run) that an earlier run printed into LOG")
    args = ap.parse_args(argv)
    if args.replot:
        lines = Path(args.replot).read_text().splitlines()
        rows = [r for r in map(json.loads, (line for line in lines if line.startswith("{")))
                if "solver" in r]  # not the --check lines
        print(table(rows))
        print(comparison(rows))
        print("\n".join(fits(rows, ("condensed", "full", "opensees"))))
        plot(rows, ROOT / "docs" / "grid_family.png", f"({rows[0]['steps'] * DT:g} s window, "
             f"dt {DT} s)")
        return 0
    if args.worker:
        bays, storeys = (int(v) for v in args.worker.split("x"))
        if args.solvers == "check":
            print(json.dumps(check_inputs(bays, storeys)))
        else:
            print(json.dumps(worker(bays, storeys, args.window, args.solvers)))
        return 0
    sizes = [tuple(int(v) for v in s.split("x")) for s in args.sizes.split(",")]
    if args.memory:
        return memory(sizes, [float(w) for w in args.memory.split(",")])
    solvers = args.solvers.split(",")
    if "opensees" in solvers and opensees_missing():
        print(f"OpenSees not timed: {opensees_missing()}")
        solvers.remove("opensees")
    if args.check and "opensees" in solvers:
        for bays, storeys in sizes:
            if against_opensees(bays, storeys):
                print(json.dumps(run_case(bays, storeys, args.window, "check")), flush=True)
    runs: dict = {}
    for _ in range(args.repeats):
        for bays, storeys in sizes:
            for solver in solvers:
                if solver == "opensees" and not against_opensees(bays, storeys):
                    continue
                r = run_case(bays, storeys, args.window, solver)
                print(json.dumps(r), flush=True)
                runs.setdefault((bays, storeys, solver), []).append(r)
    rows = []
    for group in runs.values():
        row = dict(group[0])
        row["cpu"] = statistics.median(r["cpu"] for r in group)
        rows.append(row)
    print(table(rows))
    print(comparison(rows))
    print("\n".join(fits(rows, solvers)))
    if not args.no_plot:
        plot(rows, ROOT / "docs" / "grid_family.png",
             f"({args.window:g} s window, dt {DT} s; CPU median of {args.repeats})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
