"""Benchmark (by hand): the cost of each part of one Newton iteration, in microseconds.

    .venv/bin/python bench/iteration_parts.py [case ...]   (cases of bench/run.py; default
                                                           building-x building-x-triple)

Runs the case's script for 2 s of record (so the bearings are sliding), then repeats each part
of an iteration on the Python hooks on that state - the integrator's update (the domain's trial
state and every element group's update), the unbalance, the effective tangent, the linear
solve and a whole Newton iteration - many times, and then whole steps of the driver (which
move on through the record), first on the Python hooks, then compiled (`fem.compiled_newton`,
with the time inside the compiled call); prints the best of 7 rounds of thread CPU time (the
least disturbed by other load).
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
    out = {"equations": domain.nfree,
           "groups": ", ".join(f"{g.type_name} x{len(g.tags)}" for g in domain.groups)}
    for name, fn in [("update", update), ("unbalance", unbalance), ("tangent", tangent),
                     ("solve", solve), ("iteration", iteration)]:
        out[name] = best(fn)
    algorithm = analysis.algorithm
    algorithm.compiled = False  # whole steps on the Python hooks
    its0, steps0 = sum(analysis.iterations), len(analysis.iterations)
    out["step"] = best(step, number=100)
    out["its/step"] = (sum(analysis.iterations) - its0) / (len(analysis.iterations) - steps0)
    algorithm.compiled = True
    calls = _timed_compiled_calls()
    rounds = []  # (us per step, us per compiled call, iterations per step) of each round
    for _ in range(7):
        its0, steps0, calls[:] = sum(analysis.iterations), len(analysis.iterations), [0.0, 0]
        t = time.thread_time()
        for _ in range(100):
            step()
        rounds.append(((time.thread_time() - t) / 100 * 1e6,
                       calls[0] / max(calls[1], 1) * 1e6,
                       (sum(analysis.iterations) - its0) / (len(analysis.iterations) - steps0)))
    out["compiled step"], out["compiled call"], out["compiled its/step"] = min(rounds)
    return out


def _timed_compiled_calls() -> list:
    """[thread CPU s, calls] of the compiled Newton calls from now on (wraps the generated
    step functions that `fem.compiled_newton.step_function` hands out)."""
    from fem import compiled_newton

    totals = [0.0, 0]  # reset by the caller per round
    original = getattr(compiled_newton, "_untimed_step_function", compiled_newton.step_function)
    compiled_newton._untimed_step_function = original

    def timed_step_function(kernels):
        step = original(kernels)
        if step is None:
            return None

        def timed(*args):
            t = time.thread_time()
            result = step(*args)
            totals[0] += time.thread_time() - t
            totals[1] += 1
            return result
        return timed
    compiled_newton.step_function = timed_step_function
    return totals


def main(argv=None) -> int:
    cases = (argv if argv is not None else sys.argv[1:]) or ["building-x", "building-x-triple"]
    for case in cases:
        p = parts(case)
        per_step, compiled_its = p.pop("its/step"), p.pop("compiled its/step")
        call = p.get("compiled call", float("nan"))
        print(f"{case} ({p.pop('equations')} equations; {p.pop('groups')}): "
              + ", ".join(f"{k} {v:.1f} us" for k, v in p.items())
              + f" ({per_step:.2f} iterations per step: {p['step'] - per_step * p['iteration']:.0f}"
              f" us per step besides the iterations; compiled: {compiled_its:.2f} iterations "
              f"per step, {call / compiled_its:.1f} us per iteration in the compiled call, "
              f"{p['compiled step'] - call:.0f} us per step outside it)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
