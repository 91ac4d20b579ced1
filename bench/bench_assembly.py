"""Benchmark (run by hand): assembly of a 3D frame grid, vectorized maps vs a per-element loop.

    .venv/bin/python bench/bench_assembly.py [n_bays]

Prints the model size, the one-time set-up cost (DOF numbering, pattern and maps), and the
time per tangent + residual assembly and per sparse factorization-and-solve.
"""

import sys
import time

import numpy as np
import scipy.sparse as sp

from fem import Linear, Model
from fem.linsolve import LinearSolver


def grid(n):
    m = Model(ndm=3)
    sec = dict(E=200.0, G=80.0, A=1e4, Iy=1e8, Iz=1e8, J=2e8)
    tag = lambda i, j, k: 1 + i + (n + 1) * (j + (n + 1) * k)  # noqa: E731
    for k in range(3):
        for j in range(n + 1):
            for i in range(n + 1):
                m.node(tag(i, j, k), 5000.0 * i, 5000.0 * j, 3000.0 * k)
                if k == 0:
                    m.fix(tag(i, j, k))
    e = 0
    for k in range(3):
        for j in range(n + 1):
            for i in range(n + 1):
                if k < 2:
                    e += 1
                    m.element("elastic_beam_3d", e, (tag(i, j, k), tag(i, j, k + 1)), **sec)
                if k > 0 and i < n:
                    e += 1
                    m.element("elastic_beam_3d", e, (tag(i, j, k), tag(i + 1, j, k)), **sec)
                if k > 0 and j < n:
                    e += 1
                    m.element("elastic_beam_3d", e, (tag(i, j, k), tag(i, j + 1, k)), **sec)
    m.pattern("p", Linear()).load(tag(n, n, 2), fx=1.0)
    return m


def best(f, repeat=5):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    m = grid(n)
    t0 = time.perf_counter()
    d = m.domain()
    setup = time.perf_counter() - t0
    n_el = sum(g.n for g in d.groups)
    print(f"{len(m.nodes)} nodes, {n_el} elements, {d.nfree} equations, nnz {d.assembler.nnz}")
    print(f"set-up (numbering, pattern, maps): {setup * 1e3:.1f} ms")
    g, idx = d.groups[0], d.group_dofs[0]

    def vectorized():
        d.set_trial(d.trial.q)
        d.matrix(d.stiffness_data())
        d.resisting_force()

    t_f = d.dofmap.T_f

    def looped():  # the per-object way: one small matrix per element, COO, then T^T K T
        rows, cols, vals = [], [], []
        ke = g.tangent_stiffness()
        for e in range(g.n):
            r = np.repeat(idx[e], 12)
            c = np.tile(idx[e], 12)
            rows.append(r)
            cols.append(c)
            vals.append(ke[e].ravel())
        k = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(d.nall, d.nall)).tocsr()
        return t_f.T @ k @ t_f

    tv, tl = best(vectorized), best(looped, 3)
    print(f"assembly, vectorized maps: {tv * 1e3:.2f} ms; per-element loop + COO: "
          f"{tl * 1e3:.2f} ms ({tl / tv:.0f}x)")
    solver = LinearSolver()
    k = d.matrix(d.stiffness_data())
    b = np.ones(d.nfree)
    ts = best(lambda: (solver.reset(), solver.solve(k, b)))
    tr = best(lambda: solver.solve(k, b))
    print(f"factorize + solve: {ts * 1e3:.2f} ms; solve reusing the factorization: "
          f"{tr * 1e3:.3f} ms")


if __name__ == "__main__":
    main()
