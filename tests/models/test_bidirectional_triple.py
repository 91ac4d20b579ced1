"""The paper's 3D building on four native `triple_fp` bearings under bidirectional El Centro
(180 in X, 270 in Y, x 2.15), the first 3.5 s: the inner slider reaches its capacity (d2 = d3 =
19 mm, at t = 3.04 s); with its restrainer on it stops there, with it off (the series model's
assumption) it runs past it."""

import numpy as np
import pytest
from fem.integrators.hht import HHT
from fem.models.bearings import paper_bearing
from fem.models.buildings import TOTAL_WEIGHT, G, add_superstructure
from fem.models.ground_motions import el_centro
from fem.models.native_bearing import add_triple_fp_element

from fem import Constant, Model
from fem.damping import Rayleigh
from fem.transient import TransientAnalysis, static_gravity


def inner_slider_travel(inner_restrainer: bool, duration: float = 3.5) -> float:
    """Largest |u2|, |u3| (mm) of the four bearings over the first `duration` s."""
    model = Model(ndm=3)
    tags = add_superstructure(model, z0=125.0, fixed_base=False)
    bearing = paper_bearing("velocity", W=TOTAL_WEIGHT / 4)
    gravity = model.pattern("gravity", Constant())
    for i, joint in enumerate(tags.base_joints):
        x, y, _ = model.nodes[joint]
        model.fix(model.node(1 + i, x, y, 0.0))
        add_triple_fp_element(model, 1000 + i, 1 + i, joint, bearing,
                              inner_restrainer=inner_restrainer)
    for joint in tags.base_joints + tags.roof_joints:
        gravity.load(joint, fz=-TOTAL_WEIGHT * (1 / 3 if joint in tags.base_joints else 2 / 3) / 4)
    static_gravity(model, steps=1, patterns=["gravity"])
    for direction, component in (("x", "180"), ("y", "270")):
        model.uniform_excitation(direction, el_centro(component).scaled(2.15), g=G)
    travel = []

    class Inner:
        def record(self, domain):
            U = domain.group_by_type["triple_fp"].surfaces.U_c
            travel.append(np.linalg.norm(U[:, 1:3], axis=2).max())

    damping = Rayleigh.stiffness_proportional(0.0025, 0.20, groups=("elastic_beam_3d",))
    TransientAnalysis(model, HHT(-0.1), damping=damping, recorders=[Inner()]).analyze(
        duration, 0.005)
    return max(travel)


@pytest.mark.parametrize("inner_restrainer", [True, False])
def test_inner_slider_reaches_its_capacity(inner_restrainer):
    travel = inner_slider_travel(inner_restrainer)
    if inner_restrainer:  # held at 19 mm, up to the penetration of the 250 kN/mm restrainer
        assert 19.0 < travel < 20.5  # 19.55 mm
    else:
        assert travel > 25.0  # 30.5 mm
