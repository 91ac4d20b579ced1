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

from fem.constraints import EqualDOF, RigidDiaphragm
from fem.errors import ModelError
from fem.jit import kernel
from fem.scipy_sparse import sp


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
    indptr, indices = graph.indptr.astype(np.int64), graph.indices.astype(np.int64)
    # scipy's degrees (a row's entries, its diagonal counted twice) and its start order, so
    # that the numbering is scipy's reverse_cuthill_mckee's, whose import (scipy.sparse.csgraph,
    # scipy.sparse.linalg, scipy.linalg) costs a small run 0.12 s of CPU
    degree = np.diff(graph.indptr) + (graph.diagonal() != 0)
    order = np.empty(nfree, dtype=np.int64)
    _cuthill_mckee(indptr, indices, degree.astype(np.int64),
                   np.argsort(degree.astype(np.int32)).astype(np.int64), order,
                   np.zeros(nfree, dtype=np.bool_))
    return order[::-1].copy()


@kernel
def _cuthill_mckee(indptr, indices, degree, by_degree, order, visited):
    """Cuthill-McKee order of a symmetric graph (CSR) into `order`: each connected component
    from its first node in `by_degree` (nodes by increasing degree), breadth first, each node's
    unvisited neighbours by increasing degree (stable). `visited`: False for every node."""
    n = len(degree)
    count = 0
    for s in range(n):
        seed = by_degree[s]
        if visited[seed]:
            continue
        visited[seed] = True
        order[count] = seed
        count += 1
        head = count - 1
        while head < count:
            node = order[head]
            head += 1
            first = count
            for p in range(indptr[node], indptr[node + 1]):
                j = indices[p]
                if not visited[j]:
                    visited[j] = True
                    order[count] = j
                    count += 1
            for a in range(first + 1, count):  # insertion sort of the new ones by degree
                j, b = order[a], a
                while b > first and degree[j] < degree[order[b - 1]]:
                    order[b] = order[b - 1]
                    b -= 1
                order[b] = j
        if count == n:
            break

