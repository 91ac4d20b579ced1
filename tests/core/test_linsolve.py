"""The linear solver tells a mechanism from a stiffness that is merely small beside another.

A pivot is compared with the largest entry of its own column: a soft but sound DOF (a sliding
bearing's internal node, ~0.7 kN/mm) beside a very stiff one (the rotation of a wide basemat on
stiff bearings, kv r^2 ~ 1e13) must solve, and a true mechanism must still be reported.
"""

import numpy as np
import pytest
import scipy.sparse as sp

from fem import linsolve
from fem.errors import SingularMatrixError
from fem.linsolve import DENSE_LIMIT, LinearSolver

linsolve.load_umfpack()  # imported on first need: loaded here for the tests that read it


def chain(n: int, fixed: bool, stiff: float = 1.0) -> sp.csr_matrix:
    """Springs of stiffness 1 in a chain of n DOFs, DOF 0 tied to the ground by `stiff`
    (or free when not `fixed`)."""
    main = np.full(n, 2.0)
    main[-1] = 1.0
    main[0] = (1.0 + stiff) if fixed else 1.0
    k = sp.diags([main, -np.ones(n - 1), -np.ones(n - 1)], [0, 1, -1])
    return sp.csr_matrix(k)


@pytest.mark.parametrize("n", [8, DENSE_LIMIT + 40])  # dense LAPACK and sparse SuperLU paths
def test_a_soft_dof_beside_a_very_stiff_one_solves(n):
    k = sp.lil_matrix(chain(n, fixed=True))
    k[0, 0] += 1e15           # a stiff DOF whose diagonal dwarfs the others by 1e15
    k = sp.csr_matrix(k)
    b = np.ones(n)
    x = LinearSolver().solve(k, b)
    assert np.linalg.norm(k @ x - b) <= 1e-9 * np.linalg.norm(b)
    # unit loads on a chain of unit springs from an almost rigid support: spring i carries
    # the n - i loads beyond it, so the tip moves sum(n - i, i = 1..n-1) = n (n - 1) / 2
    assert x[-1] == pytest.approx(n * (n - 1) / 2, rel=1e-9)


@pytest.mark.parametrize("n", [8, DENSE_LIMIT + 40])
def test_a_free_chain_is_a_mechanism(n):
    with pytest.raises(SingularMatrixError, match="a pivot vanishes|not finite"):
        LinearSolver().solve(chain(n, fixed=False), np.ones(n))


def frame_tangent(seed: int = 0) -> sp.csr_matrix:
    """An unsymmetric, diagonally strong matrix with the pattern of a 3D grid of 6-DOF joints
    (7 x 7 x 4 joints, 1176 equations), like a frame building's effective tangent."""
    shape = (7, 7, 4)
    joints = np.arange(np.prod(shape)).reshape(shape)
    pairs = [(a, b) for axis in range(3) for a, b in zip(
        np.take(joints, range(shape[axis] - 1), axis).ravel(),
        np.take(joints, range(1, shape[axis]), axis).ravel(), strict=True)]
    rng = np.random.default_rng(seed)
    n = joints.size * 6
    k = sp.lil_matrix((n, n))
    for a, b in pairs:
        idx = np.r_[6 * a:6 * a + 6, 6 * b:6 * b + 6]
        block = rng.standard_normal((12, 12))
        k[np.ix_(idx, idx)] = k[np.ix_(idx, idx)].toarray() + block
    k = sp.csr_matrix(k) + sp.identity(n, format="csr") * 60.0
    k.sort_indices()
    return k


def test_sparse_solve_matches_dense_and_analyses_the_pattern_once():
    solver = LinearSolver()
    first = frame_tangent(0)
    b = np.random.default_rng(3).standard_normal((first.shape[0], 2))
    for seed in range(4):  # new values, same pattern: a numeric factorization each
        k = first.copy()
        k.data = frame_tangent(seed).data
        x = solver.solve(k, b)
        exact = np.linalg.solve(k.toarray(), b)
        assert np.max(np.abs(x - exact)) <= 1e-12 * np.max(np.abs(exact))
    assert solver.factorizations == 4
    assert solver.analyses == (1 if linsolve._umfpack is not None else 0)
    assert solver.backend == ("UMFPACK" if linsolve._umfpack is not None else "SuperLU")
    grown = sp.csr_matrix(first + sp.eye(first.shape[0], k=600))  # a new pattern
    x = solver.solve(grown, b[:, 0])
    assert np.max(np.abs(grown @ x - b[:, 0])) <= 1e-11 * np.max(np.abs(b))
    assert solver.analyses == (2 if linsolve._umfpack is not None else 0)


@pytest.mark.parametrize("backend", [
    pytest.param("UMFPACK", marks=pytest.mark.skipif(
        linsolve._UMFPACK_C is None, reason="kvxopt (fem[sparse]) not installed")),
    pytest.param("UMFPACK through kvxopt's API", marks=pytest.mark.skipif(
        linsolve._umfpack is None, reason="kvxopt (fem[sparse]) not installed")),
    "SuperLU"])
def test_each_sparse_backend_tells_a_mechanism(backend, monkeypatch):
    if backend == "SuperLU":
        monkeypatch.setattr(linsolve, "_umfpack", None)
    if backend != "UMFPACK":
        monkeypatch.setattr(linsolve, "_UMFPACK_C", None)
    n = 600
    k = sp.lil_matrix(chain(n, fixed=True))
    k[0, 0] += 1e15
    k = sp.csr_matrix(k)
    solver = LinearSolver()
    x = solver.solve(k, np.ones(n))
    assert x[-1] == pytest.approx(n * (n - 1) / 2, rel=1e-9)
    assert type(solver._lu).__name__ == {"UMFPACK": "_UmfpackCLU", "SuperLU": "SuperLU"}.get(
        backend, "_UmfpackLU")
    with pytest.raises(SingularMatrixError, match="a pivot vanishes|not finite"):
        LinearSolver().solve(chain(n, fixed=False), np.ones(n))


@pytest.mark.parametrize("n", [1, 7, DENSE_LIMIT])
def test_the_compiled_dense_lu_solves_as_numpy(n):
    """lu_factor / lu_substitute (the dense path) against numpy's LAPACK solve, on a banded
    matrix that needs row exchanges and on a full one, with one and several right-hand sides."""
    rng = np.random.default_rng(n)
    band = np.triu(np.tril(rng.standard_normal((n, n)), 3), -2)  # pivots below the diagonal
    for a in (band + 0.1 * np.eye(n), rng.standard_normal((n, n)) + n * np.eye(n)):
        b = rng.standard_normal((n, 3))
        solver = LinearSolver()
        x = solver.solve(sp.csr_matrix(a), b)
        exact = np.linalg.solve(a, b)
        assert np.max(np.abs(x - exact)) <= 1e-11 * np.max(np.abs(exact))
        np.testing.assert_array_equal(solver.solve(sp.csr_matrix(a), b[:, 1]), x[:, 1])
    assert solver.factorizations == 1  # the same values: factorized once


def test_the_dense_path_names_a_non_finite_entry():
    k = sp.lil_matrix(chain(6, fixed=True))
    k[2, 2] = np.inf
    with pytest.raises(SingularMatrixError, match="non-finite entries"):
        LinearSolver().solve(sp.csr_matrix(k), np.ones(6))
