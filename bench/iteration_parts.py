"""Benchmark (by hand): the cost of each part of one Newton iteration, in microseconds.

    .venv/bin/python bench/iteration_parts.py [case ...]   (cases of bench/run.py; default
                                                           building-x building-x-triple)

Runs the case's script for 2 s of record (so the bearings are sliding), then repeats each part
of an iteration on that state - the integrator's update (the domain's trial state and every
element group's update), the unbalance, the effective tangent, the linear solve and a whole
Newton iteration - many times, and then whole steps of the driver (which move on through the
record); prints the best of 7 rounds of thread CPU time (the least disturbed by other load).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import run as bench  # noqa: E402


def best(fn, number: int = 300, rounds: int = 7) -> float:
    out = []
    for _ in range(rounds):
        t = time.thread_time()
        for _ in range(number):
            fn()
        out.append((time.thread_time() - t) / number)
    return min(out) * 1e6


def parts(case: str) -> dict:
    from fem.script import load_script

    script_name, params, peaks, _ = bench.CASES[case]
    script = load_script(bench.SCRIPTS / script_name)
    values = script.resolve({**params, "duration": 2.0})
    session = bench.BenchSession(peaks)
    script.module.run(session, **values)
    analysis = session.analyses[-1]
    integ, solver, domain = analysis.integrator, analysis.solver, analysis.domain
    integ.new_step(analysis.integrator.dt)
    r = integ.form_unbalance()
    k = integ.form_tangent()
    dq = solver.solve(k, r)
    zero = np.zeros_like(dq)

    def update():
        integ.update(zero)

    def unbalance():
        integ._trial_forces = None
        integ.form_unbalance()

    def tangent():
        integ.form_tangent()

    def solve():
        solver.reset()
        solver.solve(k, r)

    def iteration():
        kk = integ.form_tangent()
        solver.solve(kk, r)
        integ.update(zero)
        integ.form_unbalance()

    clock = [domain.committed.time]

    def step():  # a whole step of the driver (its Newton iterations counted below)
        clock[0] += analysis_dt
        analysis._advance(analysis_dt, clock[0])

    analysis_dt = integ.dt
    integ.revert()
    its0 = len(analysis.iterations) and sum(analysis.iterations)
    steps0 = len(analysis.iterations)
    out = {"equations": domain.nfree,
           "groups": ", ".join(f"{g.type_name} x{len(g.tags)}" for g in domain.groups)}
    for name, fn in [("update", update), ("unbalance", unbalance), ("tangent", tangent),
                     ("solve", solve), ("iteration", iteration)]:
        out[name] = best(fn)
    out["step"] = best(step, number=100)
    out["its/step"] = (sum(analysis.iterations) - its0) / (len(analysis.iterations) - steps0)
    return out


def main(argv=None) -> int:
    cases = (argv if argv is not None else sys.argv[1:]) or ["building-x", "building-x-triple"]
    for case in cases:
        p = parts(case)
        per_step = p.pop("its/step")
        print(f"{case} ({p.pop('equations')} equations; {p.pop('groups')}): "
              + ", ".join(f"{k} {v:.1f} us" for k, v in p.items())
              + f" ({per_step:.2f} iterations per step: {p['step'] - per_step * p['iteration']:.0f}"
              " us per step besides the iterations)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
