"""Displacement control (OpenSees's): the load factor is solved for, past a limit point.

A softening spring F = k u exp(-u/u0) (peak k u0 / e at u = u0) under a load lambda x P: load
control cannot pass the peak; displacement control traces lambda(u) = F(u) / P on the falling
branch. With a linear spring in series (load at the tip, the middle node driven, or the tip
driven) the exact path is lambda = F(u_s) / P, u_tip = u_s + F(u_s) / k2.
"""

import math

import numpy as np
import pytest
from fem.elements.base import ElementGroup, Param, positive
from fem.integrators.displacement_control import DisplacementControl
from fem.integrators.load_control import LoadControl
from scipy.optimize import brentq

from fem import Constant, Linear, Model, StaticAnalysis, registry
from fem.errors import AnalysisError, ModelError

K, U0, P, K2 = 10.0, 1.0, 2.0, 10.0
PAIR = np.array([[1.0, -1.0], [-1.0, 1.0]])


class SofteningSpring(ElementGroup):
    """F = k du exp(-du / u0) along global X (test only)."""

    params = {"k": Param(check=positive), "u0": Param(check=positive)}

    @classmethod
    def node_dofs(cls, ndm, ndf):
        return (0,)

    def update(self, u, v):
        self.du = u[:, 1] - u[:, 0]

    def resisting_force(self):
        f = self.p["k"] * self.du * np.exp(-self.du / self.p["u0"])
        return np.stack([-f, f], axis=1)

    def tangent_stiffness(self):
        x = self.du / self.p["u0"]
        return (self.p["k"] * (1 - x) * np.exp(-x))[:, None, None] * PAIR

    def initial_stiffness(self):
        return self.p["k"][:, None, None] * PAIR


registry.register("test_softening_spring", SofteningSpring)


def spring(u):
    return K * u * math.exp(-u / U0)


def model(series_spring=False, gravity=False):
    """Node 1 fixed - softening spring - node 2 [- linear spring - node 3]; load P at the tip."""
    m = Model(ndm=2, ndf=2)
    nodes = (1, 2, 3) if series_spring else (1, 2)
    for tag in nodes:
        m.node(tag, float(tag), 0.0)
        m.fix(tag, "uy")
    m.fix(1, "ux")
    m.element("test_softening_spring", 1, (1, 2), k=K, u0=U0)
    if series_spring:
        m.element("truss", 2, (2, 3), E=K2, A=1.0)
    m.pattern("push", series=Linear()).load(nodes[-1], fx=P)
    if gravity:  # a held pattern: constant, not scaled by the load factor
        m.pattern("held", series=Constant()).load(nodes[-1], fx=0.0)
    return m


class Path:
    def __init__(self, nodes):
        self.nodes, self.rows = nodes, []

    def record(self, d):
        self.rows.append([d.committed.time, *(d.node_values("disp", n, "ux") for n in
                                              self.nodes)])


def test_one_spring_traced_past_its_peak():
    m = model()
    path = Path([2])
    steps, du = 100, 0.0305
    StaticAnalysis(m, DisplacementControl(2, "ux", du), recorders=[path]).analyze(steps)
    lam, u = np.array(path.rows).T
    np.testing.assert_allclose(u, du * np.arange(1, steps + 1), rtol=0, atol=1e-12)
    exact = np.array([spring(x) for x in u]) / P
    assert u[-1] > 3 * U0 and lam[-1] < 0.6 * lam.max()  # well past the limit point
    assert lam.max() == pytest.approx(K * U0 / math.e / P, rel=1e-3)
    np.testing.assert_allclose(lam, exact, rtol=1e-9)  # regression: Newton's 1e-8 tolerance


@pytest.mark.parametrize("driven", [2, 3])
def test_series_springs_driven_at_the_middle_or_the_tip(driven):
    """The driven DOF is not the loaded one (driven=2): the load factor and the tip follow the
    exact path; driven at the tip (3): the softening spring's share is found too."""
    m = model(series_spring=True, gravity=True)
    path = Path([2, 3])
    steps, du = 60, 0.07
    StaticAnalysis(m, DisplacementControl(driven, "ux", du), recorders=[path]).analyze(steps)
    lam, u_s, u_tip = np.array(path.rows).T
    controlled = u_s if driven == 2 else u_tip
    np.testing.assert_allclose(controlled, du * np.arange(1, steps + 1), atol=1e-12)
    if driven == 3:  # u_tip = u_s + F(u_s)/k2 (monotonic for k2 > k / e^2): solve for u_s
        exact_s = np.array([brentq(lambda s, t=t: s + spring(s) / K2 - t, 0.0, t)
                            for t in u_tip])
        np.testing.assert_allclose(u_s, exact_s, rtol=1e-8, atol=1e-10)
    f = np.array([spring(s) for s in u_s])
    np.testing.assert_allclose(lam, f / P, rtol=1e-9)
    np.testing.assert_allclose(u_tip, u_s + f / K2, rtol=1e-9)
    assert lam[-1] < 0.7 * lam.max()


def test_load_control_cannot_pass_the_peak():
    """The same spring under load control beyond k u0 / e fails (why the integrator exists)."""
    m = model()
    with pytest.raises(AnalysisError):
        StaticAnalysis(m, LoadControl(0.5)).analyze(4)  # lambda up to 2.0 > 1.84 at the peak


def test_bad_input_is_named():
    m = model()
    with pytest.raises(ModelError, match="node 1 DOF ux is not a free DOF"):
        StaticAnalysis(m, DisplacementControl(1, "ux", 0.1))
    with pytest.raises(ModelError, match="unknown DOF 'rz'"):
        StaticAnalysis(m, DisplacementControl(2, "rz", 0.1))
    with pytest.raises(ModelError, match="non-zero"):
        DisplacementControl(2, "ux", 0.0)
