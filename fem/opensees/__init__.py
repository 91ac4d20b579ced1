"""openseespy-compatible commands: ``import fem.opensees as ops`` in place of
``import openseespy.opensees as ops`` (or ``from fem.opensees import *``) runs a script on fem.

Each command builds or drives one `fem.Model` and fem's analyses, with openseespy's names,
argument order and return values (tags, 1-based DOF numbers, ``analyze`` returning 0 or a
negative code). The subset and how each command maps onto fem: docs/opensees.md. A command or
option outside it raises `OpenSeesError` with one line naming it and what is supported; nothing
is accepted and ignored. Where fem's own API means something else, OpenSees's meaning is
followed: ``integrator('HHT', alpha)`` takes OpenSees's alpha (fem's is alpha - 1), a ``Path``
series is zero after its last value unless ``-useLast``, ``loadConst('-time', t)`` holds the
loads at their current factor and sets the time to t, a transient analysis starts from the
committed acceleration and a failed step is not retried (no fallbacks, no sub-steps: the
script's own loop decides, as in OpenSees).

The model lives in this module (one per process, as in openseespy); `wipe` starts again.
"""

from __future__ import annotations

import atexit
import math
from functools import partial
from pathlib import Path as _FilePath

import numpy as np

from fem._version import __version__
from fem.algorithms import LineSearch, Newton
from fem.convergence import EnergyIncr, NormDispIncr, NormUnbalance
from fem.damping import Rayleigh
from fem.errors import AnalysisError, FEMError
from fem.integrators.displacement_control import DisplacementControl
from fem.integrators.hht import HHT
from fem.integrators.load_control import LoadControl
from fem.integrators.newmark import Newmark
from fem.loads import Constant as _Constant
from fem.loads import Linear as _Linear
from fem.loads import Path as _Path
from fem.loads import Sine as _Sine
from fem.loads import TimeSeries
from fem.modal import modal_analysis
from fem.model import Model
from fem.opensees.triple_fp import K_STOP, triple_fp_params
from fem.responses import StateView
from fem.transient import TransientAnalysis, hold_loads


class OpenSeesError(FEMError):
    """A command that fem.opensees cannot run as asked (one line: the command, what is
    wrong or what is supported)."""


# ---------------------------------------------------------------------- helpers
def _refuse(command: str, message: str):
    raise OpenSeesError(f"{command}: {message}")


def _number(command: str, value, what: str) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError):
        _refuse(command, f"{what} must be a number, got {value!r}")
    if not math.isfinite(out):
        _refuse(command, f"{what} must be finite, got {value!r}")
    return out


def _int(command: str, value, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        if isinstance(value, float) and value.is_integer():
            return int(value)
        _refuse(command, f"{what} must be an integer, got {value!r}")
    return int(value)


def _split_options(command: str, args, flags: dict) -> tuple[list, dict]:
    """(leading positional values, {flag: [values]}) of `args`; `flags` maps each accepted
    flag to the number of values it takes (None: every value up to the next flag)."""
    args = list(args)
    positional, options, i = [], {}, 0
    while i < len(args) and not (isinstance(args[i], str) and args[i].startswith("-")
                                 and args[i] in flags):
        if isinstance(args[i], str) and args[i].startswith("-"):
            _refuse(command, f"option {args[i]!r} is not supported (supported: "
                             f"{', '.join(flags) or 'none'})")
        positional.append(args[i])
        i += 1
    while i < len(args):
        flag = args[i]
        if not (isinstance(flag, str) and flag in flags):
            _refuse(command, f"option {flag!r} is not supported (supported: "
                             f"{', '.join(flags) or 'none'})")
        count = flags[flag]
        i += 1
        if count is None:
            values = []
            while i < len(args) and not (isinstance(args[i], str) and args[i] in flags):
                values.append(args[i])
                i += 1
        else:
            values = args[i:i + count]
            if len(values) < count:
                _refuse(command, f"option {flag} needs {count} value(s)")
            i += count
        options[flag] = values
    return positional, options


class _Scaled(TimeSeries):
    """A series times a constant factor (``-fact`` of a pattern)."""

    def __init__(self, series: TimeSeries, factor: float):
        self.series, self.factor = series, float(factor)

    def __call__(self, t):
        return self.factor * self.series(t)

    def derivative(self, t):
        return self.factor * self.series.derivative(t)


class _UseLast(_Path):
    """OpenSees's ``Path ... -useLast``: zero before the first time, the last value after."""

    def __call__(self, t):
        last = self.factor * self.values[-1]
        inside = self.factor * np.interp(t, self.times, self.values, left=0.0, right=0.0)
        return np.where(np.asarray(t) > self.times[-1], last, inside) if np.ndim(t) \
            else (last if t > self.times[-1] else float(inside))


class _ZeroLoadControl(LoadControl):
    """OpenSees's ``LoadControl 0.0``: a step that does not advance the load factor."""

    def __init__(self):
        self.increment = 0.0


class LinearAlgorithm:
    """OpenSees's ``algorithm Linear``: one solve with the tangent, no convergence test."""

    name = "Linear"

    def __init__(self):
        self.iterations = 0

    def solve(self, integrator, solver) -> int:
        r = integrator.form_unbalance()
        integrator.update(solver.solve(integrator.form_tangent(), r))
        self.iterations = 1
        return 1


# ---------------------------------------------------------------------- the state
class _State:
    """Everything the commands build: the model and the analysis settings."""

    def __init__(self):
        self.model: Model | None = None
        self.materials: dict[int, tuple] = {}  # tag -> (E, eta)
        self.friction: dict[int, dict] = {}
        self.transforms: dict[int, tuple] = {}  # tag -> vecxz or None
        self.series: dict[int, TimeSeries] = {}
        self.pattern = None  # the Plain pattern that load / sp go to
        self.patterns: dict[int, object] = {}
        self.rayleigh = None  # (alphaM, betaK, betaK0, betaKc)
        self.regions: dict[int, dict] = {}
        self.recorders: list = []
        self.eigen = None
        self.view = None  # (committed state, StateView): see _view
        self.analyzed = False
        self.wipe_analysis()

    def wipe_analysis(self) -> None:
        self.kind = None  # "Static" or "Transient"
        self.integrator_args = None
        self.algorithm_args = ("Newton",)
        self.test_args = ("NormUnbalance", 1e-6, 25)  # unused: a script always sets one
        self.analysis = None
        self._algorithms: dict = {}
        self.last_algorithm = None

    def require_model(self, command: str) -> Model:
        if self.model is None:
            _refuse(command, "no model: call model('basic', '-ndm', n, '-ndf', m) first")
        return self.model

    def changing(self, command: str) -> Model:
        """The model, for a command that changes it: refused once an analysis has run (fem
        rebuilds its domain when the model changes, which would lose the analysed state)."""
        model = self.require_model(command)
        if self.analyzed:
            _refuse(command, "the model cannot change after an analysis has run in fem "
                             "(its domain would be rebuilt from rest); define every node, "
                             "element and constraint first (load patterns and loads may "
                             "follow; an sp only on linear models)")
        self.analysis = None
        return model

    def adding_loads(self, command: str):
        """Before a command that adds loads (a Plain pattern, a load, an sp): the domain whose
        state `carry_state` moves onto the rebuilt one (None before any analysis)."""
        model = self.require_model(command)
        self.analysis = None
        return model.domain() if self.analyzed else None

    def carry_state(self, command: str, old) -> None:
        """After loads were added to an analysed model. Nodal loads (a Plain pattern, load):
        the analysed domain stays, its load vectors rebuilt (`Model.keep_domain`), elements'
        state and all. An sp changes the equations: fem rebuilds its domain and the committed
        state moves onto the new one, possible when the free DOFs stay the same and every
        element is linear (elements keep no history)."""
        if old is None:
            return
        if command != "sp":
            self.model.keep_domain(old)
            self.view = None
            return
        new = self.model.domain()
        if new is old:
            return
        nonlinear = [g.type_name for g in new.groups if not getattr(g, "linear", False)]
        if not np.array_equal(new.dofmap.free, old.dofmap.free) or nonlinear:
            why = (f"its {nonlinear[0]} elements would lose their state" if nonlinear
                   else "it changes the free DOFs")
            _refuse(command, f"fem cannot add this after an analysis has run ({why}, as fem "
                             "rebuilds its domain); define it before the first analyze")
        c = old.committed
        new.set_trial(c.q.copy(), c.qd.copy(), c.qdd.copy(), time=c.time)
        new.commit()
        self.view = None

    def dof_name(self, command: str, dof) -> str:
        model = self.require_model(command)
        k = _int(command, dof, "DOF")
        if not 1 <= k <= model.ndf:
            _refuse(command, f"DOF {k} out of range 1..{model.ndf}")
        return model.dof_names[k - 1]


_state = _State()
_capture = None  # a fem.opensees.run.Capture while `fem run` runs an openseespy script


def _model() -> Model:
    """The fem `Model` the commands have built (for tests and `fem run`)."""
    return _state.require_model("model")


# ---------------------------------------------------------------------- model building
def wipe() -> None:
    """Remove the model, the analysis and the recorders (their files are closed)."""
    global _state
    for r in _state.recorders:
        r.close()
    _state = _State()


def model(builder: str, *args) -> None:
    """``model('basic', '-ndm', ndm, ['-ndf', ndf])``."""
    if str(builder).lower() not in ("basic", "basicbuilder"):
        _refuse("model", f"builder {builder!r} is not supported (supported: basic)")
    _, options = _split_options("model", args, {"-ndm": 1, "-ndf": 1})
    if "-ndm" not in options:
        _refuse("model", "-ndm is required")
    ndm = _int("model", options["-ndm"][0], "-ndm")
    ndf = _int("model", options["-ndf"][0], "-ndf") if "-ndf" in options else None
    try:
        _state.model = Model(ndm, ndf)
    except FEMError as exc:
        _refuse("model", str(exc))


def node(tag, *args) -> None:
    """``node(tag, *coords, ['-mass', *m])``."""
    m = _state.changing("node")
    coords, options = _split_options("node", args, {"-mass": None})
    m.node(tag, *[_number("node", c, "coordinate") for c in coords])
    if "-mass" in options:
        mass(tag, *options["-mass"])


def mass(tag, *values) -> None:
    """``mass(tag, *m)``: the nodal mass per DOF (replaces an earlier one, as OpenSees)."""
    m = _state.changing("mass")
    if len(values) > m.ndf:
        _refuse("mass", f"node {tag}: {len(values)} values for {m.ndf} DOFs")
    per_dof = {m.dof_names[i]: _number("mass", v, "mass") for i, v in enumerate(values)}
    m._require_node(tag, "mass")
    m.masses.pop(int(tag), None)
    m.mass(tag, **per_dof)


def fix(tag, *flags) -> None:
    """``fix(tag, *flags)``: 1 fixes the DOF, 0 leaves it free."""
    m = _state.changing("fix")
    if len(flags) != m.ndf:
        _refuse("fix", f"node {tag}: {len(flags)} flags for {m.ndf} DOFs")
    names = [m.dof_names[i] for i, f in enumerate(flags) if _int("fix", f, "flag")]
    if names:
        m.fix(tag, *names)


def equalDOF(retained, constrained, *dofs) -> None:
    """``equalDOF(rNode, cNode, *dofs)``."""
    m = _state.changing("equalDOF")
    if not dofs:
        _refuse("equalDOF", "give the DOFs to constrain")
    m.equal_dof(retained, constrained, *[_state.dof_name("equalDOF", d) for d in dofs])


def rigidLink(kind: str, retained, constrained) -> None:
    """``rigidLink('beam' | 'bar', rNode, cNode)``: 'beam' an exact rigid body, 'bar' equal
    translations."""
    m = _state.changing("rigidLink")
    if kind == "beam":
        m.rigid_beam(retained, constrained)
    elif kind == "bar":
        m.equal_dof(retained, constrained, *m.dof_names[:m.ndm])
    else:
        _refuse("rigidLink", f"type {kind!r} is not supported (supported: beam, bar)")


def rigidDiaphragm(perp, retained, *constrained) -> None:
    """``rigidDiaphragm(perpDirn, rNode, *cNodes)``: each cNode moves with rNode as a rigid
    body in the plane normal to perpDirn (1, 2 or 3), exactly (`Model.rigid_diaphragm`)."""
    m = _state.changing("rigidDiaphragm")
    k = _int("rigidDiaphragm", perp, "perpDirn")
    if k not in (1, 2, 3):
        _refuse("rigidDiaphragm", f"perpDirn must be 1, 2 or 3, got {k}")
    try:
        m.rigid_diaphragm("xyz"[k - 1], _int("rigidDiaphragm", retained, "rNode"),
                          *[_int("rigidDiaphragm", c, "cNode") for c in constrained])
    except FEMError as exc:
        _refuse("rigidDiaphragm", str(exc))


def uniaxialMaterial(kind: str, tag, *args) -> None:
    """``uniaxialMaterial('Elastic', tag, E, [eta])``: the only material (elastic elements,
    springs and the triple FP's vertical and rotational behaviour take it)."""
    if kind != "Elastic":
        _refuse("uniaxialMaterial", f"type {kind!r} is not supported (supported: Elastic)")
    if not 1 <= len(args) <= 3:
        _refuse("uniaxialMaterial", "Elastic takes tag, E, [eta, [Eneg]]")
    E = _number("uniaxialMaterial", args[0], "E")
    eta = _number("uniaxialMaterial", args[1], "eta") if len(args) > 1 else 0.0
    if len(args) == 3 and _number("uniaxialMaterial", args[2], "Eneg") != E:
        _refuse("uniaxialMaterial", f"Elastic {tag}: Eneg different from E is not supported")
    _state.materials[_int("uniaxialMaterial", tag, "tag")] = (E, eta)


def frictionModel(kind: str, tag, *args) -> None:
    """``frictionModel('Coulomb', tag, mu)`` or ``('VelDependent', tag, muSlow, muFast,
    transRate)``."""
    tag = _int("frictionModel", tag, "tag")
    values = [_number("frictionModel", a, "coefficient") for a in args]
    if kind == "Coulomb" and len(values) == 1:
        _state.friction[tag] = dict(mu_slow=values[0], mu_fast=values[0], rate=0.0)
    elif kind == "VelDependent" and len(values) == 3:
        _state.friction[tag] = dict(mu_slow=values[0], mu_fast=values[1], rate=values[2])
    else:
        _refuse("frictionModel", f"{kind} with {len(values)} values is not supported "
                                 "(supported: Coulomb mu; VelDependent muSlow muFast transRate)")


def geomTransf(kind: str, tag, *args) -> None:
    """``geomTransf('Linear', tag, [*vecxz])``."""
    if kind != "Linear":
        _refuse("geomTransf", f"{kind} is not supported (supported: Linear; fem's frame "
                              "elements are small-displacement)")
    values, _ = _split_options("geomTransf", args, {})
    if len(values) not in (0, 3):
        _refuse("geomTransf", "Linear takes tag and, in 3D, the three components of vecxz")
    vec = tuple(_number("geomTransf", v, "vecxz") for v in values) or None
    _state.transforms[_int("geomTransf", tag, "tag")] = vec


def _viscous_material(command: str, tag) -> tuple[float, float]:
    """(E, eta) of the Elastic material `tag`."""
    tag = _int(command, tag, "material tag")
    if tag not in _state.materials:
        _refuse(command, f"uniaxialMaterial {tag} does not exist")
    return _state.materials[tag]


def _material(command: str, tag) -> float:
    """E of the Elastic material `tag`, which must have no eta (an element without a viscous
    term)."""
    E, eta = _viscous_material(command, tag)
    if eta != 0.0:
        _refuse(command, f"uniaxialMaterial {tag}: damping eta is not supported here")
    return E


def _transform(command: str, tag):
    tag = _int(command, tag, "transformation tag")
    if tag not in _state.transforms:
        _refuse(command, f"geomTransf {tag} does not exist")
    return _state.transforms[tag]


def _beam(tag, nodes, args) -> None:
    m = _state.model
    values, options = _split_options("element elasticBeamColumn", args,
                                     {"-mass": 1, "-lMass": 0, "-cMass": 0})
    mass_per_length = _number("element", options["-mass"][0], "-mass") \
        if "-mass" in options else 0.0
    if "-cMass" in options and mass_per_length:
        _refuse("element elasticBeamColumn", "-cMass (consistent mass) is not supported "
                                             "(fem lumps it: -lMass)")
    v = [_number("element elasticBeamColumn", x, "section value") for x in values[:-1]]
    if m.ndm == 2 and len(v) == 3:
        _transform("element elasticBeamColumn", values[-1])
        A, E, Iz = v
        m.element("elastic_beam_2d", tag, nodes, A=A, E=E, Iz=Iz,
                  mass_per_length=mass_per_length)
    elif m.ndm == 3 and len(v) == 6:
        A, E, G, J, Iy, Iz = v
        vec = _transform("element elasticBeamColumn", values[-1])
        m.element("elastic_beam_3d", tag, nodes, A=A, E=E, G=G, J=J, Iy=Iy, Iz=Iz,
                  mass_per_length=mass_per_length, **({"vecxz": vec} if vec else {}))
    else:
        _refuse("element elasticBeamColumn", "takes A E Iz transfTag (2D) or A E G J Iy Iz "
                                             "transfTag (3D); section forms are not supported")


def _truss(tag, nodes, args) -> None:
    values, options = _split_options("element truss", args,
                                     {"-rho": 1, "-cMass": 1, "-doRayleigh": 1})
    if len(values) != 2:
        _refuse("element truss", "takes A matTag (section trusses are not supported)")
    if "-cMass" in options and _int("element truss", options["-cMass"][0], "-cMass"):
        _refuse("element truss", "-cMass 1 (consistent mass) is not supported (fem lumps it)")
    if "-doRayleigh" in options and _int("element truss", options["-doRayleigh"][0],
                                         "-doRayleigh"):
        _refuse("element truss", "-doRayleigh 1 is not supported (use region -rayleigh)")
    rho = _number("element truss", options["-rho"][0], "-rho") if "-rho" in options else 0.0
    E, eta = _viscous_material("element truss", values[1])
    _state.model.element("truss_dashpot" if eta else "truss", tag, nodes,
                         A=_number("element truss", values[0], "A"), E=E, mass_per_length=rho,
                         **({"eta": eta} if eta else {}))


def _triple_fp(tag, nodes, args) -> None:
    command = "element TripleFrictionPendulum"
    m = _state.model
    if (m.ndm, m.ndf) != (3, 6):
        _refuse(command, "needs a 3D model with 6 DOFs per node")
    values, options = _split_options(command, args, {"-kStop": 1})
    if len(values) != 18:
        _refuse(command, "takes frnTag1 frnTag2 frnTag3 vertMatTag rotZMatTag rotXMatTag "
                         "rotYMatTag L1 L2 L3 d1 d2 d3 W uy kvt minFv tol (18 values after the "
                         f"nodes), got {len(values)}")
    friction = []
    for k in values[:3]:
        k = _int(command, k, "friction model tag")
        if k not in _state.friction:
            _refuse(command, f"frictionModel {k} does not exist")
        friction.append(_state.friction[k])
    kv = _material(command, values[3])
    rot = {_material(command, t) for t in values[4:7]}
    if len(rot) != 1:
        _refuse(command, "the native element has one rotational stiffness: rotZ, rotX and "
                         "rotY materials must have the same E")
    L1, L2, L3, d1, d2, d3, W, uy, kvt, min_fv, tol = (
        _number(command, x, "argument") for x in values[7:])
    k_stop = _number(command, options["-kStop"][0], "-kStop") if "-kStop" in options \
        else K_STOP
    m.element("triple_fp", tag, nodes, **triple_fp_params(
        tuple(friction), kv, rot.pop(), (L1, L2, L3), (d1, d2, d3), W, uy, k_stop))


def _springs(command: str, tag, nodes, args, flags: dict, axes) -> dict:
    """The options of a zeroLength or twoNodeLink (``-mat`` tags ``-dir`` dirs, the rest by
    `flags`) onto a fem `spring` (or `spring_dashpot`, when a material has eta) with the same
    basic deformations; `axes(options)` gives the orientation parameters (x_axis, y_axis,
    shear_dist), popping the options it reads; returns the remaining options."""
    m = _state.model
    flags = {"-mat": None, "-dir": None, **flags}
    for a in args:
        if isinstance(a, str) and a not in flags:
            _refuse(command, f"option {a!r} is not supported (supported: {', '.join(flags)})")
    values, options = _split_options(command, args, flags)
    if values or "-mat" not in options or "-dir" not in options:
        _refuse(command, "takes tag iNode jNode -mat *matTags -dir *dirs")
    mats, dirs = options.pop("-mat"), options.pop("-dir")
    if len(mats) != len(dirs) or not mats:
        _refuse(command, f"{len(mats)} materials for {len(dirs)} directions")
    k, c = np.zeros(6), np.zeros(6)
    for mat, d in zip(mats, dirs, strict=True):
        d = _int(command, d, "dir")
        if not 1 <= d <= m.ndf:
            _refuse(command, f"dir {d} out of range 1..{m.ndf} (the DOFs of a node)")
        if k[d - 1] or c[d - 1]:
            _refuse(command, f"dir {d} given twice")
        k[d - 1], c[d - 1] = _viscous_material(command, mat)
    params = dict(k=tuple(k), **axes(options))
    if np.any(c):
        params["c"] = tuple(c)
    kind = "spring_dashpot" if np.any(c) else "spring"
    if "p_delta" in params:
        kind = "spring_p_delta"
        given = {_int(command, d, "dir") for d in dirs}
        params["directions"] = tuple(float(i + 1 in given) for i in range(6))
    try:
        m.element(kind, tag, nodes, **params)
    except FEMError as exc:
        _refuse(command, str(exc))
    return options


def _orient(command: str, options: dict, counts=(6,)) -> list[float] | None:
    """The values of ``-orient`` (popped), checked to number one of `counts`."""
    if "-orient" not in options:
        return None
    v = [_number(command, x, "-orient") for x in options.pop("-orient")]
    if len(v) not in counts:
        _refuse(command, "-orient takes " + ("[x1 x2 x3] " if 3 in counts else "x1 x2 x3 ")
                + "yp1 yp2 yp3")
    return v


def _zero_length(tag, nodes, args) -> None:
    command = "element zeroLength"

    def axes(options):
        v = _orient(command, options)
        return {} if v is None else dict(x_axis=tuple(v[:3]), y_axis=tuple(v[3:]))

    options = _springs(command, tag, nodes, args, {"-orient": None, "-doRayleigh": 1}, axes)
    if "-doRayleigh" in options and _int(command, options["-doRayleigh"][0], "-doRayleigh"):
        _refuse(command, "-doRayleigh 1 is not supported (fem's zeroLength springs take no "
                         "Rayleigh damping)")


def _two_node_link(tag, nodes, args) -> None:
    """``twoNodeLink tag iNode jNode -mat *mats -dir *dirs [-orient [x1 x2 x3] yp1 yp2 yp3]
    [-shearDist sy [sz]] [-pDelta *ratios] [-mass m]`` onto `spring` (`spring_p_delta` with
    -pDelta) with OpenSees's axes: x from node i to node j (or -orient's), y_p global Y
    (global -X for a link along +Y, +X along -Y; in 2D always x turned +90 degrees), and the
    shear deformations at the shear distances (default 0.5 L)."""
    command = "element twoNodeLink"
    m = _state.model
    for n in nodes:
        m._require_node(n, command)
    d = np.zeros(3)
    d[:m.ndm] = np.subtract(m.nodes[nodes[1]], m.nodes[nodes[0]])
    rotations = m.ndf == (6 if m.ndm == 3 else 3)

    def axes(options):
        v = _orient(command, options, (3, 6))
        x = tuple(v[:3]) if v is not None and len(v) == 6 else tuple(d)
        if not any(x):
            _refuse(command, f"element {tag}: give -orient x1 x2 x3 yp1 yp2 yp3 (at zero length "
                             "OpenSees 3.7.1 has no usable default axes: its forces are NaN)")
        if m.ndm == 2:
            y = (-x[1], x[0], 0.0)
        elif v is not None:
            y = tuple(v[-3:])
        else:
            along_y = x[0] == 0.0 and x[2] == 0.0
            y = (-math.copysign(1.0, x[1]), 0.0, 0.0) if along_y else (0.0, 1.0, 0.0)
        out = dict(x_axis=x, y_axis=y)
        ratios = [0.5, 0.5]
        if "-shearDist" in options:
            ratios = [_number(command, r, "-shearDist") for r in options.pop("-shearDist")]
            if len(ratios) != m.ndm - 1:
                _refuse(command, "-shearDist takes " + ("sDratioY sDratioZ" if m.ndm == 3
                                                        else "sDratio"))
        if rotations and any(d):  # the shear deformations' rotation terms (length > 0)
            out["shear_dist"] = tuple((ratios + [0.5])[:2])
        return out

    def axes_and_more(options):
        out = axes(options)
        if "-mass" in options:
            out["mass"] = _number(command, options.pop("-mass")[0], "-mass")
        if "-pDelta" in options:
            ratios = [_number(command, r, "-pDelta") for r in options.pop("-pDelta")]
            if len(ratios) != (4 if m.ndm == 3 else 2):
                _refuse(command, "-pDelta takes " + ("rMyI rMyJ rMzI rMzJ" if m.ndm == 3
                                                     else "rMzI rMzJ"))
            out["p_delta"] = tuple(ratios) if m.ndm == 3 else (0.0, 0.0, *ratios)
        return out

    _springs(command, tag, nodes, args, {"-orient": None, "-shearDist": None, "-mass": 1,
                                         "-pDelta": None}, axes_and_more)


def _single_fp(tag, nodes, args) -> None:
    """``singleFPBearing tag iNode jNode frnMdlTag Reff kInit -P matTag [-T matTag -My matTag]
    -Mz matTag [-orient [x1 x2 x3] y1 y2 y3] [-shearDist sDratio] [-mass m] [-iter maxIter
    tol]`` (-T and -My in 3D) onto fem's `single_fp`, OpenSees's equations (SingleFPSimple2d/3d):
    R = Reff, k_init = kInit, kv and eta of the -P material, k_rot and eta of -T, -My, -Mz,
    shear_dist = sDratio, x_axis and y_axis of -orient."""
    command = "element singleFPBearing"
    m = _state.model
    if (m.ndm, m.ndf) not in ((2, 3), (3, 6)):
        _refuse(command, "needs a 2D model with 3 DOFs per node or a 3D model with 6")
    three = m.ndm == 3
    mats = ("-P", "-T", "-My", "-Mz") if three else ("-P", "-Mz")
    flags = {**dict.fromkeys(mats, 1), "-orient": None, "-shearDist": 1, "-mass": 1,
             "-iter": 2}
    for a in args:
        if isinstance(a, str) and a not in flags:
            why = {"-doRayleigh": " (fem's singleFPBearing takes no Rayleigh damping, as "
                                  "OpenSees's default)",
                   "-inclVertDisp": " (the vertical displacement of the sliding surface is not "
                                    "modelled)",
                   "-kFactUplift": " (fem's tangent in uplift is the consistent one, zero)"}
            _refuse(command, f"option {a!r} is not supported{why.get(a, '')} (supported: "
                             f"{', '.join(flags)})")
    values, options = _split_options(command, args, flags)
    if len(values) != 3 or any(k not in options for k in mats):
        _refuse(command, "takes tag iNode jNode frnMdlTag Reff kInit " +
                " ".join(f"{k} matTag" for k in mats))
    frn = _int(command, values[0], "friction model tag")
    if frn not in _state.friction:
        _refuse(command, f"frictionModel {frn} does not exist")
    for n in nodes:
        m._require_node(n, command)
    (kv, eta_v), *rot = [_viscous_material(command, options[k][0]) for k in mats]
    if not three:
        rot = [(0.0, 0.0), (0.0, 0.0), *rot]
    params = dict(_state.friction[frn], R=_number(command, values[1], "Reff"),
                  k_init=_number(command, values[2], "kInit"), kv=kv,
                  k_rot=tuple(r[0] for r in rot), eta=(eta_v, *(r[1] for r in rot)),
                  shear_dist=_number(command, options.get("-shearDist", [0.0])[0],
                                     "-shearDist"),
                  mass=_number(command, options.get("-mass", [0.0])[0], "-mass"))
    v = _orient(command, options, (3, 6))
    if v is not None:
        if len(v) == 6:
            params["x_axis"] = tuple(v[:3])
        params["y_axis"] = tuple(v[-3:])
    if "-iter" in options:  # fem solves N to round-off; a smaller maxIter is not emulated
        _int(command, options["-iter"][0], "maxIter")
        _number(command, options["-iter"][1], "tol")
    try:
        m.element("single_fp", tag, nodes, **params)
    except FEMError as exc:
        _refuse(command, str(exc))


_ELEMENTS = {"elasticBeamColumn": _beam, "ElasticBeamColumn": _beam, "truss": _truss,
             "Truss": _truss, "TripleFrictionPendulum": _triple_fp,
             "zeroLength": _zero_length, "twoNodeLink": _two_node_link,
             "singleFPBearing": _single_fp}


def element(kind: str, tag, *args) -> None:
    """``element(type, tag, iNode, jNode, ...)``: elasticBeamColumn, truss, zeroLength,
    twoNodeLink, singleFPBearing, TripleFrictionPendulum (docs/opensees.md)."""
    _state.changing("element")
    if kind not in _ELEMENTS:
        _refuse("element", f"type {kind!r} is not supported (supported: elasticBeamColumn, "
                           "truss, zeroLength, twoNodeLink, singleFPBearing, "
                           "TripleFrictionPendulum)")
    if len(args) < 2:
        _refuse(f"element {kind}", "needs two nodes")
    nodes = (_int("element", args[0], "node"), _int("element", args[1], "node"))
    _ELEMENTS[kind](_int("element", tag, "tag"), nodes, args[2:])


# ---------------------------------------------------------------------- loads
def timeSeries(kind: str, tag, *args) -> None:
    """``timeSeries('Linear' | 'Constant', tag, ['-factor', f])``, ``('Path', tag, '-dt', dt,
    '-values', *v | '-filePath', file | '-time', *t, ['-factor', f], ['-useLast'],
    ['-startTime', t0])``, ``('Trig', tag, tStart, tEnd, period, ['-factor', f],
    ['-shift', phase])``."""
    command = f"timeSeries {kind}"
    tag = _int("timeSeries", tag, "tag")
    if kind in ("Linear", "Constant"):
        _, options = _split_options(command, args, {"-factor": 1})
        factor = _number(command, options.get("-factor", [1.0])[0], "-factor")
        series = _Linear(factor) if kind == "Linear" else _Constant(factor)
    elif kind == "Path":
        _, options = _split_options(command, args, {
            "-dt": 1, "-values": None, "-filePath": 1, "-time": None, "-fileTime": 1,
            "-factor": 1, "-useLast": 0, "-startTime": 1})
        if "-values" in options:
            values = np.array([_number(command, v, "value") for v in options["-values"]])
        elif "-filePath" in options:
            values = _read_numbers(command, options["-filePath"][0])
        else:
            _refuse(command, "give -values or -filePath")
        if "-dt" in options:
            dt = _number(command, options["-dt"][0], "-dt")
            t0 = _number(command, options.get("-startTime", [0.0])[0], "-startTime")
            times = t0 + dt * np.arange(len(values))
        elif "-time" in options or "-fileTime" in options:
            times = (np.array([_number(command, v, "time") for v in options["-time"]])
                     if "-time" in options else _read_numbers(command, options["-fileTime"][0]))
        else:
            _refuse(command, "give -dt or -time")
        factor = _number(command, options.get("-factor", [1.0])[0], "-factor")
        try:
            series = (_UseLast if "-useLast" in options else _Path)(times, values, factor)
        except ValueError as exc:
            _refuse(command, str(exc))
    elif kind in ("Trig", "Sine"):
        values, options = _split_options(command, args, {"-factor": 1, "-shift": 1})
        if len(values) != 3:
            _refuse(command, "takes tStart tEnd period")
        t_start, t_end, period = (_number(command, v, "value") for v in values)
        series = _Sine(period, _number(command, options.get("-factor", [1.0])[0], "-factor"),
                       _number(command, options.get("-shift", [0.0])[0], "-shift"),
                       t_start, t_end)
    else:
        _refuse("timeSeries", f"type {kind!r} is not supported (supported: Linear, Constant, "
                              "Path, Trig)")
    _state.series[tag] = series


def _read_numbers(command: str, path) -> np.ndarray:
    try:
        text = _FilePath(path).read_text()
    except OSError as exc:
        _refuse(command, f"cannot read {path}: {exc}")
    try:
        return np.array([float(x) for x in text.split()])
    except ValueError:
        _refuse(command, f"{path}: not a list of numbers")


def _series(command: str, tag) -> TimeSeries:
    tag = _int(command, tag, "timeSeries tag")
    if tag not in _state.series:
        _refuse(command, f"timeSeries {tag} does not exist")
    return _state.series[tag]


def pattern(kind: str, tag, *args) -> None:
    """``pattern('Plain', tag, tsTag, ['-fact', f])`` (loads and sp constraints follow) or
    ``pattern('UniformExcitation', tag, dir, '-accel', tsTag, ['-fact', f])``."""
    command = f"pattern {kind}"
    tag = _int("pattern", tag, "tag")
    if tag in _state.patterns:
        _refuse(command, f"pattern {tag} already exists")
    if kind == "Plain":
        old = _state.adding_loads(command)
        m = _state.model
        values, options = _split_options(command, args, {"-fact": 1, "-factor": 1})
        if len(values) != 1:
            _refuse(command, "takes tag tsTag")
        series = _series(command, values[0])
        factor = options.get("-fact", options.get("-factor", [1.0]))[0]
        factor = _number(command, factor, "-fact")
        p = m.pattern(tag, series if factor == 1.0 else _Scaled(series, factor))
        _state.pattern = _state.patterns[tag] = p
        _state.carry_state(command, old)
    elif kind == "UniformExcitation":
        m = _state.require_model(command)
        values, options = _split_options(command, args, {"-accel": 1, "-fact": 1,
                                                         "-factor": 1})
        if len(values) != 1 or "-accel" not in options:
            _refuse(command, "takes tag dir -accel tsTag (-vel0 and -disp are not supported)")
        direction = _int(command, values[0], "dir")
        if not 1 <= direction <= m.ndm:
            _refuse(command, f"dir {direction}: only translations 1..{m.ndm} are supported")
        factor = options.get("-fact", options.get("-factor", [1.0]))[0]
        _state.patterns[tag] = m.uniform_excitation(
            "xyz"[direction - 1], _series(command, options["-accel"][0]),
            factor=_number(command, factor, "-fact"))
        _state.analysis = None
    else:
        _refuse("pattern", f"type {kind!r} is not supported (supported: Plain, "
                           "UniformExcitation)")


def _current_pattern(command: str):
    if _state.pattern is None:
        _refuse(command, "no Plain pattern: define pattern('Plain', tag, tsTag) first")
    return _state.pattern


def load(tag, *values) -> None:
    """``load(node, *values)`` in the last Plain pattern."""
    old = _state.adding_loads("load")
    m = _state.model
    if len(values) != m.ndf or any(isinstance(v, str) for v in values):
        _refuse("load", f"node {tag}: takes {m.ndf} values (options such as -const or -pattern "
                        "are not supported)")
    forces = {m.force_names[i]: _number("load", v, "value") for i, v in enumerate(values)}
    _current_pattern("load").load(_int("load", tag, "node"), **forces)
    _state.carry_state("load", old)


def sp(tag, dof, value) -> None:
    """``sp(node, dof, value)``: an imposed displacement in the last Plain pattern."""
    old = _state.adding_loads("sp")
    name = _state.dof_name("sp", dof)
    _current_pattern("sp").impose(_int("sp", tag, "node"),
                                  **{name: _number("sp", value, "value")})
    _state.carry_state("sp", old)


def loadConst(*args) -> None:
    """``loadConst(['-time', t])``: hold every Plain pattern at its current factor; set the
    time to t."""
    _, options = _split_options("loadConst", args, {"-time": 1})
    m = _state.require_model("loadConst")
    hold_loads(m)
    if "-time" in options:
        m.domain().reset_time(_number("loadConst", options["-time"][0], "-time"))
    _state.view = None


def setTime(t) -> None:
    _state.require_model("setTime").domain().reset_time(_number("setTime", t, "time"))
    _state.view = None


def getTime() -> float:
    return float(_state.require_model("getTime").domain().committed.time)


# ---------------------------------------------------------------------- damping
def rayleigh(alpha_m, beta_k, beta_k0, beta_kc) -> None:
    """``rayleigh(alphaM, betaK, betaKinit, betaKcomm)`` on every element and node."""
    _state.rayleigh = tuple(_number("rayleigh", x, "factor")
                            for x in (alpha_m, beta_k, beta_k0, beta_kc))
    _state.analysis = None


def region(tag, *args) -> None:
    """``region(tag, '-ele', *tags | '-eleRange', a, b, '-rayleigh', alphaM, betaK, betaK0,
    betaKc)``: Rayleigh damping of those elements."""
    _, options = _split_options("region", args, {"-ele": None, "-eleRange": 2,
                                                 "-rayleigh": 4})
    if "-ele" in options:
        elements = [_int("region", e, "element") for e in options["-ele"]]
    elif "-eleRange" in options:
        a, b = (_int("region", e, "element") for e in options["-eleRange"])
        elements = [e for e in _state.require_model("region").elements if a <= e <= b]
    else:
        _refuse("region", "give -ele or -eleRange (node regions are not supported)")
    if "-rayleigh" not in options:
        _refuse("region", "only regions with -rayleigh are supported")
    _state.regions[_int("region", tag, "tag")] = dict(
        elements=elements, factors=tuple(_number("region", x, "factor")
                                         for x in options["-rayleigh"]))
    _state.analysis = None


def _damping(m: Model):
    """The `fem.damping.Rayleigh` of the rayleigh and region commands (None: none)."""
    chosen = [("rayleigh", None, _state.rayleigh)] if _state.rayleigh else []
    chosen += [(f"region {t}", r["elements"], r["factors"]) for t, r in _state.regions.items()]
    chosen = [c for c in chosen if any(c[2])]
    if not chosen:
        return None
    if len(chosen) > 1:
        _refuse(chosen[1][0], "one Rayleigh damping per model is supported (fem's Rayleigh "
                              "takes one set of factors)")
    where, elements, (alpha_m, beta_k, beta_k0, beta_kc) = chosen[0]
    groups = None
    if elements is not None:
        if alpha_m:
            _refuse(where, "alphaM on an element region is not supported (fem's "
                           "mass-proportional term is the whole model's)")
        types = {m.elements[e].type_name for e in elements if e in m.elements}
        missing = [e for e in elements if e not in m.elements]
        if missing:
            _refuse(where, f"element {missing[0]} does not exist")
        partial = [t for t in types if {e for e, r in m.elements.items()
                                        if r.type_name == t} - set(elements)]
        if partial:
            _refuse(where, f"the region holds part of the {partial[0]} elements; fem damps "
                           "whole element types (put every element of a type in the region)")
        groups = tuple(sorted(types))
    stiffness = [(b, k) for b, k in ((beta_k, "current"), (beta_k0, "initial"),
                                     (beta_kc, "committed")) if b]
    if len(stiffness) > 1:
        _refuse(where, "one stiffness-proportional factor (betaK, betaK0 or betaKc) is "
                       "supported")
    beta, kind = stiffness[0] if stiffness else (0.0, "initial")
    undamped = {"truss", "truss_dashpot", "spring", "spring_dashpot", "fp_link", "single_fp"}
    if beta and undamped & set(groups or {r.type_name for r in m.elements.values()}):
        # OpenSees's truss, zeroLength, twoNodeLink and singleFPBearing take no
        # stiffness-proportional damping (their -doRayleigh is off by default)
        groups = tuple(sorted(set(groups or {r.type_name for r in m.elements.values()})
                              - undamped))
    if kind == "current":
        from fem import registry
        nonlinear = [t for t in (groups or {r.type_name for r in m.elements.values()})
                     if not getattr(registry.get(t), "linear", False)]
        if nonlinear:
            _refuse(where, f"betaK (current tangent) on nonlinear {nonlinear[0]} elements is "
                           "not supported (use betaK0, initial, or betaKc, committed)")
        kind = "initial"
    return Rayleigh(alpha_m, beta, groups=groups, stiffness=kind)


# ---------------------------------------------------------------------- analysis settings
_CONSTRAINTS = ("Plain", "Transformation", "Penalty", "Lagrange")
_NUMBERERS = ("Plain", "RCM", "AMD", "ParallelPlain", "ParallelRCM")
_SYSTEMS = ("BandGeneral", "BandSPD", "ProfileSPD", "SuperLU", "UmfPack", "FullGeneral",
            "SparseGeneral", "SparseSYM", "Mumps")


def constraints(kind: str, *args) -> None:
    """Accepted: fem applies every constraint exactly (as Transformation), whichever handler."""
    if kind not in _CONSTRAINTS:
        _refuse("constraints", f"{kind!r} is not supported (supported: "
                               f"{', '.join(_CONSTRAINTS)}; fem applies constraints exactly)")


def numberer(kind: str, *args) -> None:
    """Accepted: fem numbers its equations itself (the results do not depend on it)."""
    if kind not in _NUMBERERS:
        _refuse("numberer", f"{kind!r} is not supported (supported: {', '.join(_NUMBERERS)})")


def system(kind: str, *args) -> None:
    """Accepted for the direct solvers: fem solves with its own sparse direct solver."""
    if kind not in _SYSTEMS:
        _refuse("system", f"{kind!r} is not supported (supported: {', '.join(_SYSTEMS)}; "
                          "fem's own direct solver)")


_TESTS = {"NormDispIncr": NormDispIncr, "NormUnbalance": NormUnbalance,
          "EnergyIncr": EnergyIncr}


def test(kind: str, *args) -> None:
    """``test(type, tol, maxIter, [pFlag, [nType]])``: NormDispIncr, NormUnbalance,
    EnergyIncr. pFlag 0 is silent; 1 prints every iteration's norm, 2 the last one (after the
    step, as a line per step); nType 2 (the 2-norm) only."""
    if kind not in _TESTS:
        _refuse("test", f"{kind!r} is not supported (supported: {', '.join(_TESTS)})")
    if not 2 <= len(args) <= 4:
        _refuse(f"test {kind}", "takes tol maxIter [pFlag [nType]]")
    tol = _number("test", args[0], "tol")
    iters = _int("test", args[1], "maxIter")
    flag = _int("test", args[2], "pFlag") if len(args) > 2 else 0
    if flag not in (0, 1, 2):
        _refuse(f"test {kind}", f"pFlag {flag} is not supported (supported: 0, 1, 2)")
    if len(args) > 3 and _int("test", args[3], "nType") != 2:
        _refuse(f"test {kind}", "only nType 2 (the 2-norm) is supported")
    _state.test_args = (kind, tol, iters, flag)
    _state.last_algorithm = None


def algorithm(kind: str, *args) -> None:
    """``algorithm(type, ...)``: Linear, Newton (['-initial']), NewtonLineSearch
    (['-type', name], ['-tol', t]), ModifiedNewton (['-initial']), KrylovNewton (fem's
    Newton: docs/opensees.md)."""
    command = f"algorithm {kind}"
    if kind == "Linear":
        _split_options(command, args, {})
    elif kind in ("Newton", "ModifiedNewton"):
        _split_options(command, args, {"-initial": 0})
    elif kind == "NewtonLineSearch":
        _, options = _split_options(command, args, {"-type": 1, "-tol": 1, "-maxIter": 1})
        name = options.get("-type", ["InitialInterpolated"])[0]
        if name not in ("Bisection", "Secant", "RegulaFalsi", "InitialInterpolated"):
            _refuse(command, f"-type {name!r} is not supported (supported: Bisection, Secant, "
                             "RegulaFalsi, InitialInterpolated: fem's one line search)")
    elif kind == "KrylovNewton":
        _split_options(command, args, {})
    else:
        _refuse("algorithm", f"{kind!r} is not supported (supported: Linear, Newton, "
                             "NewtonLineSearch, ModifiedNewton, KrylovNewton)")
    _state.algorithm_args = (kind, *args)
    _state.last_algorithm = None


def _algorithm():
    """The fem algorithm of the current algorithm and test commands (one object per
    combination, kept: the compiled step keeps its compiled state across ``analyze``)."""
    key = (_state.algorithm_args, _state.test_args)
    found = _state._algorithms.get(key)
    if found is None:
        kind, *args = _state.algorithm_args
        name, tol, iters = _state.test_args[:3]
        check = _TESTS[name](tol, iters)
        if kind == "Linear":
            found = LinearAlgorithm()
        elif kind == "NewtonLineSearch":
            _, options = _split_options("algorithm", args, {"-type": 1, "-tol": 1,
                                                            "-maxIter": 1})
            search = LineSearch(float(options.get("-tol", [0.8])[0]),
                                int(options.get("-maxIter", [10])[0]))
            found = Newton(check, line_search=search)
        elif kind == "ModifiedNewton":
            found = Newton(check, tangent="initial") if "-initial" in args \
                else Newton(check, modified=True)
        else:  # Newton, KrylovNewton
            found = Newton(check, tangent="initial" if "-initial" in args else "tangent")
        _state._algorithms[key] = found
    _state.last_algorithm = found
    return found


def integrator(kind: str, *args) -> None:
    """``integrator(type, ...)``: LoadControl dLambda, DisplacementControl node dof incr,
    Newmark gamma beta, HHT alpha (OpenSees's alpha in [2/3, 1]; fem's HHT takes alpha - 1)."""
    command = f"integrator {kind}"
    values = [_number(command, a, "argument") for a in args]
    if kind == "LoadControl":
        if not 1 <= len(values) <= 4:
            _refuse(command, "takes dLambda [numIter minLambda maxLambda]")
        if len(values) == 4 and not values[2] == values[0] == values[3]:
            _refuse(command, "an adaptive load step (minLambda, maxLambda other than "
                             "dLambda) is not supported")
        make = _ZeroLoadControl if values[0] == 0.0 else partial(LoadControl, values[0])
    elif kind == "DisplacementControl":
        if len(values) not in (3, 6):
            _refuse(command, "takes node dof incr [numIter dUmin dUmax]")
        if len(values) == 6 and not values[4] == values[2] == values[5]:
            _refuse(command, "an adaptive displacement step is not supported")
        name = _state.dof_name(command, int(values[1]))
        make = partial(DisplacementControl, int(values[0]), name, values[2])
    elif kind == "Newmark":
        if len(values) != 2:
            _refuse(command, "takes gamma beta")
        make = partial(Newmark, beta=values[1], gamma=values[0])
    elif kind == "HHT":
        if len(values) not in (1, 3):
            _refuse(command, "takes alpha [gamma beta]")
        alpha = values[0]
        if not 2 / 3 - 1e-12 <= alpha <= 1.0:
            _refuse(command, f"alpha {alpha} out of OpenSees's range [2/3, 1]")
        if len(values) == 3 and not (math.isclose(values[1], 1.5 - alpha)
                                     and math.isclose(values[2], (2 - alpha) ** 2 / 4)):
            _refuse(command, "gamma and beta other than 1.5 - alpha and (2 - alpha)^2 / 4 are "
                             "not supported")
        make = partial(HHT, alpha - 1.0)
    else:
        _refuse("integrator", f"{kind!r} is not supported (supported: LoadControl, "
                              "DisplacementControl, Newmark, HHT)")
    _state.integrator_args = (kind, make)
    _state.analysis = None


def analysis(kind: str, *args) -> None:
    """``analysis('Static' | 'Transient')``."""
    if kind not in ("Static", "Transient") or args:
        _refuse("analysis", f"{kind!r} is not supported (supported: Static, Transient)")
    _state.kind = kind
    _state.analysis = None


def wipeAnalysis() -> None:
    """Remove the analysis settings (the model, its state and the recorders stay)."""
    _state.wipe_analysis()


def _build_analysis():
    m = _state.require_model("analyze")
    if _state.kind is None:
        _refuse("analyze", "no analysis: call analysis('Static') or analysis('Transient')")
    if _state.integrator_args is None:
        _refuse("analyze", "no integrator: call integrator(...) first")
    kind, make = _state.integrator_args
    dynamic = kind in ("Newmark", "HHT")
    if dynamic != (_state.kind == "Transient"):
        _refuse("analyze", f"integrator {kind} does not fit a {_state.kind} analysis")
    try:
        integ = make()
    except FEMError as exc:
        _refuse(f"integrator {kind}", str(exc))
    from fem.analysis import StaticAnalysis
    recorders = [*_state.recorders, _Printer()]
    if _capture is not None:
        recorders += _capture.start_analysis(m, _state.kind, list(_state.series.values()))
    if _state.kind == "Static":
        return StaticAnalysis(m, integ, _algorithm(), recorders=recorders)
    return TransientAnalysis(m, integ, _algorithm(), recorders=recorders,
                             damping=_damping(m), fallbacks=(), max_bisections=0,
                             initial_acceleration=False, energy=False)


class _Printer:
    """The test's pFlag output after each step."""

    def record(self, domain) -> None:
        flag = _state.test_args[3] if len(_state.test_args) > 3 else 0
        test = getattr(_state.last_algorithm, "test", None)
        if flag and test is not None and test.norms:
            norms = test.norms if flag == 1 else test.norms[-1:]
            print(f"{_state.test_args[0]}: time {domain.committed.time:g}, "
                  f"{len(test.norms)} iterations, norms "
                  + " ".join(f"{x:.6e}" for x in norms))


def analyze(steps=1, dt=None) -> int:
    """``analyze(numIncr, [dt])``: 0 when every step converged, -3 when one failed (the
    model stays at the last converged step, as OpenSees)."""
    m = _state.require_model("analyze")
    n = _int("analyze", steps, "numIncr")
    if _state.analysis is None or not m.domain_is_current(_state.analysis.domain):
        _state.analysis = _build_analysis()
    run = _state.analysis
    run.algorithm = _algorithm() if _state.last_algorithm is None else _state.last_algorithm
    _state.analyzed = True
    try:
        if isinstance(run, TransientAnalysis):
            if dt is None:
                _refuse("analyze", "a Transient analysis needs dt")
            run.analyze(steps=n, dt=_number("analyze", dt, "dt"))
        else:
            run.analyze(n)
    except AnalysisError:
        return -3
    finally:
        if _capture is not None:
            _capture.progress(getTime(), 1.0)
    return 0


def testIter() -> int:
    """Iterations of the last solve (a failed one too)."""
    return int(getattr(_state.last_algorithm, "iterations", 0))


def testNorm() -> list[float]:
    """The norms of the last solve's iterations, padded with zeros to the test's maxIter
    values, as OpenSees returns them."""
    test = getattr(_state.last_algorithm, "test", None)
    norms = list(test.norms) if test is not None else []
    return norms + [0.0] * max(0, _state.test_args[2] - len(norms))


def systemSize() -> int:
    """Number of equations (free DOFs after the constraints)."""
    return int(_state.require_model("systemSize").domain().nfree)


def version() -> str:
    return f"fem {__version__}"


# ---------------------------------------------------------------------- eigen
def eigen(*args) -> list[float]:
    """``eigen([solver], numModes)``: the eigenvalues omega^2 of the committed tangent (fem
    condenses massless DOFs exactly; every solver flag gives the same)."""
    values, _ = _split_options("eigen", args, {"-genBandArpack": 0, "-fullGenLapack": 0,
                                               "-symmBandLapack": 0})
    if len(values) != 1:
        _refuse("eigen", "takes [solver] numModes")
    try:
        _state.eigen = modal_analysis(_state.require_model("eigen"),
                                      _int("eigen", values[0], "numModes"))
    except FEMError as exc:
        _refuse("eigen", str(exc))
    return (_state.eigen.omega ** 2).tolist()


def nodeEigenvector(tag, mode, dof=None):
    """Mode `mode` (1-based) at node `tag`, mass-normalized (phi^T M phi = 1)."""
    if _state.eigen is None:
        _refuse("nodeEigenvector", "call eigen first")
    shape = _state.eigen.shape(_int("nodeEigenvector", mode, "mode") - 1, int(tag))
    if dof is None:
        return shape.tolist()
    _state.dof_name("nodeEigenvector", dof)
    return float(shape[int(dof) - 1])


# ---------------------------------------------------------------------- results
def _view(m: Model) -> StateView:
    """A view of the committed state, kept until the next commit (a script that reads
    several values after each step computes each full vector once)."""
    d = m.domain()
    kept = _state.view
    if kept is None or kept[0] is not d.committed or kept[1].domain is not d:
        kept = _state.view = (d.committed, StateView(d))
    return kept[1]


_QUANTITIES = {"disp": "displacement", "vel": "velocity", "accel": "acceleration",
               "reaction": "reaction"}


def _nodal(command: str, what: str, tag, dof):
    m = _state.model
    if m is None:
        _state.require_model(command)
    if type(tag) is not int:
        tag = _int(command, tag, "node")
    if tag not in m.nodes:
        _refuse(command, f"node {tag} does not exist")
    view = _view(m)
    if dof is None:
        return np.asarray(view.nodal(_QUANTITIES[what], tag), float).tolist()
    if type(dof) is not int or not 1 <= dof <= m.ndf:
        dof = m.dof_names.index(_state.dof_name(command, dof)) + 1
    return float(view.nodal(_QUANTITIES[what], tag, m.dof_names[dof - 1]))


def nodeDisp(tag, dof=None):
    return _nodal("nodeDisp", "disp", tag, dof)


def nodeVel(tag, dof=None):
    return _nodal("nodeVel", "vel", tag, dof)


def nodeAccel(tag, dof=None):
    """Relative to the ground under a UniformExcitation, as OpenSees."""
    return _nodal("nodeAccel", "accel", tag, dof)


def nodeReaction(tag, dof=None):
    """Support reaction (static part: element forces, no inertia), as OpenSees after
    ``reactions()``."""
    return _nodal("nodeReaction", "reaction", tag, dof)


def reactions(*args) -> None:
    """Accepted: fem computes reactions when asked; '-dynamic' and '-rayleigh' are not
    supported."""
    if args:
        _refuse("reactions", "options are not supported (the static reactions only)")


def nodeCoord(tag, dim=None):
    xyz = _state.require_model("nodeCoord").nodes[int(tag)]
    return list(xyz) if dim is None else float(xyz[int(dim) - 1])


_RESPONSES = {"force": "force", "forces": "force", "globalForce": "force",
              "globalForces": "force", "localForce": "local_force",
              "localForces": "local_force", "basicForce": "basic_force",
              "basicForces": "basic_force", "basicDeformation": "basic_deformation",
              "deformation": "basic_deformation", "deformations": "basic_deformation"}


_BEAM_BASIC = {"elastic_beam_2d": [3, 2, 5], "elastic_beam_3d": [6, 5, 11, 4, 10, 9]}


def _element_response(command: str, tag, name: str) -> np.ndarray:
    m = _state.require_model(command)
    if name not in _RESPONSES:
        _refuse(command, f"response {name!r} is not supported (supported: "
                         f"{', '.join(_RESPONSES)})")
    tag = _int(command, tag, "element")
    if tag not in m.elements:
        _refuse(command, f"element {tag} does not exist")
    fem_name = _RESPONSES[name]
    view = _view(m)
    kind = m.elements[tag].type_name
    if fem_name == "basic_force" and kind in ("truss", "truss_dashpot"):
        fem_name = "axial_force"
    if fem_name == "basic_force" and kind in _BEAM_BASIC:
        # OpenSees's basic forces of an elastic beam, from the local end forces: 2D N, M_i,
        # M_j; 3D N, Mz_i, Mz_j, My_i, My_j, T
        return np.asarray(view.element(tag, "local_force"), float)[_BEAM_BASIC[kind]]
    try:
        return np.asarray(view.element(tag, fem_name), float)
    except FEMError as exc:
        _refuse(command, str(exc))


def eleForce(tag, dof=None):
    """The element's resisting force in global axes (all its DOFs, or one, 1-based)."""
    f = _element_response("eleForce", tag, "force")
    return f.tolist() if dof is None else float(f[int(dof) - 1])


def eleResponse(tag, *args):
    if len(args) != 1:
        _refuse("eleResponse", "takes tag and one response name")
    return _element_response("eleResponse", tag, args[0]).tolist()


# ---------------------------------------------------------------------- recorders
class _TextRecorder:
    """A ``recorder Node`` or ``recorder Element`` writing OpenSees's text format: one line
    per committed step, [time] then the values, separated by spaces."""

    def __init__(self, path, with_time: bool, values, precision: int):
        self.path, self.with_time, self.values = _FilePath(path), with_time, values
        self.format = f"{{:.{int(precision)}g}}"
        self.file = open(self.path, "w")  # noqa: SIM115 (closed by wipe / remove)

    def record(self, domain) -> None:
        row = ([domain.committed.time] if self.with_time else []) + list(self.values(domain))
        self.file.write(" ".join(self.format.format(v) for v in row) + "\n")
        self.file.flush()

    def close(self) -> None:
        self.file.close()


class _ResultsRecorder:
    """``recorder('hdf5', '-file', path)`` (fem's own): every committed step into fem's HDF5
    results file (every node's displacement, velocity and acceleration), which ``fem info``,
    ``fem plot`` and ``fem export`` read; complete when `wipe` closes it (or at exit)."""

    def __init__(self, path, model):
        from fem.recorders import NodeRecorder
        from fem.results.writer import ResultsWriter

        self.writer = ResultsWriter(path, model, [NodeRecorder(
            "nodes", ("displacement", "velocity", "acceleration"))])
        atexit.register(self.close)  # a script that ends without wipe

    def record(self, domain) -> None:
        self.writer.record(domain)

    def close(self) -> None:
        self.writer.close("complete")  # again: nothing (the writer is closed)


def recorder(kind: str, *args) -> int:
    """``recorder('Node', '-file', f, ['-time'], '-node', *tags | '-nodeRange', a, b, '-dof',
    *dofs, 'disp' | 'vel' | 'accel' | 'reaction')``, ``recorder('Element', '-file', f,
    ['-time'], '-ele', *tags | '-eleRange', a, b, response)`` (a response of `eleResponse`);
    ``-precision n`` (default 6); ``recorder('hdf5', '-file', path)``: fem's results file
    (`_ResultsRecorder`). Returns the recorder's tag."""
    m = _state.require_model("recorder")
    command = f"recorder {kind}"
    if kind == "hdf5":
        _, options = _split_options(command, args, {"-file": 1})
        if "-file" not in options:
            _refuse(command, "takes -file path")
        _state.recorders.append(_ResultsRecorder(options["-file"][0], m))
        _state.analysis = None
        return len(_state.recorders)
    if kind == "Node":
        flags = {"-file": 1, "-time": 0, "-node": None, "-nodes": None, "-nodeRange": 2,
                 "-dof": None, "-precision": 1}
    elif kind == "Element":
        flags = {"-file": 1, "-time": 0, "-ele": None, "-eleRange": 2, "-precision": 1}
    else:
        _refuse("recorder", f"type {kind!r} is not supported (supported: Node, Element, "
                            "hdf5)")
    if not args or not isinstance(args[-1], str) or args[-1].startswith("-"):
        _refuse(command, "give the response last (disp, vel, accel, reaction; or an element "
                         "response)")
    response = args[-1]
    _, options = _split_options(command, args[:-1], flags)
    if "-file" not in options:
        _refuse(command, "only -file output is supported")
    precision = _int(command, options.get("-precision", [6])[0], "-precision")
    if kind == "Node":
        if response not in _QUANTITIES:
            _refuse(command, f"response {response!r} is not supported (supported: "
                             f"{', '.join(_QUANTITIES)})")
        tags = [_int(command, t, "node") for t in options.get("-node", options.get("-nodes",
                                                                                   []))]
        if "-nodeRange" in options:
            a, b = (_int(command, t, "node") for t in options["-nodeRange"])
            tags = [t for t in m.nodes if a <= t <= b]
        dofs = [_int(command, d, "DOF") - 1 for d in options.get("-dof", [])] \
            or list(range(m.ndf))
        quantity = _QUANTITIES[response]

        def values(domain):
            view = StateView(domain)
            return [float(view.nodal(quantity, t)[k]) for t in tags for k in dofs]
    else:
        tags = [_int(command, t, "element") for t in options.get("-ele", [])]
        if "-eleRange" in options:
            a, b = (_int(command, t, "element") for t in options["-eleRange"])
            tags = [t for t in m.elements if a <= t <= b]
        for t in tags:
            _element_response(command, t, response)

        def values(domain):
            return [v for t in tags for v in _element_response(command, t, response)]
    if not tags:
        _refuse(command, "no nodes or elements given")
    _state.recorders.append(_TextRecorder(options["-file"][0], "-time" in options, values,
                                          precision))
    _state.analysis = None
    return len(_state.recorders)


# ---------------------------------------------------------------------- outside the subset
SUPPORTED = (
    "wipe", "model", "node", "mass", "fix", "equalDOF", "rigidLink", "rigidDiaphragm",
    "uniaxialMaterial",
    "frictionModel", "geomTransf", "element", "timeSeries", "pattern", "load", "sp",
    "loadConst", "setTime", "getTime", "rayleigh", "region", "constraints", "numberer",
    "system", "test", "algorithm", "integrator", "analysis", "wipeAnalysis", "analyze",
    "testIter", "testNorm", "systemSize", "version", "eigen", "nodeEigenvector", "nodeDisp",
    "nodeVel", "nodeAccel", "nodeReaction", "reactions", "nodeCoord", "eleForce",
    "eleResponse", "recorder")
# openseespy commands outside the subset: each raises one line saying so
UNSUPPORTED = (
    "printModel", "section", "fiber", "patch", "layer", "beamIntegration",
    "nDMaterial", "eleLoad", "imposedMotion", "groundMotion", "remove", "reset", "fixX",
    "fixY", "fixZ", "block2D", "block3D", "mesh", "remesh", "parameter", "updateParameter",
    "sensitivityAlgorithm", "record", "database", "save", "restore", "modalDamping",
    "responseSpectrumAnalysis", "modalProperties", "setNodeCoord", "setNodeDisp",
    "setNodeVel", "setNodeAccel", "nodeUnbalance", "nodeMass", "nodeResponse", "getNodeTags",
    "getEleTags", "basicDeformation", "basicForce", "basicStiffness", "eleNodes",
    "sectionForce", "sectionDeformation", "start", "stop", "logFile", "setPrecision",
    "integratorType", "getLoadFactor", "numIter", "domainChange", "defaultUnits",
    "limitCurve", "hystereticBackbone", "stiffnessDegradation", "strengthDegradation",
    "unloadingRule", "partition", "getEleClassTags", "setElementRayleighDampingFactors",
    "nodeDOFs", "nodeBounds", "printA", "printB", "printGID", "sdfResponse", "barSlip")


def _unsupported(name: str):
    def command(*args, **kwargs):
        _refuse(name, "not supported by fem.opensees (its subset: docs/opensees.md)")
    command.__name__ = command.__qualname__ = name
    command.__doc__ = f"``{name}``: outside fem.opensees's subset; raises `OpenSeesError`."
    return command


for _name in UNSUPPORTED:
    globals()[_name] = _unsupported(_name)


def __getattr__(name: str):
    if name.startswith("_"):
        raise AttributeError(name)
    return _unsupported(name)


__all__ = [*SUPPORTED, *UNSUPPORTED, "OpenSeesError"]
