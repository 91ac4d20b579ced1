"""Solution algorithms: Newton-Raphson on the integrator's effective tangent.

An algorithm drives an integrator through its hooks only (`form_tangent`, `form_unbalance`,
`update`), so the same Newton serves static load control, displacement control and transient
integrators alike.
"""

from __future__ import annotations

import numpy as np

from fem.convergence import ConvergenceTest, NormDispIncr
from fem.errors import ConvergenceError


class Newton:
    """Full Newton-Raphson: a new tangent every iteration (``modified=True``: the tangent of
    the first iteration of the step is kept, and its factorization reused)."""

    def __init__(self, test: ConvergenceTest | None = None, modified: bool = False):
        self.test = test or NormDispIncr(1e-8, 25)
        self.modified = modified
        self.iterations = 0

    def solve(self, integrator, solver) -> int:
        """Iterate until the test converges; returns the iterations used."""
        test = self.test
        test.start()
        r = integrator.form_unbalance()
        k = None
        for it in range(1, test.max_iter + 1):
            if k is None or not self.modified:
                k = integrator.form_tangent()
            dq = solver.solve(k, r)
            integrator.update(dq)
            r_new = integrator.form_unbalance()
            if not np.all(np.isfinite(r_new)):
                raise ConvergenceError(f"Newton: unbalance not finite at iteration {it}",
                                       iterations=it, norms=test.norms)
            if test.check(dq, r, r_new):
                self.iterations = it
                return it
            r = r_new
        self.iterations = test.max_iter
        raise ConvergenceError(f"Newton did not converge in {test.max_iter} iterations; "
                               f"{test.describe()}", iterations=test.max_iter, norms=test.norms)
