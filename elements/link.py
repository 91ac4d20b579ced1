"""Two-node links written in a basic system (OpenSees twoNodeLink / bearing elements).

A link type supplies only its basic forces q_b(u_b, v_b), their stiffness k_b = dq_b/du_b and
damping c_b = dq_b/dv_b; this module owns the kinematics u_b = B u (u: the element DOFs in
global axes, node i then node j) and the equilibrium F = B^T q_b, K = B^T k_b B,
C = B^T c_b B, with one constant matrix B per element (linear geometry, small rotations; no
P-Delta moments).

Local axes: x from node i to node j. For a zero-length link (coincident nodes) x is the global
vertical (Z in 3D, Y in 2D). In 3D the local x-z plane contains the orientation vector `vecxz`
(as for frames, `fem.elements.transforms`); its default here is global Y for a link along Z, so that
a vertical link has local y = global X and local z = global Y, and global Z otherwise. In 2D,
local y is x turned +90 degrees (for a vertical link, local y = -global X).

Basic deformations of a link with rotations (`frame_basic_matrix`), at a shear deformation
location a distance ``s`` from node i along x (L = length):

    3D: axial u_jx - u_ix (elongation positive); shear y v_j - v_i - s rz_i - (L - s) rz_j;
        shear z w_j - w_i + s ry_i + (L - s) ry_j; torsion, moment y, moment z: r_j - r_i
    2D: axial; shear v_j - v_i - s r_i - (L - s) r_j; moment r_j - r_i

Rigid-body motions give zero basic deformation, so F = B^T q_b is in equilibrium.

The kinematics and the equilibrium are compiled (`fem.jit`): `basic_values`, `global_force`
and `global_matrix` act on one element and are called from the compiled update of a link type;
`link_kinematics`, `link_forces` and `link_matrices` apply them to a whole group, for the types
whose `basic_update` is numpy.
"""

from __future__ import annotations

import numpy as np
from fem.elements import transforms
from fem.elements.base import ElementGroup, Param, lumped_mass, non_negative, positive

from fem.jit import inner, kernel


def link_axes(coords: np.ndarray, vecxz=None) -> tuple[np.ndarray, np.ndarray]:
    """Local axes (rows in global components, ``(n, ndm, ndm)``) and lengths ``(n,)``.

    ``coords`` ``(n, 2, ndm)``; ``vecxz`` ``(n, 3)`` (3D only) or None, rows of NaN meaning
    "default" (see the module docstring).
    """
    x_axis, length = transforms.element_axis(coords)
    ndm = coords.shape[2]
    vertical = np.zeros(ndm)
    vertical[ndm - 1] = 1.0
    x_axis[length == 0] = vertical
    if ndm == 2:
        return transforms.rotation(x_axis), length
    along_z = np.abs(x_axis[:, 2]) > 1.0 - 1e-9
    default = np.where(along_z[:, None], (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    if vecxz is None:
        vecxz = default
    else:
        vecxz = np.where(np.isnan(vecxz), default, vecxz)
    return transforms.rotation(x_axis, vecxz), length


def frame_basic_matrix(lam: np.ndarray, length: np.ndarray, shear_distance: np.ndarray):
    """B of links with rotational DOFs: ``(n, 6, 12)`` in 3D, ``(n, 3, 6)`` in 2D (global)."""
    n, ndm, _ = lam.shape
    s, r = shear_distance, length - shear_distance
    if ndm == 3:
        b = np.zeros((n, 6, 12))
        k = np.arange(6)
        b[:, k, k], b[:, k, 6 + k] = -1.0, 1.0
        b[:, 1, 5], b[:, 1, 11] = -s, -r
        b[:, 2, 4], b[:, 2, 10] = s, r
        comps = tuple(range(6))
    else:
        b = np.zeros((n, 3, 6))
        k = np.arange(3)
        b[:, k, k], b[:, k, 3 + k] = -1.0, 1.0
        b[:, 1, 2], b[:, 1, 5] = -s, -r
        comps = (0, 1, 2)
    t_node = transforms.node_rotation(lam, comps, ndm)
    return _local_to_global(b, t_node)


def axial_basic_matrix(axis: np.ndarray) -> np.ndarray:
    """B of a pin-ended bar on the translations: elongation = (u_j - u_i) . x, ``(n, 1, 2 ndm)``."""
    return np.concatenate([-axis, axis], axis=1)[:, None, :]


def _local_to_global(b_local: np.ndarray, t_node: np.ndarray) -> np.ndarray:
    n, nb, nedof = b_local.shape
    nc = t_node.shape[1]
    b4 = b_local.reshape(n, nb, nedof // nc, nc)
    return np.einsum("nbki,nij->nbkj", b4, t_node).reshape(n, nb, nedof)


def _at_least_one(x) -> str | None:
    return None if np.all(np.asarray(x) >= 1) else "must be >= 1"


# Parameters shared by the friction bearing links (fp_link, triple_fp).
BOUC_WEN_PARAMS = {
    "A": Param(1.0, check=positive, doc="Bouc-Wen A"),
    "gamma": Param(0.9, doc="Bouc-Wen gamma"),
    "beta": Param(0.1, doc="Bouc-Wen beta"),
    "eta": Param(2.0, check=_at_least_one, doc="Bouc-Wen exponent"),
}
BEARING_LINK_PARAMS = {
    "k_eff": Param(0.0, check=non_negative, doc="first-guess horizontal stiffness"),
    "shear_location": Param(None, check=non_negative,
                            doc="distance of the shear deformation from node i"),
    "k_rot": Param(0.0, check=non_negative, doc="rotational stiffness (force length/rad)"),
    "mass": Param(0.0, check=non_negative, doc="total mass, half at each node"),
    "vecxz": Param(None, shape=(3,), doc="3D: vector in the local x-z plane"),
}


def bearing_link_dofs(name: str, ndm: int, ndf: int) -> tuple[int, ...]:
    """Every DOF of a node, for a bearing link that needs 6 DOFs per node in 3D or 3 in 2D."""
    if (ndm, ndf) not in ((3, 6), (2, 3)):
        raise ValueError(f"{name} needs a 3D model with 6 DOFs per node or a 2D model with 3")
    return tuple(range(ndf))


# stands for cb and the damping matrix in the kernel call of a rate-independent group (not written)
NO_MATRIX = np.zeros((0, 0, 0))


@inner
def basic_values(b, x, out):
    """out = B x of one element: b (nb, nedof), x (nedof,), out (nb,)."""
    nb, nedof = b.shape
    for a in range(nb):
        s = 0.0
        for i in range(nedof):
            s += b[a, i] * x[i]
        out[a] = s


@inner
def global_force(b, q, out):
    """out = B^T q of one element: q (nb,), out (nedof,)."""
    nb, nedof = b.shape
    for i in range(nedof):
        s = 0.0
        for a in range(nb):
            s += b[a, i] * q[a]
        out[i] = s


@inner
def global_matrix(b, k, work, out):
    """out = B^T (k B) of one element: k (nb, nb), out (nedof, nedof); `work` (nb, nedof) is
    scratch. The zeros of k and B (most of their entries) are skipped."""
    nb, nedof = b.shape
    for a in range(nb):
        for j in range(nedof):
            work[a, j] = 0.0
        for c in range(nb):
            kac = k[a, c]
            if kac != 0.0:
                for j in range(nedof):
                    work[a, j] += kac * b[c, j]
    for i in range(nedof):
        for j in range(nedof):
            out[i, j] = 0.0
        for a in range(nb):
            bai = b[a, i]
            if bai != 0.0:
                for j in range(nedof):
                    out[i, j] += bai * work[a, j]


@kernel
def link_kinematics(b, u, v, ub, vb):
    """ub = B u and vb = B v of a group: b (n, nb, nedof), u, v (n, nedof), ub, vb (n, nb)."""
    for e in range(b.shape[0]):
        basic_values(b[e], u[e], ub[e])
        basic_values(b[e], v[e], vb[e])


@kernel
def link_forces(b, qb, out):
    """out = B^T q_b of a group: qb (n, nb), out (n, nedof)."""
    for e in range(b.shape[0]):
        global_force(b[e], qb[e], out[e])


@kernel
def link_matrices(b, kb, out):
    """out = B^T k_b B of a group: kb (n, nb, nb), out (n, nedof, nedof)."""
    work = np.empty((b.shape[1], b.shape[2]))
    for e in range(b.shape[0]):
        global_matrix(b[e], kb[e], work, out[e])


class TwoNodeLink(ElementGroup):
    """Base of two-node link types that work in a basic system.

    Subclasses implement `basic_matrix` (B, ``(n, nb, nedof)``, global axes),
    `initial_basic_stiffness`, and either `basic_update`, which sets ``self.qb`` ``(n, nb)``,
    ``self.kb`` ``(n, nb, nb)`` and ``self.cb`` (``(n, nb, nb)`` or None) from ``self.ub`` and
    ``self.vb`` (the base then applies the compiled kinematics and equilibrium), or `update`
    itself: `new_outputs`, then one compiled call that fills the basic arrays and the global
    ones ``self.force`` ``(n, nedof)``, ``self.stiffness`` and ``self.damping_matrix``
    ``(n, nedof, nedof)`` (None for a rate-independent group), using `basic_values`,
    `global_force` and `global_matrix`.

    `resisting_force`, `tangent_stiffness` and `damping` return the global arrays, new ones
    after every update (a caller may keep them); the basic arrays ``ub``, ``vb`` (and, for the
    compiled types, ``qb``, ``kb``, ``cb``) are overwritten in place.
    """

    nodes_per_element = 2

    @classmethod
    def check_geometry(cls, coords, params):
        """`shear_location` within the element and `vecxz` not along it, for the types that
        declare them."""
        length = float(np.linalg.norm(coords[1] - coords[0]))
        s = params.get("shear_location")
        if s is not None and s > length:
            raise ValueError(f"parameter 'shear_location' ({s!r}) exceeds the element length "
                             f"{length:g}")
        if params.get("vecxz") is not None:
            x = coords[1] - coords[0] if length > 0 else np.array([0.0, 0.0, 1.0])
            transforms.check_vecxz(params["vecxz"], x)

    def basic_matrix(self) -> np.ndarray:
        raise NotImplementedError

    def basic_update(self) -> None:
        raise NotImplementedError

    def initial_basic_stiffness(self) -> np.ndarray:
        """Basic stiffness at the start of the analysis (required, never the current one)."""
        raise NotImplementedError(f"element type {self.type_name!r} defines no "
                                  "initial_basic_stiffness()")

    def set_domain(self, coords):
        super().set_domain(coords)
        self.b = np.ascontiguousarray(self.basic_matrix(), dtype=float)
        n, self.nb = self.n, self.b.shape[1]
        self.ub = np.zeros((n, self.nb))
        self.vb = np.zeros((n, self.nb))
        self.qb = np.zeros((n, self.nb))
        self.kb = np.zeros((n, self.nb, self.nb))
        self.cb = None
        self.force = np.zeros((n, self.nedof))
        self.stiffness = np.zeros((n, self.nedof, self.nedof))
        self.damping_matrix = None

    def new_outputs(self, damping: bool) -> None:
        """Allocate the global arrays of the next update (`damping`: dF/dv too)."""
        n, d = self.n, self.nedof
        self.force, self.stiffness = np.empty((n, d)), np.empty((n, d, d))
        self.damping_matrix = np.empty((n, d, d)) if damping else None

    def update(self, u, v):
        link_kinematics(self.b, u, v, self.ub, self.vb)
        self.basic_update()
        self.new_outputs(self.cb is not None)
        link_forces(self.b, self.qb, self.force)
        link_matrices(self.b, self.kb, self.stiffness)
        if self.cb is not None:
            link_matrices(self.b, self.cb, self.damping_matrix)

    def resisting_force(self):
        return self.force

    def tangent_stiffness(self):
        return self.stiffness

    def initial_stiffness(self):
        k0 = np.ascontiguousarray(self.initial_basic_stiffness(), dtype=float)
        out = np.empty((self.n, self.nedof, self.nedof))
        link_matrices(self.b, k0, out)
        return out

    def damping(self):
        return self.damping_matrix

    def mass(self):
        if "mass" not in self.p:
            return None
        return lumped_mass(self.p["mass"], self.ndm, self.dofs_per_node)
