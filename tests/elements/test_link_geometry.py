"""The basic system of two-node links: rigid-body motions deform nothing; default axes."""

import numpy as np
import pytest
from fem.elements.link import (
    frame_basic_matrix,
    link_axes,
    link_forces,
    link_kinematics,
    link_matrices,
)


def rigid_motion(coords, ndm, rng):
    """Element DOF vectors (n, 2 ndf) of small random rigid-body motions of each element."""
    n = len(coords)
    if ndm == 3:
        t, w = rng.standard_normal((n, 3)), rng.standard_normal((n, 3)) * 1e-2
        nodes = [np.concatenate([t + np.cross(w, coords[:, a]), w], axis=1) for a in (0, 1)]
    else:
        t, w = rng.standard_normal((n, 2)), rng.standard_normal(n) * 1e-2
        nodes = [np.column_stack([t[:, 0] - w * coords[:, a, 1], t[:, 1] + w * coords[:, a, 0],
                                  w]) for a in (0, 1)]
    return np.concatenate(nodes, axis=1)


@pytest.mark.parametrize("ndm", [2, 3])
def test_rigid_body_motion_gives_zero_basic_deformation(ndm, rng):
    n = 50
    coords = rng.uniform(-500, 500, (n, 2, ndm))
    coords[:5, 1] = coords[:5, 0]  # zero length
    vecxz = rng.standard_normal((n, 3)) if ndm == 3 else None
    lam, length = link_axes(coords, vecxz)
    s = rng.uniform(0, 1, n) * length
    b = frame_basic_matrix(lam, length, s)
    u = rigid_motion(coords, ndm, rng)
    ub = np.einsum("nbi,ni->nb", b, u)
    assert np.max(np.abs(ub)) < 1e-12 * np.max(np.abs(u)) * 1e3
    # and a pure deformation is seen: stretch node j along the local x axis
    stretch = np.zeros_like(u)
    dofs = u.shape[1] // 2
    stretch[:, dofs: dofs + ndm] = lam[:, 0]
    assert np.allclose(np.einsum("nbi,ni->nb", b, stretch)[:, 0], 1.0)


def test_vertical_link_shears_act_along_global_x_and_y():
    coords = np.array([[[0.0, 0.0, 0.0], [0.0, 0.0, 50.0]], [[1.0, 2.0, 3.0], [1.0, 2.0, 3.0]]])
    lam, length = link_axes(coords)
    assert np.allclose(lam, [[[0, 0, 1], [1, 0, 0], [0, 1, 0]]] * 2)
    assert np.allclose(length, [50.0, 0.0])
    b = frame_basic_matrix(lam, length, np.array([12.5, 0.0]))
    u = np.zeros((2, 12))
    u[:, 6], u[:, 7] = 3.0, 4.0  # node j moves 3 along X, 4 along Y
    u[:, 11] = 0.1  # and twists about Z (the link's axis): torsion, no shear
    ub = np.einsum("nbi,ni->nb", b, u)
    assert np.allclose(ub[:, 1:3], [[3.0, 4.0]] * 2)
    assert np.allclose(ub[:, 3], 0.1)


def test_shear_location_enters_through_the_rotations():
    """3D vertical link, L = 50, s = 12.5 from node i; rotations about global Y."""
    coords = np.array([[[0.0, 0.0, 0.0], [0.0, 0.0, 50.0]]])
    lam, length = link_axes(coords)
    b = frame_basic_matrix(lam, length, np.array([12.5]))
    u = np.zeros((1, 12))
    u[0, 4] = 0.01  # node i rotates: the shear point, 12.5 above it, moves +0.125 along X
    ub = np.einsum("nbi,ni->nb", b, u)[0]
    assert np.isclose(ub[1], -0.125)
    u[0, 4], u[0, 10] = 0.0, 0.01  # node j rotates: the point 37.5 below it moves -0.375
    ub = np.einsum("nbi,ni->nb", b, u)[0]
    assert np.isclose(ub[1], -0.375)


def test_2d_vertical_link_local_y_is_minus_global_x():
    lam, length = link_axes(np.array([[[0.0, 0.0], [0.0, 50.0]]]))
    assert np.allclose(lam[0], [[0, 1], [-1, 0]])


@pytest.mark.parametrize("nb,nedof", [(6, 12), (3, 6), (1, 6)])
def test_compiled_transforms_equal_numpy_products(nb, nedof, rng):
    """u_b = B u, F = B^T q_b and K = B^T k_b B of the kernels against numpy's products, on
    random B and k_b with zeros (which the kernels skip) to the round-off of a 12-term sum."""
    n = 9
    b = rng.standard_normal((n, nb, nedof))
    b[rng.uniform(size=b.shape) < 0.6] = 0.0
    u, v = rng.standard_normal((2, n, nedof))
    qb = rng.standard_normal((n, nb))
    kb = rng.standard_normal((n, nb, nb))
    kb[rng.uniform(size=kb.shape) < 0.5] = 0.0
    ub, vb = np.empty((n, nb)), np.empty((n, nb))
    link_kinematics(b, u, v, ub, vb)
    f, k = np.empty((n, nedof)), np.empty((n, nedof, nedof))
    link_forces(b, qb, f)
    link_matrices(b, kb, k)
    for got, expected in ((ub, np.einsum("nbi,ni->nb", b, u)),
                          (vb, np.einsum("nbi,ni->nb", b, v)),
                          (f, np.einsum("nbi,nb->ni", b, qb)),
                          (k, b.transpose(0, 2, 1) @ kb @ b)):
        assert np.max(np.abs(got - expected)) <= 1e-14 * np.max(np.abs(expected))
