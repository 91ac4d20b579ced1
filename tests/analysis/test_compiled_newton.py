"""The compiled Newton step (`fem.compiled_newton`) against the Python iterations it replaces.

The two solve the same equations with the same algorithm, so they must take the same number of
iterations in every step and agree to round-off (the dense assembly and LU add in another
order); steps the compiled loop cannot finish must end exactly as on the Python path. Models:
the paper's building on the native element and on the Figure 4 assembly (line search first),
3 s of El Centro (sliding, restrainers untouched) and a one-bearing model driven onto its
restrainers.
"""

import numpy as np
import pytest
import scipy.sparse as sp
from fem.integrators.hht import HHT
from fem.integrators.newmark import Newmark
from fem.models.buildings import G
from fem.models.ground_motions import el_centro
from fem.models.isolated_building import build_isolated_building, first_newton

from fem import Sine, compiled_newton
from fem.algorithms import Newton
from fem.convergence import EnergyIncr, NormDispIncr, NormUnbalance
from fem.damping import ModalDamping, Rayleigh
from fem.errors import AnalysisError
from fem.linsolve import PIVOT_TOLERANCE
from fem.transient import TransientAnalysis, static_gravity
from tests.sdof import line_model


class States:
    def __init__(self, node):
        self.node, self.q, self.its, self.slide = node, [], [], []

    def record(self, d):
        self.q.append(d.committed.q.copy())
        self.its.append(d.step_info["iterations"])
        self.slide.append(d.node_values("disp", self.node, "ux"))


def building_run(bearing, compiled, *, duration=3.0, scale=2.15, algorithm=None,
                 damping=True, integrator=None, **transient):
    b = build_isolated_building(friction="fast" if bearing == "triple" else "velocity",
                                bearing=bearing)
    static_gravity(b.model, steps=1, patterns=["gravity"])
    b.model.uniform_excitation("x", el_centro("180").scaled(scale), g=G)
    algorithm = algorithm or first_newton(bearing)
    algorithm.compiled = compiled
    states = States(b.frame.base_master)
    analysis = TransientAnalysis(
        b.model, integrator or HHT(-0.1), algorithm, recorders=[states],
        damping=Rayleigh.stiffness_proportional(0.0025, 0.20, groups=("elastic_beam_3d",))
        if damping else None, **transient)
    analysis.analyze(duration, 0.005)
    analysis.isolator_peak = np.max(np.abs(states.slide))
    return np.array(states.q), states.its, analysis


@pytest.mark.parametrize("bearing", ["triple", "series"])
def test_the_compiled_step_takes_the_same_iterations_to_the_same_states(bearing):
    q, its, analysis = building_run(bearing, True)
    q_ref, its_ref, _ = building_run(bearing, False)
    assert its == its_ref
    assert np.max(np.abs(q - q_ref)) <= 1e-9 * np.max(np.abs(q_ref))
    assert analysis.isolator_peak > 50.0  # mm: the bearings slide
    assert compiled_newton.DenseSystem.for_domain(analysis.domain) is not None


@pytest.mark.parametrize("test", [NormUnbalance(1e-6, 25), EnergyIncr(1e-10, 25)])
def test_other_convergence_tests_are_compiled_alike(test):
    def newton():
        return Newton(test.__class__(test.tol, test.max_iter))
    q, its, _ = building_run("triple", True, duration=1.5, algorithm=newton())
    q_ref, its_ref, _ = building_run("triple", False, duration=1.5, algorithm=newton())
    assert its == its_ref
    assert np.max(np.abs(q - q_ref)) <= 1e-9 * np.max(np.abs(q_ref))


def test_a_step_the_compiled_loop_cannot_finish_fails_as_on_the_python_path():
    """Two iterations allowed and no fallbacks: the first sliding step fails; the message
    (time, norms, DOF) is the Python path's."""
    def fails(compiled):
        with pytest.raises(AnalysisError) as info:
            building_run("triple", compiled, algorithm=Newton(NormDispIncr(1e-12, 2)),
                         duration=1.0, fallbacks=(), max_bisections=0)
        return str(info.value)
    assert fails(True) == fails(False)


def test_models_it_does_not_cover_stay_on_the_python_path():
    """Modal damping (low-rank), an integrator whose equations are not Newmark's, a model
    with imposed displacements (the cyclic test) or a plug-in type without a kernel."""
    b = build_isolated_building(friction="fast", bearing="triple")
    analysis = TransientAnalysis(b.model, Newmark(), Newton(), damping=ModalDamping([0.02]))
    assert not analysis.integrator.compiles()
    assert compiled_newton.reason_not_compiled(analysis.domain) is None
    pushed = line_model(1.0)
    pushed.element("gap", 1, (1, 2), gap=1.0, k=10.0)
    pushed.pattern("push", Sine(1.0)).impose(2, ux=1.0)
    assert compiled_newton.reason_not_compiled(pushed.domain()) == "imposed displacements"
    block = line_model(1.0)
    block.element("test_friction_spring", 1, (1, 2), k=1.0e4, fy=1.0)
    assert compiled_newton.reason_not_compiled(block.domain()) == (
        "element type 'test_friction_spring' has no compiled_update")

    class Other(Newmark):
        def form_unbalance(self):
            return super().form_unbalance()
    assert not Other().compiles()


def test_lu_solve_and_its_pivot_test():
    """Against numpy on a dense and on a banded matrix that needs row exchanges (the skipped
    zeros right of each row's last nonzero must follow the rows)."""
    rng = np.random.default_rng(3)
    n = 12
    x, scale, last, piv = np.empty(n), np.empty(n), np.empty(n, np.int64), np.empty(n, np.int64)
    b = rng.standard_normal(n)
    dense = rng.standard_normal((n, n)) + n * np.eye(n)
    band = np.triu(np.tril(rng.standard_normal((n, n)), 2), -2) + 0.01 * np.eye(n)
    for a in (dense, band):
        assert compiled_newton.lu_solve(a.copy(), b, scale, PIVOT_TOLERANCE, x, last, piv) == 0
        np.testing.assert_allclose(x, np.linalg.solve(a, b), rtol=1e-9, atol=1e-12)
    singular = dense.copy()
    singular[:, 5] = singular[:, 2]  # a mechanism: two equal columns
    assert compiled_newton.lu_solve(singular, b, scale, PIVOT_TOLERANCE, x, last, piv) == 2
    dense[3, 4] = np.nan
    assert compiled_newton.lu_solve(dense, b, scale, PIVOT_TOLERANCE, x, last, piv) == 1


def test_gather_and_scatter_are_the_map_and_its_transpose():
    rng = np.random.default_rng(5)
    g = sp.random(8, 5, density=0.4, random_state=7, format="csr")
    indptr, indices, coef = g.indptr.astype(np.int64), g.indices.astype(np.int64), g.data
    x, f = rng.standard_normal(5), rng.standard_normal((2, 4))
    k, c = rng.standard_normal((2, 4, 4)), rng.standard_normal((2, 4, 4))
    u = np.empty((2, 4))
    compiled_newton.gather(indptr, indices, coef, x, u)
    np.testing.assert_allclose(u.ravel(), g @ x, rtol=1e-13)
    out = np.zeros(5)
    compiled_newton.scatter_vector(indptr, indices, coef, f, out)
    np.testing.assert_allclose(out, g.T @ f.ravel(), rtol=1e-13)
    mat = np.zeros((5, 5))
    compiled_newton.scatter_matrix(indptr, indices, coef, k, c, 2.0, 0.5, mat)
    block = sp.block_diag([2.0 * k[e] + 0.5 * c[e] for e in range(2)]).toarray()
    np.testing.assert_allclose(mat, g.T @ block @ g, rtol=1e-12, atol=1e-14)


def test_the_generated_step_follows_its_kernels_sources(tmp_path, monkeypatch):
    """numba checks only the generated file's time stamp, and the step links the kernels'
    code in: a changed kernel module (a plug-in's) must give another generated file."""
    import importlib

    source = "from fem.jit import kernel\n\n\n@kernel\ndef k(u, v, a):\n    return {}\n"
    (tmp_path / "plugin_kernel.py").write_text(source.format(0))
    monkeypatch.syspath_prepend(str(tmp_path))
    module = importlib.import_module("plugin_kernel")
    first = compiled_newton._source((module.k,))
    (tmp_path / "plugin_kernel.py").write_text(source.format(1))
    assert compiled_newton._source((module.k,)) != first
    assert "from plugin_kernel import k as kernel_0" in first
