"""A fast stand-in for models/scripts/shear_building.py: same parameters, same named responses.

No dynamics: a static push of a linear spring supplies `duration / dt` steps, and the responses
are made up from the pseudo-time t in [0, 1]: the slider of FP elements 2 and 3 goes once
round the restrainer, at its outline - the N-gon whose inscribed circle has radius dbar (reach
dbar / cos(angle from the nearest gap normal), spec section 6) or the circle - so that the
resultant peaks at dbar sec(pi/N) (at a corner, when 2N divides the step count) or dbar. The
other responses scale with `scale`. gaps must be 'circle' or an integer >= 2 (as the real
script's).
"""

import math

from fem.integrators.load_control import LoadControl
from fem.models.bearings import paper_bearing, series_parameters

from fem import Linear, Model, ModelError, StaticAnalysis
from fem.parameter_checks import at_least, between, either, one_of, positive

PARAMETERS = {"direction": "x", "scale": 2.15, "dt": 0.005, "duration": 40.0, "gaps": 2,
              "friction": "velocity", "bearing": "series", "alpha": -0.1}
CHECKS = {"dt": positive(), "duration": positive(), "scale": at_least(0),
          "gaps": either(one_of("circle"), at_least(2)), "alpha": between(-1 / 3, 0)}
UNITS = "kN, mm, s"


def run(session, direction, scale, dt, duration, gaps, friction, bearing, alpha):
    if gaps != "circle" and not (isinstance(gaps, int) and gaps >= 2):
        raise ModelError(f"gaps must be 'circle' or an integer >= 2, got {gaps!r}")
    dbar = series_parameters(paper_bearing(friction)).elements[1].d
    steps = int(round(duration / dt))

    def reach(theta):
        if gaps == "circle":
            return dbar
        sector = 2.0 * math.pi / gaps
        off = (theta + 0.5 * sector) % sector - 0.5 * sector  # angle from the nearest normal
        return dbar / math.cos(off)

    def fp(s, axis, ratio=1.0):
        theta = 2.0 * math.pi * s.time
        r = ratio * reach(theta) * min(1.0, scale / 2.15)
        return r * (math.cos(theta) if axis == "x" else math.sin(theta)) if axis else r

    m = Model(ndm=2, ndf=2)
    m.node(1, 0.0, 0.0)
    m.node(2, 1.0, 0.0)
    m.fix(1)
    m.fix(2, "uy")
    m.element("truss", 1, (1, 2), E=1.0, A=1.0)
    m.pattern("push", series=Linear()).load(2, fx=1.0)
    for e, ratio in ((2, 1.0), (3, 0.99)):
        for axis in ("x", "y"):
            m.response(f"fp{e}_displacement_{axis}",
                       lambda s, a=axis, q=ratio: fp(s, a, q), units="mm")
        m.response(f"fp{e}_displacement", lambda s, q=ratio: fp(s, None, q), units="mm")
    for axis in ("x", "y"):
        m.response(f"isolator_displacement_{axis}",
                   lambda s, a=axis: 2.5 * fp(s, a) + 10.0 * scale, units="mm")
        m.response(f"roof_acceleration_{axis}", lambda s, a=axis: -0.01 * fp(s, a), units="g")
        m.response(f"drift_{axis}", lambda s, a=axis: 0.1 * fp(s, a), units="mm")
    m.response("isolator_displacement", lambda s: 2.5 * fp(s, None) + 10.0 * scale, units="mm")
    m.response("roof_acceleration", lambda s: 0.01 * fp(s, None), units="g")
    m.response("drift", lambda s: 0.1 * fp(s, None), units="mm")
    m.response("base_shear_ratio", lambda s: 0.002 * fp(s, None) + 0.06)
    recorders = session.start(m)
    analysis = StaticAnalysis(m, LoadControl(1.0 / steps), recorders=recorders)
    with session.stage("fake", analysis) as progress:
        analysis.analyze(steps, progress=progress)
