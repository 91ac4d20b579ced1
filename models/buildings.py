"""The one-story shear building of Fenz & Constantinou (2008), Figure 6 (spec section 7).

Units kN, mm, s. Z is vertical (up), X and Y are the principal directions. One bay by one bay
(11 m x 11 m), story height 3.66 m. Column moments of inertia follow from the shear-building
formula so that the fixed-base period is `period` in both directions: four columns fixed at
both ends give k = 4 x 12 E I / h^3 = (2 pi / T)^2 W_roof / g. Roof and basemat are rigid,
modelled exactly as rigid-body constraints (`Model.rigid_beam`), not as stiff beams. Weights are
lumped at the beam-column joints: 2/3 of the total at the roof, 1/3 at the basemat; frame
elements are massless.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from fem.groundmotion import G_MM as G  # mm/s^2

BAY = 11000.0
STORY_HEIGHT = 3660.0
TOTAL_WEIGHT = 200.0
COLUMN_E = 200.0  # kN/mm^2 (steel)
STIFF = 1.0e4  # factor making axial, torsional and shear stiffness "large" (spec section 7)


def column_inertia(period: float = 0.20, roof_weight: float = TOTAL_WEIGHT * 2 / 3,
                   height: float = STORY_HEIGHT, E: float = COLUMN_E, columns: int = 4) -> float:
    """Moment of inertia (mm^4) of each column for a fixed-base period `period` (s)."""
    k_story = (2 * math.pi / period) ** 2 * roof_weight / G  # kN/mm
    return k_story * height**3 / (12.0 * E * columns)


@dataclass
class BuildingTags:
    """Tags created by `add_superstructure`: joints listed in plan order (corners 1-4)."""

    base_joints: list[int] = field(default_factory=list)
    roof_joints: list[int] = field(default_factory=list)
    columns: list[int] = field(default_factory=list)

    @property
    def roof_master(self) -> int:
        return self.roof_joints[0]

    @property
    def base_master(self) -> int:
        return self.base_joints[0]


def add_superstructure(model, *, z0: float = 0.0, period: float = 0.20,
                       total_weight: float = TOTAL_WEIGHT, fixed_base: bool = True,
                       first_node: int = 101, first_element: int = 101) -> BuildingTags:
    """Add the building's frame, rigid roof and basemat, and lumped masses to a 3D `model`.

    With `fixed_base` the base joints are fixed; otherwise the basemat is a rigid body carried
    by whatever the caller connects under the base joints (the isolators).
    """
    if model.ndm != 3 or model.ndf != 6:
        raise ValueError("the shear building needs a 3D model with 6 DOFs per node")
    inertia = column_inertia(period, total_weight * 2 / 3)
    section = dict(E=COLUMN_E, G=COLUMN_E / 2.6, A=STIFF * inertia / STORY_HEIGHT**2,
                   Iy=inertia, Iz=inertia, J=STIFF * inertia)
    plan = [(0.0, 0.0), (BAY, 0.0), (BAY, BAY), (0.0, BAY)]
    tags = BuildingTags()
    for level, z in enumerate((z0, z0 + STORY_HEIGHT)):
        joints = tags.base_joints if level == 0 else tags.roof_joints
        weight = total_weight * (1 / 3 if level == 0 else 2 / 3) / len(plan)
        for i, (x, y) in enumerate(plan):
            tag = model.node(first_node + 10 * level + i, x, y, z)
            model.mass(tag, weight / G)
            joints.append(tag)
    for i, (b, r) in enumerate(zip(tags.base_joints, tags.roof_joints, strict=True)):
        tags.columns.append(model.element("elastic_beam_3d", first_element + i, (b, r),
                                          **section))
    for joint in tags.roof_joints[1:]:
        model.rigid_beam(tags.roof_master, joint)
    if fixed_base:
        for joint in tags.base_joints:
            model.fix(joint)
    else:
        for joint in tags.base_joints[1:]:
            model.rigid_beam(tags.base_master, joint)
    return tags


@dataclass
class BearingShareTags:
    """Tags of `add_bearing_share`: ground, basemat and roof nodes, the column element."""

    ground: int
    basemat: int
    roof: int
    column: int


def add_bearing_share(model, *, bearing_height: float = 125.0, period: float = 0.20,
                      total_weight: float = TOTAL_WEIGHT, bearings: int = 4) -> BearingShareTags:
    """The building reduced to one bearing and its share of it, in a 2D `model` (Y up).

    For motion along one principal axis the symmetric building on identical bearings is the
    same as one bearing carrying 1/`bearings` of it: a basemat node (1/3 of the share's weight)
    on the bearing, a roof node (2/3) on one column of stiffness (2 pi / T)^2 m_roof, both kept
    from rotating as the rigid basemat and roof keep them. The caller connects the bearing
    between `ground` and `basemat` (e.g. `fem.models.assembly.add_triple_fp`) and loads gravity.
    """
    if model.ndm != 2 or model.ndf != 3:
        raise ValueError("add_bearing_share needs a 2D model with 3 DOFs per node")
    share = total_weight / bearings
    inertia = column_inertia(period, share * 2 / 3, columns=1)
    ground = model.node(1, 0.0, 0.0)
    basemat = model.node(2, 0.0, bearing_height)
    roof = model.node(3, 0.0, bearing_height + STORY_HEIGHT)
    model.fix(ground)
    model.fix(basemat, "rz")
    model.fix(roof, "rz")
    model.mass(basemat, ux=share / 3 / G, uy=share / 3 / G)
    model.mass(roof, ux=share * 2 / 3 / G, uy=share * 2 / 3 / G)
    column = model.element("elastic_beam_2d", 1, (basemat, roof), E=COLUMN_E,
                           A=STIFF * inertia / STORY_HEIGHT**2, Iz=inertia)
    return BearingShareTags(ground, basemat, roof, column)
