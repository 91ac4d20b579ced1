"""Non-convergence handling: line search, initial-tangent Newton, bisection, failure, Ctrl-C."""

import math

import numpy as np
import pytest
from fem.integrators.load_control import LoadControl

from fem import Constant, Linear, Path, Sine
from fem.algorithms import Newton
from fem.convergence import NormDispIncr, NormUnbalance
from fem.errors import AnalysisError, ConvergenceError, SingularMatrixError
from fem.linsolve import LinearSolver
from fem.loads import TimeSeries
from fem.transient import TransientAnalysis
from tests.sdof import line_model


def block(**spring):
    """A sliding block under one cycle of ground acceleration, then at rest."""
    m = line_model(1.0)
    m.element("test_friction_spring", 1, (1, 2), **({"k": 1.0e4, "fy": 1.0} | spring))
    m.uniform_excitation("x", Sine(1.0, amplitude=3.0, t_end=1.0))
    return m


def run(model, dt, duration=2.0, **kw):
    rec = []

    class R:
        def record(self, d):
            rec.append((d.committed.time, d.node_values("disp", 2, "ux"),
                        d.step_info["substeps"], d.step_info["retries"]))
    analysis = TransientAnalysis(model, recorders=[R()], **kw)
    analysis.analyze(duration, dt)
    return np.array(rec), analysis


def test_bisection_recovers_and_the_step_grows_back():
    """An elastic, viscously damped oscillator whose element refuses trial increments above
    max_step = 0.002 (a stand-in for a local iteration that fails on large increments): at
    dt = 0.02 s the fast part of the response needs up to 8 sub-steps; once the motion has
    decayed the full step comes back. The result matches a run at dt = 0.0025 s."""
    kw = {"k": 40.0, "fy": 1e6, "c": 4.0}
    ref, _ = run(block(**kw), 0.0025, duration=3.0)
    coarse, _ = run(block(**kw), 0.02, duration=3.0)
    out, analysis = run(block(max_step=0.002, **kw), 0.02, duration=3.0)
    assert out[:, 2].max() >= 4  # some steps were split at least twice
    assert out[:, 3].sum() > 0  # after failed attempts
    assert np.all(out[-30:, 2] == 1)  # the full step is back
    np.testing.assert_allclose(out[:, 0], 0.02 * np.arange(1, 151), atol=1e-12)  # grid kept
    u_ref = np.interp(out[:, 0], ref[:, 0], ref[:, 1])
    error = np.max(np.abs(out[:, 1] - u_ref)) / np.max(np.abs(u_ref))
    assert error <= 2e-3  # measured 5.6e-4
    assert error < np.max(np.abs(coarse[:, 1] - u_ref)) / np.max(np.abs(u_ref))
    assert analysis.substeps == out[:, 2].astype(int).tolist()


def test_a_step_that_cannot_be_recovered_stops_with_where_and_why():
    model = block(max_step=1e-4)  # fails while sliding fast, even at dt / 4
    rec = []

    class R:
        def record(self, d):
            rec.append(d.committed.time)
    analysis = TransientAnalysis(model, max_bisections=2, recorders=[R()])
    with pytest.raises(AnalysisError) as info:
        analysis.analyze(1.0, 0.01)
    err = info.value
    msg = str(err)
    assert "failed at t = " in msg and "dt = 0.01 s" in msg and "last norms [" in msg
    assert "smallest sub-step 0.0025 s after 2 bisections" in msg
    assert "exceeds max_step" in msg  # the element's own message
    d = model.domain()
    assert err.time == d.committed.time and err.step == len(rec) + 1
    assert rec[-1] <= err.time  # everything converged before was recorded and kept
    np.testing.assert_array_equal(d.trial.q, d.committed.q)


def test_fallback_order_initial_tangent_rescues_a_misleading_tangent():
    """Newton and Newton with line search crawl with a 1000x too stiff tangent; initial-tangent
    Newton (exact here in the elastic range) converges: two failed attempts, no bisection."""
    model = block(bad_tangent=1e3, fy=1e6)
    # an unbalance test: with a too stiff tangent the increments are tiny from the start, so
    # a displacement-increment test would be fooled
    newton = Newton(NormUnbalance(1e-9, 25))
    out, analysis = run(model, 0.01, duration=0.2, algorithm=newton)
    assert np.all(out[:, 3] == 2) and np.all(out[:, 2] == 1)
    exact, _ = run(block(fy=1e6), 0.01, duration=0.2, algorithm=Newton(NormUnbalance(1e-9)))
    np.testing.assert_allclose(out[:, 1], exact[:, 1], rtol=1e-6, atol=1e-12)


def atan_model():
    m = line_model(None)
    m.element("test_atan_spring", 1, (1, 2), f0=1.0, u0=1.0)
    # load up to 1.4 in small steps (t < 1), then unload to 0 in one step
    m.pattern("p", series=Path([0.0, 1.0, 1.1], [0.0, 1.4, 0.0], hold=True)).load(2, fx=1.0)
    return m


def test_line_search_rescues_newton_on_a_saturating_spring():
    m = atan_model()
    d = m.domain()
    integ = LoadControl(0.1)
    integ.attach(d)
    solver = LinearSolver(d.label)
    for _ in range(10):
        integ.new_step()
        Newton().solve(integ, solver)
        integ.commit()
    assert d.committed.q[0] == pytest.approx(math.tan(1.4), rel=1e-8)
    integ.new_step()
    with pytest.raises((ConvergenceError, SingularMatrixError)):
        Newton().solve(integ, solver)  # x1 = 5.8 - 1.4 (1 + 5.8^2): plain Newton diverges
    integ.revert()
    integ.new_step()
    its = Newton(line_search=True).solve(integ, solver)
    assert abs(d.trial.q[0]) < 1e-8 and its < 25


def test_driver_uses_the_line_search_for_static_integrators():
    m = atan_model()
    rec = []

    class R:
        def record(self, d):
            rec.append((d.committed.time, d.committed.q[0], d.step_info["retries"]))
    TransientAnalysis(m, integrator=LoadControl(0.1), recorders=[R()]).analyze(1.1, 0.1)
    t, q, retries = np.array(rec).T
    assert q[-1] == pytest.approx(0.0, abs=1e-8) and retries[-1] == 1 and retries[:-1].sum() == 0
    np.testing.assert_allclose(q[:10], np.tan(1.4 * t[:10]), rtol=1e-8)


class Interrupting(TimeSeries):
    def __init__(self, at):
        self.at = at

    def __call__(self, t):
        if np.max(t) > self.at:
            raise KeyboardInterrupt
        return np.ones_like(np.asarray(t, float))


def test_keyboard_interrupt_leaves_the_last_committed_step():
    m = block()
    m.pattern("stop", series=Interrupting(0.305)).load(2, fx=0.0)
    rec = []

    class R:
        def record(self, d):
            rec.append(d.committed.time)
    analysis = TransientAnalysis(m, recorders=[R()])
    with pytest.raises(KeyboardInterrupt):
        analysis.analyze(1.0, 0.01)
    d = m.domain()
    assert d.committed.time == pytest.approx(0.30) and rec[-1] == pytest.approx(0.30)
    assert d.trial.time == d.committed.time
    np.testing.assert_array_equal(d.trial.q, d.committed.q)


def test_analysis_arguments_are_checked():
    m = line_model(1.0)
    m.element("truss", 1, (1, 2), E=1.0, A=1.0)
    m.pattern("p", series=Constant()).load(2, fx=1.0)
    a = TransientAnalysis(m)
    with pytest.raises(ValueError, match="dt must be positive"):
        a.analyze(1.0, 0.0)
    with pytest.raises(ValueError, match="either duration or steps"):
        a.analyze(1.0, 0.1, steps=3)
    assert a.analyze(steps=3, dt=0.1) == 3 and a.step == 3
    assert a.analyze(0.25, 0.1) == 3 and m.domain().committed.time == pytest.approx(0.6)
    with pytest.raises(ValueError, match="needs a dynamic integrator"):
        TransientAnalysis(m, integrator=LoadControl(), damping=object())
    m.pattern("late", series=Linear()).load(2, fx=1.0)
    with pytest.raises(ValueError, match="the model changed"):
        a.analyze(0.1, 0.1)


def test_newton_counts_every_iteration_and_every_failed_solve():
    """`iterations_total` and `failures` of the algorithms (read by bench/run.py) add up to
    the driver's counts: a primary Newton allowed 1 iteration fails wherever the predictor is not
    already the solution (after its one iteration) and the fallback converges those steps."""
    primary, fallback = Newton(NormDispIncr(1e-10, 1)), Newton(NormDispIncr(1e-10, 25))
    out, analysis = run(block(), 0.01, duration=1.0, algorithm=primary, fallbacks=[fallback])
    retries = int(out[:, 3].sum())
    assert primary.failures == retries > 0 and fallback.failures == 0
    total = primary.iterations_total + fallback.iterations_total
    assert total == sum(analysis.iterations) + retries
