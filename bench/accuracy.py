"""Benchmark (run by hand): accuracy against the time step, native element and OpenSees.

    .venv/bin/python bench/accuracy.py [--duration S] [--scales 2.10 2.15 ...]
                                       [--dts 0.005 0.0025] [--reference-dt 0.0005]
                                       [--plot FILE]

The problem `bench/run.py` times both programs on: the 3D building along X on four triple FP
bearings with constant friction at the fast values, HHT alpha = -0.1, El Centro 180 x `scale`;
ours on the native `triple_fp` element (models/scripts/shear_building.py, bearing=triple,
friction=fast), OpenSees on four `TripleFrictionPendulum` elements (bench/opensees_building.py).
Each program runs every scale factor at each dt and at the reference dt, and each coarse run is
compared with that program's own reference run (its converged value):

* the error of the peak isolation displacement (largest magnitude over the recorded steps);
* the RMS over the record of the error of the isolation displacement history (the reference
  history interpolated at the coarse run's times).

One record's peak error at one dt depends on where the step grid falls on the motion: it comes
out of either sign and changes by tenths of a mm when the record is scaled by 1 %, so the
default runs seven scale factors around the paper's 2.15 and reports the means over them
besides each run. CPU is `time.process_time` of the earthquake stage; the runs are in this
process, one after the other (ours after one short warm-up run, so that no compilation is
timed). `--plot FILE`: mean RMS error against median CPU (work-precision), one line per program
through its time steps. Needs `openseespy` (the `bench` extra).
"""

from __future__ import annotations

import argparse
import contextlib
import statistics
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
SCALES = (2.10, 2.12, 2.14, 2.15, 2.16, 2.18, 2.20)
PROGRAMS = ("native", "opensees")


class HistorySession:
    """The input-script session (docs/scripts.md) keeping the isolation displacement of every
    recorded step and the CPU time of the earthquake stage."""

    def __init__(self):
        self.history, self.cpu = [], None

    def start(self, model, recorders=(), **_):
        from fem.responses import StateView

        self.view, self.response = StateView, model.responses["isolator_displacement_x"]
        return [self]

    def record(self, domain) -> None:
        self.history.append((domain.committed.time,
                             float(self.response.evaluate(self.view(domain)))))

    @contextlib.contextmanager
    def stage(self, name, analysis=None, **_):
        cpu = time.process_time()
        yield lambda fraction: None
        if name == "earthquake":
            self.cpu = time.process_time() - cpu


def run_native(scale: float, dt: float, duration: float) -> tuple[np.ndarray, float]:
    """(history (steps, 2): time, isolation displacement mm; CPU s) of our building."""
    from fem.script import load_script

    script = load_script(ROOT / "models" / "scripts" / "shear_building.py")
    values = script.resolve({"direction": "x", "bearing": "triple", "friction": "fast",
                             "scale": scale, "dt": dt, "duration": duration})
    session = HistorySession()
    script.module.run(session, **values)
    return np.array(session.history), session.cpu


def run_opensees(scale: float, dt: float, duration: float) -> tuple[np.ndarray, float]:
    """The same for the OpenSees building (constant friction at the fast values)."""
    import opensees_building as osb

    ops = osb.import_opensees()
    history = []
    try:
        osb.build(ops, "fast")
        osb.apply_gravity(ops)
        cpu = time.process_time()
        osb.earthquake(ops, dt, duration, scale=scale, history=history)
        cpu = time.process_time() - cpu
    finally:
        ops.wipe()
    return np.array(history), cpu


RUNNERS = {"native": run_native, "opensees": run_opensees}


def errors(coarse: np.ndarray, reference: np.ndarray) -> tuple[float, float]:
    """(peak error, RMS history error) of `coarse` against `reference` (mm)."""
    peak = coarse[np.argmax(np.abs(coarse[:, 1])), 1]
    ref_peak = reference[np.argmax(np.abs(reference[:, 1])), 1]
    diff = coarse[:, 1] - np.interp(coarse[:, 0], reference[:, 0], reference[:, 1])
    return float(abs(peak) - abs(ref_peak)), float(np.sqrt(np.mean(diff**2)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=40.0, help="s of record (default 40)")
    ap.add_argument("--scales", type=float, nargs="+", default=SCALES)
    ap.add_argument("--dts", type=float, nargs="+", default=(0.005, 0.0025))
    ap.add_argument("--reference-dt", type=float, default=0.0005)
    ap.add_argument("--plot", type=Path, help="write the work-precision plot to this file")
    args = ap.parse_args()
    import opensees_building as osb

    try:
        osb.import_opensees()
    except osb.OpenSeesMissing as exc:
        raise SystemExit(f"bench/accuracy.py compares with OpenSees: {exc} (pip install "
                         f"-e '.[bench]')") from None
    run_native(2.15, 0.005, 0.05)  # compile (or load) the kernels before anything is timed
    rows = {}  # (program, dt) -> list of (cpu, peak, peak error, rms error)
    print(f"{args.duration:g} s of El Centro 180, constant friction (fast values), HHT -0.1; "
          f"errors against each program's own run at dt = {args.reference_dt:g} s (mm)")
    for scale in args.scales:
        for program in PROGRAMS:
            reference, _ = RUNNERS[program](scale, args.reference_dt, args.duration)
            ref_peak = float(np.max(np.abs(reference[:, 1])))
            line = [f"scale {scale:.3f} {program:>8}: converged {ref_peak:.3f}"]
            for dt in args.dts:
                history, cpu = RUNNERS[program](scale, dt, args.duration)
                peak_error, rms = errors(history, reference)
                rows.setdefault((program, dt), []).append((cpu, peak_error, rms))
                line.append(f"dt {dt:g}: peak error {peak_error:+.3f}, RMS {rms:.3f} "
                            f"({cpu:.2f} s)")
            print("; ".join(line), flush=True)
    print(f"\nMeans over {len(args.scales)} scale factors:\n")
    print("| program | dt (s) | CPU s | mean abs(peak error) mm | largest mm | mean RMS error mm |")
    print("|---|---|---|---|---|---|")
    for (program, dt), values in rows.items():
        cpu, peak, rms = (np.array(v) for v in zip(*values, strict=True))
        print(f"| {program} | {dt:g} | {statistics.median(cpu):.2f} | "
              f"{np.mean(np.abs(peak)):.3f} | {np.max(np.abs(peak)):.3f} | "
              f"{np.mean(rms):.3f} |")
    if args.plot:
        plot(rows, args.plot)


def plot(rows: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    for program, label in (("native", "fem triple_fp"), ("opensees", "OpenSees TFP")):
        points = [(dt, np.median([v[0] for v in values]), np.mean([v[2] for v in values]))
                  for (p, dt), values in rows.items() if p == program]
        _, cpu, rms = zip(*points, strict=True)
        ax.loglog(cpu, rms, "o-", label=label)
        for dt, x, y in points:
            ax.annotate(f"dt {dt:g}", (x, y), textcoords="offset points", xytext=(5, 4),
                        fontsize=8)
    ax.set_xlabel("CPU s (median over the records)")
    ax.set_ylabel("RMS error of the isolation displacement (mm)")
    ax.set_title("Work-precision, building along X, constant friction", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"plot: {path}")


if __name__ == "__main__":
    main()
