"""Springs: a two-node link with an elastic (and optionally viscous) force per local DOF
direction (OpenSees's zeroLength with Elastic materials).

Each node uses all its ndf DOFs. Local axes from the orientation vectors: x = `x_axis`,
z = x cross `y_axis`, y = z cross x (normalized; the node coordinates do not enter, so the
nodes may coincide). In 2D the axes are those of 3D with their first two components (the
vectors must lie in the X-Y plane) and the rotation is about Z. The basic deformations, one
per DOF direction d = 1..ndf of a node in local axes (translations then rotations, as
OpenSees numbers them)::

    u_b[d] = (u_j - u_i) . e_d          (translations; rotations alike, with the rotations)

and the basic forces q_b = k u_b (+ c v_b for `spring_dashpot`, v_b the deformation rate);
the nodal forces are B^T q_b (node j gets +q, node i -q, in global axes).

With `shear_dist` (s_y, s_z), ratios of the length L between the nodes (OpenSees's
twoNodeLink -shearDist; 2D: s_y only), the shear deformations are taken at s L from node i,
so that a rigid-body rotation does not deform a link with length (nodes with rotations)::

    u_b[y] = ... - s_y L rz_i - (1 - s_y) L rz_j,  u_b[z] = ... + s_z L ry_i + (1 - s_z) L ry_j

Without it the basic deformations are the relative displacements alone (OpenSees's
zeroLength, whatever the distance between the nodes).

Parameters: `k` (6,) stiffness per direction (force/length, moment/rad), entries past ndf
zero; `x_axis`, `y_axis` (3,) orientation (defaults global X and Y); `mass` lumped half on
the translations of each node (OpenSees's twoNodeLink -mass); `spring_dashpot` adds
`c` (6,), the viscous coefficient per direction (force time/length; OpenSees's Elastic eta).
Responses: ``basic_force`` and ``basic_deformation`` (ndf components).
"""

from __future__ import annotations

import numpy as np
from fem.elements import transforms
from fem.elements.base import Param, non_negative
from fem.elements.link import TwoNodeLink


def spring_axes(x_axis: np.ndarray, y_axis: np.ndarray, ndm: int) -> np.ndarray:
    """Local axes (n, ndm, ndm), rows in global components, from x and the y-side vector."""
    x = x_axis / np.linalg.norm(x_axis, axis=1)[:, None]
    z = np.cross(x, y_axis)
    z /= np.linalg.norm(z, axis=1)[:, None]
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=1)[:, :ndm, :ndm]


def _check_axes(params: dict, ndm: int) -> None:
    x, y = np.asarray(params["x_axis"], float), np.asarray(params["y_axis"], float)
    if np.linalg.norm(np.cross(x, y)) <= 1e-9 * np.linalg.norm(x) * np.linalg.norm(y):
        raise ValueError(f"x_axis {tuple(x.tolist())} and y_axis {tuple(y.tolist())} must "
                         "not be parallel (or zero)")
    if ndm == 2 and (x[2] != 0.0 or y[2] != 0.0):
        raise ValueError("in 2D x_axis and y_axis must lie in the X-Y plane (third "
                         "component 0)")


def _ratios(x) -> str | None:
    x = np.asarray(x, float)
    return None if np.all((x >= 0.0) & (x <= 1.0)) else "must be in [0, 1]"


class Spring(TwoNodeLink):
    params = {
        "k": Param(shape=(6,), doc="stiffness per local DOF direction 1..ndf"),
        "x_axis": Param((1.0, 0.0, 0.0), shape=(3,), doc="local x"),
        "y_axis": Param((0.0, 1.0, 0.0), shape=(3,), doc="vector on the local y side"),
        "shear_dist": Param(None, shape=(2,), check=_ratios,
                            doc="shear distances from node i / length (local y, z)"),
        "mass": Param(0.0, check=non_negative, doc="total mass, half on each node's "
                                                   "translations"),
    }
    linear = True

    @classmethod
    def check_element(cls, params, ndm, ndf):
        _check_axes(params, ndm)
        for name in ("k", "c"):
            if name in params and np.any(np.asarray(params[name])[ndf:] != 0.0):
                raise ValueError(f"parameter {name!r}: entries past the {ndf} DOFs of a "
                                 "node must be 0")

    @classmethod
    def example(cls, ndm):
        """A link of length 10 along its x axis, with shear distances (the rotation terms)."""
        coords = np.array([[0.0] * ndm, [6.0, 8.0, 0.0][:ndm]])
        return coords, dict(k=(3.0, 2.0, 1.5, 4.0, 5.0, 6.0)[:ndm + 1] + (0.0,) * (5 - ndm),
                            x_axis=(0.6, 0.8, 0.0), y_axis=(-0.8, 0.6, 0.0),
                            shear_dist=(0.3, 0.6)), 0.1

    def basic_matrix(self):
        lam = spring_axes(self.p["x_axis"], self.p["y_axis"], self.ndm)
        t = transforms.node_rotation(lam, tuple(range(self.ndf)), self.ndm)
        b = np.concatenate([-t, t], axis=2)
        given = [i for i, v in enumerate(self.p["shear_dist"]) if v is not None]
        if given and self.ndf == (6 if self.ndm == 3 else 3):  # the shears' rotation terms
            s = np.array([self.p["shear_dist"][i] for i in given], float)
            length = np.linalg.norm(self.coords[given, 1] - self.coords[given, 0], axis=1)
            local = np.zeros((len(given), self.ndf, 2 * self.ndf))
            f = self.ndf
            if self.ndm == 3:
                local[:, 1, 5], local[:, 1, f + 5] = -s[:, 0] * length, -(1 - s[:, 0]) * length
                local[:, 2, 4], local[:, 2, f + 4] = s[:, 1] * length, (1 - s[:, 1]) * length
            else:
                local[:, 1, 2], local[:, 1, f + 2] = -s[:, 0] * length, -(1 - s[:, 0]) * length
            node = t[given]
            b[given, :, :f] += np.einsum("nbk,nkj->nbj", local[:, :, :f], node)
            b[given, :, f:] += np.einsum("nbk,nkj->nbj", local[:, :, f:], node)
        return b

    def _basic_diagonal(self, name: str) -> np.ndarray:
        values = self.p[name][:, :self.ndf]
        return values[:, :, None] * np.eye(self.ndf)

    def set_domain(self, coords):
        super().set_domain(coords)
        self.kb = self._basic_diagonal("k")

    def initial_basic_stiffness(self):
        return self.kb

    def basic_update(self):
        self.qb = self.p["k"][:, :self.ndf] * self.ub

    def response_components(self):
        names = tuple(f"d{i + 1}" for i in range(self.ndf))
        return {"force": tuple(f"f{i}" for i in range(self.nedof)), "basic_force": names,
                "basic_deformation": names}

    def get_response(self, name):
        if name == "basic_force":
            return self.qb.copy()
        if name == "basic_deformation":
            return self.ub.copy()
        return super().get_response(name)


class SpringDashpot(Spring):
    """A `Spring` with a viscous force c v_b per direction in parallel (rate dependent, so
    the domain updates it every iteration: not a linear type)."""

    params = {**Spring.params,
              "c": Param(shape=(6,), doc="viscous coefficient per local DOF direction")}
    linear = False

    @classmethod
    def example(cls, ndm):
        coords, params, scale = super().example(ndm)
        return coords, dict(params, c=tuple(0.5 * np.asarray(params["k"]))), scale

    def set_domain(self, coords):
        super().set_domain(coords)
        self.cb = self._basic_diagonal("c")

    def basic_update(self):
        self.qb = self.p["k"][:, :self.ndf] * self.ub + self.p["c"][:, :self.ndf] * self.vb


def _moment_ratios(x) -> str | None:
    x = np.asarray(x, float)
    if np.any(x < 0.0) or x[0] + x[1] > 1.0 or x[2] + x[3] > 1.0:
        return "must be non-negative with r_My,i + r_My,j <= 1 and r_Mz,i + r_Mz,j <= 1"
    return None


class SpringPDelta(SpringDashpot):
    """A `SpringDashpot` with the P-Delta terms of OpenSees's twoNodeLink -pDelta: the axial
    force N = q_b[axial] times the transverse relative displacements Delta_y = v_j - v_i,
    Delta_z = w_j - w_i (local axes), as end shears N Delta / L (the part 1 - r_i - r_j) and
    end moments r_i N Delta, r_j N Delta (the moment ratios `p_delta` = (r_My,i, r_My,j,
    r_Mz,i, r_Mz,j)), each only for the link's own directions (`directions`, 1 for a
    direction the link has; OpenSees's -dir). In local forces, with f = ndf::

        shear y (dir 2):  p_y,i -= N Dy / L (1 - r_Mz,i - r_Mz,j),  p_y,j += the same
        shear z (dir 3):  p_z,i -= N Dz / L (1 - r_My,i - r_My,j),  p_z,j += the same
        moment y (dir 5): m_y,i -= r_My,i N Dz,  m_y,j -= r_My,j N Dz
        moment z (dir 6; 2D: dir 3): m_z,i += r_Mz,i N Dy,  m_z,j += r_Mz,j N Dy

    The forces are quadratic in the displacements (N depends on them), so the type is
    nonlinear; the tangent is consistent (OpenSees's leaves out the dN/du part), and not
    invariant under a rigid-body rotation (`rotation_invariant = False`). Needs length > 0.
    """

    params = {**Spring.params,
              "c": Param((0.0,) * 6, shape=(6,), doc="viscous coefficient per direction"),
              "p_delta": Param(shape=(4,), check=_moment_ratios,
                               doc="P-Delta moment ratios r_My,i r_My,j r_Mz,i r_Mz,j"),
              "directions": Param((1.0,) * 6, shape=(6,),
                                  doc="1 for each local direction the link has")}
    rotation_invariant = False

    @classmethod
    def check_geometry(cls, coords, params):
        super().check_geometry(coords, params)
        if np.linalg.norm(coords[1] - coords[0]) == 0.0:
            raise ValueError("P-Delta terms need a link with length (the end shears divide "
                             "by it)")

    @classmethod
    def example(cls, ndm):
        coords, params, scale = super().example(ndm)
        return coords, dict(params, p_delta=(0.2, 0.3, 0.4, 0.1)), scale

    def set_domain(self, coords):
        super().set_domain(coords)
        n, f = self.n, self.ndf
        length = np.linalg.norm(self.coords[:, 1] - self.coords[:, 0], axis=1)
        r, has = self.p["p_delta"], (self.p["directions"] != 0.0).astype(float)
        g = np.zeros((n, 2 * f, 2 * f))  # local P-Delta forces = N g ul
        dy = np.zeros((n, 2 * f))
        dy[:, 1], dy[:, f + 1] = -1.0, 1.0
        dz = np.zeros((n, 2 * f))
        if self.ndm == 3:
            dz[:, 2], dz[:, f + 2] = -1.0, 1.0

        def add(row, factor, delta):
            g[:, row] += factor[:, None] * delta

        shear_y = has[:, 1] * (1.0 - r[:, 2] - r[:, 3]) / length
        add(1, -shear_y, dy)
        add(f + 1, shear_y, dy)
        if self.ndm == 3:
            shear_z = has[:, 2] * (1.0 - r[:, 0] - r[:, 1]) / length
            add(2, -shear_z, dz)
            add(f + 2, shear_z, dz)
        if f == 6:
            add(4, -has[:, 4] * r[:, 0], dz)
            add(f + 4, -has[:, 4] * r[:, 1], dz)
            add(5, has[:, 5] * r[:, 2], dy)
            add(f + 5, has[:, 5] * r[:, 3], dy)
        elif f == 3 and self.ndm == 2:
            add(2, has[:, 2] * r[:, 2], dy)
            add(f + 2, has[:, 2] * r[:, 3], dy)
        lam = spring_axes(self.p["x_axis"], self.p["y_axis"], self.ndm)
        t = transforms.node_rotation(lam, tuple(range(f)), self.ndm)
        big = np.zeros((n, 2 * f, 2 * f))
        big[:, :f, :f] = big[:, f:, f:] = t
        self.g = np.einsum("nki,nkl,nlj->nij", big, g, big)  # in global axes
        self.axial_row = has[:, 0, None] * self.b[:, 0]  # dN/du per unit k (global)

    def update(self, u, v):
        super().update(u, v)
        axial = self.p["directions"][:, 0] != 0.0
        N = np.where(axial, self.qb[:, 0], 0.0)
        gu = np.einsum("nij,nj->ni", self.g, u)
        self.force = self.force + N[:, None] * gu
        k0, c0 = self.p["k"][:, 0], self.p["c"][:, 0]
        self.stiffness = self.stiffness + N[:, None, None] * self.g + gu[:, :, None] * (
            k0[:, None] * self.axial_row)[:, None, :]
        self.damping_matrix = self.damping_matrix + gu[:, :, None] * (
            c0[:, None] * self.axial_row)[:, None, :]
