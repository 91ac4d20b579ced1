"""Sparse LU candidates on the effective tangent of the k x k x S grid building (by hand).

    .venv/bin/python bench/sparse_solvers.py [--sizes 2x1,8x5,16x5] [--rounds 7]

For each size: `fem.models.grid_building` (native triple_fp bearings, constant fast friction),
static gravity, three steps of El Centro 180 x 2.15 (Newmark, dt 0.005 s), then the effective
tangent K_eff = c_m M + K + c_c C_T of the last iteration (unsymmetric: the bearings' Bouc-Wen
tangents). Each candidate factorizes it and solves one right-hand side (CPU time,
`time.process_time`, all threads: the machine is shared, wall time mostly measures the
others' load); what a candidate
computes once per sparsity pattern (ordering, symbolic analysis) is timed apart ("once"), the
per-iteration part ("per iteration") is the median over `rounds` rounds, the candidates
interleaved within each round (the machine is shared: ratios within a round are what to read).
"rel. residual" is |K x - b| / |b| of the candidate's solution. Optional candidates (kvxopt's
KLU and UMFPACK, pypardiso, PyKLU) are skipped when not installed.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla


def tangent(bays: int, storeys: int) -> sp.csc_matrix:
    """K_eff of the building after gravity and three earthquake steps."""
    from fem.integrators.newmark import Newmark
    from fem.models.buildings import G
    from fem.models.grid_building import build_grid_building
    from fem.models.ground_motions import el_centro

    from fem.transient import TransientAnalysis, static_gravity

    model = build_grid_building(bays, storeys).model
    static_gravity(model, steps=1, patterns=["gravity"])
    model.uniform_excitation("x", el_centro("180").scaled(2.15), g=G)
    analysis = TransientAnalysis(model, Newmark())
    analysis.analyze(steps=3, dt=0.005)
    k = analysis.integrator.form_tangent()
    k = sp.csc_matrix(getattr(k, "k", k))
    k.sort_indices()
    return k


def superlu(**options):
    def once(k):
        return None

    def each(k, state, b):
        return spla.splu(k, **options).solve(b)
    return once, each


SYMMETRIC = dict(diag_pivot_thresh=0.01, options={"SymmetricMode": True})


def superlu_ordered_once(k):
    """SuperLU's MMD on A^T + A once; then NATURAL on the symmetrically permuted matrix."""
    perm = spla.splu(k, permc_spec="MMD_AT_PLUS_A", **SYMMETRIC).perm_c
    return perm, np.argsort(perm)


def superlu_ordered_each(k, state, b):
    perm, inverse = state
    lu = spla.splu(k[perm][:, perm].tocsc(), permc_spec="NATURAL", **SYMMETRIC)
    return lu.solve(b[perm])[inverse]


def fem_solver(c_library: bool = True):
    """fem.linsolve; `c_library` False: UMFPACK through kvxopt's Python API (before)."""
    import fem.linsolve as linsolve

    linsolve.load_umfpack()

    def run(fn, *args):
        saved = linsolve._UMFPACK_C
        if not c_library:
            linsolve._UMFPACK_C = None
        try:
            return fn(*args)
        finally:
            linsolve._UMFPACK_C = saved

    def first(k):
        solver = linsolve.LinearSolver()
        solver.solve(k.tocsr(), np.ones(k.shape[0]))
        return solver

    def again(k, solver, b):
        k = k.tocsr()
        solver.reset()  # forget the values: a numeric factorization, not the cached one
        return solver.solve(k, b)
    return (lambda k: run(first, k)), (lambda k, solver, b: run(again, k, solver, b))


def kvxopt_candidate(module_name):
    from kvxopt import matrix, spmatrix

    module = __import__(f"kvxopt.{module_name}", fromlist=[module_name])

    def once(k):
        cols = np.repeat(np.arange(k.shape[0]), np.diff(k.indptr))
        a = spmatrix(k.data.tolist(), k.indices.tolist(), cols.tolist(), k.shape)
        return a, module.symbolic(a)

    def each(k, state, b):
        a, symbolic = state
        a.V = matrix(k.data)  # same pattern, same (CSC) order
        numeric = module.numeric(a, symbolic)
        x = matrix(b)
        module.solve(a, numeric, x) if module_name == "umfpack" else \
            module.solve(a, symbolic, numeric, x)
        return np.array(x).ravel()
    return once, each


def pardiso_candidate():
    import pypardiso

    def once(k):
        solver = pypardiso.PyPardisoSolver(mtype=11)
        csr = k.tocsr()
        csr.sort_indices()
        solver.set_phase(11)
        solver._call_pardiso(csr, np.zeros(k.shape[0]))
        return solver, csr

    def each(k, state, b):
        solver, csr = state
        csr.data[:] = k.tocsr().data
        solver.set_phase(22)
        solver._call_pardiso(csr, b)
        solver.set_phase(33)
        return solver._call_pardiso(csr, b).ravel()
    return once, each


def pyklu_candidate():
    from PyKLU import Klu

    def once(k):
        return None

    def each(k, state, b):
        return Klu(k).solve(b)
    return once, each


def candidates() -> dict:
    out = {
        "fem.linsolve (this branch: UMFPACK's C library above 500 eq.)": fem_solver(),
        "fem.linsolve, UMFPACK through kvxopt's API above 500 eq. (before)":
            fem_solver(c_library=False),
        "SuperLU MMD_AT_PLUS_A, each time": superlu(permc_spec="MMD_AT_PLUS_A", **SYMMETRIC),
        "SuperLU NATURAL (domain order)": superlu(permc_spec="NATURAL", **SYMMETRIC),
        "SuperLU COLAMD (scipy default)": superlu(),
        "SuperLU, MMD order once": (superlu_ordered_once, superlu_ordered_each),
    }
    for name, make in (("KLU (kvxopt), symbolic once", lambda: kvxopt_candidate("klu")),
                       ("UMFPACK (kvxopt), symbolic once", lambda: kvxopt_candidate("umfpack")),
                       ("PARDISO (pypardiso), analysis once", pardiso_candidate),
                       ("KLU (PyKLU), each time", pyklu_candidate)):
        try:
            out[name] = make()
        except ImportError:
            print(f"skipped {name}: not installed")
    return out


def measure(k: sp.csc_matrix, rounds: int) -> list[dict]:
    b = np.random.default_rng(1).standard_normal(k.shape[0])
    rows = []
    for name, (once, each) in candidates().items():
        t = time.process_time()
        state = once(k)
        rows.append({"name": name, "once": time.process_time() - t, "state": state,
                     "each": each, "times": []})
    for _ in range(rounds):
        for row in rows:
            t = time.process_time()
            x = row["each"](k, row["state"], b)
            row["times"].append(time.process_time() - t)
            row["residual"] = float(np.linalg.norm(k @ x - b) / np.linalg.norm(b))
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="2x1,8x5,16x5")
    ap.add_argument("--rounds", type=int, default=7)
    args = ap.parse_args(argv)
    for size in args.sizes.split(","):
        bays, storeys = (int(v) for v in size.split("x"))
        k = tangent(bays, storeys)
        rows = measure(k, args.rounds)
        base = statistics.median(next(r for r in rows if r["name"].startswith(
            "SuperLU MMD"))["times"])
        print(f"\nk = {bays}, S = {storeys}: {k.shape[0]} equations, {k.nnz} nonzeros")
        print("| candidate | once CPU ms | per iteration CPU ms (median) | "
              "vs SuperLU MMD each time | rel. residual |")
        print("|---|---|---|---|---|")
        for r in rows:
            med = statistics.median(r["times"])
            print(f"| {r['name']} | {1e3 * r['once']:.2f} | {1e3 * med:.2f} | "
                  f"{med / base:.2f} | {r['residual']:.1e} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
