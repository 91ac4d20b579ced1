"""Assembler, DOF numbering, linear solver and Newton on a nonlinear element."""

import numpy as np
import pytest
import scipy.sparse as sp
from fem.elements.base import ElementGroup, Param, positive
from fem.integrators.load_control import LoadControl
from fem.models.buildings import add_superstructure
from scipy.sparse.csgraph import reverse_cuthill_mckee

from fem import Linear, Model, StaticAnalysis, registry
from fem.dofs import bandwidth_order
from fem.linsolve import LinearSolver

SECTION = dict(E=200.0, G=80.0, A=1e4, Iy=1e8, Iz=2e8, J=2e8)


def frame_model(tag_of):
    """A two-bay 3D frame with a rigid floor; `tag_of(i)` maps a node number to its tag."""
    m = Model(ndm=3)
    pts = [(x, y, z) for z in (0.0, 3000.0) for y in (0.0, 4000.0) for x in (0.0, 5000.0, 9000.0)]
    for i, p in enumerate(pts):
        m.node(tag_of(i), *p)
    for i in range(6):
        m.fix(tag_of(i))
        m.element("elastic_beam_3d", 100 + i, (tag_of(i), tag_of(i + 6)), **SECTION)
    m.element("elastic_beam_3d", 200, (tag_of(6), tag_of(7)), **SECTION)
    m.element("elastic_beam_3d", 201, (tag_of(9), tag_of(10)), **SECTION)
    for i in (7, 8, 10, 11):
        m.rigid_beam(tag_of(6), tag_of(i))
    m.mass(tag_of(8), 0.01)
    p = m.pattern("p", Linear())
    p.load(tag_of(11), fx=10.0, fy=-4.0, mz=2000.0)
    p.load(tag_of(7), fz=-30.0)
    return m


def test_renumbering_node_tags_leaves_results_unchanged():
    ref = frame_model(lambda i: i + 1)
    StaticAnalysis(ref, LoadControl(1.0)).analyze(1)
    perm = np.random.default_rng(1).permutation(12)
    tags = [int(1000 - 37 * k) for k in perm]  # unsorted, gaps, descending
    other = frame_model(lambda i: tags[i])
    StaticAnalysis(other, LoadControl(1.0)).analyze(1)
    for i in range(12):
        assert other.node_disp(tags[i]) == pytest.approx(ref.node_disp(i + 1), rel=1e-9,
                                                         abs=1e-14)
        assert other.node_reaction(tags[i]) == pytest.approx(ref.node_reaction(i + 1),
                                                             rel=1e-9, abs=1e-9)


def test_assembled_matrix_equals_dense_transformation():
    """The precomputed maps give exactly T_f^T K_full T_f (built here densely, element by
    element, as an independent reference)."""
    m = frame_model(lambda i: i + 1)
    d = m.domain()
    k_full = np.zeros((d.nall, d.nall))
    f_full = np.zeros(d.nall)
    rng = np.random.default_rng(0)
    q = rng.standard_normal(d.nfree)
    d.set_trial(q)
    for g, idx in zip(d.groups, d.group_dofs, strict=True):
        for e in range(g.n):
            k_full[np.ix_(idx[e], idx[e])] += g.tangent_stiffness()[e]
            f_full[idx[e]] += g.resisting_force()[e]
    t = d.dofmap.T_f.toarray()
    k_ref = t.T @ k_full @ t
    k = d.matrix(d.stiffness_data()).toarray()
    assert np.allclose(k, k_ref, rtol=1e-12, atol=1e-9 * np.abs(k_ref).max())
    assert np.allclose(d.resisting_force(), t.T @ f_full, rtol=1e-12, atol=1e-9)
    assert np.allclose(k @ q, d.resisting_force(), rtol=1e-10, atol=1e-8)


def test_linear_force_with_imposed_displacements_is_the_element_sum():
    """The domain takes the linear groups' reduced force as K q plus their force from the
    prescribed values; with a node pushed (an imposed pattern) it must still equal T_f^T of
    the element forces summed element by element."""
    m = frame_model(lambda i: i + 1)
    m.pattern("push", Linear()).impose(7, ux=0.5)  # the floor master, pushed
    d = m.domain()
    q = np.random.default_rng(2).standard_normal(d.nfree)
    d.set_trial(q, time=0.7)
    f_full = np.zeros(d.nall)
    for g, idx in zip(d.groups, d.group_dofs, strict=True):
        np.add.at(f_full, idx, g.resisting_force())
    reference = d.dofmap.T_f.T @ f_full
    assert np.abs(reference).max() > 1.0  # the push loads the frame
    assert np.allclose(d.resisting_force(), reference, rtol=1e-12, atol=1e-9)


def test_reverse_cuthill_mckee_reduces_bandwidth():
    """A chain whose tags are shuffled: numbering by tag would give a wide band."""
    m = Model(ndm=2)
    n = 40
    order = np.random.default_rng(5).permutation(n).tolist()
    for tag, pos in enumerate(order, 1):
        m.node(tag, 100.0 * pos, 0.0)
    tag_at = {pos: tag for tag, pos in enumerate(order, 1)}
    m.fix(tag_at[0])
    for pos in range(n - 1):
        m.element("elastic_beam_2d", pos + 1, (tag_at[pos], tag_at[pos + 1]), E=1.0, A=1.0,
                  Iz=1.0)
    d = m.domain()
    band = int(np.max(np.abs(d.assembler.rows - d.assembler.indices)))
    assert band <= 5  # 3 DOFs per node, neighbours only: at most 2 nodes apart
    natural = [d.node_index[tag_at[p]] for p in range(n)]
    assert max(abs(a - b) for a, b in zip(natural, natural[1:], strict=False)) > n // 2


def test_the_bandwidth_order_is_scipys_reverse_cuthill_mckee():
    """fem.dofs numbers as scipy.sparse.csgraph.reverse_cuthill_mckee does (without importing
    it), on random graphs with and without diagonals and several components."""
    rng = np.random.default_rng(11)
    for trial in range(200):
        n = int(rng.integers(1, 150))
        m = int(rng.integers(0, 3 * n + 1))
        r, c = rng.integers(0, n, m), rng.integers(0, n, m)
        if trial % 2:
            r, c = np.r_[r, np.arange(n)], np.r_[c, np.arange(n)]
        rows, cols = np.r_[r, c], np.r_[c, r]
        graph = sp.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
        expected = reverse_cuthill_mckee(graph, symmetric_mode=True)
        np.testing.assert_array_equal(bandwidth_order(n, rows, cols), expected)


def test_factorization_is_reused_for_an_unchanged_tangent():
    m = frame_model(lambda i: i + 1)
    solver = LinearSolver()
    StaticAnalysis(m, LoadControl(0.1), solver=solver).analyze(10)
    assert solver.factorizations == 1
    k = sp.csr_matrix(np.array([[2.0, 1.0], [1.0, 3.0]]))
    s = LinearSolver()
    s.solve(k, np.ones(2))
    k2 = k.copy()
    k2.data[0] = 4.0
    assert s.solve(k2, np.array([4.0, 1.0])) == pytest.approx([1.0, 0.0])
    assert s.factorizations == 2


class HardeningSpring(ElementGroup):
    """Test element: axial spring along X with F = k u + c u^3 (u = elongation)."""

    params = {"k": Param(check=positive), "c": Param(check=positive)}

    @classmethod
    def node_dofs(cls, ndm, ndf):
        return (0,)

    def update(self, u, v):
        self.du = u[:, 1] - u[:, 0]

    def resisting_force(self):
        f = self.p["k"] * self.du + self.p["c"] * self.du**3
        return np.stack([-f, f], 1)

    def tangent_stiffness(self):
        kt = self.p["k"] + 3 * self.p["c"] * self.du**2
        return kt[:, None, None] * np.array([[1.0, -1.0], [-1.0, 1.0]])

    def initial_stiffness(self):
        return self.p["k"][:, None, None] * np.array([[1.0, -1.0], [-1.0, 1.0]])


def test_nonlinear_static_newton_converges_quadratically(monkeypatch):
    monkeypatch.setattr(registry, "_types", dict(registry._types))
    registry.register("hardening_spring", HardeningSpring)
    m = Model(ndm=2, ndf=2)
    m.node(1, 0, 0)
    m.node(2, 1, 0)
    m.fix(1)
    m.fix(2, "uy")
    m.element("hardening_spring", 1, (1, 2), k=2.0, c=0.5)
    P = 20.0
    m.pattern("p", Linear()).load(2, fx=P)
    from fem.algorithms import Newton
    from fem.convergence import NormUnbalance

    newton = Newton(NormUnbalance(1e-10, 20))
    analysis = StaticAnalysis(m, LoadControl(0.5), algorithm=newton)
    analysis.analyze(2)
    u = m.node_disp(2, "ux")
    assert 2.0 * u + 0.5 * u**3 == pytest.approx(P, rel=1e-12)
    root = np.roots([0.5, 0, 2.0, -P])
    assert u == pytest.approx(root[np.isreal(root)].real[0], rel=1e-12)
    norms = newton.test.norms
    # quadratic convergence: each norm at most ~ C * previous^2 once close
    ratios = [b / a**2 for a, b in zip(norms, norms[1:], strict=False) if a < 1.0 and b > 1e-13]
    assert ratios and max(ratios) < 1.0
    assert analysis.iterations[-1] <= 6


def test_building_superstructure_fixed_base_period():
    """Spec section 7: one story, four columns sized by the shear-building formula, rigid
    roof, 133.33 kN at the roof, base fixed -> T = 0.200 s in both principal directions."""
    from fem import modal_analysis

    m = Model(ndm=3)
    tags = add_superstructure(m, fixed_base=True)
    res = modal_analysis(m, 3)
    assert res.periods[:2] == pytest.approx([0.200, 0.200], rel=5e-3)
    # the two modes are the X and Y translations: their roof shapes span the X-Y plane
    shapes = np.array([res.shape(i, tags.roof_master)[:2] for i in range(2)])
    assert abs(np.linalg.det(shapes)) > 0.9 * np.prod(np.linalg.norm(shapes, axis=1))
    assert res.periods[2] < 0.9 * 0.200  # torsion is well separated
    # mass participation: modes 1-2 carry all of the roof mass in X and in Y
    mass = 133.33 / 9806.65
    for direction in (0, 1):
        gammas = [sum(res.shape(i, t)[direction] * mass / 4 for t in tags.roof_joints)
                  for i in range(2)]
        assert sum(g**2 for g in gammas) == pytest.approx(mass, rel=1e-3)
