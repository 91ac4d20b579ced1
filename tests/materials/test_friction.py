"""Friction coefficient laws against spec eq. 12, evaluated by hand."""

import math

import numpy as np
from fem.materials.friction import Coulomb, VelocityDependent


def test_velocity_dependent_matches_eq12_at_given_speeds():
    fmin, fmax, a = 0.02, 0.04, 0.112  # series element 2 of the paper (s/mm)
    speeds = np.array([0.0, 1.0, 10.0, 1.0 / a, 50.0, 400.0, -10.0])
    law = VelocityDependent(np.full(7, fmin), np.full(7, fmax), np.full(7, a))
    mu, dmu = law.coefficient(speeds)
    hand = [fmax - (fmax - fmin) * math.exp(-a * abs(v)) for v in speeds]
    assert np.allclose(mu, hand, rtol=1e-14, atol=0)
    assert mu[0] == fmin
    assert abs(mu[3] - (fmax - (fmax - fmin) / math.e)) < 1e-15
    assert abs(mu[5] - fmax) < 1e-15
    assert mu[6] == mu[2]  # the law sees the speed, not the sign


def test_velocity_dependent_derivative_matches_finite_differences():
    law = VelocityDependent([0.01, 0.06], [0.02, 0.13], [0.05, 0.11])
    speed = np.array([3.0, 17.0])
    h = 1e-6
    fd = (law.coefficient(speed + h)[0] - law.coefficient(speed - h)[0]) / (2 * h)
    assert np.allclose(law.coefficient(speed)[1], fd, rtol=1e-7)


def test_constant_laws():
    mu, dmu = Coulomb(0.05).coefficient(np.array([0.0, 2.0, 300.0]))
    assert np.array_equal(mu, [0.05] * 3) and not dmu.any()
    law = VelocityDependent([0.03, 0.03], [0.03, 0.08], [1.0, 0.0])
    assert law.constant
    assert np.array_equal(law.coefficient(np.array([5.0, 5.0]))[0], [0.03, 0.03])
    assert not VelocityDependent([0.03], [0.08], [0.1]).constant
