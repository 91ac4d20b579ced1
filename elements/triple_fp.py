"""Triple friction pendulum bearing as one two-node element, from the real bearing's properties.

A two-node link (3D: 6 DOFs per node; 2D: 3) in the basic system of `fem.elements.link` (local
x from node i to node j: the bearing's vertical axis; basic shears = plan displacement of the
top plate relative to the bottom plate; for a vertical 3D link along global X and Y). Its four
sliding surfaces are solved inside the element in every update and condensed out
(`fem.materials.triple_fp_surfaces`: exact in two directions, circular restrainers on every
surface, friction and pendulum stiffness proportional to the axial compression, consistent
tangent by the implicit function theorem). No internal nodes, no small masses. The friction
speed of each surface is its own increment over the step dt (in a step with rates, the step
context's c_v > 0; zero in a quasi-static one), so the force depends on the displacements and
the step only: `damping()` is None.

Vertical behaviour as in `fp_link`: N = kv max(-u_axial, 0) (compression only); during uplift
the horizontal force and its tangent are zero and the friction state is reset. Rotations elastic
with `k_rot`.

Parameters (any consistent units; the project uses kN, mm, s). Per surface, 4 values in the
order of the surfaces 1 (bottom concave plate) .. 4 (top concave plate):

================ ====================================================================
R_eff            effective radii Reff_i = R_i - h_i (length)
mu_slow          friction coefficients at vanishing speed (spec eq. 12, fmin)
mu_fast          at high speed (fmax); default mu_slow (constant friction)
rate             rate parameters a_i (time/length); default 0
d                displacement capacities d_i (length): restrainer of surface i touched at
                 |u_i| = d_i (a circle in plan)
inner_restrainer True (default): the inner slider's restrainers (surfaces 2, 3) act; False:
                 d2, d3 unlimited, as the paper's series model
k_stop           restrainer stiffness after contact (force/length); default 250 (kN/mm,
                 the paper's gap stiffness)
kv               vertical stiffness in compression (force/length)
uy               Bouc-Wen yield displacements of the surfaces (length); default 0.01 (mm)
                 each
A, gamma, beta   Bouc-Wen constants; defaults 1, 0.9, 0.1 (need gamma >= abs(beta))
eta              Bouc-Wen exponent; default 2
k_eff            first-guess horizontal stiffness, only while the axial deformation is exactly
                 zero (as `fp_link`); default 0
shear_location   distance of the shear deformation from node i; default L/2
k_rot            rotational stiffness (force length/rad); default 0
mass             total mass, half at each node; default 0
vecxz            3D only: vector in the local x-z plane
pressure_factor  friction times k_p(p) (Kumar et al. 2015); default False (and
                 temperature_factor: times k_T(T), the heated surface's; default False)
contact_radius   radii of the contact areas (length; needed with either factor): surfaces
                 1, 4 the slide plates' on the outer plates, 2, 3 the inner slider's
p_ref            reference pressures (force/length^2) at which mu_slow, mu_fast hold
                 (needed with pressure_factor)
pressure_scale   50 MPa in the model's units; default 0.05 (kN/mm^2)
diffusivity      steel's thermal diffusivity; default 4.44 (mm^2/s)
conductivity     steel's thermal conductivity; default 0.018 (kN/(s C) = 18 W/(m C))
T0               initial temperature (C); default 20
heat_time_range  (shortest step, longest analysis) of the conduction fit (time); default
                 (1e-4, 1e4) s; a step outside it is an error
================ ====================================================================

Friction of Kumar, Whittaker & Constantinou (2015), per surface i: mu_i = mu_v(v_i) k_p(p)
k_T(T_i). mu_v is the velocity law above (spec eq. 12; the paper's mu_ref k_v with k_v = 1 -
0.5 exp(-a v) is mu_fast = mu_ref, mu_slow = mu_ref / 2); k_p = 0.7^((p - p_ref) / 50 MPa),
p = N / (pi r_i^2); k_T = 0.789 (0.7^(T / 50 C) + 0.4) (1.0 at 20 C; the constants of the
paper's fit as OpenSees's FPBearingPTV and TripleFrictionPendulumX use them, OpenSees/OpenSees
SRC/element/frictionBearing/, commit 2890cb3). The heat, as there: all of the friction power
enters the steel surface (the PTFE-type liner is taken as insulating), whose temperature T_i is
tracked at its centre, a half-space (Carslaw & Jaeger) heated by the flux q = mu_i p v_i while
the contact area covers the centre (|u_i| < r_i sqrt(pi) / 2, the half-width of the square of
the same area, as FPBearingPTV; here tested at the step's start) and cooling otherwise
(`fem.materials.heating`, O(1) per step). The inner slider's surfaces 2 and 3 are treated as
the outer ones: the slide plates' recesses are the heated steel. Unlike OpenSees, the
temperature and the friction are solved together in each step (not lagged), and the tangent
includes dT/du and dT/dN. Outputs: ``temperature`` (C), ``heat_flux`` (the flux into the
centre, power/area), ``heat`` (the heat generated since the start, energy: the friction work)
and ``friction`` (mu_i) per surface.

Responses: ``basic_force``, ``basic_deformation`` and ``axial_force`` as `fp_link`;
``surface_displacement`` (plan displacement u_i on each surface, i = 1..4, in the basic shear
axes; they add up to the total), ``Z`` (Bouc-Wen variable per surface), ``restrainer`` (1 where
surface i presses its restrainer, |u_i| > d_i), ``sliding`` (1 where surface i slid in the last
committed step: on its friction limit and moving), ``regime`` (for motion along one axis, the
Table 1 regime whose pattern matches: 5 both outer restrainers touched, 4 one of them, 3
surfaces 1 and 4 sliding, 2 one of them, 1 only the inner slider (2, 3) sliding, 0 nothing
sliding).
"""

from __future__ import annotations

import numpy as np
from fem.elements.base import Param, coefficient, non_negative, positive
from fem.elements.link import (
    BEARING_LINK_PARAMS,
    BOUC_WEN_PARAMS,
    TwoNodeLink,
    basic_values,
    bearing_link_dofs,
    frame_basic_matrix,
    global_force,
    global_matrix,
    link_axes,
)
from fem.materials.heating import CONDUCTIVITY_STEEL, DIFFUSIVITY_STEEL, T_AMBIENT
from fem.materials.triple_fp_surfaces import TripleFPSurfaces, solve

from fem.errors import ElementError
from fem.jit import kernel


class TripleFP(TwoNodeLink):
    """Triple FP bearing element (see the module docstring)."""

    params = {
        "R_eff": Param(shape=(4,), check=positive, doc="effective radii of surfaces 1..4"),
        "mu_slow": Param(shape=(4,), check=coefficient, doc="slow friction of surfaces 1..4"),
        "mu_fast": Param(None, shape=(4,), check=coefficient,
                         doc="fast friction of surfaces 1..4"),
        "rate": Param((0.0, 0.0, 0.0, 0.0), shape=(4,), check=non_negative,
                      doc="rate parameters a of surfaces 1..4 (time/length)"),
        "d": Param(shape=(4,), check=positive, doc="displacement capacities of surfaces 1..4"),
        "inner_restrainer": Param(True, kind=bool, doc="restrainers of surfaces 2, 3 act"),
        "k_stop": Param(250.0, check=positive, doc="restrainer stiffness (force/length)"),
        "kv": Param(check=positive, doc="vertical stiffness in compression (force/length)"),
        "uy": Param((0.01, 0.01, 0.01, 0.01), shape=(4,), check=positive,
                    doc="Bouc-Wen yield displacements of surfaces 1..4 (length)"),
        "pressure_factor": Param(False, kind=bool,
                                 doc="friction depends on the contact pressure (k_p)"),
        "temperature_factor": Param(False, kind=bool,
                                    doc="friction depends on the surface temperature (k_T)"),
        "contact_radius": Param(None, shape=(4,), check=positive,
                                doc="radii of the contact areas on surfaces 1..4 (length)"),
        "p_ref": Param(None, shape=(4,), check=positive,
                       doc="reference pressures of mu on surfaces 1..4 (force/length^2)"),
        "pressure_scale": Param(0.05, check=positive,
                                doc="50 MPa in the model's units (default kN/mm^2)"),
        "diffusivity": Param(DIFFUSIVITY_STEEL, check=positive,
                             doc="thermal diffusivity of the steel (length^2/time)"),
        "conductivity": Param(CONDUCTIVITY_STEEL, check=positive,
                              doc="thermal conductivity of the steel (power/(length C))"),
        "T0": Param(T_AMBIENT, doc="initial temperature of the surfaces (C)"),
        "heat_time_range": Param((1e-4, 1e4), shape=(2,), check=positive,
                                 doc="shortest step and longest analysis of the heat "
                                     "conduction fit (time)"),
        **BOUC_WEN_PARAMS,
        **BEARING_LINK_PARAMS,
    }

    @classmethod
    def node_dofs(cls, ndm, ndf):
        return bearing_link_dofs("triple_fp", ndm, ndf)

    @classmethod
    def check_element(cls, params, ndm, ndf):
        if params["gamma"] < abs(params["beta"]):
            raise ValueError(f"Bouc-Wen parameters need gamma >= |beta| (got gamma="
                             f"{params['gamma']!r}, beta={params['beta']!r})")
        fast = params["mu_fast"]
        if fast is not None and np.any(fast < params["mu_slow"]):
            raise ValueError(f"parameter 'mu_fast' {fast.tolist()} must not be below 'mu_slow' "
                             f"{params['mu_slow'].tolist()}")
        law = [name for name in ("pressure_factor", "temperature_factor") if params[name]]
        if law and params["contact_radius"] is None:
            raise ValueError(f"parameter 'contact_radius' is needed with {' and '.join(law)} "
                             "(the pressure and the heat flux are on the contact area; Kumar, "
                             "Whittaker & Constantinou 2015)")
        if params["pressure_factor"] and params["p_ref"] is None:
            raise ValueError("parameter 'p_ref' (the pressure at which mu_slow and mu_fast "
                             "hold) is needed with pressure_factor")
        span = params["heat_time_range"]
        if not span[0] < span[1]:
            raise ValueError(f"parameter 'heat_time_range' must be (shortest step, longest "
                             f"analysis) in increasing order, got {span.tolist()}")
        if params["vecxz"] is not None and ndm != 3:
            raise ValueError("parameter 'vecxz' applies to 3D models only")

    @classmethod
    def implausible(cls, params):
        beyond = [f"d{i + 1} = {d:g} > R_eff{i + 1} = {r:g}"
                  for i, (d, r) in enumerate(zip(params["d"], params["R_eff"], strict=True))
                  if d > r]
        # the slider would turn past 57 degrees on its surface (TripleFPBearing warns alike)
        return [f"implausible geometry: displacement capacity beyond the effective radius "
                f"({'; '.join(beyond)})"] if beyond else []

    @classmethod
    def example(cls, ndm):
        top = [0.0, 0.0, 100.0] if ndm == 3 else [0.0, 100.0]
        coords = np.array([[0.0] * ndm, top])
        # a small bearing, so that random states of size 0.05 reach restrainers and sliding
        params = dict(R_eff=(4.35, 0.53, 0.53, 4.35), mu_slow=(0.02, 0.01, 0.01, 0.06),
                      mu_fast=(0.04, 0.02, 0.02, 0.13), rate=(1.0, 1.0, 1.0, 1.0),
                      d=(0.064, 0.019, 0.019, 0.064), kv=80.0, k_stop=50.0,
                      uy=(0.002, 0.001, 0.001, 0.002),
                      shear_location=40.0, k_rot=50.0, mass=5e-7)
        return coords, params, 0.05

    # ----------------------------------------------------------------------- construction
    def __init__(self, tags, params, ndm, ndf):
        super().__init__(tags, params, ndm, ndf)
        p = self.p
        self.m = 2 if ndm == 3 else 1
        self.shear = np.arange(1, 1 + self.m)
        self.rot = np.arange(1 + self.m, 6 if ndm == 3 else 3)
        mu_slow = p["mu_slow"]
        fast = p["mu_fast"]
        if isinstance(fast, list):
            fast = np.array([s if f is None else f for s, f in zip(mu_slow, fast, strict=True)],
                            float)
        d = p["d"].copy()
        d[~p["inner_restrainer"].astype(bool), 1:3] = np.inf
        span = np.asarray(p["heat_time_range"], float).reshape(-1, 2)
        self.surfaces = TripleFPSurfaces(
            p["R_eff"], mu_slow, fast, p["rate"], d, p["k_stop"], p["uy"], p["A"], p["gamma"],
            p["beta"], p["eta"], ndim=self.m, tags=self.tags, owner=self.type_name,
            contact_radius=_per_surface(p["contact_radius"], 1.0),
            p_ref=_per_surface(p["p_ref"], 1.0), pressure_factor=p["pressure_factor"],
            pressure_scale=p["pressure_scale"], temperature_factor=p["temperature_factor"],
            diffusivity=p["diffusivity"], conductivity=p["conductivity"], T0=p["T0"],
            heat_time_range=(span[:, 0].min(), span[:, 1].max()))
        self.N = np.zeros(self.n)

    def basic_matrix(self):
        vecxz = self.p["vecxz"]
        if isinstance(vecxz, list):  # some elements without: NaN rows mean "default"
            vecxz = np.array([np.full(3, np.nan) if v is None else v for v in vecxz], float)
        lam, length = link_axes(self.coords, vecxz if self.ndm == 3 else None)
        self.shear_distance = self._filled("shear_location", 0.5 * length)
        return frame_basic_matrix(lam, length, self.shear_distance)

    # --------------------------------------------------------------------------- state
    def compiled_update(self):
        """(kernel, args, force, stiffness, damping) of this step (`fem.compiled_newton`)."""
        sf, p = self.surfaces, self.p
        self.new_outputs(False)  # the force does not depend on the velocity
        ctx = self.context
        hold = ctx.dt == 0.0  # the committed time: the committed sliding speeds
        rho = 1.0 / ctx.dt if ctx.dt > 0.0 and ctx.c_v > 0.0 else 0.0  # speed / increment
        sf.prepare_step(ctx.dt)
        args = (self.b, p["kv"], p["k_eff"], p["k_rot"], hold, rho,
                sf.kernel_state(), sf.trial, self.ub, self.vb, self.N, self.qb, self.kb,
                self.force, self.stiffness)
        return _update_args, args, self.force, self.stiffness, None

    def update(self, u, v):
        kernel, args, *_ = self.compiled_update()
        code = kernel(u, v, args)
        if code == NON_FINITE:
            bad = np.flatnonzero(~(np.isfinite(self.ub).all(1) & np.isfinite(self.vb).all(1)))
            raise ElementError(f"{self.type_name}: non-finite trial deformation or velocity "
                               f"in element(s) {self.tags[bad[:5]].tolist()}",
                               element_type=self.type_name, tags=self.tags[bad])
        if code == LOCAL_FAILURE:
            raise self.surfaces.failure()

    def initial_basic_stiffness(self):
        k = np.zeros((self.n, self.nb, self.nb))
        k[:, 0, 0] = self.p["kv"]
        k[:, self.shear, self.shear] = self.p["k_eff"][:, None]
        k[:, self.rot, self.rot] = self.p["k_rot"][:, None]
        return k

    def commit_state(self):
        self.surfaces.commit_state()

    def revert_to_last_commit(self):
        self.surfaces.revert_to_last_commit()

    def revert_to_start(self):
        self.surfaces.revert_to_start()

    # ------------------------------------------------------------------------ responses
    def regime(self) -> np.ndarray:
        """Table 1 regime (0-5, see the module docstring) of the last update, shape (n,)."""
        sf = self.surfaces
        touched, sliding = sf.touched, sf.sliding
        outer_touched = touched[:, 0].astype(int) + touched[:, 3]
        outer_sliding = sliding[:, 0].astype(int) + sliding[:, 3]
        return np.select([outer_touched == 2, outer_touched == 1, outer_sliding == 2,
                          outer_sliding == 1, sliding[:, 1] | sliding[:, 2]],
                         [5, 4, 3, 2, 1], 0)

    def response_components(self):
        # constant for the group, asked for at every recorded step: built once
        if getattr(self, "_components", None) is None:
            self._components = self._response_components()
        return self._components

    def _response_components(self):
        if self.ndm == 3:
            names = ("axial", "shear_y", "shear_z", "torsion", "moment_y", "moment_z")
            comps = ("y", "z")
        else:
            names, comps = ("axial", "shear", "moment"), ("",)
        per_surface = tuple(f"u{i}{c}" for i in range(1, 5) for c in comps)
        return {"force": tuple(f"f{i}" for i in range(self.nedof)), "basic_force": names,
                "basic_deformation": names, "axial_force": ("N",),
                "surface_displacement": per_surface,
                "Z": tuple(f"Z{i}{c}" for i in range(1, 5) for c in comps),
                "restrainer": ("r1", "r2", "r3", "r4"), "sliding": ("s1", "s2", "s3", "s4"),
                "regime": ("regime",), "temperature": ("T1", "T2", "T3", "T4"),
                "heat_flux": ("q1", "q2", "q3", "q4"), "heat": ("Q1", "Q2", "Q3", "Q4"),
                "friction": ("mu1", "mu2", "mu3", "mu4")}

    response_readers = {
        "basic_force": lambda g: g.qb,
        "basic_deformation": lambda g: g.ub,
        "axial_force": lambda g: g.N[:, None],
        "surface_displacement": lambda g: g.surfaces.U.reshape(g.n, -1),
        "Z": lambda g: g.surfaces.Z.reshape(g.n, -1),
        "restrainer": lambda g: g.surfaces.touched,
        "sliding": lambda g: g.surfaces.sliding,
        "regime": lambda g: g.regime()[:, None],
        "temperature": lambda g: g.surfaces.T,
        "heat_flux": lambda g: g.surfaces.q,
        "heat": lambda g: g.surfaces.heat,
        "friction": lambda g: g.surfaces.friction(),
    }


def _per_surface(value, default) -> np.ndarray | float:
    """A per-surface parameter whose default is None: `default` where it was not given."""
    if value is None:
        return default
    if isinstance(value, list):  # some elements without it
        return np.array([np.full(4, default) if v is None else v for v in value], float)
    return value


OK, NON_FINITE, LOCAL_FAILURE = 0, 1, 2  # results of `_update`


@kernel
def _update_args(u, v, a):
    """`_update` with the arguments of `TripleFP.compiled_update`."""
    return _update(a[0], u, v, a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9], a[10],
                   a[11], a[12], a[13], a[14])


@kernel
def _update(b, u, v, kv, k_eff, k_rot, hold, rho, state, trial, ub, vb, N, qb, kb, force,
            stiffness):
    """The trial state of a group from the element DOFs u, v (n, nedof) (B = b (n, nb,
    nedof); hold, rho: see `solve`): basic deformations and velocities ub, vb,
    axial forces N, the surfaces solved in between (`solve`: `state` and `trial` of
    `TripleFPSurfaces`), basic forces qb (n, nb) and stiffness kb (n, nb, nb) (order: axial,
    shears, rotations), and the global force (n, nedof) and stiffness (n, nedof, nedof), in
    place. The forces do not depend on v (the surface speeds are increments times rho). Returns
    OK, NON_FINITE (ub or vb not finite: nothing computed after them) or LOCAL_FAILURE (some
    local solve failed: `TripleFPSurfaces.failure`)."""
    n, nb, nedof = b.shape
    F, dF_dp = trial[0], trial[1]
    m = F.shape[1]
    finite = True
    for k in range(n):
        basic_values(b[k], u[k], ub[k])
        basic_values(b[k], v[k], vb[k])
        for j in range(nb):
            finite &= np.isfinite(ub[k, j]) and np.isfinite(vb[k, j])
    if not finite:
        return NON_FINITE
    for k in range(n):
        N[k] = kv[k] * max(-ub[k, 0], 0.0)
    if not solve(ub[:, 1:1 + m], N, hold, rho, *state, *trial):
        return LOCAL_FAILURE
    work = np.empty((nb, nedof))
    for k in range(n):
        dN = -kv[k] if ub[k, 0] <= 0.0 else 0.0  # dN / d(axial deformation)
        qb[k] = 0.0
        kb[k] = 0.0
        qb[k, 0] = -N[k]
        kb[k, 0, 0] = -dN
        first = k_eff[k] if ub[k, 0] == 0.0 else 0.0
        for a in range(m):
            qb[k, 1 + a] = F[k, a]
            kb[k, 1 + a, 0] = dN * dF_dp[k, a, m]
            for c in range(m):
                kb[k, 1 + a, 1 + c] = dF_dp[k, a, c] + (first if a == c else 0.0)
        for r in range(1 + m, nb):
            qb[k, r] = k_rot[k] * ub[k, r]
            kb[k, r, r] = k_rot[k]
        global_force(b[k], qb[k], force[k])
        global_matrix(b[k], kb[k], work, stiffness[k])
    return OK
