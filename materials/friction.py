"""Friction coefficient laws mu(speed), vectorized over elements.

A law holds one value per element (arrays of shape ``(n,)``) and maps the sliding speeds
``(n,)`` (length/time, the magnitude of the sliding velocity; the sign is ignored) to the
coefficient and its derivative with respect to the speed::

    mu, dmu_dspeed = law.coefficient(speed)

The friction force itself (coefficient x normal force, and its direction) belongs to the
element or hysteresis model that uses the law.
"""

from __future__ import annotations

import numpy as np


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
        # the constant factors of `coefficient`, once (it runs in every Newton iteration)
        self._neg_rate = -self.rate
        self._span = self.mu_fast - self.mu_slow
        self._rate_span = self.rate * self._span

    @property
    def constant(self) -> bool:
        """True when no element's coefficient depends on the speed."""
        return bool(np.all((self.mu_fast == self.mu_slow) | (self.rate == 0.0)))

    def coefficient(self, speed):
        decay = np.exp(self._neg_rate * np.abs(speed))
        return self.mu_fast - self._span * decay, self._rate_span * decay
