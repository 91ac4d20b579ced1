"""Generalized-alpha method (Chung & Hulbert 1993), parameterised by rho_inf.

Equations of motion as in `fem.integrators.newmark` (M a + G(q, v) = P(t), G = f_d + F the
damping and element forces, P the loads plus the effective earthquake force). The balance is
taken at intermediate points, x_{n+1-a} = (1 - a) x_{n+1} + a x_n, with the
forces averaged (the usual extension to nonlinear systems):

    M [(1 - alpha_m) a_{n+1} + alpha_m a_n] + (1 - alpha_f) G_{n+1} + alpha_f G_n
        = (1 - alpha_f) P_{n+1} + alpha_f P_n

with the Newmark relations between q, v and a (beta, gamma). For a spectral radius rho_inf in
[0, 1] at infinite frequency (Chung & Hulbert's choice):

    alpha_m = (2 rho_inf - 1) / (rho_inf + 1),   alpha_f = rho_inf / (rho_inf + 1),
    gamma = 1/2 - alpha_m + alpha_f,             beta = (1 - alpha_m + alpha_f)^2 / 4,

second-order accurate, unconditionally stable for linear systems, with the least low-frequency
dissipation for that high-frequency dissipation. rho_inf = 1 is the average-acceleration
method; alpha_m = 0, alpha_f = -alpha (given explicitly) is HHT-alpha.

Unknown q_{n+1}; an increment dq changes v by c_c dq and a by c_m dq (c_c = gamma/(beta dt),
c_m = 1/(beta dt^2)), so the consistent effective tangent is

    K_eff = (1 - alpha_m) c_m M + (1 - alpha_f) (K_T + c_c (C + C_T)).

Predictor: constant acceleration, q_{n+1} = q_n + dt v_n + dt^2/2 a_n.
"""

from __future__ import annotations

import math

import numpy as np
from fem.integrators.base import DynamicIntegrator

from fem.errors import ModelError
from fem.step_formulas import newmark_correct, newmark_predict


class GeneralizedAlpha(DynamicIntegrator):
    """Generalized-alpha with spectral radius `rho_inf` at infinite frequency (default 0.8);
    or explicit `alpha_m`, `alpha_f` (then beta, gamma follow from them as above)."""

    def __init__(self, rho_inf: float | None = 0.8, *, alpha_m: float | None = None,
                 alpha_f: float | None = None):
        if (alpha_m is None) != (alpha_f is None):
            raise ModelError("GeneralizedAlpha: give both alpha_m and alpha_f, or rho_inf")
        self.rho_inf = None if alpha_m is not None else rho_inf
        if alpha_m is None:
            rho = float(rho_inf)
            if not (math.isfinite(rho) and 0.0 <= rho <= 1.0):
                raise ModelError(f"GeneralizedAlpha: rho_inf must be in [0, 1], got {rho_inf!r}")
            alpha_m, alpha_f = (2 * rho - 1) / (rho + 1), rho / (rho + 1)
        self.alpha_m, self.alpha_f = float(alpha_m), float(alpha_f)
        # unconditional stability (linear systems): alpha_m <= alpha_f <= 1/2
        if not (self.alpha_m <= self.alpha_f + 1e-12 and self.alpha_f <= 0.5 + 1e-12):
            raise ModelError(f"GeneralizedAlpha: needs alpha_m <= alpha_f <= 1/2, got "
                             f"alpha_m={self.alpha_m:g}, alpha_f={self.alpha_f:g}")
        self.gamma = 0.5 - self.alpha_m + self.alpha_f
        self.beta = 0.25 * (1.0 - self.alpha_m + self.alpha_f) ** 2
        self.damping = None
        self.started = False

    def __repr__(self) -> str:
        return f"GeneralizedAlpha(alpha_m={self.alpha_m:g}, alpha_f={self.alpha_f:g})"

    def new_step(self, dt: float) -> None:
        if not self.started:
            self.start()
        dt = float(dt)
        if not dt > 0:
            raise ModelError(f"GeneralizedAlpha: time step must be positive, got {dt!r}")
        c = self.domain.committed
        self.c_c = self.gamma / (self.beta * dt)
        self.c_m = 1.0 / (self.beta * dt * dt)
        self._a_n = c.qdd.copy()
        self._p = self.external(c.time + dt)
        q, v, a = (np.empty_like(c.q) for _ in range(3))
        newmark_predict(c.q, c.qd, c.qdd, dt, q, v, a)
        self._set_trial(q, v, a, c.time + dt)

    def update(self, dq: np.ndarray) -> None:
        tr = self.domain.trial
        q, v, a = (np.empty_like(tr.q) for _ in range(3))
        newmark_correct(tr.q, tr.qd, tr.qdd, dq, 1.0, self.c_c, self.c_m, q, v, a)
        self._set_trial(q, v, a)

    def form_unbalance(self) -> np.ndarray:
        am, af = self.alpha_m, self.alpha_f
        a = (1 - am) * self.domain.trial.qdd + am * self._a_n
        g = sum(self.trial_forces())
        return (1 - af) * (self._p - g) + af * (self._p_n - self._g_n) - self.inertia(a)

    def form_tangent(self, kind: str = "tangent"):
        return self.effective_tangent(kind, (1 - self.alpha_m) * self.c_m, 1 - self.alpha_f,
                                      self.c_c)

    def commit(self) -> None:
        self._p_n, self._g_n = self._p, sum(self.trial_forces())
        super().commit()
