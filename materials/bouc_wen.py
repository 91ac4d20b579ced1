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
from fem.jit import inner


def backward_euler_step(z_c, du, uy, A, gamma, beta, eta, max_iter: int = 50,
                        tol: float = 1e-13):
    """One implicit step of every point at once.

    ``z_c`` and ``du`` have shape ``(n, ndim)``, the constants shape ``(n,)``. Returns
    ``(z, dz_ddu, converged)`` with shapes ``(n, ndim)``, ``(n, ndim, ndim)`` and ``(n,)``
    (converged: the root found and z, dz finite).
    """
    z_c = np.ascontiguousarray(z_c, dtype=float)
    du = np.ascontiguousarray(du, dtype=float)
    n = du.shape[0]
    uy, A, gamma, beta, eta = (np.array(np.broadcast_to(x, (n,)), float)
                               for x in (uy, A, gamma, beta, eta))
    return group_step(z_c, du, uy, A, gamma, beta, eta, int(max_iter), float(tol))


@inner(inline="always")
def point_step(z_c, du, uy, A, gamma, beta, eta, max_iter, tol, z, dz):
    """The step of one point: z_c, du (m,) in; writes Z into z (m,) and dZ/du into dz (m, m).
    Returns False when the root was not found or the result is not finite (an overflowing
    increment); nothing raises inside a kernel."""
    m = du.shape[0]
    c = 0.0
    bb = 0.0
    for j in range(m):
        b = uy * z_c[j] + A * du[j]
        z[j] = b
        bb += b * b
        bd = b * du[j]
        c += gamma * abs(bd) + beta * bd  # sum_j w_j b_j du_j
    quadratic = eta == 2.0
    if bb > 0.0:
        pb = 1.0 if quadratic else bb ** (0.5 * (eta - 2.0))  # |b|^(eta-2)
    else:
        pb = 0.0
    q = pb * c
    ok = True
    if quadratic or not q > 0.0:
        lam = 2.0 / (uy + np.sqrt(uy * uy + 4.0 * q))  # closed-form root for eta = 2
    else:  # monotone Newton from the right on the convex h(lam) = lam uy + q lam^eta - 1
        lam = min(1.0 / uy, q ** (-1.0 / eta))
        ok = False
        for _ in range(max_iter):
            h = lam * uy + q * lam**eta - 1.0
            step = h / (uy + eta * q * lam ** (eta - 1.0))
            lam -= step
            if abs(h) <= tol or abs(step) <= tol * lam:
                ok = True
                break
    # implicit differentiation of h(lam(du), du) = 0, then Z = lam b
    if quadratic:  # no pow()
        dlam = -(lam * lam) / (uy + 2.0 * q * lam)
        extra = 0.0
    else:
        dlam = -(lam**eta) / (uy + eta * q * lam ** (eta - 1.0))
        extra = (eta - 2.0) * pb * c * A / bb if bb > 0.0 else 0.0
    total = 0.0
    for j in range(m):
        b = z[j]
        bd = b * du[j]
        wj = beta + (gamma if bd > 0.0 else (-gamma if bd < 0.0 else 0.0))
        dq_j = pb * wj * (A * du[j] + b) + extra * b
        for i in range(m):
            dz[i, j] = (lam * A if i == j else 0.0) + z[i] * dlam * dq_j  # z[i] = b_i here
    for j in range(m):
        z[j] *= lam
        total += z[j]
        for i in range(m):
            total += dz[i, j]
    return ok and np.isfinite(total)


@inner
def group_step(z_c, du, uy, A, gamma, beta, eta, max_iter, tol):
    """`point_step` of n points: ``(n, m)`` in; returns z (n, m), dz (n, m, m), ok (n,)."""
    n, m = du.shape
    z = np.empty((n, m))
    dz = np.empty((n, m, m))
    ok = np.empty(n, np.bool_)
    for k in range(n):
        ok[k] = point_step(z_c[k], du[k], uy[k], A[k], gamma[k], beta[k], eta[k], max_iter,
                           tol, z[k], dz[k])
    return z, dz, ok


class BoucWen:
    """Bouc-Wen variables of `n` points with trial/committed state (see the module docstring).

    Parameters (arrays ``(n,)`` or scalars): `uy` yield displacement (length), `A`, `gamma`,
    `beta`, `eta` (dimensionless; require gamma >= |beta| and eta >= 1), `ndim` (1 uniaxial,
    2 coupled biaxial). `tags` and `owner` name the points in error messages.

    ``set_trial(u, reset=None)`` takes the total deformation ``(n, ndim)`` and returns
    ``(Z, dZ/du)``, computed from the committed state; points where the boolean mask `reset`
    is true get Z = 0 and dZ/du = 0 (used by elements while they carry no load). Element
    kernels instead call `point_step` on the committed ``u_c``, ``z_c`` and write the trial
    ``u``, ``z`` (arrays ``(n, ndim)``) in place.
    """

    def __init__(self, uy, A=1.0, gamma=0.9, beta=0.1, eta=2.0, ndim: int = 1, tags=None,
                 owner: str = "bouc_wen", max_iter: int = 50, tol: float = 1e-13):
        self.uy = np.array(np.atleast_1d(uy), dtype=float)
        n = len(self.uy)
        self.A, self.gamma, self.beta, self.eta = (np.array(np.broadcast_to(x, (n,)), float)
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
        self.revert_to_start()

    def set_trial(self, u, reset=None):
        u = np.asarray(u, float).reshape(self.n, self.ndim)
        du = u - self.u_c
        z, dz, ok = group_step(self.z_c, du, self.uy, self.A, self.gamma, self.beta, self.eta,
                               self.max_iter, self.tol)
        if not ok.all():
            raise self.step_failure(ok, du)
        if reset is not None and np.any(reset):
            z[reset] = 0.0
            dz[reset] = 0.0
        self.u, self.z = u, z
        return z, dz

    def step_failure(self, ok, du) -> ElementError:
        """The error of a step that failed where `ok` (n,) is false, du (n, ndim) its increment.
        (A diverging global iteration can send du to ~1e200: a failed step of these points, an
        ElementError the driver handles, not floating-point warnings.)"""
        bad = np.flatnonzero(~ok)[:5]
        state = "; ".join(f"{self.tags[i]}: Zc={self.z_c[i].tolist()}, du={du[i].tolist()}"
                          for i in bad)
        return ElementError(f"{self.owner}: Bouc-Wen step did not converge in {self.max_iter} "
                            f"iterations (or overflowed) for element(s) {state}",
                            element_type=self.owner, tags=self.tags[~ok])

    def commit_state(self) -> None:
        np.copyto(self.u_c, self.u)
        np.copyto(self.z_c, self.z)

    def revert_to_last_commit(self) -> None:
        self.u, self.z = self.u_c.copy(), self.z_c.copy()

    def revert_to_start(self) -> None:
        self.u_c.fill(0.0)
        self.z_c.fill(0.0)
        self.revert_to_last_commit()
