"""A whole Newton step of a small dynamic model in one compiled call.

For a model of up to `fem.linsolve.DENSE_LIMIT` free DOFs without imposed displacements,
integrated by `Newmark` / `HHT` (the integrator's ``compiles``) with plain Newton, with or
without its `LineSearch`, and a `NormDispIncr`, `NormUnbalance` or `EnergyIncr` test, whose
nonlinear element groups all provide a compiled update (``compiled_update``, below), the
iterations of a step - element updates, assembly of the unbalance and of the effective tangent
into a dense matrix, LU with partial pivoting and the pivot test of `fem.linsolve`, the line
search, the convergence test - run in one compiled call. Python keeps the model, the predictor
and loads, the fallbacks, the commit and the recording. The equations are those of
`fem.integrators.newmark` and `fem.algorithms.Newton` (results agree to round-off); a step the
compiled loop cannot finish (no convergence, an element that fails, a singular or non-finite
system) is handed back, and `Newton.step` runs it again on the Python hooks, whose error names
the DOF and the elements, or whose fallbacks take over.

Element group protocol (docs/plugins.md): ``compiled_update() -> (kernel, args, force,
stiffness, damping)`` or None, called once per step after ``begin_step``. ``kernel(u, v, args)``,
a `fem.jit.kernel` defined at module level, with u, v (n, ndof) the elements' global
displacements and velocities, does what ``update(u, v)`` does - the trial state in the group's
own arrays among `args` - and writes the global force (n, ndof), the tangent stiffness and,
unless `damping` is None, dF/dv (n, ndof, ndof) into the arrays returned; it returns 0, or a
nonzero code when it cannot (the Python path then raises the group's error).

The loop calls the kernels of a model's groups directly: numba cannot cache a function that
receives kernels from Python, so a small module calling these kernels is generated once per
combination of kernels, into the kernel cache folder (`fem.jit`), and cached like every kernel
(its first compilation takes ~10 s, most of it LLVM optimizing the linked element kernels).
The loop functions that receive the generated ones are inlined into the generated step: passed
on to a function compiled on its own, a kernel becomes a run-time value that numba cannot cache.
"""

from __future__ import annotations

import hashlib
import importlib.util
import math
import os
import sys
import tempfile
import weakref
from pathlib import Path

import numba
import numpy as np
import scipy.sparse as sp

from fem.assembler import csr_product, operator
from fem.jit import cache_trouble, inner
from fem.linsolve import DENSE_LIMIT, PIVOT_TOLERANCE

# results of `newton_hht`
CONVERGED, NOT_CONVERGED, ELEMENT_FAILED, SINGULAR, NOT_FINITE, DIVERGED = range(6)
TESTS = {"NormDispIncr": 0, "NormUnbalance": 1, "EnergyIncr": 2}  # exact types only


# ---------------------------------------------------------------------- compiled pieces
@inner
def gather(indptr, indices, coef, x, out):
    """out (n, d) = G x, G the CSR map (n d, nfree) from reduced DOFs to element DOFs."""
    d = out.shape[1]
    for e in range(out.shape[0]):
        for i in range(d):
            r = e * d + i
            s = 0.0
            for p in range(indptr[r], indptr[r + 1]):
                s += coef[p] * x[indices[p]]
            out[e, i] = s


@inner
def scatter_vector(indptr, indices, coef, f, out):
    """out += G^T f, f (n, d) element vectors."""
    d = f.shape[1]
    for e in range(f.shape[0]):
        for i in range(d):
            r = e * d + i
            for p in range(indptr[r], indptr[r + 1]):
                out[indices[p]] += coef[p] * f[e, i]


@inner
def scatter_matrix(indptr, indices, coef, k, c, c_k, c_c, out):
    """out += G^T (c_k k + c_c c) G over the elements (n, d, d); c empty: no damping term."""
    d = k.shape[1]
    damped = c.shape[0] > 0
    for e in range(k.shape[0]):
        for i in range(d):
            ri = e * d + i
            for j in range(d):
                kij = c_k * k[e, i, j]
                if damped:
                    kij += c_c * c[e, i, j]
                if kij == 0.0:
                    continue
                rj = e * d + j
                for p in range(indptr[ri], indptr[ri + 1]):
                    a = coef[p] * kij
                    row = indices[p]
                    for s in range(indptr[rj], indptr[rj + 1]):
                        out[row, indices[s]] += a * coef[s]


@inner
def lu_solve(a, b, scale, tol, x, last):
    """x = a^-1 b by LU with partial pivoting (a overwritten), skipping the zeros right of
    each row's last nonzero (`last`, int64 work array): structural tangents in a banded
    numbering stay banded. 0: solved; 1: an entry of a is not finite; 2: a pivot |U_jj| is not
    above `tol` times the largest |entry| of column j (the test of `fem.linsolve`); 3: x is
    not finite."""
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
    x[:] = b
    for k in range(n):
        p, m = k, abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > m:
                p, m = i, abs(a[i, k])
        if not (scale[k] > 0.0 and m > tol * scale[k]):
            return 2
        if p != k:
            for j in range(k, max(last[k], last[p]) + 1):
                a[k, j], a[p, j] = a[p, j], a[k, j]
            x[k], x[p] = x[p], x[k]
            last[k], last[p] = last[p], last[k]
        inverse, end = 1.0 / a[k, k], last[k] + 1  # LAPACK's getf2 scales by 1 / pivot too
        for i in range(k + 1, n):
            if a[i, k] != 0.0:
                f = a[i, k] * inverse
                for j in range(k + 1, end):
                    a[i, j] -= f * a[k, j]
                x[i] -= f * x[k]
                if end - 1 > last[i]:
                    last[i] = end - 1
    for k in range(n - 1, -1, -1):
        s = x[k]
        for j in range(k + 1, last[k] + 1):
            s -= a[k, j] * x[j]
        x[k] = s / a[k, k]
    for k in range(n):
        if not np.isfinite(x[k]):
            return 3
    return 0


@inner
def _unbalance(arrays, alpha, damped, f_el, r):
    """F = K_lin q + f_el, f_d = C v, and r = (1 + alpha)(P - f_d - F) - alpha (P_n - G_n)
    - M a (integrators/newmark.py)."""
    m, k_lin, c = arrays[0], arrays[1], arrays[2]
    p, p_n, g_n, q, v, a, f_d, f = (arrays[4], arrays[5], arrays[6], arrays[7], arrays[8],
                                    arrays[9], arrays[10], arrays[11])
    n = len(q)
    for i in range(n):
        s = f_el[i]
        ma = 0.0
        fd = 0.0
        for j in range(n):
            s += k_lin[i, j] * q[j]
            ma += m[i, j] * a[j]
        if damped:
            for j in range(n):
                fd += c[i, j] * v[j]
        f[i] = s
        f_d[i] = fd
        r[i] = (1.0 + alpha) * (p[i] - fd - s) - alpha * (p_n[i] - g_n[i]) - ma


@inner
def _move(arrays, dq, eta, c_c, c_m):
    """The integrator's update by eta dq: q += eta dq, v += c_c eta dq, a += c_m eta dq."""
    q, v, a = arrays[7], arrays[8], arrays[9]
    for i in range(len(q)):
        d = eta * dq[i]
        q[i] += d
        v[i] += c_c * d
        a[i] += c_m * d


@inner
def _predict(arrays, dt):
    """Newmark's predictor (integrators/newmark.py): q = q_n + dt v_n + dt^2/2 a_n,
    v = v_n + dt a_n, a = a_n, into the trial arrays."""
    q, v, a, q_n, v_n, a_n = (arrays[7], arrays[8], arrays[9], arrays[21], arrays[22],
                              arrays[23])
    h = 0.5 * dt * dt
    for i in range(len(q)):
        q[i] = q_n[i] + dt * v_n[i] + h * a_n[i]
        v[i] = v_n[i] + dt * a_n[i]
        a[i] = a_n[i]


@inner
def _dot(x, y):
    s = 0.0
    for i in range(len(x)):
        s += x[i] * y[i]
    return s


@inner
def _finite(x):
    for i in range(len(x)):
        if not np.isfinite(x[i]):
            return False
    return True


@inner(inline="always")  # takes kernels: inlined, so they are not run-time values
def _evaluate(evaluate, groups, arrays, f_el, alpha, damped, r):
    """Element updates at the trial state and the unbalance into r; 0, or the failing group
    index + 1."""
    f_el[:] = 0.0
    failed = evaluate(groups, arrays[7], arrays[8], f_el)
    if failed == 0:
        _unbalance(arrays, alpha, damped, f_el, r)
    return failed


@inner
def line_search_trial(lo, s_lo, hi, s_hi, s0, s1, min_eta, max_eta):
    """The next step factor of the line search (both `fem.algorithms.LineSearch` and the
    compiled step use this rule): regula falsi when s changes sign over [lo, hi], else the
    secant through s(0) and s(1) beyond the full step while it decreases; clipped to [min_eta,
    max_eta]. NaN: stop."""
    if np.sign(s_lo) != np.sign(s_hi):
        trial = hi - s_hi * (hi - lo) / (s_hi - s_lo)
    elif abs(s1) < abs(s0):
        trial = s0 / (s0 - s1)
    else:
        return np.nan
    return min(max(trial, min_eta), max_eta)


@inner
def line_search_bracket(lo, s_lo, hi, s_hi, s0, s1, eta, s):
    """The bracket after s(eta) = s (Illinois variant of regula falsi: the end kept twice has
    its s halved): (stop, lo, s_lo, hi, s_hi). After the extrapolation, stop unless s changed
    sign; then [1, eta] brackets the root."""
    if np.sign(s_lo) == np.sign(s_hi):  # extrapolated once; do not repeat
        if np.sign(s) == np.sign(s0):
            return True, lo, s_lo, hi, s_hi
        return False, 1.0, s1, eta, s
    if np.sign(s) == np.sign(s_hi):
        return False, lo, 0.5 * s_lo, eta, s
    return False, eta, s, hi, 0.5 * s_hi


@inner(inline="always")  # takes kernels: inlined, so they are not run-time values
def _line_search(evaluate, groups, arrays, f_el, fs, dq, r0, r1, rt):
    """`fem.algorithms.LineSearch.search` after the full step: returns eta (the state is
    there, its unbalance in r1)."""
    c_c, c_m, alpha, ls_tol, min_eta, max_eta = fs[1], fs[2], fs[3], fs[5], fs[6], fs[7]
    damped, max_iter = arrays[2].shape[0] > 0, int(fs[8])
    s0 = _dot(dq, r0)
    s1 = _dot(dq, r1)
    if s0 == 0.0 or not np.isfinite(s1) or abs(s1) <= ls_tol * abs(s0):
        return 1.0
    eta, s = 1.0, s1
    lo, s_lo, hi, s_hi = 0.0, s0, 1.0, s1
    for _ in range(max_iter):
        trial = line_search_trial(lo, s_lo, hi, s_hi, s0, s1, min_eta, max_eta)
        if np.isnan(trial) or trial == eta:
            break
        _move(arrays, dq, trial - eta, c_c, c_m)
        failed = _evaluate(evaluate, groups, arrays, f_el, alpha, damped, rt)
        s_new = _dot(dq, rt) if failed == 0 else np.nan
        if not np.isfinite(s_new):
            _move(arrays, dq, eta - trial, c_c, c_m)
            _evaluate(evaluate, groups, arrays, f_el, alpha, damped, rt)
            break
        eta, s = trial, s_new
        r1[:] = rt
        if abs(s) <= ls_tol * abs(s0):
            break
        stop, lo, s_lo, hi, s_hi = line_search_bracket(lo, s_lo, hi, s_hi, s0, s1, eta, s)
        if stop:
            break
    return eta


@inner(inline="always")  # takes kernels: inlined, so they are not run-time values
def newton_hht(evaluate, assemble, groups, arrays, fs, ints):
    """Newton iterations of a Newmark/HHT step from the trial state in `arrays`.

    arrays: (M, K_lin, C (or empty), A0 = c_m M + s (K_lin + c_c C), P, P_n, G_n, q, v, a,
    f_d, F, norms, K, scale, f_el, r, r_new, r_trial, dq, LU row ends, q_n, v_n, a_n, T_f
    (indptr, indices, data), U, V): q, v, a (trial) start from the predictor of the committed
    q_n, v_n, a_n; f_d, F are those of the final state and, when it converged, U = T_f q and
    V = T_f v. fs: (dt, c_c, c_m, alpha, tol, ls_tol, ls_min_eta, ls_max_eta, ls_max_iter,
    pivot_tol); ints: (test kind of `TESTS`, max_iter, line search). Returns (status,
    iterations).
    """
    c_c, c_m, alpha, tol, pivot_tol = fs[1], fs[2], fs[3], fs[4], fs[9]
    kind, max_iter, search = ints[0], ints[1], ints[2]
    a0, norms, k, scale = arrays[3], arrays[12], arrays[13], arrays[14]
    f_el, r, r_new, r_trial, dq = arrays[15], arrays[16], arrays[17], arrays[18], arrays[19]
    last = arrays[20]
    damped = arrays[2].shape[0] > 0
    s = 1.0 + alpha
    _predict(arrays, fs[0])
    if _evaluate(evaluate, groups, arrays, f_el, alpha, damped, r) != 0:
        return ELEMENT_FAILED, 0
    for it in range(1, max_iter + 1):
        k[:, :] = a0
        assemble(groups, s, s * c_c, k)
        if lu_solve(k, r, scale, pivot_tol, dq, last) != 0:
            return SINGULAR, it
        _move(arrays, dq, 1.0, c_c, c_m)
        if _evaluate(evaluate, groups, arrays, f_el, alpha, damped, r_new) != 0:
            return ELEMENT_FAILED, it
        if search:
            eta = _line_search(evaluate, groups, arrays, f_el, fs, dq, r, r_new, r_trial)
            for i in range(len(dq)):
                dq[i] *= eta
        if not _finite(r_new):
            return NOT_FINITE, it
        if kind == 0:
            norm = math.sqrt(_dot(dq, dq))
        elif kind == 1:
            norm = math.sqrt(_dot(r_new, r_new))
        else:
            norm = 0.5 * abs(_dot(dq, r))
        norms[it - 1] = norm
        if norm <= tol:
            csr_product(arrays[24], arrays[25], arrays[26], arrays[7], arrays[27], 1.0, False)
            csr_product(arrays[24], arrays[25], arrays[26], arrays[8], arrays[28], 1.0, False)
            return CONVERGED, it
        if not np.isfinite(norm):
            return DIVERGED, it
        r[:] = r_new
    return NOT_CONVERGED, max_iter


# ---------------------------------------------------------------------- generated module
_HEAD = '''"""Generated by fem.compiled_newton for one combination of element kernels."""
from fem.compiled_newton import gather, newton_hht, scatter_matrix, scatter_vector
from fem.jit import inner, kernel
'''
_STEP = '''

@kernel
def step(groups, arrays, fs, ints):
    return newton_hht(evaluate, assemble, groups, arrays, fs, ints)
'''


def _source(kernels) -> str:
    lines = [_HEAD, f"# {__name__}: {_file_digest(sys.modules[__name__])}"]  # the inlined loop
    for i, k in enumerate(kernels):
        module = k.py_func.__module__
        # the step links the kernels' code in and numba checks only this file's time stamp:
        # a changed kernel module (a plug-in's, say) must give another file
        lines += [f"# {module}: {_file_digest(sys.modules[module])}",
                  f"from {module} import {k.py_func.__name__} as kernel_{i}"]
    lines += ["", "", "@inner", "def evaluate(groups, q, v, f_el):"]
    for i in range(len(kernels)):
        lines += [f"    g = groups[{i}]",
                  "    gather(g[0], g[1], g[2], q, g[3])",
                  "    gather(g[0], g[1], g[2], v, g[4])",
                  f"    if kernel_{i}(g[3], g[4], g[5]) != 0:",
                  f"        return {i + 1}",
                  "    scatter_vector(g[0], g[1], g[2], g[6], f_el)"]
    lines += ["    return 0", "", "", "@inner", "def assemble(groups, c_k, c_c, out):"]
    for i in range(len(kernels)):
        lines += [f"    g = groups[{i}]",
                  "    scatter_matrix(g[0], g[1], g[2], g[7], g[8], c_k, c_c, out)"]
    return "\n".join(lines + ["    return"]) + "\n" + _STEP


def _file_digest(module) -> str:
    path = getattr(module, "__file__", None)
    try:
        return hashlib.sha1(Path(path).read_bytes()).hexdigest()[:16]
    except (TypeError, OSError):
        return "unknown"


_modules: dict = {}


def step_function(kernels: tuple):
    """The compiled step calling `kernels` (one per nonlinear group, in order), generated
    and imported once per combination; None when a kernel is not importable by name."""
    if kernels in _modules:
        return _modules[kernels]
    for k in kernels:
        func = getattr(k, "py_func", None)
        module = sys.modules.get(getattr(func, "__module__", None))
        if func is None or getattr(module, func.__name__, None) is not k:
            _modules[kernels] = None
            return None
    source = _source(kernels)
    name = "fem_step_" + hashlib.sha1(source.encode()).hexdigest()[:16]
    try:
        path = _write_generated(name, source)
    except OSError as exc:  # a full disk, no writable folder: the step in Python
        cache_trouble("cannot hold the generated step module", exc)
        _modules[kernels] = None
        return None
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    _modules[kernels] = module.step
    return module.step


def _write_generated(name: str, source: str) -> Path:
    """The file of the generated module `name`, written unless it holds `source`."""
    path = _generated_folder() / f"{name}.py"
    if not path.is_file() or path.read_text(encoding="utf-8") != source:
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        try:
            tmp.write_text(source, encoding="utf-8")
            tmp.replace(path)  # atomic: parallel study workers may write it at the same time
        finally:
            tmp.unlink(missing_ok=True)
    return path


def _generated_folder() -> Path:
    for base in (Path(numba.config.CACHE_DIR or tempfile.gettempdir()),
                 Path(tempfile.gettempdir()) / "fem"):
        folder = base / "generated"
        try:
            folder.mkdir(parents=True, exist_ok=True)
            return folder
        except OSError:
            continue
    raise OSError("fem.compiled_newton: no writable folder for the generated step module")


# ---------------------------------------------------------------------- the model's side
class DenseSystem:
    """What the compiled step needs of a domain that does not change between steps: dense
    M and K of the linear groups, and per nonlinear group the map G from the reduced DOFs to
    its element DOFs (CSR) and its u, v buffers. `None` from `for_domain` when the domain
    does not qualify."""

    def __init__(self, domain, groups):
        n = domain.nfree
        self.groups = groups  # no reference to the domain: it is the cache's weak key
        self.mass = domain.mass_matrix().toarray()
        self.k_linear = domain.matrix(domain.linear_stiffness_data()).toarray()
        t_f = sp.csr_matrix(domain.dofmap.T_f)
        full = operator(t_f)
        self.t_f = (full.indptr, full.indices, full.data)
        self.maps = []
        for g in groups:
            idx = domain.group_dofs[domain.groups.index(g)]
            g_map = t_f[idx.ravel()].tocsr()
            g_map.sort_indices()
            self.maps.append((g_map.indptr.astype(np.int64), g_map.indices.astype(np.int64),
                              g_map.data.astype(float), np.empty(idx.shape), np.empty(idx.shape)))
        # K, scale, f_el, r, r_new, r_trial, dq, and the LU's row ends
        self.work = (np.empty((n, n)), *(np.empty(n) for _ in range(6)),
                     np.empty(n, np.int64))
        self._norms = np.empty(0)
        self._constant_key = None

    def norms(self, max_iter: int) -> np.ndarray:
        """The buffer of a solve's norms (`max_iter` long)."""
        if len(self._norms) != max_iter:
            self._norms = np.empty(max_iter)
        return self._norms

    @staticmethod
    def for_domain(domain):
        cached = _systems.get(domain)
        if cached is None:
            cached = _systems[domain] = _Qualification(domain)
        return cached.system

    def constant(self, c_m: float, s: float, c_c: float, damping) -> tuple:
        """(A0, C or empty): the constant part c_m M + s (K_lin + c_c C) of the effective
        tangent, kept while the coefficients and the damping matrix object are unchanged."""
        key = (c_m, s, c_c)
        if self._constant_key != key or self._damping is not damping:
            c = damping.toarray() if damping is not None else np.empty((0, 0))
            a0 = c_m * self.mass + s * self.k_linear
            if damping is not None:
                a0 += (s * c_c) * c
            self._constant, self._constant_key, self._damping = (a0, c), key, damping
        return self._constant


class _Qualification:
    """A domain's `DenseSystem`, or None and the reason (`reason`)."""

    def __init__(self, domain):
        self.system, self.reason = None, None
        nonlinear = [g for g in domain.groups if not g.linear]
        without = [g.type_name for g in nonlinear
                   if not callable(getattr(g, "compiled_update", None))]
        if domain.imposed_vectors:
            self.reason = "imposed displacements"
        elif domain.nfree == 0 or domain.nfree > DENSE_LIMIT:
            self.reason = f"{domain.nfree} free DOFs (compiled: 1 to {DENSE_LIMIT})"
        elif any(g.damping() is not None for g in domain.groups if g.linear):
            self.reason = "a linear element type with a velocity-dependent force"
        elif without:
            self.reason = f"element type {without[0]!r} has no compiled_update"
        else:
            self.system = DenseSystem(domain, nonlinear)


def reason_not_compiled(domain) -> str | None:
    """Why the steps of `domain` cannot run compiled whatever the algorithm (None: they can,
    with `Newmark`/`HHT`, Rayleigh or no damping and plain Newton)."""
    DenseSystem.for_domain(domain)
    return _systems[domain].reason


_systems: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def run_step(newton, integrator, terms) -> int | None:
    """Newton's iterations of the step `integrator` has just predicted, compiled; the number
    of iterations, or None when the step must run on the Python path (`Newton.step`).
    `terms`: the integrator's ``compiled_terms()``."""
    domain = integrator.domain
    system = DenseSystem.for_domain(domain)
    if system is None:
        return None
    groups, kernels = [], []
    for g, g_map in zip(system.groups, system.maps, strict=True):
        update = g.compiled_update()
        if update is None:
            return None
        kernel, args, force, stiffness, damping = update
        kernels.append(kernel)
        groups.append((*g_map, args, force, stiffness,
                       _NO_DAMPING if damping is None else damping))
    step = step_function(tuple(kernels))
    if step is None:
        return None
    dt, c_c, c_m, alpha, p, p_n, g_n, damping = terms
    a0, c_damping = system.constant(c_m, 1.0 + alpha, c_c, damping)
    tr, c = domain.trial, domain.committed
    test, search = newton.test, newton.line_search
    f_d, f = np.empty(domain.nfree), np.empty(domain.nfree)
    u_full, v_full = np.empty(domain.nall), np.empty(domain.nall)
    norms = system.norms(test.max_iter)
    searched = (0.5, 0.1, 10.0, 0.0) if search is None else (
        search.tolerance, search.min_eta, search.max_eta, float(search.max_iter))
    status, its = step(tuple(groups),
                       (system.mass, system.k_linear, c_damping, a0, p, p_n, g_n, tr.q, tr.qd,
                        tr.qdd, f_d, f, norms, *system.work, c.q, c.qd, c.qdd, *system.t_f,
                        u_full, v_full),
                       (dt, c_c, c_m, alpha, test.tol, *searched, PIVOT_TOLERANCE),
                       (TESTS[type(test).__name__], test.max_iter, search is not None))
    if status != CONVERGED:
        return None
    test.norms = norms[:its].tolist()
    domain.set_full_trial(u_full, v_full)
    integrator.set_trial_forces(f_d, f)
    return its


_NO_DAMPING = np.empty((0, 0, 0))
