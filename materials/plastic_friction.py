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


class PlasticFriction:
    """Return-mapping friction of `n` points, with trial/committed slip.

    ``set_trial(u, q_yield)`` -> ``(f, df/du, df/dq_y, sliding)`` with shapes ``(n, ndim)``,
    ``(n, ndim, ndim)``, ``(n, ndim)`` and ``(n,)`` (bool), from the committed slip.
    """

    def __init__(self, k_elastic, ndim: int = 1):
        self.k = np.atleast_1d(np.asarray(k_elastic, float))
        if not np.all(self.k > 0):
            raise ValueError("plastic friction needs a positive elastic stiffness k_elastic")
        self.n, self.ndim = len(self.k), int(ndim)
        self.up_c = np.zeros((self.n, self.ndim))
        self.revert_to_start()

    def direction(self, u) -> tuple[np.ndarray, np.ndarray]:
        """Unit direction of the trial force (independent of q_y) and its derivative d/du,
        shapes ``(n, ndim)`` and ``(n, ndim, ndim)``; zero where the trial force vanishes."""
        u = np.asarray(u, float).reshape(self.n, self.ndim)
        f_tr = self.k[:, None] * (u - self.up_c)
        size = np.linalg.norm(f_tr, axis=1)
        safe = np.where(size > 0, size, 1.0)
        nhat = np.where((size > 0)[:, None], f_tr / safe[:, None], 0.0)
        proj = np.eye(self.ndim) - nhat[:, :, None] * nhat[:, None, :]
        dn = np.where((size > 0)[:, None, None], (self.k / safe)[:, None, None] * proj, 0.0)
        return nhat, dn

    def set_trial(self, u, q_yield):
        u = np.asarray(u, float).reshape(self.n, self.ndim)
        q_yield = np.asarray(q_yield, float)
        k = self.k[:, None]
        f_tr = k * (u - self.up_c)
        size = np.linalg.norm(f_tr, axis=1)
        sliding = size > q_yield
        nhat = f_tr / np.where(size > 0, size, 1.0)[:, None]
        f = np.where(sliding[:, None], q_yield[:, None] * nhat, f_tr)
        eye = np.eye(self.ndim)
        ratio = q_yield * self.k / np.where(size > 0, size, 1.0)
        df_du = np.where(sliding[:, None, None],
                         ratio[:, None, None] * (eye - nhat[:, :, None] * nhat[:, None, :]),
                         self.k[:, None, None] * eye)
        df_dqy = np.where(sliding[:, None], nhat, 0.0)
        self.up = u - f / k
        return f, df_du, df_dqy, sliding

    def commit_state(self) -> None:
        np.copyto(self.up_c, self.up)

    def revert_to_last_commit(self) -> None:
        self.up = self.up_c.copy()

    def revert_to_start(self) -> None:
        self.up_c.fill(0.0)
        self.revert_to_last_commit()
