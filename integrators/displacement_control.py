"""Displacement control (OpenSees ``DisplacementControl``): one DOF is driven, the load factor
is solved for, so a pushover follows the load past a peak (softening, a limit point).

The load factor lambda is the pseudo-time of the static analysis: the loads are the patterns'
reference values x series(lambda) (with `fem.loads.Linear`, lambda itself; patterns held with
`fem.transient.hold_loads` stay constant), and the reference load is their derivative q_ref =
dP/dlambda (`Domain.external_force_rate`). Each step the controlled DOF c moves by `increment`:

* predictor: K du_f = q_ref, dlambda = increment / du_f[c], du = dlambda du_f;
* every iteration, with the algorithm's du_r = K^-1 (P(lambda) - F(q)) and the same factorized
  K (the two-solve update): K du_f = q_ref, dlambda = -du_r[c] / du_f[c], du = du_r +
  dlambda du_f, so u_c stays at its target while lambda and the other DOFs converge.

The drivers hand it their linear solver (`set_solver`), so the second solve reuses the
algorithm's factorization. Use it in a `fem.analysis.StaticAnalysis`; its step is the
displacement increment, not a time step.
"""

from __future__ import annotations

import math

import numpy as np
from fem.integrators.base import StaticIntegrator

from fem.errors import ConvergenceError, ModelError
from fem.linsolve import LinearSolver


class DisplacementControl(StaticIntegrator):
    """Drive DOF `dof` (a name, e.g. ``"ux"``) of node `node` by `increment` per step (model
    length units, signed), solving for the load factor."""

    dynamic = False

    def __init__(self, node: int, dof: str, increment: float):
        increment = float(increment)
        if not (math.isfinite(increment) and increment != 0.0):
            raise ModelError(f"DisplacementControl: increment must be finite and non-zero, got "
                             f"{increment!r}")
        self.node, self.dof, self.increment = int(node), str(dof), increment
        self.solver = None

    def attach(self, domain) -> None:
        model = domain.model
        comp = model._dof_index(self.dof, f"DisplacementControl node {self.node}")
        if self.node not in domain.node_index:
            raise ModelError(f"DisplacementControl: node {self.node} does not exist")
        full = domain.node_index[self.node] * domain.ndf + comp
        where = np.flatnonzero(domain.dofmap.free == full)
        if not len(where):
            raise ModelError(f"DisplacementControl: node {self.node} DOF {self.dof} is not a "
                             "free DOF (fixed, imposed, a constraint's slave or unconnected)")
        self.domain, self.c = domain, int(where[0])
        if self.solver is None:
            self.solver = LinearSolver(domain.label)

    def set_solver(self, solver) -> None:
        self.solver = solver

    @property
    def load_factor(self) -> float:
        """The load factor (pseudo-time) of the trial state."""
        return float(self.domain.trial.time)

    def _reference_solution(self) -> np.ndarray:
        d = self.domain
        q_ref = d.external_force_rate(d.trial.time)
        if not np.any(q_ref):
            raise ModelError("DisplacementControl: no load grows with the load factor (every "
                             "pattern is held or empty)")
        du_f = self.solver.solve(self._k, q_ref)
        if not abs(du_f[self.c]) > 1e-300:
            raise ConvergenceError(f"DisplacementControl: the reference load does not move "
                                   f"node {self.node} DOF {self.dof}")
        return du_f

    def new_step(self, dt=None) -> None:
        if dt is not None:
            raise ModelError("DisplacementControl runs in a StaticAnalysis: its step is the "
                             "displacement increment, not a time step")
        d = self.domain
        c = d.committed
        d.set_trial(c.q, time=c.time)
        self._k = self.form_tangent()
        du_f = self._reference_solution()
        dlam = self.increment / du_f[self.c]
        d.set_trial(c.q + dlam * du_f, time=c.time + dlam)

    def form_tangent(self, kind: str = "tangent"):
        self._k = super().form_tangent(kind)
        return self._k

    def update(self, dq: np.ndarray) -> None:
        d = self.domain
        du_f = self._reference_solution()
        dlam = -dq[self.c] / du_f[self.c]
        d.set_trial(d.trial.q + dq + dlam * du_f, time=d.trial.time + dlam)
