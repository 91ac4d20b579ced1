"""Linear MDOF response vs modal superposition, and uniform excitation with constraints."""

import math

import numpy as np
import pytest
import scipy.linalg as sla
from fem.models.buildings import add_superstructure
from fem.models.ground_motions import el_centro

from fem import Model, Sine
from fem.damping import ModalDamping, Rayleigh
from fem.groundmotion import G_M
from fem.loads import TimeSeries
from fem.transient import TransientAnalysis

H, E, I = 3.0, 2.0e8, 1.0e-4  # m, kN/m^2, m^4
MASSES = np.array([20.0, 15.0, 10.0])  # t (kN s^2/m)
STORY_K = 12 * E * I / H**3  # both ends rotation-fixed


def shear_building():
    m = Model(ndm=2)
    m.node(0, 0.0, 0.0)
    m.fix(0)
    for i, mass in enumerate(MASSES, start=1):
        m.node(i, 0.0, i * H)
        m.fix(i, "uy", "rz")
        m.mass(i, mass)
        m.element("elastic_beam_2d", i, (i - 1, i), E=E, A=1.0, Iz=I)
    return m


def modes():
    """Independent eigen-solution of the 3-DOF shear building (no framework code)."""
    k = STORY_K * np.array([[2, -1, 0], [-1, 2, -1], [0, -1, 1]], float)
    w2, phi = sla.eigh(k, np.diag(MASSES))
    return np.sqrt(w2), phi  # phi mass-normalized


class FloorRecorder:
    def __init__(self):
        self.t, self.u = [], []

    def record(self, d):
        self.t.append(d.committed.time)
        self.u.append([d.node_values("disp", i, "ux") for i in (1, 2, 3)])


def run(model, duration, dt, **kw):
    rec = FloorRecorder()
    analysis = TransientAnalysis(model, recorders=[rec], **kw)
    analysis.analyze(duration, dt)
    return np.array(rec.t), np.array(rec.u), analysis


def harmonic_modal(t, omega, zeta, force, w):
    """Exact response of a unit-mass modal oscillator to force sin(w t), from rest."""
    r = w / omega
    den = (1 - r**2) ** 2 + (2 * zeta * r) ** 2
    st = force / omega**2
    c, d = st * (1 - r**2) / den, st * (-2 * zeta * r) / den
    wd = omega * math.sqrt(1 - zeta**2)
    b = (zeta * omega * -d - c * w) / wd
    return (np.exp(-zeta * omega * t) * (-d * np.cos(wd * t) + b * np.sin(wd * t))
            + c * np.sin(w * t) + d * np.cos(w * t))


def nigam_jennings(omega, zeta, p, dt):
    """Exact response of u'' + 2 zeta omega u' + omega^2 u = p(t), p piecewise linear between
    samples (Chopra, Dynamics of Structures, Table 5.2.1); from rest."""
    k, wd = omega**2, omega * math.sqrt(1 - zeta**2)
    e, s, c = math.exp(-zeta * omega * dt), math.sin(wd * dt), math.cos(wd * dt)
    q = zeta / math.sqrt(1 - zeta**2)
    a = e * (q * s + c)
    b = e * s / wd
    cc = (2 * zeta / (omega * dt) + e * (((1 - 2 * zeta**2) / (wd * dt) - q) * s
                                         - (1 + 2 * zeta / (omega * dt)) * c)) / k
    dd = (1 - 2 * zeta / (omega * dt) + e * ((2 * zeta**2 - 1) / (wd * dt) * s
                                             + 2 * zeta / (omega * dt) * c)) / k
    a1 = -e * omega / math.sqrt(1 - zeta**2) * s
    b1 = e * (c - q * s)
    c1 = (-1 / dt + e * ((omega / math.sqrt(1 - zeta**2) + q / dt) * s + c / dt)) / k
    d1 = (1 - e * (q * s + c)) / (k * dt)
    u, v = np.zeros(len(p)), np.zeros(len(p))
    for i in range(len(p) - 1):
        u[i + 1] = a * u[i] + b * v[i] + cc * p[i] + dd * p[i + 1]
        v[i + 1] = a1 * u[i] + b1 * v[i] + c1 * p[i] + d1 * p[i + 1]
    return u


def test_nigam_jennings_reference_is_exact_for_a_step():
    omega, zeta, dt = 10.0, 0.05, 0.05
    t = np.arange(200) * dt
    u = nigam_jennings(omega, zeta, np.where(t > 0, 1.0, 0.0), dt)
    wd = omega * math.sqrt(1 - zeta**2)
    # the ramp over the first interval makes it a ramp-then-hold load: compare after it via
    # the response to two ramps (superposition of exact ramp responses)
    def ramp(t):
        tt = np.maximum(t, 0.0)
        return (tt - 2 * zeta / omega + np.exp(-zeta * omega * tt) * (
            2 * zeta / omega * np.cos(wd * tt) - (1 - 2 * zeta**2) / wd * np.sin(wd * tt))
        ) / (omega**2 * dt)
    np.testing.assert_allclose(u, ramp(t) - ramp(t - dt), atol=1e-12)


def test_harmonic_load_equals_modal_superposition():
    omega, phi = modes()
    zeta = 0.05
    damping = Rayleigh.from_ratios(zeta, omega[0], omega[2])
    w = 0.8 * omega[0]
    model = shear_building()
    model.pattern("p", series=Sine(2 * math.pi / w)).load(3, fx=10.0)
    t, u, _ = run(model, 3.0, 0.001, damping=damping)
    ratios = Rayleigh.ratio(damping.alpha_m, damping.beta_k, omega)
    assert ratios[1] < zeta  # the middle mode is less damped: a real check of C
    force = phi.T @ np.array([0.0, 0.0, 10.0])
    exact = sum(np.outer(harmonic_modal(t, omega[i], ratios[i], force[i], w), phi[:, i])
                for i in range(3))
    assert np.max(np.abs(u - exact)) <= 2e-3 * np.max(np.abs(exact))


@pytest.mark.parametrize("kind", ["rayleigh", "modal"])
def test_el_centro_equals_modal_superposition(kind):
    """4 s of El Centro 180 at dt = 0.002 s (5 analysis steps per record step)."""
    omega, phi = modes()
    zeta = 0.05
    if kind == "rayleigh":
        damping = Rayleigh.from_ratios(zeta, omega[0], omega[1])
        ratios = Rayleigh.ratio(damping.alpha_m, damping.beta_k, omega)
    else:
        damping, ratios = ModalDamping(zeta), np.full(3, zeta)
    model = shear_building()
    gm = el_centro("180")
    model.uniform_excitation("x", gm, g=G_M)
    dt = 0.002
    t, u, analysis = run(model, 4.0, dt, damping=damping, energy=True)
    if kind == "modal":
        np.testing.assert_allclose(np.sort(analysis.damping.omega), omega, rtol=1e-10)
    ag = gm.in_model_units(G_M)(np.concatenate([[0.0], t]))
    gamma = phi.T @ MASSES  # participation of each mode (phi mass-normalized)
    exact = sum(np.outer(nigam_jennings(omega[i], ratios[i], -gamma[i] * ag, dt)[1:],
                         phi[:, i]) for i in range(3))
    assert np.max(np.abs(u - exact)) <= 1e-2 * np.max(np.abs(exact))
    # energy: viscous damping work balances the input with average acceleration
    assert analysis.energy.balance_error < 1e-8
    assert analysis.energy.current["damping"] > 0.3 * analysis.energy.current["input"]


class BaseDisplacement(TimeSeries):
    """u_g = U (1 - cos w t): zero initial ground velocity, a_g = U w^2 cos w t."""

    def __init__(self, amplitude, w, order=0):
        self.a, self.w, self.order = amplitude, w, order

    def __call__(self, t):
        t = np.asarray(t, float)
        if self.order == 2:
            return self.a * self.w**2 * np.cos(self.w * t)
        return self.a * (1 - np.cos(self.w * t))

    def derivative(self, t):
        return self.a * self.w * np.sin(self.w * np.asarray(t, float))


def offset_mass_model(imposed=None):
    """Cantilever column with a rigid arm (rigid_beam) carrying an offset mass."""
    m = Model(ndm=2)
    m.node(1, 0.0, 0.0)
    m.node(2, 0.0, 3.0)
    m.node(3, 1.5, 3.8)
    if imposed is None:
        m.fix(1)
    else:
        m.fix(1, "uy", "rz")
        m.pattern("ground", series=imposed).impose(1, ux=1.0)
    m.element("elastic_beam_2d", 1, (1, 2), E=2.0e8, A=0.01, Iz=2.0e-5)
    m.rigid_beam(2, 3)
    m.mass(2, 2.0, rz=0.5)
    m.mass(3, 3.0)
    return m


def test_influence_vector_is_a_rigid_translation_through_constraints():
    m = offset_mass_model()
    d = m.domain()
    for direction in (0, 1):
        r = d.influence_vector(direction)
        full = d.full_vector(r).reshape(-1, 3)
        expected = np.zeros((3, 3))
        expected[1:, direction] = 1.0  # node 1 is fixed (prescribed), nodes 2 and 3 move
        np.testing.assert_allclose(full, expected, atol=1e-14)
        assert r @ (d.mass_matrix() @ r) == pytest.approx(5.0)  # total translational mass
    building = Model(ndm=3)
    add_superstructure(building, fixed_base=True)
    d = building.domain()
    for direction in (0, 1, 2):
        full = d.full_vector(d.influence_vector(direction)).reshape(-1, 6)
        roof = [d.node_index[t] for t in (111, 112, 113, 114)]  # master and rigid-beam slaves
        np.testing.assert_allclose(full[roof], np.eye(6)[direction][None, :].repeat(4, 0),
                                   atol=1e-12)


def test_relative_formulation_matches_imposed_base_motion():
    """Uniform excitation (relative) vs the same ground motion imposed at the support."""
    w, amp, dt, duration = 2 * math.pi * 1.5, 0.02, 0.002, 2.0
    rel = offset_mass_model()
    rel.uniform_excitation("x", BaseDisplacement(amp, w, order=2))
    ab = offset_mass_model(BaseDisplacement(amp, w))
    out = {}
    for name, model in (("rel", rel), ("abs", ab)):
        hist = []

        class Rec:
            def record(self, d, hist=hist):
                hist.append([d.node_values("disp", 3, "ux") - d.node_values("disp", 1, "ux"),
                             d.node_values("disp", 3, "uy"), d.node_values("disp", 2, "rz")])
        TransientAnalysis(model, recorders=[Rec()]).analyze(duration, dt)
        out[name] = np.array(hist)
    scale = np.max(np.abs(out["rel"]), axis=0)
    assert np.all(scale > 0)
    # both O(dt^2): the imposed history is sampled as u_g, the excitation as a_g (5.9e-5)
    assert np.all(np.max(np.abs(out["rel"] - out["abs"]), axis=0) <= 5e-4 * scale)
