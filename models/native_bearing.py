"""The native `triple_fp` element built from a `TripleFPBearing` (units kN, mm, s).

The element takes the real bearing's properties (effective radii, friction per surface with its
rate, capacities) directly, with no series conversion. The defaults of the remaining link
properties match the Figure 4 assembly of `fem.models.assembly` so that the two can be compared:
vertical stiffness 1600 kN/mm and rotational stiffness 1e6 kN mm/rad (its three links, 4000,
8000 and 4000 kN/mm and 3e6 kN mm/rad each, in series), restrainer stiffness 250 kN/mm (its
gaps), Bouc-Wen uy = 0.01 mm on surfaces 1 and 4 and 0.005 mm on surfaces 2 and 3 (the series
model's element 1 stands for surfaces 2 and 3 together with uy = 0.01 mm: halving it on each
gives the inner slider the same elastic compliance after a reversal). No mass: the element has
no internal nodes.
"""

from __future__ import annotations

from fem.models.bearings import TripleFPBearing

KV = 1.0 / (1 / 4000.0 + 1 / 8000.0 + 1 / 4000.0)  # kN/mm, the assembly's links in series
K_ROT = 3.0e6 / 3  # kN mm/rad
UY = (0.01, 0.005, 0.005, 0.01)  # mm, per surface
K_EFF = 0.1  # kN/mm, first guess only (the assembly's links' k_eff in series)
# heating (`heating=True`): radii of the contact areas, mm, surfaces 1..4 - the slide plates'
# on the outer plates, the inner slider's on the recesses. Assumed, not in the paper's Table 3:
# contact pressures of 11 MPa (outer) and 25 MPa (inner) at W = 50 kN, in the range of
# PTFE-type liners; the friction then falls with the temperature (k_T of Kumar et al. 2015),
# not with the pressure (the paper's coefficients hold at these pressures).
CONTACT_RADIUS = (38.0, 25.0, 25.0, 38.0)


def triple_fp_params(bearing: TripleFPBearing, *, inner_restrainer: bool = True,
                     kv: float = KV, k_stop: float = 250.0, uy=UY,
                     k_rot: float = K_ROT, heating: bool = False, **extra) -> dict:
    """Keyword parameters of a `triple_fp` element for `bearing`; `heating`: friction falls
    with the surfaces' temperature (temperature_factor, `CONTACT_RADIUS`, steel's thermal
    properties); `extra` is passed through (e.g. shear_location, mass, vecxz)."""
    f = bearing.friction
    law = dict(temperature_factor=True, contact_radius=CONTACT_RADIUS) if heating else {}
    return dict(R_eff=bearing.R_eff, mu_slow=[s.mu_slow for s in f],
                mu_fast=[s.mu_fast for s in f], rate=[s.rate for s in f], d=bearing.d,
                inner_restrainer=inner_restrainer, kv=kv, k_stop=k_stop, uy=uy, k_eff=K_EFF,
                k_rot=k_rot, **law, **extra)


def add_triple_fp_element(model, tag: int, bottom: int, top: int, bearing: TripleFPBearing,
                          **options) -> int:
    """Add a `triple_fp` element `tag` from node `bottom` to node `top` (which must be above
    it); `options` as `triple_fp_params`. Returns the tag."""
    return model.element("triple_fp", tag, (bottom, top), **triple_fp_params(bearing, **options))
