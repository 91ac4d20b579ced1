"""Independent check of the isolated building: its equations of motion in plan X-Y integrated
with scipy's stiff solver (LSODA), not with the finite-element code (`fem.models.ode_building`).

Run it with ``fem run models/scripts/shear_building_ode.py [--set direction=xy ...]``, or
``fem demo --check``, which runs it beside `shear_building.py` and prints its column. Units kN,
mm, s. Rigid basemat and rigid roof in plan on four bearings moving together, each the
three-element series model (spec section 3) with coupled biaxial Bouc-Wen friction (spec eqs.
16-17, velocity dependent, eq. 12) and its restrainers (N uniaxial gaps or an exact circle);
tiny internal masses as in the paper (Table 4). The same named responses as
`shear_building.py`, sampled every `dt`; bearing axial forces from the building's moment
equilibrium. `rtol`, `atol`: solver tolerances (atol in mm and Z; 100 atol for velocities in
mm/s); the defaults are ten times looser than a run that moves no peak by more than 0.01 %.
"""

import numpy as np
from fem.models.buildings import G
from fem.models.ground_motions import el_centro
from fem.models.ode_building import BuildingODE
from fem.models.scripts.shear_building import RECORDS, resolve_gaps

from fem import Model
from fem.parameter_checks import at_least, between, either, one_of, positive

PARAMETERS = {
    "direction": "x",  # "x", "y" or "xy"
    "scale": 2.15,
    "dt": 0.005,  # s, output interval (the solver chooses its own steps)
    "duration": 40.0,
    "gaps": None,  # as shear_building.py
    "friction": "velocity",
    "rtol": 1e-6,
    "atol": 1e-7,
}
CHECKS = {
    "direction": one_of("x", "y", "xy"),
    "scale": at_least(0),
    "dt": between(1e-5, 0.1),
    "duration": positive(),
    "gaps": either(one_of(None, "circle"), at_least(2)),
    "friction": one_of("velocity", "single", "fast"),
    "rtol": between(1e-12, 1e-2),
    "atol": positive(),
}
UNITS = "kN, mm, s"


def record_carrier(names_units: dict[str, str]):
    """A model with no DOFs whose named responses read `current`, for the results writer."""
    carrier, current = Model(ndm=3), {}
    carrier.node(1, 0.0, 0.0, 0.0)
    carrier.fix(1)
    for name, units in names_units.items():
        carrier.response(name, lambda s, n=name: current[n], units=units)
    return carrier, current


UNIT_OF = {"isolator_displacement": "mm", "isolator_force_ratio": "-", "base_shear_ratio": "-",
           "roof_acceleration": "g", "drift": "mm", "fp2_displacement": "mm",
           "fp3_displacement": "mm", "bearing_axial_force": "kN"}


def _units(name: str) -> str:
    return next(u for key, u in UNIT_OF.items() if name.startswith(key))


def run(session, direction, scale, dt, duration, gaps, friction, rtol, atol):
    gaps = resolve_gaps(direction, gaps)
    axis = 90.0 if (direction == "y" and gaps == 2) else 0.0
    ode = BuildingODE(friction=friction, gaps=gaps, axis=axis)
    motions = {axis_: el_centro(c).scaled(scale) for axis_, c in RECORDS[direction]}
    ode.excite(*(None if a not in motions else (lambda t, m=motions[a]: m(t) * G)
                 for a in ("x", "y")))
    names = list(ode.responses(np.zeros(1), np.zeros((22, 1))))
    carrier, current = record_carrier({n: _units(n) for n in names})
    current.update(dict.fromkeys(names, 0.0))
    recorders = session.start(carrier)
    with session.stage("earthquake", None, solver="LSODA", rtol=rtol, atol=atol,
                       direction=direction, gaps=str(gaps)) as progress:
        t, y = ode.integrate(duration, dt, rtol=rtol, atol=atol, progress=progress)
        values = ode.responses(t, y)
        domain = carrier.domain()
        for i, ti in enumerate(t):
            current.update({n: float(values[n][i]) for n in names})
            domain.reset_time(ti)
            for r in recorders:
                r.record(domain)
