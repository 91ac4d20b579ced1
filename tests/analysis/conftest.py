"""Test-only element types and helpers for the transient-analysis tests (not product code).

* ``test_friction_spring``: two-node spring along global X with an elastic-perfectly-plastic
  (rigid-plastic with elastic stiffness ``k``) friction law, return mapping, a yield force
  that may depend on the slip velocity (spec eq. 12 form: fy + (fy_fast - fy)(1 - exp(-rate
  |v|))), and an optional viscous dashpot ``c`` in parallel. It tracks its own dissipated
  energy (sum of f dup) and reports ``elastic_energy``. ``max_step`` makes it raise
  `ElementError` when the trial deformation is farther than that from the committed one (a
  stand-in for a local iteration that fails for large increments); ``bad_tangent`` scales
  its tangent stiffness (a misleading tangent; the initial stiffness stays right).
* ``test_atan_spring``: F = f0 atan(du / u0) along X, for which plain Newton diverges when
  started far from the solution.
"""

from __future__ import annotations

import numpy as np
import pytest
from fem.elements.base import ElementGroup, Param, non_negative, positive

from fem import registry
from fem.errors import ElementError

PAIR = np.array([[1.0, -1.0], [-1.0, 1.0]])


class FrictionSpring(ElementGroup):
    params = {
        "k": Param(check=positive, doc="elastic stiffness"),
        "fy": Param(check=positive, doc="yield (friction) force at zero slip rate"),
        "fy_fast": Param(None, check=positive, doc="yield force at high slip rate"),
        "rate": Param(0.0, check=non_negative, doc="rate parameter (time/length)"),
        "c": Param(0.0, check=non_negative, doc="parallel viscous coefficient"),
        "max_step": Param(1e300, check=positive, doc="largest trial increment accepted"),
        "bad_tangent": Param(1.0, check=positive, doc="factor on the tangent stiffness"),
    }

    @classmethod
    def node_dofs(cls, ndm, ndf):
        return (0,)

    @classmethod
    def example(cls, ndm):  # for the registry-wide element contract tests (tests/core)
        coords = np.zeros((2, ndm))
        coords[1, 0] = 1.0
        return coords, {"k": 50.0, "fy": 0.5, "fy_fast": 1.0, "rate": 2.0, "c": 0.1}, 0.1

    def set_domain(self, coords):
        super().set_domain(coords)
        p = self.p
        self.fy_fast = np.array([fy if f is None else f for fy, f in
                                 zip(p["fy"], p["fy_fast"], strict=True)], dtype=float) \
            if isinstance(p["fy_fast"], list) else p["fy_fast"]
        self.up_c = np.zeros(self.n)
        self.diss_c = np.zeros(self.n)
        self.du_c = np.zeros(self.n)
        self.update(np.zeros((self.n, 2)), np.zeros((self.n, 2)))

    def update(self, u, v):
        p = self.p
        du, dv = u[:, 1] - u[:, 0], v[:, 1] - v[:, 0]
        far = np.abs(du - self.du_c) > p["max_step"]
        if np.any(far):
            raise ElementError(f"test_friction_spring {self.tags[far].tolist()}: trial "
                               f"increment {np.abs(du - self.du_c)[far].max():.3g} exceeds "
                               "max_step", element_type=self.type_name, tags=self.tags[far])
        delta = self.fy_fast - p["fy"]
        decay = np.exp(-p["rate"] * np.abs(dv))
        fy = p["fy"] + delta * (1.0 - decay)
        f_trial = p["k"] * (du - self.up_c)
        self.slip = np.abs(f_trial) > fy
        s = np.sign(f_trial)
        self.f = np.where(self.slip, fy * s, f_trial)
        self.up = du - self.f / p["k"]
        self.kt = np.where(self.slip, 0.0, p["k"])
        self.ct = p["c"] + np.where(self.slip, delta * p["rate"] * decay * np.sign(dv) * s, 0.0)
        self.force = self.f + p["c"] * dv
        self.du, self.diss = du, self.diss_c + np.abs(self.f * (self.up - self.up_c))

    def resisting_force(self):
        return np.stack([-self.force, self.force], axis=1)

    def tangent_stiffness(self):
        return (self.p["bad_tangent"] * self.kt)[:, None, None] * PAIR

    def initial_stiffness(self):
        return self.p["k"][:, None, None] * PAIR

    def damping(self):
        return self.ct[:, None, None] * PAIR

    def elastic_energy(self):
        return 0.5 * self.f**2 / self.p["k"]

    def commit_state(self):
        np.copyto(self.up_c, self.up)
        np.copyto(self.diss_c, self.diss)
        np.copyto(self.du_c, self.du)

    def revert_to_last_commit(self):
        pass  # the next update recomputes the trial state from the committed one

    def revert_to_start(self):
        for a in (self.up_c, self.diss_c, self.du_c):
            a[:] = 0.0

    def response_components(self):
        return {"force": ("f",), "dissipated": ("E",), "slip": ("s",)}

    def get_response(self, name):
        return {"force": self.force, "dissipated": self.diss_c,
                "slip": self.slip.astype(float)}[name][:, None]


class AtanSpring(ElementGroup):
    params = {"f0": Param(check=positive), "u0": Param(check=positive)}

    @classmethod
    def node_dofs(cls, ndm, ndf):
        return (0,)

    @classmethod
    def example(cls, ndm):
        coords = np.zeros((2, ndm))
        coords[1, 0] = 1.0
        return coords, {"f0": 1.0, "u0": 0.5}, 1.0

    def update(self, u, v):
        self.du = u[:, 1] - u[:, 0]

    def resisting_force(self):
        f = self.p["f0"] * np.arctan(self.du / self.p["u0"])
        return np.stack([-f, f], axis=1)

    def tangent_stiffness(self):
        k = self.p["f0"] / self.p["u0"] / (1.0 + (self.du / self.p["u0"]) ** 2)
        return k[:, None, None] * PAIR

    def initial_stiffness(self):
        return (self.p["f0"] / self.p["u0"])[:, None, None] * PAIR


registry.register("test_friction_spring", FrictionSpring)
registry.register("test_atan_spring", AtanSpring)


class HistoryRecorder:
    """Records committed time, chosen node DOF values and step_info after every step."""

    def __init__(self, node, dof="ux", what="disp"):
        self.node, self.dof, self.what = node, dof, what
        self.t, self.x, self.info = [], [], []

    def record(self, domain):
        self.t.append(domain.committed.time)
        self.x.append(domain.node_values(self.what, self.node, self.dof))
        self.info.append(dict(domain.step_info))

    def arrays(self):
        return np.array(self.t), np.array(self.x)


@pytest.fixture
def history():
    return HistoryRecorder
