"""The linear solver tells a mechanism from a stiffness that is merely small beside another.

A pivot is compared with the largest entry of its own column: a soft but sound DOF (a sliding
bearing's internal node, ~0.7 kN/mm) beside a very stiff one (the rotation of a wide basemat on
stiff bearings, kv r^2 ~ 1e13) must solve, and a true mechanism must still be reported.
"""

import numpy as np
import pytest
import scipy.sparse as sp

from fem.errors import SingularMatrixError
from fem.linsolve import DENSE_LIMIT, LinearSolver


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
