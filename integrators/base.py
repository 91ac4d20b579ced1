"""Integrator hooks shared by static and transient integrators.

An integrator owns how the trial state of a step is predicted and corrected and what the
effective tangent and unbalance are. Algorithms call only `form_tangent`, `form_unbalance` and
`update`; drivers call `attach`, `new_step`, `commit` and `revert` (dynamic integrators also
`start` and `step_forces`). Integrators work on the public interface of `fem.domain.Domain`
only (`set_trial`, `commit`, `revert`, `set_initial_acceleration`, the force, matrix and load
methods; they read `trial` and `committed` and never write into them), and never import
`fem.elements`.
"""

from __future__ import annotations

import logging

import numpy as np

from fem.assembler import operator
from fem.damping import LowRankTangent
from fem.groundmotion import effective_force
from fem.step_formulas import effective_constant

log = logging.getLogger(__name__)


class Integrator:
    def attach(self, domain) -> None:
        self.domain = domain

    def set_solver(self, solver) -> None:
        """The driver's linear solver (for integrators that solve systems of their own)."""

    def new_step(self, dt: float) -> None:
        raise NotImplementedError

    def form_tangent(self, kind: str = "tangent"):
        raise NotImplementedError

    def form_unbalance(self) -> np.ndarray:
        raise NotImplementedError

    def update(self, dq: np.ndarray) -> None:
        raise NotImplementedError

    def commit(self) -> None:
        self.domain.commit()

    def revert(self) -> None:
        self.domain.revert()


class StaticIntegrator(Integrator):
    """Static equilibrium at a pseudo-time: K_T dq = F_ext(t) - F_int(q)."""

    def form_tangent(self, kind: str = "tangent"):
        """The stiffness of the trial state; `kind` "initial" for initial-tangent Newton."""
        return self.domain.matrix(self.domain.stiffness_data(kind))

    def form_unbalance(self) -> np.ndarray:
        d = self.domain
        return d.external_force(d.trial.time) - d.resisting_force()

    def update(self, dq: np.ndarray) -> None:
        d = self.domain
        d.set_trial(d.trial.q + dq)


class DynamicIntegrator(Integrator):
    """What every time-stepping integrator of M a + f_d(v) + F(q, v) = P(t) - M r a_g shares:
    the load (nodal plus effective earthquake force), the viscous damping force f_d = C v of a
    `fem.damping` object, the start (initial acceleration), the effective tangent
    ``c_m M + s (K + c_c (C + C_T))`` and the forces of the trial state.

    The damping and element forces of a trial state are computed once (`trial_forces`) and
    reused until the trial state changes, so the driver's energy bookkeeping (`step_forces`)
    costs no assembly after convergence. Subclasses change the trial state only through
    `_set_trial` (which forgets them).
    """

    dynamic = True
    c_c = 0.0  # dv/du of the current step (set by `new_step`); elements get it in StepContext

    def attach(self, domain, damping=None) -> None:
        self.domain = domain
        self.damping = damping
        self.mass = domain.mass_matrix()
        self._mass_product = operator(self.mass)  # dense when small: M @ a in every iteration
        self.mass_data = domain.mass_data()
        if damping is not None:
            damping.attach(domain)
        self.started = False
        self._trial_forces = None
        self._constant_key = self._constant_damping = None  # see effective_tangent

    def external(self, time: float) -> np.ndarray:
        """Nodal loads plus the effective earthquake force at `time` (reduced)."""
        d = self.domain
        return d.external_force(time) + effective_force(d, time)

    def _set_trial(self, q, qd=None, qdd=None, time=None, elements=True) -> None:
        self._trial_forces = None
        self.domain.set_trial(q, qd, qdd, time, c_v=self.c_c, elements=elements)

    def set_trial_forces(self, f_d: np.ndarray, f: np.ndarray) -> None:
        """The damping and element forces of the trial state, found by whoever set it
        (`fem.compiled_newton`), so that `trial_forces` need not assemble them."""
        self._trial_forces = (f_d, f)

    def forget_trial_forces(self) -> None:
        """The trial state was changed in place (`fem.interface_newton`): `trial_forces`
        assembles the forces anew."""
        self._trial_forces = None

    def inertia(self, a: np.ndarray) -> np.ndarray:
        """M a (reduced)."""
        return self._mass_product @ a

    def trial_forces(self) -> tuple[np.ndarray, np.ndarray]:
        """(damping force f_d, element force F) of the trial state, reduced; cached."""
        if self._trial_forces is None:
            d = self.domain
            f_d = self.damping.force(d.trial.qd) if self.damping is not None \
                else np.zeros(d.nfree)
            self._trial_forces = (f_d, d.resisting_force())
        return self._trial_forces

    def start(self, solve_acceleration: bool = True) -> None:
        """Before the first step: the forces of the committed state and, with
        `solve_acceleration`, the acceleration that satisfies equilibrium at the DOFs with
        mass (M a = P - f_d - F; DOFs without mass keep a = 0)."""
        d = self.domain
        c = d.committed
        self._set_trial(c.q, c.qd, c.qdd, c.time)
        p = self.external(c.time)
        g = sum(self.trial_forces())
        if solve_acceleration:
            massive = np.flatnonzero(self.mass.diagonal() > 0)
            a = np.zeros(d.nfree)
            if len(massive):
                m = self.mass[massive][:, massive].toarray()
                a[massive] = np.linalg.solve(m, (p - g)[massive])
            massless = np.setdiff1d(np.arange(d.nfree), massive)
            if len(massless):
                worst = massless[np.argmax(np.abs((p - g)[massless]))]
                scale = max(np.max(np.abs(p)), np.max(np.abs(g)), 1e-300)
                if abs((p - g)[worst]) > 1e-6 * scale:
                    log.warning("transient start at t=%g: %s has no mass and is out of "
                                "equilibrium by %.3g (run a static analysis first?)",
                                c.time, d.label(int(worst)), (p - g)[worst])
            d.set_initial_acceleration(a)
        # load and force f_d + F of the step's start (methods that average them use these)
        self._p = self._p_n = p
        self._g_n = g
        self.started = True

    def effective_tangent(self, kind: str, c_m: float, scale: float, c_c: float):
        """``c_m M + scale (K + c_c (C + C_T))``; `kind` "initial" takes the elements' initial
        stiffness (and no C_T), for initial-tangent Newton. C of modal damping stays a
        low-rank term (`fem.damping.LowRankTangent`). The constant part (mass, viscous
        damping, linear element types) is assembled once per step size."""
        d = self.domain
        c = self.damping.data if self.damping is not None else None
        key = (kind, c_m, scale, c_c)
        if self._constant_key != key or self._constant_damping is not c:
            data = effective_constant(self.mass_data, d.linear_stiffness_data(), c, c_m, scale,
                                      c_c)
            self._constant, self._constant_key, self._constant_damping = data, key, c
        data = d.add_tangent_data(self._constant.copy(), kind, scale,
                                  scale * c_c if kind == "tangent" else None)
        mat = d.matrix(data)
        low_rank = getattr(self.damping, "low_rank", None)
        if low_rank is not None:
            return LowRankTangent(mat, low_rank[0], scale * c_c * low_rank[1])
        return mat

    def step_forces(self) -> dict:
        """The converged forces of the trial state (reduced), for energy bookkeeping: those of
        the last unbalance, not assembled again."""
        f_d, f = self.trial_forces()
        return {"external": self._p, "damping": f_d, "internal": f}

    def commit(self) -> None:
        self.domain.commit()
        if self.damping is not None:
            self.damping.commit()  # a committed-tangent C changes: f_d of the trial too
        self._trial_forces = None

    def revert(self) -> None:
        self._trial_forces = None
        self.domain.revert()
