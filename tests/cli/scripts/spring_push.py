"""Load-controlled push of a saturating spring, F = Fy tanh(k u / Fy) (a test script).

Node 1 fixed, node 2 moves along X only; a load `load` x t at node 2. Equilibrium holds while
load x t < Fy, with u(t) = (Fy / k) atanh(load t / Fy); beyond it there is no solution, so a
load above Fy makes the analysis fail to converge at the first step with load x t >= Fy.
`pause` (s) slows every step down, for tests that stop a run part-way.
"""

import time

import numpy as np
from fem.elements.base import ElementGroup, Param, positive
from fem.integrators.load_control import LoadControl

from fem import Linear, Model, StaticAnalysis, registry
from fem.recorders import ElementRecorder, NodeRecorder

PARAMETERS = {"steps": 100, "load": 0.5, "k": 2.0, "Fy": 1.0, "pause": 0.0,
              "flush_every": 100, "label": "plain"}
UNITS = "kN, mm, s"


class TanhSpring(ElementGroup):
    """F = Fy tanh(k du / Fy) between two nodes along X; reports force and deformation."""

    params = {"k": Param(check=positive), "Fy": Param(check=positive)}

    @classmethod
    def node_dofs(cls, ndm, ndf):
        return (0,)

    def set_domain(self, coords):
        super().set_domain(coords)
        self.du = np.zeros(self.n)

    def update(self, u, v):
        self.du = u[:, 1] - u[:, 0]

    def _force(self):
        return self.p["Fy"] * np.tanh(self.p["k"] * self.du / self.p["Fy"])

    def resisting_force(self):
        f = self._force()
        return np.stack([-f, f], axis=1)

    def tangent_stiffness(self):
        kt = self.p["k"] * (1.0 - np.tanh(self.p["k"] * self.du / self.p["Fy"]) ** 2)
        # a floor, active only far beyond any equilibrium, so Newton runs out of iterations
        # there instead of meeting an exactly singular tangent
        kt = np.maximum(kt, 1e-6 * self.p["k"])
        return kt[:, None, None] * np.array([[1.0, -1.0], [-1.0, 1.0]])

    def initial_stiffness(self):
        return self.p["k"][:, None, None] * np.array([[1.0, -1.0], [-1.0, 1.0]])

    def response_components(self):
        return {"force": ("N",), "deformation": ("du",), "saturated": ("flag",)}

    def get_response(self, name):
        if name == "force":
            return self._force()[:, None]
        if name == "deformation":
            return self.du[:, None]
        if name == "saturated":
            return (np.abs(self._force()) > 0.9 * self.p["Fy"])[:, None]
        return super().get_response(name)


registry.register("test_tanh_spring", TanhSpring)


def run(session, steps, load, k, Fy, pause, flush_every, label):
    m = Model(ndm=2, ndf=2)
    m.node(1, 0.0, 0.0)
    m.node(2, 100.0, 0.0)
    m.fix(1)
    m.fix(2, "uy")
    m.element("test_tanh_spring", 1, (1, 2), k=k, Fy=Fy)
    m.pattern("push", series=Linear()).load(2, fx=load)
    m.response("tip", lambda s: s.disp(2, "ux"), units="mm")
    m.response("spring_force", lambda s: -s.reaction(1, "ux"), units="kN")
    recorders = session.start(m, [NodeRecorder("tip_node", ("displacement", "reaction"), [1, 2]),
                                  ElementRecorder("spring", type_name="test_tanh_spring",
                                                  every=3)],
                              flush_every=flush_every, flush_seconds=3600.0)
    analysis = StaticAnalysis(m, LoadControl(1.0 / steps), recorders=recorders)
    with session.stage("push", analysis) as progress:
        def slow(fraction):
            time.sleep(pause)
            progress(fraction)
        analysis.analyze(steps, progress=slow)
