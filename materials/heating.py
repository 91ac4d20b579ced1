"""Frictional heating of a sliding surface: the temperature of a steel half-space under a heat flux.

The steel surface heated by a uniform flux q(t) (power per area) over its contact area warms as
the half-space of Carslaw & Jaeger (1959, section 2.9, the flux-boundary solution)::

    T(t) = T0 + sqrt(D / pi) / k  integral_0^t  q(t - s) / sqrt(s) ds                    (1)

D the steel's thermal diffusivity (length^2/time), k its conductivity (power / (length
temperature)); a constant flux gives T - T0 = 2 q sqrt(D t / pi) / k. This is the solution
Kumar, Whittaker & Constantinou (2015) use for the friction of sliding bearings (the source
OpenSees's ``FPBearingPTV`` and ``TripleFrictionPendulumX`` implement, both re-evaluating (1) over
the whole history at every step: O(N^2) in the number of steps).

Here the flux is piecewise constant over the steps (q_n over step n, t_{n-1} .. t_n) and (1) is
evaluated in O(1) per step: the step's own part exactly, q_n 2 sqrt(dt_n), and the rest, where
s >= dt_n, with 1/sqrt(s) replaced by a sum of exponentials sum_l w_l exp(-lambda_l s) fitted
over the analysis' range of s (`fit_inverse_sqrt`). Each term then carries the history in one
number updated recursively (`advance_history`)::

    S_l(n) = exp(-lambda_l dt_n) S_l(n-1) + q_n (1 - exp(-lambda_l dt_n)) / lambda_l
    T_n = T0 + sqrt(D/pi)/k [q_n 2 sqrt(dt_n) + sum_l w_l exp(-lambda_l dt_n) S_l(n-1)]

(the exact integrals of the piecewise-constant flux against each exponential). Error bound: the
fit's largest relative error eps on [s_min, s_max] (`InverseSqrtSum.error`, measured on a grid
of 64 points per e-fold of s; a grid 40 times finer finds no larger error, tests/materials/
test_heating.py) bounds the history part, hence for a flux of one sign
|T_n - T_n,exact| <= eps |T_n,exact - T0| as long as every step is at least s_min long and the
analysis no longer than s_max.

The fit: 1/sqrt(s) = 2/sqrt(pi) integral_0^inf exp(-s x^2) dx, with x = x_s exp(y - exp(-y))
(a double-exponential map at x -> 0, x_s = 1/sqrt(s_max)) and the trapezoidal rule in y with a
step h made smaller until the measured error is below the tolerance (50 terms and an error of
3.8e-6 for a tolerance of 1e-5 over 1e-4 .. 1e4 s; the count grows with log(s_max / s_min)).

`history_integral` and `advance_history` are numba kernels: `surface_temperature` and the
triple FP element's kernel (`fem.materials.triple_fp_surfaces`) share them.

Units: any consistent set. Defaults in kN, mm, s, degrees C: stainless steel's D = 4.44 mm^2/s
(4.44e-6 m^2/s) and k = 0.018 kN/(s C) (18 W/(m C)), the values of Kumar et al. (2015) and of
the OpenSees examples of TripleFrictionPendulumX.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fem.jit import inner, kernel

DIFFUSIVITY_STEEL = 4.44  # mm^2/s
CONDUCTIVITY_STEEL = 0.018  # kN/(s C) = 18 W/(m C)
T_AMBIENT = 20.0  # C


@dataclass(frozen=True)
class InverseSqrtSum:
    """1/sqrt(s) ~ sum_l weights_l exp(-rates_l s) on [s_min, s_max] (time), with largest
    relative error `error` there."""

    rates: np.ndarray
    weights: np.ndarray
    s_min: float
    s_max: float
    error: float

    def __call__(self, s) -> np.ndarray:
        s = np.asarray(s, float)
        return np.exp(-np.multiply.outer(s, self.rates)) @ self.weights

    def relative_error(self, s) -> np.ndarray:
        s = np.asarray(s, float)
        return self(s) * np.sqrt(s) - 1.0

    def step_factors(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """(exp(-lambda dt), (1 - exp(-lambda dt)) / lambda) of a step dt: the decay of each
        term's history and the weight of the step's flux in it."""
        x = self.rates * dt
        return np.exp(-x), -np.expm1(-x) / self.rates


def fit_inverse_sqrt(s_min: float, s_max: float, tol: float = 1e-5) -> InverseSqrtSum:
    """The sum of exponentials for 1/sqrt(s) on [s_min, s_max] (0 < s_min <= s_max) with a
    relative error below `tol` (see the module docstring)."""
    s_min, s_max = float(s_min), float(s_max)
    if not (0.0 < s_min <= s_max < np.inf):
        raise ValueError(f"the range of the exponential fit needs 0 < s_min <= s_max < inf, got "
                         f"s_min={s_min!r}, s_max={s_max!r}")
    if not 1e-12 <= tol < 1.0:
        raise ValueError(f"tolerance of the exponential fit must be in [1e-12, 1), got {tol!r}")
    grid = np.geomspace(s_min, s_max, max(2, int(64 * np.log(s_max / s_min)) + 2))
    x_s, h = 1.0 / np.sqrt(s_max), 0.5
    while True:
        y = np.arange(-8.0, 60.0, h)
        x = x_s * np.exp(y - np.exp(-y))
        weight = 2.0 / np.sqrt(np.pi) * h * x * (1.0 + np.exp(-y))
        # terms below 1e-16 of the sum at s_max, or decayed to below exp(-40) at s_min, drop
        keep = (weight > 1e-16 * x_s) & (s_min * x * x < 40.0)
        fit = InverseSqrtSum(x[keep] ** 2, weight[keep], s_min, s_max, 0.0)
        error = float(np.max(np.abs(fit.relative_error(grid))))
        if error <= tol or h < 0.05:
            return InverseSqrtSum(fit.rates, fit.weights, s_min, s_max, error)
        h *= 0.9


@inner(inline="always")
def history_integral(S, weights, decay) -> float:
    """The history part of (1) at the end of a step, integral over s >= dt of q(t - s) /
    sqrt(s) ds, from the history terms S (L,) of the step's start and the step's decay (L,)."""
    total = 0.0
    for j in range(S.shape[0]):
        total += weights[j] * decay[j] * S[j]
    return total


@inner(inline="always")
def advance_history(S_c, decay, gain, q, S) -> None:
    """S (L,) = the history terms after a step of flux q, from S_c (L,) at its start (S may be
    S_c)."""
    for j in range(S.shape[0]):
        S[j] = decay[j] * S_c[j] + gain[j] * q


@kernel
def _temperatures(flux, dt, rates, weights, scale, T0, out):
    """T (n,) at the ends of the steps of `flux` (n,) and `dt` (n,), scale = sqrt(D/pi)/k."""
    L = rates.shape[0]
    S, decay, gain = np.zeros(L), np.empty(L), np.empty(L)
    last = -1.0
    for n in range(flux.shape[0]):
        if dt[n] != last:
            last = dt[n]
            for j in range(L):
                decay[j] = np.exp(-rates[j] * dt[n])
                gain[j] = -np.expm1(-rates[j] * dt[n]) / rates[j]
        own = flux[n] * 2.0 * np.sqrt(dt[n])
        out[n] = T0 + scale * (own + history_integral(S, weights, decay))
        advance_history(S, decay, gain, flux[n], S)


def surface_temperature(flux, dt, diffusivity, conductivity, T0: float = T_AMBIENT, *,
                        tol: float = 1e-5) -> np.ndarray:
    """Surface temperature at the end of each step of a half-space heated by `flux` (power per
    area, one value per step, constant over it), eq. (1) of the module docstring evaluated in
    O(1) per step. `dt`: the step (time), a number or one per step; `diffusivity` (length^2 /
    time) and `conductivity` (power / (length temperature)) of the steel; `T0` the initial
    temperature; `tol` the relative error of the exponential fit (the error bound: see the
    module docstring)."""
    q, steps = _checked_history(flux, dt)
    D, k, T0 = _checked_material(diffusivity, conductivity, T0)
    out = np.empty(len(q))
    if len(q):
        fit = fit_inverse_sqrt(steps.min(), max(steps.sum(), steps.min()), tol)
        _temperatures(q, steps, fit.rates, fit.weights, np.sqrt(D / np.pi) / k, T0, out)
    return out


def direct_surface_temperature(flux, dt, diffusivity, conductivity,
                               T0: float = T_AMBIENT) -> np.ndarray:
    """Eq. (1) by the direct sum over the history (O(N^2); a reference for checks): the exact
    integral of 1/sqrt(s) over each step of the piecewise-constant flux, T_n = T0 +
    sqrt(D/pi)/k sum_j q_j 2 (sqrt(t_n - t_{j-1}) - sqrt(t_n - t_j))."""
    q, steps = _checked_history(flux, dt)
    D, k, T0 = _checked_material(diffusivity, conductivity, T0)
    t = np.concatenate([[0.0], np.cumsum(steps)])
    out = np.empty(len(q))
    for n in range(len(q)):
        ends = t[n + 1] - t[:n + 2]
        out[n] = 2.0 * q[:n + 1] @ (np.sqrt(ends[:-1]) - np.sqrt(np.maximum(ends[1:], 0.0)))
    return T0 + np.sqrt(D / np.pi) / k * out


def _checked_history(flux, dt) -> tuple[np.ndarray, np.ndarray]:
    try:
        q = np.asarray(flux, float)
    except (TypeError, ValueError):
        raise ValueError(f"heat flux must be an array of numbers, got {flux!r}") from None
    if q.ndim != 1:
        raise ValueError(f"heat flux must be one value per step (1-D), got shape {q.shape}")
    if not np.all(np.isfinite(q)):
        bad = np.flatnonzero(~np.isfinite(q))
        raise ValueError(f"heat flux is not finite at step(s) {bad[:5].tolist()}")
    try:
        steps = np.broadcast_to(np.asarray(dt, float), q.shape)
    except (TypeError, ValueError):
        raise ValueError(f"time step dt must be a number or one per step ({len(q)}), got "
                         f"{np.shape(dt) if not isinstance(dt, str) else repr(dt)}") from None
    if not np.all((steps > 0.0) & np.isfinite(steps)):
        bad = np.flatnonzero(~((steps > 0.0) & np.isfinite(steps)))
        raise ValueError(f"time step dt must be positive and finite, not at step(s) "
                         f"{bad[:5].tolist()} (dt = {steps[bad[:5]].tolist()})")
    return q, np.ascontiguousarray(steps)


def _checked_material(diffusivity, conductivity, T0) -> tuple[float, float, float]:
    values = []
    for name, value in (("diffusivity", diffusivity), ("conductivity", conductivity)):
        try:
            x = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"parameter '{name}' must be a number, got {value!r}") from None
        if not (x > 0.0 and np.isfinite(x)):
            raise ValueError(f"parameter '{name}' must be positive and finite, got {value!r}")
        values.append(x)
    try:
        T0 = float(T0)
    except (TypeError, ValueError):
        raise ValueError(f"parameter 'T0' must be a number, got {T0!r}") from None
    if not np.isfinite(T0):
        raise ValueError(f"parameter 'T0' must be finite, got {T0!r}")
    return values[0], values[1], T0
