"""Published results of Fenz & Constantinou (2008) for the isolated shear building (spec
section 7, El Centro 1940 180 component x 2.15), and the comparison `fem demo` prints.

Columns: SAP2000's fast nonlinear analysis and the paper's independent direct integration of
the equations of motion (MATLAB ode15s), which is the reference `fem demo --check` uses.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Published:
    label: str
    units: str
    sap2000: float
    direct: float
    tolerance: float  # relative, of |fem| against |direct| for --check


PUBLISHED = {
    "isolator_displacement_x": Published("peak isolation-system displacement", "mm", 160.5,
                                         163.6, 0.03),
    "roof_acceleration_x": Published("peak roof absolute acceleration", "g", -0.613, -0.644,
                                     0.05),
    "drift_x": Published("peak superstructure drift", "mm", 6.11, 6.40, 0.05),
}


CHECK_ODE = 0.03  # relative, fem against the project's own ODE integration (--check)


def comparison(peaks: dict[str, float], ode: dict[str, float] | None = None,
               paper: bool = True) -> tuple[list[str], bool]:
    """Table lines of `peaks` (name -> signed peak) beside the paper's (and beside `ode`, the
    peaks of `shear_building_ode.py`, when given), and whether every one is within its
    tolerance of the direct integration (`paper`) and within CHECK_ODE of `ode`."""
    extra = f" {'ode':>9}  fem/ode" if ode is not None else ""
    lines = [f"{'':38} {'fem':>9} {'SAP2000':>9} {'direct':>9}   fem/direct" + extra,
             f"{'':38} {'':>9} {'(FNA)':>9} {'integr.':>9}"]
    ok = True
    for name, pub in PUBLISHED.items():
        value = peaks[name]
        ratio = abs(value) / abs(pub.direct)
        if paper:
            ok &= abs(ratio - 1) <= pub.tolerance
        line = (f"{pub.label + ' (' + pub.units + ')':38} {value:9.4g} {pub.sap2000:9.4g} "
                f"{pub.direct:9.4g}   {ratio:.3f}")
        if ode is not None:
            to_ode = abs(value) / abs(ode[name])
            ok &= abs(to_ode - 1) <= CHECK_ODE
            line += f"      {ode[name]:9.4g}  {to_ode:.3f}"
        lines.append(line)
    return lines, ok


RESULTANTS = {"isolator_displacement": "peak isolation displacement, plan (mm)",
              "roof_acceleration": "peak roof acceleration, plan (g)",
              "drift": "peak drift, plan (mm)",
              "fp2_displacement": "peak FP element 2 displacement (mm)",
              "fp3_displacement": "peak FP element 3 displacement (mm)",
              "base_shear_ratio": "peak base shear / weight"}


def resultant_comparison(peaks: dict[str, float],
                         ode: dict[str, float] | None = None) -> tuple[list[str], bool]:
    """Lines of the plan-resultant peaks (bidirectional runs; the paper gives none), beside
    `ode` when given, and whether each is within CHECK_ODE of it."""
    lines = [f"{'':38} {'fem':>9}" + (f" {'ode':>9}  fem/ode" if ode is not None else "")]
    ok = True
    for name, label in RESULTANTS.items():
        line = f"{label:38} {abs(peaks[name]):9.4g}"
        if ode is not None:
            ratio = abs(peaks[name]) / abs(ode[name])
            ok &= abs(ratio - 1) <= CHECK_ODE
            line += f" {abs(ode[name]):9.4g}  {ratio:.3f}"
        lines.append(line)
    return lines, ok
