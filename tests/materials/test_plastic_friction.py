"""Return-mapping friction: a play operator in 1D, radial return on a circle in 2D."""

import numpy as np
from fem.materials.plastic_friction import PlasticFriction
from hypothesis import given, settings
from hypothesis import strategies as st

K, QY = 100.0, 1.0


def play_operator(u_path, k, qy):
    """Independent 1D reference: f = clip(f_prev + k du, -qy, qy) (elastic-perfectly plastic)."""
    f, u_prev, out = 0.0, 0.0, []
    for u in u_path:
        f = min(qy, max(-qy, f + k * (u - u_prev)))
        u_prev = u
        out.append(f)
    return np.array(out)


def test_uniaxial_cycle_equals_the_play_operator():
    u_path = 0.05 * np.sin(np.linspace(0, 4 * np.pi, 801)[1:]) + 0.01 * np.linspace(0, 1, 800)
    pf = PlasticFriction(K)
    f = []
    for u in u_path:
        f.append(pf.set_trial([[u]], np.array([QY]))[0][0, 0])
        pf.commit_state()
    assert np.allclose(f, play_operator(u_path, K, QY), rtol=0, atol=1e-12)
    # the loop encloses 4 qy (D - qy/k) per cycle, D the half-amplitude of the displacement
    assert abs(max(f) - QY) < 1e-12 and abs(min(f) + QY) < 1e-12


def test_circular_orbit_slides_on_the_circle():
    pf = PlasticFriction(K, ndim=2)
    r, theta = 0.5, np.linspace(0, 2 * np.pi, 721)[1:]
    sizes, angles = [], []
    for th in theta:
        u = r * np.array([[np.cos(th), np.sin(th)]]) - [[r, 0.0]]
        f, _, _, sliding = pf.set_trial(u, np.array([QY]))
        pf.commit_state()
        if th > np.pi / 2:
            assert sliding[0]
            tangent = np.array([-np.sin(th), np.cos(th)])
            sizes.append(np.linalg.norm(f))
            angles.append(np.arccos(f[0] @ tangent / np.linalg.norm(f)))
    assert np.allclose(sizes, QY, rtol=1e-12)
    # steady state: the slip point trails on a circle, u - up (length qy/k) tangent to it, so
    # the force lags the velocity by asin(qy / (k r)); the chord of a step adds dtheta / 2
    lag = np.arcsin(QY / (K * r)) + 0.5 * (theta[1] - theta[0])
    assert np.allclose(angles[-360:], lag, rtol=0, atol=1e-4)


def test_tangents_match_finite_differences():
    rng = np.random.default_rng(5)
    n = 200
    k = rng.uniform(50, 300, n)
    qy = rng.uniform(0.2, 2.0, n)
    pf = PlasticFriction(k, ndim=2)
    pf.up_c[:] = rng.uniform(-0.01, 0.01, (n, 2))
    u = rng.uniform(-0.02, 0.02, (n, 2))
    f, df_du, df_dqy, sliding = pf.set_trial(u, qy)
    assert 0 < sliding.sum() < n  # both branches covered
    h = 1e-8
    for j in range(2):
        e = np.zeros(2)
        e[j] = h
        fd = (pf.set_trial(u + e, qy)[0] - pf.set_trial(u - e, qy)[0]) / (2 * h)
        assert np.allclose(df_du[:, :, j], fd, rtol=1e-6, atol=1e-6)
    fd = (pf.set_trial(u, qy + h)[0] - pf.set_trial(u, qy - h)[0]) / (2 * h)
    assert np.allclose(df_dqy, fd, rtol=1e-6, atol=1e-6)


def test_zero_strength_gives_zero_force_and_slip_follows():
    pf = PlasticFriction(K, ndim=2)
    f, df_du, _, _ = pf.set_trial([[0.3, -0.1]], np.array([0.0]))
    assert not f.any() and not df_du.any()
    pf.commit_state()
    f, df_du, _, sliding = pf.set_trial([[0.3, -0.1]], np.array([QY]))
    assert not f.any() and not sliding[0] and np.allclose(df_du[0], K * np.eye(2))


increments = st.lists(st.tuples(st.floats(-10, 10), st.floats(-10, 10), st.floats(0, 3)),
                      min_size=1, max_size=40)


@settings(max_examples=60, deadline=None)
@given(path=increments)
def test_force_never_leaves_the_circle(path):
    pf = PlasticFriction(K, ndim=2)
    u = np.zeros((1, 2))
    for dx, dy, qy in path:
        u = u + [[dx * QY / K, dy * QY / K]]
        f = pf.set_trial(u, np.array([qy]))[0]
        pf.commit_state()
        assert np.linalg.norm(f) <= qy * (1 + 1e-12) + 1e-15
