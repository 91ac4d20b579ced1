"""Load control with imposed displacements: displacement histories prescribed at DOFs.

(Not OpenSees's ``DisplacementControl``, which solves for the load factor that gives one DOF a
displacement: that is `fem.integrators.displacement_control.DisplacementControl`.)

The histories are the model's imposed displacements (``model.pattern(name, series).impose(
node, ux=1.0)``: value x series(t)); the pseudo-time t advances by `increment` per step (or by
the step size a `fem.transient.TransientAnalysis` gives) and is the time in seconds of a slow
cyclic test. Imposed DOFs get their series' derivative as velocity (from the domain). The free
DOFs are in static equilibrium; their velocity is

* ``velocity="none"``: the committed one (zero in a purely static analysis);
* ``velocity="backward_euler"``: (q - q_n) / dt, so that rate-dependent elements (velocity-
  dependent friction) between free nodes see the rate of the test; the tangent then includes
  the elements' dF/dv / dt, consistently.

In both cases the predictor extrapolates the rate of the last step, q_n + dt (q_n - q_{n-1}) /
dt_{n-1}: in a cyclic test the free DOFs keep moving as they did, whereas q_n would put the
whole imposed increment into the elements next to the driven node (with stiff sticking links
beside soft sliding ones, Newton then takes ~2x the iterations).
"""

from __future__ import annotations

import numpy as np
from fem.integrators.load_control import LoadControl

from fem.errors import ModelError

VELOCITIES = ("none", "backward_euler")


class ImposedDisplacementControl(LoadControl):
    def __init__(self, increment: float = 0.01, velocity: str = "none"):
        super().__init__(increment)
        if velocity not in VELOCITIES:
            raise ModelError(f"ImposedDisplacementControl: velocity must be one of "
                             f"{', '.join(VELOCITIES)}, got {velocity!r}")
        self.velocity = velocity

    def attach(self, domain) -> None:
        if not domain.imposed:
            raise ModelError("ImposedDisplacementControl: the model imposes no displacement; "
                             "declare one with model.pattern(name, series).impose(node, ux=...)")
        super().attach(domain)
        self._rate = np.zeros(domain.nfree)  # (q_n - q_{n-1}) / dt_{n-1} of the free DOFs

    def new_step(self, dt: float | None = None) -> None:
        d = self.domain
        c = d.committed
        self.dt = self.increment if dt is None else float(dt)
        if not self.dt > 0:
            raise ModelError(f"ImposedDisplacementControl: step must be positive, got "
                             f"{self.dt!r}")
        qd = self._rate if self.velocity == "backward_euler" else c.qd
        c_v = 1.0 / self.dt if self.velocity == "backward_euler" else 0.0
        d.set_trial(c.q + self.dt * self._rate, qd, time=c.time + self.dt, c_v=c_v)

    def update(self, dq) -> None:
        d = self.domain
        q = d.trial.q + dq
        if self.velocity == "backward_euler":
            d.set_trial(q, (q - d.committed.q) / self.dt)
        else:
            d.set_trial(q)

    def commit(self) -> None:
        d = self.domain
        self._rate = (d.trial.q - d.committed.q) / self.dt
        super().commit()

    def form_tangent(self, kind: str = "tangent"):
        d = self.domain
        rate = self.velocity == "backward_euler" and kind == "tangent"
        data = d.add_tangent_data(d.linear_stiffness_data().copy(), kind, 1.0,
                                  1.0 / self.dt if rate else None)
        return d.matrix(data)
