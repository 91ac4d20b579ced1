"""Circular gap: a coupled gap on the relative horizontal displacement of two nodes.

With delta = u_j - u_i restricted to the global horizontal plane (X-Y in 3D, Z up; X in 2D)
and n = delta / |delta|, the element is free inside the circle |delta| < gap and, once
|delta| >= gap, pushes the nodes back with a radial force::

    force on node j = -k (|delta| - gap) n,  on node i the opposite (resisting force +/-)

an exact circle (no polygon of uniaxial gaps; what ABAQUS's GAPCYL does). Tangent of the
relative displacement, |delta| > gap (zero inside)::

    K = k (1 - gap/|delta|) (I - n n^T) + k n n^T        (the first term: hoop stiffness)

In 2D it reduces to a gap on |ux_j - ux_i|. The nodes may coincide; when they are not at the
same height the equal and opposite horizontal forces form a couple that the structure around
must carry (as with any zero-length element). Parameters: `gap` (radius, length >= 0), `k`
(force/length). Responses: ``radial_force`` (k (|delta| - gap), >= 0), ``deformation``
(delta), ``closed`` (0/1). An update of the group is one compiled call (`circular_gap_update`).
"""

from __future__ import annotations

import numpy as np
from fem.elements.base import Param, non_negative, positive
from fem.elements.gap import overrun_text
from fem.elements.link import TwoNodeLink, basic_values, global_force, global_matrix

from fem.jit import kernel, record


@kernel
def circular_gap_update(b, u, gap, k, ub, qb, kb, closed, radial, energy, force, stiffness):
    """The trial state of a group of circular gaps from the element DOFs u (n, nedof): fills
    every array after `k` in place."""
    n, m, nedof = b.shape
    nhat, work = np.empty(m), np.empty((m, nedof))
    for e in range(n):
        delta = ub[e]
        basic_values(b[e], u[e], delta)
        size = 0.0
        for i in range(m):
            size += delta[i] * delta[i]
        size = np.sqrt(size)
        closed[e] = size >= gap[e]
        safe = size if size > 0.0 else 1.0
        radial[e] = k[e] * (size - gap[e]) if closed[e] else 0.0
        energy[e] = 0.5 * (radial[e] * radial[e]) / k[e]
        hoop = 1.0 - gap[e] / safe if size > 0.0 else 1.0  # gap == 0 at delta == 0: k I
        for i in range(m):
            nhat[i] = delta[i] / safe
            qb[e, i] = radial[e] * nhat[i]
        for i in range(m):
            for j in range(m):
                eye = 1.0 if i == j else 0.0
                nn = nhat[i] * nhat[j]
                if not closed[e]:
                    kb[e, i, j] = 0.0
                elif size == 0.0:
                    kb[e, i, j] = k[e] * eye
                else:
                    kb[e, i, j] = k[e] * (hoop * (eye - nn) + nn)
        global_force(b[e], qb[e], force[e])
        global_matrix(b[e], kb[e], work, stiffness[e])


class CircularGap(TwoNodeLink):
    params = {
        "gap": Param(check=non_negative, doc="radius of the free circle (length)"),
        "k": Param(check=positive, doc="radial stiffness after contact (force/length)"),
    }

    @classmethod
    def node_dofs(cls, ndm, ndf):
        return (0, 1) if ndm == 3 else (0,)

    @classmethod
    def example(cls, ndm):
        return np.zeros((2, ndm)), dict(gap=0.01, k=250.0), 0.02

    @classmethod
    def example_states(cls, ndm):
        """Trial states just outside and just inside the free circle, for the checker."""
        _, params, scale = cls.example(ndm)
        direction = np.array([0.6, 0.8]) if ndm == 3 else np.array([1.0])
        out = []
        for size in (params["gap"] + 0.1 * scale, params["gap"] - 0.1 * scale):
            u = np.concatenate([np.zeros_like(direction), size * direction])
            out.append((u, np.zeros_like(u)))
        return out

    def __init__(self, tags, params, ndm, ndf):
        super().__init__(tags, params, ndm, ndf)
        self.closed = np.zeros(self.n, bool)
        self.radial = np.zeros(self.n)
        self.energy = np.zeros(self.n)

    def basic_matrix(self):
        m = self.dofs_per_node
        eye = np.eye(m)
        return np.broadcast_to(np.concatenate([-eye, eye], axis=1), (self.n, m, 2 * m)).copy()

    def compiled_update(self):
        """(kernel, args, force, stiffness, damping) of this step (`fem.compiled_newton`)."""
        self.new_outputs(False)
        args = UpdateArgs.plain(b=self.b, gap=self.p["gap"], k=self.p["k"], ub=self.ub,
                                qb=self.qb, kb=self.kb, closed=self.closed, radial=self.radial,
                                energy=self.energy, force=self.force, stiffness=self.stiffness)
        return _update_args, args, self.force, self.stiffness, None

    def update(self, u, v):
        kernel, args, *_ = self.compiled_update()
        kernel(u, v, args)

    def elastic_energy(self) -> np.ndarray:
        """Energy stored in the closed gaps (n,), for the energy balance."""
        return self.energy.copy()

    state_flag_names = ("open/closed",)

    def state_flags(self) -> np.ndarray:
        """Discrete state of the trial (n, 1): in contact (failure diagnosis)."""
        return self.closed[:, None]

    def physical_limits(self, limit: int = 5) -> list[str]:
        """As `Gap.physical_limits`: the ring pressed outwards by more than its gap."""
        gap, k = self.p["gap"], self.p["k"]
        penetration = np.where(self.closed, self.radial / np.where(k > 0.0, k, np.inf), 0.0)
        over = np.flatnonzero(self.closed & (gap > 0.0) & (penetration > gap))
        return [overrun_text(self.type_name, self.tags, over, penetration, gap, limit)
                ] if len(over) else []

    def initial_basic_stiffness(self):
        m = self.dofs_per_node
        return np.where(self.p["gap"] == 0.0, self.p["k"], 0.0)[:, None, None] * np.eye(m)

    def response_components(self):
        comps = ("dx", "dy") if self.ndm == 3 else ("dx",)
        return {"force": tuple(f"f{i}" for i in range(self.nedof)), "radial_force": ("q",),
                "deformation": comps, "closed": ("closed",)}

    def get_response(self, name):
        if name == "radial_force":
            return self.radial[:, None].copy()
        if name == "deformation":
            return self.ub.copy()
        if name == "closed":
            return self.closed[:, None].astype(float)
        return super().get_response(name)


UpdateArgs = record("UpdateArgs", "b gap k ub qb kb closed radial energy force stiffness",
                    """The arguments of `circular_gap_update` but u
(`CircularGap.compiled_update`).""")


@kernel
def _update_args(u, v, args):
    """`circular_gap_update` with the `UpdateArgs` of `CircularGap.compiled_update`; always 0."""
    a = UpdateArgs(*args)
    circular_gap_update(a.b, u, a.gap, a.k, a.ub, a.qb, a.kb, a.closed, a.radial, a.energy,
                        a.force, a.stiffness)
    return 0
