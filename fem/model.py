"""The model: nodes, fixities, masses, elements, constraints and load patterns.

OpenSees vocabulary in Python form::

    m = Model(ndm=3)                      # 6 DOFs per node (ux, uy, uz, rx, ry, rz)
    m.node(1, 0.0, 0.0, 0.0)
    m.node(2, 0.0, 0.0, 3660.0)
    m.fix(1)                              # all DOFs; or m.fix(1, "ux", "uy")
    m.mass(2, 0.0136)                     # translational mass; or per DOF: m.mass(2, rz=...)
    m.element("elastic_beam_3d", 1, (1, 2), E=200.0, G=80.0, A=1e4, Iy=1e8, Iz=1e8, J=2e8)
    p = m.pattern("lateral", series=Linear())
    p.load(2, fx=10.0)

Node and element tags are integers in any order (kept sorted). Every method checks its input
and raises `ModelError` naming the tag or parameter before changing anything, so nothing is
half-added. The analysis state lives in the `Domain` built from the model (`Model.domain`).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
from sortedcontainers import SortedDict

from fem import registry
from fem.constraints import EqualDOF, RigidBeam, RigidDiaphragm
from fem.domain import Domain
from fem.errors import ModelError
from fem.groundmotion import excitation
from fem.loads import LoadPattern, TimeSeries
from fem.responses import ResponseSet

log = logging.getLogger(__name__)

DOF_NAMES = {
    (2, 2): ("ux", "uy"),
    (2, 3): ("ux", "uy", "rz"),
    (3, 3): ("ux", "uy", "uz"),
    (3, 6): ("ux", "uy", "uz", "rx", "ry", "rz"),
}
FORCE_NAMES = {
    (2, 2): ("fx", "fy"),
    (2, 3): ("fx", "fy", "mz"),
    (3, 3): ("fx", "fy", "fz"),
    (3, 6): ("fx", "fy", "fz", "mx", "my", "mz"),
}


@dataclass(frozen=True)
class ElementRecord:
    type_name: str
    nodes: tuple[int, ...]
    params: dict


def _tag(value, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ModelError(f"{what} tag must be an integer, got {value!r}")
    return int(value)


class Model:
    """A structural model in `ndm` dimensions with `ndf` DOFs per node."""

    def __init__(self, ndm: int = 3, ndf: int | None = None):
        if ndf is None:
            ndf = {2: 3, 3: 6}.get(ndm)
        if (ndm, ndf) not in DOF_NAMES:
            raise ModelError(f"unsupported ndm={ndm!r}, ndf={ndf!r} (use ndm 2 with ndf 2 or 3, "
                             "or ndm 3 with ndf 3 or 6)")
        self.ndm, self.ndf = ndm, ndf
        self.dof_names = DOF_NAMES[(ndm, ndf)]
        self.force_names = FORCE_NAMES[(ndm, ndf)]
        self.nodes: SortedDict = SortedDict()
        self.fixities: dict[int, set[int]] = {}
        self.masses: dict[int, np.ndarray] = {}
        self.elements: SortedDict = SortedDict()
        self.constraints: list[EqualDOF | RigidBeam | RigidDiaphragm] = []
        self._slave_dofs: dict[tuple[int, int], str] = {}
        self.patterns: dict = {}
        self.responses = ResponseSet()  # named derived responses (fem.responses)
        self.excitations: list = []
        self._version = 0
        self._structure_version = 0  # changes other than nodal loads and load patterns
        self._domain = None
        self._domain_version = -1
        self._domain_structure = -1

    # ------------------------------------------------------------------ helpers
    def _changed(self, loads_only: bool = False) -> None:
        self._version += 1
        if not loads_only:
            self._structure_version += 1

    def _require_node(self, tag, what: str) -> int:
        tag = _tag(tag, "node")
        if tag not in self.nodes:
            raise ModelError(f"{what}: node {tag} does not exist")
        return tag

    def _dof_index(self, name: str, what: str, force: bool = False) -> int:
        """Component index of a DOF name (or, with `force`, also of a force name: fx, mz...)."""
        if force and name in self.force_names:
            return self.force_names.index(name)
        try:
            return self.dof_names.index(name)
        except ValueError:
            raise ModelError(f"{what}: unknown DOF {name!r} (this model has "
                             f"{', '.join(self.dof_names)})") from None

    def _component_values(self, what: str, components: dict, force: bool) -> dict[int, float]:
        names = self.force_names if force else self.dof_names
        out = {}
        for name, value in components.items():
            if name not in names:
                raise ModelError(f"{what}: unknown component {name!r} (use {', '.join(names)})")
            value = float(value)
            if not math.isfinite(value):
                raise ModelError(f"{what}: component {name} must be finite, got {value!r}")
            out[names.index(name)] = value
        if not out:
            raise ModelError(f"{what}: no components given (use {', '.join(names)})")
        return out

    def _require_free_dof(self, node: int, comp: int, what: str, *, may_be=()) -> None:
        """Refuse to give a DOF a second role (`what`): constrained as a slave, fixed, or
        imposed by a pattern - the roles in `may_be` (``"fixed"``, ``"imposed"``) excepted."""
        where = f"{what}: node {node} DOF {self.dof_names[comp]}"
        if (node, comp) in self._slave_dofs:
            raise ModelError(f"{where} is already constrained by "
                             f"{self._slave_dofs[(node, comp)]}")
        if "fixed" not in may_be and comp in self.fixities.get(node, ()):
            raise ModelError(f"{where} is fixed")
        if "imposed" not in may_be:
            for pattern in self.patterns.values():
                if (node, comp) in pattern.imposed:
                    raise ModelError(f"{where} has an imposed displacement in pattern "
                                     f"{pattern.name!r}")

    # ------------------------------------------------------------------ nodes
    def node(self, tag: int, *coords: float, mass: float | None = None) -> int:
        """Add node `tag` at `coords` (ndm values); `mass` sets its translational mass."""
        tag = _tag(tag, "node")
        if tag in self.nodes:
            raise ModelError(f"node {tag} already exists")
        if len(coords) != self.ndm:
            raise ModelError(f"node {tag}: expected {self.ndm} coordinates, got {len(coords)}")
        try:
            xyz = tuple(float(c) for c in coords)
        except (TypeError, ValueError):
            raise ModelError(f"node {tag}: coordinates must be numbers, got {coords!r}") from None
        if not all(math.isfinite(c) for c in xyz):
            raise ModelError(f"node {tag}: coordinates must be finite, got {coords!r}")
        if mass is not None:
            self._mass_vector(tag, mass, {})
        self.nodes[tag] = xyz
        if mass is not None:
            self.mass(tag, mass)
        self._changed()
        return tag

    def fix(self, tag: int, *dofs: str) -> None:
        """Fix DOFs of node `tag` by name (``"ux"``, ...); no names fixes every DOF."""
        tag = self._require_node(tag, "fix")
        comps = (range(self.ndf) if not dofs
                 else [self._dof_index(d, f"fix node {tag}") for d in dofs])
        for c in comps:
            self._require_free_dof(tag, c, f"fix node {tag}", may_be=("fixed",))
        self.fixities.setdefault(tag, set()).update(comps)
        self._changed()

    def _mass_vector(self, tag: int, m: float | None, per_dof: dict) -> np.ndarray:
        vec = np.zeros(self.ndf)
        if m is not None:
            vec[: self.ndm] = float(m)
        for name, value in per_dof.items():
            vec[self._dof_index(name, f"mass of node {tag}")] = float(value)
        if not np.all(np.isfinite(vec)):
            raise ModelError(f"node {tag}: mass must be finite")
        if np.any(vec < 0):
            raise ModelError(f"node {tag}: mass must not be negative, got {vec.tolist()}")
        return vec

    def mass(self, tag: int, m: float | None = None, **per_dof: float) -> None:
        """Add lumped mass at node `tag`: `m` on every translation, or per DOF by name."""
        tag = self._require_node(tag, "mass")
        vec = self._mass_vector(tag, m, per_dof)
        self.masses[tag] = self.masses.get(tag, np.zeros(self.ndf)) + vec
        self._changed()

    # ------------------------------------------------------------------ elements
    def element(self, type_name: str, tag: int, nodes, **params) -> int:
        """Add element `tag` of a registered type connecting `nodes`; keywords are parameters."""
        tag = _tag(tag, "element")
        if tag in self.elements:
            raise ModelError(f"element {tag} already exists")
        cls = registry.get(type_name)
        nodes = tuple(nodes)
        if len(nodes) != cls.nodes_per_element:
            raise ModelError(f"element {tag} ({type_name}): needs {cls.nodes_per_element} "
                             f"nodes, got {len(nodes)}")
        nodes = tuple(self._require_node(n, f"element {tag} ({type_name})") for n in nodes)
        if len(set(nodes)) != len(nodes):
            raise ModelError(f"element {tag} ({type_name}): a node appears twice in {nodes}")
        try:
            cls.node_dofs(self.ndm, self.ndf)
            full = cls.check_params(params, self.ndm, self.ndf)
            coords = np.array([self.nodes[n] for n in nodes])
            if cls.requires_length and np.linalg.norm(coords[-1] - coords[0]) == 0.0:
                raise ValueError(f"zero length (nodes {nodes[0]} and {nodes[-1]} coincide); "
                                 "this element type needs a length")
            cls.check_geometry(coords, full)
        except ValueError as exc:
            raise ModelError(f"element {tag} ({type_name}): {exc}") from None
        for text in cls.implausible(full):
            log.warning("element %s (%s): %s", tag, type_name, text)
        self.elements[tag] = ElementRecord(type_name, nodes, full)
        self._changed()
        return tag

    # ------------------------------------------------------------------ constraints
    def _add_slave_dofs(self, slave: int, comps, what: str) -> None:
        for c in comps:
            self._require_free_dof(slave, c, what)

    def equal_dof(self, master: int, slave: int, *dofs: str) -> None:
        """Make DOFs `dofs` (names; none = all) of `slave` equal to those of `master`."""
        master = self._require_node(master, "equal_dof")
        slave = self._require_node(slave, "equal_dof")
        if master == slave:
            raise ModelError(f"equal_dof: master and slave are the same node {master}")
        comps = (tuple(range(self.ndf)) if not dofs
                 else tuple(self._dof_index(d, "equal_dof") for d in dofs))
        what = f"equal_dof {master} -> {slave}"
        self._add_slave_dofs(slave, comps, what)
        self.constraints.append(EqualDOF(master, slave, comps))
        for c in comps:
            self._slave_dofs[(slave, c)] = what
        self._changed()

    def rigid_beam(self, master: int, slave: int) -> None:
        """Tie `slave` to `master` as a rigid body: exact constraint u_s = u_m + theta_m x r.

        Every DOF of the slave becomes a function of the master's DOFs (linearized rigid-body
        kinematics, as OpenSees's ``rigidLink beam``); the model needs rotational DOFs.
        """
        if self.ndf not in (3, 6) or (self.ndm, self.ndf) == (3, 3):
            raise ModelError("rigid_beam needs rotational DOFs (ndm=2 with ndf=3, or ndm=3 "
                             "with ndf=6)")
        master = self._require_node(master, "rigid_beam")
        slave = self._require_node(slave, "rigid_beam")
        if master == slave:
            raise ModelError(f"rigid_beam: master and slave are the same node {master}")
        what = f"rigid_beam {master} -> {slave}"
        self._add_slave_dofs(slave, range(self.ndf), what)
        self.constraints.append(RigidBeam(master, slave))
        for c in range(self.ndf):
            self._slave_dofs[(slave, c)] = what
        self._changed()

    def rigid_diaphragm(self, perp: str, master: int, *slaves: int) -> None:
        """Tie each of `slaves` to `master` as a rigid body in the plane normal to axis `perp`
        ("x", "y" or "z"; "z" for a floor): exact constraints on the in-plane translations and
        the rotation about `perp`, u_s = u_m + theta_m x r in the plane (linearized, as
        OpenSees's ``rigidDiaphragm``). 3D with 6 DOFs per node; every node in the plane."""
        what = "rigid_diaphragm"
        if (self.ndm, self.ndf) != (3, 6):
            raise ModelError(f"{what} needs a 3D model with 6 DOFs per node")
        if perp not in ("x", "y", "z"):
            raise ModelError(f"{what}: perp must be 'x', 'y' or 'z', got {perp!r}")
        a = "xyz".index(perp)
        master = self._require_node(master, what)
        if not slaves:
            raise ModelError(f"{what} {master}: give the slave nodes")
        comps = ((a + 1) % 3, (a + 2) % 3, 3 + a)
        for slave in slaves:
            slave = self._require_node(slave, what)
            if slave == master:
                raise ModelError(f"{what}: master and slave are the same node {master}")
            if self.nodes[slave][a] != self.nodes[master][a]:
                raise ModelError(f"{what} {master}: slave node {slave} is not in the plane "
                                 f"{perp} = {self.nodes[master][a]:g} of the master")
            here = f"{what} {master} -> {slave}"
            self._add_slave_dofs(slave, comps, here)
            self.constraints.append(RigidDiaphragm(master, slave, a))
            for c in comps:
                self._slave_dofs[(slave, c)] = here
        self._changed()

    # ------------------------------------------------------------------ loads
    def pattern(self, name, series: TimeSeries) -> LoadPattern:
        """A new load pattern `name` scaled by `series`; add loads with its `load` method."""
        if name in self.patterns:
            raise ModelError(f"load pattern {name!r} already exists")
        if not isinstance(series, TimeSeries):
            raise ModelError(f"load pattern {name!r}: series must be a TimeSeries, got "
                             f"{type(series).__name__}")
        pattern = LoadPattern(name, series, self)
        self.patterns[name] = pattern
        self._changed(loads_only=True)
        return pattern

    def uniform_excitation(self, direction, motion, *, g: float | None = None,
                           factor: float = 1.0):
        """Rigid ground motion along `direction` ("x", "y" or "z"); call once per direction.

        `motion` is a `fem.groundmotion.GroundMotion` (a record in g needs `g`, standard
        gravity in model units: 9806.65 for mm/s^2) or any `TimeSeries` giving the ground
        acceleration in model units; `factor` scales it. Transient analyses then work relative
        to the ground. Declaring an excitation does not rebuild the domain, so it may follow a
        gravity analysis.
        """
        exc = excitation(direction, motion, self.ndm, g=g, factor=factor)
        if any(e.direction == exc.direction for e in self.excitations):
            raise ModelError(f"uniform excitation along {'xyz'[exc.direction]} is already "
                             "declared")
        self.excitations.append(exc)
        return exc

    # ------------------------------------------------------------------ named responses
    def response(self, name: str, function, units: str = "", description: str = "",
                 limit: float | None = None):
        """Declare the named response `name` = ``function(state)``, a number in `units`, where
        `state` is a `fem.responses.StateView` of the committed state (results files store it
        at every step). `limit`: the magnitude beyond which the value is physically
        meaningless (a results file warns once when it is passed). Does not change the
        model."""
        return self.responses.add(name, function, units, description, limit)

    # ------------------------------------------------------------------ analysis state
    def domain(self):
        """The analysis domain of this model, built on first use and after any change."""
        if self._domain is None or self._domain_version != self._version:
            self._domain = Domain(self)
            self._domain_version = self._version
            self._domain_structure = self._structure_version
        return self._domain

    def keep_domain(self, domain) -> None:
        """Make `domain`, this model's last domain, current again after only load patterns
        and nodal loads were added since it was built: its load vectors are rebuilt, its
        elements' state and its trial and committed states kept (as OpenSees adds a pattern
        to an analysed domain: a lateral load after gravity). Any other change (nodes,
        elements, masses, constraints, imposed displacements) raises `ModelError`: it needs a
        new domain."""
        if domain is not self._domain or self._domain_structure != self._structure_version:
            raise ModelError("the model changed in more than its loads since this domain was "
                             "built: it needs a new domain (Model.domain())")
        domain.rebuild_loads()
        self._domain_version = self._version

    def domain_is_current(self, domain) -> bool:
        """Whether `domain` is this model's domain and the model has not changed since."""
        return domain is self._domain and self._domain_version == self._version

    def require_current(self, domain, analysis: str) -> None:
        """Raise `ModelError` unless `domain` is current (`domain_is_current`): an analysis set
        up before a change of the model (a node, element, load pattern ...) would analyse the
        old model."""
        if not self.domain_is_current(domain):
            raise ModelError(f"the model changed after this {analysis} was set up (its domain "
                             f"is rebuilt); create a new {analysis}")
    def node_disp(self, tag: int, dof: str | None = None):
        """Committed displacement of node `tag` (all DOFs, or one by name)."""
        return self.domain().node_values("disp", tag, dof)

    def node_reaction(self, tag: int, dof: str | None = None):
        """Support reaction at node `tag` (all DOFs, or one by name), static part."""
        return self.domain().node_values("reaction", tag, dof)
