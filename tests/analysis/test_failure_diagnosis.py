"""A failure says where (issue 9 item 6): the DOF with the largest unbalance and the elements
whose discrete state kept switching over the failing iterations.

The failing model: a saturating spring F = atan(u) (Newton diverges when started far from the
solution) loaded to 1.4 and unloaded in one step, with a soft gap 17 (closes at u <= -1) in
parallel, so the iterates swing between a far positive u (gap open) and a far negative one
(gap closed) every iteration: Newton cycles and gap 17 switches at every one of its 25
iterations. A second, well-behaved line (node 3, truss and gap 18 that stays open) converges
at once and must not be named.
"""

import numpy as np
import pytest
from fem.integrators.load_control import LoadControl

from fem import Model, registry
from fem.algorithms import Newton, Switches
from fem.errors import AnalysisError, ConvergenceError
from fem.linsolve import LinearSolver
from fem.loads import Linear, Path
from fem.transient import TransientAnalysis
from tests.elements.conftest import build_group
from tests.elements.test_fp_link import FP2, drive, top_motion, vertical


def chattering_model():
    m = Model(ndm=2, ndf=2)
    for tag, x in ((1, 0.0), (2, 1.0), (3, 0.0), (4, -1.0)):
        m.node(tag, x, 10.0 * (tag > 2))
        m.fix(tag, "uy")
    m.fix(1, "ux")
    m.fix(4, "ux")
    m.element("test_atan_spring", 1, (1, 2), f0=1.0, u0=1.0)
    m.element("gap", 17, (1, 2), k=0.001, gap=1.0)
    m.element("truss", 2, (4, 3), E=3.0, A=1.0)
    m.element("gap", 18, (4, 3), k=5.0, gap=10.0)
    m.pattern("p", series=Path([0.0, 1.0, 1.1], [0.0, 1.4, 0.0], hold=True)).load(2, fx=1.0)
    m.pattern("q", series=Linear()).load(3, fx=0.5)
    return m


def test_newton_names_the_largest_unbalance_and_the_switching_gap():
    m = chattering_model()
    d = m.domain()
    integ = LoadControl(0.1)
    integ.attach(d)
    solver = LinearSolver(d.label)
    for _ in range(10):
        integ.new_step()
        Newton().solve(integ, solver)
        integ.commit()
    integ.new_step()
    with pytest.raises(ConvergenceError) as info:
        Newton().solve(integ, solver)
    exc = info.value
    r = integ.form_unbalance()  # the failed trial state is still there
    assert exc.dof == d.label(int(np.argmax(np.abs(r)))) == "node 2 DOF ux"
    assert exc.switching == (("gap", 17, "open/closed", 25),)
    assert "largest unbalance" in str(exc) and "at node 2 DOF ux" in str(exc)
    assert "gap 17 switched open/closed 25 times" in str(exc)


def test_the_analysis_error_carries_it():
    m = chattering_model()
    a = TransientAnalysis(m, LoadControl(0.1), fallbacks=(), max_bisections=0)
    with pytest.raises(AnalysisError, match=r"at node 2 DOF ux; gap 17 switched open/closed "
                                            r"25 times"):
        a.analyze(1.1, 0.1)


def test_only_groups_with_the_hook_are_watched():
    sw = Switches(chattering_model().domain())
    assert [g.type_name for g in sw.groups] == ["gap"]  # not the truss nor the atan spring
    sw.observe()
    assert sw.worst() == []


def test_fp_link_flags_stick_slip_and_uplift():
    group = build_group("fp_link", vertical(3), dict(FP2, hysteresis="plastic",
                                                      k_elastic=100.0), 3)
    assert group.state_flag_names == ("stick/slip", "uplift")
    group.update(top_motion(3, 1e-4), top_motion(3, 0.0, 0, 0))  # sticking, in contact
    np.testing.assert_array_equal(group.state_flags(), [[False, False]])
    drive(group, [5.0, 10.0], [50.0, 50.0])  # sliding
    np.testing.assert_array_equal(group.state_flags(), [[True, False]])
    group.update(top_motion(3, 11.0, 0.0, axial=+0.2), top_motion(3, 50.0, 0, 0))  # uplift
    np.testing.assert_array_equal(group.state_flags(), [[False, True]])


def test_circular_gap_flags_contact():
    group = build_group("circular_gap", np.zeros((2, 2, 3)), dict(gap=1.0, k=10.0), 3)
    u = np.zeros((2, 4))
    u[0, 2], u[1, 3] = 0.5, 1.5  # inside the circle; beyond it
    group.update(u, np.zeros_like(u))
    np.testing.assert_array_equal(group.state_flags(), [[False], [True]])
    assert group.state_flag_names == ("open/closed",)
    assert registry.get("circular_gap") is type(group)


def test_physical_limits_name_restrainer_overruns_and_uplift_only():
    """The ``physical_limits`` hook: a gap pressed into its stop by more than its gap (a
    restrainer overrun, twice a surface's capacity across the Figure 4 assembly) and an fp_link
    in tension (lifted off); a gap closed by less, and a link not yet loaded (N = 0 at zero
    axial deformation, the start of a gravity stage), are not named."""
    gaps = build_group("gap", np.array([[[0.0, 0.0], [1.0, 0.0]]] * 3),
                       dict(gap=2.0, k=10.0), 2, tags=[7, 8, 9])
    u = np.zeros((3, 4))
    u[:, 2] = [-1.0, -3.5, -4.5]  # open; 1.5 into the stop; 2.5 into it, past the gap
    gaps.update(u, np.zeros_like(u))
    assert gaps.physical_limits() == [
        "gap 9 pressed into the restrainer by more than the gap (the restrainer was overrun: "
        "the bearing passed its displacement capacity; gap 9: 2.5 past a gap of 2)"]
    ring = build_group("circular_gap", np.zeros((2, 2, 3)), dict(gap=1.0, k=10.0), 3,
                       tags=[3, 4])
    u = np.zeros((2, 4))
    u[0, 2], u[1, 3] = 1.5, 2.25  # 0.5 and 1.25 beyond the circle
    ring.update(u, np.zeros_like(u))
    assert ring.physical_limits() == [
        "circular_gap 4 pressed into the restrainer by more than the gap (the restrainer was "
        "overrun: the bearing passed its displacement capacity; circular_gap 4: 1.25 past a "
        "gap of 1)"]
    link = build_group("fp_link", vertical(3), FP2, 3, tags=[105])
    link.update(top_motion(3, 0.0), top_motion(3, 0.0, 0, 0))  # unloaded, not lifted
    assert link.physical_limits() == []
    link.update(top_motion(3, 11.0, 0.0, axial=+0.2), top_motion(3, 50.0, 0, 0))
    assert link.physical_limits() == [
        "fp_link 105 lifted off (uplift: axial force N <= 0, the slider carries no shear)"]
