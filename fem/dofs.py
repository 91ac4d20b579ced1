"""DOF numbering and the constraint transformation.

Full DOF ``a = node_index * ndf + component``. Constraints (equal DOF, rigid beams) express
every slave DOF through retained DOFs; chains (a slave whose master is itself a slave) are
resolved, so that finally

    U = T_f q + T_p u_p

with ``q`` the free DOFs (the unknowns, in a bandwidth-reducing order) and ``u_p`` the
prescribed DOFs (fixed, or imposed by a load pattern). Free DOFs that nothing connects to (no
element, mass or constraint) are dropped from ``q``: they cannot move and nothing can load
them. The transformation is exact: constraints are never approximated by stiff springs.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import reverse_cuthill_mckee

from fem.constraints import EqualDOF, RigidDiaphragm
from fem.errors import ModelError


def constraint_rows(model, node_index: dict[int, int]) -> dict[int, list[tuple[int, float]]]:
    """Each slave DOF -> [(master DOF, coefficient), ...] from the model's constraints."""
    ndf, ndm = model.ndf, model.ndm
    rows: dict[int, list[tuple[int, float]]] = {}
    for c in model.constraints:
        m0, s0 = node_index[c.master] * ndf, node_index[c.slave] * ndf
        if isinstance(c, EqualDOF):
            for k in c.dofs:
                rows[s0 + k] = [(m0 + k, 1.0)]
            continue
        r = np.subtract(model.nodes[c.slave], model.nodes[c.master])
        if isinstance(c, RigidDiaphragm):  # in-plane axes b, c with (perp, b, c) cyclic:
            a, b, k = c.perp, (c.perp + 1) % 3, (c.perp + 2) % 3  # u_s = u_m + theta_a e_a x r
            rows[s0 + b] = [(m0 + b, 1.0), (m0 + 3 + a, -r[k])]
            rows[s0 + k] = [(m0 + k, 1.0), (m0 + 3 + a, r[b])]
            rows[s0 + 3 + a] = [(m0 + 3 + a, 1.0)]
            continue
        if ndm == 2:  # (ux, uy, rz): u_s = u_m - theta r_y, v_s = v_m + theta r_x
            rows[s0] = [(m0, 1.0), (m0 + 2, -r[1])]
            rows[s0 + 1] = [(m0 + 1, 1.0), (m0 + 2, r[0])]
            rows[s0 + 2] = [(m0 + 2, 1.0)]
        else:  # u_s = u_m + theta_m x r
            rows[s0] = [(m0, 1.0), (m0 + 4, r[2]), (m0 + 5, -r[1])]
            rows[s0 + 1] = [(m0 + 1, 1.0), (m0 + 5, r[0]), (m0 + 3, -r[2])]
            rows[s0 + 2] = [(m0 + 2, 1.0), (m0 + 3, r[1]), (m0 + 4, -r[0])]
            for k in (3, 4, 5):
                rows[s0 + k] = [(m0 + k, 1.0)]
    return rows


class DofMap:
    """Free and prescribed DOFs and the transformation from them to all DOFs.

    Parameters: `nall` full DOFs, `rows` slave DOF -> [(master, coef)], `prescribed` full DOF
    indices that are prescribed, `active` a boolean mask of full DOFs that something connects
    to, `label(a)` a function naming full DOF `a` for messages.
    """

    def __init__(self, nall: int, rows: dict, prescribed, label):
        self.nall, self.label = nall, label
        slaves = np.array(sorted(rows), dtype=np.int64)
        self.is_slave = np.zeros(nall, bool)
        self.is_slave[slaves] = True
        t = self._resolve_chains(rows, slaves)
        is_prescribed = np.zeros(nall, bool)
        is_prescribed[list(prescribed)] = True
        self._t = t
        self.prescribed = np.flatnonzero(is_prescribed & ~self.is_slave)
        self.T_p = t[:, self.prescribed].tocsr()
        self.independent_free = np.flatnonzero(~is_prescribed & ~self.is_slave)

    def _resolve_chains(self, rows: dict, slaves: np.ndarray) -> sp.csr_matrix:
        nall = self.nall
        r, c, v = [], [], []
        for s, terms in rows.items():
            for m, coef in terms:
                r.append(s)
                c.append(m)
                v.append(coef)
        keep = np.flatnonzero(~self.is_slave)
        r.extend(keep.tolist())
        c.extend(keep.tolist())
        v.extend([1.0] * len(keep))
        s_mat = sp.csr_matrix((v, (r, c)), shape=(nall, nall))
        t = s_mat
        for _ in range(len(slaves) + 1):
            if not t[:, slaves].nnz:
                t.eliminate_zeros()
                return t
            t = (t @ s_mat).tocsr()
        left = np.unique(t[:, slaves].nonzero()[1])
        names = ", ".join(self.label(a) for a in left[:6])
        raise ModelError(f"constraints form a cycle (a DOF depends on itself): {names}")

    def set_free(self, active: np.ndarray, order: np.ndarray | None = None) -> None:
        """Keep the independent free DOFs that `active` marks, in `order` (indices into them)."""
        free = self.independent_free[active[self.independent_free]]
        if order is not None:
            free = free[order]
        self.free = free
        self.T_f = self._t[:, free].tocsr()
        self.nfree = len(free)

    def referenced(self, dofs: np.ndarray) -> np.ndarray:
        """Mask of full DOFs that the rows of `dofs` reference (what those DOFs depend on)."""
        mask = np.zeros(self.nall, bool)
        if len(dofs):
            mask[np.unique(self._t[np.unique(dofs)].indices)] = True
        return mask


def bandwidth_order(nfree: int, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """Reverse Cuthill-McKee order of the free DOFs from the (rows, cols) sparsity pattern."""
    if nfree == 0:
        return np.zeros(0, dtype=np.int64)
    graph = sp.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(nfree, nfree))
    return np.asarray(reverse_cuthill_mckee(graph, symmetric_mode=True), dtype=np.int64)

