"""Dao's ``TripleFrictionPendulum`` arguments (OpenSees) mapped onto the native `triple_fp`.

OpenSees's element (Dao et al. 2013) has three pendulums: pendulum 1 is the inner slider (the
two inner surfaces 2 and 3 of Fenz & Constantinou 2008, one radius L1 and one capacity d1 each,
one friction model), pendulums 2 and 3 are the outer surfaces 1 and 4. The native element
takes the four surfaces themselves, so

    R_eff = (L2, L1, L1, L3),  d = (d2, d1, d1, d3),
    friction of surfaces (1, 2, 3, 4) = models (frnTag2, frnTag1, frnTag1, frnTag3),
    uy = (uy, uy/2, uy/2, uy)

(the inner slider's yield displacement halved on each of its two surfaces gives it the same
elastic compliance after a reversal as Dao's one pendulum), kv = the vertical material's E, k_rot
= the rotational materials' E (the native element has one rotational stiffness: the three
must be equal). What the native element does differently (docs/opensees.md):

* tension: no stiffness (the bearing lifts off freely; Dao's kvt is not used) and no
  friction while lifted (Dao's minFv floor on the compression is not used);
* W: only the first-guess horizontal stiffness, k_eff = W / (L2 + L3), while the axial
  deformation is exactly zero; afterwards the friction follows the actual compression, as in
  Dao's element;
* tol: the native element solves its surfaces to a force residual of 1e-11 (it has no
  relative tolerance);
* restrainers: stiffness `k_stop` after contact (default 250, the paper's kN/mm; give
  ``'-kStop', value`` after the element's arguments in other units).
"""

from __future__ import annotations

K_STOP = 250.0  # kN/mm, the paper's restrainer (gap) stiffness: fem.elements.triple_fp


def triple_fp_params(friction: tuple[dict, dict, dict], kv: float, k_rot: float,
                     L: tuple[float, float, float], d: tuple[float, float, float],
                     W: float, uy: float, k_stop: float = K_STOP) -> dict:
    """Keyword parameters of the native `triple_fp` element from Dao's arguments:
    `friction` the three friction models (dicts with mu_slow, mu_fast, rate) of pendulums 1,
    2, 3; `L`, `d` the pendulums' effective lengths and capacities (see the module
    docstring)."""
    inner, bottom, top = friction
    surfaces = (bottom, inner, inner, top)
    L1, L2, L3 = (float(x) for x in L)
    d1, d2, d3 = (float(x) for x in d)
    return dict(R_eff=(L2, L1, L1, L3), d=(d2, d1, d1, d3),
                mu_slow=[s["mu_slow"] for s in surfaces],
                mu_fast=[s["mu_fast"] for s in surfaces],
                rate=[s["rate"] for s in surfaces],
                uy=(uy, uy / 2, uy / 2, uy), kv=float(kv), k_rot=float(k_rot),
                k_stop=float(k_stop), k_eff=float(W) / (L2 + L3))
