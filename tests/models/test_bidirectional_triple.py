"""The paper's 3D building on four native `triple_fp` bearings under bidirectional El Centro
(180 in X, 270 in Y, x 2.15): the inner slider reaches its capacity (d2 = d3 = 19 mm, at
t = 3.04 s); with its restrainer on it stops there, with it off (the series model's assumption)
it runs past it. With it off, the peaks against the Figure 4 series model with `gaps=circle`
over the first 6.2 s (the peaks of the full record come at 6.0-6.05 s)."""

import numpy as np
import pytest
from fem.integrators.hht import HHT
from fem.models.assembly import add_triple_fp
from fem.models.bearings import paper_bearing, series_parameters
from fem.models.buildings import TOTAL_WEIGHT, G, add_superstructure
from fem.models.ground_motions import el_centro
from fem.models.native_bearing import add_triple_fp_element
from fem.models.oracle import loop_energy, steady_cycle
from fem.models.scripts.cyclic_test import HEIGHT, apply_weight, cycle_analysis

from fem import Constant, Model
from fem.damping import Rayleigh
from fem.loads import Sine
from fem.responses import StateView
from fem.transient import TransientAnalysis, static_gravity


def bidirectional(bearing: str, duration: float, inner_restrainer: bool = False,
                  dt: float = 0.005) -> dict:
    """Peaks of the building on `bearing` ("triple": native, "series": Figure 4 assembly with
    the circular gap): resultant isolator displacement and drift along X (mm), and for "triple"
    the largest |u2|, |u3| of the four bearings (mm)."""
    model = Model(ndm=3)
    tags = add_superstructure(model, z0=125.0, fixed_base=False)
    real = paper_bearing("velocity", W=TOTAL_WEIGHT / 4)
    gravity = model.pattern("gravity", Constant())
    for i, joint in enumerate(tags.base_joints):
        x, y, _ = model.nodes[joint]
        model.fix(model.node(1 + i, x, y, 0.0))
        if bearing == "triple":
            add_triple_fp_element(model, 1000 + i, 1 + i, joint, real,
                                  inner_restrainer=inner_restrainer)
        else:
            add_triple_fp(model, 1 + i, joint, series_parameters(real, inner_capacity="unlimited"),
                          gaps="circle", first_node=1000 + 100 * i, first_element=1000 + 100 * i)
    for joint in tags.base_joints + tags.roof_joints:
        gravity.load(joint, fz=-TOTAL_WEIGHT * (1 / 3 if joint in tags.base_joints else 2 / 3) / 4)
    static_gravity(model, steps=1, patterns=["gravity"])
    for direction, component in (("x", "180"), ("y", "270")):
        model.uniform_excitation(direction, el_centro(component).scaled(2.15), g=G)
    peaks = dict.fromkeys(("radial", "drift_x", "inner"), 0.0)
    base, roof = tags.base_master, tags.roof_master

    class Peaks:
        def record(self, domain):
            s = StateView(domain)
            values = {"radial": np.hypot(s.disp(base, "ux"), s.disp(base, "uy")),
                      "drift_x": abs(s.disp(roof, "ux") - s.disp(base, "ux"))}
            if bearing == "triple":
                U = domain.group_by_type["triple_fp"].surfaces.U_c
                values["inner"] = np.linalg.norm(U[:, 1:3], axis=2).max()
            for key, value in values.items():
                peaks[key] = max(peaks[key], float(value))

    damping = Rayleigh.stiffness_proportional(0.0025, 0.20, groups=("elastic_beam_3d",))
    TransientAnalysis(model, HHT(-0.1), damping=damping, recorders=[Peaks()]).analyze(
        duration, dt)
    return peaks


@pytest.mark.parametrize("inner_restrainer", [True, False])
def test_inner_slider_reaches_its_capacity(inner_restrainer):
    travel = bidirectional("triple", 3.5, inner_restrainer)["inner"]
    if inner_restrainer:  # held at 19 mm, up to the penetration of the 250 kN/mm restrainer
        assert 19.0 < travel < 20.5  # 19.58 mm
    else:
        assert travel > 25.0  # 29.68 mm


def test_against_the_series_model_with_the_circular_gap():
    """Inner restrainer off (as the series model), dt = 0.0025 s (both converged in the step:
    the native resultant is 201.709, 201.703, 201.706 mm at dt = 5, 2.5, 1 ms, the series
    model's 199.16 and 199.02 mm at 5 and 2.5 ms): resultant isolator displacement +1.35 %
    (201.70 mm against 199.02 mm), drift along X +3.5 % (9.42 mm against 9.10 mm). The
    difference is the series model's, in plan (README, "The native triple FP element";
    `test_series_model_differs_in_plan_only`). Within 2 % and 5 %, and regression bounds."""
    native = bidirectional("triple", 6.2, dt=0.0025)
    series = bidirectional("series", 6.2, dt=0.0025)
    assert native["radial"] == pytest.approx(series["radial"], rel=0.02)
    assert native["drift_x"] == pytest.approx(series["drift_x"], rel=0.05)
    assert 0.012 < native["radial"] / series["radial"] - 1 < 0.015
    assert 0.03 < native["drift_x"] / series["drift_x"] - 1 < 0.04
    coarse = bidirectional("triple", 6.2, dt=0.005)
    assert coarse["radial"] == pytest.approx(native["radial"], rel=1e-4)  # 3e-5


def orbit_energy(bearing: str, across: float) -> float:
    """Energy / W (mm) dissipated in the second cycle of a slow plan orbit of one bearing
    (constant friction, no restrainer reached): ux = 60 sin(wt), uy = `across` sin(2wt) (a
    figure eight), period 10 s, 800 steps per cycle, displacement-controlled."""
    real = paper_bearing("single")
    series = series_parameters(real, inner_capacity="unlimited")
    model = Model(ndm=3)
    bottom, top = model.node(1, 0.0, 0.0, 0.0), model.node(2, 0.0, 0.0, HEIGHT)
    model.fix(bottom)
    model.fix(top, "rx", "ry", "rz")
    if bearing == "triple":
        add_triple_fp_element(model, 1, bottom, top, real, inner_restrainer=False)
    else:
        add_triple_fp(model, bottom, top, series, gaps="circle")
    model.pattern("weight", Constant()).load(top, fz=-series.W)
    model.pattern("x", Sine(10.0, amplitude=60.0)).impose(top, ux=1.0)
    model.pattern("y", Sine(5.0, amplitude=across)).impose(top, uy=1.0)
    path = []

    class Path:
        def record(self, domain):
            s = StateView(domain)
            path.append([s.time, s.disp(top, "ux"), s.disp(top, "uy"),
                         -s.reaction(bottom, "ux"), -s.reaction(bottom, "uy")])

    apply_weight(model)
    cycle_analysis(model, "single", [Path()]).analyze(20.0, 10.0 / 800)
    p = np.array(path)
    p = p[p[:, 0] >= 10.0 - 1e-9, 1:]  # the whole second cycle, t = 10 s to 20 s
    assert len(p) == 801
    return float(np.sum(0.5 * (p[1:, 2:] + p[:-1, 2:]) * np.diff(p[:, :2], axis=0))) / series.W


def test_series_model_differs_in_plan_only():
    """Along one axis the series model is exact: the same energy per cycle as the native
    element (7.161 and 7.162 mm, within 2e-4 of each other) and as the closed form (Table 1
    with Masing's rule, 7.165 mm: within 7e-4, the Bouc-Wen rounding). In plan it is not: its
    inner element's friction follows u2 + u3 + (Reff2 u1)/Reff1 + (Reff3 u4)/Reff4 rather than
    surfaces 2 and 3 each, and in the figure eight it dissipates 2.5 % more (11.08 mm against
    10.81 mm)."""
    along = orbit_energy("series", 0.0), orbit_energy("triple", 0.0)
    real = series_parameters(paper_bearing("single"), inner_capacity="unlimited")
    loop = steady_cycle(real, 60.0)  # Table 1 with Masing's rule
    closed = loop_energy(loop.path_u, loop.path_F) / real.W
    assert along[0] == pytest.approx(closed, rel=1e-3)  # 6.6e-4
    assert along[1] == pytest.approx(closed, rel=1e-3)  # 4.7e-4
    assert along[0] == pytest.approx(along[1], rel=5e-4)
    plan = orbit_energy("series", 30.0), orbit_energy("triple", 30.0)
    assert 0.02 < plan[0] / plan[1] - 1 < 0.03
