"""Benchmark (run by hand): steps per second of the transient analysis.

    .venv/bin/python bench/bench_transient.py [steps]

1. Linear MDOF: a 2D frame of 10 bays x 20 stories (231 nodes, 420 elastic beams, 660 free
   DOFs), masses at every node, El Centro 180 along X, Rayleigh damping, average acceleration.
2. Nonlinear: the same frame on 11 friction springs at its base (velocity-dependent friction,
   the test element of tests/analysis/conftest.py, registered from there), El Centro x 2.15.

Each is timed with and without the energy bookkeeping; iterations per step are reported.
"""

import importlib.util
import sys
import time
from pathlib import Path

import numpy as np
from fem.models.ground_motions import el_centro

from fem import Model
from fem.damping import Rayleigh
from fem.groundmotion import G_MM
from fem.transient import TransientAnalysis

ROOT = Path(__file__).resolve().parent.parent


def register_test_elements():
    spec = importlib.util.spec_from_file_location(
        "analysis_test_elements", ROOT / "tests" / "analysis" / "conftest.py")
    spec.loader.exec_module(importlib.util.module_from_spec(spec))


def frame(bays=10, stories=20, isolated=False):
    m = Model(ndm=2)
    tag = lambda i, j: 1 + i + (bays + 1) * j  # noqa: E731
    for j in range(stories + 1):
        for i in range(bays + 1):
            m.node(tag(i, j), 6000.0 * i, 3500.0 * j)
            if j > 0 or isolated:
                m.mass(tag(i, j), 0.02)
    e = 0
    col = dict(E=200.0, A=2e4, Iz=4e8)
    beam = dict(E=200.0, A=1e4, Iz=3e8)
    for j in range(stories + 1):
        for i in range(bays + 1):
            if j < stories:
                e += 1
                m.element("elastic_beam_2d", e, (tag(i, j), tag(i, j + 1)), **col)
            if i < bays and (j > 0 or isolated):
                e += 1
                m.element("elastic_beam_2d", e, (tag(i, j), tag(i + 1, j)), **beam)
    for i in range(bays + 1):
        if isolated:
            ground = 10_000 + i
            m.node(ground, 6000.0 * i, -300.0)
            m.fix(ground)
            m.fix(tag(i, 0), "uy")
            e += 1
            m.element("test_friction_spring", e, (ground, tag(i, 0)), k=50.0, fy=0.5,
                      fy_fast=1.0, rate=0.1)
        else:
            m.fix(tag(i, 0))
    m.uniform_excitation("x", el_centro("180"), g=G_MM, factor=2.15 if isolated else 1.0)
    return m


def bench(name, build, steps, dt, energy, groups=None):
    model = build()
    damping = Rayleigh.stiffness_proportional(0.02, 1.0, groups=groups)
    analysis = TransientAnalysis(model, damping=damping, energy=energy)
    analysis.analyze(steps=5, dt=dt)  # warm-up: factorization, caches
    t0 = time.perf_counter()
    analysis.analyze(steps=steps, dt=dt)
    elapsed = time.perf_counter() - t0
    its = np.array(analysis.iterations[5:])
    print(f"{name:44s} nfree {model.domain().nfree:4d}  {steps / elapsed:7.0f} steps/s  "
          f"{1e3 * elapsed / its.sum():6.2f} ms/iteration  iterations/step {its.mean():.2f}"
          f"  energy={'on' if energy else 'off'}")


def main():
    steps = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
    register_test_elements()
    for energy in (False, True):
        bench("linear frame 10x20, El Centro", frame, steps, 0.01, energy)
        bench("isolated frame on friction springs, x 2.15", lambda: frame(isolated=True),
              steps, 0.005, energy, groups=("elastic_beam_2d",))


if __name__ == "__main__":
    main()
