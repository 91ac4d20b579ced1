"""Elastic frames, rigid beams and constraints against closed forms (kN, mm)."""

import numpy as np
import pytest
from fem.integrators.load_control import LoadControl

from fem import Linear, Model, StaticAnalysis, modal_analysis

E, G, A, I, J = 200.0, 80.0, 1.0e4, 1.0e8, 2.0e8
SECTION_3D = dict(E=E, G=G, A=A, Iy=I, Iz=I, J=J)


def run_static(model, steps=1):
    StaticAnalysis(model, LoadControl(1.0 / steps)).analyze(steps)


@pytest.mark.parametrize("axis", ["x", "z"])
def test_cantilever_3d_end_load_and_moment(axis):
    L, P, M = 3000.0, 10.0, 5000.0
    m = Model(ndm=3)
    m.node(1, 0, 0, 0)
    m.node(2, *((L, 0, 0) if axis == "x" else (0, 0, L)))
    m.fix(1)
    m.element("elastic_beam_3d", 1, (1, 2), **SECTION_3D)
    if axis == "x":  # along X: load along Y and moment about Z bend it in the x-y plane
        m.pattern("p", Linear()).load(2, fy=P, mz=M)
        r = (1, 5)
    else:  # vertical member: load along X and moment about Y bend it in the x-z plane
        m.pattern("p", Linear()).load(2, fx=P, my=M)
        r = (0, 4)
    run_static(m)
    d = m.node_disp(2)
    tip = P * L**3 / (3 * E * I) + M * L**2 / (2 * E * I)
    rot = P * L**2 / (2 * E * I) + M * L / (E * I)
    assert d[r[0]] == pytest.approx(tip, rel=1e-10)
    assert d[r[1]] == pytest.approx(rot, rel=1e-10)


def test_cantilever_2d_with_shear_deformation():
    L, P, Av = 2000.0, 5.0, 4.0e3
    m = Model(ndm=2)
    m.node(1, 0, 0)
    m.node(2, L, 0)
    m.fix(1)
    m.element("elastic_beam_2d", 1, (1, 2), E=E, A=A, Iz=I, G=G, Av=Av)
    m.pattern("p", Linear()).load(2, fy=P)
    run_static(m)
    # Timoshenko cantilever: bending + shear deflection, rotation unaffected by shear
    assert m.node_disp(2, "uy") == pytest.approx(P * L**3 / (3 * E * I) + P * L / (G * Av),
                                                 rel=1e-10)
    assert m.node_disp(2, "rz") == pytest.approx(P * L**2 / (2 * E * I), rel=1e-10)
    assert m.node_reaction(1, "mz") == pytest.approx(-P * L, rel=1e-10)


@pytest.mark.parametrize("shear", [False, True])
def test_fixed_fixed_column_lateral_stiffness(shear):
    h, P = 3660.0, 1.0
    avy = 2.0e3 if shear else None
    m = Model(ndm=3)
    m.node(1, 0, 0, 0)
    m.node(2, 0, 0, h)
    m.fix(1)
    m.fix(2, "uz", "rx", "ry", "rz")  # top slides without rotating
    m.element("elastic_beam_3d", 1, (1, 2), **SECTION_3D, Avy=avy, Avz=avy)
    m.pattern("p", Linear()).load(2, fx=P, fy=2 * P)
    run_static(m)
    phi = 12 * E * I / (G * avy * h**2) if shear else 0.0
    k = 12 * E * I / (h**3 * (1 + phi))
    assert m.node_disp(2, "ux") == pytest.approx(P / k, rel=1e-10)
    assert m.node_disp(2, "uy") == pytest.approx(2 * P / k, rel=1e-10)


def test_portal_with_rigid_beam_matches_hand_solution():
    """Two fixed-base columns joined by a rigid beam (exact constraint).

    Unknowns of the hand solution: sway u, vertical v at the left top, rotation t of the rigid
    beam; the right top moves (u, v + t b, t). Column top stiffness with fixed base, in
    (lateral, rotation): [[12EI/h^3, -6EI/h^2], [-6EI/h^2, 4EI/h]]; axial EA/h.
    """
    h, b, P, Acol = 3000.0, 5000.0, 10.0, 50.0
    m = Model(ndm=2)
    for tag, xy in {1: (0, 0), 2: (0, h), 3: (b, h), 4: (b, 0)}.items():
        m.node(tag, *xy)
    m.fix(1)
    m.fix(4)
    m.element("elastic_beam_2d", 1, (1, 2), E=E, A=Acol, Iz=I)
    m.element("elastic_beam_2d", 2, (4, 3), E=E, A=Acol, Iz=I)
    m.rigid_beam(2, 3)
    m.pattern("p", Linear()).load(2, fx=P)
    run_static(m)
    kl, kc, kr, ka = 12 * E * I / h**3, 6 * E * I / h**2, 4 * E * I / h, E * Acol / h
    # column top stiffness in (u, v, theta); for a column along +y: lateral u couples to
    # theta with +kc (rotation positive counter-clockwise)
    kcol = np.array([[kl, 0, kc], [0, ka, 0], [kc, 0, kr]])
    tr = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1]])  # left top = (u, v, t)
    tr_right = np.array([[1, 0, 0], [0, 1, b], [0, 0, 1]])  # right top = (u, v + t b, t)
    k = tr.T @ kcol @ tr + tr_right.T @ kcol @ tr_right
    u, v, t = np.linalg.solve(k, [P, 0, 0])
    assert m.node_disp(2, "ux") == pytest.approx(u, rel=1e-9)
    assert m.node_disp(2, "uy") == pytest.approx(v, rel=1e-9, abs=1e-12)
    assert m.node_disp(3, "uy") == pytest.approx(v + t * b, rel=1e-9)
    assert m.node_disp(3, "rz") == pytest.approx(t, rel=1e-9)
    # the reactions balance the load
    assert m.node_reaction(1, "fx") + m.node_reaction(4, "fx") == pytest.approx(-P, rel=1e-9)


def test_rigid_offset_arm_gives_exact_lever_arm_result():
    """A load at the end of a rigid arm twists and bends a cantilever: u = PL^3/3EI + (PaL/GJ)a."""
    L, a, P = 3000.0, 500.0, 10.0
    m = Model(ndm=3)
    m.node(1, 0, 0, 0)
    m.node(2, L, 0, 0)
    m.node(3, L, a, 0)
    m.fix(1)
    m.element("elastic_beam_3d", 1, (1, 2), **SECTION_3D)
    m.rigid_beam(2, 3)
    m.pattern("p", Linear()).load(3, fz=P)
    run_static(m)
    twist = P * a * L / (G * J)
    assert m.node_disp(2, "rx") == pytest.approx(twist, rel=1e-10)
    assert m.node_disp(3, "uz") == pytest.approx(P * L**3 / (3 * E * I) + twist * a, rel=1e-10)
    assert m.node_reaction(1, "mx") == pytest.approx(-P * a, rel=1e-10)


def test_vertical_rigid_arm_on_a_master_twisting_about_x():
    """A vertical rigid arm (r = (0, 0, a)) on the tip of a cantilever along X, loaded along Y
    at its top - the theta_x r_z term of u_s = u_m + theta_m x r, as in the N-gon gap beams.

    Hand solution: the arm carries to the tip the force P along Y and the moment
    M = r x F = (-a P, 0, 0), so the tip twists theta_x = -P a L / (G J) and bends
    v = P L^3 / (3 E I), theta_z = P L^2 / (2 E I); the arm top moves by
    v_s = v_m - theta_x a = P L^3 / (3 E I) + P a^2 L / (G J), u_s = u_m + theta_y a = 0.
    """
    L, a, P = 3000.0, 800.0, 10.0
    m = Model(ndm=3)
    m.node(1, 0, 0, 0)
    m.node(2, L, 0, 0)
    m.node(3, L, 0, a)
    m.fix(1)
    m.element("elastic_beam_3d", 1, (1, 2), **SECTION_3D)
    m.rigid_beam(2, 3)
    m.pattern("p", Linear()).load(3, fy=P)
    run_static(m)
    twist = -P * a * L / (G * J)
    assert m.node_disp(2, "rx") == pytest.approx(twist, rel=1e-10)
    assert m.node_disp(2, "rz") == pytest.approx(P * L**2 / (2 * E * I), rel=1e-10)
    assert m.node_disp(3, "uy") == pytest.approx(P * L**3 / (3 * E * I) - twist * a, rel=1e-10)
    assert m.node_disp(3, "ux") == pytest.approx(0.0, abs=1e-12)
    assert m.node_disp(3, "rx") == pytest.approx(twist, rel=1e-10)
    assert m.node_reaction(1, "mx") == pytest.approx(P * a, rel=1e-10)


def test_chained_rigid_beams_and_equal_dof():
    """A rigid chain 2 -> 3 -> 4 is one rigid body; equal_dof ties a truss node to it."""
    L, P = 2000.0, 3.0
    m = Model(ndm=3)
    m.node(1, 0, 0, 0)
    m.node(2, 0, 0, L)
    m.node(3, 100, 0, L)
    m.node(4, 100, 200, L)
    m.node(5, 100, 200, L)
    m.fix(1)
    m.element("elastic_beam_3d", 1, (1, 2), **SECTION_3D)
    m.rigid_beam(2, 3)
    m.rigid_beam(3, 4)
    m.equal_dof(4, 5, "ux", "uy", "uz")
    m.pattern("p", Linear()).load(5, fx=P)
    run_static(m)
    # fx at (100, 200) above the column top: bending P L^3/3EI plus torsion P*200*L/GJ
    twist = -P * 200 * L / (G * J)
    assert m.node_disp(2, "rz") == pytest.approx(twist, rel=1e-9)
    assert m.node_disp(5, "ux") == pytest.approx(P * L**3 / (3 * E * I) - twist * 200, rel=1e-9)


def test_truss_bar_and_two_bar_truss():
    m = Model(ndm=2, ndf=2)
    m.node(1, 0, 0)
    m.node(2, 4000, 0)
    m.node(3, 0, 3000)
    m.fix(1)
    m.fix(3)
    m.element("truss", 1, (1, 2), E=E, A=100.0)
    m.element("truss", 2, (3, 2), E=E, A=100.0)
    m.pattern("p", Linear()).load(2, fy=-10.0)
    run_static(m)
    # statics: bar 2 (length 5000) carries -10/(3/5) ... solve the 2x2 compatibility exactly
    l1, l2 = 4000.0, 5000.0
    c2 = np.array([4000, -3000]) / l2
    k = E * 100 / l1 * np.outer([1, 0], [1, 0]) + E * 100 / l2 * np.outer(c2, c2)
    expected = np.linalg.solve(k, [0, -10.0])
    assert m.node_disp(2) == pytest.approx(expected, rel=1e-10)


def test_cantilever_with_tip_mass_first_frequency():
    L, mass = 2500.0, 0.02
    m = Model(ndm=3)
    m.node(1, 0, 0, 0)
    m.node(2, 0, 0, L)
    m.fix(1)
    m.mass(2, mass)
    m.element("elastic_beam_3d", 1, (1, 2), **SECTION_3D)
    res = modal_analysis(m, 2)
    omega = np.sqrt(3 * E * I / L**3 / mass)
    assert res.omega[0] == pytest.approx(omega, rel=1e-9)
    assert res.omega[1] == pytest.approx(omega, rel=1e-9)  # the other bending direction
    # mass-normalized shapes
    assert abs(res.shape(0, 2)[:2]) @ abs(res.shape(0, 2)[:2]) * mass == pytest.approx(1.0)


def test_two_story_shear_building_frequencies():
    """Two lumped masses on axially rigid fixed-fixed columns: the 2-DOF eigenproblem."""
    h, m1, m2 = 3000.0, 0.03, 0.02
    mdl = Model(ndm=2)
    for tag, y in ((1, 0.0), (2, h), (3, 2 * h)):
        mdl.node(tag, 0.0, y)
    mdl.fix(1)
    for t in (2, 3):
        mdl.fix(t, "uy", "rz")
    mdl.mass(2, ux=m1)
    mdl.mass(3, ux=m2)
    for e, (i, j) in enumerate(((1, 2), (2, 3)), 1):
        mdl.element("elastic_beam_2d", e, (i, j), E=E, A=A, Iz=I)
    k = 12 * E * I / h**3
    w2 = np.linalg.eigvals(np.linalg.solve(np.diag([m1, m2]), [[2 * k, -k], [-k, k]]))
    res = modal_analysis(mdl, 2)
    assert res.omega == pytest.approx(np.sqrt(np.sort(w2.real)), rel=1e-10)
