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

The predictor, corrector and unbalance are `fem.step_formulas`', which the compiled Newton step
(`fem.compiled_newton`) runs too.
"""

from __future__ import annotations

import logging
import math

import numpy as np
from fem.integrators.base import DynamicIntegrator

from fem.errors import ModelError
from fem.step_formulas import hht_unbalance, newmark_correct, newmark_predict

log = logging.getLogger(__name__)


class Newmark(DynamicIntegrator):
    """Newmark integrator; ``beta=1/4, gamma=1/2`` is the average-acceleration method."""

    alpha = 0.0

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

    # ------------------------------------------------------------------ step
    def new_step(self, dt: float, *, predict: bool = True) -> None:
        """Predictor and load of a step of `dt`. ``predict=False``: the load, coefficients and
        step context only; a compiled Newton step (`fem.compiled_newton`) predicts the trial
        state and updates the elements itself."""
        if not self.started:
            self.start()
        dt = float(dt)
        if not dt > 0:
            raise ModelError(f"{type(self).__name__}: time step must be positive, got {dt!r}")
        c = self.domain.committed
        self.dt = dt
        self.c_c = self.gamma / (self.beta * dt)
        self.c_m = 1.0 / (self.beta * dt * dt)
        self._p = self.external(c.time + dt)
        if not predict:
            self._set_trial(self.domain.trial.q, time=c.time + dt, elements=False)
            return
        q, v, a = (np.empty_like(c.q) for _ in range(3))
        newmark_predict(c.q, c.qd, c.qdd, dt, q, v, a)
        self._set_trial(q, v, a, c.time + dt)

    def compiles(self) -> bool:
        """Whether `fem.compiled_newton` may solve this integrator's steps: its equations are
        this class's (no subclass changes them) and the damping force is C v with C a matrix
        (`Rayleigh`; not the low-rank modal damping)."""
        if any(getattr(type(self), name) is not getattr(Newmark, name)
               for name in ("new_step", "update", "form_unbalance", "form_tangent", "commit")):
            return False
        d = self.damping
        return d is None or (getattr(d, "low_rank", None) is None
                             and getattr(d, "matrix", None) is not None)

    def compiled_terms(self) -> tuple:
        """(dt, c_c, c_m, alpha, P, P_n, G_n, C or None) of the step `new_step` predicted,
        for `fem.compiled_newton` (see `compiles`)."""
        matrix = self.damping.matrix if self.damping is not None else None
        return (self.dt, self.c_c, self.c_m, self.alpha, self._p, self._p_n, self._g_n, matrix)

    def update(self, dq: np.ndarray) -> None:
        tr = self.domain.trial
        q, v, a = (np.empty_like(tr.q) for _ in range(3))
        newmark_correct(tr.q, tr.qd, tr.qdd, dq, 1.0, self.c_c, self.c_m, q, v, a)
        self._set_trial(q, v, a)

    def form_unbalance(self) -> np.ndarray:
        f_d, f = self.trial_forces()
        out = np.empty_like(f)
        hht_unbalance(self._p, f_d, f, self._p_n, self._g_n,
                      self.inertia(self.domain.trial.qdd), self.alpha, out)
        return out

    def form_tangent(self, kind: str = "tangent"):
        """K_eff = c_m M + (1 + alpha)(K + c_c (C + C_T))."""
        return self.effective_tangent(kind, self.c_m, 1.0 + self.alpha, self.c_c)

    # ------------------------------------------------------------------ commit
    def commit(self) -> None:
        if self.alpha != 0.0:
            self._p_n, self._g_n = self._p, sum(self.trial_forces())
        super().commit()
