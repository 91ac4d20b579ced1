"""Generalized-alpha (Chung & Hulbert 1993) against its closed-form amplification matrix.

The reference is the method's own recurrence for an undamped SDOF written out by hand here
(3x3 linear system in (q, v dt, a dt^2), Omega = omega dt), independent of the integrator code
and of the domain; the integrator's amplification matrix is measured by stepping the real
analysis from unit states.
"""

import math

import numpy as np
import pytest
from fem.integrators.generalized_alpha import GeneralizedAlpha
from fem.integrators.hht import HHT

from fem import Constant, Sine
from fem.algorithms import Newton
from fem.damping import Rayleigh
from fem.errors import ModelError
from fem.linsolve import LinearSolver
from fem.transient import TransientAnalysis
from tests.sdof import line_model

K, M = 40.0, 0.1  # omega = 20 rad/s
OMEGA = math.sqrt(K / M)
T = 2 * math.pi / OMEGA


def closed_form(rho: float, w: float) -> np.ndarray:
    """Amplification matrix of x = (q, v dt, a dt^2), undamped SDOF, Omega = w (by hand):
    (1-am) a1 + am a0 + W^2 ((1-af) q1 + af q0) = 0 with Newmark's q1, v1."""
    am, af = (2 * rho - 1) / (rho + 1), rho / (rho + 1)
    g, b = 0.5 - am + af, 0.25 * (1 - am + af) ** 2
    lhs = np.array([[w * w * (1 - af), 0, 1 - am], [1, 0, -b], [0, 1, -g]])
    rhs = np.array([[-w * w * af, 0, -am], [1, 1, 0.5 - b], [0, 1, 1 - g]])
    return np.linalg.solve(lhs, rhs)


def sdof(series=None):
    m = line_model(M)
    m.element("truss", 1, (1, 2), E=K, A=1.0)
    if series is not None:
        m.pattern("p", series=series).load(2, fx=1.0)
    return m


def measured(integrator, omega_dt: float) -> np.ndarray:
    """One step of the analysis from each unit state (q, v dt, a dt^2)."""
    d = sdof().domain()
    dt = omega_dt / OMEGA
    scale = np.array([1.0, dt, dt * dt])
    cols = []
    for state in np.eye(3):
        d.committed.q[:], d.committed.qd[:], d.committed.qdd[:] = state / scale
        d.revert()
        integrator.attach(d)
        integrator.start(solve_acceleration=False)
        integrator.new_step(dt)
        Newton().solve(integrator, LinearSolver())
        integrator.commit()
        cols.append(np.array([d.committed.q[0], d.committed.qd[0], d.committed.qdd[0]]) * scale)
        d.reset_time(0.0)
    return np.array(cols).T


def radius(a: np.ndarray) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(a))))


@pytest.mark.parametrize("rho", [0.0, 0.5, 0.8, 1.0])
@pytest.mark.parametrize("omega_dt", [0.3, 3.0, 1e3])
def test_amplification_matrix_is_the_closed_form(rho, omega_dt):
    np.testing.assert_allclose(measured(GeneralizedAlpha(rho), omega_dt),
                               closed_form(rho, omega_dt), rtol=1e-8, atol=1e-10)


@pytest.mark.parametrize("rho", [0.0, 0.3, 0.5, 0.8, 1.0])
def test_spectral_radius_at_large_dt_over_period_is_rho_inf(rho):
    """At dt/T = 1.6e5 the three roots meet at -rho_inf (a defective triple root: the
    radius, of the closed form too, is off by ~Omega^(-2/3) = 1e-4 here)."""
    r = radius(measured(GeneralizedAlpha(rho), 1e6))
    assert r == pytest.approx(rho, abs=1e-3)  # the claim
    assert r == pytest.approx(rho, abs=2e-4)  # regression: 2x the closed form's 1e-4


@pytest.mark.parametrize("rho", [0.5, 0.8])
def test_dissipation_grows_with_frequency_and_spares_resolved_modes(rho):
    radii = [radius(measured(GeneralizedAlpha(rho), w)) for w in (0.05, 0.5, 5.0, 50.0)]
    assert all(r <= 1 + 1e-12 for r in radii)
    assert np.all(np.diff(radii) < 0)
    assert radii[0] > 0.9999


class Trace:
    """Committed (time, q) of every step."""

    def __init__(self):
        self.rows = []

    def record(self, d):
        self.rows.append((d.committed.time, d.committed.q[0]))


def response(model, integrator, duration, dt, **kw):
    trace = Trace()
    TransientAnalysis(model, integrator, recorders=[trace], **kw).analyze(duration, dt)
    return np.array(trace.rows).T


def free_vibration_period(integrator, dt, periods=40):
    t, u = response(sdof(Constant()), integrator, periods * T, dt)
    x = u - 1.0 / K
    up = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    crossings = t[up] - x[up] * dt / (x[up + 1] - x[up])
    return (crossings[-1] - crossings[0]) / (len(crossings) - 1)


@pytest.mark.parametrize("rho", [0.5, 0.8])
def test_period_error_is_that_of_the_principal_root(rho):
    """Free vibration about P/k at dt = T/10: T_bar / T = Omega / arg(lambda_1)."""
    w = OMEGA * T / 10
    lam = np.linalg.eigvals(closed_form(rho, w))
    principal = lam[np.argmax(lam.imag)]  # the complex pair; the spurious root is real
    expected = w / np.angle(principal)
    got = free_vibration_period(GeneralizedAlpha(rho), T / 10) / T
    assert got == pytest.approx(expected, rel=1e-3)  # the claim
    assert got == pytest.approx(expected, rel=3e-5)  # regression: 1.1e-5 achieved (crossings)
    assert got - 1 > 0.03  # a real elongation, not a vanishing effect


def step_exact(t):
    return (1 - np.cos(OMEGA * t)) / K


def test_second_order_accuracy():
    errors = []
    for dt in (T / 50, T / 100, T / 200):
        t, u = response(sdof(Constant()), GeneralizedAlpha(0.8), 2 * T, dt)
        errors.append(np.max(np.abs(u - step_exact(t))))
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    np.testing.assert_allclose(ratios, 4.0, rtol=0.05)


def test_hht_is_the_special_case_alpha_m_zero():
    """Rate-dependent friction under a ground motion with Rayleigh damping: alpha_m = 0,
    alpha_f = -alpha gives HHT step for step (a second, separately written method)."""
    def run(integrator):
        m = line_model(1.0)
        m.element("test_friction_spring", 1, (1, 2), k=2.0e3, fy=1.0, fy_fast=1.6, rate=5.0)
        m.uniform_excitation("x", Sine(0.8, amplitude=2.5))
        return response(m, integrator, 2.0, 0.004, damping=Rayleigh(alpha_m=0.3))[1]

    hht = run(HHT(-0.1))
    ga = run(GeneralizedAlpha(alpha_m=0.0, alpha_f=0.1))
    assert np.max(np.abs(hht)) > 0.05
    np.testing.assert_allclose(ga, hht, rtol=0, atol=1e-9 * np.max(np.abs(hht)))


def test_bad_parameters_are_named():
    with pytest.raises(ModelError, match="rho_inf must be in"):
        GeneralizedAlpha(1.5)
    with pytest.raises(ModelError, match="alpha_m <= alpha_f"):
        GeneralizedAlpha(alpha_m=0.3, alpha_f=0.1)
    with pytest.raises(ModelError, match="both alpha_m and alpha_f"):
        GeneralizedAlpha(alpha_m=0.3)
