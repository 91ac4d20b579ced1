"""The paper's isolated shear building in 3D: the frame of spec section 7 on four triple FP
bearings, one under each column (Fenz & Constantinou 2008, Figure 6). Units kN, mm, s; Z up.

`build_isolated_building` adds, to a new 3D model: four fixed ground nodes; one bearing from each
ground node up to the basemat joint above it (`bearing_height` mm); the superstructure of
`fem.models.buildings.add_superstructure(fixed_base=False)` (rigid roof and basemat as exact
rigid-body constraints, 1/3 of the weight at the basemat joints, 2/3 at the roof joints); a
gravity pattern ("gravity", the joint weights along -Z) and the named responses of the issue
(`declare_responses`).

Which bearing model stands under each column is chosen in one place, `BEARING_BUILDERS`:
``"series"`` is the Figure 4 assembly of three `fp_link` elements with restrainer gaps
(`fem.models.assembly.add_triple_fp`). A builder returns a `Bearing`, which says how to read the
relative displacements of FP elements 2 and 3 (surfaces 1 and 4) from the state; another
bearing model (the native ``triple`` element) is one more entry there.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from fem.models.assembly import add_triple_fp
from fem.models.bearings import paper_bearing, series_parameters
from fem.models.buildings import BAY, TOTAL_WEIGHT, BuildingTags, G, add_superstructure

from fem import Constant, Model
from fem.algorithms import Newton
from fem.errors import ModelError
from fem.expressions import Expression, accel, disp, element, hypot, reaction

BEARING_HEIGHT = 125.0  # mm, the Figure 4 link heights 50 + 25 + 50 (spec section 5)
PLAN = [(0.0, 0.0), (BAY, 0.0), (BAY, BAY), (0.0, BAY)]  # columns 1-4, as add_superstructure


@dataclass
class Bearing:
    """One bearing between a ground node and a basemat joint, as the building sees it.

    `fp2`, `fp3`: relative displacement (x, y) in mm across FP element 2 (surface 1) and FP
    element 3 (surface 4), as two response expressions (`fem.expressions`); `dbar`: their
    displacement capacity (mm);
    `handle`: what the builder created (e.g. the `TripleFPAssembly`).
    """

    ground: int
    basemat: int
    W: float
    dbar: float
    fp2: tuple[Expression, Expression]
    fp3: tuple[Expression, Expression]
    handle: object = None


def _relative(lower: int, upper: int) -> tuple[Expression, Expression]:
    return tuple(disp(upper, d) - disp(lower, d) for d in ("ux", "uy"))


def series_bearing(model, ground: int, basemat: int, *, friction: str, gaps, axis: float,
                   hysteresis: str = "bouc_wen", friction_factor: float = 1.0) -> Bearing:
    """The Figure 4 assembly of the paper's bearing (spec sections 4-6; inner element
    unlimited, as Table 3) between `ground` and `basemat`; `friction_factor` multiplies every
    friction coefficient (`paper_bearing`)."""
    series = series_parameters(paper_bearing(friction, W=TOTAL_WEIGHT / len(PLAN),
                                             friction_factor=friction_factor),
                               inner_capacity="unlimited")
    assembly = add_triple_fp(model, ground, basemat, series, gaps=gaps, axis=axis,
                             hysteresis=hysteresis)
    dbar = {e.surfaces: e.d for e in series.elements}
    if not math.isclose(dbar[(1,)], dbar[(4,)]):
        raise ModelError("isolated building: FP elements 2 and 3 need the same capacity")
    return Bearing(ground, basemat, series.W, dbar[(1,)], _relative(*assembly.link_ends((1,))),
                   _relative(*assembly.link_ends((4,))), assembly)


def triple_bearing(model, ground: int, basemat: int, *, friction: str, gaps, axis: float,
                   friction_factor: float = 1.0, heating: bool = False) -> Bearing:
    """The native `triple_fp` element of the paper's bearing (`fem.models.native_bearing`)
    between `ground` and `basemat`. Its restrainers are exact circles on each surface, so
    `gaps` and `axis` do not apply. FP elements 2 and 3 are read as their series-model
    equivalents, u1 (Reff1 - Reff2)/Reff1 and u4 (Reff4 - Reff3)/Reff4 (spec section 3).
    `heating`: friction that falls with the surfaces' temperature (`triple_fp_params`)."""
    from fem.models.native_bearing import add_triple_fp_element

    real = paper_bearing(friction, W=TOTAL_WEIGHT / len(PLAN), friction_factor=friction_factor)
    tag = max(model.elements, default=0) + 1
    add_triple_fp_element(model, tag, ground, basemat, real, heating=heating)
    R = real.R_eff

    def surface(i, scale):  # basic shears y, z of a vertical link act along global X, Y
        return tuple(scale * element(tag, "surface_displacement", f"u{i}{c}") for c in "yz")

    scale2, scale3 = (R[0] - R[1]) / R[0], (R[3] - R[2]) / R[3]
    return Bearing(ground, basemat, real.W, real.d[0] * scale2, surface(1, scale2),
                   surface(4, scale3), tag)


def first_newton(bearing: str) -> Newton:
    """The first algorithm of an earthquake analysis on `bearing` ("series" or "triple"):
    Newton with a line search for the series model (measured: a quarter fewer iterations and
    a fifth less CPU than plain Newton first, the same peaks), plain Newton for the native
    element (the line search takes it no fewer iterations). The fallbacks stay the default."""
    return Newton(line_search=bearing == "series")


# The one place where a bearing model is chosen: name -> builder(model, ground, basemat,
# friction=, gaps=, axis=, friction_factor=) returning a `Bearing`.
BEARING_BUILDERS: dict[str, Callable[..., Bearing]] = {"series": series_bearing,
                                                       "triple": triple_bearing}


@dataclass
class IsolatedBuilding:
    """What `build_isolated_building` created."""

    model: Model
    frame: BuildingTags
    bearings: list[Bearing] = field(default_factory=list)
    ground: list[int] = field(default_factory=list)

    @property
    def W(self) -> float:
        return sum(b.W for b in self.bearings)


def build_isolated_building(*, friction: str = "velocity", gaps=2, axis: float = 0.0,
                            bearing: str = "series", period: float = 0.20,
                            friction_factor: float = 1.0, heating: bool = False
                            ) -> IsolatedBuilding:
    """The 3D building on four bearings, its gravity pattern and named responses.

    `gaps`: restrainers per FP element 2 and 3 (2 along `axis` degrees from X, N >= 4 at
    360/N-degree steps from `axis`, or "circle"); `bearing`: a key of `BEARING_BUILDERS`;
    `friction_factor`: multiplies every friction coefficient of every bearing; `heating`
    (native element only): friction that falls with the surfaces' temperature.
    """
    if bearing not in BEARING_BUILDERS:
        raise ModelError(f"isolated building: bearing must be one of "
                         f"{', '.join(BEARING_BUILDERS)}, got {bearing!r}")
    if heating and bearing != "triple":
        raise ModelError("isolated building: heating=True needs bearing='triple' (the native "
                         "element; the series model has no surface temperatures)")
    extra = {"heating": True} if heating else {}
    model = Model(ndm=3)
    ground = [model.node(i + 1, x, y, 0.0) for i, (x, y) in enumerate(PLAN)]
    for tag in ground:
        model.fix(tag)
    frame = add_superstructure(model, z0=BEARING_HEIGHT, period=period, fixed_base=False)
    out = IsolatedBuilding(model, frame, ground=ground)
    for g, b in zip(ground, frame.base_joints, strict=True):
        out.bearings.append(BEARING_BUILDERS[bearing](model, g, b, friction=friction,
                                                      gaps=gaps, axis=axis,
                                                      friction_factor=friction_factor,
                                                      **extra))
    gravity = model.pattern("gravity", Constant())
    n = len(PLAN)
    for joint in frame.base_joints:
        gravity.load(joint, fz=-TOTAL_WEIGHT / 3 / n)
    for joint in frame.roof_joints:
        gravity.load(joint, fz=-TOTAL_WEIGHT * 2 / 3 / n)
    declare_responses(out)
    return out


def _plan(name_x, name_y, x, y, units, what):
    """(name, expression, units, description) of a plan pair and its resultant."""
    return [(name_x, x, units, what + ", X"), (name_y, y, units, what + ", Y"),
            (name_x[:-2], hypot(x, y), units, what + ", plan resultant")]


def declare_responses(building: IsolatedBuilding) -> None:
    """The named responses of `shear_building.py` (interfaces.md), on `building.model`, as
    expressions (`fem.expressions`: evaluated a block of steps at a time)."""
    m, frame, W = building.model, building.frame, building.W
    base, roof, ground = frame.base_master, frame.roof_master, tuple(building.ground)
    b1 = building.bearings[0]
    items = []
    items += _plan("isolator_displacement_x", "isolator_displacement_y",
                   disp(base, "ux"), disp(base, "uy"), "mm",
                   "isolation-system displacement (basemat relative to the ground)")
    items += _plan("isolator_force_ratio_x", "isolator_force_ratio_y",
                   -sum(reaction(g, "ux") for g in ground) / W,
                   -sum(reaction(g, "uy") for g in ground) / W, "-",
                   "total bearing shear / total weight")
    items[-1] = ("base_shear_ratio", items[-1][1], "-",
                 "resultant total bearing shear / total weight")
    items += _plan("roof_acceleration_x", "roof_acceleration_y",
                   accel(roof, "ux", absolute=True) / G, accel(roof, "uy", absolute=True) / G,
                   "g", "absolute roof acceleration")
    items += _plan("drift_x", "drift_y", disp(roof, "ux") - disp(base, "ux"),
                   disp(roof, "uy") - disp(base, "uy"), "mm",
                   "superstructure drift (roof relative to basemat)")
    for k, (x, y) in ((2, b1.fp2), (3, b1.fp3)):
        items += _plan(f"fp{k}_displacement_x", f"fp{k}_displacement_y", x, y, "mm",
                       f"relative displacement across FP element {k} of bearing 1")
    for i, g in enumerate(ground, 1):
        items.append((f"bearing_axial_force_{i}", reaction(g, "uz"), "kN",
                      f"axial force of bearing {i} (compression positive)"))
    for name, function, units, description in items:
        m.response(name, function, units=units, description=description)


def ngon_radius(angle, gaps: int, dbar: float, axis: float = 0.0) -> np.ndarray:
    """Distance (mm) from the centre to the boundary of the N-gon of `gaps` restrainers (its
    inscribed circle of radius `dbar`, a gap closes at normal `axis` + 360 k / N degrees) along
    the plan directions `angle` (radians)."""
    step = 2 * np.pi / gaps
    rel = np.mod(np.asarray(angle, float) - np.radians(axis) + step / 2, step) - step / 2
    return dbar / np.cos(rel)
