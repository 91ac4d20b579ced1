"""Linear elastic beam-columns (3D, 12 DOF; 2D, 6 DOF), optionally with shear deformation.

Local DOFs per node: 3D (ux, uy, uz, rx, ry, rz), 2D (ux, uy, rz), in the local axes of
`fem.elements.transforms`. Bending in the local x-y plane uses Iz (and shear area Avy), in the x-z
plane Iy (Avz). A shear area of ``None`` means no shear deformation (Euler-Bernoulli); with one,
the Timoshenko stiffness with phi = 12 E I / (G Av L^2) is used (Przemieniecki 1968, ch. 4).
Mass: ``mass_per_length`` lumped half at each end on the translations. Units: any consistent set.
"""

from __future__ import annotations

import numpy as np
from fem.elements import transforms
from fem.elements.base import ElementGroup, Param, lumped_mass, non_negative, positive


def _bending_block(ei: np.ndarray, length: np.ndarray, phi: np.ndarray, sign: float) -> np.ndarray:
    """Stiffness of (v_i, theta_i, v_j, theta_j), shape (n, 4, 4); sign -1 for the x-z plane."""
    L = length
    c = ei / (L**3 * (1.0 + phi))
    s = sign
    a, b, d = 12 * c, s * 6 * L * c, L**2 * c
    k = np.empty((len(L), 4, 4))
    k[:, 0] = np.stack([a, b, -a, b], 1)
    k[:, 1] = np.stack([b, (4 + phi) * d, -b, (2 - phi) * d], 1)
    k[:, 2] = -k[:, 0]
    k[:, 3] = np.stack([b, (2 - phi) * d, -b, (4 + phi) * d], 1)
    return k


def _phi(e, i, g, av, length) -> np.ndarray:
    """12 E I / (G Av L^2); an infinite Av (no shear deformation) gives 0."""
    return 12.0 * e * i / (g * av * length**2)


class _ElasticBeam(ElementGroup):
    nodes_per_element = 2
    requires_length = True
    linear = True

    def set_domain(self, coords):
        super().set_domain(coords)
        x_axis, self.length = transforms.element_axis(self.coords)
        self.t_node = transforms.node_rotation(
            self._rotation(x_axis), self.node_dofs(self.ndm, self.ndf), self.ndm
        )
        self.k_global = transforms.matrix_to_global(self.t_node, self._local_stiffness())
        self.u = np.zeros((self.n, self.nedof))

    def _rotation(self, x_axis):
        return transforms.rotation(x_axis)

    def update(self, u, v):
        self.u = u

    def resisting_force(self):
        return np.einsum("nij,nj->ni", self.k_global, self.u)

    def tangent_stiffness(self):
        return self.k_global

    def mass(self):
        return lumped_mass(self.p["mass_per_length"] * self.length, self.ndm,
                           self.dofs_per_node)

    def response_components(self):
        names = ("N", "Vy", "Vz", "T", "My", "Mz") if self.ndm == 3 else ("N", "V", "M")
        return {"local_force": tuple(f"{n}_{e}" for e in "ij" for n in names),
                "force": tuple(f"f{i}" for i in range(self.nedof))}

    def get_response(self, name):
        if name == "local_force":
            return transforms.to_local(self.t_node, self.resisting_force())
        return super().get_response(name)


class ElasticBeam3D(_ElasticBeam):
    """Elastic 3D beam-column; parameters E, G, A, Iy, Iz, J, optional Avy, Avz, vecxz."""

    params = {
        "E": Param(check=positive, doc="Young's modulus"),
        "G": Param(check=positive, doc="shear modulus"),
        "A": Param(check=positive, doc="area"),
        "Iy": Param(check=positive, doc="second moment of area about local y"),
        "Iz": Param(check=positive, doc="second moment of area about local z"),
        "J": Param(check=positive, doc="torsion constant"),
        "Avy": Param(None, check=positive, doc="shear area along local y (None: rigid in shear)"),
        "Avz": Param(None, check=positive, doc="shear area along local z (None: rigid in shear)"),
        "vecxz": Param(None, shape=(3,), doc="vector in the local x-z plane (default: Z, or X "
                                             "for members parallel to Z)"),
        "mass_per_length": Param(0.0, check=non_negative, doc="mass per unit length"),
    }

    @classmethod
    def node_dofs(cls, ndm, ndf):
        if ndm != 3 or ndf != 6:
            raise ValueError("elastic_beam_3d needs a 3D model with 6 DOFs per node")
        return (0, 1, 2, 3, 4, 5)

    @classmethod
    def check_geometry(cls, coords, params):
        if params["vecxz"] is not None:
            transforms.check_vecxz(params["vecxz"], coords[1] - coords[0])

    @classmethod
    def example(cls, ndm):
        coords = np.array([[0.0, 0.0, 0.0], [300.0, 400.0, 1200.0]])
        return coords, dict(E=200.0, G=80.0, A=1e4, Iy=2e8, Iz=1e8, J=5e7, Avy=3e3,
                            vecxz=(1.0, 0.0, 0.0)), 1.0

    def _rotation(self, x_axis):
        vec = transforms.default_vecxz(x_axis)
        for e, v in enumerate(self.p["vecxz"]):
            if v is not None:
                vec[e] = v
        return transforms.rotation(x_axis, vec)

    def _local_stiffness(self):
        p, L = self.p, self.length
        E, G = p["E"], p["G"]
        k = np.zeros((self.n, 12, 12))
        ea, gj = E * p["A"] / L, G * p["J"] / L
        k[:, 0, 0], k[:, 6, 6], k[:, 0, 6], k[:, 6, 0] = ea, ea, -ea, -ea
        k[:, 3, 3], k[:, 9, 9], k[:, 3, 9], k[:, 9, 3] = gj, gj, -gj, -gj
        avy, avz = self._filled("Avy", np.inf), self._filled("Avz", np.inf)
        kz = _bending_block(E * p["Iz"], L, _phi(E, p["Iz"], G, avy, L), +1.0)  # v, rz
        ky = _bending_block(E * p["Iy"], L, _phi(E, p["Iy"], G, avz, L), -1.0)  # w, ry
        iz, iy = np.array([1, 5, 7, 11]), np.array([2, 4, 8, 10])
        k[:, iz[:, None], iz[None, :]] = kz
        k[:, iy[:, None], iy[None, :]] = ky
        return k


class ElasticBeam2D(_ElasticBeam):
    """Elastic 2D beam-column; parameters E, A, Iz, optional G and Av for shear deformation."""

    params = {
        "E": Param(check=positive, doc="Young's modulus"),
        "A": Param(check=positive, doc="area"),
        "Iz": Param(check=positive, doc="second moment of area"),
        "G": Param(None, check=positive, doc="shear modulus (needed with Av)"),
        "Av": Param(None, check=positive, doc="shear area (None: rigid in shear)"),
        "mass_per_length": Param(0.0, check=non_negative, doc="mass per unit length"),
    }

    @classmethod
    def node_dofs(cls, ndm, ndf):
        if ndm != 2 or ndf != 3:
            raise ValueError("elastic_beam_2d needs a 2D model with 3 DOFs per node")
        return (0, 1, 2)

    @classmethod
    def example(cls, ndm):
        return np.array([[0.0, 0.0], [300.0, 400.0]]), dict(E=200.0, A=1e4, Iz=1e8, G=80.0,
                                                             Av=3e3), 1.0

    @classmethod
    def check_element(cls, params, ndm, ndf):
        if params["Av"] is not None and params["G"] is None:
            raise ValueError("parameter 'G' is required when a shear area 'Av' is given")

    def _local_stiffness(self):
        p, L = self.p, self.length
        k = np.zeros((self.n, 6, 6))
        ea = p["E"] * p["A"] / L
        k[:, 0, 0], k[:, 3, 3], k[:, 0, 3], k[:, 3, 0] = ea, ea, -ea, -ea
        phi = _phi(p["E"], p["Iz"], self._filled("G", 1.0), self._filled("Av", np.inf), L)
        ib = np.array([1, 2, 4, 5])
        k[:, ib[:, None], ib[None, :]] = _bending_block(p["E"] * p["Iz"], L, phi, +1.0)
        return k
