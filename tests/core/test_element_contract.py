"""Every registered element type honours the plug-in contract (looped over the registry).

Uses each type's `example()`: the tangent equals finite differences of the resisting force
(dF/du, and dF/dv where the type reports damping), trial state is a pure function of the
committed state and the trial kinematics, and revert restores the committed state.
"""

from importlib.metadata import entry_points

import numpy as np
import pytest

from fem import registry

# the product's types (tests may register fixtures of their own at run time)
TYPES = sorted(ep.name for ep in entry_points(group=registry.ENTRY_POINT_GROUP))
SEEDS = (7, 8, 9, 10)  # several random states, so that state-dependent branches are visited


def supported_dims(cls):
    out = []
    for ndm, ndf in ((3, 6), (2, 3)):
        try:
            cls.node_dofs(ndm, ndf)
            cls.example(ndm)
        except ValueError:
            continue
        out.append((ndm, ndf))
    return out


CASES = [(name, ndm, ndf) for name in TYPES for ndm, ndf in supported_dims(registry.get(name))]


def make_group(name, ndm, ndf):
    cls = registry.get(name)
    coords, params, scale = cls.example(ndm)
    full = cls.check_params(params, ndm, ndf)
    group = cls([1], [full], ndm, ndf)
    group.set_domain(np.asarray(coords, float)[None])
    return group, scale


def test_every_type_has_an_example():
    assert TYPES, "no element types registered"
    missing = [n for n in TYPES if not supported_dims(registry.get(n))]
    assert not missing, f"element types without a usable example(): {missing}"


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name,ndm,ndf", CASES)
def test_tangent_matches_finite_differences(name, ndm, ndf, seed):
    group, scale = make_group(name, ndm, ndf)
    rng = np.random.default_rng(seed)
    u0 = scale * rng.uniform(-1, 1, (1, group.nedof))
    v0 = scale * rng.uniform(-1, 1, (1, group.nedof))
    group.update(u0, v0)
    k, c = group.tangent_stiffness().copy(), group.damping()
    h = 1e-6 * scale
    for which, analytic in (("u", k), ("v", c)):
        if analytic is None:
            continue
        fd = np.zeros_like(analytic)
        for j in range(group.nedof):
            du = np.zeros_like(u0)
            du[0, j] = h
            args_p = (u0 + du, v0) if which == "u" else (u0, v0 + du)
            args_m = (u0 - du, v0) if which == "u" else (u0, v0 - du)
            group.update(*args_p)
            fp = group.resisting_force().copy()
            group.update(*args_m)
            fm = group.resisting_force().copy()
            fd[:, :, j] = (fp - fm) / (2 * h)
        tol = 1e-6 * max(np.max(np.abs(fd)), 1e-12)
        assert np.max(np.abs(analytic - fd)) <= tol, f"{name} d F / d {which}"


@pytest.mark.parametrize("name,ndm,ndf", CASES)
def test_trial_state_is_pure_and_revert_restores(name, ndm, ndf):
    group, scale = make_group(name, ndm, ndf)
    rng = np.random.default_rng(3)
    a = scale * rng.uniform(-1, 1, (1, group.nedof))
    b = scale * rng.uniform(-1, 1, (1, group.nedof))
    va, vb = a / 0.01, b / 0.01
    group.update(b, vb)
    fresh_f, fresh_k = group.resisting_force().copy(), group.tangent_stiffness().copy()
    group.revert_to_start()
    group.update(a, va)
    group.update(a, va)
    twice = group.resisting_force().copy()
    group.update(a, va)
    assert np.array_equal(group.resisting_force(), twice)
    group.revert_to_last_commit()
    group.update(b, vb)
    assert np.allclose(group.resisting_force(), fresh_f, rtol=1e-12, atol=1e-12)
    assert np.allclose(group.tangent_stiffness(), fresh_k, rtol=1e-12, atol=1e-12)
