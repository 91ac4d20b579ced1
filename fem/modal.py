"""Modal analysis: periods, frequencies and mode shapes of K phi = omega^2 M phi.

K is the tangent of the committed state. DOFs without mass are condensed out statically
(Guyan; exact for lumped masses), so massless rotations and frame nodes cost nothing. Mode
shapes are returned as full nodal vectors, mass-normalized (phi^T M phi = 1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fem.errors import FEMError
from fem.linsolve import LinearSolver

DENSE_LIMIT = 3000  # massive DOFs up to which the condensed problem is solved densely


@dataclass
class ModalResult:
    omega: np.ndarray  # circular frequencies (rad/s)
    shapes: np.ndarray  # (n_modes, n_nodes, ndf), mass-normalized
    node_tags: np.ndarray

    @property
    def frequencies(self) -> np.ndarray:
        return self.omega / (2 * np.pi)

    @property
    def periods(self) -> np.ndarray:
        return 2 * np.pi / self.omega

    def shape(self, mode: int, tag: int) -> np.ndarray:
        """Shape of `mode` (0-based) at node `tag`."""
        return self.shapes[mode, int(np.flatnonzero(self.node_tags == tag)[0])]


def _lowest_modes(kc: np.ndarray, mc: np.ndarray, n_modes: int):
    """The `n_modes` lowest (omega^2, mass-normalized shapes) of kc phi = omega^2 mc phi, dense.

    Solved as the largest eigenvalues 1/omega^2 of mc phi = (1/omega^2) kc phi (inverse
    iteration's form: kc's Cholesky factor is well conditioned for the low modes), not through
    mc's factor, which loses the low modes' digits when some masses are tiny (an OpenSees
    model's 1e-10 placeholder masses: relative error eps * omega_max^2 / omega_1^2). A
    stiffness that is not positive definite (a mechanism) falls back to mc's factor."""
    import scipy.linalg as sla  # here: its import costs every run 0.08 s of CPU

    n = len(mc)
    try:
        mu, phi = sla.eigh(mc, kc, subset_by_index=(n - n_modes, n - 1))
    except np.linalg.LinAlgError:
        return sla.eigh(kc, mc, subset_by_index=(0, n_modes - 1))
    mu, phi = mu[::-1], phi[:, ::-1]
    with np.errstate(divide="ignore"):
        w2 = np.where(mu > 0, 1.0 / mu, -1.0)
    phi = phi / np.sqrt(np.einsum("ij,ik,kj->j", phi, mc, phi))
    return w2, phi


def modal_analysis(model, n_modes: int = 3) -> ModalResult:
    d = model.domain()
    k = d.matrix(d.stiffness_data("tangent")).tocsr()
    m = d.mass_matrix()
    mdiag = m.diagonal()
    massive = np.flatnonzero(mdiag > 0)
    if len(massive) == 0:
        raise FEMError("modal analysis: the model has no mass")
    n_modes = int(n_modes)
    if not 1 <= n_modes <= len(massive):
        raise FEMError(f"modal analysis: n_modes must be between 1 and {len(massive)} (the "
                       f"number of DOFs with mass), got {n_modes}")
    # M is positive semi-definite, so a DOF without diagonal mass has no mass coupling either
    massless = np.setdiff1d(np.arange(d.nfree), massive)
    if len(massless):
        solver = LinearSolver(d.label.subset(massless))
        k_0 = k[massless]
        k0m = k_0[:, massive].toarray()
        x = solver.solve(k_0[:, massless].tocsr(), k0m)  # all columns with one factorization
        kc = k[massive][:, massive].toarray() - k0m.T @ x
    else:
        kc, x = k.toarray(), None
    mc = m[massive][:, massive].toarray()
    if len(massive) <= DENSE_LIMIT:
        w2, phi = _lowest_modes(0.5 * (kc + kc.T), mc, n_modes)
    else:
        import scipy.sparse.linalg as spla

        w2, phi = spla.eigsh(kc, n_modes, mc, sigma=0.0, which="LM")
        order = np.argsort(w2)
        w2, phi = w2[order], phi[:, order]
    if np.any(w2 <= 0):
        raise FEMError("modal analysis: non-positive eigenvalue (a mechanism or an unstable "
                       "state)")
    full = np.zeros((d.nfree, n_modes))
    full[massive] = phi
    if x is not None:
        full[massless] = -x @ phi
    nodal = np.stack([d.full_vector(full[:, i]) for i in range(n_modes)])
    return ModalResult(np.sqrt(w2), nodal.reshape(n_modes, -1, d.ndf), d.node_tags.copy())

