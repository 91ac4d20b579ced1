"""Integrator hooks shared by static and transient integrators.

An integrator owns how the trial state of a step is predicted and corrected and what the
effective tangent and unbalance are. Algorithms call only `form_tangent`, `form_unbalance` and
`update`; drivers call `attach`, `new_step`, `commit` and `revert`. Integrators work on the
`fem.domain.Domain` interface and never import `fem.elements`.
"""

from __future__ import annotations

import numpy as np


class Integrator:
    def attach(self, domain) -> None:
        self.domain = domain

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
