"""Exact static condensation of the linear part of the effective system onto the interface.

With a linear superstructure, viscous damping that is a constant matrix (Rayleigh, or none) and
a fixed dt, every entry of the effective tangent K_eff = c_m M + s (K + c_c (C + C_T)) outside
the rows and columns of the DOFs the nonlinear elements touch (the interface i; the rest is the
interior b) is the same in every iteration of the analysis. `CondensingSolver` solves

    [K_bb K_bi] [x_b]   [r_b]
    [K_ib K_ii] [x_i] = [r_i]

by factorizing K_bb once (per dt) and forming W = K_ib K_bb^-1 K_bi (dense, n_i x n_i) with it,
so that each new tangent costs only the dense LU of the Schur complement S = K_ii - W, and each
solve two substitutions with K_bb's factors:

    x_i = S^-1 (r_i - K_ib K_bb^-1 r_b),   x_b = K_bb^-1 (r_b - K_bi x_i).

This is the same linear system solved exactly (no modal truncation, unlike SAP2000's fast
nonlinear analysis), so Newton takes the same iterations to the same results as with the full
factorization, to round-off. The solver checks on every call that K's entries outside the
interface block are those it condensed: when they differ (a new dt in a bisected step, a
different integrator coefficient), K_bb and W are formed anew for them (the last `CACHE` are
kept, so a bisected step that grows back to dt finds its factors again). It hands the system
to the full factorization (`fem.linsolve.LinearSolver`), and says why in `reason`, when there
is nothing to condense (no nonlinear element, or one - e.g. a nonlinear frame element - whose
DOFs are more than `MAX_FRACTION` of the model's (`SMALL_FRACTION` for an interface of up to
`SMALL_INTERFACE` DOFs), or an interface above `INTERFACE_LIMIT` DOFs
whose dense Schur complement would cost more than the sparse factorization), when K_bb is
singular, and when the entries outside the interface keep changing between iterations.
A pivot of S that fails `fem.linsolve`'s test also sends that system to the full
factorization, which names the DOF of a mechanism.
"""

from __future__ import annotations

import contextlib
import functools

import numpy as np

from fem.errors import SingularMatrixError
from fem.jit import kernel
from fem.linsolve import DENSE_LIMIT, PIVOT_TOLERANCE, LapackLU, LinearSolver, _pivots_sound
from fem.scipy_sparse import sp

INTERFACE_LIMIT = 1500  # DOFs: S is dense (18 MB at this size), its LU ~2 GFlop
# interface / equations above this: nothing worth condensing. Measured (bench/grid_family.py):
# at 1/6 (S = 5 storeys) condensation costs 0.25-0.33 of the full factorization per step, at
# 1/2 (S = 1) the same at 972 equations and twice as much at 1,452
MAX_FRACTION = 0.25
# ... except that an interface of up to SMALL_INTERFACE DOFs is condensed up to half of the
# equations: its dense Schur LU costs less than the sparse LU of the whole. Measured
# (bench/grid_family.py, S = 1, CPU per step, 0.5 s window, full / condensed, one BLAS
# thread): 4 x 1 bays (150 of 300) 5.8 / 4.3 ms, 6 x 1 (294 of 588) 13.3 / 12.0 and 11.0 / 8.7
# ms, 8 x 1 (486 of 972) 20.1 / 22.4 ms. With Newton on the interface (fem.interface_newton;
# 1 s window, load average ~3): 6 x 1 13.6-16.9 / 7.5-8.8 ms, 8 x 1 23.6 / 20.8 ms, 10 x 1
# (726 of 1,452; 0.5 s) 36.9 / 63.6 ms
SMALL_INTERFACE = 500
SMALL_FRACTION = 0.5
CACHE = 3  # condensed linear parts kept (dt and its bisections)
CHUNK = 256  # columns of K_bb^-1 K_bi formed at a time (memory ~ n_b x CHUNK)
Z_BYTES = 64 * 2**20  # K_bb^-1 K_bi is kept (x_b = y - Z x_i) up to this size, else solved


def interface_dofs(domain) -> np.ndarray:
    """Sorted reduced DOFs touched by the nonlinear element groups' matrices."""
    a = domain.assembler
    touched = [np.zeros(0, dtype=np.int64)]
    for b, g in enumerate(domain.groups):
        if g.linear:
            continue
        mat = a.matrix_maps[b]
        slots = np.flatnonzero(np.diff(mat.indptr))
        touched += [a.rows[slots], a.indices[slots]]
    return np.unique(np.concatenate(touched)).astype(np.int64)


def why_not(domain, interface: np.ndarray, max_fraction: float = MAX_FRACTION,
            limit: int = INTERFACE_LIMIT) -> str | None:
    """Why condensation does not apply to `domain`, or None when it does."""
    n = domain.nfree
    nonlinear = sorted({g.type_name for g in domain.groups if not g.linear})
    if not nonlinear:
        return "no nonlinear element: the whole system is linear, one factorization serves"
    small = len(interface) <= SMALL_INTERFACE and len(interface) <= SMALL_FRACTION * n
    if len(interface) > max_fraction * n and not small:
        return (f"the nonlinear elements ({', '.join(nonlinear)}) touch {len(interface)} of "
                f"{n} equations: nothing to condense")
    if len(interface) > limit:
        return (f"an interface of {len(interface)} DOFs (above {limit}): its dense "
                "Schur complement would cost more than the sparse factorization")
    return None


class _Condensed:
    """K_bb's factorization, K_bi, K_ib and -W for one set of constant entries."""

    def __init__(self, off: np.ndarray, lu_bb: LinearSolver, k_bb, k_bi, k_ib, minus_w, z):
        self.off, self.lu_bb, self.k_bb = off, lu_bb, k_bb
        self.k_bi, self.k_ib, self.minus_w, self.z = k_bi, k_ib, minus_w, z


class CondensingSolver:
    """Solves K x = b for the effective tangents of `domain` by condensation onto the interface
    (module docstring); `full` (default a new `LinearSolver`) takes what does not condense.
    `path` says which ran: "condensed" or "full" (then `reason` says why). `max_fraction` and
    `interface_limit`: when the interface is too large to be worth it (`why_not`)."""

    def __init__(self, domain, full: LinearSolver | None = None, *,
                 max_fraction: float = MAX_FRACTION, interface_limit: int = INTERFACE_LIMIT):
        self.label = domain.label
        self.full = full or LinearSolver(domain.label)
        self.equations = domain.nfree
        self.interface = interface_dofs(domain)
        self.reason = why_not(domain, self.interface, max_fraction, interface_limit)
        n = self.equations
        self.interior = np.setdiff1d(np.arange(n), self.interface)
        self._where = None  # per pattern: CSR positions of the interface block, of the rest
        self._cached: list[_Condensed] = []
        self._lu = self._data = self._part = None
        self.factorizations = 0  # new tangents factorized (either path)
        self.condensations = 0  # K_bb factorizations and W's formed
        self._misses = self._hits = 0

    @property
    def path(self) -> str:
        return "full" if self.reason is not None else "condensed"

    def settings(self) -> dict:
        """What the results file records (`fem.results.writer.describe`)."""
        return {"path": self.path, "reason": self.reason, "equations": self.equations,
                "interface": len(self.interface), "backend": self.full.backend}

    def reset(self) -> None:
        self._lu = self._data = None
        self.full.reset()

    def solve(self, k: sp.csr_matrix, b: np.ndarray) -> np.ndarray:
        if self.reason is not None or k.shape[0] == 0:
            return self._full(k, b)
        with one_blas_thread():
            return self._solve(k, b)

    def _solve(self, k: sp.csr_matrix, b: np.ndarray) -> np.ndarray:
        data = self._data
        if self._lu is None or data is None or data.shape != k.data.shape or \
                not (data == k.data).all():
            self._lu = None
            part = self.condensed(k)
            if part is None:
                return self._full(k, b)
            lu = self._schur_lu(k, part)
            if lu is None:  # a pivot of S fails: the full factorization says where
                return self._full(k, b)
            self._lu, self._part, self._data = lu, part, k.data.copy()
            self.factorizations += 1
        part, lu = self._part, self._lu
        b = np.asarray(b, dtype=float)
        b_b, b_i = b[self.interior], b[self.interface]
        y = part.lu_bb.solve(part.k_bb, b_b)
        x_i = lu.solve(b_i - part.k_ib @ y)
        x = np.empty_like(b)
        x[self.interface] = x_i
        x[self.interior] = (y - part.z @ x_i) if part.z is not None else \
            part.lu_bb.solve(part.k_bb, b_b - part.k_bi @ x_i)
        if not np.isfinite(x).all():
            return self._full(k, b)
        return x

    def _full(self, k, b):
        before = self.full.factorizations
        x = self.full.solve(k, b)
        self.factorizations += self.full.factorizations - before
        self._lu = self._data = None
        return x

    def _positions(self, k: sp.csr_matrix):
        """(pattern id, interface-block positions and their (row, col) in S, the rest)."""
        known = self._where
        if known is not None and (known[0] is k.indices or (
                len(known[0]) == len(k.indices) and np.array_equal(known[0], k.indices))):
            return known
        n = k.shape[0]
        where = np.full(n, -1, dtype=np.int64)
        where[self.interface] = np.arange(len(self.interface))
        rows = np.repeat(np.arange(n), np.diff(k.indptr))
        ri, ci = where[rows], where[k.indices]
        inside = (ri >= 0) & (ci >= 0)
        pos = np.flatnonzero(inside)
        self._where = (k.indices, pos, ri[pos], ci[pos], np.flatnonzero(~inside))
        self._cached.clear()
        return self._where

    def condensed(self, k: sp.csr_matrix) -> _Condensed | None:
        """The condensed linear part for K's entries outside the interface block (cached; a
        new one for new entries), or None when condensation has just switched itself off
        (`reason`). `fem.interface_newton` iterates on it."""
        _, _, _, _, rest = self._positions(k)
        off = k.data[rest]
        for part in self._cached:
            if np.array_equal(part.off, off):
                self._hits += 1
                return part
        self._misses += 1
        if self._misses > 8 and self._misses > self._hits / 4:
            self.reason = ("the entries outside the interface changed between iterations (a "
                           "linear element type whose stiffness or damping is not constant?)")
            return None
        part = self._condense(k, off)
        if part is not None:
            self._cached.insert(0, part)
            del self._cached[CACHE:]
        return part

    def _condense(self, k: sp.csr_matrix, off: np.ndarray) -> _Condensed | None:
        b, i = self.interior, self.interface
        rows_b = k[b]
        k_bb = sp.csr_matrix(rows_b[:, b])
        k_bi = sp.csr_matrix(rows_b[:, i])
        k_ib = sp.csr_matrix(k[i][:, b])
        lu_bb = LinearSolver(self.label.subset(b) if hasattr(self.label, "subset") else None)
        minus_w = np.zeros((len(i), len(i)), order="F")
        z_all = np.empty((len(b), len(i))) if self.keeps_g else None
        try:
            for start in range(0, len(i), CHUNK):
                cols = slice(start, min(start + CHUNK, len(i)))
                z = lu_bb.solve(k_bb, k_bi[:, cols].toarray())
                minus_w[:, cols] = -(k_ib @ z)
                if z_all is not None:
                    z_all[:, cols] = z
        except SingularMatrixError as exc:
            self.reason = f"the linear part alone is singular ({exc})"
            return None
        self.condensations += 1
        return _Condensed(off.copy(), lu_bb, k_bb, k_bi, k_ib, minus_w, z_all)

    @property
    def keeps_g(self) -> bool:
        """Whether K_bb^-1 K_bi is kept (up to `Z_BYTES`), else solved for when needed."""
        return len(self.interior) * len(self.interface) * 8 <= Z_BYTES

    def interface_block(self, k: sp.csr_matrix):
        """(positions in K's data of the interface block's entries, their rows, their
        columns in S)."""
        _, pos, ri, ci, _ = self._positions(k)
        return pos, ri, ci

    def _schur_lu(self, k: sp.csr_matrix, part: _Condensed):
        pos, ri, ci = self.interface_block(k)
        s = part.minus_w.copy(order="F")
        s[ri, ci] += k.data[pos]
        return schur_lu(s)


def schur_lu(s: np.ndarray) -> LapackLU | None:
    """The LU of the dense Schur complement `s` (overwritten), None when an entry is not
    finite or a pivot fails `fem.linsolve`'s test."""
    scale = np.empty(s.shape[1])
    if not _dense_column_scale(s, scale):
        return None
    lu = LapackLU(s)
    return lu if _pivots_sound(lu.lu, scale, PIVOT_TOLERANCE) else None


@kernel
def _dense_column_scale(a, scale):
    """The largest |entry| of each column of the Fortran-ordered `a` into `scale`; False if
    an entry is not finite."""
    for j in range(a.shape[1]):
        m = 0.0
        for i in range(a.shape[0]):
            v = abs(a[i, j])
            if not v <= m:
                if not np.isfinite(v):
                    return False
                m = v
        scale[j] = m
    return True


@functools.cache
def _blas():
    """threadpoolctl's controller of the loaded BLAS (the optional fem[sparse]), or None;
    made when a condensed analysis first needs it (it inspects every loaded library)."""
    try:
        from threadpoolctl import ThreadpoolController
    except ImportError:
        return None
    return ThreadpoolController()


_depth = [0]  # one_blas_thread contexts entered


@contextlib.contextmanager
def one_blas_thread():
    """One BLAS thread for the dense LU of S and the products with K_bb^-1 K_bi: a second
    thread costs ~10x the CPU of the LU on a loaded machine; at 8 x 5 bays (486 interface DOFs)
    the whole condensed step cost 61 against 81 ms CPU with OpenBLAS's default threads.
    Re-entrant: inside another, nothing is done (threadpoolctl's limit costs ~0.5 ms, so a
    condensed analysis takes it once, `fem.transient.TransientAnalysis.analyze`)."""
    if _depth[0] or _blas() is None:
        _depth[0] += 1
        try:
            yield
        finally:
            _depth[0] -= 1
        return
    with _blas().limit(limits=1, user_api="blas"):
        _depth[0] += 1
        try:
            yield
        finally:
            _depth[0] -= 1


def default_solver(domain):
    """The solver a transient analysis of `domain` uses by default: `CondensingSolver` when
    condensation applies and the model is above `fem.linsolve.DENSE_LIMIT` equations (below,
    the compiled step factorizes the whole system densely), else `LinearSolver`."""
    full = LinearSolver(domain.label)
    if domain.nfree <= DENSE_LIMIT:
        full.reason = (f"{domain.nfree} equations, up to {DENSE_LIMIT}: the whole system, "
                       "compiled where the model allows")
        return full
    solver = CondensingSolver(domain, full)
    if solver.reason is None:
        return solver
    full.reason = solver.reason
    return full
