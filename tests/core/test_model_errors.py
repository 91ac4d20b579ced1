"""Bad input raises ModelError naming the tag or parameter; nothing is half-added."""

import re

import numpy as np
import pytest

from fem import Linear, Model, ModelError, SingularMatrixError, StaticAnalysis

SECTION = dict(E=200.0, G=80.0, A=1e4, Iy=1e8, Iz=1e8, J=2e8)


@pytest.fixture
def model():
    m = Model(ndm=3)
    m.node(1, 0, 0, 0)
    m.node(2, 0, 0, 3000)
    return m


def raises(match):
    return pytest.raises(ModelError, match=re.escape(match))


def test_node_errors(model):
    with raises("node 1 already exists"):
        model.node(1, 5, 5, 5)
    with raises("node 3: expected 3 coordinates, got 2"):
        model.node(3, 0, 0)
    with raises("node 4: coordinates must be finite"):
        model.node(4, 0, float("nan"), 0)
    with raises("node tag must be an integer, got 2.5"):
        model.node(2.5, 0, 0, 0)
    with raises("node 5: mass must not be negative"):
        model.node(5, 1, 1, 1, mass=-1.0)
    assert list(model.nodes) == [1, 2]  # nothing half-added
    with raises("node 2: mass must not be negative"):
        model.mass(2, rz=-3.0)
    assert 2 not in model.masses
    with raises("mass of node 2: unknown DOF 'rw'"):
        model.mass(2, rw=1.0)


def test_element_errors(model):
    with raises("element 1 (elastic_beam_3d): node 9 does not exist"):
        model.element("elastic_beam_3d", 1, (1, 9), **SECTION)
    with raises("element 1 (elastic_beam_3d): needs 2 nodes, got 3"):
        model.element("elastic_beam_3d", 1, (1, 2, 2), **SECTION)
    with raises("unknown element type 'beam' (known types:"):
        model.element("beam", 1, (1, 2), **SECTION)
    with raises("parameter 'E' must be positive, got -1.0"):
        model.element("elastic_beam_3d", 1, (1, 2), **{**SECTION, "E": -1.0})
    with raises("parameter 'J' is required"):
        model.element("elastic_beam_3d", 1, (1, 2), **{k: v for k, v in SECTION.items()
                                                       if k != "J"})
    with raises("unknown parameter(s) Ix (valid:"):
        model.element("elastic_beam_3d", 1, (1, 2), Ix=1.0, **SECTION)
    with raises("parameter 'vecxz' must have shape (3,), got (2,)"):
        model.element("elastic_beam_3d", 1, (1, 2), vecxz=(1, 0), **SECTION)
    with raises("vecxz (0.0, 0.0, 1.0) is parallel to the element axis"):
        model.element("elastic_beam_3d", 1, (1, 2), vecxz=(0, 0, 1), **SECTION)
    model.node(3, 0, 0, 3000)
    with raises("element 1 (elastic_beam_3d): zero length (nodes 2 and 3 coincide)"):
        model.element("elastic_beam_3d", 1, (2, 3), **SECTION)
    with raises("element 1 (elastic_beam_2d): elastic_beam_2d needs a 2D model"):
        model.element("elastic_beam_2d", 1, (1, 2), E=1.0, A=1.0, Iz=1.0)
    assert len(model.elements) == 0
    model.element("elastic_beam_3d", 1, (1, 2), **SECTION)
    with raises("element 1 already exists"):
        model.element("elastic_beam_3d", 1, (1, 2), **SECTION)


def test_constraint_and_load_errors(model):
    model.node(3, 100, 0, 3000)
    model.rigid_beam(2, 3)
    with raises("node 3 DOF ux is already constrained by rigid_beam 2 -> 3"):
        model.fix(3, "ux")
    with raises("node 3 DOF uz is already constrained by rigid_beam 2 -> 3"):
        model.equal_dof(1, 3, "uz")
    with raises("rigid_beam: master and slave are the same node 2"):
        model.rigid_beam(2, 2)
    with raises("fix node 1: unknown DOF 'uw'"):
        model.fix(1, "uw")
    model.fix(1)
    with raises("node 1 DOF ux is fixed"):
        model.rigid_beam(2, 1)
    p = model.pattern("p", Linear())
    with raises("load in pattern 'p': node 7 does not exist"):
        p.load(7, fx=1.0)
    with raises("load on node 2: unknown component 'ux'"):
        p.load(2, ux=1.0)
    with raises("imposed displacement in pattern 'p': node 1 DOF ux is fixed"):
        p.impose(1, ux=1.0)
    with raises("load pattern 'p' already exists"):
        model.pattern("p", Linear())
    with raises("rigid_beam needs rotational DOFs"):
        Model(ndm=3, ndf=3).rigid_beam(1, 2)
    with raises("unsupported ndm=4"):
        Model(ndm=4)


def test_constraint_cycle_is_reported():
    m = Model(ndm=3)
    for t in (1, 2, 3):
        m.node(t, t * 100.0, 0, 0)
    m.equal_dof(1, 2, "ux")
    m.equal_dof(2, 3, "ux")
    m.equal_dof(3, 1, "ux")
    with raises("constraints form a cycle"):
        m.domain()


def test_unrestrained_dof_is_named():
    m = Model(ndm=3)
    m.node(1, 0, 0, 0)
    m.node(2, 0, 0, 3000)
    m.fix(1, "ux", "uy", "uz", "rx", "ry")  # rz free: the column can spin about its axis
    m.element("elastic_beam_3d", 1, (1, 2), **SECTION)
    m.pattern("p", Linear()).load(2, fx=1.0)
    with pytest.raises(Exception) as info:
        StaticAnalysis(m).analyze(1)
    err = info.value.__cause__
    assert isinstance(err, SingularMatrixError)
    assert err.node in (1, 2) and err.dof == "rz"
    assert "DOF rz" in str(err)


def test_mechanism_is_named():
    """A two-bar truss with both bars in line is a mechanism normal to them."""
    m = Model(ndm=2, ndf=2)
    m.node(1, 0, 0)
    m.node(2, 1000, 0)
    m.node(3, 2000, 0)
    m.fix(1)
    m.fix(3)
    m.element("truss", 1, (1, 2), E=200.0, A=10.0)
    m.element("truss", 2, (2, 3), E=200.0, A=10.0)
    m.pattern("p", Linear()).load(2, fx=1.0)
    with pytest.raises(Exception) as info:
        StaticAnalysis(m).analyze(1)
    err = info.value.__cause__
    assert isinstance(err, SingularMatrixError)
    assert (err.node, err.dof) == (2, "uy")


def test_load_on_unconnected_dof_is_an_error():
    m = Model(ndm=3)
    m.node(1, 0, 0, 0)
    m.node(2, 1000, 0, 0)
    m.node(3, 5, 5, 5)
    m.fix(1)
    m.element("truss", 1, (1, 2), E=200.0, A=10.0)
    m.pattern("p", Linear()).load(3, fx=1.0)
    with raises("load on node 3 DOF ux, which no element or mass connects to"):
        m.domain()


def test_unconnected_dofs_are_dropped():
    """A truss in a 6-DOF model: rotations nothing connects to are not unknowns."""
    m = Model(ndm=3)
    m.node(1, 0, 0, 0)
    m.node(2, 1000, 0, 0)
    m.fix(1)
    m.fix(2, "uy", "uz")
    m.element("truss", 1, (1, 2), E=200.0, A=10.0)
    m.pattern("p", Linear()).load(2, fx=4.0)
    StaticAnalysis(m).analyze(10)
    assert m.domain().nfree == 1
    assert m.node_disp(2, "ux") == pytest.approx(4.0 * 1000 / (200 * 10), rel=1e-12)
    assert np.all(m.node_disp(2)[3:] == 0)


def test_a_dof_takes_one_role_whatever_the_order():
    """Fixed, imposed and constrained exclude each other, declared in either order."""
    m = Model(ndm=3)
    for t in (1, 2, 3):
        m.node(t, 0, 0, 1000.0 * t)
    p = m.pattern("p", Linear())
    p.impose(2, ux=1.0)
    with raises("fix node 2: node 2 DOF ux has an imposed displacement in pattern 'p'"):
        m.fix(2)
    m.fix(2, "uy")
    m.fix(2, "uy")  # fixing twice is harmless
    p.impose(2, ux=1.0)  # imposing twice adds up
    with raises("node 2 DOF uy is fixed"):
        m.pattern("q", Linear()).impose(2, uy=1.0)
    with raises("equal_dof 1 -> 2: node 2 DOF ux has an imposed displacement in pattern 'p'"):
        m.equal_dof(1, 2, "ux")
    assert 2 not in [c.slave for c in m.constraints] and m.fixities[2] == {1}
