"""Friction coefficient laws mu(speed), vectorized over elements.

A law holds one value per element (arrays of shape ``(n,)``) and maps the sliding speeds
``(n,)`` (length/time, the magnitude of the sliding velocity; the sign is ignored) to the
coefficient and its derivative with respect to the speed::

    mu, dmu_dspeed = law.coefficient(speed)

The friction force itself (coefficient x normal force, and its direction) belongs to the
element or hysteresis model that uses the law. `velocity_dependent` is eq. 12 at one point, for
compiled element kernels.
"""

from __future__ import annotations

import numpy as np

from fem.jit import inner, kernel


@inner
def velocity_dependent(mu_fast, span, rate, speed):
    """(mu, dmu/dspeed) of spec eq. 12 at one point: mu_fast - span exp(-rate |speed|), with
    span = mu_fast - mu_slow."""
    decay = np.exp(-rate * abs(speed))
    return mu_fast - span * decay, rate * span * decay


@kernel
def _velocity_dependent_all(mu_fast, span, rate, speed):
    mu, dmu = np.empty(speed.size), np.empty(speed.size)
    for k in range(speed.size):
        mu[k], dmu[k] = velocity_dependent(mu_fast[k], span[k], rate[k], speed[k])
    return mu, dmu


class FrictionLaw:
    """Base class: ``coefficient(speed) -> (mu, dmu_dspeed)``, both of the shape of `speed`."""

    def coefficient(self, speed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        raise NotImplementedError


class Coulomb(FrictionLaw):
    """Constant coefficient `mu` (single-valued friction)."""

    def __init__(self, mu):
        self.mu = np.asarray(mu, dtype=float)

    def coefficient(self, speed):
        shape = np.shape(speed)
        return np.broadcast_to(self.mu, shape).copy(), np.zeros(shape)


class VelocityDependent(FrictionLaw):
    """mu(v) = mu_fast - (mu_fast - mu_slow) exp(-rate |v|)  (spec eq. 12).

    `mu_slow` (fmin) is the coefficient at vanishing speed, `mu_fast` (fmax) at high speed,
    `rate` (a, time/length, e.g. s/mm) how fast it changes. ``mu_fast == mu_slow`` or
    ``rate == 0`` gives constant friction.
    """

    def __init__(self, mu_slow, mu_fast, rate):
        self.mu_slow = np.asarray(mu_slow, dtype=float)
        self.mu_fast = np.asarray(mu_fast, dtype=float)
        self.rate = np.asarray(rate, dtype=float)
        self.span = self.mu_fast - self.mu_slow

    @property
    def constant(self) -> bool:
        """True when no element's coefficient depends on the speed."""
        return bool(np.all((self.mu_fast == self.mu_slow) | (self.rate == 0.0)))

    def coefficient(self, speed):
        speed = np.asarray(speed, dtype=float)
        arrays = np.broadcast_arrays(self.mu_fast, self.span, self.rate, speed)
        mu, dmu = _velocity_dependent_all(*(np.ascontiguousarray(a).ravel() for a in arrays))
        return mu.reshape(arrays[0].shape), dmu.reshape(arrays[0].shape)
