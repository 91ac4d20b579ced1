"""Element groups receive the step context (time, dt, the integrator's dv/du coefficient) from
the integrators, and numeric errors inside a group become that group's ElementError."""

import dataclasses

import numpy as np
import pytest
from fem.elements.base import ElementGroup, Param, positive
from fem.integrators.load_control import LoadControl
from fem.integrators.newmark import Newmark

from fem import AnalysisError, Constant, ElementError, Linear, Model, StaticAnalysis, registry
from fem.context import StepContext
from fem.transient import TransientAnalysis

PAIR = np.array([[1.0, -1.0], [-1.0, 1.0]])


class ProbeSpring(ElementGroup):
    """Linear spring along X that records the contexts it is given."""

    params = {"k": Param(check=positive)}
    linear = True
    seen: list = []

    @classmethod
    def node_dofs(cls, ndm, ndf):
        return (0,)

    def begin_step(self, ctx):
        super().begin_step(ctx)
        ProbeSpring.seen.append(ctx)

    def update(self, u, v):
        self.du = u[:, 1] - u[:, 0]

    def resisting_force(self):
        f = self.p["k"] * self.du
        return np.stack([-f, f], axis=1)

    def tangent_stiffness(self):
        return self.p["k"][:, None, None] * PAIR


class BrittleSpring(ProbeSpring):
    """Its numerics fail beyond a deformation: a singular local solve, or a NaN force."""

    params = {"k": Param(check=positive), "limit": Param(1.0), "nan": Param(False, kind=bool)}
    linear = False

    def update(self, u, v):
        super().update(u, v)
        far = np.abs(self.du) > self.p["limit"]
        if np.any(far & ~self.p["nan"]):
            np.linalg.solve(np.zeros((2, 2)), np.ones(2))  # raises LinAlgError

    def resisting_force(self):
        f = np.where(np.abs(self.du) > self.p["limit"], np.nan, self.p["k"] * self.du)
        return np.stack([-f, f], axis=1)

    def initial_stiffness(self):
        return self.tangent_stiffness()


@pytest.fixture(autouse=True)
def types(monkeypatch):
    monkeypatch.setattr(registry, "_types", dict(registry._types))
    registry.register("probe_spring", ProbeSpring)
    registry.register("brittle_spring", BrittleSpring)
    ProbeSpring.seen = []


def oscillator(type_name="probe_spring", **params):
    m = Model(ndm=2)
    m.node(1, 0.0, 0.0)
    m.node(2, 100.0, 0.0, mass=1.0)
    m.fix(1)
    m.fix(2, "uy", "rz")
    m.element(type_name, 7, (1, 2), k=4.0, **params)
    return m


def test_the_context_is_immutable():
    with pytest.raises(dataclasses.FrozenInstanceError):
        StepContext(1.0, 0.1, 0.0).dt = 0.2


def test_newmark_gives_time_dt_and_its_dv_du_coefficient():
    m = oscillator()
    m.pattern("p", Constant(1.0)).load(2, fx=1.0)
    TransientAnalysis(m, Newmark(0.25, 0.5), energy=False).analyze(steps=3, dt=0.01)
    steps = [c for c in ProbeSpring.seen if c.dt > 0]
    assert [c.time for c in steps] == pytest.approx([0.01, 0.02, 0.03], rel=1e-12)
    assert all(c.dt == pytest.approx(0.01, rel=1e-12) for c in steps)
    assert all(c.c_v == pytest.approx(0.5 / (0.25 * 0.01), rel=1e-12) for c in steps)
    assert ProbeSpring.seen[0] == StepContext(0.0, 0.0, 0.0)  # the domain at its start
    assert m.domain().groups[0].context == steps[-1]


def test_load_control_gives_its_pseudo_time_step_and_no_velocity_coefficient():
    m = oscillator()
    m.pattern("p", Linear()).load(2, fx=1.0)
    StaticAnalysis(m, LoadControl(0.25)).analyze(2)
    steps = [c for c in ProbeSpring.seen if c.dt > 0]
    assert steps == [StepContext(0.25, 0.25, 0.0), StepContext(0.5, 0.25, 0.0)]


@pytest.mark.parametrize("nan", [False, True])
def test_numeric_failure_in_a_group_is_its_element_error(nan):
    m = oscillator("brittle_spring", limit=1.0, nan=nan)
    m.pattern("p", Constant(1.0)).load(2, fx=1.0)
    d = m.domain()
    d.set_trial(np.array([0.5]))
    assert np.all(np.isfinite(d.resisting_force()))
    with pytest.raises(ElementError, match="'brittle_spring'.*7") as info:
        d.set_trial(np.array([2.0]))
        d.resisting_force()
    assert info.value.element_type == "brittle_spring" and info.value.tags == (7,)
    if not nan:
        assert "LinAlgError" in str(info.value)


def test_numeric_failure_enters_the_retry_and_bisection_ladder():
    m = oscillator("brittle_spring", limit=1.0)
    m.pattern("p", Constant(1.0)).load(2, fx=40.0)  # static deflection 10 > limit
    analysis = TransientAnalysis(m, energy=False, max_bisections=2)
    with pytest.raises(AnalysisError, match="brittle_spring") as info:
        analysis.analyze(steps=100, dt=0.05)
    assert isinstance(info.value.__cause__, ElementError)
    assert info.value.__cause__.tags == (7,)
    assert analysis.step > 0  # steps before the deformation reached the limit were done
