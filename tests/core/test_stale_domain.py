"""An analysis set up before the model changed refuses to run (one check for both drivers)."""

import pytest
from fem.integrators.load_control import LoadControl

from fem import Linear, StaticAnalysis
from fem.errors import ModelError
from fem.transient import TransientAnalysis
from tests.sdof import line_model


def truss():
    m = line_model(None)
    m.element("truss", 1, (1, 2), E=40.0, A=1.0)
    m.mass(2, 0.1)
    return m


def test_static_analysis_refuses_a_pattern_added_after_it_was_set_up():
    m = truss()
    analysis = StaticAnalysis(m, LoadControl(0.5))
    m.pattern("late", Linear()).load(2, fx=4.0)  # rebuilds the domain
    with pytest.raises(ModelError, match="model changed after this StaticAnalysis was set up"):
        analysis.analyze(2)
    fresh = StaticAnalysis(m, LoadControl(0.5))  # sees the load: u = 4 / 40
    fresh.analyze(2)
    assert m.node_disp(2, "ux") == pytest.approx(0.1, rel=1e-12)


def test_transient_analysis_refuses_it_too():
    m = truss()
    analysis = TransientAnalysis(m)
    m.pattern("late", Linear()).load(2, fx=4.0)
    with pytest.raises(ModelError, match="model changed after this TransientAnalysis was set"):
        analysis.analyze(0.1, 0.01)


def test_keep_domain_after_loads_only_keeps_the_analysed_state():
    """Model.keep_domain: a pattern added to an analysed model goes into the same domain (its
    committed state stays: u = 4/40 from the first pattern, then + 2/40 from the second);
    a change beyond the loads is refused."""
    m = truss()
    m.pattern("first", Linear()).load(2, fx=4.0)
    StaticAnalysis(m, LoadControl(1.0)).analyze(1)
    domain = m.domain()
    from fem.transient import hold_loads

    hold_loads(m)
    domain.reset_time(0.0)
    m.pattern("second", Linear()).load(2, fx=2.0)
    m.keep_domain(domain)
    assert m.domain() is domain and m.node_disp(2, "ux") == pytest.approx(0.1, rel=1e-12)
    StaticAnalysis(m, LoadControl(1.0)).analyze(1)
    assert m.node_disp(2, "ux") == pytest.approx(0.15, rel=1e-12)
    m.mass(2, 0.2)
    with pytest.raises(ModelError, match="changed in more than its loads"):
        m.keep_domain(domain)
