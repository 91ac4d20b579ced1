"""The four sliding surfaces of triple FP bearings, solved for the bearing's total plan motion.

Horizontal behaviour of `n` triple FP bearings (spec sections 1-2), one compiled call per
update over all of them. Surface i (1 bottom concave plate .. 4 top concave plate) has effective
radius Reff_i, friction mu_i (spec eq. 12, its own rate) and capacity d_i. Its plan displacement
u_i (``ndim`` = 1 or 2 components; 1: slide plate on the bottom plate, 2: inner slider on the
bottom slide plate, 3: top slide plate on the slider, 4: top plate on the top slide plate) add
up to the bearing's total u = u1 + u2 + u3 + u4. Every surface carries the same horizontal
force F (the slide plates and slider are massless)::

    F = N c_i + f_i + r_i                                                       (i = 1..4)
    c_1 = u1/Reff1,  c_2 = u1/Reff1 + u2/Reff2,  c_3 = u3/Reff3 + u4/Reff4,  c_4 = u4/Reff4

N c_i is the horizontal component of the normal force: the inner recesses 2 and 3 tilt with the
slide plate they belong to (a slide plate moving u1 on surface 1 tilts by u1/Reff1), which is why
surface 2 stops when surface 1 starts ("start-stop-start", spec section 1) and why the loading
curve is the paper's Table 1 (each regime checked in the tests). f_i = mu_i(s_i) N Z_i is the
friction, Z_i the coupled Bouc-Wen variable of u_i (`fem.materials.bouc_wen.point_step`,
implicit exact step from the committed state, uy small: the rigid-plastic limit), r_i the
circular restrainer, k_stop (|u_i| - d_i) u_i/|u_i| beyond d_i (d_i = inf: none).

Sliding speed of surface i, s_i = rho max(0, (u_i - u_i,c) . n_i), n_i = Z_i/|Z_i|, rho = 1/dt
in a step with rates (dynamic, or backward-Euler velocities: the step context's c_v > 0) and 0
in a quasi-static one (slow friction): the surface's own increment along its friction direction
over the step (backward Euler; the slide plates and slider are massless, so this increment is
all there is of their motion). It is not the bearing's velocity shared out over the surfaces:
at a reversal the total stops while the inner slider and the top plate still slide against
each other, and a speed tied to the total would give them zero speed, slow friction, and a peak
that does not settle as dt shrinks (the building along X, velocity-dependent friction: 162.8,
165.0, 165.9, 164.2 mm at dt = 5, 2.5, 1, 0.5 ms, against 165.49, 165.57, 165.56, 165.55,
165.55 mm down to 0.25 ms with this speed; README). As in the FP link, motion against the
friction direction (the elastic transition after a reversal) has zero speed, which avoids
negative damping. When the state is evaluated at the committed time (`hold`, dt = 0:
`set_trial(..., hold=True)`) the committed speeds are kept, so that the committed force is
returned. The force does not depend on the bearing's velocity: dF/dv = 0.

Pressure and temperature (Kumar, Whittaker & Constantinou 2015; `fem.elements.triple_fp` for
the assumptions): mu_i = mu_v(s_i) k_p(N / A_i) k_T(T_i), with the temperature of the step
T_i = T_base,i + g q_i (`fem.materials.heating` eq. 1 over the step: T_base,i the committed
history's part, g = 2 sqrt(D dt / pi) / k) and the flux q_i = mu_i N (Z_i . w_i) / (A_i dt)
(the friction power per contact area, zero while the contact area does not cover the centre),
solved per surface inside every evaluation (scalar Newton: T - T_base - g q(T) is increasing
and concave), so that temperature and friction are unknowns of the step and dmu/dw, dmu/dN
include dT/dw, dT/dN (implicit function theorem on that scalar equation). The heat generated
adds N mu_i (Z_i . w_i) per step (the friction work). The history terms S (n, 4, L) advance on
each converged solve.

The unknowns x = (u1, u2, u3) (u4 = u - u1 - u2 - u3) solve the 3 ndim equations
R_i = G_i - G_4 = 0 by Newton's method with backtracking (per bearing), started from the
last trial state of the step (the first trial of a step: the committed state) moved by its
sensitivity to u and N, and ended by a full step from within a residual of 1e-8 N to one
below 1e-11 N (quadratic convergence: the solution to about round-off, whatever the start) or
by a start already there (so that the same input gives the same result); F = G_4.
The tangents dF/du, dF/dN follow from the implicit function theorem (dx/dp = -(dR/dx)^-1
dR/dp, p = (u, N)). Both linear systems, the Newton step's and the tangent's, are those of
the surfaces in series, solved by m x m blocks (`_factor`, `_series`): with K_i = d(f_i +
r_i)/du_i, surface i linearized is A_i du_i + N/Reff_j du_j = dF - B_i, A_i = N/Reff_i I + K_i,
j the surface whose slide plate tilts recess i (2: 1, 3: 4; none for 1 and 4), so that
du_i = C_i dF - H_i surface by surface along the chains 1 -> 2 and 4 -> 3, and sum_i du_i
(0 for the Newton step, du for the tangent) gives dF.
"""

from __future__ import annotations

import numpy as np
from fem.materials.bouc_wen import point_step
from fem.materials.heating import (
    CONDUCTIVITY_STEEL,
    DIFFUSIVITY_STEEL,
    T_AMBIENT,
    advance_history,
    fit_inverse_sqrt,
    history_integral,
)

from fem.errors import ElementError
from fem.jit import inner

# the surface whose slide plate carries each recess (c_2 = c_1 + u2/Reff2, c_3 = c_4 + u3/Reff3;
# -1: none), and an order in which that surface comes first
_BASE = (-1, 0, 3, -1)
_ORDER = (0, 3, 1, 2)
# columns of the per-surface constants (n, 4, 19)
(_R, _MU_SLOW, _MU_FAST, _RATE, _SPAN, _D, _UY, _A, _GAMMA, _BETA, _ETA, _KS, _BOUND,
 _AREA, _P_REF, _KP, _KT_ON, _COVER, _HEAT) = range(19)
# the temperature factor of Kumar et al. (2015): k_T = KT_SCALE (0.7^(T / 50 C) + KT_FLOOR)
KT_SCALE, KT_FLOOR, KT_RATE = 0.789, 0.4, np.log(0.7) / 50.0  # KT_RATE: 1/C
_ROUNDOFF = 8 * np.finfo(float).eps  # of a residual, relative to the largest surface force
# kernel status per bearing
OK, NOT_CONVERGED = 0, 1


class TripleFPSurfaces:
    """Internal state of `n` triple FP bearings with trial/committed state.

    Arrays ``(n, 4)``: `R_eff` (length), `mu_slow`, `mu_fast`, `rate` (time/length), `d`
    (length; inf for no restrainer), `uy` (Bouc-Wen yield displacement, length); ``(n,)``:
    `k_stop` (force/length), Bouc-Wen `A`, `gamma`, `beta`, `eta`. `tags` and `owner` name the
    bearings in error messages.

    A trial is computed inside an element's kernel by `solve` (inputs u ``(n, ndim)``: total
    plan displacement; N ``(n,)``: axial compression, force; `hold`: True at the committed
    time, keep the committed sliding speeds; `rho`: 1/dt, or 0 without rates) with
    `kernel_state` and `trial`, the trial arrays it overwrites in place (`failure`: the error
    of a failed solve): F ``(n, ndim)``, dF/dp ``(n, ndim, ndim + 1)`` (p = u, N), `U`, `Z`
    ``(n, 4, ndim)``, `touched`, `sliding_trial` (the flags `sliding` takes on commit), `speed`
    ``(n, 4)``. Where N <= 0 (uplift) F = 0, the surfaces keep their committed displacements
    except surface 4, which takes the rest, and Z = 0. Commit and revert copy in place.
    """

    max_iter = 60
    tol = 1e-11  # residual (relative to N) at which a solve ends, or its start is taken
    basin = 1e-8  # a full Newton step from a residual below this (relative to N) ends the solve
    bw_max_iter = 50  # Bouc-Wen step (eta != 2)
    bw_tol = 1e-13

    def __init__(self, R_eff, mu_slow, mu_fast, rate, d, k_stop, uy, A, gamma, beta, eta,
                 ndim=2, tags=None, owner="triple_fp", *, contact_radius=1.0, p_ref=0.0,
                 pressure_factor=False, pressure_scale=0.05, temperature_factor=False,
                 diffusivity=DIFFUSIVITY_STEEL, conductivity=CONDUCTIVITY_STEEL, T0=T_AMBIENT,
                 heat_time_range=(1e-4, 1e4), heat_tol=1e-5):
        R = np.asarray(R_eff, float)
        self.n, self.m = R.shape[0], int(ndim)
        # its length is m as the kernels' compile-time constant: their loops over the m
        # components unroll
        self.axes = tuple(range(self.m))
        n = self.n
        per_surface = [np.broadcast_to(np.asarray(x, float), (n, 4))
                       for x in (R, mu_slow, mu_fast, rate)]
        mu_slow, mu_fast, rate = per_surface[1:]
        span = mu_fast - mu_slow
        per_bearing = [np.broadcast_to(np.asarray(x, float)[..., None], (n, 4))
                       for x in (A, gamma, beta, eta, k_stop)]
        A, gamma, beta, eta = per_bearing[:4]
        bound = (A / (gamma + beta)) ** (1 / eta)  # the largest |Z|
        # friction law of Kumar et al. (2015): pressure on the contact area, temperature at the
        # centre of the steel surface (heated while the contact area covers it)
        radius = np.broadcast_to(np.asarray(contact_radius, float), (n, 4))
        kp_on = np.broadcast_to(np.asarray(pressure_factor, bool)[..., None], (n, 4))
        kt_on = np.broadcast_to(np.asarray(temperature_factor, bool)[..., None], (n, 4))
        scale = np.broadcast_to(np.asarray(pressure_scale, float)[..., None], (n, 4))
        heat = np.broadcast_to((np.sqrt(np.asarray(diffusivity, float) / np.pi)
                                / np.asarray(conductivity, float))[..., None], (n, 4))
        law = [np.pi * radius ** 2, np.broadcast_to(np.asarray(p_ref, float), (n, 4)),
               np.where(kp_on, np.log(0.7) / scale, 0.0), kt_on.astype(float),
               radius * np.sqrt(np.pi) / 2.0, heat]
        cs = [*per_surface, span, np.asarray(d, float), np.broadcast_to(uy, (n, 4)).astype(float),
              *per_bearing, bound, *law]
        self.constants = np.ascontiguousarray(np.stack(cs, axis=2))  # (n, 4, _NC)
        self.rate_free = bool(np.all((span == 0.0) | (rate == 0.0)))
        # pressure_factor: mu depends on N beyond N mu; thermal: temperatures tracked
        self.pressure = bool(np.any(kp_on))
        self.thermal = bool(np.any(kt_on))
        self.T0 = np.broadcast_to(np.asarray(T0, float), (n,)).copy()
        span_t = (float(heat_time_range[0]), float(heat_time_range[1]))
        self.fit = fit_inverse_sqrt(*span_t, heat_tol) if self.thermal else None
        L = len(self.fit.rates) if self.thermal else 0
        self.weights = self.fit.weights if self.thermal else np.zeros(0)
        # the step's factors (`prepare_step`): decay, gain (L,) and [2 sqrt(dt)]
        self.decay, self.gain, self.own = np.ones(L), np.zeros(L), np.zeros(1)
        self._dt = 0.0
        self.d = self.constants[:, :, _D]
        self.tags = np.arange(self.n) if tags is None else np.asarray(tags)
        self.owner = owner
        n, m = self.n, self.m
        # trial and committed (suffix _c) state, each a view of one block that commit and
        # revert copy at once; the flags block pairs touched with sliding_trial (trial) and
        # touched_c with sliding (committed: the flags of the step last committed)
        # thermal state: temperature T, flux q into the surface's centre, heat generated (energy)
        # and the history terms S of `fem.materials.heating`
        shapes = [(n, 4, m), (n, 4, m), (n, 3 * m, m + 1), (n, m + 1), (n, 4), (n, 4), (n, 4),
                  (n, 4), (n, 4, L)]
        (self.U, self.Z, self.dx_dp, self.p, self.speed, self.T, self.q, self.heat, self.S,
         self._floats) = _views(shapes, float)
        (self.U_c, self.Z_c, self.dx_dp_c, self.p_c, self.speed_c, self.T_c, self.q_c,
         self.heat_c, self.S_c, self._floats_c) = _views(shapes, float)
        self.T[:], self.T_c[:] = self.T0[:, None], self.T0[:, None]
        self.touched, self.sliding_trial, self._flags = _views([(n, 4)] * 2, bool)
        self.touched_c, self.sliding, self._flags_c = _views([(n, 4)] * 2, bool)
        self.F, self.dF_dp = np.zeros((n, m)), np.zeros((n, m, m + 1))
        self.status, self.norm = np.zeros(n, np.int64), np.zeros(n)
        self.trial = (self.F, self.dF_dp, self.U, self.Z, self.dx_dp, self.p, self.touched,
                      self.sliding_trial, self.speed, self.T, self.q, self.heat, self.S,
                      self.status, self.norm)

    # ----------------------------------------------------------------------- state
    def revert_to_start(self):
        self._floats_c.fill(0.0)
        self.T_c[:] = self.T0[:, None]
        self._flags_c.fill(False)
        self.revert_to_last_commit()

    def prepare_step(self, dt: float) -> None:
        """The thermal factors of a step of `dt` (time; 0: the committed time, nothing
        changes), in place."""
        if not self.thermal or dt == self._dt:
            return
        if 0.0 < dt < self.fit.s_min or dt > self.fit.s_max:
            raise ElementError(
                f"{self.owner}: time step {dt:g} outside the range {self.fit.s_min:g} .. "
                f"{self.fit.s_max:g} of the heat-conduction fit (parameter 'heat_time_range')",
                element_type=self.owner, tags=self.tags)
        self._dt = dt
        if dt > 0.0:
            self.decay[:], self.gain[:] = self.fit.step_factors(dt)
        else:
            self.decay.fill(1.0)
            self.gain.fill(0.0)
        self.own[0] = 2.0 * np.sqrt(dt)

    def revert_to_last_commit(self):
        np.copyto(self._floats, self._floats_c)
        np.copyto(self.touched, self.touched_c)
        self.sliding_trial.fill(False)  # no motion in the step yet

    def commit_state(self):
        np.copyto(self._floats_c, self._floats)
        np.copyto(self._flags_c, self._flags)  # sliding: the flags of the step just committed

    # ------------------------------------------------------------------- evaluation
    def kernel_state(self) -> tuple:
        """The constants and committed state `solve` takes after (u, N, hold, rho)."""
        return (self.axes, self.constants, self.rate_free, self.pressure, self.thermal,
                self.T0, self.weights, self.decay, self.gain, self.own, self.U_c, self.Z_c,
                self.speed_c, self.T_c, self.heat_c, self.S_c, int(self.max_iter), self.tol,
                self.basin, int(self.bw_max_iter), self.bw_tol)

    def friction(self) -> np.ndarray:
        """Friction coefficients (n, 4) of the last trial: mu_v(speed) k_p(N / area) k_T(T)
        (zero where the bearing is lifted off)."""
        cs = self.constants
        mu = cs[:, :, _MU_FAST] - cs[:, :, _SPAN] * np.exp(-cs[:, :, _RATE] * self.speed)
        if self.rate_free:
            mu = cs[:, :, _MU_SLOW].copy()
        N = self.p[:, self.m:]
        mu *= np.exp(cs[:, :, _KP] * (N / cs[:, :, _AREA] - cs[:, :, _P_REF]))
        if self.thermal:
            mu *= 1.0 + cs[:, :, _KT_ON] * (KT_SCALE * (np.exp(KT_RATE * self.T) + KT_FLOOR)
                                            - 1.0)
        return np.where(N > 0.0, mu, 0.0)

    def failure(self) -> ElementError:
        """The error naming the bearings whose last local solve failed (`status`); the trial
        state is reverted."""
        bad, m = np.flatnonzero(self.status), self.m
        past = [i for i in bad[:5] if self._past_capacity(i)]
        if past:  # what happened physically, rather than the local solve's numbers
            state = "; ".join(self._past_capacity(i) for i in past)
            self.revert_to_last_commit()
            return ElementError(
                f"{self.owner}: bearing(s) pushed past their displacement capacity, where "
                "their sliding surfaces find no equilibrium (the restrainers were overrun, as "
                "after an uplift: a lifted-off bearing holds nothing and its surface 4 takes "
                f"the motion): {state}. The response from here on is not physical: the "
                "bearing would have failed", element_type=self.owner, tags=self.tags[bad])
        state = "; ".join(
            f"{self.tags[i]}: u={self.p[i, :m].tolist()}, N={self.p[i, m]:.6g}, "
            f"committed surfaces={self.U_c[i].tolist()}, residual={self.norm[i]:.3g}"
            for i in bad[:5])
        self.revert_to_last_commit()
        return ElementError(f"{self.owner}: local solve of the four sliding surfaces did not "
                            f"converge in {self.max_iter} iterations for element(s) {state}",
                            element_type=self.owner, tags=self.tags[bad])

    def _past_capacity(self, i: int) -> str:
        """For bearing `i` past its capacity (the trial displacement, or a committed surface
        displacement, beyond twice what its restrainers allow): what, in words; else ''."""
        d = self.d[i]
        capacity = float(np.sum(d[np.isfinite(d)]))
        total = float(np.linalg.norm(self.p[i, :self.m]))
        surfaces = np.linalg.norm(self.U_c[i], axis=1)
        over = [j for j in range(4) if np.isfinite(d[j]) and surfaces[j] > 2.0 * d[j]]
        if not (total > 2.0 * capacity or over):
            return ""
        text = (f"element {self.tags[i]}: displacement {total:.4g} against a capacity of "
                f"{capacity:.4g} (d1 + d2 + d3 + d4)")
        if over:
            text += " with " + ", ".join(f"surface {j + 1} at {surfaces[j]:.4g} past its "
                                         f"d{j + 1} = {d[j]:.4g}" for j in over)
        return text + f", axial compression N = {self.p[i, self.m]:.4g}"


def _views(shapes, dtype) -> list[np.ndarray]:
    """Zeroed C-ordered arrays of `shapes`, views of one block, followed by the block."""
    sizes = [int(np.prod(shape)) for shape in shapes]
    block = np.zeros(sum(sizes), dtype)
    ends = np.cumsum(sizes)
    return [block[end - size:end].reshape(shape)
            for shape, size, end in zip(shapes, sizes, ends, strict=True)] + [block]


# --------------------------------------------------------------------------- kernels
@inner(inline="always")
def _surface_forces(m, x, u, rho, N, cs, inv_R, Uc, Zc, speed_c, hold, rate_free, law,
                    bw_iter, bw_tol, U, W, Z, dZ, c, G, K, mu, speed, touched, law_out):
    """Surface forces G (4, m) of one bearing (m plan components) at unknowns x (3, m) (rho:
    the speed of a unit increment), with K (4, m, m) = d(f_i + r_i)/du_i, mu and dmu/dN at
    fixed u_i, the tilts c (4, m), the speeds and contacts, and (`thermal`) the temperatures T
    (4,) solved with the friction (base_T: T0 plus the history part, own = 2 sqrt(dt)), the
    fluxes q and the heat generated; law = (pressure, thermal, base_T, own, Tc, heat_c), law_out
    = (dmu_dN, T, q, heat) (tuples: a call of more than 30 arguments cannot be inlined). Returns
    (Bouc-Wen converged, max |R|) (inf when not finite)."""
    pressure, thermal, base_T, own, Tc, heat_c = law
    dmu_dN, T, q, heat = law_out
    for a in range(m):
        s = 0.0
        for i in range(3):
            U[i, a] = x[i, a]
            s += x[i, a]
        U[3, a] = u[a] - s
        for i in _ORDER:
            j = _BASE[i]
            c[i, a] = U[i, a] * inv_R[i] + (c[j, a] if j >= 0 else 0.0)
    ok = True
    for i in range(4):
        for a in range(m):
            W[i, a] = U[i, a] - Uc[i, a]
        # spec eq. 17, coupled, implicit
        ok &= point_step(Zc[i], W[i], cs[i, _UY], cs[i, _A], cs[i, _GAMMA], cs[i, _BETA],
                         cs[i, _ETA], bw_iter, bw_tol, Z[i], dZ[i])
    plain = rate_free and not pressure and not thermal
    for i in range(4):
        dmu0_ds = along = inv = 0.0
        kT, dmu_dP, flow, zw, g = 1.0, 0.0, 0.0, 0.0, 0.0
        active = False
        if plain:
            mu0 = cs[i, _MU_SLOW]
            dmu0_dN = 0.0
            speed[i] = 0.0
        else:
            zz = 0.0
            for a in range(m):
                zz += Z[i, a] * Z[i, a]
            inv = 1.0 / np.sqrt(zz) if zz > 0.0 else 1.0  # 1 / |Z|
            for a in range(m):
                along += W[i, a] * (Z[i, a] * inv)
            active = along > 0.0 and rho > 0.0 and not hold
            sp = rho * along if active else 0.0
            if hold:
                sp = speed_c[i]
            # the velocity factor: spec eq. 12, Kumar et al.'s k_v with mu_slow = mu_fast / 2
            decay = np.exp(-cs[i, _RATE] * sp) if sp != 0.0 else 1.0
            mu0 = cs[i, _MU_FAST] - cs[i, _SPAN] * decay
            if active:
                dmu0_ds = cs[i, _RATE] * cs[i, _SPAN] * decay
            speed[i] = sp
            dmu0_dN = 0.0
            if pressure:  # Kumar et al. (2015): k_p = 0.7^((p - p_ref) / 50 MPa), p = N / area
                kp = np.exp(cs[i, _KP] * (N / cs[i, _AREA] - cs[i, _P_REF]))
                dmu0_dN = mu0 * cs[i, _KP] / cs[i, _AREA] * kp
                mu0 *= kp
                dmu0_ds *= kp
            if thermal:
                on = cs[i, _KT_ON]
                Ti = Tc[i]
                if not hold:
                    # the flux into the centre of the steel surface, q = mu flow: mu times the
                    # friction power per area and mu, (N/area) Z.w/dt, while the contact area
                    # covered the centre at the step's start (as FPBearingPTV)
                    if active:
                        for a in range(m):
                            zw += Z[i, a] * W[i, a]
                        rr = 0.0
                        for a in range(m):
                            rr += Uc[i, a] * Uc[i, a]
                        if np.sqrt(rr) < cs[i, _COVER]:
                            flow = N * rho * zw / cs[i, _AREA]
                    # T = base_T + g mu0 flow k_T(T) (heating eq. 1 over the step), by Newton:
                    # increasing and concave in T, so it converges from any start
                    g = cs[i, _HEAT] * own
                    Ti = max(T[i], base_T[i])
                    for _it in range(60):
                        ex = np.exp(KT_RATE * Ti)
                        f = 1.0 + on * (KT_SCALE * (ex + KT_FLOOR) - 1.0)
                        dT = ((Ti - base_T[i] - g * flow * mu0 * f)
                                / (1.0 - g * flow * mu0 * on * KT_SCALE * KT_RATE * ex))
                        Ti -= dT
                        if abs(dT) <= 1e-14 * (1.0 + abs(Ti)):
                            break
                ex = np.exp(KT_RATE * Ti)
                kT = 1.0 + on * (KT_SCALE * (ex + KT_FLOOR) - 1.0)  # Kumar et al. (2015), k_T
                if not hold:
                    dkT = on * KT_SCALE * KT_RATE * ex
                    # dmu/dP, P = mu0 flow: mu0 k_T'(T) dT/dP, dT/dP = g k_T / (1 - g P k_T')
                    dmu_dP = mu0 * dkT * g * kT / (1.0 - g * flow * mu0 * dkT)
                T[i] = Ti
        mu[i] = mu0 * kT
        if thermal:
            q[i] = mu[i] * flow
            heat[i] = heat_c[i] + (N * mu[i] * zw if active else 0.0)
        dmu_dN[i] = kT * dmu0_dN + dmu_dP * (flow * dmu0_dN + mu0 * flow / N)
        Nmu = N * mu[i]
        rr = 0.0
        for a in range(m):
            G[i, a] = N * c[i, a] + Nmu * Z[i, a]
            for b in range(m):
                K[i, a, b] = Nmu * dZ[i, a, b]
            rr += U[i, a] * U[i, a]
        if active and (dmu0_ds != 0.0 or dmu_dP != 0.0):
            # df/dw = N (mu dZ + Z dmu/dw^T): dmu/dw = (k_T + dmu/dP flow) dmu0/ds ds/dw +
            # dmu/dP mu0 dflow/dw, ds/dw = rho (n + dZ^T (I - n n^T) w / |Z|),
            # dflow/dw = flow / (Z.w) (Z + dZ^T w)
            per_zw = flow / zw if flow != 0.0 else 0.0
            for b in range(m):
                t = tw = 0.0
                for e in range(m):
                    t += dZ[i, e, b] * (W[i, e] - along * Z[i, e] * inv)
                    tw += dZ[i, e, b] * W[i, e]
                ds = rho * (Z[i, b] * inv + t * inv)
                dmu = ((kT + dmu_dP * flow) * dmu0_ds * ds
                       + dmu_dP * mu0 * per_zw * (Z[i, b] + tw))
                for a in range(m):
                    K[i, a, b] += N * Z[i, a] * dmu
        r = np.sqrt(rr)
        touched[i] = r > cs[i, _D]
        if touched[i]:  # circular restrainer
            ks, ratio, inv_r = cs[i, _KS], cs[i, _D] / r, 1.0 / r
            push = ks * (r - cs[i, _D]) * inv_r
            for a in range(m):
                G[i, a] += push * U[i, a]
                for b in range(m):
                    K[i, a, b] += ks * ((1.0 - ratio if a == b else 0.0)
                                        + ratio * (U[i, a] * inv_r) * (U[i, b] * inv_r))
    norm = 0.0
    for i in range(3):
        for a in range(m):
            val = abs(G[i, a] - G[3, a])
            if not val <= norm:
                norm = val if np.isfinite(val) else np.inf
    return ok, norm


@inner(inline="always")
def _invert(m, A) -> bool:
    """A (m, m), m = 1 or 2, inverted in place (closed form); False when singular or not
    finite."""
    if m == 1:
        det = A[0, 0]
        A[0, 0] = 1.0
    else:
        a, b, c, d = A[0, 0], A[0, 1], A[1, 0], A[1, 1]
        det = a * d - b * c
        A[0, 0], A[0, 1], A[1, 0], A[1, 1] = d, -b, -c, a
    if not (det != 0.0 and np.isfinite(det)):
        return False
    inv = 1.0 / det
    for a in range(m):
        for b in range(m):
            A[a, b] *= inv
    return True


@inner(inline="always")
def _factor(axes, N, inv_R, K, A_inv, C, S_inv) -> bool:
    """The linearized surfaces in series: A_i = N/Reff_i I + K_i (A_inv: inverted), the
    compliances C_i = du_i/dF of the chain (C_i = A_i^-1 (I - N/Reff_j C_j), j its base
    surface, else A_i^-1) and S_inv = (sum C_i)^-1 (all (m, m), m = len(axes)); False when
    one is singular."""
    m = len(axes)
    for i in range(4):
        for a in range(m):
            for b in range(m):
                A_inv[i, a, b] = K[i, a, b] + (N * inv_R[i] if a == b else 0.0)
        if not _invert(m, A_inv[i]):
            return False
    for i in _ORDER:
        j = _BASE[i]
        for a in range(m):
            for b in range(m):
                s = A_inv[i, a, b]
                if j >= 0:
                    for e in range(m):
                        s -= N * inv_R[j] * A_inv[i, a, e] * C[j, e, b]
                C[i, a, b] = s
    for a in range(m):
        for b in range(m):
            S_inv[a, b] = C[0, a, b] + C[1, a, b] + C[2, a, b] + C[3, a, b]
    return _invert(m, S_inv)


@inner(inline="always")
def _series(axes, N, inv_R, A_inv, C, S_inv, B, dF, unit, w):
    """Solves the linearized surfaces (`_factor`) for the changes du_i, dF of the m x nr
    right-hand sides B (4, m, nr): A_i du_i + N/Reff_j du_j + B_i = dF (j the base surface of
    i), sum_i du_i = E (E = [I 0] when `unit`, else 0): du_i = C_i dF - H_i with H_i =
    A_i^-1 (B_i - N/Reff_j H_j), dF = S^-1 (E + sum_i H_i), except that the most compliant
    surface takes E - (the others' du), which C_i dF - H_i would give as a small difference of
    large terms. B is overwritten by du; w (m,) is scratch."""
    m, nr = len(axes), B.shape[2]
    soft, largest = 0, -1.0
    for i in range(4):
        for a in range(m):
            for b in range(m):
                if abs(C[i, a, b]) > largest:
                    soft, largest = i, abs(C[i, a, b])
    for r in range(nr):
        for i in _ORDER:
            j = _BASE[i]
            for a in range(m):
                w[a] = B[i, a, r] - (N * inv_R[j] * B[j, a, r] if j >= 0 else 0.0)
            for a in range(m):
                s = 0.0
                for e in range(m):
                    s += A_inv[i, a, e] * w[e]
                B[i, a, r] = s
        for a in range(m):
            w[a] = (B[0, a, r] + B[1, a, r] + B[2, a, r] + B[3, a, r]
                    + (1.0 if unit and r == a else 0.0))
        for a in range(m):
            s = 0.0
            for e in range(m):
                s += S_inv[a, e] * w[e]
            dF[a, r] = s
        for a in range(m):
            w[a] = 1.0 if unit and r == a else 0.0
        for i in range(4):
            if i != soft:
                for a in range(m):
                    s = -B[i, a, r]
                    for e in range(m):
                        s += C[i, a, e] * dF[e, r]
                    B[i, a, r] = s
                    w[a] -= s
        for a in range(m):
            B[soft, a, r] = w[a]


@inner
def solve(u, N, hold, rho, axes, constants, rate_free, pressure, thermal, T0, weights, decay,
          gain, own, U_c, Z_c, speed_c, T_c, heat_c, S_c, max_iter, tol, basin, bw_iter, bw_tol,
          F, dF_dp, U, Z, dx_dp, p, touched, sliding, speed, T, q, heat, S, status, norm):
    """The local solve and tangent of every bearing (see the module docstring): inputs u
    (n, m), N (n,), hold, rho (the speed of a unit increment), then
    `TripleFPSurfaces.kernel_state` (axes: (0,) or (0, 1), m = len(axes)); overwrites the trial
    arrays
    (`TripleFPSurfaces.trial`) F (n, m), dF/dp (n, m, m+1), U, Z (n, 4, m), dx/dp
    (n, 3m, m+1), p (n, m+1), touched, sliding, speed (n, 4), status (n,) (OK or
    NOT_CONVERGED) and the final max |R| (n,); returns whether every bearing converged. The
    Newton iteration starts from the trial state (U, dx/dp, p: the last solve of this step,
    or the committed state) moved by its sensitivity to the input (converged to the end
    residual, the result depends on the start by no more than that)."""
    n, m = u.shape[0], len(axes)
    npar = m + 1
    # scratch, grouped into few allocations (each costs about a third of a bearing's residual)
    W, c, G = np.empty((3, 4, m))
    x, x0, step = np.empty((3, 3, m))
    dZ, K = np.empty((2, 4, m, m))
    A_inv, C = np.empty((4, m, m)), np.empty((4, m, m))
    u_c = np.empty(m)
    mu, inv_R, dmu_dN, base_T = np.empty((4, 4))
    S_inv, dF, dp, w = np.empty((m, m)), np.empty((m, npar)), np.empty(npar), np.empty(m)
    rhs, sens = np.empty((4, m, 1)), np.empty((4, m, npar))
    converged_all = True
    for k in range(n):
        for a in range(m):
            dp[a] = u[k, a] - p[k, a]
            p[k, a] = u[k, a]
            u_c[a] = U_c[k, 0, a] + U_c[k, 1, a] + U_c[k, 2, a] + U_c[k, 3, a]
        dp[m] = N[k] - p[k, m]
        p[k, m] = N[k]
        status[k], norm[k] = OK, 0.0
        cs = constants[k]
        if thermal:  # the temperatures the surfaces reach without flux in this step
            for i in range(4):
                base_T[i] = T0[k] + cs[i, _HEAT] * history_integral(S_c[k, i], weights, decay)
        if not N[k] > 0.0:  # uplift: no horizontal force, surface 4 takes the motion
            for a in range(m):
                s = 0.0
                for i in range(3):
                    U[k, i, a] = U_c[k, i, a]
                    s += U_c[k, i, a]
                U[k, 3, a] = u[k, a] - s
                F[k, a] = 0.0
                for i in range(4):
                    Z[k, i, a] = 0.0
            dF_dp[k] = 0.0
            dx_dp[k] = 0.0
            touched[k] = False
            sliding[k] = False
            speed[k] = 0.0
            if thermal:  # no contact, no heat: the surfaces cool
                for i in range(4):
                    T[k, i] = base_T[i] if not hold else T_c[k, i]
                    q[k, i] = 0.0
                    heat[k, i] = heat_c[k, i]
                    advance_history(S_c[k, i], decay, gain, 0.0, S[k, i])
            continue
        Nk = N[k]
        for i in range(3):
            for a in range(m):
                s = U[k, i, a]
                for j in range(npar):
                    s += dx_dp[k, i * m + a, j] * dp[j]
                x[i, a] = s
        for i in range(4):
            inv_R[i] = 1.0 / cs[i, _R]
        # Newton with backtracking, written around one evaluation (inlined once): the start,
        # a Newton step (full, or halved until the residual decreases, at most 12 times)
        start, near, converged = True, False, False
        res = alpha = 0.0
        iterations = halvings = 0
        while True:
            ok, new = _surface_forces(m, x, u[k], rho, Nk, cs, inv_R, U_c[k], Z_c[k], speed_c[k],
                                      hold, rate_free,
                                      (pressure, thermal, base_T, own[0], T_c[k], heat_c[k]),
                                      bw_iter, bw_tol, U[k], W, Z[k], dZ, c, G, K, mu, speed[k],
                                      touched[k], (dmu_dN, T[k], q[k], heat[k]))
            if start:
                # a start at the end residual or the round-off of the surface forces
                # (restrainer forces: of k_stop |u_i|) is the solution, taken as it is: the
                # same input (the result of the last solve), the same result
                size = 0.0
                for i in range(4):
                    rr = 0.0
                    for a in range(m):
                        size = max(size, abs(G[i, a]))
                        rr += U[k, i, a] * U[k, i, a]
                    if touched[k, i]:
                        size = max(size, cs[i, _KS] * np.sqrt(rr))
                converged = new <= max(tol * Nk, _ROUNDOFF * size) and ok
                start = False
            elif not (new < res or near) and halvings < 12:
                halvings += 1
                alpha *= 0.5
                for i in range(3):
                    for a in range(m):
                        x[i, a] = x0[i, a] + alpha * step[i, a]
                continue
            else:
                # quadratic convergence: a full step from near the solution lands on it to
                # about round-off
                converged = ok and new <= tol * Nk
            res = new
            if converged or iterations == max_iter:
                break
            iterations += 1
            for i in range(4):
                for a in range(m):
                    rhs[i, a, 0] = G[i, a] - G[3, a]
            if _factor(axes, Nk, inv_R, K, A_inv, C, S_inv):
                _series(axes, Nk, inv_R, A_inv, C, S_inv, rhs, dF, False, w)
            else:
                rhs[:] = np.nan
            for i in range(3):
                for a in range(m):
                    x0[i, a] = x[i, a]
                    step[i, a] = rhs[i, a, 0]
                    x[i, a] = x0[i, a] + step[i, a]
            near = res <= basin * Nk  # full steps there (round-off below)
            alpha, halvings = 1.0, 0
        norm[k] = res
        if not converged:
            status[k] = NOT_CONVERGED
            converged_all = False
            continue
        # tangent: the linearized surfaces (`_series`) with the partial derivatives dG_i/dp at
        # fixed u_i (zero for u; N) and sum du_i = du
        if not _factor(axes, Nk, inv_R, K, A_inv, C, S_inv):
            status[k] = NOT_CONVERGED
            converged_all = False
            continue
        for i in range(4):
            for a in range(m):
                for b in range(m):
                    sens[i, a, b] = 0.0
                sens[i, a, m] = c[i, a] + (mu[i] + Nk * dmu_dN[i]) * Z[k, i, a]
        _series(axes, Nk, inv_R, A_inv, C, S_inv, sens, dF, True, w)
        for a in range(m):
            F[k, a] = G[3, a]
            for j in range(npar):
                dF_dp[k, a, j] = dF[a, j]
                for i in range(3):
                    dx_dp[k, i * m + a, j] = sens[i, a, j]
        if thermal:
            for i in range(4):
                advance_history(S_c[k, i], decay, gain, q[k, i], S[k, i])
        total = 0.0
        for a in range(m):
            total += (u[k, a] - u_c[a]) ** 2
        for i in range(4):  # sliding: on the yield surface, moving along Z, by > 1e-3 of u
            zz = ww = zw = 0.0
            for a in range(m):
                zz += Z[k, i, a] * Z[k, i, a]
                ww += W[i, a] * W[i, a]
                zw += W[i, a] * Z[k, i, a]
            sliding[k, i] = (np.sqrt(zz) >= 0.99 * cs[i, _BOUND] and zw > 0.0
                             and np.sqrt(ww) > 1e-3 * np.sqrt(total))
    return converged_all
