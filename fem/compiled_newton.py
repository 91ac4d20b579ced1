"""A whole Newton step of a small dynamic model in one compiled call.

For a model of up to `fem.linsolve.DENSE_LIMIT` free DOFs without imposed displacements,
integrated by `Newmark` / `HHT` (the integrator's ``compiles``) with plain Newton, with or
without its `LineSearch`, and a test with a compiled norm (``compiled_norm()``: `NormDispIncr`,
`NormUnbalance`, `EnergyIncr`), whose nonlinear element groups all provide a compiled update
(``compiled_update``, below), the iterations of a step - the predictor, element updates,
assembly of the unbalance and of the effective tangent into a dense matrix, LU with partial
pivoting and the pivot test of `fem.linsolve`, the line search, the convergence test - run in
one compiled call. Python keeps the model, the loads, the fallbacks, the commit and the
recording. The formulas (predictor, corrector, unbalance, the effective tangent's constant
part, the norms, the line search's decisions) are `fem.step_formulas`', the functions the
Python hooks call too, and the iteration is that of `fem.algorithms.Newton`: results agree to
round-off (the dense assembly and LU add in another order). A step the compiled loop cannot
finish (no convergence, an element that fails, a singular or non-finite system) is handed
back, and `Newton.step` runs it again on the Python hooks, whose error names the DOF and the
elements, or whose fallbacks take over.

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
The step's data are named tuples (`Group`, `System`, `Step`, `Trial`, `Work`, `Settings`).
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
from types import SimpleNamespace

import numba
import numpy as np

from fem import step_formulas as formulas
from fem.assembler import csr_product, operator
from fem.jit import cache_trouble, inner, record
from fem.linsolve import DENSE_LIMIT, PIVOT_TOLERANCE, lu_factor, lu_substitute
from fem.scipy_sparse import sp
from fem.step_formulas import (
    convergence_norm,
    dot,
    effective_constant,
    hht_unbalance,
    newmark_correct,
    newmark_predict,
    search_start,
    search_took,
    search_trial,
)

# results of `newton_hht`
CONVERGED, NOT_CONVERGED, ELEMENT_FAILED, SINGULAR, NOT_FINITE, DIVERGED = range(6)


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
def lu_solve(a, b, scale, tol, x, last, piv):
    """x = a^-1 b by `fem.linsolve.lu_factor` (a overwritten; `scale`, and `last` and `piv`
    (int64), work arrays) and `lu_substitute`. 0: solved; 1: an entry of a is not finite; 2: a
    pivot fails the test of `fem.linsolve`; 3: x is not finite."""
    status = lu_factor(a, scale, tol, piv, last)
    if status != 0:
        return status
    x[:] = b
    lu_substitute(a, piv, last, x)
    for k in range(len(x)):
        if not np.isfinite(x[k]):
            return 3
    return 0


# ---------------------------------------------------------------------- the step's data
# built by name (`fem.jit.record`'s plain()), named again in the generated step
GroupMap = record("GroupMap", "indptr indices coef u v", """A nonlinear element group's CSR map G
(n d, nfree) from the reduced DOFs to its element DOFs and the elements' u, v (n, d).""")
Group = record("Group", "map args force stiffness damping", """A nonlinear element group: its
`GroupMap`, its kernel's args, and the arrays its kernel writes: force (n, d), stiffness and
damping dF/dv (n, d, d; damping empty: none).""")
System = record("System", "mass k_linear damping a0 t_indptr t_indices t_data gtg", """Dense M
and K of the linear groups, C (empty: no damping), the constant part A0 = c_m M + s (K_lin +
c_c C) of the effective tangent, T_f (CSR) to the full vectors, and on a condensed interface
(`InterfaceSystem`) G^T G, G = K_bb^-1 K_bi (empty: the whole system).""")
Step = record("Step", "p p_n g_n q_n v_n a_n zz zr gz", """The step's load P, and P_n, G_n =
f_d + F and q, v, a of the committed state; on a condensed interface z.z, z.r_b0 and G^T z, z =
K_bb^-1 r_b0 (`interior_norm`).""")
Trial = record("Trial", "q v a f_d f u_full v_full", """The trial state (the domain's arrays,
from the predictor on) and what the step leaves of it: f_d = C v, F of the final state and,
when it converged, U = T_f q, V = T_f v.""")
Work = record("Work", "k scale last piv f_el inertia r r_new r_trial dq norms", """Work arrays:
the effective tangent K (LU in place), the LU's column scales, row ends and pivots, f_el = G^T f,
M a, the unbalances before, after and at a line-search trial, the increment, and each
iteration's norm.""")
Settings = record("Settings", "dt c_c c_m alpha test tol max_iter search ls_tolerance "
                   "ls_min_eta ls_max_eta ls_max_iter pivot_tolerance", """The integrator's dt,
c_c, c_m, alpha; the convergence test (its norm's code in `fem.step_formulas`, tolerance,
iteration limit); whether to search and the line search's settings; the pivot test of
`fem.linsolve`.""")


@inner
def _unbalance(system, step, trial, work, alpha, r):
    """F = K_lin q + f_el, f_d = C v, M a, and the unbalance r of `fem.step_formulas`."""
    m, k_lin, c = system.mass, system.k_linear, system.damping
    q, v, a, f_d, f, f_el, inertia = (trial.q, trial.v, trial.a, trial.f_d, trial.f, work.f_el,
                                      work.inertia)
    damped = c.shape[0] > 0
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
        inertia[i] = ma
    hht_unbalance(step.p, f_d, f, step.p_n, step.g_n, inertia, alpha, r)


@inner
def _move(trial, dq, eta, settings):
    """The integrator's corrector by eta dq, in place."""
    newmark_correct(trial.q, trial.v, trial.a, dq, eta, settings.c_c, settings.c_m, trial.q,
                    trial.v, trial.a)


@inner
def _finite(x):
    for i in range(len(x)):
        if not np.isfinite(x[i]):
            return False
    return True


@inner(inline="always")  # takes kernels: inlined, so they are not run-time values
def _evaluate(evaluate, groups, system, step, trial, work, settings, r):
    """Element updates at the trial state and the unbalance into r; 0, or the failing group
    index + 1."""
    work.f_el[:] = 0.0
    failed = evaluate(groups, trial.q, trial.v, work.f_el)
    if failed == 0:
        _unbalance(system, step, trial, work, settings.alpha, r)
    return failed


@inner(inline="always")  # takes kernels: inlined, so they are not run-time values
def _line_search(evaluate, groups, system, step, trial, work, settings):
    """`fem.algorithms.LineSearch.search` after the full step work.dq from the unbalance
    work.r to work.r_new: returns eta (the state is there, its unbalance in work.r_new)."""
    dq, r_new, r_trial = work.dq, work.r_new, work.r_trial
    tolerance = settings.ls_tolerance
    search, state = search_start(dot(dq, work.r), dot(dq, r_new), tolerance)
    if not search:
        return 1.0
    for _ in range(settings.ls_max_iter):
        eta = search_trial(state, settings.ls_min_eta, settings.ls_max_eta)
        if np.isnan(eta):
            break
        _move(trial, dq, eta - state.eta, settings)
        failed = _evaluate(evaluate, groups, system, step, trial, work, settings, r_trial)
        verdict, new = search_took(state, eta, dot(dq, r_trial) if failed == 0 else np.nan,
                                   tolerance)
        if verdict == formulas.NOT_FINITE:
            _move(trial, dq, state.eta - eta, settings)
            _evaluate(evaluate, groups, system, step, trial, work, settings, r_trial)
            break
        state = new
        r_new[:] = r_trial
        if verdict == formulas.ACCEPTED:
            break
    return state.eta


@inner
def interior_norm(kind, norm, dq, r, it, gtg, step):
    """The test's norm of the whole system's increment and unbalance, from `norm`, that of the
    interface's dq and r, when plain Newton iterates on a condensed interface
    (`fem.interface_newton`: with eta = 1 the interior increment is dq_b = z - G dq at the
    first iteration and -G dq after it, the interior unbalance r_b0 before the first increment
    and 0 after any; the interface's r is the whole's less h = K_ib z, and G^T r_b0 = h, the
    linear part being symmetric). `norm` itself when `gtg` is empty (the whole system)."""
    if gtg.shape[0] == 0:
        return norm
    if kind == formulas.NORM_DISP_INCR:
        sq = norm * norm
        for i in range(len(dq)):
            s = 0.0
            for j in range(len(dq)):
                s += gtg[i, j] * dq[j]
            sq += dq[i] * s
        if it == 1:
            sq += step.zz - 2.0 * dot(step.gz, dq)
        return math.sqrt(max(sq, 0.0))
    if kind == formulas.ENERGY_INCR and it == 1:
        return 0.5 * abs(dot(dq, r) + step.zr)
    return norm


@inner(inline="always")  # takes kernels: inlined, so they are not run-time values
def newton_hht(evaluate, assemble, groups, system, step, trial, work, settings):
    """Newton iterations of a Newmark/HHT step (`System`, `Step`, `Trial`, `Work`, `Settings`):
    the predictor from the committed state, then iterations until the test's norm is within
    its tolerance. Returns (status, iterations)."""
    c_c, alpha, tol = settings.c_c, settings.alpha, settings.tol
    k, r, r_new, dq = work.k, work.r, work.r_new, work.dq
    s = 1.0 + alpha
    newmark_predict(step.q_n, step.v_n, step.a_n, settings.dt, trial.q, trial.v, trial.a)
    if _evaluate(evaluate, groups, system, step, trial, work, settings, r) != 0:
        return ELEMENT_FAILED, 0
    for it in range(1, settings.max_iter + 1):
        k[:, :] = system.a0
        assemble(groups, s, s * c_c, k)
        if lu_solve(k, r, work.scale, settings.pivot_tolerance, dq, work.last, work.piv) != 0:
            return SINGULAR, it
        _move(trial, dq, 1.0, settings)
        if _evaluate(evaluate, groups, system, step, trial, work, settings, r_new) != 0:
            return ELEMENT_FAILED, it
        if settings.search:
            eta = _line_search(evaluate, groups, system, step, trial, work, settings)
            for i in range(len(dq)):
                dq[i] *= eta
        if not _finite(r_new):
            return NOT_FINITE, it
        norm = interior_norm(settings.test, convergence_norm(settings.test, dq, r, r_new), dq,
                             r, it, system.gtg, step)
        work.norms[it - 1] = norm
        if norm <= tol:
            csr_product(system.t_indptr, system.t_indices, system.t_data, trial.q,
                        trial.u_full, 1.0, False)
            csr_product(system.t_indptr, system.t_indices, system.t_data, trial.v,
                        trial.v_full, 1.0, False)
            return CONVERGED, it
        if not np.isfinite(norm):
            return DIVERGED, it
        r[:] = r_new
    return NOT_CONVERGED, settings.max_iter


# ---------------------------------------------------------------------- generated module
_HEAD = '''"""Generated by fem.compiled_newton for one combination of element kernels."""
from fem.compiled_newton import (Group, GroupMap, Settings, Step, System, Trial, Work,
                                 gather, newton_hht, scatter_matrix, scatter_vector)
from fem.jit import inner, kernel
'''
_STEP = '''

@kernel
def step(groups, system, loads, trial, work, settings):
    return newton_hht(evaluate, assemble, groups, System(*system), Step(*loads),
                      Trial(*trial), Work(*work), Settings(*settings))
'''


def _source(kernels) -> str:
    lines = [_HEAD] + [f"# {m.__name__}: {_file_digest(m)}"  # the inlined loop
                       for m in (sys.modules[__name__], formulas)]
    for i, k in enumerate(kernels):
        module = k.py_func.__module__
        # the step links the kernels' code in and numba checks only this file's time stamp:
        # a changed kernel module (a plug-in's, say) must give another file
        lines += [f"# {module}: {_file_digest(sys.modules[module])}",
                  f"from {module} import {k.py_func.__name__} as kernel_{i}"]
    lines += ["", "", "@inner", "def evaluate(groups, q, v, f_el):"]
    for i in range(len(kernels)):
        lines += [f"    g = Group(*groups[{i}])",
                  "    m = GroupMap(*g.map)",
                  "    gather(m.indptr, m.indices, m.coef, q, m.u)",
                  "    gather(m.indptr, m.indices, m.coef, v, m.v)",
                  f"    if kernel_{i}(m.u, m.v, g.args) != 0:",
                  f"        return {i + 1}",
                  "    scatter_vector(m.indptr, m.indices, m.coef, g.force, f_el)"]
    lines += ["    return 0", "", "", "@inner", "def assemble(groups, c_k, c_c, out):"]
    for i in range(len(kernels)):
        lines += [f"    g = Group(*groups[{i}])",
                  "    m = GroupMap(*g.map)",
                  "    scatter_matrix(m.indptr, m.indices, m.coef, g.stiffness, g.damping, c_k, "
                  "c_c, out)"]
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
        full = operator(sp.csr_matrix(domain.dofmap.T_f))
        self.t_f = (full.indptr, full.indices, full.data)
        self.maps = group_maps(domain, groups, None)
        self.n = n
        self._work = self.norms = None
        self._system_key = self._settings_key = None

    def work(self, max_iter: int) -> tuple:
        """The `Work` arrays (`Work.plain`), `norms` (the iterations' norms) `max_iter` long."""
        if self._work is None or len(self.norms) != max_iter:
            n = self.n
            self.norms = np.empty(max_iter)
            self._work = Work.plain(
                k=np.empty((n, n)), scale=np.empty(n), last=np.empty(n, np.int64),
                piv=np.empty(n, np.int64), f_el=np.empty(n), inertia=np.empty(n),
                r=np.empty(n), r_new=np.empty(n), r_trial=np.empty(n), dq=np.empty(n),
                norms=self.norms)
        return self._work

    def settings(self, dt: float, c_c: float, c_m: float, alpha: float, test, search) -> tuple:
        """The `Settings` (`Settings.plain`) of the integrator's coefficients, a convergence
        test with a compiled norm and a `LineSearch` or None; kept while they are unchanged
        (the line search's own settings are read when it is first seen)."""
        key = (dt, c_c, c_m, alpha, test.kind, test.tol, test.max_iter, search)
        if key != self._settings_key:
            ls = search or _NO_SEARCH
            self._settings = Settings.plain(
                dt=dt, c_c=c_c, c_m=c_m, alpha=alpha, test=test.kind, tol=test.tol,
                max_iter=test.max_iter, search=search is not None, ls_tolerance=ls.tolerance,
                ls_min_eta=ls.min_eta, ls_max_eta=ls.max_eta, ls_max_iter=ls.max_iter,
                pivot_tolerance=PIVOT_TOLERANCE)
            self._settings_key = key
        return self._settings

    @staticmethod
    def for_domain(domain):
        cached = _systems.get(domain)
        if cached is None:
            cached = _systems[domain] = _Qualification(domain)
        return cached.system

    def system(self, c_m: float, s: float, c_c: float, damping) -> tuple:
        """The `System` (`System.plain`) with A0 = c_m M + s (K_lin + c_c C), kept while the
        coefficients and the damping matrix object are unchanged."""
        key = (c_m, s, c_c)
        if self._system_key != key or self._damping is not damping:
            c = damping.toarray() if damping is not None else None
            a0 = effective_constant(self.mass, self.k_linear, c, c_m, s, c_c)
            self._system = System.plain(
                mass=self.mass, k_linear=self.k_linear,
                damping=c if c is not None else np.empty((0, 0)), a0=a0,
                t_indptr=self.t_f[0], t_indices=self.t_f[1], t_data=self.t_f[2],
                gtg=_EMPTY_MATRIX)
            self._system_key, self._damping = key, damping
        return self._system


def group_maps(domain, groups, columns) -> list:
    """The `GroupMap` of each of `groups`: the CSR map from the reduced DOFs (or those of
    `columns`, in their order) to the group's element DOFs."""
    t_f = sp.csr_matrix(domain.dofmap.T_f)
    if columns is not None:
        t_f = t_f[:, columns]
    maps = []
    for g in groups:
        idx = domain.group_dofs[domain.groups.index(g)]
        g_map = t_f[idx.ravel()].tocsr()
        g_map.sort_indices()
        maps.append(GroupMap.plain(
            indptr=g_map.indptr.astype(np.int64), indices=g_map.indices.astype(np.int64),
            coef=g_map.data.astype(float), u=np.empty(idx.shape), v=np.empty(idx.shape)))
    return maps


class InterfaceSystem(DenseSystem):
    """The compiled step's data for plain Newton on a condensed interface
    (`fem.interface_newton`, at most `DENSE_LIMIT` DOFs): the nonlinear groups' maps from the
    interface DOFs and, per condensed part, the interface problem as a `System` with no mass
    or damping of its own. With the step's interior solve z = K_bb^-1 r_b0 and h = K_ib z,
    an iteration on the interface solves for the root of r(q) = R - S0 q - s f_nl(q), S0 =
    A_ii - W, R = r_i0 - h + S0 q_0 + s f_nl(q_0), from the predictor q_0: the iterations of
    `InterfaceNewton._iterate` without a line search (c = 0 after the first increment), so
    K_lin = S0 / s, A0 = S0, P = R / s and P_n = G_n = 0; `interior_norm` adds the interior's
    share to the test's norm."""

    def __init__(self, domain, groups, interface):
        self.groups = groups
        self.maps = group_maps(domain, groups, interface)
        self.n = len(interface)
        self._work = self.norms = None
        self._settings_key = None
        self._zero = np.zeros((self.n, self.n))
        self._parts: list = []  # (S0, s, System), the last few

    def system(self, s0: np.ndarray, s: float, g: np.ndarray) -> tuple:
        """The `System` of interface matrix S0 (kept as the same array object while its
        condensed part is) and scale s; `g` is G = K_bb^-1 K_bi."""
        for a, scale, system in self._parts:
            if a is s0 and scale == s:
                return system
        system = System.plain(
            mass=self._zero, k_linear=s0 / s, damping=_EMPTY_MATRIX, a0=s0,
            t_indptr=_NO_ROWS, t_indices=_NO_INDICES, t_data=_NO_DATA, gtg=g.T @ g)
        self._parts = [(s0, s, system), *self._parts[:2]]
        return system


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
    `terms`: the integrator's ``compiled_terms()``; `newton.test` has a compiled norm
    (``compiled_norm()``, checked by `Newton.step`)."""
    domain = integrator.domain
    system = DenseSystem.for_domain(domain)
    if system is None:
        return None
    dt, c_c, c_m, alpha, p, p_n, g_n, damping = terms
    tr, c = domain.trial, domain.committed
    n = domain.nfree
    f_d, f, u_full, v_full = np.empty(n), np.empty(n), np.empty(domain.nall), np.empty(domain.nall)
    its = run(newton, system, system.system(c_m, 1.0 + alpha, c_c, damping),
              Step.plain(p=p, p_n=p_n, g_n=g_n, q_n=c.q, v_n=c.qd, a_n=c.qdd, zz=0.0, zr=0.0,
                         gz=_NO_DATA),
              Trial.plain(q=tr.q, v=tr.qd, a=tr.qdd, f_d=f_d, f=f, u_full=u_full,
                          v_full=v_full), (dt, c_c, c_m, alpha))
    if its is not None:
        domain.set_full_trial(u_full, v_full)
        integrator.set_trial_forces(f_d, f)
    return its


def run(newton, dense: DenseSystem, system: tuple, step: tuple, trial: tuple,
        coefficients: tuple) -> int | None:
    """The compiled step of `dense`'s groups on `system`, `step` and `trial` (plain tuples of
    the records), `coefficients` (dt, c_c, c_m, alpha): the iterations, the norms in
    `newton.test`; None when a group has no compiled update now, when the step module cannot
    be made or when the step does not converge."""
    groups, kernels = [], []
    for g, g_map in zip(dense.groups, dense.maps, strict=True):
        update = g.compiled_update()
        if update is None:
            return None
        kernel, args, force, stiffness, damping = update
        kernels.append(kernel)
        groups.append(Group.plain(map=g_map, args=args, force=force, stiffness=stiffness,
                                  damping=_NO_DAMPING if damping is None else damping))
    function = step_function(tuple(kernels))
    if function is None:
        return None
    test = newton.test
    status, its = function(tuple(groups), system, step, trial, dense.work(test.max_iter),
                           dense.settings(*coefficients, test, newton.line_search))
    if status != CONVERGED:
        return None
    test.norms = dense.norms[:its].tolist()
    return its


_NO_DAMPING = np.empty((0, 0, 0))
_EMPTY_MATRIX = np.empty((0, 0))
_NO_ROWS, _NO_INDICES, _NO_DATA = np.zeros(1, np.int64), np.empty(0, np.int64), np.empty(0)
_NO_SEARCH = SimpleNamespace(tolerance=0.8, min_eta=0.1, max_eta=10.0, max_iter=0)  # unused
