"""Gravity first, then dynamics; Rayleigh damping on chosen groups; displacement control."""

import math

import numpy as np
import pytest
from fem.integrators.imposed_displacement import ImposedDisplacementControl
from fem.models.ground_motions import el_centro

from fem import Constant, Linear, Model, Sine, StaticAnalysis
from fem.damping import Rayleigh
from fem.errors import ModelError
from fem.groundmotion import G_M
from fem.transient import TransientAnalysis, gravity_then_dynamic, static_gravity
from tests.sdof import line_model

L, E, A, I, MASS, P = 3.0, 2.0e8, 0.01, 2.0e-5, 5.0, 400.0


def column(gravity=True, lateral=True):
    m = Model(ndm=2)
    m.node(1, 0.0, 0.0)
    m.node(2, 0.0, L)
    m.fix(1)
    m.element("elastic_beam_2d", 1, (1, 2), E=E, A=A, Iz=I)
    m.mass(2, MASS)
    if gravity:
        m.pattern("gravity", series=Linear()).load(2, fy=-P)
    if lateral:
        m.pattern("shake", series=Sine(0.3)).load(2, fx=2.0)
    return m


class Rec:
    def __init__(self):
        self.ux, self.uy = [], []

    def record(self, d):
        self.ux.append(d.node_values("disp", 2, "ux"))
        self.uy.append(d.node_values("disp", 2, "uy"))


def test_static_gravity_then_dynamic_starts_from_the_static_state():
    m = column()
    shake = m.patterns["shake"].series
    static_gravity(m, 10, patterns=["gravity"])
    d = m.domain()
    uy_static = -P * L / (E * A)
    assert d.node_values("disp", 2, "uy") == pytest.approx(uy_static, rel=1e-10)
    assert d.node_values("disp", 2, "ux") == 0.0  # the lateral pattern was off
    assert d.committed.time == 0.0
    assert isinstance(m.patterns["gravity"].series, Constant)
    assert m.patterns["shake"].series is shake
    rec = Rec()
    TransientAnalysis(m, recorders=[rec]).analyze(1.0, 0.005)
    ref_model = column(gravity=False)
    ref = Rec()
    TransientAnalysis(ref_model, recorders=[ref]).analyze(1.0, 0.005)
    # linear: lateral response unchanged by the axial preload; no spurious vertical motion
    np.testing.assert_allclose(rec.ux, ref.ux, rtol=1e-9, atol=1e-15)
    assert np.max(np.abs(ref.ux)) > 1e-4
    np.testing.assert_allclose(rec.uy, uy_static, rtol=1e-9)


def test_gravity_then_dynamic_under_ground_motion():
    m = column(lateral=False)
    m.uniform_excitation("x", el_centro("180"), g=G_M)
    rec = Rec()
    analysis = gravity_then_dynamic(m, 2.0, 0.005, recorders=[rec], energy=True)
    ref_model = column(gravity=False, lateral=False)
    ref_model.uniform_excitation("x", el_centro("180"), g=G_M)
    ref = Rec()
    TransientAnalysis(ref_model, recorders=[ref]).analyze(2.0, 0.005)
    np.testing.assert_allclose(rec.ux, ref.ux, rtol=1e-9, atol=1e-15)
    assert len(rec.ux) == 400 and m.domain().committed.time == pytest.approx(2.0)
    # the gravity state stores strain energy, but energies count from the start of the run
    assert analysis.energy.balance_error < 1e-8
    assert m.domain().ground_acceleration[0] == pytest.approx(
        el_centro("180").in_model_units(G_M)(2.0))


def test_static_gravity_checks_pattern_names():
    with pytest.raises(ModelError, match="no load pattern 'dead'"):
        static_gravity(column(), patterns=["dead"])


def parallel_springs():
    """k1 (truss) and k2 (test spring, elastic: huge fy) in parallel; mass on node 2."""
    m = line_model(1.0)
    m.element("truss", 1, (1, 2), E=30.0, A=1.0)
    m.element("test_friction_spring", 2, (1, 2), k=70.0, fy=1e9)
    m.pattern("step", series=Constant()).load(2, fx=1.0)
    return m


@pytest.mark.parametrize("stiffness", ["initial", "committed"])
def test_stiffness_proportional_damping_only_on_chosen_groups(stiffness):
    beta = 0.02
    damping = Rayleigh(beta_k=beta, groups=("truss",), stiffness=stiffness)
    rec = []

    class R:
        def record(self, d):
            rec.append((d.committed.time, d.node_values("disp", 2, "ux")))
    TransientAnalysis(parallel_springs(), recorders=[R()], damping=damping).analyze(3.0, 0.001)
    t, u = np.array(rec).T
    k, w = 100.0, 10.0
    zeta = beta * 30.0 / (2 * w)  # c = beta k1 only: 0.03 (0.1 if all stiffness counted)
    wd = w * math.sqrt(1 - zeta**2)
    exact = 1 / k * (1 - np.exp(-zeta * w * t) * (np.cos(wd * t) + zeta / math.sqrt(
        1 - zeta**2) * np.sin(wd * t)))
    assert np.max(np.abs(u - exact)) <= 2e-3 * np.max(exact)


def test_committed_stiffness_damping_follows_the_tangent():
    """Stiffness-proportional damping on a sliding friction spring: with the committed
    tangent (zero while it slides) it dissipates far less than with the initial stiffness."""
    work = {}
    for stiffness in ("initial", "committed"):
        m = line_model(1.0)
        m.element("test_friction_spring", 1, (1, 2), k=400.0, fy=1.0)
        m.uniform_excitation("x", Sine(1.0, amplitude=4.0))
        damping = Rayleigh(beta_k=0.002, groups="test_friction_spring", stiffness=stiffness)
        a = TransientAnalysis(m, damping=damping, energy=True)
        a.analyze(2.0, 0.002)
        assert a.energy.balance_error < 1e-8
        work[stiffness] = a.energy.current["damping"]
    assert work["committed"] < 0.5 * work["initial"]


def test_rayleigh_checks_its_groups_and_coefficients():
    with pytest.raises(ModelError, match="no element group frame"):
        TransientAnalysis(parallel_springs(), damping=Rayleigh(beta_k=0.01, groups=("frame",)))
    with pytest.raises(ModelError, match="beta_k must be finite and >= 0"):
        Rayleigh(beta_k=-1.0)
    r = Rayleigh.from_ratios(0.05, 2.0, 20.0)
    np.testing.assert_allclose(Rayleigh.ratio(r.alpha_m, r.beta_k, [2.0, 20.0]), 0.05)


def test_displacement_control_static_and_its_errors():
    m = Model(ndm=2, ndf=2)
    for tag in (1, 2, 3):
        m.node(tag, float(tag), 0.0)
        m.fix(tag, "uy")
    m.fix(1, "ux")
    m.element("test_friction_spring", 1, (1, 2), k=500.0, fy=1.0)
    m.element("truss", 2, (2, 3), E=300.0, A=1.0)
    with pytest.raises(ModelError, match="imposes no displacement"):
        StaticAnalysis(m, ImposedDisplacementControl(0.1))
    m.pattern("push", series=Linear()).impose(3, ux=0.01)
    analysis = StaticAnalysis(m, ImposedDisplacementControl(0.1))
    analysis.analyze(10)  # u3 = 0.01: slips once the spring force reaches fy = 1
    f = m.domain().groups[0].get_response("force")[0, 0]
    assert f == pytest.approx(1.0, rel=1e-12)
    assert m.node_disp(2, "ux") == pytest.approx(0.01 - 1.0 / 300.0, rel=1e-10)
    with pytest.raises(ModelError, match="velocity must be one of"):
        ImposedDisplacementControl(0.1, velocity="forward")
