"""Integrators and drivers use only the domain's public interface (issue 9 item 4): they never
write into ``domain.committed`` and never give the domain attributes it does not declare.

The guard freezes the committed arrays (an in-place write raises) and records every attribute
assignment on the domain made from outside `fem.domain`; only the declared driver state
(``excitation_active``, ``step_info``) may be assigned.
"""

import sys

import numpy as np
import pytest
from fem.integrators.displacement_control import DisplacementControl
from fem.integrators.generalized_alpha import GeneralizedAlpha
from fem.integrators.hht import HHT
from fem.integrators.imposed_displacement import ImposedDisplacementControl
from fem.integrators.load_control import LoadControl
from fem.integrators.newmark import Newmark

from fem import Constant, Linear, Sine, StaticAnalysis
from fem.damping import ModalDamping, Rayleigh
from fem.domain import Domain
from fem.transient import TransientAnalysis
from tests.sdof import line_model

DECLARED = {"excitation_active", "step_info"}


@pytest.fixture
def guarded(monkeypatch):
    """Freeze committed arrays after every commit; record foreign attribute assignments."""
    foreign = []
    setattr_ = Domain.__setattr__

    def guarded_setattr(self, name, value):
        caller = sys._getframe(1).f_globals.get("__name__")
        if caller != "fem.domain":
            foreign.append((caller, name))
        if name == "committed":
            for a in (value.q, value.qd, value.qdd):
                a.flags.writeable = False
        setattr_(self, name, value)

    monkeypatch.setattr(Domain, "__setattr__", guarded_setattr)
    return foreign


def frictional_model():
    m = line_model(1.0)
    m.element("test_friction_spring", 1, (1, 2), k=2.0e3, fy=1.0, fy_fast=1.6, rate=5.0)
    m.pattern("p", series=Constant()).load(2, fx=0.2)
    m.uniform_excitation("x", Sine(0.8, amplitude=2.5))
    return m


@pytest.mark.parametrize("integrator", [Newmark(), HHT(-0.1), GeneralizedAlpha(0.7)],
                         ids=repr)
@pytest.mark.parametrize("damping", [None, "rayleigh", "modal"])
def test_dynamic_integrators_use_the_public_interface(guarded, integrator, damping):
    m = frictional_model()
    m.element("truss", 2, (1, 2), E=5.0, A=1.0)
    damping = {None: None, "rayleigh": Rayleigh(0.3, 1e-3, stiffness="committed"),
               "modal": ModalDamping(0.05)}[damping]
    a = TransientAnalysis(m, integrator, damping=damping)
    a.analyze(0.2, 0.004)
    assert np.max(np.abs(m.domain().committed.q)) > 1e-3  # it moved
    assert {name for _, name in guarded} <= DECLARED, guarded


def test_static_integrators_use_the_public_interface(guarded):
    m = line_model(None)
    m.element("truss", 1, (1, 2), E=5.0, A=1.0)
    m.pattern("p", series=Linear()).load(2, fx=1.0)
    StaticAnalysis(m, LoadControl(0.25)).analyze(4)
    assert m.node_disp(2, "ux") == pytest.approx(0.2, rel=1e-12)
    StaticAnalysis(m, DisplacementControl(2, "ux", 0.05)).analyze(2)
    assert m.domain().committed.time == pytest.approx(1.5, rel=1e-12)  # u = 0.3 = 1.5 P / k
    m2 = line_model(None)
    m2.node(3, 2.0, 0.0)
    m2.fix(3, "uy")
    m2.element("truss", 1, (1, 2), E=5.0, A=1.0)
    m2.element("truss", 2, (2, 3), E=5.0, A=1.0)
    m2.pattern("d", series=Linear()).impose(3, ux=1.0)
    TransientAnalysis(m2, ImposedDisplacementControl(0.1)).analyze(steps=3, dt=0.1)
    assert m2.node_disp(2, "ux") == pytest.approx(0.15, rel=1e-12)
    assert {name for _, name in guarded} <= DECLARED, guarded


def test_the_guard_sees_a_write_into_committed(guarded):
    d = frictional_model().domain()
    d.commit()
    with pytest.raises(ValueError, match="read-only"):
        d.committed.qdd[:] = 1.0
