"""Static load control: the pseudo-time (load factor) advances by a fixed increment per step.

Loads are pattern reference values x series(t); with a `fem.loads.Linear` series the load
factor equals t. Imposed displacements in the patterns follow the same t, so load control also
drives displacement-controlled tests (see also `fem.integrators.imposed_displacement`).
"""

from __future__ import annotations

from fem.integrators.base import StaticIntegrator


class LoadControl(StaticIntegrator):
    dynamic = False

    def __init__(self, increment: float = 0.1):
        if not increment > 0:
            raise ValueError(f"LoadControl increment must be positive, got {increment!r}")
        self.increment = float(increment)

    def new_step(self, dt: float | None = None) -> None:
        d = self.domain
        c = d.committed
        d.set_trial(c.q, time=c.time + (self.increment if dt is None else dt))

