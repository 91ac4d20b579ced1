"""Static pushover of a one-bay portal frame (2D, elastic columns and beam), after gravity.

Run it with ``fem run models/scripts/portal_pushover.py [--set steps=4000 ...]``; the input
script contract is in docs/scripts.md. Units kN, mm, s. Columns fixed at their base (nodes 1 and
2), beam between their tops (nodes 3 and 4). Stage "gravity" applies `weight` (half on each top
node) in 10 load-controlled steps; stage "pushover" then adds the lateral load at node 3 from 0
to `lateral_load` in `steps` steps, with gravity held. Pseudo-time runs 0 -> 1 (gravity) and
1 -> 2 (pushover).

With axially rigid members the slope-deflection method gives the sway drift
Delta = P h^2 (4 kc + 6 kb) / (4 kc (6 kc + 36 kb)), kc = E Ic / h, kb = E Ib / L, which tends to
P h^3 / (24 E Ic) for a rigid beam (the test of this script checks the recorded drift against it).
"""

from fem.integrators.load_control import LoadControl

from fem import Model, Path, Ramp, StaticAnalysis
from fem.expressions import disp, element, reaction
from fem.parameter_checks import at_least, between, positive
from fem.recorders import ElementRecorder, NodeRecorder

PARAMETERS = {
    "steps": 2000,  # load steps of the pushover stage
    "lateral_load": 50.0,  # kN, at node 3, along +X
    "weight": 500.0,  # kN, gravity, half on each top node
    "height": 3000.0,  # mm, story height
    "span": 6000.0,  # mm, bay width
    "record_every": 10,  # element forces every this many steps
}
CHECKS = {
    "steps": between(1, 10_000_000),
    "weight": at_least(0),
    "height": positive(),
    "span": positive(),
    "record_every": at_least(1),
}
UNITS = "kN, mm, s"

E = 200.0  # kN/mm^2
COLUMN = dict(E=E, A=1.0e6, Iz=1.0e8)  # A large: axially (nearly) rigid, as the closed form
BEAM = dict(E=E, A=1.0e6, Iz=2.0e8)
GRAVITY_STEPS = 10


def build(lateral_load, weight, height, span) -> Model:
    """The portal frame with its gravity and lateral load patterns and named responses."""
    m = Model(ndm=2)
    for tag, x, y in ((1, 0.0, 0.0), (2, span, 0.0), (3, 0.0, height), (4, span, height)):
        m.node(tag, x, y)
    m.fix(1)
    m.fix(2)
    m.element("elastic_beam_2d", 1, (1, 3), **COLUMN)
    m.element("elastic_beam_2d", 2, (2, 4), **COLUMN)
    m.element("elastic_beam_2d", 3, (3, 4), **BEAM)
    gravity = m.pattern("gravity", series=Ramp(1.0))  # reaches 1 at t = 1, then held
    gravity.load(3, fy=-weight / 2).load(4, fy=-weight / 2)
    lateral = m.pattern("lateral", series=Path([1.0, 2.0], [0.0, 1.0], hold=True))
    lateral.load(3, fx=lateral_load)

    base_shear = -(reaction(1, "ux") + reaction(2, "ux"))
    m.response("roof_drift", (disp(3, "ux") + disp(4, "ux")) / 2, units="mm",
               description="mean lateral displacement of the beam ends")
    m.response("base_shear", base_shear, units="kN", description="sum of base reactions, +X")
    m.response("base_shear_ratio", base_shear / weight, units="-",
               description="base shear / weight")
    m.response("left_column_axial", element(1, "local_force", "N_i"), units="kN",
               description="axial force at the base of the left column (local, end i)")
    return m


def run(session, steps, lateral_load, weight, height, span, record_every):
    model = build(lateral_load, weight, height, span)
    recorders = session.start(model, [
        NodeRecorder("nodes", ("displacement", "reaction")),
        ElementRecorder("frame", type_name="elastic_beam_2d", responses="local_force",
                        every=record_every),
    ])
    gravity = StaticAnalysis(model, LoadControl(1.0 / GRAVITY_STEPS), recorders=recorders)
    with session.stage("gravity", gravity) as progress:
        gravity.analyze(GRAVITY_STEPS, progress=progress)
    push = StaticAnalysis(model, LoadControl(1.0 / steps), recorders=recorders)
    with session.stage("pushover", push) as progress:
        push.analyze(steps, progress=progress)

