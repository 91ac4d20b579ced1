"""zeroLength and twoNodeLink (Elastic materials, with and without eta), rigidDiaphragm and
singleFPBearing under fem.opensees against real OpenSees: fem's `spring` / `spring_dashpot`
have the same basic deformations, its diaphragm is exact and its `single_fp` has OpenSees's
equations, so these models agree to round-off."""

from __future__ import annotations

import numpy as np
import pytest

import fem.opensees
from fem.opensees import OpenSeesError

REL = 1e-10  # the same linear equations in both programs (measured <= 4.2e-15)


def _analysis(ops, kind, integrator, *, algorithm="Newton", numberer="Plain",
              constraints="Plain", test=("NormDispIncr", 1e-12, 10)):
    """The analysis commands of the scripts below."""
    ops.system("BandGeneral")
    ops.numberer(numberer)
    ops.constraints(constraints)
    ops.test(*test)
    ops.algorithm(algorithm)
    ops.integrator(*integrator)
    ops.analysis(kind)


def _beam_to_node_3_and_load(ops, vecxz):
    """Element 2, a beam from node 2 to the fixed node 3, and a static load with moments at
    node 2 (Linear algorithm); node 2's displacements and element 1's global and basic
    forces."""
    ops.geomTransf("Linear", 1, *vecxz)
    ops.element("elasticBeamColumn", 2, 2, 3, 100.0, 200.0, 80.0, 50.0, 900.0, 700.0, 1)
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    ops.load(2, 3.0, -2.0, 1.5, 40.0, -70.0, 25.0)
    _analysis(ops, "Static", ("LoadControl", 1.0), algorithm="Linear")
    assert ops.analyze(1) == 0
    return (np.array(ops.nodeDisp(2)), np.array(ops.eleForce(1)),
            np.array(ops.eleResponse(1, "basicForce")))


def _springs_3d(ops, kind="zeroLength", orient=True):
    """Node 2 on three Elastic springs to the fixed node 1 (six directions, skewed local axes
    with -orient) and a cantilever beam to the fixed node 3; a static load at node 2."""
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    ops.node(1, 0.0, 0.0, 0.0)
    ops.node(2, 0.0, 0.0, 0.0)
    ops.node(3, 0.0, 0.0, 300.0)
    ops.fix(1, 1, 1, 1, 1, 1, 1)
    ops.fix(3, 1, 1, 1, 1, 1, 1)
    for tag, E in enumerate((30.0, 20.0, 45.0, 8.0e4, 6.0e4, 5.0e4), start=1):
        ops.uniaxialMaterial("Elastic", tag, E)
    extra = ("-orient", 1.0, 2.0, 0.5, -1.0, 1.0, 0.3) if orient else ()
    ops.element(kind, 1, 1, 2, "-mat", 1, 2, 3, 4, 5, 6, "-dir", 1, 2, 3, 4, 5, 6, *extra)
    return _beam_to_node_3_and_load(ops, (1.0, 0.0, 0.0))


@pytest.mark.parametrize("kind,orient", [("zeroLength", True), ("zeroLength", False),
                                         ("twoNodeLink", True)])
def test_3d_springs_static_against_opensees(openseespy, kind, orient):
    for ours, theirs in zip(_springs_3d(fem.opensees, kind, orient),
                            _springs_3d(openseespy, kind, orient), strict=True):
        scale = np.max(np.abs(theirs))
        assert np.max(np.abs(ours - theirs)) <= REL * scale


def _link_with_length_3d(ops, top, extra):
    """A twoNodeLink with length from the fixed node 1 to node 2 at `top` (six Elastic
    materials, options `extra`), node 2 also on a cantilever beam to the fixed node 3; a static
    load with moments at node 2."""
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    ops.node(1, 0.0, 0.0, 0.0)
    ops.node(2, *top)
    ops.node(3, top[0] + 200.0, top[1], top[2])
    ops.fix(1, 1, 1, 1, 1, 1, 1)
    ops.fix(3, 1, 1, 1, 1, 1, 1)
    for tag, E in enumerate((300.0, 20.0, 45.0, 8.0e4, 6.0e4, 5.0e4), start=1):
        ops.uniaxialMaterial("Elastic", tag, E)
    ops.element("twoNodeLink", 1, 1, 2, "-mat", 1, 2, 3, 4, 5, 6, "-dir", 1, 2, 3, 4, 5, 6,
                *extra)
    return _beam_to_node_3_and_load(ops, (0.0, 0.0, 1.0))


@pytest.mark.parametrize("top,extra", [
    ((0.0, 0.0, 50.0), ()),  # vertical, default axes and shear distance 0.5
    ((0.0, 50.0, 0.0), ("-shearDist", 0.2, 0.7)),  # along +Y: OpenSees's y_p is -X
    ((30.0, -40.0, 120.0), ("-orient", 0.0, 1.0, 0.0)),  # skewed, y_p only
    ((30.0, -40.0, 120.0), ("-orient", 0.3, -0.4, 1.2, 1.0, 1.0, 0.0, "-shearDist", 1.0, 0.0)),
])
def test_two_node_link_with_length_against_opensees(openseespy, top, extra):
    """A twoNodeLink with length: OpenSees's axes and its shear distances (the rotation terms
    of the shear deformations) on fem's spring; the same linear equations, so round-off."""
    for ours, theirs in zip(_link_with_length_3d(fem.opensees, top, extra),
                            _link_with_length_3d(openseespy, top, extra), strict=True):
        assert np.max(np.abs(ours - theirs)) <= REL * np.max(np.abs(theirs))


def _p_delta_column(ops, ndm, ratios, dirs):
    """A twoNodeLink column with -pDelta (directions `dirs` of six Elastic materials, the
    axial one with eta) from the fixed node 1 to node 2, a compression and a lateral load
    ramped up over 0.3 s, the lateral one released at 0.5 s (Newmark, 80 steps of 0.01 s;
    the P-Delta forces make it nonlinear). Rows: node 2's displacements, the link's forces."""
    ops.wipe()
    ops.model("basic", "-ndm", ndm, "-ndf", 6 if ndm == 3 else 3)
    ops.node(1, *(0.0,) * ndm)
    top = (20.0, 30.0, 200.0) if ndm == 3 else (20.0, 200.0)
    ops.node(2, *top, "-mass", *(0.05,) * ndm, *(50.0,) * (3 if ndm == 3 else 1))
    ops.fix(1, *(1,) * (6 if ndm == 3 else 3))
    for tag, (E, eta) in enumerate(((500.0, 0.5), (30.0, 0.0), (20.0, 0.0), (9.0e4, 0.0),
                                    (6.0e4, 0.0), (5.0e4, 0.0)), 1):
        ops.uniaxialMaterial("Elastic", tag, E, eta)
    mats = dirs if ndm == 3 else [d for d in dirs if d <= 3]
    ops.element("twoNodeLink", 1, 1, 2, "-mat", *mats, "-dir", *mats, "-pDelta", *ratios,
                "-shearDist", *(0.3, 0.6)[:ndm - 1])
    ndf = 6 if ndm == 3 else 3
    vertical, lateral = [0.0] * ndf, [0.0] * ndf
    vertical[ndm - 1] = -600.0
    lateral[:ndm - 1] = (2.0, -1.5)[:ndm - 1]
    for tag, (times, values, load) in enumerate((((0.0, 0.3, 10.0), (0.0, 1.0, 1.0), vertical),
                                                 ((0.0, 0.3, 0.5, 0.51, 10.0),
                                                  (0.0, 1.0, 1.0, 0.0, 0.0), lateral)), 1):
        ops.timeSeries("Path", tag, "-time", *times, "-values", *values)
        ops.pattern("Plain", tag, tag)
        ops.load(2, *load)
    _analysis(ops, "Transient", ("Newmark", 0.5, 0.25))
    out = []
    for _ in range(80):
        assert ops.analyze(1, 0.01) == 0
        out.append(ops.nodeDisp(2) + ops.eleForce(1))
    return np.array(out)


@pytest.mark.parametrize("ndm,ratios,dirs", [
    (3, (0.2, 0.3, 0.4, 0.1), (1, 2, 3, 4, 5, 6)),
    (3, (0.5, 0.5, 0.0, 0.25), (1, 2, 3, 5)),  # no torsion; no moment z: no Mz terms
    (2, (0.4, 0.1), (1, 2, 3)),
])
def test_two_node_link_p_delta_against_opensees(openseespy, ndm, ratios, dirs):
    """twoNodeLink -pDelta: OpenSees's end shears and moments of the axial force on the
    transverse relative displacements (fem's spring_p_delta, consistent tangent): the same
    converged states to 1e-10 of the peaks, under the loads and in the free vibration after
    the lateral one is released."""
    ours = _p_delta_column(fem.opensees, ndm, ratios, dirs)
    theirs = _p_delta_column(openseespy, ndm, ratios, dirs)
    scale = np.max(np.abs(theirs), axis=0)
    assert np.all(np.max(np.abs(ours - theirs), axis=0) <= REL * np.maximum(scale, 1e-300))
    plain = _p_delta_column(openseespy, ndm, (0.0,) * len(ratios), dirs)
    assert np.max(np.abs(plain - theirs)) > 1e-3 * np.max(np.abs(theirs))  # the terms matter


def _link_with_length_2d(ops, extra):
    """A 2D cantilever of one twoNodeLink with length (axial, shear, moment; -shearDist) under
    a transient tip load (Newmark), its eta-damped shear."""
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 3)
    ops.node(1, 0.0, 0.0)
    ops.node(2, 40.0, 30.0, "-mass", 0.02, 0.02, 1.0)
    ops.fix(1, 1, 1, 1)
    ops.uniaxialMaterial("Elastic", 1, 40.0)
    ops.uniaxialMaterial("Elastic", 2, 3.0, 0.05)
    ops.uniaxialMaterial("Elastic", 3, 2.0e4)
    ops.element("twoNodeLink", 1, 1, 2, "-mat", 1, 2, 3, "-dir", 1, 2, 3, *extra)
    ops.timeSeries("Path", 1, "-dt", 0.5, "-values", 1.0, 1.0, 0.0)
    ops.pattern("Plain", 1, 1)
    ops.load(2, 1.0, 0.5, 5.0)
    _analysis(ops, "Transient", ("Newmark", 0.5, 0.25))
    out = []
    for _ in range(150):
        assert ops.analyze(1, 0.01) == 0
        out.append(ops.nodeDisp(2) + ops.eleForce(1) + ops.eleResponse(1, "basicForce"))
    return np.array(out)


@pytest.mark.parametrize("extra", [(), ("-shearDist", 0.25, "-mass", 0.03)])
def test_2d_two_node_link_with_length_against_opensees(openseespy, extra):
    ours, theirs = _link_with_length_2d(fem.opensees, extra), _link_with_length_2d(openseespy,
                                                                                   extra)
    assert np.max(np.abs(ours - theirs)) <= REL * np.max(np.abs(theirs))


def _oscillator_2d(ops, eta, kind="zeroLength"):
    """A mass on a 2D zeroLength along a skewed axis (-orient), Elastic with damping eta,
    released from a static displacement (Newmark, 200 steps of 0.01 s)."""
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 3)
    ops.node(1, 0.0, 0.0)
    ops.node(2, 0.0, 0.0, "-mass", 0.02, 0.02, 0.0)
    ops.fix(1, 1, 1, 1)
    ops.fix(2, 0, 0, 1)
    ops.uniaxialMaterial("Elastic", 1, 4.0, eta)
    ops.uniaxialMaterial("Elastic", 2, 1.0, 0.5 * eta)
    ops.element(kind, 1, 1, 2, "-mat", 1, 2, "-dir", 1, 2,
                "-orient", 0.8, 0.6, 0.0, -0.6, 0.8, 0.0)
    ops.timeSeries("Path", 1, "-dt", 0.5, "-values", 1.0, 1.0, 0.0)
    ops.pattern("Plain", 1, 1)
    ops.load(2, 1.0, 0.5, 0.0)
    _analysis(ops, "Transient", ("Newmark", 0.5, 0.25))
    out = []
    for _ in range(200):
        assert ops.analyze(1, 0.01) == 0
        out.append(ops.nodeDisp(2)[:2] + ops.nodeVel(2)[:2] + ops.eleForce(1)[3:5])
    return np.array(out)


@pytest.mark.parametrize("eta", [0.0, 0.03])
def test_2d_zero_length_transient_with_eta_against_opensees(openseespy, eta):
    """eta is a viscous force eta * (deformation rate) in OpenSees's Elastic: fem's
    spring_dashpot; the free vibration after the load decays with it."""
    ours, theirs = _oscillator_2d(fem.opensees, eta), _oscillator_2d(openseespy, eta)
    scale = np.max(np.abs(theirs), axis=0)
    assert np.all(np.max(np.abs(ours - theirs), axis=0) <= REL * scale)
    if eta:
        undamped = _oscillator_2d(openseespy, 0.0)
        assert np.max(np.abs(theirs[-50:, 0])) < 0.5 * np.max(np.abs(undamped[-50:, 0]))


def _truss_oscillator(ops, eta, ndm=2):
    """A mass held by two trusses of one Elastic material with damping eta (and a third of
    another, eta-free), released from a static load (Newmark, 200 steps of 0.01 s)."""
    ops.wipe()
    ops.model("basic", "-ndm", ndm, "-ndf", ndm)
    z = (0.0,) * (ndm - 2)
    ops.node(1, 0.0, 0.0, *z)
    ops.node(2, 400.0, 0.0, *z)
    ops.node(3, 150.0, 300.0, *z, "-mass", *(0.05,) * ndm)
    ops.fix(1, *(1,) * ndm)
    ops.fix(2, *(1,) * ndm)
    if ndm == 3:
        ops.node(4, 150.0, 0.0, 200.0)
        ops.fix(4, 1, 1, 1)
        ops.fix(3, 0, 0, 1)
    ops.uniaxialMaterial("Elastic", 1, 200.0, eta)
    ops.uniaxialMaterial("Elastic", 2, 150.0)
    ops.element("truss", 1, 1, 3, 10.0, 1)
    ops.element("truss", 2, 2, 3, 8.0, 1, "-rho", 1e-4)
    if ndm == 3:
        ops.element("truss", 3, 4, 3, 5.0, 2)
    ops.timeSeries("Path", 1, "-dt", 0.5, "-values", 1.0, 1.0, 0.0)
    ops.pattern("Plain", 1, 1)
    ops.load(3, 2.0, -1.0, *z)
    _analysis(ops, "Transient", ("Newmark", 0.5, 0.25))
    out = []
    for _ in range(200):
        assert ops.analyze(1, 0.01) == 0
        out.append(ops.nodeDisp(3)[:2] + ops.nodeVel(3)[:2] + ops.eleForce(1)
                   + ops.eleResponse(2, "basicForce"))
    return np.array(out)


@pytest.mark.parametrize("eta,ndm", [(0.0, 2), (6.0, 2), (6.0, 3)])
def test_truss_with_elastic_eta_against_opensees(openseespy, eta, ndm):
    """OpenSees's truss takes its Elastic material's viscous stress eta times the strain
    rate: fem's truss_dashpot; the same equations, so round-off; the motion decays with eta."""
    ours, theirs = _truss_oscillator(fem.opensees, eta, ndm), _truss_oscillator(openseespy,
                                                                                 eta, ndm)
    scale = np.max(np.abs(theirs), axis=0)
    assert np.all(np.max(np.abs(ours - theirs), axis=0) <= REL * scale)
    if eta:
        undamped = _truss_oscillator(openseespy, 0.0, ndm)
        assert np.max(np.abs(theirs[-50:, 0])) < 0.5 * np.max(np.abs(undamped[-50:, 0]))


@pytest.mark.parametrize("call,words", [
    (lambda ops: ops.element("zeroLength", 1, 1, 2, "-mat", 1, "-dir", 1, "-doRayleigh", 1),
     "-doRayleigh 1"),
    (lambda ops: ops.element("zeroLength", 1, 1, 2, "-mat", 1, "-dir", 4), "dir 4 out of"),
    (lambda ops: ops.element("zeroLength", 1, 1, 2, "-mat", 1, 1, "-dir", 1), "2 materials"),
    (lambda ops: ops.element("twoNodeLink", 1, 1, 2, "-mat", 1, "-dir", 1, "-pDelta", 0.5,
                             0.5, "-orient", 1, 0, 0, 0, 1, 0), "P-Delta terms need a link "
                                                                "with length"),
    (lambda ops: ops.element("twoNodeLink", 1, 1, 3, "-mat", 1, "-dir", 1, "-pDelta", 0.5),
     "-pDelta takes rMzI rMzJ"),
    (lambda ops: ops.element("twoNodeLink", 1, 1, 2, "-mat", 1, "-dir", 1), "-orient"),
    (lambda ops: (ops.frictionModel("Coulomb", 1, 0.05),
                  ops.element("singleFPBearing", 1, 1, 2, 1, 2000.0, 600.0, "-P", 1, "-Mz",
                              1)), "coincident nodes need x_axis"),
    (lambda ops: (ops.frictionModel("Coulomb", 1, 0.05),
                  ops.element("singleFPBearing", 1, 1, 3, 1, 2000.0, 600.0, "-P", 1, "-Mz",
                              1, "-inclVertDisp")), "option '-inclVertDisp'"),
    (lambda ops: (ops.frictionModel("Coulomb", 1, 0.05),
                  ops.element("singleFPBearing", 1, 1, 3, 1, 2000.0, 600.0, "-P", 1, "-T",
                              1)), "option '-T' is not supported"),
])
def test_spring_refusals_are_one_line(call, words):
    ops = fem.opensees
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 3)
    ops.node(1, 0.0, 0.0)
    ops.node(2, 0.0, 0.0)
    ops.node(3, 10.0, 0.0)
    ops.uniaxialMaterial("Elastic", 1, 4.0)
    with pytest.raises(OpenSeesError, match=words) as info:
        call(ops)
    assert "\n" not in str(info.value)


def _diaphragm_frame(ops):
    """A one-storey 3D frame: four columns, a floor of four nodes tied by rigidDiaphragm to
    a master node off the centre (with most of the floor's mass and rotational inertia; some
    on the floor nodes, which fem and OpenSees carry through the constraint), a static
    lateral load with torsion, then the periods."""
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    corners = [(0.0, 0.0), (600.0, 0.0), (600.0, 400.0), (0.0, 400.0)]
    for k, (x, y) in enumerate(corners, start=1):
        ops.node(k, x, y, 0.0)
        ops.fix(k, 1, 1, 1, 1, 1, 1)
        ops.node(10 + k, x, y, 350.0, "-mass", 0.05, 0.05, 0.05, 0.0, 0.0, 0.0)
    ops.node(20, 250.0, 180.0, 350.0, "-mass", 0.8, 0.8, 0.0, 0.0, 0.0, 4.0e4)
    ops.fix(20, 0, 0, 1, 1, 1, 0)
    ops.rigidDiaphragm(3, 20, 11, 12, 13, 14)
    ops.geomTransf("Linear", 1, 1.0, 0.0, 0.0)
    for k in range(1, 5):
        Iy, Iz = (9.0e3, 5.0e3) if k % 2 else (6.0e3, 8.0e3)
        ops.element("elasticBeamColumn", k, k, 10 + k, 200.0, 200.0, 80.0, 4.0e3, Iy, Iz, 1)
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    ops.load(20, 10.0, 4.0, 0.0, 0.0, 0.0, 500.0)
    ops.load(13, 0.0, 0.0, -20.0, 0.0, 0.0, 0.0)
    _analysis(ops, "Static", ("LoadControl", 1.0), algorithm="Linear", numberer="RCM",
              constraints="Transformation")
    assert ops.analyze(1) == 0
    disp = np.array([ops.nodeDisp(n) for n in (20, 11, 12, 13, 14)])
    periods = 2 * np.pi / np.sqrt(np.array(ops.eigen(2)))
    return disp, periods


def test_rigid_diaphragm_against_opensees(openseespy):
    """fem's constraint is exact, as OpenSees's Transformation handler: the floor nodes' in-plane
    motion follows the master's, the vertical load at node 13 stays off the diaphragm."""
    ours, theirs = _diaphragm_frame(fem.opensees), _diaphragm_frame(openseespy)
    assert np.max(np.abs(ours[0] - theirs[0])) <= REL * np.max(np.abs(theirs[0]))
    np.testing.assert_allclose(ours[1], theirs[1], rtol=REL)
    d = ours[0]  # node 11 at (0, 0) from the master at (250, 180): u = u_m - r_y theta_z
    assert abs(d[1, 0] - (d[0, 0] + 180.0 * d[0, 5])) <= 1e-12 * abs(d[0, 0])
    assert d[3, 2] < 0.0  # the vertical DOFs stay free


def test_rigid_diaphragm_refuses_a_node_off_its_plane():
    ops = fem.opensees
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    ops.node(1, 0.0, 0.0, 3.0)
    ops.node(2, 1.0, 0.0, 3.5)
    with pytest.raises(OpenSeesError, match="slave node 2 is not in the plane z = 3"):
        ops.rigidDiaphragm(3, 1, 2)


W, R, MU = 1000.0, 2000.0, 0.06  # kN, mm: the single FP bearing's load, radius, friction


def _single_fp_push(ops, amp=150.0, n=100):
    """A 2D singleFPBearing (Coulomb friction) under a constant vertical load W, its top
    node pushed through two cycles of +-amp (a static sp with a sine Path, 4n steps); the top
    rotation fixed (no P-Delta moments act on the free DOFs). Rows: u, V, N, vertical disp."""
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 3)
    ops.node(1, 0.0, 0.0)
    ops.node(2, 0.0, 50.0)
    ops.fix(1, 1, 1, 1)
    ops.fix(2, 0, 0, 1)
    ops.frictionModel("Coulomb", 1, MU)
    ops.uniaxialMaterial("Elastic", 1, 1.0e5)
    ops.uniaxialMaterial("Elastic", 2, 1.0e6)
    ops.element("singleFPBearing", 1, 1, 2, 1, R, 600.0, "-P", 1, "-Mz", 2)
    ops.timeSeries("Constant", 1)
    ops.pattern("Plain", 1, 1)
    ops.load(2, 0.0, -W, 0.0)
    t = np.linspace(0.0, 4.0, 4 * n + 1)
    ops.timeSeries("Path", 2, "-time", *t.tolist(),
                   "-values", *(amp * np.sin(np.pi * t)).tolist())
    ops.pattern("Plain", 2, 2)
    ops.sp(2, 1, 1.0)
    _analysis(ops, "Static", ("LoadControl", 1.0 / n), constraints="Transformation",
              test=("NormDispIncr", 1e-10, 50))
    out = []
    for _ in range(4 * n):
        assert ops.analyze(1) == 0
        f = ops.eleForce(1)
        out.append((ops.nodeDisp(2, 1), f[3], -f[4], ops.nodeDisp(2, 2)))
    return np.array(out)


def test_single_fp_bearing_cyclic_push_against_opensees(openseespy):
    """fem's single_fp has OpenSees's equations: the same forces to round-off (measured
    2e-16 relative), and while sliding both follow the closed form of OpenSees's normal force
    N = W + V u / R: V = N (u / R + mu sgn du), so V = W (u/R + mu s) / (1 - (u/R)(u/R + mu s))
    (1.01 % above fp_link's W u / R + mu W at u = 150 mm = R / 13)."""
    ours, theirs = _single_fp_push(fem.opensees), _single_fp_push(openseespy)
    peak = np.max(np.abs(theirs[:, 1]))
    assert np.max(np.abs(ours[:, :2] - theirs[:, :2]), axis=0) @ [1 / 150.0, 1 / peak] <= REL
    np.testing.assert_allclose(ours[:, 2:], theirs[:, 2:], rtol=1e-12)  # N = W, vertical
    u, v = ours[:, 0], ours[:, 1]
    g = u / R + MU * np.sign(np.gradient(u))
    closed = W * g / (1.0 - u / R * g)
    sliding = np.abs(v - closed) <= 1e-12 * peak
    assert sliding.sum() >= 0.9 * len(u)  # the rest: the short elastic turns (kInit)
    assert abs(peak / (W * (150.0 / R + MU)) - 1.0) >= 0.0095  # the 1 % above fp_link's


def _single_fp_3d(ops, orient, n=120, dt=0.01):
    """A 3D singleFPBearing (VelDependent friction, -shearDist 0.3, the -My material with
    eta, length 60) under a column with two masses, free rotations at its top (so the P-Delta
    moments act): gravity in 10 static steps, then bidirectional decaying sine ground
    accelerations (Newmark, n steps). Rows: node 2's six DOFs, node 3's u_x, u_y, the
    bearing's forces at node j and its basic forces."""
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    ops.node(1, 0.0, 0.0, 0.0)
    ops.node(2, 0.0, 0.0, 60.0, "-mass", 0.5, 0.5, 0.5, 0.0, 0.0, 0.0)
    ops.node(3, 0.0, 0.0, 360.0, "-mass", 1.5, 1.5, 1.5, 0.0, 0.0, 0.0)
    ops.fix(1, 1, 1, 1, 1, 1, 1)
    ops.frictionModel("VelDependent", 1, 0.04, 0.08, 0.05)
    for tag, E, eta in ((1, 2.0e4, 0.0), (2, 5.0e6, 0.0), (3, 3.0e6, 2.0e3), (4, 4.0e6, 0.0)):
        ops.uniaxialMaterial("Elastic", tag, E, eta)
    extra = ("-orient", 0.0, 0.0, 1.0, 0.6, 0.8, 0.0) if orient else ()
    ops.element("singleFPBearing", 1, 1, 2, 1, 1500.0, 300.0, "-P", 1, "-T", 2, "-My", 3,
                "-Mz", 4, "-shearDist", 0.3, *extra)
    ops.geomTransf("Linear", 1, 1.0, 0.0, 0.0)
    ops.element("elasticBeamColumn", 2, 2, 3, 1.0e4, 200.0, 80.0, 5.0e6, 3.0e6, 2.0e6, 1)
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    ops.load(3, 0.0, 0.0, -2000.0, 0.0, 0.0, 0.0)
    ops.load(2, 0.0, 0.0, -500.0, 0.0, 0.0, 0.0)
    _analysis(ops, "Static", ("LoadControl", 0.1))
    assert ops.analyze(10) == 0
    ops.loadConst("-time", 0.0)
    t = np.arange(n + 1) * dt
    for tag, amp, period, phase, decay in ((2, 3000.0, 1.2, 0.0, 1.0), (3, 2000.0, 0.8, 0.5, 0.5)):
        ops.timeSeries("Path", tag, "-dt", dt, "-values",
                       *(amp * np.sin(2 * np.pi * t / period + phase) * np.exp(-decay * t)))
        ops.pattern("UniformExcitation", tag, tag - 1, "-accel", tag)
    ops.wipeAnalysis()
    _analysis(ops, "Transient", ("Newmark", 0.5, 0.25))
    out = []
    for _ in range(n):
        assert ops.analyze(1, dt) == 0
        out.append(ops.nodeDisp(2) + ops.nodeDisp(3)[:2] + ops.eleForce(1)[6:]
                   + ops.eleResponse(1, "basicForce"))
    return np.array(out)


@pytest.mark.parametrize("orient", [True, False])
def test_single_fp_bearing_3d_against_opensees(openseespy, orient):
    """3D, with P-Delta moments, V-Delta torsion, the normal force's shear and rotation terms,
    bidirectional friction with velocity dependence, -orient and without: the histories agree
    with OpenSees 3.7.1 to 1e-10 of each quantity's peak (measured 3.4e-13 for displacements,
    2.3e-14 for forces), the bearing slides far past its elastic range and the P-Delta
    moment is there."""
    ours, theirs = _single_fp_3d(fem.opensees, orient), _single_fp_3d(openseespy, orient)
    disp = np.max(np.abs(theirs[:, :8]), axis=0)
    force = np.max(np.abs(theirs[:, 8:]))
    assert np.all(np.max(np.abs(ours[:, :8] - theirs[:, :8]), axis=0) <= REL * disp)
    assert np.max(np.abs(ours[:, 8:] - theirs[:, 8:])) <= REL * force
    N = -theirs[:, 14]
    assert np.max(np.hypot(ours[:, 0], ours[:, 1])) > 100 * 0.08 * np.max(N) / 300.0
    moment_j = np.hypot(ours[:, 12], ours[:, 13])  # node j's bending moments
    assert np.max(moment_j) > 0.1 * np.max(N * np.hypot(ours[:, 0], ours[:, 1]))
