"""The paper's isolated shear building in 3D on four triple FP bearings (Figures 6-10).

Run it with ``fem run models/scripts/shear_building.py [--set direction=xy ...]`` or ``fem demo``
(contract in docs/scripts.md). Units kN, mm, s; Z up. The one-story, one-by-one-bay frame of
spec section 7 (`fem.models.isolated_building`): rigid roof and basemat as exact rigid-body
constraints, 200 kN lumped at the joints (1/3 basemat, 2/3 roof), fixed-base period 0.20 s, on
four bearings of spec sections 4-6 (`bearing="series"`: the Figure 4 assembly, three `fp_link`
elements in series with restrainer gaps on rigid beams; `bearing="triple"`: the native
`triple_fp` element, whose restrainers are exact circles, so `gaps` does not apply to it).

Stage "gravity": the joint weights, static (50 kN per bearing); or, with ``gravity="ramp"``, the
paper's 10 s ramp in a transient analysis (not recorded). Stage "earthquake": El Centro 1940
(PEER) x `scale`, uniform along `direction`: ``x`` (component 180 along X), ``y`` (180 along Y)
or ``xy`` (180 along X and 270 along Y); or the PEER AT2 files `record_x` (along X, with ``x``
and ``xy``) and `record_y` (along Y, with ``y`` and ``xy``) in their place (zero after their
end); for `duration` s with HHT-alpha (`alpha`; why -0.1:
`isolated_sdof.py`), Newton with a line search first for the series model (a quarter fewer
iterations than plain Newton first, the same peaks; README "Performance"), plain Newton first
for the native element (the line search takes it no fewer iterations).

`gaps`: restrainers of FP elements 2 and 3 - 2 (one on each side along the excitation axis;
only for one axis), 4, 8, 16, ... (an N-gon, the first gap along X) or ``"circle"`` (exact);
None: 2 along one axis, 8 (the paper's octagon) with ``xy``.

Superstructure damping 0.25 % at 0.20 s, stiffness-proportional on the column group
(``elastic_beam_3d``) only, initial stiffness: the isolators (``fp_link``, gap groups) get none,
and the rigid-body motion on the isolators does not deform the columns, so the isolated mode is
not damped either (docs/damping.md).

`heating` (bearing="triple" only): friction that falls as the bearings' sliding surfaces warm
(Kumar, Whittaker & Constantinou 2015; `fem.models.native_bearing.CONTACT_RADIUS`), each
surface's ``temperature``, ``heat_flux`` and ``friction`` recorded.

`friction_factor` multiplies every friction coefficient of every bearing, in both bearing
models (the bounding properties of a design study, `fem study suite --bounds`). `LIMITS` declares
the physical limits of the named responses that `fem study suite` labels a run by: the
bearing's total displacement capacity d1 + d2 + d3 + d4 = 166 mm (the paper's Table 3; the inner
slider then meets its restrainers and the bearing stiffens) on the plan resultant of the
isolation system's displacement, and uplift, an axial force <= 0 in any bearing.
"""

from fem.integrators.hht import HHT
from fem.models.bearings import paper_bearing
from fem.models.buildings import G
from fem.models.ground_motions import el_centro
from fem.models.isolated_building import build_isolated_building, first_newton

from fem.damping import Rayleigh
from fem.errors import ModelError
from fem.groundmotion import read_at2
from fem.loads import Ramp
from fem.parameter_checks import at_least, between, either, greater_than, one_of, positive
from fem.recorders import ElementRecorder, NodeRecorder
from fem.transient import TransientAnalysis, hold_loads, static_gravity

PARAMETERS = {
    "direction": "x",  # "x", "y" or "xy"
    "scale": 2.15,  # record scale factor (the paper's)
    "dt": 0.005,  # s, analysis step
    "duration": 40.0,  # s of the record
    "gaps": None,  # 2, 4, 8, ... or "circle"; None: 2 along one axis, 8 with xy
    "friction": "velocity",  # "velocity" (spec section 4), "single" (slow) or "fast" values
    "bearing": "series",  # "series" or "triple" (fem.models.isolated_building.BEARING_BUILDERS)
    "alpha": -0.1,  # HHT alpha in [-1/3, 0]
    "gravity": "static",  # "static" or "ramp" (the paper's 10 s ramp, dynamic)
    "record_x": None,  # PEER AT2 file along X; None: El Centro 180
    "record_y": None,  # PEER AT2 file along Y; None: El Centro 270 with xy, 180 with y
    "friction_factor": 1.0,  # multiplies every friction coefficient
    "heating": False,  # bearing=triple: friction falls with the surfaces' temperature
}
CHECKS = {
    "direction": one_of("x", "y", "xy"),
    "scale": at_least(0),
    "dt": between(1e-5, 0.1),
    "duration": positive(),
    "gaps": either(one_of(None, "circle"), at_least(2)),
    "friction": one_of("velocity", "single", "fast"),
    "bearing": one_of("series", "triple"),
    "alpha": between(-1 / 3, 0),
    "gravity": one_of("static", "ramp"),
    "friction_factor": greater_than(0),
}
UNITS = "kN, mm, s"
RECORDS = {"x": (("x", "180"),), "y": (("y", "180"),), "xy": (("x", "180"), ("y", "270"))}
RAMP = 10.0  # s, the paper's gravity rise time
CAPACITY = sum(paper_bearing().d)  # mm, d1 + d2 + d3 + d4 (Table 3): 166
# name: (lower, upper, what): a run passes a limit when the response reaches lower or upper
LIMITS = {"isolator_displacement": (None, CAPACITY, "bearing displacement capacity"),
          **{f"bearing_axial_force_{i}": (0.0, None, f"uplift of bearing {i}")
             for i in range(1, 5)}}


def resolve_gaps(direction: str, gaps):
    """The gap setting for `direction` (None -> 2 along one axis, 8 for xy), checked."""
    if direction not in RECORDS:
        raise ModelError(f"shear building: direction must be 'x', 'y' or 'xy', got "
                         f"{direction!r}")
    if gaps is None:
        return 8 if direction == "xy" else 2
    if gaps == 2 and direction == "xy":
        raise ModelError("shear building: gaps=2 restrains one axis only; use 4, 8, ... or "
                         "'circle' with direction='xy'")
    return gaps


def build(direction="x", gaps=None, friction="velocity", bearing="series", friction_factor=1.0,
          heating=False):
    """The building (`IsolatedBuilding`) for `direction`, gaps resolved."""
    gaps = resolve_gaps(direction, gaps)
    axis = 90.0 if (direction == "y" and gaps == 2) else 0.0
    return build_isolated_building(friction=friction, gaps=gaps, axis=axis, bearing=bearing,
                                   friction_factor=friction_factor, heating=heating)


def records(direction: str, record_x=None, record_y=None) -> list:
    """(axis, GroundMotion in g) of each excitation: the files given, else El Centro."""
    files = {"x": record_x, "y": record_y}
    return [(axis, read_at2(files[axis]) if files[axis] is not None else el_centro(component))
            for axis, component in RECORDS[direction]]


def apply_gravity(building, kind: str, dt: float, alpha: float, progress=None) -> None:
    """Static gravity, or the paper's ramp over RAMP s (transient); time is then reset to 0."""
    model = building.model
    if kind == "static":
        static_gravity(model, steps=1, patterns=["gravity"], progress=progress)
    elif kind == "ramp":
        model.patterns["gravity"].series = Ramp(RAMP)
        TransientAnalysis(model, HHT(alpha)).analyze(RAMP, dt, progress=progress)
        hold_loads(model, ["gravity"])
        model.domain().reset_time(0.0)
    else:
        raise ModelError(f"shear building: gravity must be 'static' or 'ramp', got {kind!r}")


def superstructure_damping():
    """0.25 % at 0.20 s on the columns only (see the module docstring)."""
    return Rayleigh.stiffness_proportional(0.0025, 0.20, groups=("elastic_beam_3d",))


def run(session, direction, scale, dt, duration, gaps, friction, bearing, alpha, gravity,
        record_x, record_y, friction_factor, heating):
    motions = records(direction, record_x, record_y)
    building = build(direction, gaps, friction, bearing, friction_factor, heating)
    b1 = building.bearings[0]
    nodes = [building.frame.base_master, building.frame.roof_master]
    if b1.handle is not None and hasattr(b1.handle, "link_nodes"):
        nodes += b1.handle.link_nodes[1:-1]
    recorders = session.start(building.model, [
        NodeRecorder("nodes", ("displacement", "absolute_acceleration"), nodes=nodes),
        ElementRecorder("fp_links", type_name="fp_link",
                        responses=("basic_force", "basic_deformation", "Z", "sliding"))
        if bearing == "series" else
        ElementRecorder("triple_fp", type_name="triple_fp",
                        responses=("basic_force", "surface_displacement", "Z", "sliding",
                                   *(("temperature", "heat_flux", "friction") if heating
                                     else ()))),
    ])
    with session.stage("gravity", kind=gravity) as progress:  # not recorded
        apply_gravity(building, gravity, dt, alpha, progress)
    for axis, motion in motions:
        building.model.uniform_excitation(axis, motion.scaled(scale), g=G)
    analysis = TransientAnalysis(building.model, HHT(alpha), first_newton(bearing),
                                 damping=superstructure_damping(), recorders=recorders)
    with session.stage("earthquake", analysis, dt=dt, scale=scale, direction=direction,
                       gaps=str(resolve_gaps(direction, gaps))) as progress:
        analysis.analyze(duration, dt, progress=progress)
