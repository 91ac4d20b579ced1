"""Recording a transient analysis: absolute accelerations and the per-step diagnostics.

An undamped SDOF (mass m on a spring k along X) under a ground acceleration a_g(t): at every
converged step m (u'' + a_g) + k u = 0, so the absolute acceleration is exactly -k u / m, and
that of the support is a_g itself.
"""

import numpy as np

import fem.results
from fem import Sine
from fem.recorders import NodeRecorder
from fem.results import ResultsWriter
from fem.transient import TransientAnalysis
from tests.sdof import line_model

K, M, DT = 40.0, 0.1, 0.01  # kN/mm, kN s^2/mm, s


def test_absolute_acceleration_of_a_linear_sdof(tmp_path):
    m = line_model(M, length=1000.0)
    m.element("truss", 1, (1, 2), E=K, A=1000.0)  # E A / L = K
    ground = Sine(period=0.3, amplitude=2000.0)  # mm/s^2
    m.uniform_excitation("x", ground)
    m.response("base_shear", lambda s: -s.reaction(1, "ux"), units="kN")
    path = tmp_path / "sdof.h5"
    rec = NodeRecorder("nodes", ("displacement", "acceleration", "absolute_acceleration"),
                       dofs="ux")
    with ResultsWriter(path, m, [rec], units="kN, mm, s") as w:
        w.begin_stage("shake")
        TransientAnalysis(m, recorders=[w]).analyze(1.0, DT)
    with fem.results.open(path) as res:
        t = res.time
        np.testing.assert_allclose(t, np.arange(1, 101) * DT, rtol=1e-9)
        u = res.node(2, "displacement", "ux").values
        absolute = res.node(2, "absolute_acceleration", "ux").values
        relative = res.node(2, "acceleration", "ux").values
        scale = np.abs(absolute).max()
        assert scale > 100.0  # the mass does move
        np.testing.assert_allclose(absolute, -K * u / M, rtol=0, atol=1e-6 * scale)
        np.testing.assert_allclose(relative, absolute - ground(t), rtol=0, atol=1e-6 * scale)
        # the step's a_g, computed at its t + h, which the grid time t misses by round-off
        np.testing.assert_allclose(res.node(1, "absolute_acceleration", "ux").values,
                                   ground(t), rtol=1e-12, atol=1e-14 * 2000.0)
        np.testing.assert_allclose(res.response("base_shear").values, K * u, rtol=1e-9,
                                   atol=1e-9)
        steps = res.steps()
        np.testing.assert_allclose(steps["dt"], DT)
        assert np.all(steps["iterations"] >= 1) and np.all(steps["substeps"] >= 1)
        assert np.all(steps["retries"] >= 0)
        (stage,) = res.stages
        assert stage.name == "shake" and stage.rows == 100


def test_a_step_computes_its_ground_acceleration_once(tmp_path, monkeypatch):
    """The ground acceleration a step's equilibrium was solved with (at its t + h) is kept as
    the committed state's (`Domain.snap_time`, `State.ag`), and the results writer records it
    without computing it again: one evaluation of the excitations a step, though the step
    grid's time differs from t + h by round-off on some steps."""
    import fem.domain

    m = line_model(M, length=1000.0)
    m.element("truss", 1, (1, 2), E=K, A=1000.0)
    ground = Sine(period=0.3, amplitude=2000.0)
    m.uniform_excitation("x", ground)
    calls = []
    evaluate = fem.domain.ground_acceleration
    monkeypatch.setattr(fem.domain, "ground_acceleration",
                        lambda d, t: calls.append(t) or evaluate(d, t))
    rec = NodeRecorder("nodes", ("absolute_acceleration",), dofs="ux")
    with ResultsWriter(tmp_path / "ag.h5", m, [rec]) as w:
        analysis = TransientAnalysis(m, recorders=[w])
        analysis.analyze(1.0, DT)
        c = m.domain().committed
        assert c.ag is not None and abs(c.ag[0] - ground(c.time)) <= 1e-12 * 2000.0
    grid = np.arange(1, 101) * DT
    assert len(calls) == 101  # the start and one a step
    assert np.any(np.array(calls[1:]) != grid)  # t + h off the grid on some steps
    with fem.results.open(tmp_path / "ag.h5") as res:
        np.testing.assert_array_equal(res.node(1, "absolute_acceleration", "ux").values,
                                      [float(ground(t)) for t in calls[1:]])
