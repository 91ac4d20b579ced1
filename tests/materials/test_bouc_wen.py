"""Implicit Bouc-Wen (spec eq. 17) and its coupled biaxial form, against independent references.

References: the backward-Euler equations themselves (unreduced), finite differences of the
step, the closed form Z = tanh(u/uy) of monotonic loading, and the ODE integrated by scipy.
"""

import re

import numpy as np
import pytest
from fem.materials.bouc_wen import BoucWen, backward_euler_step
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from fem.errors import ElementError

UY, A, GAMMA, BETA = 0.01, 1.0, 0.9, 0.1


def be_residual(z, z_c, du, uy, a, gamma, beta, eta):
    """uy (Z - Zc) - A du + |Z|^(eta-2) Z [gamma sum|Z_j du_j| + beta Z.du], unreduced."""
    zn = np.linalg.norm(z, axis=1)
    g = np.where(zn > 0, zn, 1.0) ** (eta - 2) * (zn > 0)
    s = gamma * np.sum(np.abs(z * du), axis=1) + beta * np.sum(z * du, axis=1)
    return uy * (z - z_c) - a * du + (g * s)[:, None] * z


def random_states(rng, n, m, scale):
    z_c = rng.uniform(-1, 1, (n, m))
    z_c /= np.maximum(1.0, np.linalg.norm(z_c, axis=1))[:, None]
    du = scale * rng.standard_normal((n, m)) * 10.0 ** rng.uniform(-3, 2, (n, 1))
    return z_c, du


@pytest.mark.parametrize("m", [1, 2])
@pytest.mark.parametrize("eta", [1.0, 1.5, 2.0, 3.0])
def test_step_solves_the_backward_euler_equations(m, eta):
    rng = np.random.default_rng(1)
    n = 400
    z_c, du = random_states(rng, n, m, UY)
    z, _, ok = backward_euler_step(z_c, du, UY, A, GAMMA, BETA, eta)
    assert ok.all()
    res = be_residual(z, z_c, du, UY, A, GAMMA, BETA, eta)
    scale = UY + A * np.abs(du).max(axis=1)
    assert np.max(np.abs(res) / scale[:, None]) < 1e-11
    assert np.max(np.linalg.norm(z, axis=1)) <= 1.0 + 1e-12


@pytest.mark.parametrize("m", [1, 2])
@pytest.mark.parametrize("eta", [1.0, 2.0, 3.0])
def test_step_tangent_matches_finite_differences(m, eta):
    rng = np.random.default_rng(2)
    n = 200
    z_c, du = random_states(rng, n, m, UY)
    # include reversals: committed near the bound, increment pointing back
    z_c[:50] = 0.999 * np.sign(rng.standard_normal((50, m))) / np.sqrt(m)
    du[:50] = -0.3 * UY * z_c[:50]
    _, dz, _ = backward_euler_step(z_c, du, UY, A, GAMMA, BETA, eta)
    h = 1e-7 * UY
    for j in range(m):
        e = np.zeros(m)
        e[j] = h
        zp = backward_euler_step(z_c, du + e, UY, A, GAMMA, BETA, eta)[0]
        zm = backward_euler_step(z_c, du - e, UY, A, GAMMA, BETA, eta)[0]
        fd = (zp - zm) / (2 * h)
        assert np.allclose(dz[:, :, j], fd, rtol=1e-5, atol=1e-5 * A / UY)


def test_monotonic_loading_follows_tanh():
    """eta = 2, A = gamma + beta = 1, loading from Z = 0: uy dZ/du = 1 - Z^2, Z = tanh(u/uy)."""
    bw = BoucWen(UY)
    u_path = np.linspace(0.0, 3.0 * UY, 3001)[1:]
    z = []
    for u in u_path:
        z.append(bw.set_trial([[u]])[0][0, 0])
        bw.commit_state()
    assert np.max(np.abs(np.array(z) - np.tanh(u_path / UY))) < 1e-3  # first-order steps


def park_wen_rate(z, udot, uy, a, gamma, beta):
    """dZ/dt of 3D-BASIS in its matrix form (Nagarajaiah et al. 1991), eta = 2."""
    zx, zy = z
    sx, sy = np.sign(udot[0] * zx), np.sign(udot[1] * zy)
    omega = np.array([[zx * zx * (gamma * sx + beta), zx * zy * (gamma * sy + beta)],
                      [zx * zy * (gamma * sx + beta), zy * zy * (gamma * sy + beta)]])
    return (a * np.eye(2) - omega) @ udot / uy


def test_biaxial_steps_converge_to_the_park_wen_ode():
    """A figure-eight path; small implicit steps against scipy's integration of the ODE."""
    amp, period = 3.0 * UY, 1.0

    def path(t):
        w = 2 * np.pi / period
        return np.array([amp * np.sin(w * t), amp * np.sin(2 * w * t)])

    def rate(t):
        w = 2 * np.pi / period
        return np.array([amp * w * np.cos(w * t), 2 * amp * w * np.cos(2 * w * t)])

    ref = solve_ivp(lambda t, z: park_wen_rate(z, rate(t), UY, A, GAMMA, BETA), (0, period),
                    [0.0, 0.0], rtol=1e-10, atol=1e-12, dense_output=True, max_step=1e-3)
    bw = BoucWen(UY, ndim=2)
    times = np.linspace(0, period, 20001)[1:]
    err = 0.0
    for t in times:
        z = bw.set_trial(path(t)[None])[0][0]
        bw.commit_state()
        err = max(err, np.max(np.abs(z - ref.sol(t))))
    assert err < 1e-3  # first order: 3.6e-3 with 2000 steps, 3.6e-4 with 20000


def test_huge_steps_converge_for_any_eta():
    du = np.array([[1e6 * UY, -3e5 * UY], [1e-9 * UY, 0.0], [-50 * UY, 50 * UY]])
    z_c = np.array([[0.0, 0.0], [0.6, -0.8], [0.99, 0.0]])
    for eta in (1.0, 2.0, 4.0):
        z, dz, ok = backward_euler_step(z_c, du, UY, A, GAMMA, BETA, eta)
        assert ok.all() and np.all(np.isfinite(dz))
        assert np.max(np.linalg.norm(z, axis=1)) <= 1.0 + 1e-12
        assert np.allclose(be_residual(z, z_c, du, UY, A, GAMMA, BETA, eta), 0.0,
                           atol=1e-10 * np.abs(du).max())


def test_failed_local_iteration_raises_naming_the_element():
    bw = BoucWen([UY, UY], eta=[2.0, 3.0], ndim=2, tags=[11, 42], owner="fp_link",
                 max_iter=1)
    with pytest.raises(ElementError) as info:
        bw.set_trial([[5 * UY, 0.0], [5 * UY, 2 * UY]])
    assert info.value.tags == (42,)
    assert "42" in str(info.value) and "du=" in str(info.value) and "fp_link" in str(info.value)


def test_trial_state_comes_from_the_committed_state():
    bw = BoucWen([UY, 2 * UY], ndim=2)
    bw.set_trial([[0.05, 0.0], [0.0, 0.02]])
    bw.commit_state()
    a, b = np.array([[0.03, 0.01], [0.01, 0.0]]), np.array([[0.0, -0.02], [0.04, 0.04]])
    first = bw.set_trial(a)[0].copy()
    bw.set_trial(b)
    assert np.array_equal(bw.set_trial(a)[0], first)
    bw.set_trial(a)
    bw.revert_to_last_commit()
    fresh = BoucWen([UY, 2 * UY], ndim=2)
    fresh.set_trial([[0.05, 0.0], [0.0, 0.02]])
    fresh.commit_state()
    assert np.array_equal(bw.set_trial(b)[0], fresh.set_trial(b)[0])


def test_reset_gives_zero_and_commits_it():
    bw = BoucWen(UY)
    z, dz = bw.set_trial([[0.1]], reset=np.array([True]))
    assert z[0, 0] == 0.0 and dz[0, 0, 0] == 0.0
    bw.commit_state()
    assert bw.set_trial([[0.1]])[0][0, 0] == 0.0  # no increment since the reset


steps = st.lists(st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False), min_size=1,
                 max_size=40)


@settings(max_examples=60, deadline=None)
@given(path_x=steps, path_y=steps, eta=st.sampled_from([1.0, 1.5, 2.0, 3.0]))
def test_z_stays_inside_the_unit_circle_for_random_paths(path_x, path_y, eta):
    n = min(len(path_x), len(path_y))
    uni, bi = BoucWen(UY, eta=eta), BoucWen(UY, eta=eta, ndim=2)
    ux = np.cumsum(np.array(path_x[:n]) * UY)
    uy = np.cumsum(np.array(path_y[:n]) * UY)
    for x, y in zip(ux, uy, strict=True):
        z1 = uni.set_trial([[x]])[0]
        z2 = bi.set_trial([[x, y]])[0]
        uni.commit_state()
        bi.commit_state()
        assert abs(z1[0, 0]) <= 1.0 + 1e-12
        assert np.linalg.norm(z2[0]) <= 1.0 + 1e-12


def test_bad_constants_are_refused():
    with pytest.raises(ValueError, match=re.escape("gamma >= |beta|")):
        BoucWen(UY, gamma=0.1, beta=0.9)
    with pytest.raises(ValueError, match="uy > 0"):
        BoucWen(0.0)


def test_overflowing_closed_form_step_raises_naming_the_element():
    bw = BoucWen([UY, UY], ndim=2, tags=[7, 9], owner="fp_link")
    with pytest.raises(ElementError) as info:
        bw.set_trial([[0.0, 0.0], [1e300, 1e300]])
    assert info.value.tags == (9,)
