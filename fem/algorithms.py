"""Solution algorithms: Newton-Raphson on the integrator's effective tangent.

An algorithm drives an integrator through its hooks only (`form_tangent`, `form_unbalance`,
`update`), so the same Newton serves static load control, displacement control and transient
integrators alike. Variants: modified Newton (tangent of the first iteration kept), initial-
tangent Newton (``tangent="initial"``: the elements' initial stiffness in the effective
tangent, factorized once), and Newton with a line search along each increment.

A failed solve says where (`Switches`, read from the integrator's domain): the DOF with the
largest unbalance after the last iteration, and the elements whose discrete state (the
optional ``state_flags()`` hook of element groups: stick/slip, gap open/closed, uplift) kept
switching over the iterations, e.g. ``gap 17 switched open/closed 6 times``. A failed analysis
also says what physically happened (`past_physical_limits`, the optional ``physical_limits()``
hook of element groups: a restrainer overrun, an uplift).
"""

from __future__ import annotations

import math

import numpy as np

from fem import compiled_newton, interface_newton, step_formulas
from fem.convergence import ConvergenceTest, NormDispIncr
from fem.damping import LowRankSolver
from fem.errors import ConvergenceError
from fem.linsolve import LinearSolver


class LineSearch:
    """Line search on s(eta) = dq . R(q + eta dq), the directional derivative of the energy.

    After the full step (eta = 1): accepted when |s(1)| <= `tolerance` |s(0)|. Otherwise, when
    s changed sign the root is bracketed and found by regula falsi (Illinois variant); when it
    did not, the step is extrapolated by the secant through s(0) and s(1). eta stays in
    [`min_eta`, `max_eta`]; at most `max_iter` extra evaluations of the unbalance.
    """

    def __init__(self, tolerance: float = 0.8, max_iter: int = 10, min_eta: float = 0.1,
                 max_eta: float = 10.0):
        if not 0 < tolerance < 1:
            raise ValueError(f"LineSearch tolerance must be in (0, 1), got {tolerance!r}")
        self.tolerance, self.max_iter = float(tolerance), int(max_iter)
        self.min_eta, self.max_eta = float(min_eta), float(max_eta)

    def search(self, integrator, dq, r0, r1) -> tuple[float, np.ndarray]:
        """Called after the full step dq was applied, with the unbalance r0 before and r1
        after it; returns (eta now applied, unbalance there). The integrator moves the state
        (`along`)."""
        return self.along(dq, r0, r1, lambda step: integrator.update(step * dq),
                          integrator.form_unbalance)

    def along(self, dq, r0, r1, move, unbalance) -> tuple[float, np.ndarray]:
        """`search` with the state moved by ``move(step)`` (by step dq) and its unbalance
        given by ``unbalance()`` (how `fem.interface_newton` searches on the interface). The
        decisions are `fem.step_formulas`' (`search_start`, `search_trial`, `search_took`),
        which the compiled Newton step takes too; s is numpy's dot here (BLAS sums in another
        order than the compiled loop: a chaotic response, past a physical limit, follows the
        order)."""

        def dot(x, y):
            return float(np.dot(x, y))

        search, state = step_formulas.search_start(dot(dq, r0), dot(dq, r1), self.tolerance)
        r = r1
        for _ in range(self.max_iter if search else 0):
            eta = step_formulas.search_trial(state, self.min_eta, self.max_eta)
            if math.isnan(eta):
                break
            move(eta - state.eta)
            r_new = unbalance()
            verdict, new = step_formulas.search_took(state, eta, dot(dq, r_new),
                                                     self.tolerance)
            if verdict == step_formulas.NOT_FINITE:
                move(state.eta - eta)
                break
            state, r = new, r_new
            if verdict == step_formulas.ACCEPTED:
                break
        return state.eta, r


class Switches:
    """Counts, per element and flag, how often the discrete state changed over the iterations
    of one solve. Element groups opt in with ``state_flags() -> (n, k)`` bool/int array of the
    trial state and ``state_flag_names`` (k names, e.g. ``("open/closed",)``)."""

    def __init__(self, domain):
        groups = getattr(domain, "groups", ())
        self.groups = [g for g in groups if callable(getattr(g, "state_flags", None))]
        self.history = [[np.array(g.state_flags()) for g in self.groups]]

    def observe(self) -> None:
        """After an iteration: keep the flags (compared only when a solve fails)."""
        self.history.append([np.array(g.state_flags()) for g in self.groups])

    @property
    def counts(self) -> list[np.ndarray]:
        """Per group (n, k): how often each flag changed from one iteration to the next."""
        out = []
        for i in range(len(self.groups)):
            seq = [flags[i] for flags in self.history]
            out.append(sum((b != a for a, b in zip(seq, seq[1:], strict=False)),
                           np.zeros(seq[0].shape, np.int64)))
        return out

    def worst(self, limit: int = 5, at_least: int = 2) -> list[tuple[str, int, str, int]]:
        """(type name, tag, flag name, switches) of the most switching elements."""
        rows = []
        for g, counts in zip(self.groups, self.counts, strict=True):
            names = tuple(getattr(g, "state_flag_names", ())) or tuple(
                f"flag {k}" for k in range(counts.shape[1]))
            for e, k in zip(*np.nonzero(counts >= at_least), strict=True):
                rows.append((g.type_name, int(g.tags[e]), names[k], int(counts[e, k])))
        return sorted(rows, key=lambda row: -row[3])[:limit]


def where_it_failed(domain, r: np.ndarray, switches: Switches) -> tuple[str, str | None, list]:
    """The message tail, the label of the DOF with the largest unbalance and the switching
    elements of a failed solve."""
    parts, dof = [], None
    if domain is not None and len(r) and np.any(np.isfinite(r)):
        i = int(np.nanargmax(np.abs(np.where(np.isfinite(r), r, 0.0))))
        dof = domain.label(i)
        parts.append(f"largest unbalance {r[i]:.3e} at {dof}")
    worst = switches.worst()
    if worst:
        parts.append(", ".join(f"{t} {tag} switched {flag} {n} times"
                               for t, tag, flag, n in worst))
    return ("; " + "; ".join(parts)) if parts else "", dof, worst


def physical_text(domain) -> str:
    """`past_physical_limits` as a clause of a failed analysis's message ('' when none)."""
    found = past_physical_limits(domain)
    return (f", after the model passed a physical limit: {found}; the response from there on "
            "is not physical") if found else ""


def past_physical_limits(domain, limit: int = 5) -> str:
    """What the elements of `domain` report past a physical limit in its last converged state
    (the optional ``physical_limits() -> list[str]`` hook of element groups, e.g. a gap pressed
    into its restrainer by more than its gap, an fp_link lifted off), joined by "; "; '' when
    nothing is, or when that state cannot be evaluated. Re-evaluates the elements at the trial
    state, so call it after the failed step was reverted."""
    groups = [g for g in getattr(domain, "groups", ())
              if callable(getattr(g, "physical_limits", None))]
    if not groups:
        return ""
    try:
        domain.resisting_force()  # the elements' state arrays at the (reverted) trial state
        found = [text for g in groups for text in g.physical_limits(limit)]
    except Exception:  # a diagnosis must not hide the failure it explains
        return ""
    return "; ".join(found)


class Newton:
    """Newton-Raphson: a new tangent every iteration.

    ``modified=True``: the tangent of the first iteration is kept (and its factorization
    reused). ``tangent="initial"``: the integrator's effective tangent built from the elements'
    initial stiffness (initial-tangent Newton, robust where the tangent misleads). `line_search`
    (True or a `LineSearch`) scales each increment. `compiled`: let `step` run a step as one
    compiled call where the model allows it (`fem.compiled_newton`; the same iterations, to
    round-off); False: always the Python iterations on the integrator's hooks. `interface`:
    let `step` iterate on the nonlinear elements' DOFs only where the solver condenses the
    linear part (`fem.interface_newton`; the same iterations, to round-off).
    """

    def __init__(self, test: ConvergenceTest | None = None, modified: bool = False,
                 tangent: str = "tangent", line_search: LineSearch | bool | None = None,
                 compiled: bool = True, interface: bool = True):
        if tangent not in ("tangent", "initial"):
            raise ValueError(f"Newton tangent must be 'tangent' or 'initial', got {tangent!r}")
        self.test = test or NormDispIncr(1e-8, 25)
        self.modified = modified
        self.tangent = tangent
        self.line_search = LineSearch() if line_search is True else (line_search or None)
        self.compiled = compiled
        self.interface = interface
        self._compile_check = None  # (integrator, solver, ...) -> whether `step` compiles
        self._interface_check = None  # (integrator, solver, ...) -> the InterfaceNewton or None
        self.iterations = 0  # of the last solve
        self.iterations_total = 0  # of every solve, failed ones included (benchmarks)
        self.failures = 0  # solves that raised (non-convergence, element or solver error)

    @property
    def name(self) -> str:
        base = {("tangent", False): "Newton", ("tangent", True): "modified Newton"}.get(
            (self.tangent, self.modified), "initial-tangent Newton")
        return base + (" with line search" if self.line_search else "")

    def _tangent(self, integrator):
        if self.tangent == "initial":
            return integrator.form_tangent("initial")
        return integrator.form_tangent()

    def step(self, integrator, solver, dt: float) -> int:
        """The integrator's new step of `dt`, then `solve`: as one compiled call when this
        Newton, the integrator, the solver and the model allow (`fem.compiled_newton`), else
        (and to report a step the compiled loop could not finish) on the Python hooks."""
        if self._compilable(integrator, solver):
            integrator.new_step(dt, predict=False)
            its = compiled_newton.run_step(self, integrator, integrator.compiled_terms())
            if its is not None:
                self.iterations = its
                self.iterations_total += its
                return its
            integrator.revert()
        system = self._on_interface(integrator, solver)
        if system is not None:
            its = system.step(self, integrator, dt)
            if its is not None:
                return its
            integrator.revert()
        integrator.new_step(dt)
        return self.solve(integrator, solver)

    def _on_interface(self, integrator, solver):
        """The `fem.interface_newton.InterfaceNewton` that runs this Newton's steps, or None
        (`fem.interface_newton.why_not`)."""
        key = (integrator, solver, self.test, self.line_search, self.interface, self.modified,
               self.tangent)
        last = self._interface_check
        if last is None or not all(a is b for a, b in zip(last[0], key, strict=True)):
            system = None
            if self.interface_reason(integrator, solver) is None:
                system = interface_newton.for_solver(integrator.domain,
                                                     getattr(solver, "base", solver))
            self._interface_check = last = (key, system)
        return last[1]

    def _compilable(self, integrator, solver) -> bool:
        key = (integrator, solver, self.test, self.line_search, self.compiled, self.modified,
               self.tangent)
        last = self._compile_check
        if last is None or len(last[0]) != len(key) or not all(
                a is b for a, b in zip(last[0], key, strict=True)):
            self._compile_check = last = (key, self._qualifies(integrator, solver))
        return last[1]

    def _qualifies(self, integrator, solver) -> bool:
        search = self.line_search
        return (self.compiled and not self.modified and self.tangent == "tangent"
                and self.test.compiled_norm() is not None
                and (search is None or type(search) is LineSearch)
                and type(solver) is LowRankSolver and type(solver.base) is LinearSolver
                and getattr(integrator, "compiles", lambda: False)()
                and compiled_newton.DenseSystem.for_domain(integrator.domain) is not None)

    def interface_reason(self, integrator, solver) -> str | None:
        """Why `step` does not iterate on the interface (`fem.interface_newton`); None when
        it does."""
        search = self.line_search
        if not self.interface:
            return "switched off (Newton interface=False)"
        if self.modified or self.tangent != "tangent":
            return f"{self.name}: the interface path runs plain Newton"
        if search is not None and type(search) is not LineSearch:
            return f"a line search of its own ({type(search).__name__})"
        return interface_newton.why_not(integrator, solver)

    def solve(self, integrator, solver) -> int:
        """Iterate until the test converges; returns the iterations used."""
        try:
            return self._iterate(integrator, solver)
        except Exception:
            self.failures += 1
            raise

    def _iterate(self, integrator, solver) -> int:
        test = self.test
        test.start()
        domain = getattr(integrator, "domain", None)
        switches = Switches(domain)
        r = integrator.form_unbalance()
        k = None
        for it in range(1, test.max_iter + 1):
            self.iterations = it
            self.iterations_total += 1
            if k is None or not (self.modified or self.tangent == "initial"):
                k = self._tangent(integrator)
            dq = solver.solve(k, r)
            integrator.update(dq)
            r_new = integrator.form_unbalance()
            if self.line_search is not None:
                eta, r_new = self.line_search.search(integrator, dq, r, r_new)
                dq = eta * dq
            switches.observe()
            if not math.isfinite(r_new.sum()) and not np.isfinite(r_new).all():
                self._fail(f"{self.name}: unbalance not finite at iteration {it}", it,
                           domain, r, switches)
            with np.errstate(over="ignore", invalid="ignore"):
                converged = test.check(dq, r, r_new)
            if converged:
                return it
            if not np.isfinite(test.norms[-1]):
                self._fail(f"{self.name} diverged at iteration {it} (the {test.name} norm "
                           "overflowed)", it, domain, r_new, switches)
            r = r_new
        self._fail(f"{self.name} did not converge in {test.max_iter} iterations; "
                   f"{test.describe()}", test.max_iter, domain, r, switches)

    def _fail(self, message, iterations, domain, r, switches):
        tail, dof, worst = where_it_failed(domain, r, switches)
        raise ConvergenceError(message + tail, iterations=iterations, norms=self.test.norms,
                               dof=dof, switching=worst)
