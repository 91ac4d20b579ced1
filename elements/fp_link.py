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

An update of the whole group is one compiled call (`fp_link_update`, `fem.jit`): the
kinematics, the per-point steps `fem.materials.bouc_wen.point_step` and
`fem.materials.plastic_friction.return_map`, eq. 12 (`fem.materials.friction.velocity_dependent`)
and the global force and matrices.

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
from fem.elements.base import Param, coefficient, listed, non_negative, positive
from fem.elements.link import (
    BEARING_LINK_PARAMS,
    BOUC_WEN_PARAMS,
    NO_MATRIX,
    TwoNodeLink,
    basic_values,
    bearing_link_dofs,
    frame_basic_matrix,
    global_force,
    global_matrix,
    link_axes,
)
from fem.materials.bouc_wen import BoucWen, point_step
from fem.materials.friction import VelocityDependent, velocity_dependent
from fem.materials.plastic_friction import PlasticFriction, return_map, trial_direction

from fem.errors import ElementError
from fem.jit import kernel, record

HYSTERESIS = ("bouc_wen", "plastic")


def _hysteresis(value) -> str | None:
    return None if value in HYSTERESIS else f"must be one of {', '.join(HYSTERESIS)}"


# columns of FPLink.constants, the per-element parameters the kernel reads
(KV, RADIUS, K_EFF, K_ROT, MU_FAST, SPAN, RATE, SLIDING_BOUND, UY, A, GAMMA, BETA, ETA,
 K_ELASTIC) = range(14)


@kernel
def fp_link_update(b, u, v, constants, plastic, row, rate_dependent, max_iter, tol,
                   z_c, u_c, z_t, u_t, up_c, up_t,
                   ub, vb, qb, kb, cb, z, f, N, sliding, force, stiffness, damping, status):
    """The trial state of a group of FP links (the module docstring) from the element DOFs
    u, v (n, nedof): fills every array after `up_t` in place; Bouc-Wen elements (not
    `plastic`) read their committed state z_c, u_c (row `row`) and write the trial z_t, u_t,
    plastic ones up_c and up_t. ``damping`` and ``cb`` only when `rate_dependent`.

    Returns 0, or 1 when some trial deformation or velocity is not finite (`status` 1 there,
    nothing else computed), or 2 when some Bouc-Wen step failed (`status` 2 there)."""
    n, nb, nedof = b.shape
    m = z.shape[1]
    result = 0
    for e in range(n):
        basic_values(b[e], u[e], ub[e])
        basic_values(b[e], v[e], vb[e])
        status[e] = 0
        for a in range(nb):
            if not (np.isfinite(ub[e, a]) and np.isfinite(vb[e, a])):
                status[e] = result = 1
    if result:
        return result
    du, zb, nf, dfdqy, dqy = np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    dz, dnf, dfdu = np.empty((m, m)), np.empty((m, m)), np.empty((m, m))
    work = np.empty((nb, nedof))
    for e in range(n):
        c, r = constants[e], row[e]
        axial, us, vs = ub[e, 0], ub[e, 1:1 + m], vb[e, 1:1 + m]
        Ne = c[KV] * max(-axial, 0.0)
        dN = -c[KV] if axial <= 0.0 else 0.0  # dN / d(axial deformation)
        # friction direction nf (unit, zero where the force vanishes) and d(nf)/du
        if plastic[e]:
            size = trial_direction(us, up_c[r], c[K_ELASTIC], nf, dnf)
        else:
            for i in range(m):
                du[i] = us[i] - u_c[r, i]
            if not point_step(z_c[r], du, c[UY], c[A], c[GAMMA], c[BETA], c[ETA], max_iter,
                              tol, zb, dz):
                status[e] = result = 2
                continue
            if axial > 0.0:  # uplift: Z held at zero
                zb[:] = 0.0
                dz[:] = 0.0
            u_t[r] = us
            z_t[r] = zb
            size = 0.0
            for i in range(m):
                size += zb[i] * zb[i]
            size = np.sqrt(size)
            safe = size if size > 0.0 else 1.0
            for i in range(m):
                nf[i] = zb[i] / safe
            for j in range(m):
                t = 0.0
                for i in range(m):
                    t += nf[i] * dz[i, j]
                for i in range(m):
                    dnf[i, j] = (dz[i, j] - nf[i] * t) / safe
        # sliding speed: the velocity along the friction force, zero against it
        along = 0.0
        for i in range(m):
            along += vs[i] * nf[i]
        mu, dmu = velocity_dependent(c[MU_FAST], c[SPAN], c[RATE], max(along, 0.0))
        if not along > 0.0:
            dmu = 0.0
        qy = mu * Ne
        fe = f[e]
        if plastic[e]:
            slides = return_map(us, up_c[r], c[K_ELASTIC], qy, size, nf, fe, dfdu, dfdqy,
                                up_t[r])
            for i in range(m):
                z[e, i] = fe[i] / (qy if qy > 0.0 else 1.0)
        else:
            for i in range(m):
                z[e, i] = zb[i]
                fe[i] = qy * zb[i]
                dfdqy[i] = zb[i]
                for j in range(m):
                    dfdu[i, j] = qy * dz[i, j]
            slides = size >= c[SLIDING_BOUND]
        n_dmu = Ne * dmu
        if n_dmu != 0.0:  # the speed depends on u through nf: dqy/du = N dmu v^T dnf/du
            for j in range(m):
                t = 0.0
                for i in range(m):
                    t += vs[i] * dnf[i, j]
                dqy[j] = n_dmu * t
            for i in range(m):
                for j in range(m):
                    dfdu[i, j] += dfdqy[i] * dqy[j]
        N[e] = Ne
        sliding[e] = slides and Ne > 0.0

        qe, ke = qb[e], kb[e]
        pendulum = Ne / c[RADIUS]
        qe[0] = -Ne
        ke[:, :] = 0.0
        ke[0, 0] = -dN
        diagonal = pendulum + (c[K_EFF] if axial == 0.0 else 0.0)  # k_eff: the parameter table
        for i in range(m):
            qe[1 + i] = pendulum * us[i] + fe[i]  # spec eq. 16, restrainer term excluded
            ke[1 + i, 0] = dN * (us[i] / c[RADIUS] + mu * dfdqy[i])
            for j in range(m):
                ke[1 + i, 1 + j] = (diagonal if i == j else 0.0) + dfdu[i, j]
        for a in range(1 + m, nb):
            qe[a] = c[K_ROT] * ub[e, a]
            ke[a, a] = c[K_ROT]
        global_force(b[e], qe, force[e])
        global_matrix(b[e], ke, work, stiffness[e])
        if rate_dependent:  # dF/dv = df/dqy (N dmu nf)^T
            ce = cb[e]
            ce[:, :] = 0.0
            for i in range(m):
                for j in range(m):
                    ce[1 + i, 1 + j] = n_dmu * dfdqy[i] * nf[j]
            global_matrix(b[e], ce, work, damping[e])
    return result


class FPLink(TwoNodeLink):
    """Friction pendulum link (see the module docstring for physics, parameters, responses)."""

    params = {
        "R": Param(check=positive, doc="radius of the sliding surface (length)"),
        "mu_slow": Param(check=coefficient, doc="friction coefficient at low speed, [0, 1)"),
        "mu_fast": Param(None, check=coefficient,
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
        kind = np.array(p["hysteresis"])
        self.bw = np.flatnonzero(kind == "bouc_wen")
        self.pl = np.flatnonzero(kind == "plastic")
        self.plastic_mask = kind == "plastic"
        self.row = np.empty(self.n, np.int64)  # each element's row in its model's state
        self.row[self.bw], self.row[self.pl] = np.arange(len(self.bw)), np.arange(len(self.pl))
        bw = self.bw
        self.bouc_wen = BoucWen(p["uy"][bw], p["A"][bw], p["gamma"][bw], p["beta"][bw],
                                p["eta"][bw], ndim=self.m, tags=self.tags[bw],
                                owner=self.type_name, max_iter=self.local_max_iter)
        k_elastic = self._filled("k_elastic", np.nan)
        self.plastic = PlasticFriction(k_elastic[self.pl], ndim=self.m)
        z_bound = (p["A"] / (p["gamma"] + p["beta"])) ** (1.0 / p["eta"])
        columns = {KV: p["kv"], RADIUS: p["R"], K_EFF: p["k_eff"], K_ROT: p["k_rot"],
                   MU_FAST: mu_fast, SPAN: self.friction.span, RATE: p["rate"],
                   SLIDING_BOUND: 0.99 * z_bound,  # |Z| from which a link counts as sliding
                   UY: p["uy"], A: p["A"], GAMMA: p["gamma"], BETA: p["beta"], ETA: p["eta"],
                   K_ELASTIC: k_elastic}
        self.constants = np.column_stack([columns[i] for i in range(len(columns))])
        self.z = np.zeros((self.n, self.m))
        self.f = np.zeros((self.n, self.m))
        self.sliding = np.zeros(self.n, bool)
        self.N = np.zeros(self.n)
        self._status = np.zeros(self.n, np.int64)

    def basic_matrix(self):
        vecxz = self.p["vecxz"]
        if isinstance(vecxz, list):  # some elements without: NaN rows mean "default"
            vecxz = np.array([np.full(3, np.nan) if v is None else v for v in vecxz], float)
        lam, length = link_axes(self.coords, vecxz if self.ndm == 3 else None)
        self.shear_distance = self._filled("shear_location", 0.5 * length)
        return frame_basic_matrix(lam, length, self.shear_distance)

    def set_domain(self, coords):
        super().set_domain(coords)
        if self.rate_dependent:
            self.cb = np.zeros_like(self.kb)

    # --------------------------------------------------------------------------- state
    def compiled_update(self):
        """(kernel, args, force, stiffness, damping) of this step (`fem.compiled_newton`)."""
        bw, pl, rated = self.bouc_wen, self.plastic, self.rate_dependent
        self.new_outputs(rated)
        args = UpdateArgs.plain(
            b=self.b, constants=self.constants, plastic=self.plastic_mask, row=self.row,
            rate_dependent=rated, max_iter=bw.max_iter, tol=bw.tol, z_c=bw.z_c, u_c=bw.u_c,
            z_t=bw.z, u_t=bw.u, up_c=pl.up_c, up_t=pl.up, ub=self.ub, vb=self.vb, qb=self.qb,
            kb=self.kb, cb=self.cb if rated else NO_MATRIX, z=self.z, f=self.f, N=self.N,
            sliding=self.sliding, force=self.force, stiffness=self.stiffness,
            damping=self.damping_matrix if rated else NO_MATRIX, status=self._status)
        return _update_args, args, self.force, self.stiffness, self.damping_matrix

    def update(self, u, v):
        bw = self.bouc_wen
        kernel, args, *_ = self.compiled_update()
        code = kernel(u, v, args)
        if code == 1:
            bad = np.flatnonzero(self._status == 1)
            raise ElementError(f"{self.type_name}: non-finite trial deformation or velocity "
                               f"in element(s) {self.tags[bad[:5]].tolist()}",
                               element_type=self.type_name, tags=self.tags[bad])
        if code == 2:
            du = self.ub[self.bw][:, self.shear] - bw.u_c
            raise bw.step_failure(self._status[self.bw] != 2, du)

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

    def physical_limits(self, limit: int = 5) -> list[str]:
        """The links of the trial state lifted off (uplift: axial deformation in tension, so
        the axial force N = 0 and the link carries no shear), in words (failure diagnosis,
        `fem.algorithms`)."""
        lifted = np.flatnonzero(self.ub[:, 0] > 0.0)
        if not len(lifted):
            return []
        return [f"{self.type_name} {listed(self.tags[lifted], limit)} lifted off (uplift: axial "
                "force N <= 0, the slider carries no shear)"]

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

    response_readers = {
        "basic_force": lambda g: g.qb,
        "basic_deformation": lambda g: g.ub,
        "Z": lambda g: g.z,
        "sliding": lambda g: g.sliding[:, None],
        "axial_force": lambda g: g.N[:, None],
    }


UpdateArgs = record("UpdateArgs", "b constants plastic row rate_dependent max_iter tol z_c u_c "
                    "z_t u_t up_c up_t ub vb qb kb cb z f N sliding force stiffness damping "
                    "status", """The arguments of `fp_link_update` but u, v
(`FPLink.compiled_update` builds them, `fem.jit.record`).""")


@kernel
def _update_args(u, v, args):
    """`fp_link_update` with the `UpdateArgs` of `FPLink.compiled_update`."""
    a = UpdateArgs(*args)
    return fp_link_update(a.b, u, v, a.constants, a.plastic, a.row, a.rate_dependent,
                          a.max_iter, a.tol, a.z_c, a.u_c, a.z_t, a.u_t, a.up_c, a.up_t, a.ub,
                          a.vb, a.qb, a.kb, a.cb, a.z, a.f, a.N, a.sliding, a.force,
                          a.stiffness, a.damping, a.status)
