"""Convergence tests of an iterative solution (OpenSees ``test`` objects).

A test is given, at every iteration, the increment ``dq`` just applied, the unbalance before it
(``r_before``, the right-hand side that produced ``dq``) and after it (``r_after``). It records
its norm in `norms` and says whether the iteration has converged. Tolerances are absolute, in
model units (length for displacements, force for unbalance, force x length for energy); the
``Relative*`` variants divide by the first iteration's value and are dimensionless. The norms
are those of `fem.step_formulas` (`convergence_norm`), which the compiled Newton step
(`fem.compiled_newton`) computes too.
"""

from __future__ import annotations

import copy

import numpy as np

from fem import step_formulas


class ConvergenceTest:
    name = "?"
    kind: int | None = None  # the code of its norm in fem.step_formulas (None: `norm` below)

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
        if self.kind is None:
            raise NotImplementedError
        return step_formulas.convergence_norm(self.kind, dq, r_before, r_after)

    def compiled_norm(self) -> int | None:
        """The code of this test's norm (`fem.step_formulas.convergence_norm`) when the test is
        that norm against `tol` and nothing else, so a compiled Newton step may run it; None
        (a relative test, a subclass with its own norm or check) when not."""
        cls = type(self)
        if cls.norm is ConvergenceTest.norm and cls.check is ConvergenceTest.check \
                and cls.start is ConvergenceTest.start:
            return self.kind
        return None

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
    kind = step_formulas.NORM_DISP_INCR


class NormUnbalance(ConvergenceTest):
    """2-norm of the unbalanced force after the increment."""

    name = "unbalanced force"
    kind = step_formulas.NORM_UNBALANCE


class EnergyIncr(ConvergenceTest):
    """Energy of the increment, |dq . r_before| / 2."""

    name = "energy increment"
    kind = step_formulas.ENERGY_INCR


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
