"""HHT-alpha (Hilber, Hughes & Taylor 1977): Newmark with averaged force terms.

alpha in [-1/3, 0] (Hughes's sign convention; OpenSees's ``HHT`` takes 1 + alpha), with
beta = (1 - alpha)^2 / 4 and gamma = 1/2 - alpha: second-order accurate, unconditionally stable
for linear systems, with numerical dissipation growing with frequency; spectral radius at
infinite frequency rho_inf = (1 + alpha) / (1 - alpha) (alpha = 0: average acceleration). The
equations, tangent and predictor are those of `fem.integrators.newmark.Newmark`.
"""

from __future__ import annotations

import math

from fem.integrators.newmark import Newmark

from fem.errors import ModelError


class HHT(Newmark):
    def __init__(self, alpha: float = -0.05):
        alpha = float(alpha)
        if not (math.isfinite(alpha) and -1.0 / 3.0 - 1e-12 <= alpha <= 0.0):
            raise ModelError(f"HHT: alpha must be in [-1/3, 0], got {alpha!r}")
        super().__init__(beta=0.25 * (1.0 - alpha) ** 2, gamma=0.5 - alpha)
        self.alpha = alpha

    def __repr__(self) -> str:
        return f"HHT(alpha={self.alpha:g})"
