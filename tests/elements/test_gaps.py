"""Gap and circular gap: forces against closed forms, tangents against finite differences."""

import numpy as np
import pytest
from fem.integrators.load_control import LoadControl

from fem import Model, StaticAnalysis
from fem.loads import Linear, Path


# ------------------------------------------------------------------ gap along its own axis
@pytest.mark.parametrize("ndm", [3, 2])
@pytest.mark.parametrize("tension", [False, True])
def test_gap_force_matches_closed_form(build, ndm, tension):
    gap, k = 56.2, 250.0
    end = np.array([90.0, -120.0, 80.0][:ndm])
    length = np.linalg.norm(end)
    axis = end / length
    e = np.array([-80.0, -56.2 - 1e-9, -30.0, 0.0, 30.0, 56.2, 80.0])  # elongations
    n = len(e)
    coords = np.repeat(np.stack([np.zeros(ndm), end])[None], n, axis=0)
    group = build("gap", coords, dict(gap=gap, k=k, tension=tension), ndm)
    u = np.zeros((n, 2 * ndm))
    u[:, ndm:] = e[:, None] * axis
    if ndm == 3:  # plus a motion across the axis, which the (linear) gap kinematics ignore
        u[:, ndm:] += 1e-6 * np.cross(axis, [0.0, 0.0, 1.0])
    group.update(u, np.zeros_like(u))
    if tension:
        q = np.where(e >= gap, k * (e - gap), 0.0)
    else:
        q = np.where(-e >= gap, k * (e + gap), 0.0)
    assert np.allclose(group.get_response("axial_force")[:, 0], q, rtol=1e-12, atol=1e-9)
    assert np.allclose(group.get_response("deformation")[:, 0], e, rtol=1e-12, atol=1e-9)
    f = group.resisting_force()
    assert np.allclose(f[:, ndm:], q[:, None] * axis, atol=1e-9)
    assert np.allclose(f[:, :ndm], -q[:, None] * axis, atol=1e-9)
    closed = group.get_response("closed")[:, 0] == 1.0
    k_t = group.tangent_stiffness()
    assert not k_t[~closed].any()  # zero force and zero tangent while open
    assert np.allclose(k_t[closed][:, ndm:, ndm:], k * np.outer(axis, axis), rtol=1e-12)


def test_gap_tangent_at_first_contact(build, check_tangents, rng):
    n = 30
    coords = rng.uniform(-100, 100, (n, 2, 3))
    group = build("gap", coords, [dict(gap=g, k=250.0, tension=bool(i % 2))
                                  for i, g in enumerate(rng.uniform(0, 1, n))], 3)
    axis = (coords[:, 1] - coords[:, 0]) / np.linalg.norm(coords[:, 1] - coords[:, 0],
                                                        axis=1)[:, None]
    sign = np.where(np.arange(n) % 2, 1.0, -1.0)
    past = rng.uniform(1e-6, 1e-5, n)  # just closed
    u = np.zeros((n, 6))
    u[:, 3:] = (sign * (group.p["gap"] + past))[:, None] * axis
    check_tangents(group, u, np.zeros_like(u), rtol=1e-7, h=1e-8)
    assert np.all(group.get_response("closed") == 1.0)


def test_gap_stops_a_pushed_node():
    """A compression gap in series: the node moves freely until it has closed the gap."""
    m = Model(2)
    m.node(1, 0.0, 0.0)
    m.node(2, 150.0, 0.0)
    m.fix(1)
    m.fix(2, "uy", "rz")
    m.element("gap", 1, (1, 2), gap=56.2, k=250.0)
    m.pattern("push", Path([0.0, 1.0], [0.0, -80.0])).impose(2, ux=1.0)
    analysis = StaticAnalysis(m, LoadControl(0.25))
    analysis.analyze(2)  # -40 mm: still open
    assert m.node_reaction(1, "ux") == 0.0
    analysis.analyze(2)  # -80 mm: closed by 23.8 mm
    assert np.isclose(m.node_reaction(1, "ux"), 250.0 * (80.0 - 56.2), rtol=1e-10)


# ------------------------------------------------------------------ circular gap
def test_circular_gap_force_matches_closed_form(build, rng):
    n, gap, k = 200, 56.2, 250.0
    delta = rng.uniform(-100, 100, (n, 2))
    coords = np.zeros((n, 2, 3))
    coords[:, 1, 2] = rng.uniform(0, 50, n)  # the vertical offset does not matter
    group = build("circular_gap", coords, dict(gap=gap, k=k), 3)
    u_i = rng.uniform(-10, 10, (n, 2))
    u = np.concatenate([u_i, u_i + delta], axis=1)
    group.update(u, np.zeros_like(u))
    size = np.linalg.norm(delta, axis=1)
    radial = np.where(size >= gap, k * (size - gap), 0.0)
    assert np.allclose(group.get_response("radial_force")[:, 0], radial, rtol=1e-12)
    f = group.resisting_force()
    assert np.allclose(f[:, 2:], radial[:, None] * delta / size[:, None], rtol=1e-12,
                       atol=1e-12)
    assert np.allclose(f[:, :2], -f[:, 2:])
    inside = size < gap
    assert 20 < inside.sum() < n - 20
    assert not group.tangent_stiffness()[inside].any()


def test_circular_gap_is_a_circle_not_a_polygon(build):
    """The same penetration in every direction gives the same radial force."""
    angles = np.linspace(0, 2 * np.pi, 73)
    r, gap, k = 60.0, 56.2, 250.0
    n = len(angles)
    group = build("circular_gap", np.zeros((n, 2, 3)), dict(gap=gap, k=k), 3)
    u = np.zeros((n, 4))
    u[:, 2], u[:, 3] = r * np.cos(angles), r * np.sin(angles)
    group.update(u, np.zeros_like(u))
    force = np.linalg.norm(group.resisting_force()[:, 2:], axis=1)
    assert np.allclose(force, k * (r - gap), rtol=1e-12)


def test_circular_gap_tangent_has_the_hoop_term(build, check_tangents, rng):
    n, gap, k = 60, 56.2, 250.0
    group = build("circular_gap", np.zeros((n, 2, 3)), dict(gap=gap, k=k), 3)
    theta = rng.uniform(0, 2 * np.pi, n)
    size = gap + np.concatenate([rng.uniform(1e-6, 1e-5, n // 2), rng.uniform(1, 40, n // 2)])
    delta = size[:, None] * np.column_stack([np.cos(theta), np.sin(theta)])
    u = np.concatenate([np.zeros((n, 2)), delta], axis=1)
    check_tangents(group, u, np.zeros_like(u), rtol=1e-7, h=1e-8)
    nhat = delta / size[:, None]
    hoop = np.eye(2) - nhat[:, :, None] * nhat[:, None, :]
    expected = k * ((1 - gap / size)[:, None, None] * hoop + nhat[:, :, None] * nhat[:, None, :])
    assert np.allclose(group.tangent_stiffness()[:, 2:, 2:], expected, rtol=1e-12, atol=1e-12)


def test_circular_gap_in_2d_is_a_gap_on_abs_ux(build):
    gap, k = 5.0, 100.0
    dx = np.array([-9.0, -5.0, -1.0, 0.0, 2.0, 5.0, 7.5])
    n = len(dx)
    group = build("circular_gap", np.zeros((n, 2, 2)), dict(gap=gap, k=k), 2)
    u = np.column_stack([np.zeros(n), dx])
    group.update(u, np.zeros_like(u))
    expected = np.sign(dx) * np.maximum(np.abs(dx) - gap, 0.0) * k
    assert np.allclose(group.resisting_force()[:, 1], expected, rtol=1e-12)
    assert np.allclose(group.tangent_stiffness()[:, 1, 1], np.where(np.abs(dx) >= gap, k, 0))


def test_circular_gap_zero_radius_at_rest(build):
    group = build("circular_gap", np.zeros((1, 2, 3)), dict(gap=0.0, k=10.0), 3)
    group.update(np.zeros((1, 4)), np.zeros((1, 4)))
    assert not group.resisting_force().any()
    assert np.allclose(group.tangent_stiffness()[0, 2:, 2:], 10.0 * np.eye(2))


def test_circular_gap_holds_a_loaded_node_in_a_model():
    """A node on two soft orthogonal springs (stiffness ks, isotropic) and a circular gap,
    loaded by P in direction e: it settles at |u| = (P + k gap) / (ks + k) along e."""
    gap, k, ks, load = 56.2, 250.0, 0.5, 500.0
    angles = np.deg2rad([0.0, 22.5, 45.0, 67.5, 200.0])
    m = Model(3, ndf=3)
    for a, angle in enumerate(angles):
        base, node, ax, ay = 10 * a + 1, 10 * a + 2, 10 * a + 3, 10 * a + 4
        m.node(base, 0.0, 0.0, 0.0)
        m.node(node, 0.0, 0.0, 0.0)
        m.node(ax, -1000.0, 0.0, 0.0)
        m.node(ay, 0.0, -1000.0, 0.0)
        for fixed in (base, ax, ay):
            m.fix(fixed)
        m.fix(node, "uz")
        m.element("circular_gap", node, (base, node), gap=gap, k=k)
        m.element("truss", 10 * a + 5, (ax, node), E=ks * 1000.0, A=1.0)
        m.element("truss", 10 * a + 6, (ay, node), E=ks * 1000.0, A=1.0)
        m.pattern(f"p{a}", Linear()).load(node, fx=load * np.cos(angle),
                                         fy=load * np.sin(angle))
    StaticAnalysis(m, LoadControl(0.1)).analyze(10)
    radius = (load + k * gap) / (ks + k)
    for a, angle in enumerate(angles):
        u = m.node_disp(10 * a + 2)[:2]
        assert np.allclose(u, radius * np.array([np.cos(angle), np.sin(angle)]), rtol=1e-9)


@pytest.mark.parametrize("name,params", [("gap", dict(gap=0.5, k=250.0)),
                                         ("circular_gap", dict(gap=0.5, k=250.0))])
def test_stored_energy_is_the_work_done_on_the_gap(name, params):
    """Close the gap along an arbitrary path: the stored energy is the work done on it."""
    from fem import registry

    cls = registry.get(name)
    full = cls.check_params(params, 3, 6)
    group = cls([1], [full], 3, 6)
    group.set_domain(np.array([[[0.0, 0.0, 0.0], [150.0, 0.0, 0.0]]]))
    m = group.nedof
    s = np.linspace(0.0, 1.0, 2001)
    path = np.zeros((len(s), m))
    path[:, m // 2] = -1.2 * s  # node j moves towards node i (closes the axial gap) ...
    path[:, m // 2 + 1] = 0.9 * np.sin(2 * s)  # ... and sideways (closes the circular one)
    work, f_prev = 0.0, np.zeros(m)
    for k in range(1, len(s)):
        group.update(path[k][None], np.zeros((1, m)))
        f = group.resisting_force()[0]
        work += 0.5 * (f + f_prev) @ (path[k] - path[k - 1])
        f_prev = f
    assert group.get_response("closed")[0, 0] == 1.0
    assert group.elastic_energy()[0] == pytest.approx(work, rel=1e-5)
