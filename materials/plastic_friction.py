"""Elastic-plastic friction by return mapping, uniaxial or on a circle (biaxial).

The alternative to Bouc-Wen for the friction part of a sliding bearing: an elastic spring of
stiffness `k_elastic` (force/length; the link's unloading stiffness, spec section 5) in series
with a rigid-plastic slider of strength q_y (force, mu N, given at every trial). With slip up
(``(n, ndim)``, length) and total deformation u::

    trial force  f_tr = k_elastic (u - up_committed)
    |f_tr| <= q_y :  f = f_tr                       (sticking)
    |f_tr| >  q_y :  f = q_y f_tr / |f_tr|,  up = u - f / k_elastic   (sliding, radial return)

The yield surface is the circle |f| = q_y (an interval for ndim = 1). The return is exact for
any step, so no local iteration is needed. As k_elastic grows the law tends to rigid-plastic
friction. A zero q_y (an unloaded bearing) gives zero force, and the slip follows u.
"""

from __future__ import annotations

import numpy as np

from fem.jit import inner, kernel


@inner
def trial_direction(u, up_c, k, nhat, dn):
    """The trial force k (u - up_c) of one point (u, up_c (m,)): writes its unit direction
    into nhat (m,) and d(nhat)/du into dn (m, m), both zero where the trial force vanishes (the
    direction does not depend on q_y); returns its size."""
    m = u.shape[0]
    ss = 0.0
    for i in range(m):
        nhat[i] = k * (u[i] - up_c[i])
        ss += nhat[i] * nhat[i]
    size = np.sqrt(ss)
    for i in range(m):
        nhat[i] = nhat[i] / size if size > 0.0 else 0.0
    scale = k / size if size > 0.0 else 0.0
    for i in range(m):
        for j in range(m):
            dn[i, j] = scale * ((1.0 if i == j else 0.0) - nhat[i] * nhat[j])
    return size


@inner
def return_map(u, up_c, k, q_yield, size, nhat, f, df_du, df_dqy, up):
    """The return of one point, given its trial force's `size` and direction `nhat`
    (`trial_direction`): writes f, df/dq_y, the slip up (m,) and df/du (m, m); returns
    whether it slides."""
    m = u.shape[0]
    sliding = size > q_yield
    ratio = q_yield * k / (size if size > 0.0 else 1.0)
    for i in range(m):
        f[i] = q_yield * nhat[i] if sliding else k * (u[i] - up_c[i])
        df_dqy[i] = nhat[i] if sliding else 0.0
        up[i] = u[i] - f[i] / k
        for j in range(m):
            eye = 1.0 if i == j else 0.0
            df_du[i, j] = ratio * (eye - nhat[i] * nhat[j]) if sliding else k * eye
    return sliding


@kernel
def group_step(u, up_c, k, q_yield):
    """`return_map` of n points (u, up_c (n, m), k, q_yield (n,)): returns f, df/du, df/dq_y,
    sliding, up."""
    n, m = u.shape
    f, df_du, df_dqy = np.empty((n, m)), np.empty((n, m, m)), np.empty((n, m))
    sliding, up = np.empty(n, np.bool_), np.empty((n, m))
    nhat, dn = np.empty(m), np.empty((m, m))
    for e in range(n):
        size = trial_direction(u[e], up_c[e], k[e], nhat, dn)
        sliding[e] = return_map(u[e], up_c[e], k[e], q_yield[e], size, nhat, f[e], df_du[e],
                                df_dqy[e], up[e])
    return f, df_du, df_dqy, sliding, up


class PlasticFriction:
    """Return-mapping friction of `n` points, with trial/committed slip.

    ``set_trial(u, q_yield)`` -> ``(f, df/du, df/dq_y, sliding)`` with shapes ``(n, ndim)``,
    ``(n, ndim, ndim)``, ``(n, ndim)`` and ``(n,)`` (bool), from the committed slip. Element
    kernels call `trial_direction` and `return_map` on the committed slip ``up_c`` and write the
    trial slip ``up`` themselves.
    """

    def __init__(self, k_elastic, ndim: int = 1):
        self.k = np.atleast_1d(np.asarray(k_elastic, float))
        if not np.all(self.k > 0):
            raise ValueError("plastic friction needs a positive elastic stiffness k_elastic")
        self.n, self.ndim = len(self.k), int(ndim)
        self.up_c = np.zeros((self.n, self.ndim))
        self.revert_to_start()

    def set_trial(self, u, q_yield):
        u = np.ascontiguousarray(np.reshape(u, (self.n, self.ndim)), dtype=float)
        q_yield = np.ascontiguousarray(np.broadcast_to(q_yield, (self.n,)), dtype=float)
        f, df_du, df_dqy, sliding, self.up = group_step(u, self.up_c, self.k, q_yield)
        return f, df_du, df_dqy, sliding

    def commit_state(self) -> None:
        np.copyto(self.up_c, self.up)

    def revert_to_last_commit(self) -> None:
        self.up = self.up_c.copy()

    def revert_to_start(self) -> None:
        self.up_c.fill(0.0)
        self.revert_to_last_commit()
