"""Sparse assembly through maps built once per model.

For a block of n element matrices of size m (an element group, or the nodal masses as 1x1
"elements"), the reduced matrix T_f^T K T_f is linear in the stacked entries k (n*m*m values).
The assembler precomputes, once, a sparse map A (nnz x n*m*m) from those entries to the data
array of the reduced CSR matrix, and B (nfree x n*m) from element force vectors to the reduced
residual. Each assembly is then one sparse matrix-vector product per block: no Python loop over
elements or DOFs, and constraints (rigid beams, equal DOFs) are applied exactly on the way.
The products run compiled (`SparseMap`): scipy's sparse product costs ~10 us of call overhead
and a dense product of a large map wastes its zeros; this costs ~1 us plus the nonzeros.
"""

from __future__ import annotations

import numpy as np

from fem.jit import kernel
from fem.scipy_sparse import sp


@kernel
def csr_product(indptr, indices, data, x, out, factor, accumulate):
    """out (+)= factor A x for CSR A."""
    for i in range(len(indptr) - 1):
        acc = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            acc += data[p] * x[indices[p]]
        if accumulate:
            out[i] += factor * acc
        else:
            out[i] = factor * acc


class SparseMap:
    """A constant sparse matrix for repeated products: ``A @ x`` (new array) and
    ``add_product(out, x, factor)`` (out += factor A x in place), compiled."""

    def __init__(self, mat: sp.spmatrix):
        mat = sp.csr_matrix(mat)
        mat.sum_duplicates()
        self.shape = mat.shape
        self.indptr = mat.indptr.astype(np.int64)
        self.indices = mat.indices.astype(np.int64)
        self.data = mat.data.astype(float)

    def __matmul__(self, x: np.ndarray) -> np.ndarray:
        out = np.empty(self.shape[0])
        csr_product(self.indptr, self.indices, self.data, _flat(x), out, 1.0, False)
        return out

    def add_product(self, out: np.ndarray, x: np.ndarray, factor: float = 1.0) -> None:
        csr_product(self.indptr, self.indices, self.data, _flat(x), out, factor, True)


def _flat(x) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    return x.ravel() if x.flags.c_contiguous else np.ascontiguousarray(x).ravel()


def operator(mat: sp.spmatrix) -> SparseMap:
    """`mat` for repeated products ``mat @ x`` (see `SparseMap`)."""
    return SparseMap(mat)


def _expand_rows(t: sp.csr_matrix, rows: np.ndarray):
    """For each entry p of `rows`: the owner p, column and coefficient of each nonzero of t[row]."""
    start = t.indptr[rows]
    count = t.indptr[rows + 1] - start
    owner = np.repeat(np.arange(len(rows)), count)
    first = np.cumsum(count) - count
    pos = np.repeat(start - first, count) + np.arange(count.sum())
    return owner, t.indices[pos], t.data[pos]


def block_triplets(t: sp.csr_matrix, dof_idx: np.ndarray):
    """Reduced (row, col, coef, entry) of every element entry of a block; ``dof_idx`` (n, m)."""
    n, m = dof_idx.shape
    owner, col, coef = _expand_rows(t, dof_idx.ravel())
    elem, local = owner // m, owner % m
    per_elem = np.bincount(elem, minlength=n)
    start = np.cumsum(per_elem) - per_elem
    reps = per_elem[elem]
    x = np.repeat(np.arange(len(elem)), reps)
    y = np.repeat(start[elem], reps) + np.arange(reps.sum()) - np.repeat(np.cumsum(reps) - reps,
                                                                         reps)
    entry = elem[x] * (m * m) + local[x] * m + local[y]
    return col[x], col[y], coef[x] * coef[y], entry, (owner, col, coef)


def _pattern_keys(nf: int, trip) -> np.ndarray:
    """Sorted unique row * nf + col of every block entry and of the diagonal."""
    diag = np.arange(nf, dtype=np.int64)
    return np.unique(np.concatenate([r * nf + c for r, c, *_ in trip] + [diag * nf + diag]))


def sparsity_pattern(t_f: sp.csr_matrix, blocks: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """(rows, cols) of the reduced pattern, without the maps (e.g. to choose a DOF order)."""
    nf = t_f.shape[1]
    keys = _pattern_keys(nf, [block_triplets(t_f, idx) for idx in blocks])
    return np.divmod(keys, nf) if nf else (keys, keys)


class Assembler:
    """Reduced CSR pattern and the maps from element blocks into it.

    `t_f` is the (nall x nfree) constraint transformation, `blocks` a list of ``dof_idx``
    arrays (n, m) of full DOF indices. The pattern holds every block's entries plus the
    diagonal.
    """

    def __init__(self, t_f: sp.csr_matrix, blocks: list[np.ndarray]):
        self.nfree = t_f.shape[1]
        nf = self.nfree
        trip = [block_triplets(t_f, idx) for idx in blocks]
        keys = _pattern_keys(nf, trip)
        diag = np.arange(nf, dtype=np.int64)
        self.rows, self.indices = np.divmod(keys, nf) if nf else (keys, keys)
        self.indptr = np.concatenate([[0], np.cumsum(np.bincount(self.rows, minlength=nf))])
        self.nnz = len(keys)
        self.diag_slots = np.searchsorted(keys, diag * nf + diag)
        self.matrix_maps, self.vector_maps = [], []
        for idx, (r, c, coef, entry, (owner, col, vcoef)) in zip(blocks, trip, strict=True):
            n, m = idx.shape
            slots = np.searchsorted(keys, r * nf + c)
            self.matrix_maps.append(operator(
                sp.csr_matrix((coef, (slots, entry)), shape=(self.nnz, n * m * m))))
            self.vector_maps.append(operator(
                sp.csr_matrix((vcoef, (col, owner)), shape=(nf, n * m))))

    def matrix_data(self, block: int, k: np.ndarray, out: np.ndarray | None = None,
                    factor: float = 1.0):
        """CSR data of the reduced matrix of block `block` from its element matrices (n, m, m);
        `factor` times it added into `out` when given."""
        if out is None:
            return self.matrix_maps[block] @ k
        self.matrix_maps[block].add_product(out, k, factor)
        return out

    def vector(self, block: int, f: np.ndarray, out: np.ndarray | None = None):
        """Reduced vector of block `block` from its element vectors (n, m); added into `out`
        when given."""
        if out is None:
            return self.vector_maps[block] @ f
        self.vector_maps[block].add_product(out, f)
        return out

    def matrix(self, data: np.ndarray) -> sp.csr_matrix:
        """A CSR matrix with this pattern and `data` (shares the index arrays).

        Built from a validated template without scipy's format checks, which would cost more
        than the assembly itself for small models."""
        if not hasattr(self, "_template"):
            self._template = sp.csr_matrix((np.zeros(self.nnz), self.indices, self.indptr),
                                           shape=(self.nfree, self.nfree))
            self._template.has_sorted_indices = True
        mat = object.__new__(sp.csr_matrix)
        mat.__dict__.update(self._template.__dict__)
        mat.data = np.asarray(data, dtype=float)
        return mat
