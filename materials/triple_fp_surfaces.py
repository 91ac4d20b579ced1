"""The four sliding surfaces of triple FP bearings, solved for the bearing's total plan motion.

Horizontal behaviour of `n` triple FP bearings (spec sections 1-2), vectorized. Surface i
(1 bottom concave plate .. 4 top concave plate) has effective radius Reff_i, friction mu_i
(spec eq. 12, its own rate) and capacity d_i. Its plan displacement u_i (``ndim`` = 1 or 2
components; 1: slide plate on the bottom plate, 2: inner slider on the bottom slide plate,
3: top slide plate on the slider, 4: top plate on the top slide plate) add up to the bearing's
total u = u1 + u2 + u3 + u4. Every surface carries the same horizontal force F (the slide
plates and slider are massless)::

    F = N c_i + f_i + r_i                                                       (i = 1..4)
    c_1 = u1/Reff1,  c_2 = u1/Reff1 + u2/Reff2,  c_3 = u3/Reff3 + u4/Reff4,  c_4 = u4/Reff4

N c_i is the horizontal component of the normal force: the inner recesses 2 and 3 tilt with the
slide plate they belong to (a slide plate moving u1 on surface 1 tilts by u1/Reff1), which is why
surface 2 stops when surface 1 starts ("start-stop-start", spec section 1) and why the loading
curve is the paper's Table 1 (each regime checked in the tests). f_i = mu_i(s_i) N Z_i is the
friction, Z_i the coupled Bouc-Wen variable of u_i (`fem.materials.bouc_wen`, implicit exact
step from the committed state, uy small: the rigid-plastic limit), r_i the circular restrainer,
k_stop (|u_i| - d_i) u_i/|u_i| beyond d_i (d_i = inf: none).

Sliding speed of surface i, s_i = rho max(0, (u_i - u_i,c) . n_i), n_i = Z_i/|Z_i|: the surface
increment along its friction direction times rho = (du . v)/|du|^2 (du = u - u_c, v the given
total velocity; rho = 0 when du . v <= 0), so that for the backward-Euler velocity v = du/dt the
surface speed is its increment over dt. As in the FP link, motion against the friction direction
(the elastic transition after a reversal) has zero speed, which avoids negative damping. When
the state is evaluated at the committed time (`set_trial(..., hold=True)`: a step of size 0)
the committed speeds are kept, so that the committed force is returned.

The unknowns x = (u1, u2, u3) (u4 = u - u1 - u2 - u3) solve the 3 ndim equations
G_i - G_4 = 0 by a vectorized Newton iteration with backtracking, started from the committed
state moved by its sensitivity to u and N and ended by a full step from within a residual of
1e-8 N (quadratic convergence: the result is the solution to round-off); F = G_4. The tangents
dF/du, dF/dv, dF/dN follow from the implicit function theorem: dx/dp = -(dR/dx)^-1 dR/dp,
p = (u, v, N).
"""

from __future__ import annotations

import numpy as np
from fem.materials.bouc_wen import group_step as bouc_wen_step
from fem.materials.friction import VelocityDependent

from fem.errors import ElementError

# pendulum coupling c = P U (rows: surfaces, columns: u1..u4), multiplied by 1/Reff_j
_TILT = np.array([[1, 0, 0, 0], [1, 1, 0, 0], [0, 0, 1, 1], [0, 0, 0, 1]], float)


class TripleFPSurfaces:
    """Internal state of `n` triple FP bearings with trial/committed state.

    Arrays ``(n, 4)``: `R_eff` (length), `mu_slow`, `mu_fast`, `rate` (time/length), `d`
    (length; inf for no restrainer), `uy` (Bouc-Wen yield displacement, length); ``(n,)``:
    `k_stop` (force/length), Bouc-Wen `A`, `gamma`, `beta`, `eta`. `tags` and `owner` name the
    bearings in error messages.

    ``set_trial(u, v, N, hold)`` with u, v ``(n, ndim)`` (total plan displacement and velocity),
    N ``(n,)`` (axial compression, force) and `hold` (True at the committed time: keep the
    committed sliding speeds) returns F ``(n, ndim)`` and sets `dF_du`, `dF_dv`
    ``(n, ndim, ndim)``, `dF_dN` ``(n, ndim)``. Where N <= 0 (uplift) F = 0, the surfaces keep
    their committed displacements except surface 4, which takes the rest, and Z = 0.
    """

    max_iter = 60
    tol = 1e-15  # residual (relative to N) at which a start is taken as the solution
    basin = 1e-8  # a full Newton step from a residual below this (relative to N) ends the solve

    def __init__(self, R_eff, mu_slow, mu_fast, rate, d, k_stop, uy, A, gamma, beta, eta,
                 ndim=2, tags=None, owner="triple_fp"):
        self.R = np.asarray(R_eff, float)
        self.n, self.m = self.R.shape[0], int(ndim)
        self.friction = VelocityDependent(mu_slow, mu_fast, rate)
        self.rate_free = self.friction.constant
        self.d = np.asarray(d, float)
        self.k_stop = np.asarray(k_stop, float)
        self.bw = [np.broadcast_to(np.asarray(uy, float), (self.n, 4)).ravel()]
        self.bw += [np.repeat(np.broadcast_to(np.asarray(x, float), (self.n,)), 4)
                    for x in (A, gamma, beta, eta)]
        self.bw_max_iter = 50
        self.eye = np.eye(self.m)
        self.eye4 = np.eye(4)[None, :, None, :, None]  # block diagonal of dG/dU
        self.tags = np.arange(self.n) if tags is None else np.asarray(tags)
        self.owner = owner
        self.revert_to_start()

    # ----------------------------------------------------------------------- state
    def revert_to_start(self):
        n, m = self.n, self.m
        self.U_c = np.zeros((n, 4, m))
        self.Z_c = np.zeros((n, 4, m))
        self.u_c = np.zeros((n, m))
        self.sliding = np.zeros((n, 4), bool)
        self.speed_c = np.zeros((n, 4))
        self.dx_dp_c = np.zeros((n, 3 * m, 2 * m + 1))
        self.p_c = np.zeros((n, 2 * m + 1))
        self.revert_to_last_commit()

    def revert_to_last_commit(self):
        self.U, self.Z = self.U_c.copy(), self.Z_c.copy()
        self.dx_dp, self.p = self.dx_dp_c.copy(), self.p_c.copy()
        self.speed = self.speed_c.copy()
        self.touched = np.linalg.norm(self.U, axis=2) > self.d

    def commit_state(self):
        self.sliding = self._sliding()  # of the step just committed, for the responses
        self.U_c, self.Z_c = self.U.copy(), self.Z.copy()
        self.u_c = self.U.sum(axis=1)
        self.dx_dp_c, self.p_c = self.dx_dp.copy(), self.p.copy()
        self.speed_c = self.speed.copy()

    # ------------------------------------------------------------------- evaluation
    def _batch(self, idx, N, hold):
        """Constants of the local solve of bearings `idx` at axial forces N (fixed during it)."""
        m = self.m
        sel = (idx[:, None] * 4 + np.arange(4)).ravel()
        tilt = _TILT[None] / self.R[idx][:, None, :]  # c = tilt @ U
        eye = np.eye(m)
        return _Batch(idx=idx, N=N, tilt=tilt, d=self.d[idx], ks=self.k_stop[idx][:, None],
                      mu_slow=self.friction.mu_slow[idx], mu_fast=self.friction.mu_fast[idx],
                      rate=self.friction.rate[idx], bw=[b[sel] for b in self.bw],
                      span=self.friction.mu_fast[idx] - self.friction.mu_slow[idx],
                      U_c=self.U_c[idx], Z_c=self.Z_c[idx].reshape(-1, m),
                      hold=hold, speed_c=self.speed_c[idx],
                      dG0=(N[:, None, None] * tilt)[:, :, None, :, None]
                      * eye[None, None, :, None, :])

    def _evaluate(self, b, x, u, rho):
        """Surface forces G ``(k, 4, m)`` of the bearings of batch `b` at unknowns x
        ``(k, 3, m)``, and the partial derivatives the Newton step and the tangent need."""
        m, N = self.m, b.N
        U = np.concatenate([x, (u - x.sum(axis=1))[:, None]], axis=1)
        w = U - b.U_c
        k = len(x)
        # spec eq. 17, coupled, implicit
        Z, dZ, ok = bouc_wen_step(b.Z_c, w.reshape(-1, m), *b.bw, self.bw_max_iter, 1e-13)
        ok = ok.reshape(k, 4).all(axis=1)
        Z, dZ = Z.reshape(k, 4, m), dZ.reshape(k, 4, m, m)
        tilt = b.tilt @ U
        if self.rate_free:
            mu, dmu = b.mu_slow, None
        else:
            size = np.sqrt((Z * Z).sum(axis=2))
            safe = np.where(size > 0, size, 1.0)
            nz = Z / safe[:, :, None]
            along = (w * nz).sum(axis=2)
            active = (along > 0) & (rho > 0)[:, None]
            speed = np.where(active, rho[:, None] * along, 0.0)
            if b.hold:
                speed, active = b.speed_c, np.zeros_like(active)
            decay = np.exp(-b.rate * speed)
            mu = b.mu_fast - b.span * decay  # spec eq. 12
            dmu = np.where(active, b.rate * b.span * decay, 0.0)
        G = N[:, None, None] * tilt + (mu * N[:, None])[:, :, None] * Z
        r_norm = np.sqrt((U * U).sum(axis=2))
        touched = r_norm > b.d
        any_touched = touched.any()
        if any_touched:
            r_safe = np.where(r_norm > 0, r_norm, 1.0)
            pen = np.where(touched, r_norm - b.d, 0.0)
            G += (b.ks * pen / r_safe)[:, :, None] * U  # circular restrainers
        out = dict(G=G, R=G[:, :3] - G[:, 3:4], U=U, Z=Z, ok=ok, touched=touched,
                   speed=np.zeros((k, 4)) if self.rate_free else speed)
        K = (N[:, None] * mu)[:, :, None, None] * dZ
        if dmu is not None:
            # df/dw = N (mu dZ + Z ds/dw^T dmu), ds/dw = rho (n + dZ^T (I - n n^T) w / |Z|)
            proj_w = w - along[:, :, None] * nz
            ds_dw = rho[:, None, None] * (nz + (dZ * proj_w[..., None]).sum(axis=2)
                                          / safe[:, :, None])
            K += ((N[:, None] * dmu)[:, :, None, None] * Z[:, :, :, None]) * ds_dw[:, :, None, :]
            out["df_drho"] = (N[:, None] * dmu * np.maximum(along, 0.0))[:, :, None] * Z
        else:
            out["df_drho"] = np.zeros((k, 4, m))
        if any_touched:
            ratio = np.where(touched, b.d / r_safe, 0.0)
            nr = U / r_safe[:, :, None]
            K += (b.ks[:, :, None, None]
                  * (np.where(touched, 1 - ratio, 0.0)[:, :, None, None] * self.eye
                     + ratio[:, :, None, None] * nr[:, :, :, None] * nr[:, :, None, :]))
        # dG/dU (k, 4, m, 4, m): tilt coupling plus the diagonal blocks K
        dG = b.dG0 + K[:, :, :, None, :] * self.eye4
        out.update(dG=dG, mu=mu.copy() if dmu is None else mu, tilt=tilt)
        return out

    @staticmethod
    def _residual_jacobian(dG):
        """dR/dx (k, 3m, 3m) from dG/dU, R_i = G_i - G_4, x = (u1, u2, u3), u4 = u - sum x."""
        dGx = dG[:, :, :, :3, :] - dG[:, :, :, 3:4, :]
        dRx = dGx[:, :3] - dGx[:, 3:4]
        k, _, m, _, _ = dRx.shape
        return dRx.reshape(k, 3 * m, 3 * m), dGx

    def set_trial(self, u, v, N, hold=False):
        n, m = self.n, self.m
        u, v, N = np.asarray(u, float), np.asarray(v, float), np.asarray(N, float)
        F = np.zeros((n, m))
        self.dF_du = np.zeros((n, m, m))
        self.dF_dv = np.zeros((n, m, m))
        self.dF_dN = np.zeros((n, m))
        U = self.U_c.copy()
        U[:, 3] = u - U[:, :3].sum(axis=1)
        Z = np.zeros((n, 4, m))
        dx_dp = np.zeros((n, 3 * m, 2 * m + 1))
        p = np.concatenate([u, v, N[:, None]], axis=1)  # the inputs, (u, v, N)
        touched = np.zeros((n, 4), bool)
        speed = np.zeros((n, 4))
        idx = np.flatnonzero(N > 0)
        if len(idx):
            uk, vk, Nk = u[idx], v[idx], N[idx]
            du = uk - self.u_c[idx]
            dd = (du * du).sum(axis=1)
            dv = (du * vk).sum(axis=1)
            big = (dd > 1e-30 * (1.0 + (uk * uk).sum(axis=1))) & (dv > 0) & ~hold
            dd_safe = np.where(big, dd, 1.0)
            rho = np.where(big, dv / dd_safe, 0.0)
            drho_dv = np.where(big[:, None], du / dd_safe[:, None], 0.0)
            drho_du = np.where(big[:, None], vk / dd_safe[:, None]
                               - (2 * dv / dd_safe**2)[:, None] * du, 0.0)
            # start: the committed state moved by its sensitivity to u and N (not the last
            # trial: the trial state is a function of the committed state and the input alone;
            # not v, which then enters only through rho)
            dp = p[idx] - self.p_c[idx]
            dp[:, m:2 * m] = 0.0
            x = self.U_c[idx, :3] + (self.dx_dp_c[idx] @ dp[:, :, None]).reshape(-1, 3, m)
            ev, x = self._solve(self._batch(idx, Nk, hold), x, uk, rho)
            dRx, dGx = self._residual_jacobian(ev["dG"])
            # dG/dp, p = (u, v, N): u enters through u4 and rho, v through rho
            dGp = np.concatenate([
                ev["dG"][:, :, :, 3, :] + ev["df_drho"][:, :, :, None] * drho_du[:, None, None],
                ev["df_drho"][:, :, :, None] * drho_dv[:, None, None],
                (ev["tilt"] + ev["mu"][:, :, None] * ev["Z"])[..., None]], axis=3)
            dRp = (dGp[:, :3] - dGp[:, 3:4]).reshape(len(idx), 3 * m, 2 * m + 1)
            dx_dp[idx] = sens = -np.linalg.solve(dRx, dRp)
            dF_dp = dGx[:, 3].reshape(len(idx), m, 3 * m) @ sens + dGp[:, 3]
            F[idx] = ev["G"][:, 3]
            self.dF_du[idx] = dF_dp[:, :, :m]
            self.dF_dv[idx] = dF_dp[:, :, m:2 * m]
            self.dF_dN[idx] = dF_dp[:, :, 2 * m]
            U[idx], Z[idx], touched[idx] = ev["U"], ev["Z"], ev["touched"]
            speed[idx] = ev["speed"]
        self.U, self.Z, self.dx_dp, self.p, self.touched, self.F = U, Z, dx_dp, p, touched, F
        self.speed = speed
        return F

    def _sliding(self) -> np.ndarray:
        """(n, 4): surface i slides in the trial step - its friction on the yield surface
        (|Z| >= 0.99 of its bound), moving along Z, by more than 1e-3 of the total motion."""
        w = self.U - self.U_c
        total = np.linalg.norm(self.U.sum(axis=1) - self.u_c, axis=1)
        bound = (self.bw[1] / (self.bw[2] + self.bw[3])) ** (1 / self.bw[4])
        return ((np.linalg.norm(self.Z, axis=2) >= 0.99 * bound.reshape(self.n, 4))
                & (np.einsum("nim,nim->ni", w, self.Z) > 0)
                & (np.linalg.norm(w, axis=2) > 1e-3 * total[:, None]))

    def _solve(self, b, x, u, rho):
        """Newton with backtracking on R(x) = G_1..3 - G_4 for batch `b`; returns the
        evaluation at the solution (with Jacobians) and x. Raises ElementError if a bearing does
        not converge."""
        m, N = self.m, b.N
        tol = self.tol * N

        def residual(e):
            return np.abs(e["R"]).max(axis=(1, 2))

        ev = self._evaluate(b, x, u, rho)
        norm = residual(ev)
        todo = np.flatnonzero(~(norm <= tol) | ~ev["ok"])
        for _ in range(self.max_iter):
            if not len(todo):
                break
            full = len(todo) == len(x)
            bt = b if full else b.subset(todo)
            dRx, _ = self._residual_jacobian(ev["dG"] if full else ev["dG"][todo])
            R = (ev["R"] if full else ev["R"][todo]).reshape(len(todo), 3 * m)
            with np.errstate(over="ignore", invalid="ignore"):
                step = -np.linalg.solve(dRx, R[:, :, None]).reshape(len(todo), 3, m)
            x0 = x[todo]
            trial = x0 + step
            ev_t = self._evaluate(bt, trial, u[todo], rho[todo])
            new = residual(ev_t)
            near = norm[todo] <= self.basin * N[todo]  # full steps there (round-off below)
            alpha = np.ones(len(todo))
            for _ in range(12):  # backtracking: halve the step until the residual decreases
                worse = np.flatnonzero(~(new < norm[todo]) & ~near)
                if not len(worse):
                    break
                alpha[worse] *= 0.5
                trial[worse] = x0[worse] + alpha[worse, None, None] * step[worse]
                w = todo[worse]
                ev_w = self._evaluate(bt.subset(worse), trial[worse], u[w], rho[w])
                for key, val in ev_w.items():
                    ev_t[key][worse] = val
                new[worse] = residual(ev_w)
            x[todo] = trial
            if len(todo) == len(x):
                ev = ev_t
            else:
                for key, val in ev_t.items():
                    ev[key][todo] = val
            # quadratic convergence: a full step from near the solution lands on it to round-off
            done = (new <= tol[todo]) | (near & (new <= np.maximum(1e-3 * norm[todo],
                                                                   1e-11 * N[todo])))
            norm[todo] = new
            todo = todo[~(done & ev_t["ok"])]
        if len(todo):
            bad = todo[:5]
            state = "; ".join(
                f"{self.tags[b.idx[i]]}: u={u[i].tolist()}, N={N[i]:.6g}, "
                f"committed surfaces={self.U_c[b.idx[i]].tolist()}, residual={norm[i]:.3g}"
                for i in bad)
            raise ElementError(f"{self.owner}: local solve of the four sliding surfaces did not "
                               f"converge in {self.max_iter} iterations for element(s) {state}",
                               element_type=self.owner, tags=self.tags[b.idx[todo]])
        return ev, x


class _Batch:
    """Per-bearing constants of one local solve (arrays with the bearings first)."""

    def __init__(self, **arrays):
        self.__dict__.update(arrays)

    def subset(self, rows):
        rows4 = (rows[:, None] * 4 + np.arange(4)).ravel()
        out = {key: val if key == "hold" else val[rows] for key, val in self.__dict__.items()
               if key not in ("bw", "Z_c")}
        return _Batch(bw=[b[rows4] for b in self.bw], Z_c=self.Z_c[rows4],
                      **out)
