"""Single friction pendulum bearing as OpenSees's ``singleFPBearing`` (SingleFPSimple2d/3d,
Schellenberg's element): the same equations, so that a script gives the same numbers.

Two nodes, 6 DOFs per node in 3D, 3 in 2D. Local axes: x = `x_axis` (default: from node i to
node j), z = x cross `y_axis`, y = z cross x (`y_axis` default global Y in 3D; in 2D x turned
+90 degrees); the nodes may coincide when `x_axis` is given. Local DOFs ``ul`` (node i, node j;
translations then rotations), basic deformations ``ub = T_lb ul`` with the shear at the
distance s L from node i (s = `shear_dist`, a ratio)::

    3D: axial, shear y = v_j - v_i - s L rz_i - (1 - s) L rz_j, shear z = w_j - w_i + s L ry_i
        + (1 - s) L ry_j, torsion, moment y, moment z (rotation differences)
    2D: axial, shear = v_j - v_i - s L r_i - (1 - s) L r_j, moment

Axial: q0 = kv u0 + eta_P u0' (compression negative). Uplift (q0 >= 0): every basic force is
zero and the slider's plastic displacement follows the shear deformation.

Shear (per shear direction k, u_k, the 2-vector in 3D): the radii Ry = sqrt(R^2 - u_z^2),
Rz = sqrt(R^2 - u_y^2) in 3D (R in 2D), the normal force N (an implicit equation: it contains
the shear force)::

    N = -q0 + sum_k q_k (u_k / R_k + r_k),    r = (-rz_i, ry_i) in 3D, -r_i in 2D
                                              (3D: N >= 0)
    q_k = f_k + (N / R_k) u_k + N r_k

f the return mapping of a rigid-plastic-like friction with elastic stiffness
k0_k = k_init - N / R_k per direction: trial f_k = k0_k (u_k - up_k), strength
mu(|v|) N (N > 0), mu = mu_fast - (mu_fast - mu_slow) exp(-rate |v|) at the "absolute
velocity" |v| = sqrt((sum_k v_k u_k / R_k)^2 + sum_k v_k^2) (OpenSees's VelDependent; Coulomb
is mu_slow = mu_fast).

Rotations: torsion, moment y, moment z (2D: the moment) elastic, k_rot and eta per direction.

P-Delta: the local nodal forces are T_lb^T q plus the moments of the axial force on the shear
deformation and, in 3D, the torsion of the shear forces on the transverse displacements (the
terms of OpenSees's getResistingForce). So the element is not invariant under a (linearized)
rigid-body rotation (`rotation_invariant = False`), only under translations.

Tangents are consistent (OpenSees's are not: it leaves out the dependence of N on the
deformation and the friction's on the velocity): the partial derivatives by complex-step
differentiation (exact to round-off), and the implicit dependence through N by the implicit
function theorem, dN/du = (dN*/du) / (1 - dN*/dN) with N* the right-hand side above.
N is the root OpenSees's fixed-point iteration finds, by Newton's method to round-off (not to
OpenSees's -iter tolerance).
`damping()` = dF/dv (the friction's rate and the materials' eta), None when neither is present.

Parameters (any consistent units; the project uses kN, mm, s):

=========== ============================================================================
R           effective radius Reff (length)
mu_slow     friction coefficient at low speed (Coulomb: the coefficient), [0, 1)
mu_fast     friction coefficient at high speed, default mu_slow
rate        transRate of VelDependent (time/length), default 0
k_init      elastic (stick) stiffness kInit (force/length)
kv          axial stiffness (E of the -P material) (force/length)
k_rot       (3,) torsion, moment y, moment z stiffness (-T, -My, -Mz); 2D: the third
eta         (4,) viscous coefficients of the -P, -T, -My, -Mz materials (Elastic eta)
shear_dist  s, the shear's distance from node i as a ratio of the length, [0, 1]
x_axis      (3,) local x (default: node i to node j); y_axis (3,) vector on the local y side
mass        total mass, half on the translations of each node
=========== ============================================================================

Responses: ``basic_force``, ``basic_deformation`` (OpenSees's basicForce and
basicDeformation), ``axial_force`` (N), ``sliding`` (1 while the friction slides).
"""

from __future__ import annotations

import numpy as np
from fem.elements.base import Param, coefficient, non_negative, positive
from fem.elements.link import TwoNodeLink
from fem.elements.spring import spring_axes

from fem.errors import ElementError

STEP = 1e-30  # complex-step size (no cancellation: any tiny step is exact to round-off)
MAX_ITER = 50  # Newton iterations of N (two or three: N*(N) is nearly linear)


def _ratio(x) -> str | None:
    return None if np.all((np.asarray(x) >= 0.0) & (np.asarray(x) <= 1.0)) else \
        "must be in [0, 1]"


def _real_max0(x):
    """max(x, 0) by the real part (complex-step safe)."""
    return np.where(x.real > 0.0, x, 0.0)


def _norm(x):
    """|x| over the last axis, complex-step safe (derivative 0 where x = 0)."""
    re = np.sqrt(np.sum(x.real**2, axis=-1))
    if not np.iscomplexobj(x):
        return re
    safe = np.where(re > 0.0, re, 1.0)
    return re + 1j * np.where(re > 0.0, np.sum(x.real * x.imag, axis=-1) / safe, 0.0)


class SingleFP(TwoNodeLink):
    """OpenSees's singleFPBearing (see the module docstring)."""

    params = {
        "R": Param(check=positive, doc="effective radius Reff (length)"),
        "mu_slow": Param(check=coefficient, doc="friction coefficient at low speed"),
        "mu_fast": Param(None, check=coefficient, doc="friction coefficient at high speed"),
        "rate": Param(0.0, check=non_negative, doc="transRate (time/length)"),
        "k_init": Param(check=positive, doc="elastic stiffness kInit (force/length)"),
        "kv": Param(check=positive, doc="axial stiffness (force/length)"),
        "k_rot": Param((0.0, 0.0, 0.0), shape=(3,), check=non_negative,
                       doc="torsion, moment y, moment z stiffness"),
        "eta": Param((0.0, 0.0, 0.0, 0.0), shape=(4,), check=non_negative,
                     doc="viscous coefficients of the axial, torsion, moment y, z materials"),
        "shear_dist": Param(0.0, check=_ratio, doc="shear distance from node i / length"),
        "x_axis": Param(None, shape=(3,), doc="local x (default: node i to node j)"),
        "y_axis": Param(None, shape=(3,), doc="vector on the local y side"),
        "mass": Param(0.0, check=non_negative, doc="total mass, half at each node"),
    }
    rotation_invariant = False  # P-Delta moments: see the module docstring

    @classmethod
    def node_dofs(cls, ndm, ndf):
        if (ndm, ndf) not in ((3, 6), (2, 3)):
            raise ValueError("single_fp needs a 3D model with 6 DOFs per node or a 2D model "
                             "with 3")
        return tuple(range(ndf))

    @classmethod
    def check_element(cls, params, ndm, ndf):
        fast = params["mu_fast"]
        if fast is not None and params["mu_slow"] > fast:
            raise ValueError(f"mu_slow must not exceed mu_fast, got mu_slow = "
                             f"{params['mu_slow']} > mu_fast = {fast}")
        for name in ("x_axis", "y_axis"):
            v = params[name]
            if ndm == 2 and v is not None and v[2] != 0.0:
                raise ValueError(f"in 2D {name} must lie in the X-Y plane (third component 0)")

    @classmethod
    def check_geometry(cls, coords, params):
        along = np.zeros(3)
        along[:len(coords[0])] = coords[1] - coords[0]
        x = along if params["x_axis"] is None else np.asarray(params["x_axis"], float)
        if not np.any(x):
            raise ValueError("coincident nodes need x_axis (the local x, OpenSees's -orient)")
        y = params["y_axis"]
        if y is None:
            y = (0.0, 1.0, 0.0) if len(coords[0]) == 3 else (-x[1], x[0], 0.0)
        if np.linalg.norm(np.cross(x, y)) <= 1e-9 * np.linalg.norm(x) * np.linalg.norm(y):
            raise ValueError(f"the local x {tuple(x.tolist())} and the y_axis "
                             f"{tuple(np.asarray(y, float).tolist())} must not be parallel "
                             "(a link along global Y needs y_axis: OpenSees's -orient)")

    @classmethod
    def example(cls, ndm):
        top = [0.0, 0.0, 20.0] if ndm == 3 else [0.0, 20.0]
        coords = np.array([[0.0] * ndm, top])
        params = dict(R=500.0, mu_slow=0.04, mu_fast=0.08, rate=0.05, k_init=300.0, kv=2000.0,
                      k_rot=(3.0e4, 2.0e4, 1.0e4), eta=(5.0, 40.0, 30.0, 20.0),
                      shear_dist=0.3, mass=1e-3)
        return coords, params, 0.5

    @classmethod
    def example_states(cls, ndm):
        """Compressed and sliding, compressed and sticking, lifted off."""
        ndf = 6 if ndm == 3 else 3
        axial = ndf + 2 if ndm == 3 else ndf + 1
        shear = [ndf, ndf + 1] if ndm == 3 else [ndf]
        out = []
        for e, s in ((-0.1, 2.0), (-0.1, 0.003), (0.1, 2.0)):
            u, v = np.zeros(2 * ndf), np.zeros(2 * ndf)
            u[axial], u[shear], v[shear] = e, s, 3.0
            u[3:ndf] = 0.002  # rotations of node i (the P-Delta and normal-force terms)
            out.append((u, v))
        return out

    # ----------------------------------------------------------------------- construction
    def __init__(self, tags, params, ndm, ndf):
        super().__init__(tags, params, ndm, ndf)
        p = self.p
        self.m = 2 if ndm == 3 else 1
        self.mu_fast = self._filled("mu_fast", p["mu_slow"])
        self.rated = bool(np.any(p["eta"]) or np.any((self.mu_fast != p["mu_slow"])
                                                      & (p["rate"] > 0.0)))
        self.up_c = np.zeros((self.n, self.m))  # committed plastic shear displacement
        self.up = np.zeros((self.n, self.m))
        self.N = np.zeros(self.n)
        self.sliding = np.zeros(self.n, bool)

    def _axes(self):
        """Local axes (n, 3, 3) (rows x, y, z in global components) and lengths (n,)."""
        c = self.coords
        d = c[:, 1] - c[:, 0]
        length = np.linalg.norm(d, axis=1)
        along = np.zeros((self.n, 3))
        along[:, :self.ndm] = d
        x = np.array([along[i] if v is None else v for i, v in enumerate(self.p["x_axis"])],
                     float) if isinstance(self.p["x_axis"], list) else self.p["x_axis"]
        if self.ndm == 3:
            default_y = np.tile([0.0, 1.0, 0.0], (self.n, 1))
        else:
            default_y = np.stack([-x[:, 1], x[:, 0], np.zeros(self.n)], axis=1)
        y = self.p["y_axis"]
        y = np.array([default_y[i] if v is None else v for i, v in enumerate(y)], float) \
            if isinstance(y, list) else y
        return spring_axes(x, y, 3), length

    def basic_matrix(self):
        lam, length = self._axes()
        n, ndf = self.n, self.ndf
        node = np.zeros((n, ndf, ndf))
        if self.ndm == 3:
            node[:, :3, :3] = node[:, 3:, 3:] = lam
        else:
            node[:, :2, :2] = lam[:, :2, :2]
            node[:, 2, 2] = lam[:, 2, 2]
        self.t_gl = np.zeros((n, 2 * ndf, 2 * ndf))
        self.t_gl[:, :ndf, :ndf] = self.t_gl[:, ndf:, ndf:] = node
        s = self.p["shear_dist"] * length
        r = length - s
        t_lb = np.zeros((n, ndf, 2 * ndf))
        k = np.arange(ndf)
        t_lb[:, k, k], t_lb[:, k, ndf + k] = -1.0, 1.0
        if self.ndm == 3:
            t_lb[:, 1, 5], t_lb[:, 1, 11] = -s, -r
            t_lb[:, 2, 4], t_lb[:, 2, 10] = s, r
        else:
            t_lb[:, 1, 2], t_lb[:, 1, 5] = -s, -r
        self.t_lb, self.arm = t_lb, r  # arm: (1 - s) L of the P-Delta terms
        return np.einsum("nbl,nlg->nbg", t_lb, self.t_gl)

    def initial_basic_stiffness(self):
        k = np.zeros((self.n, self.nb, self.nb))
        k[:, 0, 0] = self.p["kv"]
        for a in range(1, 1 + self.m):
            k[:, a, a] = self.p["k_init"]
        rot = self.p["k_rot"] if self.ndm == 3 else self.p["k_rot"][:, 2:]
        for i, a in enumerate(range(1 + self.m, self.nb)):
            k[:, a, a] = rot[:, i]
        return k

    # ------------------------------------------------------------------------ equations
    def _forces(self, ul, vl, N):
        """Local forces ql (..., nl), the normal-force map N*, the trial plastic shear
        displacement and the sliding flag at the local deformations ul, rates vl (..., nl)
        (batch axis 1 of the complex steps) and the normal force N (...,)."""
        p, m = self.p, self.m
        col = (slice(None),) + (None,) * (ul.ndim - 2)  # per-element parameters broadcast
        ub = np.einsum("nbl,n...l->n...b", self.t_lb, ul)
        vb = np.einsum("nbl,n...l->n...b", self.t_lb, vl)
        eta = p["eta"] if self.ndm == 3 else p["eta"][:, [0, 3]]
        k_rot = p["k_rot"] if self.ndm == 3 else p["k_rot"][:, 2:]
        R = p["R"][col]
        q0 = p["kv"][col] * ub[..., 0] + eta[:, 0][col] * vb[..., 0]
        u, v = ub[..., 1:1 + m], vb[..., 1:1 + m]
        if m == 2:
            radii = np.stack([np.sqrt(R**2 - u[..., 1]**2), np.sqrt(R**2 - u[..., 0]**2)], -1)
            rot = np.stack([-ul[..., 5], ul[..., 4]], axis=-1)
        else:
            radii = R[..., None] + 0.0 * u
            rot = -ul[..., 2:3]
        speed = _norm(np.concatenate([np.sum(v * u / radii, -1, keepdims=True), v], -1))
        mu_slow = p["mu_slow"][col]
        mu = self.mu_fast[col] - (self.mu_fast[col] - mu_slow) * np.exp(-p["rate"][col] * speed)
        strength = mu * _real_max0(N)
        k2 = N[..., None] / radii
        k0 = p["k_init"][col][..., None] - k2
        up_c = self.up_c[(slice(None),) + (None,) * (ul.ndim - 2)]
        trial = k0 * (u - up_c)
        size = _norm(trial)
        excess = size - strength
        slides = excess.real > 0.0
        safe = np.where(slides, size, 1.0)[..., None]
        friction = np.where(slides[..., None], strength[..., None] * trial / safe, trial)
        up = np.where(slides[..., None], up_c + (excess[..., None] / k0) * trial / safe,
                      up_c + 0.0 * trial)
        shear = friction + k2 * u + N[..., None] * rot
        n_star = -q0 + np.sum(shear * (u / radii + rot), axis=-1)
        if m == 2:
            n_star = _real_max0(n_star)
        moments = k_rot[col] * ub[..., 1 + m:] + eta[:, 1:][col] * vb[..., 1 + m:]
        qb = np.concatenate([q0[..., None], shear, moments], axis=-1)
        lifted = q0.real >= 0.0
        qb = np.where(lifted[..., None], 0.0, qb)
        up = np.where((q0.real > 0.0)[..., None], u, up)
        n_star = np.where(lifted, 0.0, n_star)
        ql = np.einsum("nbl,n...b->n...l", self.t_lb, qb)
        arm = self.arm[col]
        q0 = qb[..., 0]
        if m == 2:  # P-Delta moments, V-Delta torsion (OpenSees's getResistingForce)
            dv, dw = ul[..., 7] - ul[..., 1], ul[..., 8] - ul[..., 2]
            ql[..., 5] += q0 * dv - q0 * arm * ul[..., 11]
            ql[..., 11] += q0 * arm * ul[..., 11]
            ql[..., 4] += -q0 * dw - q0 * arm * ul[..., 10]
            ql[..., 10] += q0 * arm * ul[..., 10]
            torsion = arm * (qb[..., 1] * ul[..., 10] + qb[..., 2] * ul[..., 11])
            ql[..., 3] += qb[..., 1] * dw - qb[..., 2] * dv + torsion
            ql[..., 9] -= torsion
        else:
            ql[..., 2] += q0 * (ul[..., 4] - ul[..., 1]) - q0 * arm * ul[..., 5]
            ql[..., 5] += q0 * arm * ul[..., 5]
        return ql, n_star, up, slides & ~lifted, qb, ub

    def update(self, u, v):
        ul = np.einsum("nlg,ng->nl", self.t_gl, u)
        vl = np.einsum("nlg,ng->nl", self.t_gl, v)
        if not (np.all(np.isfinite(ul)) and np.all(np.isfinite(vl))):
            bad = np.flatnonzero(~np.all(np.isfinite(ul) & np.isfinite(vl), axis=1))
            raise ElementError(f"{self.type_name}: non-finite trial deformation or velocity in "
                               f"element(s) {self.tags[bad[:5]].tolist()}",
                               element_type=self.type_name, tags=self.tags[bad])
        # the normal force N = N*(N): OpenSees iterates N <- N*(N); Newton on N - N*(N) finds
        # the same root in fewer steps (dN*/dN by a complex step)
        q_axial = -np.einsum("nl,nl->n", self.t_lb[:, 0], ul) * self.p["kv"]
        N = np.maximum(q_axial, 0.0)
        pair = np.array([0.0, 1j * STEP])
        ul2, vl2 = np.repeat(ul[:, None, :], 2, axis=1), np.repeat(vl[:, None, :], 2, axis=1)
        for _ in range(MAX_ITER):
            n_star = self._forces(ul2, vl2, N[:, None] + pair)[1]
            slope = n_star[:, 1].imag / STEP
            new = N - (N - n_star[:, 0].real) / (1.0 - slope)
            if self.ndm == 3:
                new = np.maximum(new, 0.0)
            done = np.abs(new - N) <= 1e-13 * np.maximum(np.abs(new), 1e-300)
            N = new
            if np.all(done):
                break
        else:
            bad = np.flatnonzero(~done)
            raise ElementError(f"{self.type_name}: the normal force of element(s) "
                               f"{self.tags[bad[:5]].tolist()} did not converge in {MAX_ITER} "
                               "iterations (OpenSees's singleFPBearing stops there too: 'did "
                               "not find the shear force')",
                               element_type=self.type_name, tags=self.tags[bad])
        nl = ul.shape[1]
        eye = 1j * STEP * np.eye(nl)
        zero = np.zeros((1, nl))
        # the batch: the state itself, ul + ih e_j, N + ih, and vl + ih e_j (rate dependent)
        du = np.concatenate([zero, eye, zero] + ([0 * eye] if self.rated else []))
        dv = np.concatenate([zero, 0 * eye, zero] + ([eye] if self.rated else []))
        dn = np.zeros(len(du), complex)
        dn[nl + 1] = 1j * STEP
        ql, n_star, up, slides, qb, ub = self._forces(
            ul[:, None, :] + du[None], vl[:, None, :] + dv[None], N[:, None] + dn[None])
        d_ql, d_n = ql.imag / STEP, n_star.imag / STEP  # (n, batch, nl), (n, batch)
        dql_dn, dn_dn = d_ql[:, nl + 1], d_n[:, nl + 1]
        implicit = 1.0 / (1.0 - dn_dn)
        kl = np.swapaxes(d_ql[:, 1:nl + 1], 1, 2)
        kl += dql_dn[:, :, None] * (implicit[:, None] * d_n[:, 1:nl + 1])[:, None, :]
        vb0 = np.einsum("nl,nl->n", self.t_lb[:, 0], vl)
        at_rest = self.p["kv"] * ub[:, 0, 0].real + self.p["eta"][:, 0] * vb0 == 0.0
        # at_rest: the kink between contact and uplift; OpenSees's
        if np.any(at_rest):  # initial stiffness there (so that an unloaded bearing can start)
            k0 = np.einsum("nbl,nbc,nck->nlk", self.t_lb[at_rest],
                           self.initial_basic_stiffness()[at_rest], self.t_lb[at_rest])
            kl[at_rest] += k0
        self.force = np.einsum("nlg,nl->ng", self.t_gl, ql[:, 0].real)
        self.stiffness = np.einsum("nlg,nlk,nkh->ngh", self.t_gl, kl, self.t_gl)
        self.damping_matrix = None
        if self.rated:
            cl = np.swapaxes(d_ql[:, nl + 2:], 1, 2)
            cl += dql_dn[:, :, None] * (implicit[:, None] * d_n[:, nl + 2:])[:, None, :]
            self.damping_matrix = np.einsum("nlg,nlk,nkh->ngh", self.t_gl, cl, self.t_gl)
        self.N, self.up = N, up[:, 0].real
        self.sliding = slides[:, 0]
        self.qb, self.ub = qb[:, 0].real, ub[:, 0].real
        self.vb = np.einsum("nbl,nl->nb", self.t_lb, vl)

    # --------------------------------------------------------------------------- state
    def commit_state(self):
        self.up_c = self.up.copy()

    def revert_to_last_commit(self):
        self.up = self.up_c.copy()

    def revert_to_start(self):
        self.up_c = np.zeros((self.n, self.m))
        self.up = self.up_c.copy()

    def state_flags(self) -> np.ndarray:
        """Sliding, and uplift (no compression), of the trial (failure diagnosis)."""
        return np.stack([self.sliding, self.qb[:, 0] >= 0.0], axis=1)

    state_flag_names = ("stick/slip", "uplift")

    # ------------------------------------------------------------------------ responses
    def response_components(self):
        if self.ndm == 3:
            names = ("axial", "shear_y", "shear_z", "torsion", "moment_y", "moment_z")
        else:
            names = ("axial", "shear", "moment")
        return {"force": tuple(f"f{i}" for i in range(self.nedof)), "basic_force": names,
                "basic_deformation": names, "sliding": ("sliding",), "axial_force": ("N",)}

    def get_response(self, name):
        values = {"basic_force": lambda: self.qb, "basic_deformation": lambda: self.ub,
                  "sliding": lambda: self.sliding[:, None].astype(float),
                  "axial_force": lambda: self.N[:, None]}
        if name in values:
            return values[name]().copy()
        return super().get_response(name)
