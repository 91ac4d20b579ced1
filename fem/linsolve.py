"""The one place that factorizes: LU with factorization reuse (LAPACK when small; UMFPACK or
SuperLU when sparse).

`LinearSolver.solve(K, b)` refactorizes only when K's values differ from those of the last
factorization (the pattern is fixed per domain), so linear models, modified Newton and repeated
right-hand sides cost one factorization. Systems of up to `DENSE_LIMIT` equations (a bearing
test, the paper's building) are factorized densely by a compiled LU (`lu_factor`), where a
sparse solver's set-up would cost more than the factorization itself. Above `UMFPACK_LIMIT`
equations, when the optional ``kvxopt`` is installed (``pip install fem[sparse]``), UMFPACK
factorizes (through the C library kvxopt's wheel ships, `_umfpack_library`; kvxopt's Python
API where that is not found): its fill-reducing ordering and symbolic analysis (AMD on the
pattern of A + A^T for these nearly symmetric tangents) are computed once per sparsity pattern,
each new K costs only the numeric factorization - 1.5 to 7.7 times less CPU than SuperLU at
900 to 2,916 equations of a 3D frame (bench/sparse_solvers.py, README "Large models").
Otherwise (or when UMFPACK's pivots fail the test below) SuperLU factorizes, which has no
symbolic reuse. A singular matrix - a mechanism or an unrestrained DOF - raises
`SingularMatrixError` naming a node and DOF that take part in it.
"""

from __future__ import annotations

import ctypes
import functools
import importlib.util
import math
import warnings

import numpy as np

from fem.errors import SingularMatrixError
from fem.jit import kernel
from fem.scipy_sparse import sp

# |pivot| / (largest |entry| of the pivot's column) below this is taken as a mechanism. Scaled
# per column, not by the largest entry of K: a stiff DOF (a basemat's rotation, kv r^2) must
# not make a soft but sound one (a sliding bearing's internal node) look singular.
PIVOT_TOLERANCE = 1e-13
# Structural tangents are (nearly) symmetric with a strong diagonal: a symmetric fill-reducing
# order with diagonal pivots preferred is ~5x faster and sparser than SuperLU's default; the
# default (COLAMD, partial pivoting) is the fallback when that meets a small pivot.
DENSE_LIMIT = 120
FACTOR_OPTIONS = (
    dict(permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.01, options={"SymmetricMode": True}),
    dict(),
)
# Up to this many equations the domain's own (bandwidth-reducing) numbering is kept as the
# elimination order: SuperLU then skips its ordering, most of its cost at a few hundred
# equations (600 equations of the 6 x 6-bay building: 0.28 ms against 0.92 ms, less fill).
NATURAL_LIMIT = 2000
NATURAL_OPTIONS = dict(permc_spec="NATURAL", diag_pivot_thresh=0.01,
                       options={"SymmetricMode": True})
# Above this many equations UMFPACK (kvxopt) is used when installed. Measured on the grid
# building's tangents (bench/sparse_solvers.py, CPU per factorization with the pivot test): at
# 300 equations SuperLU in the domain's order and UMFPACK cost the same (1.7 / 2.0 ms), at 900
# UMFPACK 0.7x, at 1,764 0.5x SuperLU in that order, at 2,916 0.13x SuperLU's MMD order.
UMFPACK_LIMIT = 500

# kvxopt's UMFPACK (the optional extra fem[sparse]; without it SuperLU alone), imported by
# `load_umfpack` when a system first needs it: 20 ms of CPU that a small model's run never uses
_umfpack = _UMFPACK_C = _kvx_matrix = _kvx_spmatrix = None
_umfpack_loaded = False


def load_umfpack() -> bool:
    """Import kvxopt's UMFPACK and its C library if not done yet; whether it is there."""
    global _umfpack, _UMFPACK_C, _kvx_matrix, _kvx_spmatrix, _umfpack_loaded
    if not _umfpack_loaded:
        _umfpack_loaded = True
        try:
            from kvxopt import matrix, spmatrix, umfpack
        except ImportError:
            return False
        _kvx_matrix, _kvx_spmatrix, _umfpack = matrix, spmatrix, umfpack
        _UMFPACK_C = _umfpack_library()
    return _umfpack is not None


def _umfpack_library():
    """UMFPACK's C library as shipped in kvxopt's wheel (kvxopt.libs on Linux, .dylibs on
    macOS), through ctypes, or None. Called directly, a numeric factorization costs UMFPACK's
    own work only: kvxopt's Python API copies every factor out for the pivot test
    (`get_numeric`) and converts each matrix and right-hand side."""
    if _umfpack is None:
        return None
    from pathlib import Path

    root = Path(_umfpack.__file__).resolve().parent
    for path in sorted([*root.parent.glob("kvxopt.libs/libumfpack*"),
                        *root.glob(".dylibs/libumfpack*")]):
        try:
            lib = ctypes.CDLL(str(path))
            lib.umfpack_di_get_numeric  # noqa: B018 - the 32-bit-index API is there
        except (OSError, AttributeError):
            continue
        c_int_p, c_dbl_p, vp = (ctypes.POINTER(ctypes.c_int), ctypes.POINTER(ctypes.c_double),
                                ctypes.c_void_p)
        lib.umfpack_di_symbolic.argtypes = [ctypes.c_int, ctypes.c_int, c_int_p, c_int_p,
                                            c_dbl_p, ctypes.POINTER(vp), c_dbl_p, c_dbl_p]
        lib.umfpack_di_numeric.argtypes = [c_int_p, c_int_p, c_dbl_p, vp, ctypes.POINTER(vp),
                                           c_dbl_p, c_dbl_p]
        lib.umfpack_di_solve.argtypes = [ctypes.c_int, c_int_p, c_int_p, c_dbl_p, c_dbl_p,
                                         c_dbl_p, vp, c_dbl_p, c_dbl_p]
        lib.umfpack_di_get_numeric.argtypes = [c_int_p, c_int_p, c_dbl_p, c_int_p, c_int_p,
                                               c_dbl_p, c_int_p, c_int_p, c_dbl_p, c_int_p,
                                               c_dbl_p, vp]
        for name in ("umfpack_di_free_symbolic", "umfpack_di_free_numeric"):
            getattr(lib, name).argtypes = [ctypes.POINTER(vp)]
        lib.umfpack_di_defaults.argtypes = [c_dbl_p]
        return lib
    return None


class LapackLU:
    """LAPACK getrf/getrs on a large dense matrix (a Schur complement, `fem.condensation`),
    called directly: scipy.linalg's lu_factor and lu_solve wrappers (argument checks,
    batching) cost several times the factorization of a small system."""

    def __init__(self, a: np.ndarray):
        self.lu, self.piv, _ = _lapack()[0](a, overwrite_a=True)

    def solve(self, b: np.ndarray) -> np.ndarray:
        return _lapack()[1](self.lu, self.piv, b)[0]


@functools.cache
def _lapack():
    """(getrf, getrs), scipy.linalg imported when first needed (0.08 s of CPU)."""
    import scipy.linalg

    return scipy.linalg.get_lapack_funcs(("getrf", "getrs"), dtype=np.float64)


class _DenseLU:
    """The compiled LU (`lu_factor`, `lu_substitute`) of a small dense K (`a`, overwritten);
    `status` as `lu_factor` returns it."""

    def __init__(self, a: np.ndarray):
        n = a.shape[0]
        self.lu, self.piv, self.last = a, np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
        self.status = lu_factor(a, np.empty(n), PIVOT_TOLERANCE, self.piv, self.last)

    def solve(self, b: np.ndarray) -> np.ndarray:
        x = np.array(b, dtype=float, order="F")
        for column in x.T if x.ndim == 2 else (x,):  # each a contiguous view
            lu_substitute(self.lu, self.piv, self.last, column)
        return x


@kernel
def lu_factor(a, scale, tol, piv, last):
    """LU with partial pivoting of the square `a` in place: U on and above the diagonal, the
    multipliers below, row k exchanged with row piv[k] at step k (for the columns from k on);
    the zeros right of each row's last nonzero (`last`, int64, kept for `lu_substitute`) are
    skipped, so that a tangent in a banded numbering stays banded. The largest |entry| of each
    column into `scale`. 0: factorized; 1: an entry of a is not finite; 2: a pivot |U_kk| is
    not above `tol` times the largest |entry| of column k (a mechanism)."""
    n = a.shape[0]
    scale[:] = 0.0
    nan = 0.0  # v - v is nan for v = inf or nan: one test after the branch-free scan
    for i in range(n):
        end = i
        for j in range(n):
            v = abs(a[i, j])
            nan += v - v
            scale[j] = max(scale[j], v)
            end = j if v != 0.0 else end
        last[i] = max(end, i)
    if nan != 0.0:
        return 1
    for k in range(n):
        p, m = k, abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > m:
                p, m = i, abs(a[i, k])
        if not (scale[k] > 0.0 and m > tol * scale[k]):
            return 2
        piv[k] = p
        if p != k:
            for j in range(k, max(last[k], last[p]) + 1):
                a[k, j], a[p, j] = a[p, j], a[k, j]
            last[k], last[p] = last[p], last[k]
        inverse, end = 1.0 / a[k, k], last[k] + 1  # LAPACK's getf2 scales by 1 / pivot too
        for i in range(k + 1, n):
            if a[i, k] != 0.0:
                f = a[i, k] * inverse
                a[i, k] = f
                for j in range(k + 1, end):
                    a[i, j] -= f * a[k, j]
                if end - 1 > last[i]:
                    last[i] = end - 1
    return 0


@kernel
def lu_substitute(a, piv, last, x):
    """x = A^-1 x in place from `lu_factor`'s a, piv and last (x: one contiguous vector)."""
    n = a.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            x[k], x[p] = x[p], x[k]
        for i in range(k + 1, n):
            if a[i, k] != 0.0:
                x[i] -= a[i, k] * x[k]
    for k in range(n - 1, -1, -1):
        s = x[k]
        for j in range(k + 1, last[k] + 1):
            s -= a[k, j] * x[j]
        x[k] = s / a[k, k]


@kernel
def _pivots_sound(lu, scale, tol):
    """Every pivot |U_jj| above `tol` times the largest |entry| of its column (nonzero)."""
    for j in range(lu.shape[0]):
        if not (scale[j] > 0.0 and abs(lu[j, j]) > tol * scale[j]):
            return False
    return True


@kernel
def _column_scale(indices, data, scale):
    """The largest |entry| of each column of a CSR matrix into `scale`; False if an entry is
    not finite."""
    scale[:] = 0.0
    for p in range(len(data)):
        v = abs(data[p])
        if not np.isfinite(v):
            return False
        if v > scale[indices[p]]:
            scale[indices[p]] = v
    return True


@kernel
def _scaled_column_scale(rows, cols, data, row_scale, scale):
    """The largest |row_scale[i] K_ij| of each column j into `scale`; K as (rows, cols, data)
    triplets."""
    scale[:] = 0.0
    for p in range(len(data)):
        v = abs(data[p] * row_scale[rows[p]])
        if v > scale[cols[p]]:
            scale[cols[p]] = v


@kernel
def _to_dense(indptr, indices, data, a):
    """CSR (indptr, indices, data) added into the square `a`."""
    for i in range(len(indptr) - 1):
        for p in range(indptr[i], indptr[i + 1]):
            a[i, indices[p]] += data[p]


class _UmfpackPattern:
    """UMFPACK's symbolic analysis of one sparsity pattern, and numeric factorizations of
    matrices with that pattern (P R K Q = L U: R scales the rows, P and Q permute)."""

    def __init__(self, k: sp.csr_matrix):
        n = k.shape[0]
        # CSR data -> CSC data order: UMFPACK takes compressed columns
        order = sp.csr_matrix((np.arange(k.nnz, dtype=float), k.indices, k.indptr),
                              shape=k.shape).tocsc()
        order.sort_indices()
        self.order = order.data.astype(np.int64)
        self.indices, self.indptr = k.indices, k.indptr
        cols = np.repeat(np.arange(n), np.diff(order.indptr))
        self.values = np.asarray(k.data, dtype=float)[self.order]
        self.matrix = _kvx_spmatrix(self.values, order.indices, cols, (n, n))
        self.rows, self.cols = order.indices.astype(np.int64), cols
        self.symbolic = _umfpack.symbolic(self.matrix)

    def matches(self, k: sp.csr_matrix) -> bool:
        if k.indices is self.indices and k.indptr is self.indptr:
            return True
        return (k.nnz == len(self.order) and np.array_equal(k.indptr, self.indptr)
                and np.array_equal(k.indices, self.indices))

    def factorize(self, k: sp.csr_matrix):
        """The factorization of K (this pattern), or None when a pivot fails the test of
        `PIVOT_TOLERANCE` against its column of R K."""
        self.values = np.asarray(k.data, dtype=float)[self.order]
        self.matrix.V = _kvx_matrix(self.values)  # same pattern, same (CSC) order
        try:
            numeric = _umfpack.numeric(self.matrix, self.symbolic)
        except ArithmeticError:
            return None
        low, up, p, q, r = _umfpack.get_numeric(self.matrix, numeric)
        n = k.shape[0]
        scale = np.zeros(n)
        row_scale = np.empty(n)
        row_scale[np.asarray(r.I)[:, 0]] = np.asarray(r.V)[:, 0]
        np.maximum.at(scale, self.cols, np.abs(self.values * row_scale[self.rows]))
        column = np.empty(n, dtype=np.int64)  # column of K of pivot j: Q[column[j], j] = 1
        column[np.asarray(q.J)[:, 0]] = np.asarray(q.I)[:, 0]
        ui, uj = np.asarray(up.I)[:, 0], np.asarray(up.J)[:, 0]
        on_diagonal = ui == uj
        pivot = np.zeros(n)
        pivot[ui[on_diagonal]] = np.asarray(up.V)[on_diagonal, 0]
        col = scale[column]
        if not (col.min() > 0 and np.all(np.abs(pivot) > PIVOT_TOLERANCE * col)):
            return None
        return _UmfpackLU(self.matrix, numeric)


class _UmfpackCPattern:
    """`_UmfpackPattern` through UMFPACK's C library (`_umfpack_library`): the symbolic
    analysis of one pattern, numeric factorizations with only the pivots, the column
    permutation and the row scaling read back for the pivot test."""

    CONTROL, INFO = 20, 90  # UMFPACK_CONTROL, UMFPACK_INFO
    A = 0  # UMFPACK_A: solve A x = b

    def __init__(self, k: sp.csr_matrix):
        n = self.n = k.shape[0]
        order = sp.csr_matrix((np.arange(k.nnz, dtype=float), k.indices, k.indptr),
                              shape=k.shape).tocsc()
        order.sort_indices()
        self.order = order.data.astype(np.int64)
        self.indices, self.indptr = k.indices, k.indptr
        self.ap = np.ascontiguousarray(order.indptr, dtype=np.intc)
        self.ai = np.ascontiguousarray(order.indices, dtype=np.intc)
        self.rows = self.ai.astype(np.int64)
        self.cols = np.repeat(np.arange(n), np.diff(order.indptr))
        self.control = np.zeros(self.CONTROL)
        self.info = np.zeros(self.INFO)
        _UMFPACK_C.umfpack_di_defaults(self._p(self.control))
        # pointers to the arrays every call passes, made once (each costs ~10 us)
        self.args = tuple(self._p(a) for a in (self.ap, self.ai, self.control, self.info))
        self.symbolic = ctypes.c_void_p()
        values = np.ascontiguousarray(np.asarray(k.data, dtype=float)[self.order])
        status = _UMFPACK_C.umfpack_di_symbolic(n, n, self._p(self.ap), self._p(self.ai),
                                                self._p(values), ctypes.byref(self.symbolic),
                                                self._p(self.control), self._p(self.info))
        if status != 0:
            raise RuntimeError(f"UMFPACK symbolic analysis failed (status {status})")

    @staticmethod
    def _p(a: np.ndarray):
        kind = ctypes.c_int if a.dtype == np.intc else ctypes.c_double
        return a.ctypes.data_as(ctypes.POINTER(kind))

    matches = _UmfpackPattern.matches

    def factorize(self, k: sp.csr_matrix):
        """The factorization of K (this pattern), or None when UMFPACK finds it singular or a
        pivot fails the test of `PIVOT_TOLERANCE` against its column of R K."""
        values = np.ascontiguousarray(np.asarray(k.data, dtype=float)[self.order])
        numeric = ctypes.c_void_p()
        ap, ai, control, info = self.args
        status = _UMFPACK_C.umfpack_di_numeric(ap, ai, self._p(values), self.symbolic,
                                               ctypes.byref(numeric), control, info)
        lu = _UmfpackCLU(self, values, numeric)  # frees `numeric` when dropped
        if status != 0:  # 1: UMFPACK_WARNING_singular_matrix; < 0: an error
            return None
        n = self.n
        q, pivot, rs = np.empty(n, np.intc), np.empty(n), np.empty(n)
        recip = ctypes.c_int()
        none_i, none_d = ctypes.POINTER(ctypes.c_int)(), ctypes.POINTER(ctypes.c_double)()
        status = _UMFPACK_C.umfpack_di_get_numeric(
            none_i, none_i, none_d, none_i, none_i, none_d, none_i, self._p(q),
            self._p(pivot), ctypes.byref(recip), self._p(rs), numeric)
        if status != 0:
            return None
        row_scale = rs if recip.value else 1.0 / rs  # R K: rows multiplied by rs or 1/rs
        scale = np.empty(n)
        _scaled_column_scale(self.rows, self.cols, values, row_scale, scale)
        col = scale[q]  # pivot j is column q[j] of K
        if not (col.min() > 0 and np.all(np.abs(pivot) > PIVOT_TOLERANCE * col)):
            return None
        return lu

    def __del__(self):
        if getattr(self, "symbolic", None) is not None and self.symbolic.value:
            _UMFPACK_C.umfpack_di_free_symbolic(ctypes.byref(self.symbolic))


class _UmfpackCLU:
    """One numeric factorization of a `_UmfpackCPattern`'s pattern; solves one or several
    right-hand sides (columns of b)."""

    def __init__(self, pattern: _UmfpackCPattern, values: np.ndarray, numeric):
        self.pattern, self.values, self.numeric = pattern, values, numeric

    def solve(self, b: np.ndarray) -> np.ndarray:
        pat, p = self.pattern, self.pattern._p
        ap, ai, control, info = pat.args
        values = p(self.values)
        b = np.asarray(b, dtype=float)
        columns = b.reshape(len(b), -1)
        x = np.empty((columns.shape[1], len(b)))
        for j in range(columns.shape[1]):
            rhs = np.ascontiguousarray(columns[:, j])
            status = _UMFPACK_C.umfpack_di_solve(pat.A, ap, ai, values, p(x[j]), p(rhs),
                                                 self.numeric, control, info)
            if status < 0:
                x[j] = np.nan  # the caller's finiteness check names the DOF
        return x[0] if b.ndim == 1 else x.T

    def __del__(self):
        if getattr(self, "numeric", None) is not None and self.numeric.value:
            _UMFPACK_C.umfpack_di_free_numeric(ctypes.byref(self.numeric))


class _UmfpackLU:
    def __init__(self, matrix, numeric):
        self.matrix, self.numeric = matrix, numeric

    def solve(self, b: np.ndarray) -> np.ndarray:
        x = _kvx_matrix(np.array(b, dtype=float))
        _umfpack.solve(self.matrix, self.numeric, x)
        return np.array(x)[:, 0] if x.size[1] == 1 else np.array(x)


class LinearSolver:
    """Direct sparse solver. `label(i)` names reduced DOF i (e.g. ``"node 3 uy"``)."""

    def __init__(self, label=None):
        self.label = label or (lambda i: f"equation {i}")
        self._data = None
        self._lu = None
        self._pattern = (None, None, None)  # int64 (indices, indptr) of the last K's pattern
        self._umfpack = None  # `_UmfpackPattern` of the last K's pattern
        self.factorizations = 0
        self.analyses = 0  # UMFPACK symbolic analyses (one per sparsity pattern)
        self.reason = None  # why not condensed, when `fem.condensation.default_solver` says

    @property
    def backend(self) -> str:
        """Which library factorizes K above `UMFPACK_LIMIT` equations: "UMFPACK" (kvxopt
        installed) or "SuperLU" (also between `DENSE_LIMIT` and `UMFPACK_LIMIT`)."""
        if _umfpack_loaded:
            return "UMFPACK" if _umfpack is not None else "SuperLU"
        return "UMFPACK" if importlib.util.find_spec("kvxopt") is not None else "SuperLU"

    def settings(self) -> dict:
        """What the results file records (`fem.results.writer.describe`): the whole system is
        factorized (see `fem.condensation` for the other path)."""
        return {"path": "full", "backend": self.backend, "reason": self.reason}

    def solve(self, k: sp.csr_matrix, b: np.ndarray) -> np.ndarray:
        if k.shape[0] == 0:
            return np.zeros(0)
        data = self._data
        if self._lu is None or data is None or data.shape != k.data.shape or \
                not (data == k.data).all():
            self._factorize(k)
        x = self._lu.solve(np.asarray(b, dtype=float))
        if not math.isfinite(x.sum()) and not np.isfinite(x).all():
            self.reset()
            self._raise_singular(k, "the solution is not finite")
        return x

    def reset(self) -> None:
        self._data = self._lu = None

    def _factorize(self, k: sp.csr_matrix) -> None:
        self.reset()
        if k.shape[0] <= DENSE_LIMIT:
            lu = _DenseLU(self._dense(k))
            if lu.status == 0:
                self._accept(lu, k)
                return
            if lu.status == 1:
                self._raise_not_finite(k)
            self._raise_singular(k, "a pivot vanishes")
        scale = np.empty(k.shape[0])
        if not _column_scale(k.indices, np.asarray(k.data, dtype=float), scale):
            self._raise_not_finite(k)
        if k.shape[0] > UMFPACK_LIMIT and load_umfpack():
            pattern = self._umfpack
            if pattern is None or not pattern.matches(k):
                pattern = self._umfpack = (_UmfpackCPattern if _UMFPACK_C is not None
                                           else _UmfpackPattern)(k)
                self.analyses += 1
            lu = pattern.factorize(k)
            if lu is not None:
                self._accept(lu, k)
                return
        import scipy.sparse.linalg as spla  # 0.1 s of CPU (with scipy.linalg): when needed

        kc = k.tocsc()
        first = (NATURAL_OPTIONS,) if k.shape[0] <= NATURAL_LIMIT else ()
        for options in first + FACTOR_OPTIONS:
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("error", spla.MatrixRankWarning)
                    lu = spla.splu(kc, **options)
            except (RuntimeError, spla.MatrixRankWarning):
                continue
            col = scale[lu.perm_c]  # U[j, j] belongs to the unknown perm_c[j]
            if np.all(np.abs(lu.U.diagonal()) > PIVOT_TOLERANCE * col) and col.min() > 0:
                self._accept(lu, k)
                return
        self._raise_singular(k, "a pivot vanishes")

    def _dense(self, k: sp.csr_matrix) -> np.ndarray:
        """K as a dense array. The int64 index arrays are kept per pattern (the assembler's
        matrices share theirs)."""
        source, indptr, indices = self._pattern
        if source is not k.indices:
            indptr, indices = k.indptr.astype(np.int64), k.indices.astype(np.int64)
            self._pattern = (k.indices, indptr, indices)
        a = np.zeros(k.shape)
        _to_dense(indptr, indices, np.asarray(k.data, dtype=float), a)
        return a

    def _raise_not_finite(self, k: sp.csr_matrix):
        bad = np.flatnonzero(~np.isfinite(k.diagonal()))
        where = f" (at {self.label(int(bad[0]))})" if len(bad) else ""
        raise SingularMatrixError(f"the system matrix has non-finite entries{where}",
                                  **self._where(int(bad[0]) if len(bad) else None))

    def _accept(self, lu, k) -> None:
        self._lu, self._data = lu, k.data.copy()
        self.factorizations += 1

    def _where(self, i):
        if i is None:
            return {}
        node_dof = getattr(self.label, "node_dof", None)
        if node_dof is None:
            return {}
        node, dof = node_dof(i)
        return {"node": node, "dof": dof}

    def _raise_singular(self, k: sp.csr_matrix, why: str):
        i = mechanism_dof(k)
        raise SingularMatrixError(
            f"singular stiffness ({why}): {self.label(i)} is part of a mechanism or unrestrained "
            "- check its fixities, constraints and connecting elements", **self._where(i))


def mechanism_dof(k: sp.csr_matrix) -> int:
    """The DOF with the largest motion in the (near) null space of K.

    A DOF with zero diagonal is returned directly; otherwise two steps of inverse iteration on
    K + delta I (delta small) bring out the mechanism mode.
    """
    diag = k.diagonal()
    scale = float(np.max(np.abs(diag))) if len(diag) else 1.0
    zero = np.flatnonzero(np.abs(diag) <= PIVOT_TOLERANCE * max(scale, 1e-300))
    if len(zero):
        return int(zero[0])
    import scipy.sparse.linalg as spla

    n = k.shape[0]
    shifted = (k + sp.identity(n) * (1e-10 * scale)).tocsc()
    try:
        lu = spla.splu(shifted)
    except RuntimeError:
        return 0
    x = np.random.default_rng(0).standard_normal(n)
    for _ in range(3):
        x = lu.solve(x)
        x /= np.max(np.abs(x))
    return int(np.argmax(np.abs(x)))
