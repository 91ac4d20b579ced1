"""The building of models/scripts/shear_building.py (along X, on the paper's bearing) in
OpenSees, through openseespy, for `bench/run.py`. Units kN, mm, s; Z up.

The same model as ``shear_building.py direction=x bearing=triple``:

* four ground nodes (fixed) and, 125 mm above each, a basemat joint; roof joints 3660 mm above
  those; four ``elasticBeamColumn`` columns with the section of
  `fem.models.buildings.add_superstructure` (fixed-base period 0.20 s);
* rigid roof and basemat as exact rigid-body constraints: ``rigidLink beam`` from joint 1 of
  each level to the other three (``constraints Transformation``), as our ``Model.rigid_beam``;
* 200 kN lumped at the joints on the three translations, 1/3 at the basemat, 2/3 at the roof;
* one ``TripleFrictionPendulum`` element (Dao's model) per column, ground to basemat, from
  `fem.models.bearings.paper_bearing`: its pendulum 1 is the inner slider (surfaces 2 and 3 of
  spec section 1: L1 = Reff2, d1 = d2, friction model 1 = surface 2), pendulums 2 and 3 are
  surfaces 1 and 4 (L = Reff1, Reff4, d = d1, d4). The element takes one friction model for
  both inner surfaces and one radius and capacity for both outer ones, which the paper's
  bearing allows (spec section 4). Friction ``Coulomb`` per surface (friction="single" or
  "fast") or ``VelDependent`` (friction="velocity", spec eq. 12); vertical ``Elastic`` (the
  element itself takes tension as uplift: KV_TENSION, MIN_FV) of the native element's kv,
  rotations elastic with its k_rot; W = 50 kN, uy as given;
* gravity (the joint weights) static in one load step, then held (``loadConst``, time 0);
* El Centro 180 (`fem.models.ground_motions.el_centro`) x `scale` along X as a ``Path`` series,
  HHT (OpenSees alpha = 1 + ours), Rayleigh damping 0.25 % at 0.20 s stiffness-proportional on
  the columns only with the initial stiffness (``region ... -rayleigh 0 0 betaK0 0``), test
  ``NormDispIncr`` 1e-8 with 25 iterations (our `Newton` default).

Each step tries Newton, then the fallbacks of `FALLBACKS` (the first that converges wins), then
halves the step (down to `MIN_DT_FACTOR`). Peaks are recorded at every step: the isolation
displacement along X (basemat joint 1 relative to the ground), the roof's absolute
acceleration along X in g (relative ``nodeAccel`` plus the ground acceleration), the drift
(roof relative to basemat along X).
"""

from __future__ import annotations

import ctypes
import importlib.util
import math
import time
from pathlib import Path

import numpy as np
from fem.models.bearings import paper_bearing
from fem.models.buildings import COLUMN_E, STIFF, STORY_HEIGHT, TOTAL_WEIGHT, G, column_inertia
from fem.models.ground_motions import el_centro
from fem.models.isolated_building import BEARING_HEIGHT, PLAN
from fem.models.native_bearing import K_ROT, KV

UY = 0.01  # mm, the element's yield displacement (one value for the whole bearing)
KV_TENSION = 1.0e-3  # kN/mm, vertical stiffness in tension (uplift)
MIN_FV = 0.1  # kN, the smallest compression the element uses for friction
TOL = 1.0e-6  # the element's relative tolerance on its internal displacement iteration
TEST = ("NormDispIncr", 1.0e-8, 25)  # our Newton default
# (algorithm, test) tried in order when Newton fails; None: TEST
FALLBACKS = ((("NewtonLineSearch", "-type", "Bisection"), None),
             (("ModifiedNewton", "-initial"), ("NormDispIncr", 1.0e-8, 100)),
             (("KrylovNewton",), None),
             (("Newton",), ("NormDispIncr", 1.0e-6, 100)))
MAX_HALVINGS = 3  # dt / 8 at the smallest: more only makes a failing run take minutes
BASE, ROOF = 101, 111  # joint 1 of the basemat and of the roof (the rigid-body masters)


class OpenSeesMissing(ImportError):
    """openseespy is not installed or cannot load."""


def import_opensees():
    """`openseespy.opensees`, importable without LD_LIBRARY_PATH: the Linux wheel of 3.7 ships
    libblas, liblapack, libgfortran ... in openseespylinux/lib but does not put that directory
    on the loader path, so they are preloaded globally first (in dependency order: each pass
    loads what it can)."""
    spec = importlib.util.find_spec("openseespylinux")
    if spec is not None and spec.origin:
        pending = sorted((Path(spec.origin).parent / "lib").glob("lib*.so*"))
        while pending:
            left = []
            for path in pending:
                try:
                    ctypes.CDLL(str(path), mode=ctypes.RTLD_GLOBAL)
                except OSError:
                    left.append(path)
            if len(left) == len(pending):
                break
            pending = left
    try:
        import openseespy.opensees as ops
    except (ImportError, RuntimeError) as exc:  # openseespy raises RuntimeError on Linux
        raise OpenSeesMissing(f"openseespy not importable: {exc}") from exc
    return ops


def build(ops, friction: str = "single", uy: float = UY) -> None:
    """The building in a fresh OpenSees domain (see the module docstring)."""
    bearing = paper_bearing(friction, W=TOTAL_WEIGHT / len(PLAN))
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    inertia = column_inertia(0.20, TOTAL_WEIGHT * 2 / 3)
    ops.geomTransf("Linear", 1, 1.0, 0.0, 0.0)
    for level, (z, share) in enumerate(((BEARING_HEIGHT, 1 / 3),
                                        (BEARING_HEIGHT + STORY_HEIGHT, 2 / 3))):
        m = TOTAL_WEIGHT * share / len(PLAN) / G
        for i, (x, y) in enumerate(PLAN):
            if level == 0:
                ops.node(i + 1, x, y, 0.0)
                ops.fix(i + 1, 1, 1, 1, 1, 1, 1)
            ops.node(BASE + 10 * level + i, x, y, z, "-mass", m, m, m, 0.0, 0.0, 0.0)
    for i in range(len(PLAN)):
        ops.element("elasticBeamColumn", 101 + i, BASE + i, ROOF + i,
                    STIFF * inertia / STORY_HEIGHT**2, COLUMN_E, COLUMN_E / 2.6,
                    STIFF * inertia, inertia, inertia, 1)
    for master in (BASE, ROOF):
        for i in range(1, len(PLAN)):
            ops.rigidLink("beam", master, master + i)
    # friction models: 1 inner slider (surfaces 2, 3), 2 surface 1, 3 surface 4
    for tag, s in zip((1, 2, 3), (bearing.friction[1], bearing.friction[0],
                                  bearing.friction[3]), strict=True):
        if s.is_single_valued:
            ops.frictionModel("Coulomb", tag, s.mu_slow)
        else:
            ops.frictionModel("VelDependent", tag, s.mu_slow, s.mu_fast, s.rate)
    ops.uniaxialMaterial("Elastic", 1, KV)  # the element drops tension itself (KV_TENSION)
    ops.uniaxialMaterial("Elastic", 2, K_ROT)
    R, d = bearing.R_eff, bearing.d
    for i in range(len(PLAN)):
        ops.element("TripleFrictionPendulum", 1 + i, i + 1, BASE + i, 1, 2, 3, 1, 2, 2, 2,
                    R[1], R[0], R[3], d[1], d[0], d[3], bearing.W, uy, KV_TENSION, MIN_FV, TOL)


def apply_gravity(ops) -> int:
    """The joint weights, static, one load step; held for the earthquake, time reset to 0.
    Returns the Newton iterations."""
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    for level, share in ((BASE, 1 / 3), (ROOF, 2 / 3)):
        for i in range(len(PLAN)):
            ops.load(level + i, 0.0, 0.0, -TOTAL_WEIGHT * share / len(PLAN), 0.0, 0.0, 0.0)
    ops.constraints("Transformation")
    ops.numberer("RCM")
    ops.system("BandGeneral")
    ops.test("NormDispIncr", 1.0e-8, 25)
    ops.algorithm("Newton")
    ops.integrator("LoadControl", 1.0)
    ops.analysis("Static")
    if ops.analyze(1) != 0:
        raise RuntimeError("OpenSees building: the static gravity step did not converge")
    iterations = ops.testIter()
    ops.loadConst("-time", 0.0)
    ops.wipeAnalysis()
    return iterations


class NotConverged(RuntimeError):
    """A step failed with every fallback and the smallest sub-step."""


class Stepper:
    """Steps of the transient analysis with Newton, the `FALLBACKS`, then step halving;
    counts Newton iterations (failed attempts included), failed attempts and what each
    fallback and halving was needed for."""

    def __init__(self, ops):
        self.ops = ops
        self.iterations = self.failed = 0
        self.used = {self.label(*f): 0 for f in FALLBACKS} | {"halving": 0}

    @staticmethod
    def label(algorithm, test) -> str:
        return algorithm[0] + (f" {test[0]} {test[1]:g}" if test else "")

    def _try(self, dt: float) -> bool:
        ops = self.ops
        for k, (algorithm, test) in enumerate(((("Newton",), None), *FALLBACKS)):
            if k:
                ops.algorithm(*algorithm)
                ops.test(*(test or TEST))
            ok = ops.analyze(1, dt) == 0
            self.iterations += ops.testIter()
            if k:
                ops.algorithm("Newton")
                ops.test(*TEST)
            if ok:
                if k:
                    self.used[self.label(algorithm, test)] += 1
                return True
            self.failed += 1
        return False

    def step(self, dt: float, depth: int = 0) -> None:
        if self._try(dt):
            return
        if depth == MAX_HALVINGS:
            raise NotConverged(f"OpenSees building: no convergence at t = "
                               f"{self.ops.getTime():.4f} s with every fallback and "
                               f"dt / {2 ** depth:d}")
        self.used["halving"] += 1
        self.step(dt / 2, depth + 1)
        self.step(dt / 2, depth + 1)


def earthquake(ops, dt: float, duration: float, scale: float = 2.15, alpha: float = -0.1,
               history: list | None = None):
    """The El Centro analysis after `apply_gravity`; returns (steps, `Stepper`, peaks), the
    peaks signed (largest magnitude) as in `bench/run.py`. `history`: a list to which each
    step's (time, isolation displacement) is appended."""
    motion = el_centro("180")
    values = np.asarray(motion.values, float)
    ops.timeSeries("Path", 2, "-dt", motion.dt, "-values", *values, "-factor", scale * G)
    ops.pattern("UniformExcitation", 2, 1, "-accel", 2)
    beta_k0 = 2 * 0.0025 / (2 * math.pi / 0.20)  # stiffness-proportional, 0.25 % at 0.20 s
    ops.region(1, "-ele", *range(101, 101 + len(PLAN)), "-rayleigh", 0.0, 0.0, beta_k0, 0.0)
    ops.constraints("Transformation")
    ops.numberer("RCM")
    ops.system("BandGeneral")
    ops.test(*TEST)
    ops.algorithm("Newton")
    ops.integrator("HHT", 1.0 + alpha)
    ops.analysis("Transient")
    times = np.arange(len(values)) * motion.dt
    peaks = dict.fromkeys(("isolator_displacement_x", "roof_acceleration_x", "drift_x"), 0.0)
    stepper = Stepper(ops)
    steps = int(math.ceil(duration / dt - 1e-9))
    for _ in range(steps):
        stepper.step(dt)
        t = ops.getTime()
        base = ops.nodeDisp(BASE, 1)
        if history is not None:
            history.append((t, base))
        ground = scale * float(np.interp(t, times, values, right=0.0))
        for name, value in (("isolator_displacement_x", base),
                            ("roof_acceleration_x", ops.nodeAccel(ROOF, 1) / G + ground),
                            ("drift_x", ops.nodeDisp(ROOF, 1) - base)):
            if abs(value) > abs(peaks[name]):
                peaks[name] = value
    return steps, stepper, peaks


def run(friction: str = "single", dt: float = 0.005, duration: float = 40.0,
        uy: float = UY) -> dict:
    """Build, gravity and earthquake, each timed (process CPU and wall); the bench record."""
    ops = import_opensees()
    stages = {}

    def timed(name, fn, *args):
        cpu, wall = time.process_time(), time.perf_counter()
        out = fn(*args)
        stages[name] = (time.process_time() - cpu, time.perf_counter() - wall)
        return out

    timed("build", build, ops, friction, uy)
    timed("gravity", apply_gravity, ops)
    record = {"cpu_build": stages["build"][0], "cpu_gravity": stages["gravity"][0],
              "opensees": ops.version()}
    try:
        steps, stepper, peaks = timed("earthquake", earthquake, ops, dt, duration)
    except NotConverged as exc:
        return record | {"error": str(exc)}
    finally:
        ops.wipe()
    return record | {
        "steps": steps, "iterations": stepper.iterations, "failed": stepper.failed,
        "fallbacks": stepper.used, "cpu": stages["earthquake"][0],
        "wall": stages["earthquake"][1], "peaks": peaks,
        "peak": peaks["isolator_displacement_x"]}
