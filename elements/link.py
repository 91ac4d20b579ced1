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
"""

from __future__ import annotations

import numpy as np
from fem.elements import transforms
from fem.elements.base import ElementGroup, Param, lumped_mass, non_negative, positive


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


class TwoNodeLink(ElementGroup):
    """Base of two-node link types that work in a basic system.

    Subclasses implement `basic_matrix` (B, ``(n, nb, nedof)``, global axes) and
    `basic_update`, which sets ``self.qb`` ``(n, nb)``, ``self.kb`` ``(n, nb, nb)`` and
    ``self.cb`` (``(n, nb, nb)`` or None) from ``self.ub`` and ``self.vb``, and
    `initial_basic_stiffness`.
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
        self.b = self.basic_matrix()
        self.nb = self.b.shape[1]
        self.ub = np.zeros((self.n, self.nb))
        self.vb = np.zeros((self.n, self.nb))
        self.qb = np.zeros((self.n, self.nb))
        self.kb = np.zeros((self.n, self.nb, self.nb))
        self.cb = None

    def update(self, u, v):
        self.ub = np.einsum("nbi,ni->nb", self.b, u)
        self.vb = np.einsum("nbi,ni->nb", self.b, v)
        self.basic_update()

    def _to_global(self, kb):
        return np.matmul(np.matmul(self.b.transpose(0, 2, 1), kb), self.b)  # B^T k B

    def resisting_force(self):
        return np.einsum("nbi,nb->ni", self.b, self.qb)

    def tangent_stiffness(self):
        return self._to_global(self.kb)

    def initial_stiffness(self):
        return self._to_global(self.initial_basic_stiffness())

    def damping(self):
        return None if self.cb is None else self._to_global(self.cb)

    def mass(self):
        if "mass" not in self.p:
            return None
        return lumped_mass(self.p["mass"], self.ndm, self.dofs_per_node)
