"""A fast stand-in for shear_building.py in suite studies: the suite's parameters, a static
push of a linear truss for 10 steps, and made-up responses from the records' PGAs.

``displacement_x`` = 100 PGA_x scale / friction_factor t (mm, pseudo-time t in [0, 1], PGA in g
of record_x), the same with Y, and ``displacement`` their resultant; ``axial_force`` = 50 - t
scale. LIMITS: displacement capacity 100 mm, uplift (axial_force <= 0). A scale above
`fail_above` fails after the push (a numerical failure with the push's steps kept).
"""

import math

from fem.integrators.load_control import LoadControl

from fem import Linear, Model, StaticAnalysis
from fem.errors import AnalysisError
from fem.groundmotion import read_at2

PARAMETERS = {"direction": "xy", "record_x": None, "record_y": None, "scale": 1.0,
              "friction_factor": 1.0, "duration": 1.0, "fail_above": 1e9}
UNITS = "kN, mm, s"
LIMITS = {"displacement": (None, 100.0, "displacement capacity"),
          "axial_force": (0.0, None, "uplift")}


def run(session, direction, record_x, record_y, scale, friction_factor, duration, fail_above):
    pga = {a: read_at2(f).pga if f is not None else 0.0
           for a, f in (("x", record_x), ("y", record_y))}
    m = Model(ndm=2, ndf=2)
    m.node(1, 0.0, 0.0)
    m.node(2, 1.0, 0.0)
    m.fix(1)
    m.fix(2, "uy")
    m.element("truss", 1, (1, 2), E=1.0, A=1.0)
    m.pattern("push", series=Linear()).load(2, fx=1.0)

    def d(s, axis):
        return 100.0 * pga[axis] * scale / friction_factor * s.time

    m.response("displacement_x", lambda s: d(s, "x"), units="mm")
    m.response("displacement_y", lambda s: d(s, "y"), units="mm")
    m.response("displacement", lambda s: math.hypot(d(s, "x"), d(s, "y")), units="mm")
    m.response("axial_force", lambda s: 50.0 - s.time * scale, units="kN")
    recorders = session.start(m)
    analysis = StaticAnalysis(m, LoadControl(0.1), recorders=recorders)
    with session.stage("push", analysis) as progress:
        analysis.analyze(10, progress=progress)
    if scale > fail_above:
        with session.stage("more", analysis):
            raise AnalysisError(f"made to fail: scale {scale:g} > {fail_above:g}")
