"""The transient analysis driver, with automatic sub-stepping, and gravity-then-dynamic.

Each step of size dt: new step (predictor) -> Newton -> commit -> energy -> record. When Newton
fails (no convergence, an element that cannot compute its state, a singular matrix) the step is
retried from the committed state with the fallback algorithms (by default Newton with a line
search, then initial-tangent Newton); when they fail too the step is bisected, down to
dt / 2**max_bisections. Sub-steps are committed one by one; after `grow_after` successful
sub-steps the sub-step size doubles again, until it is back to dt. Recorders see the steps of
the regular grid t0 + k dt only, with ``domain.step_info`` = {"step", "time", "dt",
"iterations" (Newton iterations of the converged solves, all sub-steps), "substeps",
"retries" (failed attempts), "min_substep", "energy" (the running energy terms, or None)}.

A step that still fails raises `fem.errors.AnalysisError` naming the time, the step and
sub-step sizes and the last norms; the domain stays at the last converged (sub-)step, and every
step recorded before is kept. Ctrl-C (KeyboardInterrupt) also leaves the domain at its last
committed state.

The same driver accepts the static integrators (`fem.integrators.load_control.LoadControl`,
`fem.integrators.imposed_displacement.ImposedDisplacementControl`), whose pseudo-time then
advances by dt, so a slow cyclic test gets sub-stepping too; damping and energy apply to
dynamic integrators.
"""

from __future__ import annotations

import contextlib
import logging
import math

from fem import interface_newton
from fem.algorithms import Newton, physical_text
from fem.analysis import StaticAnalysis
from fem.condensation import CondensingSolver, default_solver, one_blas_thread
from fem.convergence import with_max_iter
from fem.damping import LowRankSolver
from fem.energy import EnergyBalance, records_energy
from fem.errors import (
    AnalysisError,
    ConvergenceError,
    ElementError,
    ModelError,
    SingularMatrixError,
)
from fem.integrators.load_control import LoadControl
from fem.integrators.newmark import Newmark
from fem.linsolve import LinearSolver
from fem.loads import Constant

log = logging.getLogger(__name__)

STEP_FAILURES = (ConvergenceError, ElementError, SingularMatrixError)


class _SubstepFailed(Exception):
    def __init__(self, cause, attempts, norms):
        super().__init__(str(cause))
        self.cause, self.attempts, self.norms = cause, attempts, norms


def default_fallbacks(algorithm) -> list:
    """Newton with a line search (plain Newton when `algorithm` already has one), then
    initial-tangent Newton (4x the iterations)."""
    test = algorithm.test
    line_search = not getattr(algorithm, "line_search", None)
    return [Newton(with_max_iter(test, test.max_iter), line_search=line_search),
            Newton(with_max_iter(test, 4 * test.max_iter), tangent="initial")]


class TransientAnalysis:
    """Response-history analysis of `model`.

    Parameters: `integrator` (default average-acceleration `Newmark`), `algorithm` (default
    `Newton`), `solver` (default `LinearSolver`), `recorders` (objects with ``record(domain)``),
    `damping` (`fem.damping.Rayleigh` or `ModalDamping`), `fallbacks` (algorithms tried in order
    when `algorithm` fails; None = `default_fallbacks`, ``()`` = none), `max_bisections`
    (depth of step halving), `grow_after` (sub-steps before the size doubles back), `energy`
    (keep an `EnergyBalance` in `self.energy` and in ``step_info["energy"]``; None: when the
    model records the energy terms, `fem.energy.record_energy`), `initial_acceleration` (solve
    M a0 = P - F at the start; else the committed acceleration is kept).
    """

    def __init__(self, model, integrator=None, algorithm=None, solver=None, recorders=(),
                 damping=None, *, fallbacks=None, max_bisections: int = 8, grow_after: int = 4,
                 energy: bool | None = None, initial_acceleration: bool = True):
        self.model = model
        self.domain = model.domain()
        self.integrator = integrator if integrator is not None else Newmark()
        self.dynamic = bool(getattr(self.integrator, "dynamic", False))
        if damping is not None and not self.dynamic:
            raise ModelError(f"damping needs a dynamic integrator, not "
                             f"{type(self.integrator).__name__}")
        self.algorithm = algorithm or Newton()
        self.fallbacks = default_fallbacks(self.algorithm) if fallbacks is None \
            else list(fallbacks)
        # passes plain matrices through; solves the low-rank modal-damping term exactly. By
        # default the linear part is condensed onto the bearings' DOFs where that applies
        # (fem.condensation; `solver.base.settings()` says which path and why)
        self.solver = LowRankSolver(solver or (default_solver(self.domain) if self.dynamic
                                               else LinearSolver(self.domain.label)))
        self.recorders = list(recorders)
        self.damping = damping
        self.max_bisections, self.grow_after = int(max_bisections), int(grow_after)
        if self.max_bisections < 0 or self.grow_after < 1:
            raise ModelError("TransientAnalysis: max_bisections must be >= 0 and grow_after "
                             ">= 1")
        if self.dynamic:
            self.integrator.attach(self.domain, damping)
        else:
            self.integrator.attach(self.domain)
        self.integrator.set_solver(self.solver)
        # which path Newton's iterations take (the results file and `fem info` say it)
        self.newton_path = interface_newton.describe(self.algorithm, self.integrator,
                                                     self.solver) \
            if isinstance(self.algorithm, Newton) else None
        if energy is None:
            energy = records_energy(model)
        elif not energy and records_energy(model):
            raise ModelError("TransientAnalysis: the model records the energy terms "
                             "(fem.energy.record_energy) but energy=False")
        self.energy = EnergyBalance() if (energy and self.dynamic) else None
        self.initial_acceleration = initial_acceleration
        self.step = 0
        self.iterations: list[int] = []
        self.substeps: list[int] = []
        self._level = 0
        self._successes = 0
        self._started = False
        self._warned_records: set[str] = set()

    # ------------------------------------------------------------------ running
    def _start(self) -> None:
        d = self.domain
        if self.dynamic:
            d.excitation_active = True
            self.integrator.start(solve_acceleration=self.initial_acceleration)
            if self.energy is not None:
                self.energy.start(d, self.integrator.step_forces())
        self._started = True

    def analyze(self, duration: float | None = None, dt: float | None = None, *,
                steps: int | None = None, progress=None) -> int:
        """Run `steps` steps of `dt`, or as many as cover `duration`; returns the number run.

        Continues from the current state (and step count) when called again.
        """
        if dt is None or not (math.isfinite(float(dt)) and float(dt) > 0):
            raise ModelError(f"TransientAnalysis.analyze: dt must be positive, got {dt!r}")
        dt = float(dt)
        if (duration is None) == (steps is None):
            raise ModelError("TransientAnalysis.analyze: give either duration or steps")
        n = int(steps) if steps is not None else int(math.ceil(float(duration) / dt - 1e-9))
        if n < 0:
            raise ModelError(f"TransientAnalysis.analyze: negative number of steps {n}")
        self.model.require_current(self.domain, "TransientAnalysis")
        self._check_record_step(dt)
        if not self._started:
            self._start()
        t0 = self.domain.committed.time
        with one_blas_thread() if isinstance(self.solver.base, CondensingSolver) else \
                contextlib.nullcontext():
            for k in range(1, n + 1):
                self._advance(dt, t0 + k * dt)
                if progress is not None:
                    progress(k / n)
        return n

    def _check_record_step(self, dt: float) -> None:
        """Warn (once per analysis and record) when `dt` exceeds a ground motion's own time
        step: the analysis then steps over samples of the record."""
        for exc in self.model.excitations if self.dynamic else ():
            series = getattr(exc.series, "series", exc.series)  # through a scaling wrapper
            step = getattr(series, "dt", None)
            name = getattr(series, "name", "") or "the ground motion"
            if step is not None and dt > step * (1 + 1e-9) and name not in self._warned_records:
                self._warned_records.add(name)
                log.warning("time step dt = %g s exceeds the time step %g s of record %s: the "
                            "analysis steps over its samples (use dt <= %g s)", dt, step, name,
                            step)

    def _attempt(self, h: float) -> tuple[int, int]:
        """One sub-step of size h with the algorithm and its fallbacks: (iterations, failed
        attempts). Raises `_SubstepFailed` after the last fallback (domain reverted)."""
        integ = self.integrator
        attempts, cause = 0, None
        for algorithm in [self.algorithm, *self.fallbacks]:
            try:
                step = getattr(algorithm, "step", None)
                if step is not None:
                    return step(integ, self.solver, h), attempts
                integ.new_step(h)
                return algorithm.solve(integ, self.solver), attempts
            except STEP_FAILURES as exc:
                attempts, cause = attempts + 1, exc
                integ.revert()
                log.debug("t=%g h=%g: %s failed: %s", self.domain.committed.time, h,
                          getattr(algorithm, "name", algorithm), exc)
            except BaseException:
                integ.revert()
                raise
        norms = list(algorithm.test.norms) if hasattr(algorithm, "test") else []
        raise _SubstepFailed(cause, attempts, norms)

    def _advance(self, dt: float, t_end: float) -> None:
        d, depth = self.domain, self.max_bisections
        ticks = 2**depth
        done = iterations = substeps = retries = 0
        min_h = dt
        while done < ticks:
            size = min(2 ** (depth - self._level), ticks - done)
            h = size / ticks * dt
            try:
                its, failed = self._attempt(h)
            except _SubstepFailed as fail:
                retries += fail.attempts
                if self._level >= depth:
                    self._fail(fail, dt, h)
                self._level += 1
                self._successes = 0
                continue
            retries += failed
            # the forces of this step's equilibrium, before commit updates a committed-tangent C
            forces = self.integrator.step_forces() if self.energy is not None else None
            self.integrator.commit()
            done += size
            if done == ticks:
                d.snap_time(t_end)  # the regular grid, free of round-off drift
            if forces is not None:
                self.energy.add(d, forces)
            iterations += its
            substeps += 1
            min_h = min(min_h, h)
            self._successes += 1
            if self._level > 0 and self._successes >= self.grow_after:
                self._level -= 1
                self._successes = 0
        self.step += 1
        self.iterations.append(iterations)
        self.substeps.append(substeps)
        energy = None
        if self.energy is not None:
            self.energy.record(t_end)
            energy = dict(self.energy.current, residual=self.energy.residual)
        d.step_info = {"step": self.step, "time": d.committed.time, "dt": dt,
                       "iterations": iterations, "substeps": substeps, "retries": retries,
                       "min_substep": min_h, "energy": energy}
        for r in self.recorders:
            r.record(d)

    def _fail(self, fail: _SubstepFailed, dt: float, h: float):
        c = self.domain.committed
        last = ", ".join(f"{x:.3e}" for x in fail.norms[-3:]) or "none"
        msg = (f"transient analysis failed at t = {c.time:.6g} s: could not advance to "
               f"t = {c.time + h:.6g} s (step {self.step + 1}, dt = {dt:g} s, smallest sub-step "
               f"{h:.3g} s after {self.max_bisections} bisections){physical_text(self.domain)}; "
               f"last norms [{last}]; {fail.cause}")
        raise AnalysisError(msg, time=c.time, step=self.step + 1) from fail.cause


# ---------------------------------------------------------------------- gravity first
def hold_loads(model, patterns=None, time: float | None = None) -> None:
    """Freeze load patterns at their factor at `time` (default: the committed time), like
    OpenSees's ``loadConst``: each pattern's series becomes a `Constant`. Does not rebuild the
    domain. `patterns`: names (default all)."""
    d = model.domain()
    t = d.committed.time if time is None else float(time)
    for name in patterns if patterns is not None else list(model.patterns):
        pattern = model.patterns[name]
        pattern.series = Constant(float(pattern.series(t)))


def static_gravity(model, steps: int = 10, *, patterns=None, pseudo_time: float = 1.0,
                   algorithm=None, recorders=(), progress=None) -> StaticAnalysis:
    """Static gravity analysis: load control from pseudo-time 0 to `pseudo_time` in `steps`
    steps (the gravity patterns' series should reach their full value there, e.g. `Linear` or
    `Ramp(1.0)`), then the gravity loads are held constant (`hold_loads`) and the time is reset
    to zero, so a dynamic analysis starts from this state.

    `patterns`: names of the gravity patterns (default: every pattern); the others are off
    during the static stage and evaluated as declared afterwards.
    """
    names = list(model.patterns) if patterns is None else list(patterns)
    unknown = [n for n in names if n not in model.patterns]
    if unknown:
        raise ModelError(f"static gravity: no load pattern {unknown[0]!r} (patterns: "
                         f"{', '.join(map(str, model.patterns)) or 'none'})")
    others = {n: p.series for n, p in model.patterns.items() if n not in names}
    for n in others:
        model.patterns[n].series = Constant(0.0)
    try:
        analysis = StaticAnalysis(model, LoadControl(pseudo_time / int(steps)), algorithm,
                                  recorders=recorders)
        analysis.analyze(int(steps), progress=progress)
        hold_loads(model, names)
    finally:
        for n, series in others.items():
            model.patterns[n].series = series
    model.domain().reset_time(0.0)
    return analysis


def gravity_then_dynamic(model, duration: float, dt: float, *, gravity_steps: int = 10,
                         gravity_patterns=None, progress=None, **transient) -> TransientAnalysis:
    """`static_gravity`, then a `TransientAnalysis` (keywords `transient`) of `duration` from
    that state with time starting at zero; returns the analysis (its `energy`, `iterations`)."""
    static_gravity(model, gravity_steps, patterns=gravity_patterns)
    analysis = TransientAnalysis(model, **transient)
    analysis.analyze(duration, dt, progress=progress)
    return analysis
