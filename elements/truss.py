"""Linear elastic truss (axial bar) in 2D or 3D, small displacements.

Uses the translational DOFs of its two nodes. Axial force N = E A / L (u_j - u_i) . x_local,
positive in tension. ``mass_per_length`` is lumped half at each node. `truss_dashpot` adds a
viscous stress eta times the strain rate (OpenSees's Elastic material with eta).
"""

from __future__ import annotations

import numpy as np
from fem.elements import transforms
from fem.elements.base import ElementGroup, Param, lumped_mass, non_negative, positive


class Truss(ElementGroup):
    params = {
        "E": Param(check=positive, doc="Young's modulus"),
        "A": Param(check=positive, doc="area"),
        "mass_per_length": Param(0.0, check=non_negative, doc="mass per unit length"),
    }
    requires_length = True
    linear = True

    @classmethod
    def node_dofs(cls, ndm, ndf):
        return tuple(range(ndm))

    @classmethod
    def example(cls, ndm):
        coords = np.array([[0.0] * ndm, [300.0, 400.0, 1200.0][:ndm]])
        return coords, dict(E=200.0, A=100.0), 1.0

    def set_domain(self, coords):
        super().set_domain(coords)
        self.axis, self.length = transforms.element_axis(self.coords)
        b = np.concatenate([-self.axis, self.axis], axis=1)  # d(elongation)/d(u), (n, 2 ndm)
        self.b = b
        self.k_axial = self.p["E"] * self.p["A"] / self.length
        self.k_global = self.k_axial[:, None, None] * b[:, :, None] * b[:, None, :]
        self.u = np.zeros((self.n, self.nedof))

    def update(self, u, v):
        self.u = u

    def axial_force(self) -> np.ndarray:
        return self.k_axial * np.einsum("ni,ni->n", self.b, self.u)

    def resisting_force(self):
        return self.axial_force()[:, None] * self.b

    def tangent_stiffness(self):
        return self.k_global

    def mass(self):
        return lumped_mass(self.p["mass_per_length"] * self.length, self.ndm,
                           self.dofs_per_node)

    def response_components(self):
        return {"axial_force": ("N",), "force": tuple(f"f{i}" for i in range(self.nedof))}

    def get_response(self, name):
        if name == "axial_force":
            return self.axial_force()[:, None]
        return super().get_response(name)


class TrussDashpot(Truss):
    """A `Truss` whose axial stress has a viscous part eta times the strain rate (OpenSees's
    truss on an Elastic material with eta): N = A (E e + eta e'), e = elongation / L; rate
    dependent, so not a linear type."""

    params = {**Truss.params,
              "eta": Param(check=non_negative, doc="viscous coefficient (stress time)")}
    linear = False

    @classmethod
    def example(cls, ndm):
        coords, params, scale = super().example(ndm)
        return coords, dict(params, eta=30.0), scale

    def set_domain(self, coords):
        super().set_domain(coords)
        self.c_axial = self.p["eta"] * self.p["A"] / self.length
        self.c_global = self.c_axial[:, None, None] * self.b[:, :, None] * self.b[:, None, :]
        self.v = np.zeros((self.n, self.nedof))

    def update(self, u, v):
        self.u, self.v = u, v

    def axial_force(self) -> np.ndarray:
        return super().axial_force() + self.c_axial * np.einsum("ni,ni->n", self.b, self.v)

    def initial_stiffness(self):
        return self.k_global

    def damping(self):
        return self.c_global
