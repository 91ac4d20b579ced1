"""Friction pendulum link: one series element of the triple FP model (spec sections 3 and 5).

A two-node link (3D: 6 DOFs per node; 2D: 3) written in the basic system of `fem.elements.link`
(local x from node i to node j: the bearing's vertical axis; compression = shortening).

Vertical (axial) behaviour, compression only::

    N = kv max(-u_axial, 0)      (axial compression, force; basic axial force q = -N)

In tension (uplift) N = 0, so the axial and shear forces and their tangents are zero; the link
carries load again on recontact.

Horizontal (shear) behaviour, spec eq. 16 without the restrainer term (the gap elements supply
it), with u, v the shear deformation and its rate (2-vectors in 3D: friction acts on a circle)::

    F = (N / R) u + f,   f = mu(|v|) N Z                      (hysteresis="bouc_wen")
                         f = return mapping, strength mu(|v|) N, elastic stiffness k_elastic
                                                                (hysteresis="plastic")

with mu of spec eq. 12 (`fem.materials.friction.VelocityDependent`) evaluated at the sliding
speed s = max(0, v . n), the component of the trial velocity the integrator gives to `update`
along the current friction direction n = Z/|Z| (plastic model: the trial force direction), and
Z the Bouc-Wen variable (`fem.materials.bouc_wen`, spec eq. 17; the coupled Park-Wen form in 3D),
integrated implicitly over each step. While the link slides Z is aligned with v and s = |v|,
as in the spec. During the short elastic transition after a reversal (|Z| < 1, v against Z)
s = 0: with s = |v| there the friction would grow with speed while it still points the old
way - a negative damping dF/dv = -N mu' that makes the equilibrium of the nearly massless
nodes between links ill-posed for small time steps (Newton then cycles and bisection makes it
worse). With s, dF/dv = N mu'(s) Z n^T is positive semi-definite. During
uplift Z is held at zero (and the plastic slip follows the deformation), so a link starts
sticking again, with zero friction force, when it recontacts.

Rotations: torsion and both bending moments (2D: the moment) are elastic with `k_rot`.

Tangents are consistent: dF/du includes dZ/du of the implicit step, dF/d(axial) through N
and the dependence of s on u through n; `damping()` returns dF/dv, the velocity dependence
of the friction.

Parameters (units: any consistent set; the project uses kN, mm, s):

============== ======================================================================
R              radius of the sliding surface (length); pendulum stiffness N/R
mu_slow        friction coefficient at vanishing sliding speed (fmin), in [0, 1)
mu_fast        friction coefficient at high speed (fmax), in [mu_slow, 1); default: mu_slow
rate           a of eq. 12 (time/length, s/mm); default 0
kv             vertical (axial) stiffness in compression (force/length)
hysteresis     "bouc_wen" (default) or "plastic" (return mapping)
uy             Bouc-Wen yield displacement (length); default 0.01 (mm, the paper's value)
A, gamma, beta Bouc-Wen constants; defaults 1, 0.9, 0.1 (need gamma >= abs(beta))
eta            Bouc-Wen exponent (>= 1); default 2
k_elastic      unloading (elastic) stiffness of the plastic model (force/length); required
               with hysteresis="plastic", e.g. mu_slow W / uy (spec section 5)
k_eff          first-guess horizontal stiffness (force/length), default 0: the shear
               stiffness of `initial_stiffness`, and added to the tangent only while the
               axial deformation is exactly zero (the unloaded start, where the exact
               tangent is zero in shear), so Newton can start from rest when nothing else
               restrains the horizontal DOFs. It never changes a force.
shear_location distance of the shear deformation from node i (length); default L/2
k_rot          rotational stiffness (force length/rad) of torsion and bending; default 0
mass           total mass, lumped half at each node's translations; default 0
vecxz          3D only: vector in the local x-z plane (default: global Y for a vertical
               link, which makes the basic shears act along global X and Y)
============== ======================================================================

Responses: ``basic_force`` and ``basic_deformation`` (axial (tension positive), shears,
rotations; local axes: for a vertical 3D link with the default orientation the shears act along
global X and Y, in 2D along local y, which is -X for a link pointing up), ``Z`` (the hysteretic
variable; f / (mu N) for the plastic model), ``sliding`` (1 when the friction is on its yield
surface: |Z| >= 0.99 of its bound, or a plastic step, and N > 0), ``axial_force`` (N, the axial
compression, positive).
"""

from __future__ import annotations

import numpy as np
from fem.elements.base import Param, non_negative, positive
from fem.elements.link import (
    BEARING_LINK_PARAMS,
    BOUC_WEN_PARAMS,
    TwoNodeLink,
    bearing_link_dofs,
    frame_basic_matrix,
    link_axes,
)
from fem.materials.bouc_wen import BoucWen
from fem.materials.friction import VelocityDependent
from fem.materials.plastic_friction import PlasticFriction

from fem.errors import ElementError

HYSTERESIS = ("bouc_wen", "plastic")


def _hysteresis(value) -> str | None:
    return None if value in HYSTERESIS else f"must be one of {', '.join(HYSTERESIS)}"


def _coefficient(x) -> str | None:
    """A friction coefficient, as models/bearings.py (SurfaceFriction) accepts it."""
    return None if 0.0 <= float(x) < 1.0 else "must be in [0, 1)"


class FPLink(TwoNodeLink):
    """Friction pendulum link (see the module docstring for physics, parameters, responses)."""

    params = {
        "R": Param(check=positive, doc="radius of the sliding surface (length)"),
        "mu_slow": Param(check=_coefficient, doc="friction coefficient at low speed, [0, 1)"),
        "mu_fast": Param(None, check=_coefficient,
                         doc="friction coefficient at high speed, [mu_slow, 1)"),
        "rate": Param(0.0, check=non_negative, doc="rate parameter a (time/length)"),
        "kv": Param(check=positive, doc="vertical stiffness in compression (force/length)"),
        "hysteresis": Param("bouc_wen", kind=object, check=_hysteresis,
                            doc="'bouc_wen' or 'plastic'"),
        "uy": Param(0.01, check=positive, doc="Bouc-Wen yield displacement (length)"),
        "k_elastic": Param(None, check=positive, doc="elastic stiffness of the plastic model"),
        **BOUC_WEN_PARAMS,
        **BEARING_LINK_PARAMS,
    }
    local_max_iter = 50  # cap of the Bouc-Wen local Newton (only used for eta != 2)

    @classmethod
    def node_dofs(cls, ndm, ndf):
        return bearing_link_dofs("fp_link", ndm, ndf)

    @classmethod
    def check_element(cls, params, ndm, ndf):
        slow, fast = params["mu_slow"], params["mu_fast"]
        if fast is not None and slow > fast:  # falling friction: negative damping
            raise ValueError(f"mu_slow must not exceed mu_fast, got mu_slow = {slow} > "
                             f"mu_fast = {fast}")
        if params["gamma"] < abs(params["beta"]):
            raise ValueError(f"Bouc-Wen parameters need gamma >= |beta| (got gamma="
                             f"{params['gamma']!r}, beta={params['beta']!r})")
        if params["hysteresis"] == "plastic" and params["k_elastic"] is None:
            raise ValueError("parameter 'k_elastic' is required with hysteresis='plastic'")
        if params["vecxz"] is not None and ndm != 3:
            raise ValueError("parameter 'vecxz' applies to 3D models only")

    @classmethod
    def example(cls, ndm):
        top = [0.0, 0.0, 25.0] if ndm == 3 else [0.0, 25.0]
        coords = np.array([[0.0] * ndm, top])
        params = dict(R=382.0, mu_slow=0.02, mu_fast=0.04, rate=0.112, kv=80.0, uy=0.01,
                      shear_location=10.0, k_rot=50.0, mass=5e-7)
        return coords, params, 0.02

    @classmethod
    def example_states(cls, ndm):
        """Trial states just in contact and just lifted off (the kink at zero axial
        deformation), sliding with a velocity, for the checker."""
        scale, ndf = cls.example(ndm)[2], (6 if ndm == 3 else 3)
        axial, shear = (ndf + 2, [ndf, ndf + 1]) if ndm == 3 else (ndf + 1, [ndf])
        out = []
        for e in (-0.1 * scale, 0.1 * scale):
            u, v = np.zeros(2 * ndf), np.zeros(2 * ndf)
            u[axial], u[shear], v[shear] = e, 0.7 * scale, 2.0 * scale
            out.append((u, v))
        return out

    # ----------------------------------------------------------------------- construction
    def __init__(self, tags, params, ndm, ndf):
        super().__init__(tags, params, ndm, ndf)
        p = self.p
        self.m = 2 if ndm == 3 else 1
        self.shear = np.arange(1, 1 + self.m)
        self.rot = np.arange(1 + self.m, 6 if ndm == 3 else 3)
        mu_fast = self._filled("mu_fast", p["mu_slow"])
        self.friction = VelocityDependent(p["mu_slow"], mu_fast, p["rate"])
        self.rate_dependent = not self.friction.constant
        # the coefficient where it does not depend on the speed (mu_slow where rate = 0)
        self._mu_constant = self.friction.coefficient(np.zeros(self.n))[0]
        kind = np.array(p["hysteresis"])
        self.bw = np.flatnonzero(kind == "bouc_wen")
        self.pl = np.flatnonzero(kind == "plastic")
        bw = self.bw
        self.bouc_wen = BoucWen(p["uy"][bw], p["A"][bw], p["gamma"][bw], p["beta"][bw],
                                p["eta"][bw], ndim=self.m, tags=self.tags[bw],
                                owner=self.type_name, max_iter=self.local_max_iter)
        self.z_bound = (p["A"] / (p["gamma"] + p["beta"])) ** (1.0 / p["eta"])
        self._sliding_bound = 0.99 * self.z_bound  # |Z| from which a link counts as sliding
        self._minus_kv = -p["kv"]
        self.plastic = PlasticFriction(self._filled("k_elastic", np.nan)[self.pl], ndim=self.m)
        self.z = np.zeros((self.n, self.m))
        self.sliding = np.zeros(self.n, bool)
        self.N = np.zeros(self.n)
        self._eye = np.eye(self.m)

    def basic_matrix(self):
        vecxz = self.p["vecxz"]
        if isinstance(vecxz, list):  # some elements without: NaN rows mean "default"
            vecxz = np.array([np.full(3, np.nan) if v is None else v for v in vecxz], float)
        lam, length = link_axes(self.coords, vecxz if self.ndm == 3 else None)
        self.shear_distance = self._filled("shear_location", 0.5 * length)
        b = frame_basic_matrix(lam, length, self.shear_distance)
        nb = b.shape[1]
        self._kb_rotation = np.zeros((self.n, nb, nb))
        rot = np.arange(1 + self.m, nb)
        self._kb_rotation[:, rot, rot] = self.p["k_rot"][:, None]
        return b

    # --------------------------------------------------------------------------- state
    def basic_update(self):
        # one numpy call costs ~1 us against ~0.1 us of arithmetic on a few elements: this runs
        # in every Newton iteration, so it is written for few calls (slices, not index arrays;
        # no per-model scatter when every element has the same hysteresis model)
        ub, vb, p = self.ub, self.vb, self.p
        if not np.isfinite(ub.sum() + vb.sum()):  # one test in the usual, finite case
            bad = np.flatnonzero(~(np.isfinite(ub).all(1) & np.isfinite(vb).all(1)))
            if len(bad):
                raise ElementError(f"{self.type_name}: non-finite trial deformation or "
                                   f"velocity in element(s) {self.tags[bad[:5]].tolist()}",
                                   element_type=self.type_name, tags=self.tags[bad])
        m, bw, pl = self.m, self.bw, self.pl
        shear, rot = slice(1, 1 + m), slice(1 + m, self.nb)
        kv, radius = p["kv"], p["R"]
        axial = ub[:, 0]
        N = kv * np.maximum(-axial, 0.0)
        dN = np.where(axial <= 0.0, self._minus_kv, 0.0)  # dN / d(axial deformation)
        us, vs = ub[:, shear], vb[:, shear]
        # friction direction nf (unit) and d(nf)/du from the hysteretic state
        nf = dnf = nf_pl = dnf_pl = None
        if len(bw):
            z_bw, dz_bw = self.bouc_wen.set_trial(self._rows(us, bw),
                                                  reset=self._rows(axial, bw) > 0.0)
            size = np.sqrt((z_bw * z_bw).sum(axis=1))
            safe = np.where(size > 0, size, 1.0)[:, None]
            nf = z_bw / safe  # zero where Z = 0
            dnf = (dz_bw - nf[:, :, None] * (nf[:, None, :] @ dz_bw)) / safe[:, :, None]
        if len(pl):
            nf_pl, dnf_pl = self.plastic.direction(us[pl])
        nf, dnf = self._merge(nf, nf_pl), self._merge(dnf, dnf_pl)
        # sliding speed: the velocity along the friction force, zero against it (see module doc)
        along = (vs * nf).sum(axis=1)
        if self.rate_dependent:
            active = along > 0.0
            mu, dmu = self.friction.coefficient(np.maximum(along, 0.0))
            dmu = dmu * active
        else:
            mu = self._mu_constant
        qy = mu * N

        # (Z, f, df/du, df/dqy, sliding) of each model's elements
        parts_bw = parts_pl = (None,) * 5
        if len(bw):
            qy_bw = self._rows(qy, bw)[:, None]
            parts_bw = (z_bw, qy_bw * z_bw, qy_bw[:, :, None] * dz_bw, z_bw,
                        size >= self._rows(self._sliding_bound, bw))
        if len(pl):
            f_pl, dfdu_pl, dfdqy_pl, sliding_pl = self.plastic.set_trial(us[pl], qy[pl])
            z_pl = f_pl / np.where(qy[pl] > 0, qy[pl], 1.0)[:, None]
            parts_pl = (z_pl, f_pl, dfdu_pl, dfdqy_pl, sliding_pl)
        z, f, df_du, df_dqy, sliding = [self._merge(a, b)
                                        for a, b in zip(parts_bw, parts_pl, strict=True)]
        if self.rate_dependent:
            # the speed depends on u through the friction direction: dqy/du = N dmu v^T dnf/du
            n_dmu = N * dmu
            dqy_du = n_dmu[:, None] * (vs[:, None, :] @ dnf)[:, 0, :]
            df_du = df_du + df_dqy[:, :, None] * dqy_du[:, None, :]
        self.z, self.sliding, self.N, self.f = z, sliding & (N > 0), N, f

        qb = np.empty((self.n, self.nb))
        qb[:, 0] = -N
        pendulum = N / radius
        qb[:, shear] = pendulum[:, None] * us + f  # spec eq. 16, restrainer term excluded
        qb[:, rot] = p["k_rot"][:, None] * ub[:, rot]

        kb = self._kb_rotation.copy()  # the constant rotational springs
        kb[:, 0, 0] = -dN
        kb[:, shear, 0] = dN[:, None] * (us / radius[:, None] + mu[:, None] * df_dqy)
        diagonal = pendulum + p["k_eff"] * (axial == 0.0)  # k_eff: see the parameter table
        kb[:, shear, shear] = diagonal[:, None, None] * self._eye + df_du
        self.qb, self.kb = qb, kb

        self.cb = None
        if self.rate_dependent:  # dF/dv = df/dqy (N dmu nf)^T
            cb = np.zeros((self.n, self.nb, self.nb))
            cb[:, shear, shear] = n_dmu[:, None, None] * df_dqy[:, :, None] * nf[:, None, :]
            self.cb = cb

    def _rows(self, a, rows):
        """a[rows], or a itself when `rows` are all the elements."""
        return a if len(rows) == self.n else a[rows]

    def _merge(self, bw_value, pl_value):
        """Rows of the Bouc-Wen elements and of the plastic ones in one array (element order)."""
        if pl_value is None:
            return bw_value
        if bw_value is None:
            return pl_value
        out = np.empty((self.n, *bw_value.shape[1:]), bw_value.dtype)
        out[self.bw], out[self.pl] = bw_value, pl_value
        return out

    def initial_basic_stiffness(self):
        k = np.zeros((self.n, self.nb, self.nb))
        k[:, 0, 0] = self.p["kv"]
        k[:, self.shear, self.shear] = self.p["k_eff"][:, None]
        k[:, self.rot, self.rot] = self.p["k_rot"][:, None]
        return k

    def elastic_energy(self) -> np.ndarray:
        """Recoverable energy (n,) of the trial state, for the energy balance: pendulum
        (N/2R) |u|^2, vertical and rotational springs, and the elastic part of the friction
        (plastic model |f|^2 / 2 k_elastic; Bouc-Wen mu N uy |Z|^2 / 2, its hysteretic spring)."""
        p, ub = self.p, self.ub
        us = ub[:, self.shear]
        energy = (0.5 * self.N / p["R"] * np.sum(us**2, axis=1)
                  + 0.5 * p["kv"] * np.maximum(-ub[:, 0], 0.0) ** 2
                  + 0.5 * p["k_rot"] * np.sum(ub[:, self.rot] ** 2, axis=1))
        f2 = np.sum(self.f**2, axis=1)
        if len(self.bw):
            qy = np.linalg.norm(self.f[self.bw], axis=1) / np.maximum(
                np.linalg.norm(self.z[self.bw], axis=1), 1e-300)
            energy[self.bw] += 0.5 * qy * p["uy"][self.bw] * np.sum(self.z[self.bw] ** 2, 1)
        if len(self.pl):
            energy[self.pl] += 0.5 * f2[self.pl] / self.plastic.k
        return energy

    state_flag_names = ("stick/slip", "uplift")

    def state_flags(self) -> np.ndarray:
        """Discrete state of the trial (n, 2): sliding, and uplift (no axial contact force)
        (failure diagnosis, `fem.algorithms`)."""
        flags = np.empty((self.n, 2), bool)
        flags[:, 0], flags[:, 1] = self.sliding, self.N <= 0.0
        return flags

    def commit_state(self):
        self.bouc_wen.commit_state()
        self.plastic.commit_state()

    def revert_to_last_commit(self):
        self.bouc_wen.revert_to_last_commit()
        self.plastic.revert_to_last_commit()

    def revert_to_start(self):
        self.bouc_wen.revert_to_start()
        self.plastic.revert_to_start()

    # ------------------------------------------------------------------------ responses
    def response_components(self):
        if self.ndm == 3:
            names = ("axial", "shear_y", "shear_z", "torsion", "moment_y", "moment_z")
            z_names = ("Zy", "Zz")
        else:
            names, z_names = ("axial", "shear", "moment"), ("Z",)
        return {"force": tuple(f"f{i}" for i in range(self.nedof)), "basic_force": names,
                "basic_deformation": names, "Z": z_names, "sliding": ("sliding",),
                "axial_force": ("N",)}

    def get_response(self, name):
        values = {
            "basic_force": lambda: self.qb,
            "basic_deformation": lambda: self.ub,
            "Z": lambda: self.z,
            "sliding": lambda: self.sliding[:, None].astype(float),
            "axial_force": lambda: self.N[:, None],
        }
        if name in values:
            return values[name]().copy()
        return super().get_response(name)
