"""The block solve of the linearized triple FP surfaces in series (`_factor`, `_series`), which
gives every local Newton step and tangent, against the exact (rational) solution of the same
equations: A_i du_i + N/Reff_j du_j + B_i = dF (i = 1..4, j the surface whose slide plate tilts
recess i), sum_i du_i = E."""

from fractions import Fraction

import numpy as np
import pytest
from fem.materials.bouc_wen import backward_euler_step
from fem.materials.triple_fp_surfaces import _BASE, _factor, _series


def exact(N, inv_R, K, B, unit):
    """du (4, m, nr) and dF (m, nr), by Gauss-Jordan elimination in rational arithmetic (the
    float inputs taken exactly); unknowns du_1..du_4, dF."""
    m, nr = K.shape[1], B.shape[2]
    n = 5 * m
    M = [[Fraction(0)] * n for _ in range(n)]
    rhs = [[Fraction(0)] * nr for _ in range(n)]
    for i in range(4):
        for a in range(m):
            row = i * m + a
            for b in range(m):
                M[row][i * m + b] += Fraction(K[i, a, b])
            M[row][i * m + a] += Fraction(N) * Fraction(inv_R[i])
            if _BASE[i] >= 0:
                M[row][_BASE[i] * m + a] += Fraction(N) * Fraction(inv_R[_BASE[i]])
            M[row][4 * m + a] = Fraction(-1)
            rhs[row] = [-Fraction(x) for x in B[i, a]]
    for a in range(m):
        for i in range(4):
            M[4 * m + a][i * m + a] = Fraction(1)
        if unit:
            rhs[4 * m + a][a] = Fraction(1)
    for col in range(n):
        pivot = next(r for r in range(col, n) if M[r][col] != 0)
        M[col], M[pivot], rhs[col], rhs[pivot] = M[pivot], M[col], rhs[pivot], rhs[col]
        inv = 1 / M[col][col]
        M[col], rhs[col] = [x * inv for x in M[col]], [x * inv for x in rhs[col]]
        for r in range(n):
            f = M[r][col]
            if r != col and f != 0:
                M[r] = [x - f * y for x, y in zip(M[r], M[col], strict=True)]
                rhs[r] = [x - f * y for x, y in zip(rhs[r], rhs[col], strict=True)]
    out = np.array([[float(x) for x in r] for r in rhs])
    return out[:4 * m].reshape(4, m, nr), out[4 * m:]


def random_surfaces(rng, m):
    """N (kN), 1/Reff (1/mm) of the tested bearing's surfaces and K_i = N mu_i dZ_i/du_i
    (kN/mm) of random Bouc-Wen steps (uy 0.01 mm; from a random committed state by up to
    10 mm: sticking, in transition or sliding), plus a restrainer's k_stop on some."""
    N = rng.uniform(1.0, 100.0)
    inv_R = 1.0 / np.array([2100.0, 456.0, 456.0, 2100.0])
    z_c = rng.uniform(-1.0, 1.0, (4, m)) / np.sqrt(m)
    du = rng.normal(size=(4, m)) * 10.0 ** rng.uniform(-4, 1, (4, 1))
    _, dz, ok = backward_euler_step(z_c, du, 0.01, 1.0, 0.9, 0.1, 2.0)
    assert ok.all()
    K = N * rng.uniform(0.01, 0.13, (4, 1, 1)) * dz
    K += 250.0 * (rng.random((4, 1, 1)) < 0.2) * np.eye(m)
    return N, inv_R, K


def residual(N, inv_R, K, B, du, dF, unit):
    """max |A_i du_i + N/Reff_j du_j + B_i - dF| over i, relative to the largest term of these
    equations (a force), and |sum_i du_i - E| relative to the largest |du_i|."""
    m, nr = dF.shape
    worst = 0.0
    for r in range(nr):
        sums, size = [], 0.0
        for i in range(4):
            terms = [K[i] @ du[i, :, r], N * inv_R[i] * du[i, :, r], B[i, :, r], -dF[:, r]]
            if _BASE[i] >= 0:
                terms.append(N * inv_R[_BASE[i]] * du[_BASE[i], :, r])
            sums.append(np.abs(sum(terms)).max())
            size = max([size] + [np.abs(t).max() for t in terms])
        e = np.eye(m)[:, r] if unit and r < m else np.zeros(m)
        worst = max(worst, max(sums) / size,
                    np.abs(du[:, :, r].sum(0) - e).max() / np.abs(du[:, :, r]).max())
    return worst


@pytest.mark.parametrize("m", [1, 2])
@pytest.mark.parametrize("unit", [False, True])
def test_block_solve_is_the_exact_solution_to_round_off(m, unit):
    rng = np.random.default_rng(7 + m + 2 * unit)
    axes, nr = tuple(range(m)), 2 * m + 1
    force_error = equation_error = 0.0
    for _ in range(40):
        N, inv_R, K = random_surfaces(rng, m)
        B = rng.normal(size=(4, m, nr)) * N * 0.01
        _, dF_ref = exact(N, inv_R, K, B, unit)
        A_inv, C, S_inv = np.empty((4, m, m)), np.empty((4, m, m)), np.empty((m, m))
        assert _factor(axes, N, inv_R, K, A_inv, C, S_inv)
        du, dF = B.copy(), np.empty((m, nr))
        _series(axes, N, inv_R, A_inv, C, S_inv, du, dF, unit, np.empty(m))
        force_error = max(force_error, (np.abs(dF - dF_ref).max(axis=0)
                                        / np.abs(dF_ref).max(axis=0)).max())
        equation_error = max(equation_error, residual(N, inv_R, K, B, du, dF, unit))
    assert force_error < 3e-14
    assert equation_error < 3e-14
