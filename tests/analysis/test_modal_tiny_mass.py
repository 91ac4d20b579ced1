"""Modal analysis with tiny placeholder masses (OpenSees models put 1e-10 on DOFs that should
have none): the low modes keep their digits (fem.modal solves through the stiffness factor)."""

from __future__ import annotations

import math

import pytest

from fem import Model, modal_analysis


@pytest.mark.parametrize("eps", [1e-10, 1e-12])
def test_two_springs_with_a_tiny_mass(eps):
    # fixed - k - m=1 - k - m=eps, along x (trusses, y fixed): K = [[2, -1], [-1, 1]] k
    k = 3.0
    m = Model(ndm=2, ndf=2)
    for tag, x in ((1, 0.0), (2, 100.0), (3, 200.0)):
        m.node(tag, x, 0.0)
        m.fix(tag, *(("ux", "uy") if tag == 1 else ("uy",)))
    for tag, (i, j) in enumerate(((1, 2), (2, 3)), 1):
        m.element("truss", tag, (i, j), E=k * 100.0, A=1.0)
    m.mass(2, ux=1.0)
    m.mass(3, ux=eps)
    # eps w^4 - (2 k eps + k) w^2 + k^2 = 0, the smaller root without cancellation
    b = 2 * k * eps + k
    lowest = 2 * k**2 / (b + math.sqrt(b * b - 4 * eps * k**2))
    result = modal_analysis(m, 1)
    assert result.omega[0] ** 2 == pytest.approx(lowest, rel=1e-12)
    shape = result.shapes[0]
    assert shape[1, 0] ** 2 * 1.0 + shape[2, 0] ** 2 * eps == pytest.approx(1.0, rel=1e-12)
