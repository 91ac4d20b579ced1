"""fem.opensees commands against real OpenSees on small models where fem's own API means
something else (HHT's alpha, the Path series' end, loadConst -time, analyze's return code), the
text recorders, and the one-line refusal of what is outside the subset."""

from __future__ import annotations

import numpy as np
import pytest

import fem.opensees
from fem.opensees import OpenSeesError

REL = 1e-9  # linear models, the same equations in both programs (measured <= 4.8e-15)


def _oscillator(ops, integrator, *, static_first=False, damping=False):
    """One mass on an axial spring (2D truss, k = 3 kN/mm, m = 0.01), a Path load at dt 0.1 s:
    with Newmark it ends at 0.5 and is zero after its end (a jump), with HHT it ends at 0
    (continuous: OpenSees's HHT evaluates the load at t_n + alpha dt, fem's averages the step's
    end values, which differ only across a jump); optionally a static load held by loadConst."""
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 2)
    ops.node(1, 0.0, 0.0)
    ops.node(2, 100.0, 0.0, "-mass", 0.01, 0.01)
    ops.fix(1, 1, 1)
    ops.fix(2, 0, 1)
    ops.uniaxialMaterial("Elastic", 1, 300.0)
    ops.element("truss", 1, 1, 2, 1.0, 1)
    if static_first:
        ops.timeSeries("Linear", 1)
        ops.pattern("Plain", 1, 1)
        ops.load(2, 5.0, 0.0)
        ops.constraints("Plain")
        ops.numberer("Plain")
        ops.system("BandGeneral")
        ops.test("NormDispIncr", 1e-12, 10)
        ops.algorithm("Newton")
        ops.integrator("LoadControl", 0.5)
        ops.analysis("Static")
        assert ops.analyze(2) == 0
        ops.loadConst("-time", 0.0)
        ops.wipeAnalysis()
    values = (0.0, 1.0, 0.5) if integrator[0] == "Newmark" else (0.0, 1.0, 0.5, 0.0)
    ops.timeSeries("Path", 2, "-dt", 0.1, "-values", *values, "-factor", 2.0)
    ops.pattern("Plain", 2, 2)
    ops.load(2, 1.0, 0.0)
    if damping:
        ops.rayleigh(0.5, 0.0, 0.002, 0.0)
    ops.constraints("Plain")
    ops.numberer("Plain")
    ops.system("BandGeneral")
    ops.test("NormDispIncr", 1e-12, 10)
    ops.algorithm("Newton")
    ops.integrator(*integrator)
    ops.analysis("Transient")
    out = []
    for _ in range(40):
        assert ops.analyze(1, 0.01) == 0
        out.append((ops.getTime(), ops.nodeDisp(2, 1), ops.nodeVel(2, 1), ops.nodeAccel(2, 1)))
    return np.array(out)


def _settings(ops, test, algorithm, integrator, kind, numberer="Plain"):
    """The analysis commands of the scripts below."""
    ops.system("BandGeneral")
    ops.numberer(numberer)
    ops.constraints("Plain")
    ops.test(*test)
    ops.algorithm(*algorithm)
    ops.integrator(*integrator)
    ops.analysis(kind)


def _queries(ops, ndm):
    """A portal frame (2D) or a leaning 3D column: eigen and a two-step static push, then what
    the query commands return."""
    ops.wipe()
    if ndm == 2:
        ops.model("basic", "-ndm", 2)  # OpenSees's default ndf for ndm 2: 3
        for tag, xy in enumerate(((0.0, 0.0), (0.0, 300.0), (400.0, 300.0), (400.0, 0.0)), 1):
            ops.node(tag, *xy)
        ops.fix(1, 1, 1, 1)
        ops.fix(4, 1, 1, 1)
        ops.mass(2, 1.0, 1.0, 0.0)
        ops.mass(3, 1.0, 1.0, 0.0)
        ops.geomTransf("Linear", 1)
        for tag, (i, j, iz) in enumerate(((1, 2, 1e4), (2, 3, 2e4), (4, 3, 1e4)), 1):
            ops.element("elasticBeamColumn", tag, i, j, 100.0, 200.0, iz, 1)
        top, load = 3, (10.0, -4.0, 50.0)
    else:
        ops.model("basic", "-ndm", 3)  # default ndf 6
        ops.node(1, 0.0, 0.0, 0.0)
        ops.node(2, 100.0, 50.0, 300.0, "-mass", 1.0, 1.0, 1.0, 10.0, 10.0, 10.0)
        ops.fix(1, 1, 1, 1, 1, 1, 1)
        ops.geomTransf("Linear", 1, 1.0, 0.0, 0.0)
        ops.element("elasticBeamColumn", 1, 1, 2, 100.0, 200.0, 80.0, 5e3, 9e3, 7e3, 1)
        top, load = 2, (3.0, -2.0, 1.5, 40.0, -70.0, 25.0)
    out = {"eigen": ops.eigen(2)}
    out["mode 1"] = ops.nodeEigenvector(top, 1)
    out["mode 2"] = [ops.nodeEigenvector(top, 2, 1), ops.nodeEigenvector(top, 2, 2)]
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    ops.load(top, *load)
    _settings(ops, ("NormDispIncr", 1e-10, 8), ("Newton",), ("LoadControl", 0.5), "Static",
              numberer="RCM")
    out["code"] = [ops.analyze(2)]
    out["iter"], out["size"], out["time"] = [ops.testIter()], [ops.systemSize()], [ops.getTime()]
    norms = ops.testNorm()
    out["norms"] = [len(norms), norms[0]] + norms[2:]  # the second: round-off in both
    ops.reactions()
    out["reaction"] = ops.nodeReaction(1)
    out["basic"] = ops.eleResponse(1, "basicForce")
    out["local"] = ops.eleResponse(1, "localForce")
    ops.loadConst("-time", 0.0)
    out["time0"] = [ops.getTime()]
    return out


@pytest.mark.parametrize("ndm", [2, 3])
def test_query_commands_against_opensees(openseespy, ndm):
    """model's default ndf, eigen, nodeEigenvector (mass-normalized in both; the sign of a mode
    is arbitrary in either program), analyze's code, testIter, testNorm (maxIter values,
    zero-padded), systemSize, getTime, nodeReaction, eleResponse basicForce / localForce of
    elastic beams: as OpenSees, to REL."""
    ours, theirs = _queries(fem.opensees, ndm), _queries(openseespy, ndm)
    assert ours.keys() == theirs.keys()
    for key in ours:
        a, b = np.array(ours[key], float), np.array(theirs[key], float)
        if key.startswith("mode"):
            a, b = (x * np.sign(x[np.argmax(np.abs(x))]) for x in (a, b))
        assert a.shape == b.shape, key
        assert np.max(np.abs(a - b), initial=0.0) <= REL * max(np.max(np.abs(b)), 1e-300), key


@pytest.mark.parametrize("integrator", [("Newmark", 0.5, 0.25), ("HHT", 0.9), ("HHT", 2 / 3)])
@pytest.mark.parametrize("static_first", [False, True])
def test_transient_against_opensees(openseespy, integrator, static_first):
    """The Path load ends at 0.2 s (free vibration after it, in both programs); HHT takes
    OpenSees's alpha; loadConst holds the static load and restarts the clock."""
    ours = _oscillator(fem.opensees, integrator, static_first=static_first)
    theirs = _oscillator(openseespy, integrator, static_first=static_first)
    np.testing.assert_allclose(ours[:, 0], theirs[:, 0], rtol=0, atol=1e-12)
    for k in (1, 2, 3):
        scale = np.max(np.abs(theirs[:, k]))
        assert np.max(np.abs(ours[:, k] - theirs[:, k])) <= REL * scale, k


def test_rayleigh_against_opensees(openseespy):
    ours = _oscillator(fem.opensees, ("Newmark", 0.5, 0.25), damping=True)
    theirs = _oscillator(openseespy, ("Newmark", 0.5, 0.25), damping=True)
    assert np.max(np.abs(ours[:, 1] - theirs[:, 1])) <= REL * np.max(np.abs(theirs[:, 1]))


def _fp_push(ops, algorithm, test):
    """A 2D singleFPBearing (VelDependent friction has no effect in a static push: Coulomb)
    under W, its top pushed by DisplacementControl through +40 mm, -40 mm and back (static,
    nonlinear), with the given algorithm and test. Rows: u, V, N, iterations > 0."""
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 3)
    ops.node(1, 0.0, 0.0)
    ops.node(2, 0.0, 50.0)
    ops.fix(1, 1, 1, 1)
    ops.fix(2, 0, 0, 1)
    ops.frictionModel("Coulomb", 1, 0.06)
    ops.uniaxialMaterial("Elastic", 1, 1.0e5)
    ops.uniaxialMaterial("Elastic", 2, 1.0e6)
    ops.element("singleFPBearing", 1, 1, 2, 1, 1000.0, 600.0, "-P", 1, "-Mz", 2)
    ops.timeSeries("Constant", 1)
    ops.pattern("Plain", 1, 1)
    ops.load(2, 0.0, -1000.0, 0.0)
    _settings(ops, test, algorithm, ("LoadControl", 1.0), "Static")
    assert ops.analyze(1) == 0
    ops.loadConst("-time", 0.0)
    ops.timeSeries("Linear", 2)
    ops.pattern("Plain", 2, 2)
    ops.load(2, 1.0, 0.0, 0.0)
    out = []
    for du, n in ((2.0, 20), (-2.0, 40), (2.0, 20)):
        ops.integrator("DisplacementControl", 2, 1, du)
        for _ in range(n):
            assert ops.analyze(1) == 0
            f = ops.eleForce(1)
            out.append((ops.nodeDisp(2, 1), f[3], -f[4], float(ops.testIter() > 0)))
    return np.array(out)


@pytest.mark.parametrize("algorithm,test", [
    (("Newton",), ("NormDispIncr", 1e-12, 50)),
    (("Newton", "-initial"), ("NormUnbalance", 1e-9, 500)),
    (("ModifiedNewton",), ("EnergyIncr", 1e-20, 200)),
    (("NewtonLineSearch", "-type", "Bisection"), ("NormDispIncr", 1e-12, 50)),
    (("KrylovNewton",), ("NormUnbalance", 1e-9, 50)),
])
def test_displacement_control_algorithms_and_tests_against_opensees(openseespy, algorithm,
                                                                    test):
    """DisplacementControl on a friction bearing (loads of a held gravity pattern plus a
    reference load scaled to the imposed displacement), with each algorithm and test: fem's
    algorithms differ from OpenSees's in their iterations (KrylovNewton runs as Newton), not
    in the converged states, which agree to 1e-8 of the peaks (the tests' tolerances)."""
    ours, theirs = _fp_push(fem.opensees, algorithm, test), _fp_push(openseespy, algorithm,
                                                                      test)
    scale = np.max(np.abs(theirs), axis=0)
    assert np.all(np.max(np.abs(ours - theirs), axis=0) <= 1e-8 * scale)
    assert np.ptp(theirs[:, 1]) > 2 * 0.06 * 1000.0  # it slid both ways


def _series(ops, folder):
    """A damped oscillator (mass on a zeroLength with eta) under a Trig load, a Path load read
    from a file with -factor and -useLast, and setTime in the middle of the run."""
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 2)
    ops.node(1, 0.0, 0.0)
    ops.node(2, 0.0, 0.0, "-mass", 0.02, 0.02)
    ops.fix(1, 1, 1)
    ops.uniaxialMaterial("Elastic", 1, 4.0, 0.02)
    ops.element("zeroLength", 1, 1, 2, "-mat", 1, 1, "-dir", 1, 2)
    (folder / "values.txt").write_text("0.0 1.0\n0.5 -0.25\n")
    ops.timeSeries("Trig", 1, 0.1, 0.6, 0.25, "-factor", 2.0, "-shift", 0.3)
    ops.timeSeries("Path", 2, "-dt", 0.1, "-filePath", str(folder / "values.txt"),
                   "-factor", 1.5, "-useLast")
    ops.pattern("Plain", 1, 1)
    ops.load(2, 1.0, 0.0)
    ops.pattern("Plain", 2, 2, "-fact", 0.5)
    ops.load(2, 0.0, 1.0)
    _settings(ops, ("NormDispIncr", 1e-12, 10), ("Newton",), ("Newmark", 0.5, 0.25),
              "Transient")
    out = []
    for step in range(100):
        if step == 60:
            ops.setTime(0.2)
        assert ops.analyze(1, 0.01) == 0
        out.append([ops.getTime(), *ops.nodeDisp(2), *ops.nodeVel(2)])
    return np.array(out)


def test_time_series_and_set_time_against_opensees(openseespy, tmp_path):
    """Trig (-factor, -shift, its start and end), Path from -filePath with -factor and
    -useLast (held after its last value), a pattern's -fact, setTime: as OpenSees, to REL."""
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    ours, theirs = _series(fem.opensees, tmp_path / "a"), _series(openseespy, tmp_path / "b")
    np.testing.assert_allclose(ours[:, 0], theirs[:, 0], rtol=0, atol=1e-12)
    scale = np.max(np.abs(theirs[:, 1:]), axis=0)
    assert np.all(np.max(np.abs(ours[:, 1:] - theirs[:, 1:]), axis=0) <= REL * scale)


def _failing(ops):
    """A step that cannot converge in one iteration (NormDispIncr, maxIter 1)."""
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 2)
    ops.node(1, 0.0, 0.0)
    ops.node(2, 100.0, 0.0)
    ops.fix(1, 1, 1)
    ops.fix(2, 0, 1)
    ops.uniaxialMaterial("Elastic", 1, 300.0)
    ops.element("truss", 1, 1, 2, 1.0, 1)
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    ops.load(2, 5.0, 0.0)
    ops.system("BandGeneral")
    ops.numberer("Plain")
    ops.constraints("Plain")
    ops.test("NormDispIncr", 1e-12, 1)
    ops.algorithm("Newton")
    ops.integrator("LoadControl", 1.0)
    ops.analysis("Static")
    return ops.analyze(1), ops.nodeDisp(2, 1), ops.getTime()


def test_failed_step_returns_minus_three_and_reverts(openseespy):
    assert _failing(fem.opensees) == _failing(openseespy) == (-3, 0.0, 0.0)


def _recorded(ops, folder):
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 2)
    for tag, x, y in ((1, 0.0, 0.0), (2, 144.0, 0.0), (3, 168.0, 0.0), (4, 72.0, 96.0)):
        ops.node(tag, x, y)
    for tag in (1, 2, 3):
        ops.fix(tag, 1, 1)
    ops.uniaxialMaterial("Elastic", 1, 3000.0)
    for tag, i, area in ((1, 1, 10.0), (2, 2, 5.0), (3, 3, 5.0)):
        ops.element("Truss", tag, i, 4, area, 1)
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    ops.load(4, 100.0, -50.0)
    ops.recorder("Node", "-file", str(folder / "disp.out"), "-time", "-node", 4, "-dof", 1, 2,
                 "disp")
    ops.recorder("Element", "-file", str(folder / "forces.out"), "-time", "-ele", 1, 2, 3,
                 "forces")
    ops.system("BandSPD")
    ops.numberer("RCM")
    ops.constraints("Plain")
    ops.algorithm("Linear")
    ops.integrator("LoadControl", 0.5)
    ops.analysis("Static")
    assert ops.analyze(2) == 0
    ops.wipe()  # closes the files
    return {name: (folder / name).read_text() for name in ("disp.out", "forces.out")}


def test_text_recorders_write_what_opensees_writes(openseespy, tmp_path):
    """The same lines, the same 6 significant digits (OpenSees's default precision)."""
    (tmp_path / "os").mkdir()
    (tmp_path / "fem").mkdir()
    theirs = _recorded(openseespy, tmp_path / "os")
    ours = _recorded(fem.opensees, tmp_path / "fem")
    for name, text in theirs.items():
        rows, other = [line.split() for line in ours[name].splitlines()], \
            [line.split() for line in text.splitlines()]
        assert [len(r) for r in rows] == [len(r) for r in other] == [len(other[0])] * 2, name
        assert ours[name] == text, name


@pytest.mark.parametrize("call, words", [
    (lambda ops: ops.printModel(), "printModel: not supported"),
    (lambda ops: ops.rigidDiaphragm(3, 1, 2), "rigidDiaphragm: rigid_diaphragm needs a 3D"),
    (lambda ops: ops.geomTransf("PDelta", 1), "geomTransf: PDelta is not supported"),
    (lambda ops: ops.uniaxialMaterial("Steel01", 1, 60.0, 29000.0, 0.01),
     "uniaxialMaterial: type 'Steel01' is not supported (supported: Elastic)"),
    (lambda ops: ops.element("flatSliderBearing", 1, 1, 2, 1, 1, 1e3, "-P", 1, "-Mz", 1),
     "element: type 'flatSliderBearing' is not supported"),
    (lambda ops: ops.test("NormDispIncr", 1e-8, 10, 0, 1), "only nType 2"),
    (lambda ops: ops.algorithm("BFGS"), "algorithm: 'BFGS' is not supported"),
    (lambda ops: ops.integrator("CentralDifference"), "integrator: 'CentralDifference'"),
    (lambda ops: ops.node(3, 0.0, 1.0, "-disp", 1.0, 0.0), "node: option '-disp'"),
])
def test_outside_the_subset_is_one_clear_line(call, words):
    fem.opensees.wipe()
    fem.opensees.model("basic", "-ndm", 2, "-ndf", 3)
    with pytest.raises(OpenSeesError) as info:
        call(fem.opensees)
    message = str(info.value)
    assert words in message and "\n" not in message


def test_model_change_after_an_analysis_is_refused():
    fem.opensees.wipe()
    _failing(fem.opensees)
    with pytest.raises(OpenSeesError, match="node: the model cannot change after an analysis"):
        fem.opensees.node(9, 1.0, 1.0)
