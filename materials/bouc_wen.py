"""Bouc-Wen hysteretic variable, uniaxial (spec eq. 17) and coupled biaxial (Park-Wen).

The dimensionless variable Z (``ndim`` = 1 or 2 components) evolves with the deformation u
(length)::

    uy dZ = A du - |Z|^(eta-2) Z [gamma sum_j |Z_j du_j| + beta Z.du]

For ndim = 1 this is spec eq. 17, uy dZ = [A - |Z|^eta (gamma sign(du Z) + beta)] du. For
ndim = 2 and eta = 2 it is the coupled form of Park, Wen and Ang (1986) used by 3D-BASIS and by
SAP2000's friction isolator, in which Z moves on and inside the unit circle rather than a square;
for eta != 2 the factor |Z|^(eta-2) generalizes it so that ndim = 1 reduces to eq. 17.

Each step is integrated by backward Euler over the increment du = u - u_committed::

    uy (Z - Zc) = A du - |Z|^(eta-2) Z s(Z),   s(Z) = gamma sum_j |Z_j du_j| + beta Z.du

Since s >= 0 when gamma >= |beta|, every solution is parallel to b = uy Zc + A du: Z = lam b with
lam > 0, and the vector equation reduces to one scalar equation (derived here)

    h(lam) = lam uy + q lam^eta - 1 = 0,   q = |b|^(eta-2) (gamma sum_j |b_j du_j| + beta b.du)

h is increasing and convex on lam > 0, so its root is unique: closed form for eta = 2, and
otherwise Newton from lam0 = min(1/uy, q^(-1/eta)) (a point right of the root), which
converges monotonically for any step size. The consistent tangent dZ/du of the converged step
follows by implicit differentiation. With A <= gamma + beta and |Zc| <= 1 the solution obeys
|Z| <= 1, for any increment (the discrete counterpart of the continuous bound).
"""

from __future__ import annotations

import numpy as np

from fem.errors import ElementError


def backward_euler_step(z_c, du, uy, A, gamma, beta, eta, max_iter: int = 50,
                        tol: float = 1e-13):
    """One implicit step of every point at once.

    ``z_c`` and ``du`` have shape ``(n, ndim)``, the constants shape ``(n,)``. Returns
    ``(z, dz_ddu, converged)`` with shapes ``(n, ndim)``, ``(n, ndim, ndim)`` and ``(n,)``.
    """
    z_c, du = np.asarray(z_c, float), np.asarray(du, float)
    n = du.shape[0]
    uy, A, gamma, beta, eta = (np.broadcast_to(np.asarray(x, float), (n,))
                               for x in (uy, A, gamma, beta, eta))
    return _step(z_c, du, uy, A, gamma, beta, eta, max_iter, tol)


def _step(z_c, du, uy, A, gamma, beta, eta, max_iter, tol):
    """`backward_euler_step` for float arrays of the right shapes (no conversions: this is
    called in every Newton iteration)."""
    n, m = du.shape
    b = uy[:, None] * z_c + A[:, None] * du
    bn = np.linalg.norm(b, axis=1)
    w = gamma[:, None] * np.sign(b * du) + beta[:, None]  # gamma sign(b_j du_j) + beta
    c = np.einsum("nj,nj,nj->n", w, b, du)
    safe_bn = np.where(bn > 0, bn, 1.0)
    pb = np.where(bn > 0, safe_bn ** (eta - 2), 0.0)  # |b|^(eta-2)
    q = pb * c

    lam = 2.0 / (uy + np.sqrt(uy * uy + 4.0 * q))  # root for eta = 2
    converged = np.ones(n, bool)
    general = np.flatnonzero((eta != 2.0) & (q > 0))
    if len(general):
        lam[general], converged[general] = _newton(uy[general], q[general], eta[general],
                                                   max_iter, tol)

    z = lam[:, None] * b
    # implicit differentiation of h(lam(du), du) = 0, then Z = lam b
    dq = (pb[:, None] * w * (A[:, None] * du + b)
          + ((eta - 2.0) * pb * c * A / safe_bn**2)[:, None] * b)
    dh_dlam = uy + eta * q * lam ** (eta - 1.0)
    dlam = -(lam**eta / dh_dlam)[:, None] * dq
    dz = (lam * A)[:, None, None] * np.eye(m) + b[:, :, None] * dlam[:, None, :]
    return z, dz, converged


def _step_eta2(z_c, du, uy, A, gamma, beta, eye):
    """`_step` for eta = 2 everywhere, constants as columns ``(n, 1)``: the closed-form root
    with the exponents folded away (|b|^0 = 1, lam^1, lam^2), a third of the numpy calls."""
    b = uy * z_c + A * du
    w = gamma * np.sign(b * du) + beta  # gamma sign(b_j du_j) + beta
    wb = w * b
    c = (wb * du).sum(axis=1, keepdims=True)
    pb = ((b * b).sum(axis=1, keepdims=True) > 0.0).astype(float)  # |b|^(eta-2), 0 at b = 0
    q = pb * c
    lam = 2.0 / (uy + np.sqrt(uy * uy + 4.0 * q))
    z = lam * b
    dlam = (-(lam * lam) / (uy + 2.0 * q * lam)) * (pb * w * (A * du + b))
    dz = (lam * A)[:, :, None] * eye + b[:, :, None] * dlam[:, None, :]
    return z, dz


def _newton(uy, q, eta, max_iter, tol):
    """Root of lam uy + q lam^eta = 1 from the right (monotone Newton on a convex function)."""
    lam = np.minimum(1.0 / uy, q ** (-1.0 / eta))
    active = np.ones(len(lam), bool)
    for _ in range(max_iter):
        la, qa, ea, ua = lam[active], q[active], eta[active], uy[active]
        h = la * ua + qa * la**ea - 1.0
        step = h / (ua + ea * qa * la ** (ea - 1.0))
        lam[active] = la - step
        done = (np.abs(h) <= tol) | (np.abs(step) <= tol * la)
        idx = np.flatnonzero(active)
        active[idx[done]] = False
        if not active.any():
            break
    return lam, ~active


class BoucWen:
    """Bouc-Wen variables of `n` points with trial/committed state (see the module docstring).

    Parameters (arrays ``(n,)`` or scalars): `uy` yield displacement (length), `A`, `gamma`,
    `beta`, `eta` (dimensionless; require gamma >= |beta| and eta >= 1), `ndim` (1 uniaxial,
    2 coupled biaxial). `tags` and `owner` name the points in error messages.

    ``set_trial(u, reset=None)`` takes the total deformation ``(n, ndim)`` and returns
    ``(Z, dZ/du)``, computed from the committed state; points where the boolean mask `reset`
    is true get Z = 0 and dZ/du = 0 (used by elements while they carry no load).
    """

    def __init__(self, uy, A=1.0, gamma=0.9, beta=0.1, eta=2.0, ndim: int = 1, tags=None,
                 owner: str = "bouc_wen", max_iter: int = 50, tol: float = 1e-13):
        self.uy = np.atleast_1d(np.asarray(uy, float))
        n = len(self.uy)
        self.A, self.gamma, self.beta, self.eta = (np.broadcast_to(np.asarray(x, float), (n,))
                                                   for x in (A, gamma, beta, eta))
        if not (np.all(self.uy > 0) and np.all(self.A > 0) and np.all(self.eta >= 1)
                and np.all(self.gamma >= np.abs(self.beta))):
            raise ValueError(f"{owner}: Bouc-Wen needs uy > 0, A > 0, eta >= 1 and "
                             "gamma >= |beta|")
        self.n, self.ndim = n, int(ndim)
        self.tags = np.arange(n) if tags is None else np.asarray(tags)
        self.owner, self.max_iter, self.tol = owner, int(max_iter), float(tol)
        self.u_c = np.zeros((n, self.ndim))
        self.z_c = np.zeros((n, self.ndim))
        # eta = 2 everywhere (the paper's): the closed-form step on (n, 1) columns
        self._eta2 = bool(np.all(self.eta == 2.0))
        self._columns = tuple(x[:, None].copy() for x in (self.uy, self.A, self.gamma,
                                                           self.beta))
        self._eye = np.eye(self.ndim)
        self.revert_to_start()

    def set_trial(self, u, reset=None):
        u = np.asarray(u, float).reshape(self.n, self.ndim)
        du = u - self.u_c
        # a diverging global iteration can send du to ~1e200: report it as a failed step of
        # these points (an ElementError the driver handles), not as floating-point warnings
        with np.errstate(over="ignore", invalid="ignore"):
            if self._eta2:
                z, dz = _step_eta2(self.z_c, du, *self._columns, self._eye)
                converged = None  # closed form
            else:
                z, dz, converged = _step(self.z_c, du, self.uy, self.A, self.gamma, self.beta,
                                         self.eta, self.max_iter, self.tol)
            suspect = converged is not None or not np.isfinite(z.sum() + dz.sum())
        if suspect:  # per point, only when the one-number test above cannot clear them all
            ok = np.isfinite(z).all(axis=1) & np.isfinite(dz).all(axis=(1, 2))
            if converged is not None:
                ok &= converged
            if not ok.all():
                bad = np.flatnonzero(~ok)[:5]
                state = "; ".join(f"{self.tags[i]}: Zc={self.z_c[i].tolist()}, "
                                  f"du={du[i].tolist()}" for i in bad)
                raise ElementError(f"{self.owner}: Bouc-Wen step did not converge in "
                                   f"{self.max_iter} iterations (or overflowed) for element(s) "
                                   f"{state}", element_type=self.owner, tags=self.tags[~ok])
        if reset is not None and np.any(reset):
            z[reset] = 0.0
            dz[reset] = 0.0
        self.u, self.z = u, z
        return z, dz

    def commit_state(self) -> None:
        np.copyto(self.u_c, self.u)
        np.copyto(self.z_c, self.z)

    def revert_to_last_commit(self) -> None:
        self.u, self.z = self.u_c.copy(), self.z_c.copy()

    def revert_to_start(self) -> None:
        self.u_c.fill(0.0)
        self.z_c.fill(0.0)
        self.revert_to_last_commit()
