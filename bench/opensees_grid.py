"""The k x k x S grid building of `fem.models.grid_building` in OpenSees (openseespy), for
`bench/grid_family.py`. Units kN, mm, s; Z up.

Built independently from the same numbers (not translated from the fem model):

* the same node tags: ground nodes 1 ... (k+1)^2 (fixed), the joints of level l (0: basemat)
  1000 (l + 1) + n, the basemat `BEARING_HEIGHT` above the ground, floors `STORY_HEIGHT` apart;
  every joint carries the column share of the paper building's weight (1/3 at the basemat, 2/3
  at each floor) as mass on the three translations and as gravity load;
* ``elasticBeamColumn`` members with the sections of `fem.models.grid_building` (columns, and
  floor beams stiff in their plane); ``geomTransf Linear`` with vecxz = Z for the beams and X
  for the columns, as fem's default orientation;
* one ``TripleFrictionPendulum`` (Dao's model) under each column, the paper's bearing scaled to
  the column's load: pendulum 1 the inner slider (surfaces 2, 3), 2 and 3 the outer surfaces
  1 and 4; ``Coulomb`` friction at the fast values; vertical ``Elastic`` kv, rotations k_rot of
  the native element; uy 0.01 mm (`bench/opensees_building.py`);
* gravity static in one load step, held (``loadConst``, time 0); then the same window of El
  Centro 180 x 2.15 along X as a ``Path`` series; HHT (OpenSees alpha = 1 + ours); Rayleigh
  damping stiffness-proportional (initial stiffness) on the frame members only
  (``region -rayleigh 0 0 betaK0 0``); ``NormDispIncr`` 1e-8, 25 iterations (fem's Newton
  default), with `bench/opensees_building.Stepper`'s fallbacks; ``UmfPack`` system, ``RCM``
  numberer, ``Plain`` constraints.
"""

from __future__ import annotations

import math
import time

import numpy as np
from fem.models.bearings import paper_bearing
from fem.models.buildings import BAY, COLUMN_E, STIFF, STORY_HEIGHT, G, column_inertia
from fem.models.grid_building import SHARE
from fem.models.isolated_building import BEARING_HEIGHT
from fem.models.native_bearing import K_ROT, KV

try:  # as bench.opensees_grid (the tests) or from bench/ (python bench/grid_family.py)
    from bench.opensees_building import KV_TENSION, MIN_FV, TEST, TOL, UY, Stepper
except ImportError:
    from opensees_building import KV_TENSION, MIN_FV, TEST, TOL, UY, Stepper

BEAM_TRANSF, COLUMN_TRANSF = 1, 2
BEARING_TAG = 100000  # bearing element tags start above the frame's


def plan(bays: int) -> list[tuple[float, float]]:
    line = bays + 1
    return [(i * BAY, j * BAY) for j in range(line) for i in range(line)]


def joint(level: int, n: int) -> int:
    """Tag of joint n (0-based, plan order) of `level` (0: basemat), as fem's grid building."""
    return 1000 * (level + 1) + n + 1


def frame_elements(bays: int, storeys: int) -> list[tuple[int, int, int, str]]:
    """(tag, node i, node j, "beam" or "column") of every frame member, plan order."""
    line = bays + 1
    edges = [(j * line + i, j * line + i + 1) for j in range(line) for i in range(line - 1)]
    edges += [(j * line + i, (j + 1) * line + i) for j in range(line - 1) for i in range(line)]
    members = []
    for level in range(storeys + 1):
        members += [(joint(level, a), joint(level, b), "beam") for a, b in edges]
        if level:
            members += [(joint(level - 1, n), joint(level, n), "column")
                        for n in range(line * line)]
    return [(tag, *m) for tag, m in enumerate(members, start=1)]


def build(ops, bays: int, storeys: int, *, fixed_base: bool = False,
          friction: str = "fast") -> dict:
    """The building in a fresh OpenSees domain; `fixed_base`: the basemat joints fixed and no
    bearings (for the frame's periods). Returns {"frame": member tags, "bearings": tags,
    "first": the first basemat joint}."""
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    inertia = column_inertia(0.20, SHARE * 2 / 3, columns=1)
    column = dict(A=STIFF * inertia / STORY_HEIGHT**2, Iy=inertia, Iz=inertia, J=STIFF * inertia)
    beam = dict(column, A=STIFF * inertia / BAY**2 * 1e2, Iz=STIFF * inertia)
    ops.geomTransf("Linear", BEAM_TRANSF, 0.0, 0.0, 1.0)
    ops.geomTransf("Linear", COLUMN_TRANSF, 1.0, 0.0, 0.0)
    xy = plan(bays)
    for n, (x, y) in enumerate(xy):
        ops.node(n + 1, x, y, 0.0)
        ops.fix(n + 1, 1, 1, 1, 1, 1, 1)
    for level in range(storeys + 1):
        m = SHARE * (1 / 3 if level == 0 else 2 / 3) / G
        for n, (x, y) in enumerate(xy):
            ops.node(joint(level, n), x, y, BEARING_HEIGHT + level * STORY_HEIGHT,
                     "-mass", m, m, m, 0.0, 0.0, 0.0)
            if fixed_base and level == 0:
                ops.fix(joint(level, n), 1, 1, 1, 1, 1, 1)
    frame = []
    for tag, i, j, kind in frame_elements(bays, storeys):
        s = beam if kind == "beam" else column
        ops.element("elasticBeamColumn", tag, i, j, s["A"], COLUMN_E, COLUMN_E / 2.6, s["J"],
                    s["Iy"], s["Iz"], BEAM_TRANSF if kind == "beam" else COLUMN_TRANSF)
        frame.append(tag)
    bearings = []
    if not fixed_base:
        load = SHARE * (1 / 3 + 2 / 3 * storeys)
        bearing = paper_bearing(friction, W=load)
        # friction models: 1 inner slider (surfaces 2, 3), 2 surface 1, 3 surface 4
        for tag, s in zip((1, 2, 3), (bearing.friction[1], bearing.friction[0],
                                      bearing.friction[3]), strict=True):
            ops.frictionModel("Coulomb", tag, s.mu_slow)
        ops.uniaxialMaterial("Elastic", 1, KV)
        ops.uniaxialMaterial("Elastic", 2, K_ROT)
        R, d = bearing.R_eff, bearing.d
        for n in range(len(xy)):
            tag = BEARING_TAG + n + 1
            ops.element("TripleFrictionPendulum", tag, n + 1, joint(0, n), 1, 2, 3, 1, 2, 2, 2,
                        R[1], R[0], R[3], d[1], d[0], d[3], bearing.W, UY, KV_TENSION, MIN_FV,
                        TOL)
            bearings.append(tag)
    return {"frame": frame, "bearings": bearings, "first": joint(0, 0)}


def _analysis_options(ops) -> None:
    ops.constraints("Plain")
    ops.numberer("RCM")
    ops.system("UmfPack")
    ops.test(*TEST)
    ops.algorithm("Newton")


def gravity(ops, bays: int, storeys: int) -> np.ndarray:
    """The joint weights, static in one load step, then held (time 0). Returns the vertical
    reactions of the ground nodes (kN, plan order)."""
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    for level in range(storeys + 1):
        w = SHARE * (1 / 3 if level == 0 else 2 / 3)
        for n in range((bays + 1) ** 2):
            ops.load(joint(level, n), 0.0, 0.0, -w, 0.0, 0.0, 0.0)
    _analysis_options(ops)
    ops.integrator("LoadControl", 1.0)
    ops.analysis("Static")
    if ops.analyze(1) != 0:
        raise RuntimeError("OpenSees grid building: the static gravity step did not converge")
    ops.reactions()
    out = np.array([ops.nodeReaction(n + 1, 3) for n in range((bays + 1) ** 2)])
    ops.loadConst("-time", 0.0)
    ops.wipeAnalysis()
    return out


def frame_periods(ops, bays: int, storeys: int, modes: int = 3) -> list[float]:
    """The fixed-base frame's lowest periods (s): the basemat joints fixed, no bearings."""
    build(ops, bays, storeys, fixed_base=True)
    w2 = ops.eigen("-fullGenLapack", modes) if (bays + 1) ** 2 * storeys <= 100 else \
        ops.eigen(modes)
    ops.wipe()
    return [2 * math.pi / math.sqrt(v) for v in w2]


def total_mass(ops, bays: int, storeys: int) -> list[float]:
    """Sum of the nodal masses per translation (kN s^2/mm)."""
    tags = [joint(level, n) for level in range(storeys + 1) for n in range((bays + 1) ** 2)]
    return [float(sum(ops.nodeMass(t, dof) for t in tags)) for dof in (1, 2, 3)]


def earthquake(ops, built: dict, values, record_dt: float, dt: float, steps: int,
               scale: float = 2.15, alpha: float = -0.1, beta_k: float = 0.0):
    """The transient stage after `gravity`: `values` (g) as a Path series from time 0, `steps`
    steps of `dt`. Returns (peak plan displacement of the first basemat joint, `Stepper`, CPU
    seconds of the stage)."""
    cpu = time.process_time()
    ops.timeSeries("Path", 2, "-dt", record_dt, "-values", *values, "-factor", scale * G)
    ops.pattern("UniformExcitation", 2, 1, "-accel", 2)
    ops.region(1, "-ele", *built["frame"], "-rayleigh", 0.0, 0.0, beta_k, 0.0)
    _analysis_options(ops)
    ops.integrator("HHT", 1.0 + alpha)
    ops.analysis("Transient")
    stepper = Stepper(ops)
    first, peak = built["first"], 0.0
    for _ in range(steps):
        stepper.step(dt)
        peak = max(peak, math.hypot(ops.nodeDisp(first, 1), ops.nodeDisp(first, 2)))
    return peak, stepper, time.process_time() - cpu
