"""The analysis domain: element groups, DOF map, assembler and the trial/committed state.

Built from a `Model` (see `Model.domain`). State is kept in reduced coordinates: displacements
``q``, velocities ``qd`` and accelerations ``qdd`` of the free DOFs, plus the values ``up``,
``vp`` of the prescribed DOFs, which follow from the load patterns at the trial time. Full
nodal vectors are ``U = T_f q + T_p up``. Integrators set the trial state (`set_trial`), ask
for forces and matrices, and commit or revert; they never see elements. Setting the trial time
hands every group a new `fem.context.StepContext` (`ElementGroup.begin_step`).

Floating-point and linear-algebra errors raised inside a group's ``update``, forces or
matrices, and a non-finite resisting force, are raised as `ElementError` naming the type and
its elements (see docs/plugins.md, failure protocol).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fem import registry
from fem.assembler import Assembler, operator, sparsity_pattern
from fem.context import StepContext
from fem.dofs import DofMap, bandwidth_order, constraint_rows
from fem.errors import ElementError, ModelError
from fem.groundmotion import ground_acceleration, influence_vector
from fem.responses import StateView

# raised by numpy / scipy inside an element group's numerics; the domain reports them as the
# group's `ElementError`, which the transient driver answers with its retry-and-bisection ladder
NUMERIC_ERRORS = (ArithmeticError, np.linalg.LinAlgError)


class DofLabel:
    """Names reduced DOFs for messages: ``label(i) -> "node 12 DOF uy"``."""

    def __init__(self, domain, subset=None):
        self._d, self._subset = domain, subset

    def subset(self, indices) -> DofLabel:
        """Labels for a system made of the reduced DOFs `indices` only."""
        return DofLabel(self._d, np.asarray(indices))

    def node_dof(self, i: int) -> tuple[int, str]:
        if self._subset is not None:
            i = self._subset[i]
        return self._d.full_node_dof(int(self._d.dofmap.free[i]))

    def __call__(self, i: int) -> str:
        node, dof = self.node_dof(i)
        return f"node {node} DOF {dof}"


@dataclass
class State:
    """Time, reduced displacements, velocities and accelerations; `ag`: the ground
    acceleration (ndm,) the transient step that reached this state solved for, where known
    (`Domain.snap_time`; a copy does not carry it)."""

    time: float
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    ag: np.ndarray | None = None

    def copy(self) -> State:
        return State(self.time, self.q.copy(), self.qd.copy(), self.qdd.copy())


class Domain:
    def __init__(self, model):
        self.model = model
        self.ndm, self.ndf = model.ndm, model.ndf
        self.node_tags = np.array(list(model.nodes.keys()), dtype=np.int64)
        self.node_index = {int(t): i for i, t in enumerate(self.node_tags)}
        self.coords = np.array(list(model.nodes.values()), dtype=float).reshape(-1, self.ndm)
        self.nall = len(self.node_tags) * self.ndf
        self._build_groups()
        self._build_dofs()
        self._build_loads()
        n = self.dofmap.nfree
        self.trial = State(0.0, np.zeros(n), np.zeros(n), np.zeros(n))
        self.committed = self.trial.copy()
        # declared state that drivers set: whether the uniform excitations act (transient
        # analyses switch it on; see ground_acceleration), and what the driver reports about
        # the last committed step for recorders (step, time, dt, iterations, ...)
        self.excitation_active = False
        self._last_ground_acceleration = None  # (key, excitations, value)
        self.step_info: dict = {}
        self.set_trial(self.trial.q, self.trial.qd, self.trial.qdd, 0.0)

    # ------------------------------------------------------------------ construction
    def full_node_dof(self, a: int) -> tuple[int, str]:
        return int(self.node_tags[a // self.ndf]), self.model.dof_names[a % self.ndf]

    def _full_label(self, a: int) -> str:
        node, dof = self.full_node_dof(a)
        return f"node {node} DOF {dof}"

    def _build_groups(self) -> None:
        by_type: dict[str, list[int]] = {}
        for tag, rec in self.model.elements.items():
            by_type.setdefault(rec.type_name, []).append(tag)
        self.groups, self.group_dofs = [], []
        for type_name in sorted(by_type):
            tags = by_type[type_name]
            cls = registry.get(type_name)
            recs = [self.model.elements[t] for t in tags]
            group = registry.create(type_name, tags, [r.params for r in recs], self.ndm,
                                    self.ndf)
            nodes = np.array([[self.node_index[n] for n in r.nodes] for r in recs])
            group.set_domain(self.coords[nodes])
            comps = np.array(cls.node_dofs(self.ndm, self.ndf))
            idx = (nodes[:, :, None] * self.ndf + comps[None, None, :]).reshape(len(tags), -1)
            self.groups.append(group)
            self.group_dofs.append(idx)
        self.group_by_type = {g.type_name: g for g in self.groups}
        # the linear groups' reduced force is K q (+ prescribed part): no per-iteration assembly
        self.linear_groups = [g for g in self.groups if g.linear]
        self._all_updates = list(zip(self.groups, self.group_dofs, strict=True))
        self._linear_updates = [(g, idx) for g, idx in self._all_updates if g.linear]
        self._nonlinear_updates = [(g, idx) for g, idx in self._all_updates if not g.linear]
        self._nonlinear_blocks = [(b, g) for b, g in enumerate(self.groups) if not g.linear]
        self._k_linear = self._f_linear_prescribed = None

    def _build_dofs(self) -> None:
        model, ndf = self.model, self.ndf
        prescribed = {self.node_index[t] * ndf + c for t, cs in model.fixities.items() for c in cs}
        self.imposed = {}  # full DOF -> [(pattern, value)]
        for pattern in model.patterns.values():
            for (tag, c), value in pattern.imposed.items():
                a = self.node_index[tag] * ndf + c
                self.imposed.setdefault(a, []).append((pattern, value))
        prescribed |= set(self.imposed)
        rows = constraint_rows(model, self.node_index)
        self.dofmap = dm = DofMap(self.nall, rows, prescribed, self._full_label)

        mass = np.zeros(self.nall)
        for tag, vec in model.masses.items():
            mass[self.node_index[tag] * ndf: self.node_index[tag] * ndf + ndf] += vec
        massive = np.flatnonzero(mass > 0)
        used = np.concatenate([idx.ravel() for idx in self.group_dofs] + [massive])
        active = dm.referenced(used)

        dm.set_free(active)  # provisional numbering, for the bandwidth-reducing order
        blocks = self.group_dofs + [massive[:, None]]
        dm.set_free(active, bandwidth_order(dm.nfree, *sparsity_pattern(dm.T_f, blocks)))
        self.assembler = Assembler(dm.T_f, blocks)
        self.label = DofLabel(self)
        self._linear_data: dict = {}  # groups key -> constant stiffness data of linear groups
        self.mass_block = len(self.groups)
        self.nodal_mass_data = self.assembler.matrix_data(self.mass_block,
                                                          mass[massive][:, None, None])
        self._t_f, self._t_p = operator(dm.T_f), operator(dm.T_p)  # for set_trial
        self.prescribed = dm.prescribed
        presc_pos = {int(a): i for i, a in enumerate(self.prescribed)}
        by_pattern: dict = {}  # pattern name -> (pattern, reference values at prescribed DOFs)
        for a, terms in self.imposed.items():
            for pattern, value in terms:
                entry = by_pattern.setdefault(pattern.name,
                                              (pattern, np.zeros(len(self.prescribed))))
                entry[1][presc_pos[a]] += value
        self.imposed_vectors = list(by_pattern.values())
        self.up, self.vp = self.prescribed_values(0.0)  # zero: set per step when imposed
        self._up_full, self._vp_full = self._t_p @ self.up, self._t_p @ self.vp
        self.active = active

    def _build_loads(self) -> None:
        self.load_vectors = []  # (pattern, reduced reference load)
        t_f = self.dofmap.T_f
        for pattern in self.model.patterns.values():
            f = np.zeros(self.nall)
            for tag, vec in pattern.loads.items():
                a0 = self.node_index[tag] * self.ndf
                f[a0: a0 + self.ndf] += vec
            loaded = np.flatnonzero(f)
            dead = loaded[~self.active[loaded] & ~self.dofmap.is_slave[loaded]]
            dead = dead[~np.isin(dead, self.prescribed)]
            if len(dead):
                raise ModelError(f"load pattern {pattern.name!r}: load on "
                                 f"{self._full_label(int(dead[0]))}, which no element or mass "
                                 "connects to")
            self.load_vectors.append((pattern, t_f.T @ f, f))

    def rebuild_loads(self) -> None:
        """The load vectors again from the model's patterns (`Model.keep_domain`)."""
        self._build_loads()

    @property
    def nfree(self) -> int:
        return self.dofmap.nfree

    # ------------------------------------------------------------------ loads
    def external_force(self, time: float) -> np.ndarray:
        """Reduced nodal load vector at `time` (each pattern's reference load x its series)."""
        out = np.zeros(self.nfree)
        for pattern, f, _ in self.load_vectors:
            out += float(pattern.series(time)) * f
        return out

    def external_force_rate(self, time: float) -> np.ndarray:
        """d(external_force)/d(time) at `time`: each pattern's reference load x the derivative
        of its series (the reference load of a static analysis whose load factor is the
        pseudo-time; zero for held patterns)."""
        out = np.zeros(self.nfree)
        for pattern, f, _ in self.load_vectors:
            out += float(pattern.series.derivative(time)) * f
        return out

    def prescribed_values(self, time: float) -> tuple[np.ndarray, np.ndarray]:
        """Values and rates of the prescribed DOFs at `time` (zero where fixed)."""
        up, vp = np.zeros(len(self.prescribed)), np.zeros(len(self.prescribed))
        for pattern, values in self.imposed_vectors:
            up += float(pattern.series(time)) * values
            vp += float(pattern.series.derivative(time)) * values
        return up, vp

    # ------------------------------------------------------------------ state
    def set_trial(self, q, qd=None, qdd=None, time: float | None = None, *,
                  c_v: float = 0.0, elements: bool = True) -> None:
        """Set the trial state and update every element from it (committed state + trial).

        Giving `time` starts a step: every group receives ``StepContext(time, time - committed
        time, c_v)``, `c_v` being the integrator's d(velocity)/d(displacement) coefficient.
        ``elements=False``: neither the groups nor the full vectors U, V are updated (a compiled
        Newton step does both, see `set_full_trial`).
        """
        tr = self.trial
        if time is not None:
            tr.time = float(time)
            if self.imposed_vectors:  # else the prescribed values stay zero
                self.up, self.vp = self.prescribed_values(tr.time)
                self._up_full, self._vp_full = self._t_p @ self.up, self._t_p @ self.vp
            self._f_linear_prescribed = self._linear_prescribed_force()
            self.context = StepContext(tr.time, tr.time - self.committed.time, float(c_v))
            for group in self.groups:
                group.begin_step(self.context)
        if q is not tr.q:
            tr.q[:] = q
        if qd is not None and qd is not tr.qd:
            tr.qd[:] = qd
        if qdd is not None and qdd is not tr.qdd:
            tr.qdd[:] = qdd
        if not elements:
            return
        self.U = self._t_f @ tr.q
        self.V = self._t_f @ tr.qd
        if self.imposed_vectors:
            self.U += self._up_full
            self.V += self._vp_full
        self._update_groups(self._all_updates)

    def set_full_trial(self, U: np.ndarray, V: np.ndarray) -> None:
        """The full vectors U = T_f q, V = T_f qd of the trial state already in place, found
        with it by a compiled Newton step (`fem.compiled_newton`, which has updated the
        nonlinear groups and runs only without imposed displacements); the linear groups are
        updated from them."""
        self.U, self.V = U, V
        self._update_groups(self._linear_updates)

    def update_nonlinear(self) -> None:
        """Update the nonlinear groups only from the trial q, qd (changed in place by
        `fem.interface_newton`, which iterates on their DOFs); U, V and the linear groups stay
        as they were until `set_full_trial`. No imposed displacements."""
        u, v = self._t_f @ self.trial.q, self._t_f @ self.trial.qd
        self._update_groups(self._nonlinear_updates, u, v)

    def _update_groups(self, updates, u=None, v=None) -> None:
        """Update each (group, DOF indices) of `updates` from U, V (or `u`, `v`)."""
        u = self.U if u is None else u
        v = self.V if v is None else v
        for group, idx in updates:
            try:
                group.update(u[idx], v[idx])
            except NUMERIC_ERRORS as exc:
                raise _numeric_failure(group, "update", exc) from exc

    def _linear_prescribed_force(self) -> np.ndarray | None:
        """Reduced force of the linear groups from the prescribed values alone (T_f^T K T_p up),
        None when those are zero: with it, their reduced force is K_ff q + this."""
        if not (self.linear_groups and self.imposed_vectors) or not np.any(self._up_full):
            return None
        out = np.zeros(self.nfree)
        for b, g in self._blocks(self.linear_groups):
            u_p = self._up_full[self.group_dofs[b]]
            self.assembler.vector(b, np.einsum("nij,nj->ni", g.tangent_stiffness(), u_p), out)
        return out

    def commit(self) -> None:
        for g in self.groups:
            g.commit_state()
        self.committed = self.trial.copy()

    def set_initial_acceleration(self, qdd) -> None:
        """Set the committed (and trial) acceleration at the start of a transient analysis
        (the one in equilibrium with the start state); displacements, velocities, time and
        element states are unchanged."""
        qdd = np.asarray(qdd, dtype=float)
        if qdd.shape != (self.nfree,) or not np.all(np.isfinite(qdd)):
            raise ModelError(f"initial acceleration: expected {self.nfree} finite values, got "
                             f"shape {qdd.shape}")
        c = self.committed
        self.committed = State(c.time, c.q, c.qd, qdd.copy())
        self.trial.qdd[:] = qdd

    def revert(self) -> None:
        """Back to the last committed state (elements included)."""
        for g in self.groups:
            g.revert_to_last_commit()
        self.trial = self.committed.copy()
        self.set_trial(self.trial.q, time=self.trial.time)

    def revert_to_start(self) -> None:
        for g in self.groups:
            g.revert_to_start()
        n = self.nfree
        self.trial = State(0.0, np.zeros(n), np.zeros(n), np.zeros(n))
        self.committed = self.trial.copy()
        self.set_trial(self.trial.q, time=0.0)

    def reset_time(self, time: float = 0.0) -> None:
        """Restart the clock (e.g. after gravity) keeping the committed displacements."""
        self.committed.time = self.trial.time = float(time)

    def snap_time(self, time: float) -> None:
        """Put the committed time onto `time`, a point of the step grid it misses by round-off
        (the last sub-step's t + h); the ground acceleration the step computed stays that of
        the committed state (kept as its `State.ag`), so recording it does not compute it
        again."""
        old = self.committed.time
        self.reset_time(time)
        last = self._last_ground_acceleration
        if self.excitation_active and last is not None and last[0][0] == old:
            self._last_ground_acceleration = ((self.committed.time, *last[0][1:]), *last[1:])
            self.committed.ag = last[2]

    # ------------------------------------------------------------------ assembly
    def resisting_force(self, groups=None) -> np.ndarray:
        """Reduced internal force vector of the trial state (of `groups` only, if given). The
        linear groups' part of the whole is K q (plus their force from prescribed values)."""
        if groups is not None:
            out = np.zeros(self.nfree)
            for b, g in self._blocks(groups):
                self.assembler.vector(b, _checked_force(g), out)
            return out
        if self.linear_groups:
            if self._k_linear is None:
                self._k_linear = operator(self.matrix(self.linear_stiffness_data()))
            out = self._k_linear @ self.trial.q
            if self._f_linear_prescribed is not None:
                out += self._f_linear_prescribed
        else:
            out = np.zeros(self.nfree)
        for b, g in self._nonlinear_blocks:
            self.assembler.vector(b, _checked_force(g), out)
        return out

    def stiffness_data(self, kind: str = "tangent", groups=None) -> np.ndarray:
        """CSR data of the reduced stiffness: ``kind`` "tangent" or "initial". The constant
        stiffness of linear element types is assembled once."""
        out = self.linear_stiffness_data(groups).copy()
        self.add_tangent_data(out, kind, groups=groups)
        return out

    def linear_stiffness_data(self, groups=None) -> np.ndarray:
        """CSR data of the (constant) stiffness of the linear groups among `groups` (cached)."""
        key = None if groups is None else tuple(sorted(g.type_name for _, g in
                                                       self._blocks(groups)))
        if key not in self._linear_data:
            out = np.zeros(self.assembler.nnz)
            for b, g in self._blocks(groups):
                if g.linear:
                    self.assembler.matrix_data(b, g.tangent_stiffness(), out)
            self._linear_data[key] = out
        return self._linear_data[key]

    def add_tangent_data(self, out: np.ndarray, kind: str = "tangent", factor: float = 1.0,
                         c_factor: float | None = None, groups=None) -> np.ndarray:
        """Add ``factor K + c_factor C_T`` of the nonlinear groups to the CSR data `out`: K
        their ``kind`` ("tangent" or "initial") stiffness, C_T = dF/dv their `damping()`
        (with `c_factor` only); `factor` nonzero. One assembly per group."""
        for b, g in self._blocks(groups):
            try:
                c = g.damping() if c_factor else None
                if g.linear:  # K is in linear_stiffness_data
                    if c is not None:
                        self.assembler.matrix_data(b, c, out, c_factor)
                    continue
                k = g.tangent_stiffness() if kind == "tangent" else g.initial_stiffness()
            except NUMERIC_ERRORS as exc:
                raise _numeric_failure(g, f"{kind} stiffness", exc) from exc
            if c is not None:
                k = k + (c_factor / factor) * c
            self.assembler.matrix_data(b, k, out, factor)
        return out

    def mass_data(self) -> np.ndarray:
        """CSR data of the reduced mass matrix (nodal masses plus element masses)."""
        if not hasattr(self, "_mass_data"):
            data = self.nodal_mass_data.copy()
            for b, g in self._blocks(None):
                m = g.mass()
                if m is not None:
                    self.assembler.matrix_data(b, m, data)
            self._mass_data = data
        return self._mass_data

    def matrix(self, data: np.ndarray):
        return self.assembler.matrix(data)

    def mass_matrix(self):
        """The reduced mass matrix (CSR, cached; masses are constant)."""
        if not hasattr(self, "_mass_matrix"):
            self._mass_matrix = self.matrix(self.mass_data())
        return self._mass_matrix

    # ------------------------------------------------------------------ ground motion
    def influence_vector(self, direction: int) -> np.ndarray:
        """Reduced influence vector r of a rigid unit ground translation along global axis
        `direction` (0 = X, 1 = Y, 2 = Z); see `fem.groundmotion.influence_vector`."""
        return influence_vector(self, direction)

    def mass_influence(self, direction: int) -> np.ndarray:
        """M r of a unit ground translation along `direction` (reduced; cached)."""
        cache = self.__dict__.setdefault("_mass_influence", {})
        if direction not in cache:
            cache[direction] = self.mass_matrix() @ self.influence_vector(direction)
        return cache[direction]

    @property
    def ground_acceleration(self) -> np.ndarray:
        """Ground acceleration (ndm,) at the committed time, model units; zero without
        uniform excitation and outside transient analyses (absolute = relative + r a_g)."""
        return self.committed_ground_acceleration().copy()

    def committed_ground_acceleration(self) -> np.ndarray:
        """`ground_acceleration` uncopied, for a caller that copies it at once (the results
        writer, every step): do not modify it."""
        if not self.excitation_active:
            return np.zeros(self.ndm)
        return self._kept_ground_acceleration(self.committed.time)

    def ground_acceleration_at(self, time: float) -> np.ndarray:
        """`fem.groundmotion.ground_acceleration` at `time`; the last value is kept (a step
        asks for it for its load and again when its committed state is recorded)."""
        return self._kept_ground_acceleration(time).copy()

    def _kept_ground_acceleration(self, time: float) -> np.ndarray:
        excitations = self.model.excitations
        # the key names the excitations by id: they are the same objects while `last` holds
        # them (an id is unique among live objects)
        key = (time, *map(id, excitations))
        last = self._last_ground_acceleration
        if last is None or last[0] != key:
            last = self._last_ground_acceleration = (
                key, tuple(excitations), ground_acceleration(self, time))
        return last[2]

    def _blocks(self, groups):
        for b, g in enumerate(self.groups):
            if groups is None or g.type_name in groups or g in groups:
                yield b, g

    # ------------------------------------------------------------------ results
    def full_vector(self, reduced: np.ndarray, prescribed: np.ndarray | None = None):
        out = self._t_f @ reduced
        if prescribed is not None:
            self._t_p.add_product(out, prescribed)
        return out

    def full_resisting_force(self) -> np.ndarray:
        """Element forces of the trial state summed at every DOF (full vector, nall)."""
        f = np.zeros(self.nall)
        for idx, g in zip(self.group_dofs, self.groups, strict=True):
            f += np.bincount(idx.ravel(), _checked_force(g).ravel(), minlength=self.nall)
        return f

    def reactions(self) -> np.ndarray:
        """Full vector of support reactions (static: internal force minus applied load) at the
        prescribed DOFs, zero elsewhere. Forces on slaves of a fixed master are moved to it."""
        f = self.full_resisting_force()
        for pattern, _, full in self.load_vectors:
            f -= float(pattern.series(self.trial.time)) * full
        out = np.zeros(self.nall)
        out[self.prescribed] = self.at_prescribed(f)
        return out

    def at_prescribed(self, f: np.ndarray) -> np.ndarray:
        """T_p^T f: a full force vector gathered at the prescribed DOFs (slaves moved to their
        masters)."""
        if not hasattr(self, "_t_p_transpose"):
            self._t_p_transpose = operator(self.dofmap.T_p.T)
        return self._t_p_transpose @ f

    def node_values(self, what: str, tag: int, dof: str | None = None):
        """Committed ``"disp"``, ``"vel"``, ``"accel"`` or ``"reaction"`` of node `tag` (all
        DOFs, or one by DOF or force name)."""
        quantity = {"disp": "displacement", "vel": "velocity", "accel": "acceleration",
                    "reaction": "reaction"}[what]
        return StateView(self).nodal(quantity, tag, dof)


def _numeric_failure(group, what: str, exc: Exception) -> ElementError:
    tags = group.tags.tolist()
    shown = ", ".join(map(str, tags[:5])) + (", ..." if len(tags) > 5 else "")
    return ElementError(f"element type {group.type_name!r} (elements {shown}): {what} failed: "
                        f"{type(exc).__name__}: {exc}", element_type=group.type_name, tags=tags)


def _checked_force(group) -> np.ndarray:
    """The group's resisting force; `ElementError` naming the elements if it is not finite."""
    try:
        f = group.resisting_force()
    except NUMERIC_ERRORS as exc:
        raise _numeric_failure(group, "resisting force", exc) from exc
    if np.isfinite(f.sum()):  # one test in the usual case (a finite sum: all finite)
        return f
    finite = np.isfinite(f)
    if not finite.all():
        bad = group.tags[~finite.reshape(len(f), -1).all(axis=1)]
        raise ElementError(f"element type {group.type_name!r}: non-finite resisting force in "
                           f"element(s) {bad[:5].tolist()}", element_type=group.type_name,
                           tags=bad)
    return f
