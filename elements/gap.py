"""Gap: a pin-ended two-node element acting along its own axis (spec sections 5 and 6).

Uses the translational DOFs of its nodes. With e the elongation (u_j - u_i) . x of the line
between the nodes (length; positive when the element lengthens)::

    compression gap (default):   closed when -e >= gap,  axial force q = k (e + gap)   (<= 0)
    tension gap (tension=True):  closed when  e >= gap,  axial force q = k (e - gap)   (>= 0)

and zero force and zero tangent while open. Nodal forces are q (-x, x) (axial force tension
positive, as for the truss). Parameters: `gap` (initial gap, length >= 0), `k` (stiffness after
closing, force/length), `tension` (bool, default False), `mass` (total, lumped half at each node;
default 0). Responses: ``axial_force`` (q), ``deformation`` (e), ``closed`` (0/1). An update of
the group is one compiled call (`gap_update`).
"""

from __future__ import annotations

import numpy as np
from fem.elements import transforms
from fem.elements.base import Param, listed, non_negative, positive
from fem.elements.link import (
    TwoNodeLink,
    axial_basic_matrix,
    basic_values,
    global_force,
    global_matrix,
)

from fem.jit import kernel, record


@kernel
def gap_update(b, u, sign, gap, k, ub, qb, kb, closed, penetration, force, stiffness):
    """The trial state of a group of gaps from the element DOFs u (n, nedof): fills every array
    after `k` in place (`sign` +1 for a tension gap, -1 for a compression gap)."""
    work = np.empty((1, b.shape[2]))
    for e in range(b.shape[0]):
        basic_values(b[e], u[e], ub[e])
        penetration[e] = sign[e] * ub[e, 0] - gap[e]
        closed[e] = penetration[e] >= 0.0
        kb[e, 0, 0] = k[e] if closed[e] else 0.0
        qb[e, 0] = sign[e] * kb[e, 0, 0] * penetration[e]
        global_force(b[e], qb[e], force[e])
        global_matrix(b[e], kb[e], work, stiffness[e])


class Gap(TwoNodeLink):
    params = {
        "gap": Param(0.0, check=non_negative, doc="initial gap (length)"),
        "k": Param(check=positive, doc="stiffness after closing (force/length)"),
        "tension": Param(False, kind=bool, doc="close on elongation instead of shortening"),
        "mass": Param(0.0, check=non_negative, doc="total mass, half at each node"),
    }
    requires_length = True

    @classmethod
    def node_dofs(cls, ndm, ndf):
        return tuple(range(ndm))

    @classmethod
    def example(cls, ndm):
        coords = np.array([[0.0] * ndm, [120.0, -90.0, 30.0][:ndm]])
        return coords, dict(gap=0.005, k=250.0), 0.02

    @classmethod
    def example_states(cls, ndm):
        """Trial states just closed and just open (the kink at -e = gap), for the checker."""
        coords, params, scale = cls.example(ndm)
        axis = (coords[1] - coords[0]) / np.linalg.norm(coords[1] - coords[0])
        out = []
        for e in (-params["gap"] - 0.1 * scale, -params["gap"] + 0.1 * scale):
            u = np.concatenate([np.zeros(ndm), e * axis])
            out.append((u, np.zeros_like(u)))
        return out

    def __init__(self, tags, params, ndm, ndf):
        super().__init__(tags, params, ndm, ndf)
        self.sign = np.where(self.p["tension"], 1.0, -1.0)  # +1: closes in tension
        self.closed = np.zeros(self.n, bool)
        self._penetration = np.zeros(self.n)

    def basic_matrix(self):
        axis, _ = transforms.element_axis(self.coords)
        return axial_basic_matrix(axis)

    def compiled_update(self):
        """(kernel, args, force, stiffness, damping) of this step (`fem.compiled_newton`)."""
        self.new_outputs(False)
        args = UpdateArgs.plain(b=self.b, sign=self.sign, gap=self.p["gap"], k=self.p["k"],
                                ub=self.ub, qb=self.qb, kb=self.kb, closed=self.closed,
                                penetration=self._penetration, force=self.force,
                                stiffness=self.stiffness)
        return _update_args, args, self.force, self.stiffness, None

    def update(self, u, v):
        kernel, args, *_ = self.compiled_update()
        kernel(u, v, args)

    def elastic_energy(self) -> np.ndarray:
        """Energy stored in the closed gaps (n,), for the energy balance."""
        k = self.kb[:, 0, 0]
        return 0.5 * k * np.maximum(self._penetration, 0.0) ** 2

    state_flag_names = ("open/closed",)

    def state_flags(self) -> np.ndarray:
        """Discrete state of the trial (n, 1): closed (failure diagnosis, `fem.algorithms`)."""
        return self.closed[:, None]

    def physical_limits(self, limit: int = 5) -> list[str]:
        """The gaps of the trial state pressed into their stop by more than their gap (a
        restrainer overrun: across a bearing's Figure 4 assembly, twice the displacement
        capacity of its surface), in words (failure diagnosis, `fem.algorithms`)."""
        gap = self.p["gap"]
        over = np.flatnonzero(self.closed & (gap > 0.0) & (self._penetration > gap))
        return [overrun_text(self.type_name, self.tags, over, self._penetration, gap, limit)
                ] if len(over) else []

    def initial_basic_stiffness(self):
        return np.where(self.p["gap"] == 0.0, self.p["k"], 0.0)[:, None, None]

    def response_components(self):
        return {"force": tuple(f"f{i}" for i in range(self.nedof)), "axial_force": ("q",),
                "deformation": ("e",), "closed": ("closed",)}

    def get_response(self, name):
        if name == "axial_force":
            return self.qb.copy()
        if name == "deformation":
            return self.ub.copy()
        if name == "closed":
            return self.closed[:, None].astype(float)
        return super().get_response(name)


def overrun_text(type_name, tags, over, penetration, gap, limit: int) -> str:
    """The words of `Gap.physical_limits` for the elements `over` (indices)."""
    worst = over[int(np.argmax(penetration[over] / gap[over]))]
    return (f"{type_name} {listed(tags[over], limit)} pressed into the restrainer by more than "
            f"the gap (the restrainer was overrun: the bearing passed its displacement "
            f"capacity; {type_name} {int(tags[worst])}: {penetration[worst]:.4g} past a gap of "
            f"{gap[worst]:.4g})")


UpdateArgs = record("UpdateArgs", "b sign gap k ub qb kb closed penetration force stiffness",
                    """The arguments of `gap_update` but u (`Gap.compiled_update`).""")


@kernel
def _update_args(u, v, args):
    """`gap_update` with the `UpdateArgs` of `Gap.compiled_update`; always 0 (cannot fail)."""
    a = UpdateArgs(*args)
    gap_update(a.b, u, a.sign, a.gap, a.k, a.ub, a.qb, a.kb, a.closed, a.penetration, a.force,
               a.stiffness)
    return 0
