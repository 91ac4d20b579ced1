"""The formulas both Newton paths share (`fem.step_formulas`) against closed forms.

Newmark's predictor and corrector against the method's own relations between q, v and a; the
convergence norms against numpy's; the line search on a linear problem, where s(eta) is linear
and the root is known exactly, and on a cubic s(eta); which tests the compiled step may run.
"""

import numpy as np
import pytest

from fem import step_formulas as sf
from fem.algorithms import LineSearch
from fem.convergence import (
    ConvergenceTest,
    EnergyIncr,
    NormDispIncr,
    NormUnbalance,
    RelativeEnergyIncr,
    RelativeNormDispIncr,
    RelativeNormUnbalance,
)


@pytest.mark.parametrize("beta, gamma", [(0.25, 0.5), (0.3025, 0.6), (1 / 6, 0.5)])
def test_predictor_and_corrector_keep_newmarks_relations(beta, gamma):
    """After the predictor and any increment dq, a_{n+1} and v_{n+1} are Newmark's functions
    of q_{n+1} (Newmark 1959):
    a = (q - q_n)/(beta dt^2) - v_n/(beta dt) - (1/(2 beta) - 1) a_n,
    v = v_n + dt ((1 - gamma) a_n + gamma a)."""
    rng = np.random.default_rng(2)
    q_n, v_n, a_n, dq = rng.standard_normal((4, 6))
    dt = 0.005
    c_c, c_m = gamma / (beta * dt), 1.0 / (beta * dt * dt)  # Newmark.new_step's coefficients
    q, v, a = np.empty(6), np.empty(6), np.empty(6)
    sf.newmark_predict(q_n, v_n, a_n, dt, q, v, a)
    np.testing.assert_array_equal(a, a_n)  # constant acceleration
    sf.newmark_correct(q, v, a, dq, 0.7, c_c, c_m, q, v, a)  # in place
    a_ref = (q - q_n) / (beta * dt**2) - v_n / (beta * dt) - (1 / (2 * beta) - 1) * a_n
    v_ref = v_n + dt * ((1 - gamma) * a_n + gamma * a_ref)
    np.testing.assert_allclose(a, a_ref, rtol=1e-9, atol=1e-9 * np.abs(a_ref).max())
    np.testing.assert_allclose(v, v_ref, rtol=1e-11, atol=1e-11 * np.abs(v_ref).max())


def test_unbalance_and_effective_constant():
    rng = np.random.default_rng(4)
    p, f_d, f, p_n, g_n, ma = rng.standard_normal((6, 5))
    out = np.empty(5)
    sf.hht_unbalance(p, f_d, f, p_n, g_n, ma, -0.1, out)
    np.testing.assert_allclose(out, 0.9 * (p - f_d - f) + 0.1 * (p_n - g_n) - ma, rtol=1e-14)
    m, k, c = rng.standard_normal((3, 4, 4))
    np.testing.assert_allclose(sf.effective_constant(m, k, c, 4.0, 0.9, 2.0),
                               4.0 * m + 0.9 * (k + 2.0 * c), rtol=1e-14)
    np.testing.assert_allclose(sf.effective_constant(m, k, None, 4.0, 0.9, 2.0),
                               4.0 * m + 0.9 * k, rtol=1e-14)


def test_convergence_norms_are_the_2_norms():
    rng = np.random.default_rng(6)
    dq, r0, r1 = rng.standard_normal((3, 50))
    assert NormDispIncr(1.0).norm(dq, r0, r1) == pytest.approx(np.linalg.norm(dq), rel=1e-14)
    assert NormUnbalance(1.0).norm(dq, r0, r1) == pytest.approx(np.linalg.norm(r1), rel=1e-14)
    assert EnergyIncr(1.0).norm(dq, r0, r1) == pytest.approx(0.5 * abs(dq @ r0), rel=1e-13)


def test_only_plain_norm_tests_run_compiled():
    assert NormDispIncr(1e-8).compiled_norm() == sf.NORM_DISP_INCR
    assert NormUnbalance(1e-8).compiled_norm() == sf.NORM_UNBALANCE
    assert EnergyIncr(1e-8).compiled_norm() == sf.ENERGY_INCR
    for relative in (RelativeNormDispIncr, RelativeNormUnbalance, RelativeEnergyIncr):
        assert relative(1e-8).compiled_norm() is None

    class Own(NormDispIncr):  # a plug-in's own norm: the compiled step cannot know it
        def norm(self, dq, r_before, r_after):
            return float(np.abs(dq).max())

    class Bare(ConvergenceTest):
        pass

    assert Own(1e-8).compiled_norm() is None
    assert Bare(1e-8).compiled_norm() is None
    with pytest.raises(NotImplementedError):
        Bare(1e-8).norm(np.ones(2), np.ones(2), np.ones(2))


class Linear:
    """An integrator of K q = b, or of a cubic spring along its first DOF: the hooks the line
    search calls."""

    def __init__(self, k, b, cubic=0.0):
        self.k, self.b, self.cubic, self.q = k, b, cubic, np.zeros(len(b))
        self.evaluations = 0

    def update(self, dq):
        self.q = self.q + dq

    def form_unbalance(self):
        self.evaluations += 1
        r = self.b - self.k @ self.q
        r[0] -= self.cubic * self.q[0] ** 3
        return r


@pytest.mark.parametrize("factor, root", [(2.0, 0.5), (0.25, 4.0)])
def test_line_search_finds_the_root_of_a_linear_s(factor, root):
    """dq = factor K^-1 r0 on a linear problem: s(eta) = dq . (r0 - eta K dq) is linear with
    its root at 1/factor. Overshot (s changes sign): regula falsi lands on it in one trial;
    short (it does not): the secant extrapolation does."""
    k = np.array([[4.0, -1.0, 0.0], [-1.0, 3.0, -1.0], [0.0, -1.0, 2.0]])
    integ = Linear(k, np.array([1.0, -2.0, 0.5]))
    r0 = integ.form_unbalance()
    dq = factor * np.linalg.solve(k, r0)
    integ.update(dq)
    eta, r = LineSearch(tolerance=0.5).search(integ, dq, r0, integ.form_unbalance())
    assert eta == pytest.approx(root, rel=1e-13)
    np.testing.assert_allclose(integ.q, np.linalg.solve(k, integ.b), rtol=1e-12)
    np.testing.assert_allclose(r, integ.form_unbalance(), rtol=0, atol=1e-15)
    assert integ.evaluations == 4  # r0, r(1), one trial, the check above


def test_line_search_on_a_cubic_s_brackets_and_stops_within_its_tolerance():
    """A hardening cubic spring overshot from the linear tangent: s changes sign and the
    Illinois iterations stop once |s| <= tolerance |s(0)| (or after max_iter)."""
    k, b = np.array([[1.0]]), np.array([3.0])
    integ = Linear(k, b, cubic=1.0)
    r0 = integ.form_unbalance()
    dq = np.linalg.solve(k, r0)  # the initial tangent: far past the root q^3 + q = 3
    integ.update(dq)
    search = LineSearch(tolerance=0.05, max_iter=20)
    eta, r = search.search(integ, dq, r0, integ.form_unbalance())
    root = np.roots([1.0, 0.0, 1.0, -3.0])
    root = root[np.isreal(root)].real[0]
    s0 = float(dq @ r0)
    assert abs(float(dq @ r)) <= 0.05 * abs(s0)
    assert 0 < eta < 1 and integ.evaluations >= 4  # bracketed, more than one trial
    assert abs(integ.q[0] - root) <= 0.05 * abs(s0) / abs(dq[0])  # |s| = |dq| |r|, |r'| >= 1
    assert integ.q[0] == pytest.approx(eta * dq[0], rel=1e-15)
