"""A k x k-bay, S-storey isolated frame building: the family of the large-model benchmarks.

Units kN, mm, s; Z up. The plan is a (k+1) x (k+1) grid of column lines at the paper building's
11 m bays (`fem.models.buildings.BAY`); levels are the basemat, `BEARING_HEIGHT` above the
ground, and S floors `STORY_HEIGHT` apart. Every column and every floor beam is an
`elastic_beam_3d`; the floors (basemat included) are grids of beams stiff in their plane (axial
and in-plane bending `STIFF` times the columns') and as flexible out of it as a column, so the
superstructure is a true 3D frame with 6 (k+1)^2 (S+1) equations. Each joint carries the paper
building's weight per column and level, 50 kN / 3 at the basemat and 2 x 50 kN / 3 at each floor
(lumped, as `add_superstructure`), and the columns' inertia gives one storey the paper's
fixed-base period (0.20 s) for that weight. Under each column one bearing, the paper's (Fenz &
Constantinou 2008, Table 3) scaled to the column's gravity load: the native `triple_fp` element
(``bearing="triple"``) or the Figure 4 series assembly (``"series"``).

k = 1, S = 1 is the paper building with beams in place of its rigid roof and basemat.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from fem.models.bearings import paper_bearing, series_parameters
from fem.models.buildings import BAY, COLUMN_E, STIFF, STORY_HEIGHT, G, column_inertia
from fem.models.isolated_building import BEARING_HEIGHT, PLAN, TOTAL_WEIGHT

from fem import Constant, Model
from fem.errors import ModelError

SHARE = TOTAL_WEIGHT / len(PLAN)  # kN per column and storey of the paper building (50)
PEAK = "isolator_displacement"


@dataclass
class GridBuilding:
    """What `build_grid_building` created: the model, the ground, basemat and floor joints
    (levels[0] is the basemat, lists in plan order) and the bearing elements' tags."""

    model: Model
    bays: int
    storeys: int
    ground: list[int] = field(default_factory=list)
    levels: list[list[int]] = field(default_factory=list)
    bearings: list[int] = field(default_factory=list)

    @property
    def W(self) -> float:
        """Total weight (kN)."""
        return SHARE * (1 / 3 + 2 / 3 * self.storeys) * (self.bays + 1) ** 2


def build_grid_building(bays: int, storeys: int = 1, *, bearing: str = "triple",
                        friction: str = "fast", period: float = 0.20) -> GridBuilding:
    """The k x k x S building (module docstring), its gravity pattern "gravity" and the response
    `PEAK` (plan displacement of the first basemat joint)."""
    if int(bays) < 1 or int(storeys) < 1:
        raise ModelError(f"grid building: bays and storeys must be >= 1, got {bays}, {storeys}")
    if bearing not in ("triple", "series"):
        raise ModelError(f"grid building: bearing must be 'triple' or 'series', got {bearing!r}")
    k, s = int(bays), int(storeys)
    line = k + 1
    plan = [(i * BAY, j * BAY) for j in range(line) for i in range(line)]
    model = Model(ndm=3)
    out = GridBuilding(model, k, s)
    weights = [SHARE / 3] + [SHARE * 2 / 3] * s
    inertia = column_inertia(period, SHARE * 2 / 3, columns=1)
    column = dict(E=COLUMN_E, G=COLUMN_E / 2.6, A=STIFF * inertia / STORY_HEIGHT**2,
                  Iy=inertia, Iz=inertia, J=STIFF * inertia)
    beam = dict(column, A=STIFF * inertia / BAY**2 * 1e2, Iz=STIFF * inertia)
    gravity = model.pattern("gravity", Constant())
    for n, (x, y) in enumerate(plan):
        out.ground.append(model.node(n + 1, x, y, 0.0))
        model.fix(out.ground[-1])
    tag = 0
    for level, weight in enumerate(weights):
        z = BEARING_HEIGHT + level * STORY_HEIGHT
        joints = []
        for n, (x, y) in enumerate(plan):
            joints.append(model.node(1000 * (level + 1) + n + 1, x, y, z))
            model.mass(joints[-1], weight / G)
            gravity.load(joints[-1], fz=-weight)
        out.levels.append(joints)
        for a, b in _grid_edges(line):
            tag += 1
            model.element("elastic_beam_3d", tag, (joints[a], joints[b]), **beam)
        if level:
            for below, above in zip(out.levels[-2], joints, strict=True):
                tag += 1
                model.element("elastic_beam_3d", tag, (below, above), **column)
    load = sum(weights)
    for ground, base in zip(out.ground, out.levels[0], strict=True):
        tag += 1
        out.bearings.append(_bearing(model, tag, ground, base, bearing, friction, load))
    first = out.levels[0][0]
    model.response(PEAK, lambda st: float(np.hypot(*st.disp(first)[:2])), units="mm",
                   description="isolation-system displacement, plan resultant")
    return out


def _grid_edges(line: int) -> list[tuple[int, int]]:
    """Plan-index pairs of the beams of one level: along X, then along Y."""
    edges = [(j * line + i, j * line + i + 1) for j in range(line) for i in range(line - 1)]
    return edges + [(j * line + i, (j + 1) * line + i) for j in range(line - 1)
                    for i in range(line)]


def _bearing(model, tag, ground, base, kind, friction, load) -> int:
    """The paper's bearing scaled to `load` kN between `ground` and `base`; returns the tag of
    its (first) element."""
    real = paper_bearing(friction, W=load)
    if kind == "triple":
        from fem.models.native_bearing import add_triple_fp_element

        return add_triple_fp_element(model, tag, ground, base, real)
    from fem.models.assembly import add_triple_fp

    first = max(model.elements, default=0) + 1
    add_triple_fp(model, ground, base, series_parameters(real, inner_capacity="unlimited"),
                  gaps=8, axis=0.0)
    return first
