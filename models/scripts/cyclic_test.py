"""Displacement-controlled cyclic test of the paper's triple FP bearing (Figure 5).

Run it with ``fem run models/scripts/cyclic_test.py --set amplitude=75 --out f.h5`` (contract
in docs/scripts.md). Units kN, mm, s; 3D, Z up. The bearing of spec section 4 is modelled by
the Figure 4 assembly (`fem.models.assembly.add_triple_fp`: three `fp_link` elements in series,
gaps G2 and G3 on rigid beams along X). As in the paper's test: the bottom node is fixed, the
top node carries W = 50 kN and, after that, a sinusoidal displacement along X of `amplitude`
for `cycles` cycles of `period` s (its rotations and Y displacement held, as a test machine
holds them). `friction`: "single" (mu1 = 0.02, mu2 = mu3 = 0.01, mu4 = 0.06) or "velocity"
(the slow-fast values, spec eq. 12; the nodes between the links then get the backward-Euler
velocity of the test). `plot`: a PNG/PDF path for the loop drawn over the closed-form loop of
`fem.models.oracle` (a Figure 5 look-alike). `bearing`: "series" (the Figure 4 assembly) or
"triple" (the native `triple_fp` element, `fem.models.native_bearing`, element tag 1, built from
the real bearing; `inner_restrainer` switches its inner slider's restrainers, which the series
model leaves out). `heating` (bearing="triple" only): friction that falls as the sliding surfaces
warm (Kumar, Whittaker & Constantinou 2015; `fem.models.native_bearing.CONTACT_RADIUS`); the
test then has rates (backward-Euler velocities), and the element records each surface's
``temperature``, ``heat_flux`` and ``friction``.

Named responses: ``bearing_displacement`` (mm, top relative to bottom, X) and
``bearing_force_ratio`` (horizontal force / W).
"""

from fem.integrators.imposed_displacement import ImposedDisplacementControl
from fem.models.assembly import add_triple_fp
from fem.models.bearings import paper_bearing, series_parameters
from fem.models.loops import plot_loop
from fem.models.native_bearing import add_triple_fp_element

from fem import Constant, Model, Sine
from fem.expressions import disp, reaction
from fem.parameter_checks import at_least, between, one_of, positive
from fem.recorders import ElementRecorder, NodeRecorder
from fem.responses import StateView
from fem.transient import TransientAnalysis, static_gravity

PARAMETERS = {
    "amplitude": 140.0,  # mm
    "cycles": 2,
    "friction": "single",  # "single" or "velocity"
    "bearing": "series",  # "series": the Figure 4 assembly; "triple": the triple_fp element
    "inner_restrainer": True,  # bearing=triple: the inner slider's restrainers act
    "period": 10.0,  # s, of one cycle
    "steps_per_cycle": 400,
    "hysteresis": "bouc_wen",  # FP link friction model: "bouc_wen" or "plastic"
    "plot": None,  # path of a loop plot over the closed form (PNG or PDF), or None
    "heating": False,  # bearing=triple: friction falls with the surfaces' temperature
}
UNITS = "kN, mm, s"
BEARINGS = ("series", "triple")
CHECKS = {
    "amplitude": positive(),
    "cycles": at_least(1),
    "friction": one_of("single", "velocity"),
    "bearing": one_of(*BEARINGS),
    "period": positive(),
    "steps_per_cycle": between(4, 1_000_000),
    "hysteresis": one_of("bouc_wen", "plastic"),
}
HEIGHT = 125.0  # mm, bottom to top of the assembly (spec section 5 link heights)


def build(amplitude, friction, bearing, period, hysteresis, inner_restrainer=True,
          heating=False):
    """The test model: bearing between node 1 (fixed) and node 2 (loaded, driven)."""
    if bearing not in BEARINGS:
        raise ValueError(f"parameter 'bearing' must be one of {', '.join(BEARINGS)}, got "
                         f"{bearing!r}")
    if heating and bearing != "triple":
        raise ValueError("parameter 'heating' needs bearing='triple' (the native element; the "
                         "series model has no surface temperatures)")
    series = series_parameters(paper_bearing(friction), inner_capacity="unlimited")
    model = Model(ndm=3)
    bottom, top = model.node(1, 0.0, 0.0, 0.0), model.node(2, 0.0, 0.0, HEIGHT)
    model.fix(bottom)
    model.fix(top, "uy", "rx", "ry", "rz")
    if bearing == "series":
        assembly = add_triple_fp(model, bottom, top, series, gaps=2, hysteresis=hysteresis)
    else:
        assembly = add_triple_fp_element(model, 1, bottom, top, paper_bearing(friction),
                                         inner_restrainer=inner_restrainer, heating=heating)
    model.pattern("weight", Constant()).load(top, fz=-series.W)
    model.pattern("drive", Sine(period, amplitude=amplitude)).impose(top, ux=1.0)
    model.response("bearing_displacement", disp(top, "ux") - disp(bottom, "ux"), units="mm",
                   description="top relative to bottom, along X")
    model.response("bearing_force_ratio", -reaction(bottom, "ux") / series.W,
                   units="-", description="horizontal force / W")
    return model, series, assembly


def run(session, amplitude, cycles, friction, bearing, inner_restrainer, period,
        steps_per_cycle, hysteresis, plot, heating):
    model, series, assembly = build(amplitude, friction, bearing, period, hysteresis,
                                    inner_restrainer, heating)
    loop = LoopRecorder(model)
    if bearing == "series":
        elements = [ElementRecorder("fp_links", type_name="fp_link",
                                    responses=("basic_force", "basic_deformation", "Z")),
                    ElementRecorder("gaps", type_name="gap", responses=("axial_force", "closed"))]
    else:
        thermal = ("temperature", "heat_flux", "friction") if heating else ()
        elements = [ElementRecorder("triple_fp", type_name="triple_fp",
                                    responses=("basic_force", "surface_displacement",
                                               "restrainer", "sliding", "regime", *thermal))]
    recorders = session.start(model, [
        NodeRecorder("top", ("displacement", "reaction"), nodes=[1, 2]), *elements])
    with session.stage("weight") as progress:  # not recorded: the test starts after it
        apply_weight(model, progress)
    test = cycle_analysis(model, friction, [*recorders, loop], rates=heating)
    with session.stage("cycles", test, period=period, amplitude=amplitude) as progress:
        test.analyze(cycles * period, period / steps_per_cycle, progress=progress)
    if plot:
        plot_loop(loop.u, loop.f, series, plot, title=f"cyclic test, {amplitude:g} mm",
                  bearing=bearing)


def apply_weight(model, progress=None) -> None:
    """The vertical load W, static, before the cycles (time reset to zero after it)."""
    static_gravity(model, steps=1, patterns=["weight"], progress=progress)


def cycle_analysis(model, friction, recorders, rates=False) -> TransientAnalysis:
    """The displacement-controlled cycles; with velocity-dependent friction (or `rates`: a
    heated bearing, whose flux is its sliding speed times its friction) the nodes between the
    links get the backward-Euler velocity of the test."""
    velocity = "backward_euler" if friction == "velocity" or rates else "none"
    return TransientAnalysis(model, ImposedDisplacementControl(velocity=velocity),
                             recorders=recorders)


class LoopRecorder:
    """Keeps the loop in memory: the named responses bearing_displacement and
    bearing_force_ratio of every step."""

    def __init__(self, model):
        self.responses = [model.responses[name]
                          for name in ("bearing_displacement", "bearing_force_ratio")]
        self.u, self.f = [], []

    def record(self, domain):
        view = StateView(domain)
        u, f = (r.evaluate(view) for r in self.responses)
        self.u.append(u)
        self.f.append(f)
