"""The surface temperature of frictional heating (`fem.materials.heating`): the O(1)-per-step
update against the half-space closed forms (Carslaw & Jaeger: constant flux, flux switched off by
superposition) and against the direct O(N^2) integral of the piecewise-constant flux."""

import numpy as np
import pytest
from fem.materials.heating import (
    CONDUCTIVITY_STEEL,
    DIFFUSIVITY_STEEL,
    direct_surface_temperature,
    fit_inverse_sqrt,
    surface_temperature,
)

D, K = DIFFUSIVITY_STEEL, CONDUCTIVITY_STEEL  # mm^2/s, kN/(s C)


def rise(q, t):
    """2 q sqrt(D t / pi) / k: a constant flux q from t = 0 (zero before)."""
    return 2.0 * q * np.sqrt(D * np.maximum(t, 0.0) / np.pi) / K


def test_constant_flux_follows_the_closed_form():
    # 0.05 kN/(mm s) = 50 MW/m^2, a slider at 0.4 m/s, 25 MPa, mu 0.05: 2000 steps of 5 ms
    q, dt, n = 0.05, 0.005, 2000
    t = dt * np.arange(1, n + 1)
    T = surface_temperature(np.full(n, q), dt, D, K, T0=20.0)
    error = np.max(np.abs((T - 20.0) / rise(q, t) - 1.0))
    assert error < 1e-3  # the claim; achieved 2.4e-7
    assert error < 1e-6
    assert T[-1] - 20.0 == pytest.approx(rise(q, 10.0), rel=1e-6)  # 315.8 C after 10 s


def test_flux_switched_off_cools_as_the_superposition():
    """A flux q over [0, t1], zero after: T - T0 = 2 q sqrt(D/pi)/k (sqrt(t) - sqrt(t - t1)),
    through the heating and the cooling, with steps of varying length."""
    rng = np.random.default_rng(3)
    dt = rng.uniform(0.002, 0.01, 3000)
    t = np.cumsum(dt)
    t1 = t[1200]
    q = np.where(t <= t1, 0.03, 0.0)
    T = surface_temperature(q, dt, D, K, T0=15.0)
    exact = rise(0.03, t) - rise(0.03, t - t1)
    error = np.max(np.abs((T - 15.0) / exact - 1.0))
    assert error < 1e-3  # the claim; achieved 1.1e-6
    assert error < 1e-5
    assert exact[-1] < 0.5 * exact[1200]  # it did cool


def test_recursive_update_against_the_direct_integral_within_the_stated_bound():
    """A random flux of one sign: |T - T_direct| <= eps (T_direct - T0) at every step, eps the
    fit's measured relative error (the module's bound); the direct sum is the exact integral
    of the piecewise-constant flux against 1/sqrt(s)."""
    rng = np.random.default_rng(11)
    n, dt = 1500, 0.01
    q = rng.uniform(0.0, 0.08, n) * (rng.uniform(size=n) < 0.6)
    T = surface_temperature(q, dt, D, K)
    Td = direct_surface_temperature(q, dt, D, K)
    eps = fit_inverse_sqrt(dt, n * dt).error
    assert eps < 1e-5
    assert np.all(np.abs(T - Td) <= eps * (Td - 20.0) + 1e-12)
    warm = Td > 20.0
    assert np.max(np.abs(T - Td)[warm] / (Td - 20.0)[warm]) < 1e-6  # achieved 2.2e-7
    # the direct sum itself against the closed form of a constant flux (exact to round-off)
    Tc = direct_surface_temperature(np.full(50, 0.02), 0.1, D, K)
    np.testing.assert_allclose(Tc - 20.0, rise(0.02, 0.1 * np.arange(1, 51)), rtol=1e-12)


def test_fit_error_is_measured_between_its_grid_points():
    fit = fit_inverse_sqrt(1e-4, 1e4, tol=1e-5)
    s = np.geomspace(1e-4, 1e4, 200_001)  # 40 times finer than the fit's own check
    assert np.max(np.abs(fit.relative_error(s))) <= 1.01 * fit.error
    assert fit.error <= 1e-5 and len(fit.rates) <= 60


@pytest.mark.parametrize("call, message", [
    (lambda: surface_temperature([[1.0]], 0.1, D, K), "one value per step"),
    (lambda: surface_temperature([1.0, np.nan], 0.1, D, K), r"not finite at step\(s\) \[1\]"),
    (lambda: surface_temperature([1.0, 2.0], [0.1, 0.0], D, K), "dt must be positive"),
    (lambda: surface_temperature([1.0, 2.0], [0.1, 0.1, 0.1], D, K), "one per step"),
    (lambda: surface_temperature([1.0], 0.1, -1.0, K), "'diffusivity' must be positive"),
    (lambda: surface_temperature([1.0], 0.1, D, "steel"), "'conductivity' must be a number"),
    (lambda: surface_temperature([1.0], 0.1, D, K, T0=np.inf), "'T0' must be finite"),
    (lambda: surface_temperature("hot", 0.1, D, K), "array of numbers"),
    (lambda: fit_inverse_sqrt(1.0, 0.5), "s_min <= s_max"),
])
def test_bad_input_is_named(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_no_steps_no_temperatures():
    assert surface_temperature([], 0.1, D, K).shape == (0,)
