"""Write a small static analysis to HDF5 and read every dataset back.

A 2D cantilever (length L, E I) with a tip load P x t: tip deflection P L^3 / (3 E I) t and
rotation P L^2 / (2 E I) t (exact for the cubic beam element), base reactions -P t and
-P L t; the element's end forces at its base node must equal the support reactions.
"""

import json
import math
from datetime import datetime

import h5py
import numpy as np
import pytest
from fem.integrators.load_control import LoadControl

import fem
import fem.results
from fem import Linear, Model, StaticAnalysis
from fem.errors import AnalysisError
from fem.recorders import ElementRecorder, NodeRecorder
from fem.responses import NODAL
from fem.results import ResultsFileError, ResultsWriter, peak

L, E, I, A, P = 2000.0, 200.0, 1.0e7, 1.0e4, 10.0
TIP = P * L**3 / (3 * E * I)
ROT = P * L**2 / (2 * E * I)
T = np.arange(1, 11) / 10


def cantilever() -> Model:
    m = Model(ndm=2)
    m.node(1, 0.0, 0.0)
    m.node(2, L, 0.0)
    m.fix(1)
    m.element("elastic_beam_2d", 1, (1, 2), E=E, A=A, Iz=I)
    m.pattern("push", series=Linear()).load(2, fy=P)
    m.response("tip", lambda s: s.disp(2, "uy"), units="mm", description="tip deflection")
    m.response("base_moment", lambda s: s.reaction(1, "rz"), units="kN mm")
    return m


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    path = tmp_path_factory.mktemp("results") / "cantilever.h5"
    m = cantilever()
    recorders = [NodeRecorder("nodes", NODAL),
                 ElementRecorder("beam", type_name="elastic_beam_2d",
                                 responses=("local_force", "force"), every=3)]
    with ResultsWriter(path, m, recorders, units="kN, mm, s",
                       attrs={"note": "cantilever", "numbers": [1, 2]}, flush_every=4) as w:
        analysis = StaticAnalysis(m, LoadControl(0.1), recorders=[w])
        w.begin_stage("push", {"type": "StaticAnalysis", "increment": 0.1})
        analysis.analyze(10)
        w.end_stage()
    return path, analysis.iterations


@pytest.fixture
def res(written):
    with fem.results.open(written[0]) as r:
        yield r


def test_time_and_step_datasets(written, res):
    steps = res.steps()
    assert res.rows == 10
    np.testing.assert_allclose(steps["time"], T, rtol=0, atol=1e-12)
    assert steps["step"].tolist() == list(range(1, 11))
    assert steps["stage"].tolist() == [0] * 10
    assert steps["iterations"].tolist() == written[1]
    assert np.isnan(steps["dt"]).all()
    assert steps["substeps"].tolist() == [-1] * 10  # StaticAnalysis does not report them


def test_named_responses_match_the_closed_form(res):
    tip = res.response("tip")
    np.testing.assert_allclose(tip.values, TIP * T, rtol=1e-9)
    assert tip.units == "mm"
    np.testing.assert_allclose(res.response("base_moment").values, -P * L * T, rtol=1e-9)
    assert list(res.responses) == ["tip", "base_moment"]  # declaration order
    with h5py.File(res.path, "r") as f:
        assert f["responses/tip"].attrs["description"] == "tip deflection"


def test_node_recorder_datasets(res):
    info = res.recorder("nodes")
    assert (info.kind, info.every, info.rows) == ("node", 1, 10)
    assert set(info.quantities) == set(NODAL)
    tags, comps = info.quantities["displacement"]
    assert tags.tolist() == [1, 2] and comps == ("ux", "uy", "rz")
    disp = res.get("nodes", "displacement")
    assert disp.shape == (10, 2, 3)
    np.testing.assert_allclose(disp[:, 1, 1], TIP * T, rtol=1e-9)
    np.testing.assert_allclose(disp[:, 1, 2], ROT * T, rtol=1e-9)
    assert np.all(disp[:, 0] == 0.0)
    for q in ("velocity", "acceleration", "absolute_acceleration"):
        assert np.all(res.get("nodes", q) == 0.0)  # static: no motion
    reaction = res.get("nodes", "reaction", tags=[1], components=["rz", "uy"])[:, 0]
    np.testing.assert_allclose(reaction, np.column_stack([-P * L * T, -P * T]), rtol=1e-9)
    assert np.all(res.get("nodes", "reaction", tags=[2]) == 0.0)


def test_element_recorder_every_third_step_and_the_last(res):
    info = res.recorder("beam")
    assert (info.kind, info.every, info.element_type, info.rows) == (
        "element", 3, "elastic_beam_2d", 4)
    np.testing.assert_allclose(res.recorder_time("beam"), [0.3, 0.6, 0.9, 1.0], atol=1e-12)
    with h5py.File(res.path, "r") as f:
        assert f["recorders/beam/row"][:].tolist() == [2, 5, 8, 9]
    # second method: the element's end forces at node 1 are the support reactions there
    force = res.get("beam", "force")[:, 0, :3]
    reactions = res.get("nodes", "reaction", tags=[1])[[2, 5, 8, 9], 0]
    np.testing.assert_allclose(force, reactions, rtol=1e-12, atol=1e-12)
    m_i = res.element(1, "local_force", "M_i")
    np.testing.assert_allclose(np.abs(m_i.values), P * L * m_i.time, rtol=1e-9)


def test_stages_model_and_attributes(res):
    (stage,) = res.stages
    assert (stage.name, stage.first_row, stage.rows) == ("push", 0, 10)
    assert stage.settings == {"type": "StaticAnalysis", "increment": 0.1}
    tags, coords = res.nodes
    assert tags.tolist() == [1, 2]
    np.testing.assert_array_equal(coords, [[0.0, 0.0], [L, 0.0]])
    assert res.elements["elastic_beam_2d"][1].tolist() == [[1, 2]]
    with h5py.File(res.path, "r") as f:
        m = f["model"]
        assert (m.attrs["ndm"], m.attrs["ndf"]) == (2, 3)
        assert m["nodes/fixed"][:].tolist() == [[1, 1, 1], [0, 0, 0]]
        assert m["elements/elastic_beam_2d/params/E"][:].tolist() == [E]
        assert np.isnan(m["elements/elastic_beam_2d/params/Av"][0])  # None: not given
        assert m["patterns/push/load_nodes"][:].tolist() == [2]
        assert m["patterns/push/loads"][:].tolist() == [[0.0, P, 0.0]]
        assert json.loads(m["patterns/push"].attrs["series"]) == {"type": "Linear",
                                                                  "factor": 1.0}
        a = f.attrs
        assert (a["format"], a["format_version"], a["units"]) == ("fem-results", 1,
                                                                  "kN, mm, s")
        assert a["fem_version"] == fem.__version__
        assert (a["note"], json.loads(a["numbers"])) == ("cantilever", [1, 2])
        assert (a["status"], a["message"], a["rows"]) == ("complete", "", 10)
        assert f["status"][()] == b"complete"
        assert datetime.fromisoformat(a["end_time"]) >= datetime.fromisoformat(a["start_time"])


def test_reader_histories_series_and_peaks(res):
    h = res.node(2, "displacement", "uy")
    np.testing.assert_allclose(h.values, TIP * T, rtol=1e-9)
    np.testing.assert_allclose(np.asarray(h), h.values)
    assert res.node(2, "displacement").values.shape == (10, 3)
    np.testing.assert_allclose(res.series("nodes/reaction/1/uy").values, -P * T, rtol=1e-9)
    np.testing.assert_allclose(res.series("tip").values, TIP * T, rtol=1e-9)
    peaks = res.peaks()
    assert peaks["tip"].value == pytest.approx(TIP, rel=1e-9)
    assert peaks["tip"].time == pytest.approx(1.0, abs=1e-12)
    assert peaks["base_moment"].value == pytest.approx(-P * L, rel=1e-9)  # sign kept
    assert peaks["base_moment"].units == "kN mm"


def test_peak_is_the_signed_value_of_max_abs_ignoring_nan():
    p = peak([1.0, -3.0, np.nan, 2.5], [0.0, 0.5, 1.0, 1.5], "mm")
    assert (p.value, p.time, p.units) == (-3.0, 0.5, "mm")
    assert peak([np.nan], [0.0]).value is None
    assert peak([], []).as_dict() == {"value": None, "time": None, "units": ""}


@pytest.mark.parametrize("call, words", [
    (lambda r: r.response("nope"), ["no named response 'nope'", "tip, base_moment"]),
    (lambda r: r.recorder("nope"), ["no recorder 'nope'", "nodes, beam"]),
    (lambda r: r.get("nodes", "stress"), ["no quantity 'stress'", "displacement"]),
    (lambda r: r.get("nodes", "displacement", tags=[7]), ["no node 7", "1, 2"]),
    (lambda r: r.node(2, "displacement", "uz"), ["no component 'uz'", "ux, uy, rz"]),
    (lambda r: r.element(9, "force"), ["no element recorder holds 'force' of element 9"]),
    (lambda r: r.series("nodes/displacement/x/ux"), ["tag 'x' is not an integer"]),
    (lambda r: r.series("nodes/displacement/2"), ["give a component (ux, uy, rz)"]),
])
def test_reader_errors_name_what_is_missing(res, call, words):
    with pytest.raises(ResultsFileError) as err:
        call(res)
    for w in words:
        assert w in str(err.value)


def test_opening_what_is_not_a_results_file(tmp_path, written):
    text = tmp_path / "notes.h5"
    text.write_text("hello")
    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as f:
        f["x"] = 1
    newer = tmp_path / "newer.h5"
    newer.write_bytes(written[0].read_bytes())
    with h5py.File(newer, "r+") as f:
        f.attrs["format_version"] = 99
    cases = [(tmp_path / "missing.h5", "no such file"), (text, "not an HDF5 file"),
             (foreign, "not a fem results file"), (newer, "format version 99 is newer")]
    for path, words in cases:
        with pytest.raises(ResultsFileError, match=words) as err:
            fem.results.open(path)
        assert str(path) in str(err.value)


def test_a_cut_copy_opens_as_truncated_or_says_why_not(tmp_path, written):
    """A partial copy of a finished file: what it holds is read and it says it is truncated;
    if even that cannot be read, one error says so. Never a hang (SWMR retries), never
    rows that are not in the file."""
    data = written[0].read_bytes()
    with fem.results.open(written[0]) as full:
        tip = full.response("tip").values
    for fraction in (0.2, 0.5, 0.7, 0.95):
        cut = tmp_path / f"cut{fraction}.h5"
        cut.write_bytes(data[: int(len(data) * fraction)])
        try:
            res = fem.results.open(cut)
        except ResultsFileError as exc:
            assert str(cut) in str(exc) and "truncated file" in str(exc)
            continue
        with res:
            assert res.truncated and not res.complete and "truncated" in res.incomplete_reason()
            np.testing.assert_array_equal(res.response("tip").values, tip[: res.rows])


def test_a_copy_of_a_file_being_written_reads_as_a_killed_run(tmp_path):
    """The bytes on disk while a run is going (what a SIGKILL leaves): SWMR flags still set,
    status running, every flushed step; cut short, it gives the steps it holds."""
    m = cantilever()
    with ResultsWriter(tmp_path / "live.h5", m, [NodeRecorder("n")], flush_every=3) as w:
        StaticAnalysis(m, LoadControl(0.1), recorders=[w]).analyze(7)  # flushed at 3 and 6
        data = w.temp_path.read_bytes()
    killed = tmp_path / "killed.h5"
    killed.write_bytes(data)
    with pytest.raises(OSError, match="already open for write"):
        h5py.File(killed, "r")  # HDF5 refuses a plain open, as the docs say
    with fem.results.open(killed) as res:
        assert (res.status, res.rows, res.recorder("n").rows) == ("running", 6, 6)
        np.testing.assert_allclose(res.response("tip").values, TIP * T[:6], rtol=1e-9)
    for fraction in (0.3, 0.6, 0.9):
        cut = tmp_path / f"killed{fraction}.h5"
        cut.write_bytes(data[: int(len(data) * fraction)])
        try:
            with fem.results.open(cut) as res:
                # (the writer reserves space ahead: a cut may still hold the whole file)
                assert res.rows == 6 if not res.truncated else res.rows <= 6
                np.testing.assert_allclose(res.response("tip").values, TIP * T[:res.rows],
                                           rtol=1e-9)
        except ResultsFileError as exc:
            assert "truncated file" in str(exc)


def test_context_manager_status_on_failure_and_interrupt(tmp_path):
    for exc, status, words in [(AnalysisError("static step 3 (pseudo-time 0.3) failed: x",
                                              time=0.3, step=3), "failed", "pseudo-time 0.3"),
                               (ZeroDivisionError("oops"), "failed", "ZeroDivisionError: oops"),
                               (KeyboardInterrupt(), "interrupted", "interrupted")]:
        m = cantilever()
        path = tmp_path / f"{status}{type(exc).__name__}.h5"
        with pytest.raises(type(exc)), ResultsWriter(path, m) as w:
            StaticAnalysis(m, LoadControl(0.1), recorders=[w]).analyze(2)
            raise exc
        with fem.results.open(path) as r:
            assert (r.status, r.rows) == (status, 2)
            assert words in r.message
            assert r.attrs["status"] == status


def test_writer_checks_its_input(tmp_path):
    m = cantilever()
    with pytest.raises(fem.ModelError, match="two recorders are named 'a'"):
        ResultsWriter(tmp_path / "x.h5", m, [NodeRecorder("a"), NodeRecorder("a")])
    with pytest.raises(fem.ModelError, match="node recorder 'a': node 5 does not exist"):
        ResultsWriter(tmp_path / "x.h5", m, [NodeRecorder("a", nodes=[1, 5])])
    with pytest.raises(ValueError, match="flush_every"):
        ResultsWriter(tmp_path / "x.h5", m, flush_every=0)
    with pytest.raises(OSError, match="cannot create results file"):
        ResultsWriter(tmp_path / "no" / "x.h5", m)
    assert not (tmp_path / "x.h5").exists()  # nothing written before the input is checked


def test_writing_after_close_is_an_error(tmp_path):
    m = cantilever()
    w = ResultsWriter(tmp_path / "x.h5", m)
    w.close("complete")
    with pytest.raises(fem.ModelError, match="already closed"):
        w.record(m.domain())
    with fem.results.open(tmp_path / "x.h5") as r:
        assert r.rows == 0 and not math.isnan(r.attrs["elapsed_seconds"])


def test_model_group_holds_constraints_masses_and_imposed_displacements(tmp_path):
    m = Model(ndm=2)
    for tag, x in ((1, 0.0), (2, L), (3, 2 * L), (4, L)):
        m.node(tag, x, 0.0 if tag != 4 else 500.0)
    m.fix(1)
    m.element("elastic_beam_2d", 1, (1, 2), E=E, A=A, Iz=I)
    m.element("elastic_beam_2d", 2, (2, 3), E=E, A=A, Iz=I, G=80.0, Av=3e3)
    m.element("truss", 3, (1, 3), E=E, A=10.0)
    m.equal_dof(2, 3, "uy")
    m.rigid_beam(2, 4)
    m.mass(4, 0.5, rz=2.0)
    m.pattern("settle", series=Linear()).impose(3, ux=-2.0)
    with ResultsWriter(tmp_path / "m.h5", m):
        pass
    with h5py.File(tmp_path / "m.h5", "r") as f:
        g = f["model"]
        assert g["constraints/equal_dof_nodes"][:].tolist() == [[2, 3]]
        assert g["constraints/equal_dof_dofs"][:].tolist() == [[0, 1, 0]]
        assert g["constraints/rigid_beam_nodes"][:].tolist() == [[2, 4]]
        assert g["nodes/mass"][3].tolist() == [0.5, 0.5, 2.0]
        p = g["patterns/settle"]
        assert p["imposed_nodes"][:].tolist() == [3] and p["imposed_values"][:].tolist() == [-2.0]
        assert [d.decode() if isinstance(d, bytes) else d for d in p["imposed_dofs"][:]] == ["ux"]
        assert p["loads"].shape == (0, 3)
        beams = g["elements/elastic_beam_2d/params"]
        np.testing.assert_array_equal(beams["Av"][:], [np.nan, 3e3])
        assert g["elements/truss/nodes"][:].tolist() == [[1, 3]]
        assert list(g["elements"]) == ["elastic_beam_2d", "truss"]


def test_stage_end_sample_keeps_the_time_of_its_step(tmp_path):
    """A stage whose driver resets the clock when it ends (static gravity does): the extra
    last sample of an every-k recorder carries the time of the step it samples."""
    from fem.transient import static_gravity

    path = tmp_path / "g.h5"
    m = cantilever()
    rec = ElementRecorder("beam", type_name="elastic_beam_2d", responses="force", every=3)
    with ResultsWriter(path, m, [rec], units="kN, mm, s") as w:
        w.begin_stage("gravity")
        static_gravity(m, steps=10, recorders=[w])
        w.end_stage()
    with fem.results.open(path) as r:
        rows = r._read("recorders/beam/row")
        assert rows.tolist() == [2, 5, 8, 9]
        assert r.recorder_time("beam") == pytest.approx(r.time[rows])
        assert r.recorder_time("beam")[-1] == pytest.approx(1.0)
