"""Newmark's method (beta, gamma; average acceleration by default) in displacement form.

Equations of motion in reduced coordinates, relative to the ground:

    M a + f_d(v) + F(q, v) = P(t) - M r a_g(t)

with f_d the viscous damping force of a `fem.damping` object (C v), F the element forces
(which may depend on v: velocity-dependent friction) and the right-hand side the nodal loads
plus the effective earthquake force (`fem.groundmotion.effective_force`). Step n -> n+1 of
size dt, unknown q_{n+1}:

    a_{n+1} = (q_{n+1} - q_n) / (beta dt^2) - v_n / (beta dt) - (1/(2 beta) - 1) a_n
    v_{n+1} = v_n + dt ((1 - gamma) a_n + gamma a_{n+1})

A Newton increment dq changes v by c_c dq and a by c_m dq (c_c = gamma/(beta dt),
c_m = 1/(beta dt^2)), so the consistent effective tangent is

    K_eff = c_m M + (1 + alpha) (K_T + c_c (C + C_T))

with C_T = dF/dv the elements' `damping()`. alpha = 0 here; `fem.integrators.hht.HHT` uses the
same class with alpha < 0, where the force terms are averaged (Hilber, Hughes & Taylor 1977):
``M a_{n+1} + (1 + alpha) G_{n+1} - alpha G_n = (1 + alpha) P_{n+1} - alpha P_n`` with
G = f_d + F. Elements receive the Newmark trial velocity v_{n+1} with q_{n+1}.

Predictor: q_{n+1} = q_n + dt v_n + dt^2/2 a_n, which makes a_{n+1} = a_n and
v_{n+1} = v_n + dt a_n for any beta, gamma.
"""

from __future__ import annotations

import logging
import math

import numpy as np
from fem.integrators.base import Integrator

from fem.damping import LowRankTangent
from fem.errors import ModelError
from fem.groundmotion import effective_force

log = logging.getLogger(__name__)


class Newmark(Integrator):
    """Newmark integrator; ``beta=1/4, gamma=1/2`` is the average-acceleration method."""

    alpha = 0.0
    dynamic = True

    def __init__(self, beta: float = 0.25, gamma: float = 0.5):
        beta, gamma = float(beta), float(gamma)
        if not (math.isfinite(beta) and beta > 0):
            raise ModelError(f"Newmark: beta must be positive (the displacement form needs "
                             f"beta > 0), got {beta!r}")
        if not (math.isfinite(gamma) and gamma > 0):
            raise ModelError(f"Newmark: gamma must be positive, got {gamma!r}")
        if gamma < 0.5 or beta < 0.25 * (gamma + 0.5) ** 2 * (1 - 1e-12):
            log.warning("Newmark beta=%g, gamma=%g is not unconditionally stable", beta, gamma)
        self.beta, self.gamma = beta, gamma
        self.damping = None
        self.started = False

    def __repr__(self) -> str:
        return f"{type(self).__name__}(beta={self.beta:g}, gamma={self.gamma:g})"

    # ------------------------------------------------------------------ set-up
    def attach(self, domain, damping=None) -> None:
        self.domain = domain
        self.damping = damping
        self.mass = domain.mass_matrix()
        self.mass_data = domain.mass_data()
        if damping is not None:
            damping.attach(domain)
        self.started = False

    def external(self, time: float) -> np.ndarray:
        """Nodal loads plus the effective earthquake force at `time` (reduced)."""
        d = self.domain
        return d.external_force(time) + effective_force(d, time)

    def _damping_force(self, v: np.ndarray) -> np.ndarray:
        return self.damping.force(v) if self.damping is not None else np.zeros_like(v)

    def start(self, solve_acceleration: bool = True) -> None:
        """Before the first step: the forces of the committed state and, with
        `solve_acceleration`, the acceleration that satisfies equilibrium at the DOFs with
        mass (M a = P - f_d - F; DOFs without mass keep a = 0)."""
        d = self.domain
        c = d.committed
        d.set_trial(c.q, c.qd, c.qdd, c.time)
        p = self.external(c.time)
        g = self._damping_force(c.qd) + d.resisting_force()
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
            c.qdd[:] = a
            d.set_trial(c.q, c.qd, a, c.time)
        self._p = self._p_n = p
        self._g_n = g
        self.started = True

    # ------------------------------------------------------------------ step
    def new_step(self, dt: float) -> None:
        if not self.started:
            self.start()
        dt = float(dt)
        if not dt > 0:
            raise ModelError(f"{type(self).__name__}: time step must be positive, got {dt!r}")
        d = self.domain
        c = d.committed
        self.dt = dt
        self.c_c = self.gamma / (self.beta * dt)
        self.c_m = 1.0 / (self.beta * dt * dt)
        self._p = self.external(c.time + dt)
        q = c.q + dt * c.qd + 0.5 * dt * dt * c.qdd
        d.set_trial(q, c.qd + dt * c.qdd, c.qdd.copy(), c.time + dt, c_v=self.c_c)

    def update(self, dq: np.ndarray) -> None:
        d = self.domain
        tr = d.trial
        d.set_trial(tr.q + dq, tr.qd + self.c_c * dq, tr.qdd + self.c_m * dq)

    def _forces(self):
        """Damping plus element force at the trial state."""
        d = self.domain
        return self._damping_force(d.trial.qd) + d.resisting_force()

    def form_unbalance(self) -> np.ndarray:
        d = self.domain
        alpha = self.alpha
        inertia = self.mass @ d.trial.qdd
        if alpha == 0.0:
            return self._p - inertia - self._forces()
        return ((1 + alpha) * (self._p - self._forces()) - alpha * (self._p_n - self._g_n)
                - inertia)

    def form_tangent(self, kind: str = "tangent"):
        """K_eff = c_m M + (1 + alpha)(K + c_c (C + C_T)); `kind` "initial" takes the elements'
        initial stiffness (and no C_T), for initial-tangent Newton."""
        d = self.domain
        k = d.stiffness_data(kind)
        c = self.damping.data if self.damping is not None else None
        if kind == "tangent":
            c_t = d.element_damping_data()
            if c_t is not None:
                c = c_t if c is None else c + c_t
        scale = 1.0 + self.alpha
        data = self.c_m * self.mass_data + scale * k
        if c is not None:
            data = data + scale * self.c_c * c
        mat = d.matrix(data)
        low_rank = getattr(self.damping, "low_rank", None)
        if low_rank is not None:
            return LowRankTangent(mat, low_rank[0], scale * self.c_c * low_rank[1])
        return mat

    # ------------------------------------------------------------------ commit
    def step_forces(self) -> dict:
        """Converged forces of the trial state (reduced), for energy bookkeeping."""
        d = self.domain
        return {"external": self._p, "damping": self._damping_force(d.trial.qd),
                "internal": d.resisting_force()}

    def commit(self) -> None:
        d = self.domain
        if self.alpha != 0.0:
            self._p_n, self._g_n = self._p, self._forces()
        d.commit()
        if self.damping is not None:
            self.damping.commit()

    def revert(self) -> None:
        self.domain.revert()
