"""Recorders and named responses on their own (in memory), and their input checks."""

import h5py
import numpy as np
import pytest
from fem.integrators.load_control import LoadControl

from fem import Linear, Model, ModelError, StaticAnalysis
from fem.domain import Domain
from fem.recorders import ElementRecorder, NodeRecorder, element_recorders
from fem.responses import ResponseError, StateView
from fem.results import ResultsWriter

L, E, I, A, P = 1500.0, 200.0, 2.0e7, 5.0e3, 8.0


def frame_and_truss() -> Model:
    """A cantilever (elements 1) with a truss brace (element 2) from node 3 to its tip."""
    m = Model(ndm=2)
    m.node(1, 0.0, 0.0)
    m.node(2, L, 0.0)
    m.node(3, 0.0, -L)
    m.fix(1)
    m.fix(3)
    m.element("elastic_beam_2d", 1, (1, 2), E=E, A=A, Iz=I)
    m.element("truss", 2, (3, 2), E=E, A=1000.0)
    m.pattern("push", series=Linear()).load(2, fx=P)
    return m


def test_node_recorder_in_memory_against_a_closed_form():
    """Cantilever tip load P x t: u_tip = P L^3 / (3 E I) t, every second step kept."""
    m = Model(ndm=2)
    m.node(1, 0.0, 0.0)
    m.node(2, L, 0.0)
    m.fix(1)
    m.element("elastic_beam_2d", 1, (1, 2), E=E, A=A, Iz=I)
    m.pattern("push", series=Linear()).load(2, fy=P)
    rec = NodeRecorder("tip", ("displacement", "reaction"), nodes=2, dofs=("uy", "rz"),
                       every=2)
    StaticAnalysis(m, LoadControl(0.25), recorders=[rec]).analyze(4)
    np.testing.assert_allclose(rec.time, [0.5, 1.0], atol=1e-12)
    disp = rec.data["displacement"]
    assert disp.shape == (2, 1, 2)
    t = np.array(rec.time)
    np.testing.assert_allclose(disp[:, 0, 0], P * L**3 / (3 * E * I) * t, rtol=1e-9)
    np.testing.assert_allclose(disp[:, 0, 1], P * L**2 / (2 * E * I) * t, rtol=1e-9)
    assert np.all(rec.data["reaction"] == 0.0)  # node 2 is not supported


def test_absolute_acceleration_adds_the_ground_acceleration(monkeypatch):
    m = frame_and_truss()
    d = m.domain()
    monkeypatch.setattr(Domain, "ground_acceleration",
                        property(lambda self: np.array([2.0, -1.0])))
    d.committed.qdd[:] = np.arange(1.0, d.nfree + 1)
    s = StateView(d)
    rel = s.accel(2)  # node 2 is free: ux, uy, rz
    np.testing.assert_allclose(s.accel(2, absolute=True), rel + [2.0, -1.0, 0.0])
    np.testing.assert_allclose(s.accel([1, 3], "ux", absolute=True), [2.0, 2.0])  # supports
    np.testing.assert_array_equal(rel, s.full("acceleration")[3:6])  # node 2 = 2nd node
    assert np.any(rel != 0.0)


def test_state_view_accessors_and_errors():
    m = frame_and_truss()
    StaticAnalysis(m, LoadControl(0.5)).analyze(2)
    s = StateView(m.domain())
    assert s.time == pytest.approx(1.0)
    # equilibrium, independent of the element formulation: reactions balance the load
    assert s.reaction([1, 3], "ux").sum() == pytest.approx(-P, rel=1e-9)
    # the truss (node 3 -> node 2, axis (1, 1)/sqrt 2) alone loads support 3: R_3 = -N axis
    axis = np.array([1.0, 1.0]) / np.sqrt(2.0)
    n = s.element(2, "axial_force", "N")
    assert n == pytest.approx(-(s.reaction(3)[:2] @ axis), rel=1e-12)
    assert abs(n) > 1e-3 * P  # not trivially zero
    assert s.element(2, "axial_force").shape == (1,)
    with pytest.raises(ModelError, match="node 9 does not exist"):
        s.disp(9)
    with pytest.raises(ModelError, match="element 7 does not exist"):
        s.element(7, "force")
    with pytest.raises(ModelError, match=r"element 2 \(truss\) has no response 'moment'"):
        s.element(2, "moment")
    with pytest.raises(ModelError, match="has no component 'M'.*components: N"):
        s.element(2, "axial_force", "M")


def slaved_frame() -> Model:
    """A 2D frame with rigid-beam and equal-DOF slaves, an imposed displacement and a ground
    motion."""
    m = Model(ndm=2)
    for tag, x, y in [(1, 0, 0), (2, 0, L), (3, L, L), (4, 2 * L, L), (5, 2 * L, 0)]:
        m.node(tag, float(x), float(y))
    m.fix(1)
    m.fix(5, "uy", "rz")
    m.element("elastic_beam_2d", 1, (1, 2), E=E, A=A, Iz=I)
    m.element("elastic_beam_2d", 2, (4, 5), E=E, A=A, Iz=I)
    m.rigid_beam(2, 3)  # node 3: ux, uy, rz from node 2's three
    m.equal_dof(3, 4, "ux", "uy")
    m.mass(2, 1.0)
    m.pattern("settle", series=Linear(0.3)).impose(5, ux=2.0)
    m.uniform_excitation("x", Linear(7.0))
    return m


def isolated_building() -> Model:
    """The 3D building: rigid roof and basemat (slave rows of three terms)."""
    from fem.models.isolated_building import build_isolated_building

    m = build_isolated_building().model
    m.uniform_excitation("y", Linear(7.0))
    return m


@pytest.mark.parametrize("build", [slaved_frame, isolated_building])
def test_single_values_are_those_of_the_full_vectors(build):
    """A view answers its first ENTRY_LIMIT single nodal values from the few reduced values
    each depends on: exactly (==) the entries of the full vectors, at every DOF."""
    from fem.responses import ENTRY_LIMIT

    m = build()
    d = m.domain()
    rng = np.random.default_rng(1)
    for state in (d.committed.q, d.committed.qd, d.committed.qdd):
        state[:] = rng.standard_normal(d.nfree)
    d.committed.time, d.excitation_active = 0.7, True
    whole = StateView(d)
    ndf = len(m.dof_names)
    for quantity in ("displacement", "velocity", "acceleration", "absolute_acceleration"):
        full = whole.full(quantity)
        for k, tag in enumerate(d.node_tags):
            for c, dof in enumerate(m.dof_names):
                s = StateView(d)
                assert s.nodal(quantity, int(tag), dof) == full[k * ndf + c], (quantity, tag,
                                                                              dof)
        s = StateView(d)
        tag = int(d.node_tags[-1])
        assert [s.nodal(quantity, tag, "ux") for _ in range(ENTRY_LIMIT + 2)] == \
            [full[(len(d.node_tags) - 1) * ndf]] * (ENTRY_LIMIT + 2)
    along = "ux" if m.ndm == 2 else "uy"  # the ground motion's axis; node 1 is fixed
    assert whole.accel(1, along, absolute=True) == pytest.approx(7.0 * 0.7, rel=1e-15)
    if m.ndm == 2:
        assert whole.disp(5, "ux") == pytest.approx(0.3 * 0.7 * 2.0, rel=1e-15)
        assert whole.vel(5, "ux") == pytest.approx(0.3 * 2.0, rel=1e-15)
        assert whole.disp(4, "uy") == whole.disp(3, "uy") != whole.disp(2, "uy")


@pytest.mark.parametrize("recorder, words", [
    (lambda: NodeRecorder("n", "stress"), "unknown quantity 'stress'"),
    (lambda: NodeRecorder("n", every=0), "every must be a positive integer"),
    (lambda: NodeRecorder("a/b"), "recorder name must be 1 to 64 characters among letters"),
    (lambda: NodeRecorder("a\\b"), r"not starting with '\.' or '-', got 'a\\\\b'"),
    (lambda: NodeRecorder(".."), "recorder name must be"),
    (lambda: NodeRecorder("c:x"), "recorder name must be"),
])
def test_recorder_arguments_are_checked(recorder, words):
    with pytest.raises(ModelError, match=words):
        recorder()


@pytest.mark.parametrize("recorder, words", [
    (NodeRecorder("n", dofs=["ux", "uz"]), "node recorder 'n': unknown DOF 'uz'"),
    (ElementRecorder("e", elements=[1, 2]), "elements [1, 2] are of type(s) elastic_beam_2d, "
                                            "truss; one recorder records one element type"),
    (ElementRecorder("e"), "the model has element types elastic_beam_2d, truss; give type_name"),
    (ElementRecorder("e", type_name="fp_link"), "no element of type 'fp_link'"),
    (ElementRecorder("e", elements=[5]), "element 5 does not exist"),
    (ElementRecorder("e", type_name="truss", responses="moment"),
     "element type 'truss' has no response 'moment' (it reports axial_force, force)"),
])
def test_recorders_check_the_model(tmp_path, recorder, words):
    with pytest.raises(ModelError) as err:
        ResultsWriter(tmp_path / "x.h5", frame_and_truss(), [recorder])
    assert words in str(err.value)


def test_element_recorders_one_per_type():
    m = frame_and_truss()
    recs = element_recorders(m, every=2)
    assert [(r.name, r.type_name, r.every) for r in recs] == [
        ("elastic_beam_2d", "elastic_beam_2d", 2), ("truss", "truss", 2)]
    StaticAnalysis(m, LoadControl(0.5), recorders=recs).analyze(2)
    truss = recs[1].data
    assert set(truss) == {"axial_force", "force"} and truss["axial_force"].shape == (1, 1, 1)
    # second method: the truss's global end force along its axis is its axial force
    f_j = truss["force"][0, 0, 2:]
    axis = np.array([L, L]) / np.hypot(L, L)
    assert f_j @ axis == pytest.approx(truss["axial_force"][0, 0, 0], rel=1e-12)


def test_named_response_errors_name_the_response(tmp_path):
    m = frame_and_truss()
    m.response("ok", lambda s: s.disp(2, "ux"), units="mm")
    with pytest.raises(ModelError, match="named response 'ok' already exists"):
        m.response("ok", lambda s: 0.0)
    with pytest.raises(ModelError, match="function must be callable"):
        m.response("bad", 3.0)
    m.response("vector", lambda s: s.disp(2))
    with pytest.raises(ResponseError, match="named response 'vector' at time 0"):
        ResultsWriter(tmp_path / "x.h5", m)
    m2 = frame_and_truss()
    m2.response("late", lambda s: 1.0 / (1.0 - s.time) if s.time < 0.5 else {}["missing"])
    with ResultsWriter(tmp_path / "y.h5", m2) as w, pytest.raises(
            ResponseError, match="named response 'late' at time 0.5: KeyError"):
        StaticAnalysis(m2, LoadControl(0.25), recorders=[w]).analyze(4)
    assert m.domain() is m.domain()  # declaring responses does not rebuild the domain


def shared_raw(writer) -> set[str]:
    """The node recorders whose raw rows are, for now, the named responses' (`_share_rows`)."""
    return {name for name, own in writer._shared.items() if "_raw" in own}


@pytest.mark.parametrize("quantities", [("displacement", "reaction"), ("displacement",)])
def test_a_new_domain_midway_is_recorded_as_in_memory(tmp_path, quantities):
    """The writer's per-step copies (one generated function per domain) follow a new domain:
    a second load pattern after two steps rebuilds the domain, and every row of the file -
    an expression response, a node recorder, an element recorder - equals what in-memory
    recorders (`StateView`'s full vectors, the group's `get_response`) saw at that step. A node
    recorder of displacements reads the responses' raw rows (both start with q), one of
    reactions too its own."""
    import fem.results
    from fem.expressions import disp, element

    m = frame_and_truss()
    m.response("tip_ux", 2.0 * disp(2, "ux") - disp(2, "uy"), units="mm")
    m.response("brace", element(2, "axial_force", "N"), units="kN")
    nodes = NodeRecorder("tip", quantities, nodes=[1, 2])
    truss = ElementRecorder("brace", type_name="truss")
    mem_nodes = NodeRecorder("tip_mem", quantities, nodes=[1, 2])
    mem_truss = ElementRecorder("brace_mem", type_name="truss")
    path = tmp_path / "two_domains.h5"
    with ResultsWriter(path, m, [nodes, truss]) as w:
        StaticAnalysis(m, LoadControl(0.25), recorders=[w, mem_nodes, mem_truss]).analyze(2)
        first = m.domain()
        m.pattern("down", series=Linear()).load(2, fy=-3.0 * P)
        StaticAnalysis(m, LoadControl(0.25), recorders=[w, mem_nodes, mem_truss]).analyze(2)
        assert m.domain() is not first
        assert shared_raw(w) == ({"tip"} if quantities == ("displacement",) else set())
    with fem.results.open(path) as res:
        assert res.rows == 4
        got = {q: res.get("tip", q) for q in quantities}
        brace = res.get("brace", "axial_force")
        tip_ux = res.response("tip_ux").values
        axial = res.response("brace").values
    for q in quantities:
        np.testing.assert_allclose(got[q], mem_nodes.data[q], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(brace, mem_truss.data["axial_force"], rtol=1e-12)
    u = mem_nodes.data["displacement"][:, 1]  # node 2: ux, uy, rz
    np.testing.assert_allclose(tip_ux, 2.0 * u[:, 0] - u[:, 1], rtol=1e-12)
    np.testing.assert_allclose(axial, mem_truss.data["axial_force"][:, 0, 0], rtol=1e-12)
    assert np.ptp(u[2:, 1]) > 0 and abs(u[3, 1]) > abs(u[1, 1])  # the new load acts


def test_a_second_stage_on_the_same_domain_is_recorded_as_in_memory(tmp_path):
    """Between stages the writer gives a node recorder sharing the responses' raw rows its own
    buffer back (`end_stage`); the steps after it are still that recorder's (they were zeros
    while the per-step copies made for the sharing were kept)."""
    import fem.results
    from fem.expressions import disp

    m = frame_and_truss()
    m.response("tip_ux", 2.0 * disp(2, "ux") - disp(2, "uy"), units="mm")
    nodes = NodeRecorder("tip", ("displacement",), nodes=[1, 2])
    mem = NodeRecorder("tip_mem", ("displacement",), nodes=[1, 2])
    path = tmp_path / "two_stages.h5"
    with ResultsWriter(path, m, [nodes]) as w:
        StaticAnalysis(m, LoadControl(0.25), recorders=[w, mem]).analyze(2)
        first = m.domain()
        w.end_stage()
        w.begin_stage("second")
        StaticAnalysis(m, LoadControl(0.25), recorders=[w, mem]).analyze(2)
        assert m.domain() is first and shared_raw(w) == {"tip"}
    with fem.results.open(path) as res:
        got = res.get("tip", "displacement")
    assert abs(got[-1, 1, 0]) > 0.01
    np.testing.assert_allclose(got, mem.data["displacement"], rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("flush_seconds", [60.0, 1e-9])
def test_tables_in_and_out_of_lock_step_are_recorded_as_in_memory(tmp_path, monkeypatch,
                                                                   flush_seconds):
    """Recorder tables filled in lock step with the named responses' share its time and row
    (and a node recorder its raw row); one of a smaller capacity (a longer row) keeps its own
    (`ResultsWriter._share_rows`). Blocks of whole chunks are written as chunks, a flush by
    time (here every step) writes partial ones through HDF5's pipeline (`_Rows`): the files
    hold the in-memory values either way."""
    import fem.results
    import fem.results.writer as writer
    from fem.expressions import disp

    monkeypatch.setattr(writer, "BUFFER_BYTES", 2000)  # the long row: 4 rows, the others 10
    m = frame_and_truss()
    m.response("tip_ux", 2.0 * disp(2, "ux") - disp(2, "uy"), units="mm")
    quantities = ("displacement", "velocity", "acceleration", "reaction")
    recorders = [NodeRecorder("tip", ("displacement",), nodes=[1, 2]),
                 NodeRecorder("long", quantities, nodes=[1, 2, 3]),
                 ElementRecorder("brace", type_name="truss")]
    memory = [NodeRecorder("tip_mem", ("displacement",), nodes=[1, 2]),
              NodeRecorder("long_mem", quantities, nodes=[1, 2, 3]),
              ElementRecorder("brace_mem", type_name="truss")]
    path = tmp_path / "blocks.h5"
    with ResultsWriter(path, m, recorders, flush_every=10, flush_seconds=flush_seconds) as w:
        StaticAnalysis(m, LoadControl(0.04), recorders=[w, *memory]).analyze(25)
        assert [w._tables[r.name].capacity for r in recorders] == [10, 4, 10]
        assert w._response_table.capacity == 10
        assert {name: sorted(own) for name, own in w._shared.items()} == {
            "tip": ["_raw", "row", "time"], "brace": ["row", "time"]}
    with fem.results.open(path) as res:
        assert res.rows == 25
        for rec, mem in zip(recorders, memory, strict=True):
            for q, values in mem.data.items():
                np.testing.assert_allclose(res.get(rec.name, q), values, rtol=1e-13,
                                           atol=1e-13)
        u = memory[0].data["displacement"][:, 1]
        np.testing.assert_allclose(res.response("tip_ux").values, 2.0 * u[:, 0] - u[:, 1],
                                   rtol=1e-12)
    with h5py.File(path, "r") as f:  # every step's time and row, in every table
        for name in ("tip", "long", "brace"):
            np.testing.assert_array_equal(f[f"recorders/{name}/row"][()], np.arange(25))
            np.testing.assert_array_equal(f[f"recorders/{name}/time"][()], f["time"][()])


def test_values_compressed_by_fem_read_back_exactly(tmp_path):
    """With ``compress_values=True`` the float values are shuffled and deflated by fem as it
    writes whole chunks (`_Rows`); HDF5's filters decode them to the very values of the
    unfiltered file, in every dataset."""
    from fem.expressions import disp

    files = {}
    for compress in (False, True):
        m = frame_and_truss()
        m.response("tip_ux", 2.0 * disp(2, "ux") - disp(2, "uy"), units="mm")
        recorders = [NodeRecorder("tip", ("displacement", "reaction"), nodes=[1, 2, 3]),
                     ElementRecorder("brace", type_name="truss")]
        files[compress] = path = tmp_path / f"compress_{compress}.h5"
        with ResultsWriter(path, m, recorders, flush_every=8, compress_values=compress) as w:
            StaticAnalysis(m, LoadControl(0.05), recorders=[w]).analyze(20)  # 2 chunks + 4
    with h5py.File(files[False], "r") as plain, h5py.File(files[True], "r") as packed:
        names = []
        plain.visititems(lambda name, obj: names.append(name)
                         if isinstance(obj, h5py.Dataset) and obj.ndim and obj.maxshape[0]
                         is None else None)
        assert {"responses/tip_ux", "recorders/tip/displacement", "time"} <= set(names)
        for name in names:
            assert packed[name].compression == "gzip" and packed[name].shuffle, name
            np.testing.assert_array_equal(packed[name][()], plain[name][()], err_msg=name)
        assert plain["responses/tip_ux"].compression is None
        assert np.ptp(plain["recorders/tip/displacement"][:, 1, 0]) > 0
