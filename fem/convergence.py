"""Convergence tests of an iterative solution (OpenSees ``test`` objects).

A test is given, at every iteration, the increment ``dq`` just applied, the unbalance before it
(``r_before``, the right-hand side that produced ``dq``) and after it (``r_after``). It records
its norm in `norms` and says whether the iteration has converged. Tolerances are absolute, in
model units (length for displacements, force for unbalance, force x length for energy); the
``Relative*`` variants divide by the first iteration's value and are dimensionless.
"""

from __future__ import annotations

import copy
import math

import numpy as np


class ConvergenceTest:
    name = "?"

    def __init__(self, tol: float, max_iter: int = 25):
        if not tol > 0:
            raise ValueError(f"{type(self).__name__}: tolerance must be positive, got {tol!r}")
        if int(max_iter) < 1:
            raise ValueError(f"{type(self).__name__}: max_iter must be >= 1, got {max_iter!r}")
        self.tol, self.max_iter = float(tol), int(max_iter)
        self.norms: list[float] = []

    def start(self) -> None:
        self.norms = []

    def norm(self, dq, r_before, r_after) -> float:
        raise NotImplementedError

    def check(self, dq: np.ndarray, r_before: np.ndarray, r_after: np.ndarray) -> bool:
        value = float(self.norm(dq, r_before, r_after))
        self.norms.append(value)
        return value <= self.tol

    def describe(self) -> str:
        last = ", ".join(f"{x:.3e}" for x in self.norms[-3:])
        return f"{self.name} norms (last 3) [{last}] vs tolerance {self.tol:.1e}"


class NormDispIncr(ConvergenceTest):
    """2-norm of the displacement increment."""

    name = "displacement increment"

    def norm(self, dq, r_before, r_after):
        return math.sqrt(dq @ dq)


class NormUnbalance(ConvergenceTest):
    """2-norm of the unbalanced force after the increment."""

    name = "unbalanced force"

    def norm(self, dq, r_before, r_after):
        return np.linalg.norm(r_after)


class EnergyIncr(ConvergenceTest):
    """Energy of the increment, |dq . r_before| / 2."""

    name = "energy increment"

    def norm(self, dq, r_before, r_after):
        return 0.5 * abs(float(np.dot(dq, r_before)))


class _Relative(ConvergenceTest):
    """A norm divided by its value at the first iteration of the solve (converged at once
    when that is zero)."""

    def start(self) -> None:
        super().start()
        self._first = None

    def check(self, dq, r_before, r_after) -> bool:
        value = float(self.norm(dq, r_before, r_after))
        if self._first is None:
            self._first = value
        relative = value / self._first if self._first > 0 else 0.0
        self.norms.append(relative)
        return relative <= self.tol


class RelativeNormDispIncr(_Relative, NormDispIncr):
    """|dq| / |dq of the first iteration|."""

    name = "relative displacement increment"


class RelativeNormUnbalance(_Relative):
    """|unbalance after the increment| / |unbalance before the first increment|."""

    name = "relative unbalanced force"

    def check(self, dq, r_before, r_after) -> bool:
        if self._first is None:
            self._first = float(np.linalg.norm(r_before))
        relative = float(np.linalg.norm(r_after)) / self._first if self._first > 0 else 0.0
        self.norms.append(relative)
        return relative <= self.tol


class RelativeEnergyIncr(_Relative, EnergyIncr):
    """Energy increment / the energy increment of the first iteration."""

    name = "relative energy increment"


def with_max_iter(test: ConvergenceTest, max_iter: int) -> ConvergenceTest:
    """A fresh copy of `test` with another iteration limit."""
    out = copy.copy(test)
    out.max_iter = int(max_iter)
    out.norms = []
    return out
