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


def comparison(peaks: dict[str, float]) -> tuple[list[str], bool]:
    """Table lines of `peaks` (name -> signed peak) beside the paper's, and whether every one
    is within its tolerance of the direct integration."""
    lines = [f"{'':38} {'fem':>9} {'SAP2000':>9} {'direct':>9}   fem/direct",
             f"{'':38} {'':>9} {'(FNA)':>9} {'integr.':>9}"]
    ok = True
    for name, pub in PUBLISHED.items():
        value = peaks[name]
        ratio = abs(value) / abs(pub.direct)
        ok &= abs(ratio - 1) <= pub.tolerance
        lines.append(f"{pub.label + ' (' + pub.units + ')':38} {value:9.4g} {pub.sap2000:9.4g} "
                     f"{pub.direct:9.4g}   {ratio:.3f}")
    return lines, ok
