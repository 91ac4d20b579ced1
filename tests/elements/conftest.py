"""Helpers for element tests: build a group directly, and finite-difference its forces."""

import numpy as np
import pytest

from fem import registry


def build_group(type_name, coords, params, ndm, tags=None):
    """A group of `type_name` with one element per entry of `coords` (n, 2, ndm) / `params`."""
    cls = registry.get(type_name)
    ndf = {2: 3, 3: 6}[ndm]
    coords = np.asarray(coords, float)
    if isinstance(params, dict):
        params = [params] * len(coords)
    full = [cls.check_params(dict(p), ndm, ndf) for p in params]
    tags = list(range(1, len(coords) + 1)) if tags is None else tags
    group = registry.create(type_name, tags, full, ndm, ndf)
    group.set_domain(coords)
    return group


def fd_jacobian(group, u, v, which="u", h=1e-7):
    """Central differences of the resisting force w.r.t. u or v, all elements at once."""
    n, m = u.shape
    jac = np.zeros((n, m, m))
    for j in range(m):
        d = np.zeros_like(u)
        d[:, j] = h
        group.update(*((u + d, v) if which == "u" else (u, v + d)))
        fp = group.resisting_force().copy()
        group.update(*((u - d, v) if which == "u" else (u, v - d)))
        fm = group.resisting_force().copy()
        jac[:, :, j] = (fp - fm) / (2 * h)
    group.update(u, v)
    return jac


def assert_tangents(group, u, v, rtol=1e-6, h=1e-7, h_v=1e-4):
    """K = dF/du and C = dF/dv of every element equal finite differences, element by element.

    Each element's error is measured against its largest entry, plus the round-off that
    central differences with step h can resolve (of the force, and of the perturbed variable).
    """
    group.update(u, v)
    k = group.tangent_stiffness().copy()
    c = group.damping()
    c = None if c is None else c.copy()
    eps = np.finfo(float).eps
    force = np.max(np.abs(group.resisting_force()), axis=1)[:, None, None]
    for which, analytic, step, x in (("u", k, h, u), ("v", c, h_v, v)):
        fd = fd_jacobian(group, u, v, which, step)
        noise = 1e3 * eps * force / step
        if analytic is None:
            assert np.all(np.abs(fd) <= noise), f"damping() is None but dF/d{which} is not zero"
            continue
        scale = np.max(np.abs(fd), axis=(1, 2))[:, None, None]
        resolution = 10 * eps * np.max(np.abs(x), axis=1)[:, None, None] / step
        err = np.abs(analytic - fd) / ((rtol + resolution) * scale + noise)
        assert np.max(err) <= 1.0, (which, np.unravel_index(np.argmax(err), err.shape),
                                    float(np.max(np.abs(analytic - fd) / scale)))


@pytest.fixture
def rng():
    return np.random.default_rng(20240613)


@pytest.fixture
def build():
    return build_group


@pytest.fixture
def check_tangents():
    return assert_tangents
