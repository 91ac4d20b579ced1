"""Benchmark (run by hand): the paper's 3D four-bearing building (Figure 6) on the native
`triple_fp` element against the Figure 4 series assembly (spec section 6).

    .venv/bin/python bench/bench_triple_fp.py [duration_s] [direction] [gaps] [inner]

Both models: the shear building of `fem.models.buildings` (rigid roof and basemat) on four
bearings of the paper (velocity-dependent friction), gravity, then El Centro 180 x 2.15 along X
(direction "x") or 180 in X and 270 in Y ("xy"), HHT alpha = -0.1, dt = 0.005 s, no recorders.
`gaps`: the series model's restrainers (default 2 for "x", "circle" for "xy"; or 8, ...);
`inner`: "off" (default, as the series model) or "on", the native element's inner restrainer.
Reports CPU seconds per step, global iterations per step, the peaks of both, and the speed
ratio.
"""

from __future__ import annotations

import sys
import time

import numpy as np
from fem.integrators.hht import HHT
from fem.models.assembly import add_triple_fp
from fem.models.bearings import paper_bearing, series_parameters
from fem.models.buildings import TOTAL_WEIGHT, G, add_superstructure
from fem.models.ground_motions import el_centro
from fem.models.native_bearing import add_triple_fp_element

from fem import Constant, Model
from fem.damping import Rayleigh
from fem.transient import TransientAnalysis, static_gravity

HEIGHT = 125.0  # mm, bearing height


def building(bearing: str, direction: str, gaps=2, inner: bool = False):
    model = Model(ndm=3)
    tags = add_superstructure(model, z0=HEIGHT, fixed_base=False)
    real = paper_bearing("velocity", W=TOTAL_WEIGHT / 4)
    series = series_parameters(real, inner_capacity="unlimited")
    gravity = model.pattern("gravity", Constant())
    for i, joint in enumerate(tags.base_joints):
        x, y, _ = model.nodes[joint]
        ground = model.node(1 + i, x, y, 0.0)
        model.fix(ground)
        if bearing == "series":
            add_triple_fp(model, ground, joint, series, gaps=gaps,
                          first_node=1000 + 100 * i, first_element=1000 + 100 * i)
        else:
            add_triple_fp_element(model, 1000 + i, ground, joint, real, inner_restrainer=inner)
    for joint in tags.base_joints + tags.roof_joints:
        share = 1 / 3 if joint in tags.base_joints else 2 / 3
        gravity.load(joint, fz=-TOTAL_WEIGHT * share / 4)
    return model, tags


def run(bearing: str, duration: float, direction: str, gaps=2, inner: bool = False):
    model, tags = building(bearing, direction, gaps, inner)
    static_gravity(model, steps=1, patterns=["gravity"])
    model.uniform_excitation("x", el_centro("180").scaled(2.15), g=G)
    if direction == "xy":
        model.uniform_excitation("y", el_centro("270").scaled(2.15), g=G)
    damping = Rayleigh.stiffness_proportional(0.0025, 0.20, groups=("elastic_beam_3d",))
    peaks = {"base_x": 0.0, "base_y": 0.0, "drift_x": 0.0, "radial": 0.0}
    base, roof = tags.base_master, tags.roof_master

    class Peaks:
        def record(self, domain):
            from fem.responses import StateView

            s = StateView(domain)
            bx, by = s.disp(base, "ux"), s.disp(base, "uy")
            for key, value in (("base_x", bx), ("base_y", by), ("radial", np.hypot(bx, by)),
                               ("drift_x", s.disp(roof, "ux") - s.disp(base, "ux"))):
                if abs(value) > abs(peaks[key]):
                    peaks[key] = value

    analysis = TransientAnalysis(model, HHT(-0.1), damping=damping, recorders=[Peaks()])
    from fem import domain as domain_module

    calls = {"n": 0}
    original = domain_module.Domain.set_trial

    def counting(self, *args, **kwargs):
        calls["n"] += 1
        return original(self, *args, **kwargs)

    domain_module.Domain.set_trial = counting
    t0 = time.process_time()
    try:
        analysis.analyze(duration, 0.005)
    finally:
        domain_module.Domain.set_trial = original
    cpu = time.process_time() - t0
    steps = round(duration / 0.005)
    return cpu / steps, calls["n"] / steps, peaks, len(model.nodes), len(model.elements)


def main() -> None:
    duration = float(sys.argv[1]) if len(sys.argv) > 1 else 10.0
    direction = sys.argv[2] if len(sys.argv) > 2 else "x"
    gaps = sys.argv[3] if len(sys.argv) > 3 else ("2" if direction == "x" else "circle")
    gaps = gaps if gaps == "circle" else int(gaps)
    inner = len(sys.argv) > 4 and sys.argv[4] == "on"
    out = {}
    for bearing in ("series", "triple"):
        out[bearing] = per_step, iters, peaks, nodes, elements = run(bearing, duration, direction,
                                                                     gaps, inner)
        print(f"{bearing:>7}: {nodes} nodes, {elements} elements, {1e3 * per_step:.2f} ms CPU "
              f"per step, {iters:.2f} iterations per step, peaks "
              + ", ".join(f"{k} {v:.3f}" for k, v in peaks.items()))
    ratio = out["series"][0] / out["triple"][0]
    diff = {k: out["triple"][2][k] / out["series"][2][k] - 1 for k in out["series"][2]
            if abs(out["series"][2][k]) > 1e-6}
    print(f"speed ratio series/triple: {ratio:.2f}; triple vs series peaks: "
          + ", ".join(f"{k} {100 * v:+.2f} %" for k, v in diff.items()))
    np.testing.assert_(np.isfinite(ratio))


if __name__ == "__main__":
    main()
