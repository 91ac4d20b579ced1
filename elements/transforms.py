"""Coordinate transformations shared by two-node elements (linear, small rotations).

Local axes of a two-node element: x from node i to node j; in 3D the local x-z plane contains
the orientation vector `vecxz` (OpenSees ``geomTransf`` convention: y = vecxz x x, z = x x y).
In 2D, y is x rotated +90 degrees about global Z.

``rotation(...)`` returns lambda with rows = local unit vectors in global components, shape
``(n, ndm, ndm)``, so that ``u_local = lambda @ u_global``. `node_rotation` expands it to the
DOFs of one node (translations, then rotations when the node has them); `to_local` and
`matrix_to_global` apply it to stacked element vectors and matrices.
"""

from __future__ import annotations

import numpy as np


def element_axis(coords: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit vector i->j and length of every element; ``coords`` ``(n, 2, ndm)``."""
    d = coords[:, 1, :] - coords[:, 0, :]
    length = np.linalg.norm(d, axis=1)
    return d / np.where(length > 0, length, 1.0)[:, None], length


def default_vecxz(x_axis: np.ndarray) -> np.ndarray:
    """Global Z, or global X for elements parallel to Z (vertical members)."""
    vertical = np.abs(x_axis[:, 2]) > 1.0 - 1e-9
    v = np.zeros_like(x_axis)
    v[:, 2] = 1.0
    v[vertical] = (1.0, 0.0, 0.0)
    return v


def check_vecxz(vecxz, x) -> None:
    """Raise ValueError when the orientation vector `vecxz` is parallel to the axis `x`."""
    v = np.asarray(vecxz, float)
    if np.linalg.norm(np.cross(v, x)) <= 1e-9 * np.linalg.norm(v) * np.linalg.norm(x):
        raise ValueError(f"vecxz {tuple(v.tolist())} is parallel to the element axis")


def rotation(x_axis: np.ndarray, vecxz: np.ndarray | None = None) -> np.ndarray:
    """Rows = local unit vectors; ``x_axis`` ``(n, ndm)`` unit vectors, ``vecxz`` ``(n, 3)``."""
    n, ndm = x_axis.shape
    if ndm == 2:
        c, s = x_axis[:, 0], x_axis[:, 1]
        return np.stack([np.stack([c, s], 1), np.stack([-s, c], 1)], axis=1)
    if vecxz is None:
        vecxz = default_vecxz(x_axis)
    y = np.cross(vecxz, x_axis)
    norm = np.linalg.norm(y, axis=1)
    if np.any(norm < 1e-12):
        bad = np.flatnonzero(norm < 1e-12)
        raise ValueError(f"orientation vector parallel to the element axis (elements {bad})")
    y /= norm[:, None]
    z = np.cross(x_axis, y)
    return np.stack([x_axis, y, z], axis=1)


def node_rotation(lam: np.ndarray, components: tuple[int, ...], ndm: int) -> np.ndarray:
    """The rotation acting on the DOFs `components` of one node, shape ``(n, nc, nc)``.

    Components 0..ndm-1 are translations; in 3D 3..5 are rotations (a vector, rotated by the
    same lambda); in 2D component 2 is the rotation about Z (unchanged).
    """
    n = lam.shape[0]
    nfull = 6 if ndm == 3 else 3
    full = np.zeros((n, nfull, nfull))
    full[:, :ndm, :ndm] = lam
    if ndm == 3:
        full[:, 3:, 3:] = lam
    else:
        full[:, 2, 2] = 1.0
    idx = np.asarray(components)
    return full[:, idx[:, None], idx[None, :]]


def to_local(t_node: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Element vectors ``(n, nnode*nc)`` from global to local axes."""
    n, nc, _ = t_node.shape
    return np.einsum("nij,nkj->nki", t_node, u.reshape(n, -1, nc)).reshape(n, -1)


def matrix_to_global(t_node: np.ndarray, k: np.ndarray) -> np.ndarray:
    """Element matrices ``(n, m, m)`` from local to global: T^T k T with T block-diagonal."""
    n, nc, _ = t_node.shape
    nn = k.shape[1] // nc
    k4 = k.reshape(n, nn, nc, nn, nc)
    out = np.einsum("npi,napbq,nqj->naibj", t_node, k4, t_node, optimize=True)
    return out.reshape(n, nn * nc, nn * nc)
