"""Newton on the interface: the iterations of a step on the DOFs the nonlinear elements touch.

With the linear part condensed (`fem.condensation.CondensingSolver`: K_bb factorized once per
dt, G = K_bb^-1 K_bi and W = K_ib G formed with it), the interior rows b of the unbalance are
linear within a step, r_b(q) = r_b0 - K_bb (q_b - q_b0) - K_bi (q_i - q_i0), so a Newton
increment dq (K dq = r) scaled by the line search's eta leaves (1 - eta) r_b. With q0 the
predictor, z = K_bb^-1 r_b0 and h = K_ib z (one interior solve per step), and
c = prod(1 - eta_j) over the iterations so far (1 at the first, 0 after a full step):

    (1) dq_i = S^-1 (r_i - c h),  S = K_ii - W        (the condensed solve of r = (c r_b0, r_i))
    (2) dq_b = c z - G dq_i
    (3) r_b = c r_b0
    (4) r_i = r_i0 - (A_ii - W)(q_i - q_i0) - (1 - c) h - (1 + alpha) [f_nl(q) - f_nl(q0)]_i

A = c_m M + (1 + alpha)(K_lin + c_c C) is the linear part of the effective tangent and f_nl the
nonlinear elements' force (`fem.step_formulas`' unbalance, HHT-weighted); (4) is row i of the
unbalance, whose linear part moved by A (q - q0), with q_b - q_b0 = sum eta_j dq_b,j =
(1 - c) z - G (q_i - q_i0) (the sum telescopes) and A_ib of it (1 - c) h - W (q_i - q_i0). An
iteration thus updates and assembles the nonlinear elements only, factorizes the dense S and
forms one G dq_i; the interior state is recovered once per step:

    (5) q_b = q_b0 + (1 - c) z - G (q_i - q_i0),  v_b, a_b by the Newmark corrector.

The convergence test and the line search receive the full-length dq = (dq_b, dq_i) and
r = (c r_b0, r_i) (vectors, no matrix work), so every test and `LineSearch` decide as in
`fem.algorithms.Newton`: the same iterations, the results of the full Newton to round-off. A
step this path cannot finish (no convergence, an element failure, a pivot of S that fails) is
handed back and `Newton.step` runs it on the integrator's hooks, whose error says where.
`why_not` says when the path does not apply; `describe` what the results file records.

On an interface of at most `fem.linsolve.DENSE_LIMIT` DOFs, under plain Newton with a compiled
norm (`compiles`), the iterations run as one compiled call (`fem.compiled_newton`'s step on an
`InterfaceSystem`): without a line search c = 0 after the first increment, so the interface
rows are the root of r(q_i) = R - (A_ii - W) q_i - (1 + alpha) f_nl(q_i) with R constant in
the step, a small dense model of its own, and the interior's share of the test's norm follows
from z, G^T z and G^T G (`fem.compiled_newton.interior_norm`). A step the compiled call does
not finish runs on the Python iterations above, from the predictor.
"""

from __future__ import annotations

import weakref

import numpy as np

from fem import compiled_newton
from fem.condensation import CACHE, CondensingSolver, one_blas_thread, schur_lu
from fem.errors import ElementError
from fem.linsolve import DENSE_LIMIT
from fem.step_formulas import effective_constant, newmark_correct, newmark_predict


def why_not(integrator, solver) -> str | None:
    """Why the steps of `integrator` with `solver` (the driver's, possibly wrapped in
    `fem.damping.LowRankSolver`) cannot iterate on the interface; None when they can (the
    algorithm's own conditions: `fem.algorithms.Newton.interface_reason`)."""
    base = getattr(solver, "base", solver)
    if not isinstance(base, CondensingSolver):
        why = getattr(base, "reason", None)
        return "the linear solver does not condense" + (f" ({why})" if why else "")
    if base.reason is not None:
        return f"the condensation is off ({base.reason})"
    domain = integrator.domain
    if not getattr(integrator, "compiles", lambda: False)():
        return (f"{type(integrator).__name__}: not Newmark/HHT with Rayleigh or no damping")
    if domain.imposed_vectors:
        return "imposed displacements"
    if any(g.damping() is not None for g in domain.groups if g.linear):
        return "a linear element type with a velocity-dependent force"
    return None


def describe(newton, integrator, solver) -> str:
    """Which path Newton's iterations take, for the results file and `fem info`."""
    why = newton.interface_reason(integrator, solver)
    if why is not None:
        return f"whole system ({why})"
    base = solver.base if hasattr(solver, "base") else solver
    nonlinear = [g for g in integrator.domain.groups if not g.linear]
    how = "; its iterations compiled" if compiles(newton, nonlinear, base) else ""
    return (f"interface ({len(base.interface)} of {base.equations} DOFs; the interior "
            f"recovered once per step{how})")


def compiles(newton, nonlinear: list, solver: CondensingSolver) -> bool:
    """Whether `newton`'s iterations on the interface of `solver`, touched by the element
    groups `nonlinear`, run as one compiled call (`fem.compiled_newton.InterfaceSystem`):
    plain Newton with a compiled norm, at most `fem.linsolve.DENSE_LIMIT` DOFs, K_bb^-1 K_bi
    kept, every group with a compiled update."""
    return (newton.compiled and newton.line_search is None
            and len(solver.interface) <= DENSE_LIMIT and solver.keeps_g
            and newton.test.compiled_norm() is not None
            and all(callable(getattr(g, "compiled_update", None)) for g in nonlinear))


_systems: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_NONE = np.empty(0)


def for_solver(domain, solver: CondensingSolver) -> InterfaceNewton:
    """The `InterfaceNewton` of a condensing solver (one per solver: the algorithm and its
    fallbacks share its condensed parts)."""
    system = _systems.get(solver)
    if system is None or system.domain is not domain:
        system = _systems[solver] = InterfaceNewton(domain, solver)
    return system


class InterfaceNewton:
    """The interface system of a domain whose linear part `solver` condenses: runs Newton's
    iterations of a step on the interface (module docstring). `steps`: steps it finished,
    `compiled_steps` those of them in one compiled call."""

    def __init__(self, domain, solver: CondensingSolver):
        self.domain, self.solver = domain, solver
        self.interface, self.interior = solver.interface, solver.interior
        self.nonlinear = [g for g in domain.groups if not g.linear]
        # (coefficients, damping data, condensed part, A_ii - W in Fortran and in C order)
        self._parts: list = []
        self._block = None  # interface-block positions in K's data, their rows and columns
        self._work = None  # S, factorized in place
        self._interface_system = None  # `fem.compiled_newton.InterfaceSystem`, made on use
        self._zeros = np.zeros(len(self.interface))
        self.steps = self.compiled_steps = 0

    def _linear(self, integrator, c_m: float, s: float, c_c: float):
        """(condensed part, A_ii - W (Fortran order, C order)) for the step's coefficients, or
        None."""
        c = integrator.damping.data if integrator.damping is not None else None
        for coefficients, data, part, s0 in self._parts:
            if coefficients == (c_m, s, c_c) and data is c:
                return part, s0
        d = self.domain
        a = effective_constant(d.mass_data(), d.linear_stiffness_data(), c, c_m, s, c_c)
        k = d.matrix(a)  # the effective tangent's entries outside the interface block
        part = self.solver.condensed(k)
        if part is None:
            return None
        pos, ri, ci = self._block = self.solver.interface_block(k)
        s0 = part.minus_w.copy(order="F")
        s0[ri, ci] += a[pos]
        s0 = s0, np.ascontiguousarray(s0)
        self._parts.insert(0, ((c_m, s, c_c), c, part, s0))
        del self._parts[CACHE:]
        return part, s0

    def _force(self) -> np.ndarray:
        """f_nl of the trial state at the interface DOFs."""
        return self.domain.resisting_force(groups=self.nonlinear)[self.interface]

    def _schur(self, s0: np.ndarray, s: float, c_c: float):
        """The LU of S = A_ii - W + s (K_nl + c_c C_nl) at the trial state, or None."""
        pos, ri, ci = self._block
        data = np.zeros(self.domain.assembler.nnz)
        self.domain.add_tangent_data(data, "tangent", s, s * c_c, groups=self.nonlinear)
        k = self._work
        if k is None or k.shape != s0.shape:
            k = self._work = np.empty_like(s0, order="F")
        np.copyto(k, s0)
        k[ri, ci] += data[pos]
        return schur_lu(k)  # overwrites k: its LU is used before the next iteration

    def step(self, newton, integrator, dt: float) -> int | None:
        """Newton's iterations of a step of `dt` on the interface; the iterations, or None
        when the step must run on the integrator's hooks (the trial state is then to be
        reverted). `newton.test` records the norms."""
        d = self.domain
        integrator.new_step(dt, predict=False)
        dt, c_c, c_m, alpha = integrator.compiled_terms()[:4]
        s = 1.0 + alpha
        with one_blas_thread():
            linear = self._linear(integrator, c_m, s, c_c)
            if linear is None:
                return None
            part, (s0, s0_c) = linear
            tr, com = d.trial, d.committed
            newmark_predict(com.q, com.qd, com.qdd, dt, tr.q, tr.qd, tr.qdd)
            try:
                d.update_nonlinear()
                r = integrator.form_unbalance()
                f0 = self._force()
                r_b0 = r[self.interior]
                z = part.lu_bb.solve(part.k_bb, r_b0)

                def interior(c: float, x_i: np.ndarray) -> np.ndarray:
                    """c z - G x_i: (2) and (5)."""
                    if part.z is not None:
                        return c * z - part.z @ x_i
                    return part.lu_bb.solve(part.k_bb, c * r_b0 - part.k_bi @ x_i)

                start = r, f0, z, part.k_ib @ z, interior
                its = self._compiled(newton, (dt, c_c, c_m, alpha), part, s0_c, start)
                if its is None:
                    its = self._iterate(newton, integrator, part, s0, s, c_c, c_m, start)
                return its
            except ElementError:
                return None
            finally:
                integrator.forget_trial_forces()

    def _compiled(self, newton, coefficients, part, a0, start) -> int | None:
        """The step's iterations as one compiled call (`fem.compiled_newton.InterfaceSystem`)
        where plain Newton with a compiled norm runs on an interface of at most
        `fem.linsolve.DENSE_LIMIT` DOFs whose nonlinear groups have compiled updates and G
        is kept; None otherwise, or when the compiled loop does not finish the step (the
        trial state is then still the predictor's: `_iterate` runs it). `coefficients`: the
        integrator's dt, c_c, c_m, alpha; `a0`: A_ii - W in C order."""
        dense = self._dense(newton)
        if dense is None:
            return None
        d, b, i = self.domain, self.interior, self.interface
        r, f0, z, h, interior = start
        c_c, c_m, alpha = coefficients[1:]
        s = 1.0 + alpha
        tr, com = d.trial, d.committed
        q_i0 = tr.q[i]
        load = (r[i] - h + a0 @ q_i0 + s * f0) / s
        n = len(i)
        q, v, a = q_i0.copy(), tr.qd[i], tr.qdd[i]
        g = part.z
        its = compiled_newton.run(
            newton, dense, dense.system(a0, s, g),
            compiled_newton.Step.plain(p=load, p_n=self._zeros, g_n=self._zeros, q_n=com.q[i],
                                       v_n=com.qd[i], a_n=com.qdd[i], zz=float(z @ z),
                                       zr=float(z @ r[b]), gz=g.T @ z),
            compiled_newton.Trial.plain(q=q, v=v, a=a, f_d=np.empty(n), f=np.empty(n),
                                        u_full=_NONE, v_full=_NONE), coefficients)
        if its is None:
            d.update_nonlinear()  # the groups' trial state back at the predictor
            return None
        newton.iterations = its
        newton.iterations_total += its
        tr.q[i], tr.qd[i], tr.qdd[i] = q, v, a
        self._recover(part, z, 0.0, q - q_i0, c_c, c_m, interior)
        self.steps += 1
        self.compiled_steps += 1
        return its

    def _dense(self, newton):
        """The `InterfaceSystem` when this step may run compiled (`_compiled`), else None."""
        if not compiles(newton, self.nonlinear, self.solver):
            return None
        if self._interface_system is None:
            self._interface_system = compiled_newton.InterfaceSystem(
                self.domain, self.nonlinear, self.interface)
        return self._interface_system

    def _iterate(self, newton, integrator, part, s0, s, c_c, c_m, start) -> int | None:
        d, b, i = self.domain, self.interior, self.interface
        tr = d.trial
        q_i0 = tr.q[i]
        r, f0, z, h, interior = start
        r_b0, r_i0 = r[b], r[i]

        now = [1.0, 0.0]  # c before this iteration's increment, the eta taken of it

        def move(step: float) -> None:
            """The corrector by step dq_i on the interface."""
            now[1] += step
            q, v, a = tr.q[i], tr.qd[i], tr.qdd[i]
            newmark_correct(q, v, a, dq_i, step, c_c, c_m, q, v, a)
            tr.q[i], tr.qd[i], tr.qdd[i] = q, v, a
            d.update_nonlinear()

        def unbalance() -> np.ndarray:
            """(3), (4) as a full-length vector."""
            c = now[0] * (1.0 - now[1])
            out = np.empty(d.nfree)
            out[b] = c * r_b0
            out[i] = r_i0 - s0 @ (tr.q[i] - q_i0) - (1.0 - c) * h - s * (self._force() - f0)
            return out

        test, search = newton.test, newton.line_search
        test.start()
        c = 1.0
        for it in range(1, test.max_iter + 1):
            newton.iterations = it
            newton.iterations_total += 1
            lu = self._schur(s0, s, c_c)
            if lu is None:
                return None
            dq_i = lu.solve(r[i] - c * h)  # (1)
            dq = np.empty(d.nfree)
            dq[i], dq[b] = dq_i, interior(c, dq_i)
            now[:] = c, 0.0
            move(1.0)
            r_new = unbalance()
            eta = 1.0
            if search is not None:
                eta, r_new = search.along(dq, r, r_new, move, unbalance)
                dq = eta * dq
            c *= 1.0 - eta
            if not np.isfinite(r_new).all():
                return None
            with np.errstate(over="ignore", invalid="ignore"):
                converged = test.check(dq, r, r_new)
            if converged:
                self._recover(part, z, c, tr.q[i] - q_i0, c_c, c_m, interior)
                self.steps += 1
                return it
            if not np.isfinite(test.norms[-1]):
                return None
            r = r_new
        return None

    def _recover(self, part, z, c, delta_i, c_c, c_m, interior) -> None:
        """The interior trial state (5) and the full vectors; the linear groups updated."""
        d, b = self.domain, self.interior
        tr = d.trial
        delta_b = interior(1.0 - c, delta_i)
        q, v, a = tr.q[b], tr.qd[b], tr.qdd[b]
        newmark_correct(q, v, a, delta_b, 1.0, c_c, c_m, q, v, a)
        tr.q[b], tr.qd[b], tr.qdd[b] = q, v, a
        d.set_full_trial(d.full_vector(tr.q), d.full_vector(tr.qd))
