"""One triple FP bearing (the Figure 4 series assembly) under its quarter of the paper's building.

Run it with ``fem run models/scripts/isolated_sdof.py [--set dt=0.001 ...]`` (contract in
docs/scripts.md). Units kN, mm, s; 2D, Y up. The four-bearing shear building of Fenz &
Constantinou (2008) moving along one principal axis is four copies of this model
(`fem.models.buildings.add_bearing_share`): a basemat node (16.67 kN) on the bearing of spec
sections 4-6 (three `fp_link` elements in series with velocity-dependent friction and the
paper's yield displacement uy = 0.01 mm, gaps G2 and G3 on rigid beams), and a roof node
(33.33 kN) on a column giving the fixed-base period of 0.20 s.

Stage "gravity": the 50 kN on the bearing, static. Stage "earthquake": El Centro 1940
(`component`, PEER) x `scale` along X for `duration` s with HHT-alpha (`alpha`; the first
Newton algorithm as in `shear_building.py`): its
numerical damping of high frequencies (spectral radius (1 + alpha)/(1 - alpha) = 0.82 at
-0.1) removes the spurious oscillation that the trapezoidal rule leaves in the velocities of
the nearly massless nodes between the links, which velocity-dependent friction would feel;
at dt = 0.005 s its damping of the 0.2 s superstructure mode is still small (peaks within
1.5 % of dt = 0.001 s; -1/3 would cost 9 % of the drift there). Superstructure damping: 0.25 %
stiffness-proportional on the column only (docs/damping.md). `energy`: the energy balance terms
(`fem.energy`) as named responses ``energy_*`` (kN mm).

`bearing`: "series" (the Figure 4 assembly, above) or "triple" (the native `triple_fp` element
from the real bearing, `fem.models.native_bearing`, element tag 2, inner restrainer per
`inner_restrainer`); with "triple" fp2/fp3_displacement_x are the series-model equivalents of
the surface displacements (u1 (Reff1 - Reff2)/Reff1, u4 (Reff4 - Reff3)/Reff4, spec section 3)
and surface1/surface4_displacement_x the plan displacements on surfaces 1 and 4 themselves.
`heating` (bearing="triple" only): friction that falls as the sliding surfaces warm (Kumar,
Whittaker & Constantinou 2015; `fem.models.native_bearing.CONTACT_RADIUS`), each surface's
``temperature``, ``heat_flux`` and ``friction`` recorded.
"""

from fem.integrators.hht import HHT
from fem.models.assembly import add_triple_fp
from fem.models.bearings import paper_bearing, series_parameters
from fem.models.buildings import G, add_bearing_share
from fem.models.ground_motions import el_centro
from fem.models.isolated_building import first_newton
from fem.models.native_bearing import add_triple_fp_element

from fem import Constant, Model
from fem.damping import Rayleigh
from fem.energy import record_energy
from fem.expressions import accel, disp, element, reaction
from fem.parameter_checks import at_least, between, one_of, positive
from fem.recorders import ElementRecorder, NodeRecorder
from fem.transient import TransientAnalysis, static_gravity

PARAMETERS = {
    "dt": 0.005,  # s, analysis step
    "scale": 2.15,  # record scale factor (the paper's)
    "duration": 40.0,  # s of the record
    "component": "180",  # El Centro component, "180" or "270"
    "friction": "velocity",  # "velocity" (spec section 4) or "single" (slow values)
    "hysteresis": "bouc_wen",  # FP link friction model: "bouc_wen" or "plastic"
    "alpha": -0.1,  # HHT alpha in [-1/3, 0]
    "bearing": "series",  # "series" (Figure 4 assembly) or "triple" (the triple_fp element)
    "inner_restrainer": True,  # bearing=triple: the inner slider's restrainers act
    "energy": True,  # record the energy balance (/responses/energy_*; fem.energy)
    "heating": False,  # bearing=triple: friction falls with the surfaces' temperature
}
BEARINGS = ("series", "triple")
CHECKS = {
    "dt": between(1e-5, 0.1),
    "scale": at_least(0),
    "duration": positive(),
    "component": one_of("180", "270"),
    "friction": one_of("velocity", "single"),
    "hysteresis": one_of("bouc_wen", "plastic"),
    "alpha": between(-1 / 3, 0),
    "bearing": one_of(*BEARINGS),
}
UNITS = "kN, mm, s"


def build(friction, hysteresis, bearing="series", inner_restrainer=True, heating=False):
    """The model, its gravity pattern, the assembly tags and the named responses."""
    if bearing not in BEARINGS:
        raise ValueError(f"parameter 'bearing' must be one of {', '.join(BEARINGS)}, got "
                         f"{bearing!r}")
    if heating and bearing != "triple":
        raise ValueError("parameter 'heating' needs bearing='triple' (the native element; the "
                         "series model has no surface temperatures)")
    real = paper_bearing(friction)
    series = series_parameters(real, inner_capacity="unlimited")
    model = Model(ndm=2)
    share = add_bearing_share(model)
    if bearing == "series":
        tags = add_triple_fp(model, share.ground, share.basemat, series, gaps=2,
                             hysteresis=hysteresis)
    else:
        tags = add_triple_fp_element(model, 2, share.ground, share.basemat,
                                     real, inner_restrainer=inner_restrainer,
                                     heating=heating)
    gravity = model.pattern("gravity", Constant())
    gravity.load(share.basemat, fy=-series.W / 3).load(share.roof, fy=-2 * series.W / 3)

    base, roof = share.basemat, share.roof
    model.response("isolator_displacement_x", disp(base, "ux"), units="mm",
                   description="bearing displacement (basemat relative to the ground)",
                   limit=real.capacity)  # the series model is unlimited, the bearing is not
    model.response("isolator_force_ratio_x", -reaction(share.ground, "ux") / series.W,
                   units="-", description="bearing horizontal force / the weight it carries")
    model.response("roof_acceleration_x", accel(roof, "ux", absolute=True) / G,
                   units="g", description="absolute roof acceleration")
    model.response("drift_x", disp(roof, "ux") - disp(base, "ux"), units="mm",
                   description="superstructure drift (roof relative to basemat)")
    if bearing == "series":
        fp2 = tags.link_ends((1,))
        fp3 = tags.link_ends((4,))
        model.response("fp2_displacement_x", disp(fp2[1], "ux") - disp(fp2[0], "ux"),
                       units="mm",
                       description="relative displacement of FP element 2 (surface 1)")
        model.response("fp3_displacement_x", disp(fp3[1], "ux") - disp(fp3[0], "ux"),
                       units="mm",
                       description="relative displacement of FP element 3 (surface 4)")
    else:
        R = paper_bearing(friction).R_eff
        for i, name, scale in ((1, "fp2", (R[0] - R[1]) / R[0]), (4, "fp3", (R[3] - R[2]) / R[3])):
            # 2D: the basic shear of a vertical link is along -X
            surface = -element(tags, "surface_displacement", f"u{i}")
            model.response(f"surface{i}_displacement_x", surface,
                           units="mm", description=f"plan displacement on surface {i}")
            model.response(f"{name}_displacement_x", scale * surface, units="mm",
                           description=f"the series model's element {name[-1]} "
                           f"equivalent: u{i} Rbar/Reff{i} (the paper's Table 2)")
    return model, share, tags


def run(session, dt, scale, duration, component, friction, hysteresis, alpha, energy,
        bearing, inner_restrainer, heating):
    model, share, _ = build(friction, hysteresis, bearing, inner_restrainer, heating)
    if energy:
        record_energy(model, units="kN mm")
    if bearing == "series":
        elements = [ElementRecorder("fp_links", type_name="fp_link",
                                    responses=("basic_force", "basic_deformation", "Z",
                                               "sliding")),
                    ElementRecorder("gaps", type_name="gap", responses=("axial_force", "closed"))]
    else:
        thermal = ("temperature", "heat_flux", "friction") if heating else ()
        elements = [ElementRecorder("triple_fp", type_name="triple_fp",
                                    responses=("basic_force", "surface_displacement",
                                               "restrainer", "sliding", "regime", *thermal))]
    recorders = session.start(model, [
        NodeRecorder("nodes", ("displacement", "absolute_acceleration"),
                     nodes=[share.basemat, share.roof]), *elements])
    with session.stage("gravity") as progress:  # not recorded: t = 0 is the earthquake's
        static_gravity(model, steps=1, patterns=["gravity"], progress=progress)
    model.uniform_excitation("x", el_centro(component).scaled(scale), g=G)
    damping = Rayleigh.stiffness_proportional(0.0025, 0.20, groups=("elastic_beam_2d",))
    analysis = TransientAnalysis(model, HHT(alpha), first_newton(bearing), damping=damping,
                                 recorders=recorders)
    with session.stage("earthquake", analysis, dt=dt, scale=scale, record=component) as progress:
        analysis.analyze(duration, dt, progress=progress)
