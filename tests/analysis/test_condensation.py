"""Condensing the linear part onto the bearings' DOFs changes nothing but the cost.

`fem.condensation.CondensingSolver` solves the same effective system as the full factorization
(an exact Schur complement, no truncation), and with it Newton iterates on the interface only
(`fem.interface_newton`: the interior recovered once per step): Newton must take the same
iterations, and the histories agree to round-off, on the paper building and on a grid building,
with the native triple_fp element and with the series assembly, with and without the line
search, for each convergence test. The ground motion is a strong two-cycle sine (0.6 g at
1.25 Hz), so every bearing slides on several surfaces within the short run.
"""

import numpy as np
import pytest
from fem.integrators.hht import HHT
from fem.integrators.newmark import Newmark
from fem.models.buildings import G
from fem.models.grid_building import build_grid_building
from fem.models.isolated_building import build_isolated_building

from fem import Model, interface_newton
from fem.algorithms import Newton
from fem.condensation import CondensingSolver, default_solver
from fem.convergence import (
    EnergyIncr,
    NormDispIncr,
    NormUnbalance,
    RelativeNormDispIncr,
    with_max_iter,
)
from fem.damping import Rayleigh
from fem.groundmotion import GroundMotion
from fem.linsolve import LinearSolver
from fem.results.reader import _solver_note
from fem.results.writer import describe
from fem.transient import TransientAnalysis, static_gravity

DT = 0.005


def pulse() -> GroundMotion:
    t = np.arange(0.0, 1.6, DT)
    return GroundMotion(0.6 * np.sin(2 * np.pi * 1.25 * t), DT, units="g", name="sine")


def run(model, solver_of, steps, dts=(DT,), damping=None, integrator=None, **newton):
    """Gravity, then `steps` steps of each dt in `dts`; (analysis, solver, q after each step).
    `newton`: keywords of the `Newton` algorithm (not compiled unless they say so)."""
    static_gravity(model, steps=1, patterns=["gravity"])
    model.uniform_excitation("x", pulse(), g=G)
    model.uniform_excitation("y", pulse().scaled(0.5), g=G)
    d = model.domain()
    solver = solver_of(d)
    analysis = TransientAnalysis(model, integrator or Newmark(),
                                 algorithm=Newton(**{"compiled": False} | newton), solver=solver,
                                 damping=damping)
    history = []
    for dt in dts:
        for _ in range(steps):
            analysis.analyze(steps=1, dt=dt)
            history.append(d.committed.q.copy())
    return analysis, solver, np.array(history)


def full(d):
    return LinearSolver(d.label)


def condensed(d):
    return CondensingSolver(d, max_fraction=1.0)  # also where the interface is most DOFs


MODELS = {
    "paper triple_fp": lambda: build_isolated_building(bearing="triple", friction="fast").model,
    "paper series": lambda: build_isolated_building(bearing="series", friction="fast").model,
    "grid 2x2x2 triple_fp": lambda: build_grid_building(2, 2, bearing="triple").model,
    "grid 1x1x1 series": lambda: build_grid_building(1, 1, bearing="series").model,
}
# max |q_condensed - q_full| / max |q_full| over the run. Round-off differences of the two
# solves grow through the series model's stick-slip switches on the grid (2.6e-8 measured;
# the first steps agree to 1e-15); the others stay below 1e-9 (paper building: 7e-15 triple_fp,
# 4e-15 series over 200 steps of El Centro, 1e-14 the 8 x 8 x 5 grid over 20).
TOLERANCE = {"grid 1x1x1 series": 1e-7}


@pytest.mark.parametrize("name", list(MODELS))
def test_same_iterations_and_results_as_the_full_factorization(name):
    steps = 120
    a_full, _, q_full = run(MODELS[name](), full, steps)
    a_cond, solver, q_cond = run(MODELS[name](), condensed, steps)
    assert solver.path == "condensed" and solver.reason is None
    assert a_cond.newton_path.startswith("interface")
    # every step on the interface (a sub-step whose Newton fails there is run on the hooks)
    assert interface_newton.for_solver(a_cond.domain, solver).steps >= steps
    assert 0 < len(solver.interface) < solver.equations
    assert a_cond.iterations == a_full.iterations
    assert sum(a_full.iterations) > 2 * steps  # the bearings were nonlinear: Newton iterated
    scale = np.max(np.abs(q_full))
    assert np.max(np.abs(q_cond - q_full)) <= TOLERANCE.get(name, 1e-9) * scale
    assert np.max(np.abs(q_cond[:20] - q_full[:20])) <= 1e-12 * scale
    # K_bb and W once for the whole run at one dt; once more per sub-step size of a bisection
    if max(a_cond.substeps) == 1:
        assert solver.condensations == 1
    else:
        assert 1 < solver.condensations <= 1 + 2 * max(a_cond.substeps)


@pytest.mark.parametrize("test", [NormDispIncr(1e-8, 25), NormUnbalance(1e-5, 25),
                                  EnergyIncr(1e-9, 25), RelativeNormDispIncr(1e-6, 25)],
                         ids=lambda t: type(t).__name__)
def test_the_interface_newton_with_a_line_search_and_each_convergence_test(test):
    """HHT with Rayleigh damping and a line search; iterations and histories as the full
    Newton's, and as those of the condensing linear solver alone (``interface=False``)."""
    def case(solver_of, **kw):
        return run(MODELS["grid 2x2x2 triple_fp"](), solver_of, 60, integrator=HHT(-0.1),
                   damping=Rayleigh(alpha_m=0.05, beta_k=0.002), line_search=True,
                   test=with_max_iter(test, 25), **kw)

    a_full, _, q_full = case(full)
    a_cond, solver, q_cond = case(condensed)
    a_solver, _, q_solver = case(condensed, interface=False)
    assert a_cond.newton_path.startswith("interface (54 of 162 DOFs")
    assert a_solver.newton_path == "whole system (switched off (Newton interface=False))"
    assert a_cond.iterations == a_full.iterations == a_solver.iterations
    assert sum(a_full.iterations) > 70  # Newton iterated
    scale = np.max(np.abs(q_full))
    assert np.max(np.abs(q_cond - q_full)) <= 1e-9 * scale
    assert np.max(np.abs(q_solver - q_full)) <= 1e-9 * scale


# steps of 60 run compiled: the series grid's hardest steps (11-14 iterations through its
# stick-slip switches) do not converge within 25 compiled iterations, on the whole system's
# compiled step too (the same 7 steps, measured); the Python iterations finish them
COMPILED_STEPS = {"grid 2x2x2 triple_fp": 60, "grid 1x1x1 series": 53}


@pytest.mark.parametrize(("name", "test"), [
    ("grid 2x2x2 triple_fp", NormDispIncr(1e-8, 25)),
    ("grid 2x2x2 triple_fp", NormUnbalance(1e-5, 25)),
    ("grid 2x2x2 triple_fp", EnergyIncr(1e-9, 25)),
    ("grid 1x1x1 series", NormDispIncr(1e-8, 25))], ids=lambda v: getattr(v, "name", v))
def test_the_compiled_interface_iterations(name, test):
    """Plain Newton on an interface of at most DENSE_LIMIT DOFs runs each step as one compiled
    call (`fem.compiled_newton.InterfaceSystem`, the interior's share added to each norm):
    HHT with Rayleigh damping; the iterations and histories of the full Newton's."""
    def case(solver_of, **kw):
        return run(MODELS[name](), solver_of, 60, integrator=HHT(-0.1),
                   damping=Rayleigh(alpha_m=0.05, beta_k=0.002), test=with_max_iter(test, 25),
                   **kw)

    a_full, _, q_full = case(full)
    a_comp, solver, q_comp = case(condensed, compiled=True)
    system = interface_newton.for_solver(a_comp.domain, solver)
    assert len(solver.interface) <= 120
    assert system.steps >= 60 and system.compiled_steps >= COMPILED_STEPS[name]
    assert a_comp.newton_path.endswith("; its iterations compiled)")
    assert a_comp.iterations == a_full.iterations
    assert sum(a_full.iterations) > 70  # Newton iterated
    scale = np.max(np.abs(q_full))
    assert np.max(np.abs(q_comp - q_full)) <= TOLERANCE.get(name, 1e-9) * scale


def test_a_compiled_interface_step_that_fails_runs_again_on_the_python_path(monkeypatch):
    """When the compiled call does not finish a step (here: it ran, and is then reported as
    not converged), the elements' trial state goes back to the predictor and the Python
    iterations on the interface give the step as if the compiled call had not been tried."""
    from fem import compiled_newton

    real = compiled_newton.run
    tries = []

    def fails(*args):
        tries.append(real(*args))
        return None

    _, _, q_python = run(MODELS["grid 2x2x2 triple_fp"](), condensed, 30)
    monkeypatch.setattr(compiled_newton, "run", fails)
    a, solver, q = run(MODELS["grid 2x2x2 triple_fp"](), condensed, 30, compiled=True)
    system = interface_newton.for_solver(a.domain, solver)
    assert len(tries) == system.steps >= 30 and all(t is not None for t in tries)
    assert system.compiled_steps == 0
    np.testing.assert_allclose(q, q_python, rtol=0, atol=1e-12 * np.max(np.abs(q_python)))


def test_without_k_bb_inverse_k_bi_kept_the_interface_iterations_run_in_python(monkeypatch):
    """Above `Z_BYTES` K_bb^-1 K_bi is not kept, and the compiled iterations need it: the
    steps run on the Python interface iterations, and `fem info`'s path says so."""
    from fem import condensation

    monkeypatch.setattr(condensation, "Z_BYTES", 0)
    a, solver, _ = run(MODELS["grid 2x2x2 triple_fp"](), condensed, 10, compiled=True)
    system = interface_newton.for_solver(a.domain, solver)
    assert not solver.keeps_g and system.steps >= 10 and system.compiled_steps == 0
    assert a.newton_path.endswith("the interior recovered once per step)")


def test_a_new_dt_condenses_anew_and_a_return_finds_the_cached_one():
    """dt, then dt/2 (as a bisected step takes), then dt again; Rayleigh damping."""
    def rayleigh():
        return Rayleigh(alpha_m=0.05, beta_k=0.002)

    dts = (DT, DT / 2, DT)
    _, _, q_full = run(MODELS["grid 2x2x2 triple_fp"](), full, 40, dts, damping=rayleigh())
    a, solver, q = run(MODELS["grid 2x2x2 triple_fp"](), condensed, 40, dts, damping=rayleigh())
    assert solver.condensations == 2
    assert np.max(np.abs(q - q_full)) <= 1e-9 * np.max(np.abs(q_full))


def test_which_path_ran_is_recorded_and_why_not():
    building = build_grid_building(2, 1, bearing="triple")
    d = building.model.domain()
    solver = default_solver(d)  # 108 equations: the compiled step factorizes the whole system
    assert type(solver) is LinearSolver
    analysis = TransientAnalysis(building.model, Newmark(), solver=condensed(d))
    settings = describe(analysis)["solver"]["base"]
    assert settings["path"] == "condensed"
    assert settings["interface"] == 9 * 6 and settings["equations"] == 108
    note = _solver_note(describe(analysis))  # what `fem info` prints for the stage
    assert note.startswith("; linear solver: condensed onto 54 of 108 equations")
    assert note.endswith("; Newton on the interface (54 of 108 DOFs; the interior recovered "
                         "once per step; its iterations compiled)")
    tall = build_grid_building(2, 5, bearing="triple").model.domain()  # 324 equations
    assert type(default_solver(tall)) is CondensingSolver
    flat = default_solver(build_grid_building(10, 1, bearing="triple").model.domain())
    assert type(flat) is LinearSolver and "touch 726 of 1452 equations" in flat.reason
    assert _solver_note({"solver": {"base": flat.settings()}}).startswith(
        "; linear solver: whole system (the nonlinear elements (triple_fp) touch 726 of 1452")
    # a small interface is condensed up to half of the equations
    assert type(default_solver(build_grid_building(8, 1).model.domain())) is CondensingSolver
    # a linear model: nothing to condense
    model = Model(ndm=3)
    model.node(1, 0.0, 0.0, 0.0)
    model.node(2, 0.0, 0.0, 1000.0)
    model.fix(1)
    model.mass(2, 1.0)
    model.element("elastic_beam_3d", 1, (1, 2), E=200.0, G=80.0, A=1e4, Iy=1e8, Iz=1e8, J=1e8)
    linear = CondensingSolver(model.domain())
    assert linear.path == "full" and "no nonlinear element" in linear.reason
    # the series assembly's internal nodes are most of a small building's DOFs
    series = CondensingSolver(build_isolated_building(bearing="series").model.domain())
    assert series.path == "full" and "nothing to condense" in series.reason
