"""Analysis drivers: new step (predictor) -> solve (algorithm) -> commit -> record.

A recorder is any object with ``record(domain)``; it is called after every committed step, when
``domain.step_info`` holds that step's ``step``, ``time``, ``dt`` and ``iterations``. When a
step fails the domain is reverted to the last converged step, which recorders have already
seen, and `AnalysisError` says where (step, time) and why. ``progress``, if given, is called
with the fraction of the analysis done after every step.
"""

from __future__ import annotations

from fem.algorithms import Newton, physical_text
from fem.errors import AnalysisError, ConvergenceError, ElementError, SingularMatrixError
from fem.integrators.load_control import LoadControl
from fem.linsolve import LinearSolver


class StaticAnalysis:
    """Static analysis of `model` with `integrator` (default load control, 10 steps to 1.0)."""

    def __init__(self, model, integrator=None, algorithm=None, solver=None, recorders=()):
        self.model = model
        self.domain = model.domain()
        self.integrator = integrator or LoadControl(0.1)
        self.algorithm = algorithm or Newton()
        self.solver = solver or LinearSolver(self.domain.label)
        self.recorders = list(recorders)
        self.integrator.attach(self.domain)
        self.integrator.set_solver(self.solver)
        self.iterations: list[int] = []

    def analyze(self, steps: int = 10, progress=None) -> int:
        """Run `steps` steps; returns the number run. Raises `AnalysisError` on failure."""
        self.model.require_current(self.domain, "StaticAnalysis")
        steps = int(steps)
        for step in range(1, steps + 1):
            self.integrator.new_step(None)
            try:
                its = self.algorithm.solve(self.integrator, self.solver)
            except (ConvergenceError, ElementError, SingularMatrixError) as exc:
                t = self.domain.trial.time
                self.integrator.revert()
                raise AnalysisError(f"static step {step} (pseudo-time {t:g}) failed"
                                    f"{physical_text(self.domain)}: {exc}",
                                    time=t, step=step) from exc
            self.integrator.commit()
            self.iterations.append(its)
            d = self.domain
            d.step_info = {"step": step, "time": d.committed.time, "dt": None, "iterations": its}
            for r in self.recorders:
                r.record(d)
            if progress is not None:
                progress(step / steps)
        return int(steps)
