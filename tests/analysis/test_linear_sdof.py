"""Linear SDOF: Newmark and HHT against exact solutions and their known numerical properties."""

import math

import numpy as np
import pytest
from fem.integrators.hht import HHT
from fem.integrators.newmark import Newmark

from fem import Constant, Sine
from fem.algorithms import Newton
from fem.damping import Rayleigh
from fem.linsolve import LinearSolver
from fem.transient import TransientAnalysis
from tests.sdof import line_model

K, M = 40.0, 0.1  # omega = 20 rad/s
OMEGA = math.sqrt(K / M)
T = 2 * math.pi / OMEGA


def sdof(load_series=None, p0=1.0):
    """Mass M on a truss of stiffness K along X (node 2), optional load p0 x series."""
    m = line_model(None)
    m.element("truss", 1, (1, 2), E=K, A=1.0)
    m.mass(2, M)
    if load_series is not None:
        m.pattern("p", series=load_series).load(2, fx=p0)
    return m


def run(model, duration, dt, history, **kw):
    rec = history(2)
    TransientAnalysis(model, recorders=[rec], **kw).analyze(duration, dt)
    return rec.arrays()


def step_exact(t, zeta, p0=1.0):
    wd = OMEGA * math.sqrt(1 - zeta**2)
    return p0 / K * (1 - np.exp(-zeta * OMEGA * t) * (np.cos(wd * t) + zeta / math.sqrt(
        1 - zeta**2) * np.sin(wd * t)))


def harmonic_exact(t, zeta, w, p0=1.0):
    """p0 sin(w t) from rest (Chopra, Dynamics of Structures, eq. 3.2.1-3.2.4)."""
    r = w / OMEGA
    den = (1 - r**2) ** 2 + (2 * zeta * r) ** 2
    c, d = p0 / K * (1 - r**2) / den, p0 / K * (-2 * zeta * r) / den
    wd = OMEGA * math.sqrt(1 - zeta**2)
    a = -d
    b = (zeta * OMEGA * a - c * w) / wd
    return (np.exp(-zeta * OMEGA * t) * (a * np.cos(wd * t) + b * np.sin(wd * t))
            + c * np.sin(w * t) + d * np.cos(w * t))


@pytest.mark.parametrize("zeta", [0.0, 0.05])
def test_step_load_matches_exact(zeta, history):
    damping = Rayleigh.mass_proportional(zeta, T) if zeta else None
    t, u = run(sdof(Constant()), 3 * T, T / 400, history, damping=damping)
    exact = step_exact(t, zeta)
    # Newmark phase error (w dt)^2/12 per radian: 3 periods at T/400 -> ~4e-4 of the peak
    assert np.max(np.abs(u - exact)) <= 1e-3 * np.max(np.abs(exact))


@pytest.mark.parametrize("zeta", [0.0, 0.05])
def test_harmonic_load_matches_exact(zeta, history):
    w = 0.6 * OMEGA
    damping = Rayleigh.stiffness_proportional(zeta, T) if zeta else None
    t, u = run(sdof(Sine(2 * math.pi / w)), 4 * T, T / 400, history, damping=damping)
    exact = harmonic_exact(t, zeta, w)
    assert np.max(np.abs(u - exact)) <= 2e-3 * np.max(np.abs(exact))


def test_average_acceleration_period_error_formula(history):
    """Free vibration about P/k at dt = T/10: T_bar/T = (w dt/2) / atan(w dt/2)."""
    dt = T / 10
    t, u = run(sdof(Constant()), 60 * T, dt, history)
    x = u - 1.0 / K
    up = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    crossings = t[up] - x[up] * dt / (x[up + 1] - x[up])
    measured = (crossings[-1] - crossings[0]) / (len(crossings) - 1) / T
    half = OMEGA * dt / 2
    assert measured == pytest.approx(half / math.atan(half), rel=2e-4)
    assert measured - 1 > 0.03  # the elongation is real (3.2 %), not a vanishing effect


def amplification_matrix(integrator, omega_dt: float) -> np.ndarray:
    """One step from each unit state (q, v, a) of an undamped SDOF: the 3x3 map."""
    model = sdof()
    d = model.domain()
    dt = omega_dt / OMEGA
    solver = LinearSolver()
    cols = []
    for state in np.eye(3):
        d.committed.q[:], d.committed.qd[:], d.committed.qdd[:] = state
        d.revert()
        integrator.attach(d)
        integrator.start(solve_acceleration=False)
        integrator.new_step(dt)
        Newton().solve(integrator, solver)
        integrator.commit()
        cols.append([d.committed.q[0], d.committed.qd[0], d.committed.qdd[0]])
        d.reset_time(0.0)
    return np.array(cols).T


# at alpha = -1/3 the principal roots coincide at infinite frequency (a defective double
# root), so the computed radius carries a square-root-of-perturbation error: looser tolerance
@pytest.mark.parametrize("alpha, tol", [(-0.05, 1e-4), (-0.1, 1e-4), (-0.3, 1e-4),
                                        (-1 / 3, 1e-3)])
def test_hht_spectral_radius_at_high_frequency(alpha, tol):
    rho = np.max(np.abs(np.linalg.eigvals(amplification_matrix(HHT(alpha), 1e5))))
    assert rho == pytest.approx((1 + alpha) / (1 - alpha), abs=tol)


@pytest.mark.parametrize("alpha", [-0.1, -1 / 3])
def test_hht_is_stable_and_dissipative(alpha):
    radii = [np.max(np.abs(np.linalg.eigvals(amplification_matrix(HHT(alpha), w))))
             for w in (0.1, 1.0, 3.0, 10.0, 100.0)]
    assert all(r <= 1 + 1e-12 for r in radii)
    assert np.all(np.diff(radii) < 0)  # dissipation grows with frequency
    assert radii[0] > 0.999  # little effect on well-resolved modes


@pytest.mark.parametrize("omega_dt", [0.1, 1.0, 10.0, 1000.0])
def test_average_acceleration_spectral_radius_is_one(omega_dt):
    rho = np.max(np.abs(np.linalg.eigvals(amplification_matrix(Newmark(), omega_dt))))
    assert rho == pytest.approx(1.0, abs=1e-9)


def test_hht_converges_to_exact_at_second_order(history):
    errors = []
    for dt in (T / 50, T / 100):
        t, u = run(sdof(Constant()), 2 * T, dt, history, integrator=HHT(-0.1))
        errors.append(np.max(np.abs(u - step_exact(t, 0.0))))
    assert errors[0] / errors[1] == pytest.approx(4.0, rel=0.15)
