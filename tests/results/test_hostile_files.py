"""Files that must not fool or exhaust the reader, exports that cannot collide, and warnings
that a result is physically meaningless (issue 10 items 6-8)."""

import json
import logging
import resource
import subprocess
import sys

import h5py
import numpy as np
import pytest
from fem.integrators.load_control import LoadControl
from fem.integrators.newmark import Newmark

import fem.results
from fem import Linear, Model, StaticAnalysis
from fem.groundmotion import GroundMotion
from fem.recorders import NodeRecorder
from fem.results import ResultsFileError, ResultsWriter
from fem.results.export import export_csv, layout
from fem.transient import TransientAnalysis
from tests.results.test_write_read import TIP, cantilever

FEM = [sys.executable, "-c", "from fem.cli import console; console()"]  # the `fem` command


def small_file(path, recorders=(), steps=3):
    m = cantilever()
    with ResultsWriter(path, m, recorders) as w:
        StaticAnalysis(m, LoadControl(1.0 / steps), recorders=[w]).analyze(steps)
    return path


def test_a_crafted_file_declaring_huge_datasets_cannot_exhaust_memory(tmp_path):
    """A file of a few kB whose datasets declare 1e10 rows (74.5 GiB of float64): the reader
    counts only the rows the file holds; a dataset read whole is refused by its size."""
    path = small_file(tmp_path / "crafted.h5")
    with h5py.File(path, "r+") as f:
        for name in ("time", "step", "stage", "dt", "iterations", "substeps", "retries",
                     "responses/tip", "responses/base_moment"):
            f[name].resize(10**10, axis=0)
        del f["model/elements/elastic_beam_2d/tags"]
        f.create_dataset("model/elements/elastic_beam_2d/tags", shape=(10**10,),
                         dtype=np.int64)  # contiguous, never written
    assert path.stat().st_size < 200_000

    def limited():  # 2 GiB of address space: a 74.5 GiB allocation fails at once
        resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))

    info = subprocess.run([*FEM, "info", str(path)], capture_output=True, text=True,
                          timeout=120, preexec_fn=limited)
    assert info.returncode == 1 and "MemoryError" not in info.stderr
    assert info.stderr.strip().splitlines() == [
        f"error: {path}: dataset model/elements/elastic_beam_2d/tags declares (10000000000,) x "
        f"8 bytes, more than a file of {path.stat().st_size} bytes holds: damaged or crafted "
        "file"]
    with fem.results.open(path) as res:  # the steps it really holds
        assert res.rows == 3
        np.testing.assert_allclose(res.response("tip").values, TIP * np.arange(1, 4) / 3,
                                   rtol=1e-9)


@pytest.mark.parametrize("bad", ["..", "a\\b", "c:d", "x y"])
def test_names_that_are_not_safe_are_refused_when_read(tmp_path, bad):
    path = small_file(tmp_path / "names.h5", [NodeRecorder("nodes")])
    with h5py.File(path, "r+") as f:
        f.move("recorders/nodes", f"recorders/{bad}")
    with pytest.raises(ResultsFileError, match="is not 1 to 64 characters among letters"):
        fem.results.open(path)


def test_export_layout_keeps_recorders_apart_and_refuses_collisions(tmp_path):
    """On main, recorders 'nodes' (absolute_acceleration) and 'nodes_absolute' (acceleration)
    both wrote nodes_absolute_acceleration.csv: one silently overwrote the other."""
    recorders = [NodeRecorder("nodes", ("displacement", "absolute_acceleration")),
                 NodeRecorder("nodes_absolute", ("acceleration",), dofs=("uy",))]
    path = small_file(tmp_path / "two.h5", recorders)
    with fem.results.open(path) as res:
        written = export_csv(res, tmp_path / "csv")
        assert len(set(written)) == len(written) == 6
        assert sorted(p.relative_to(tmp_path / "csv").as_posix()
                      for p in (tmp_path / "csv").rglob("*.csv")) == [
            "recorders/nodes/absolute_acceleration.csv", "recorders/nodes/displacement.csv",
            "recorders/nodes_absolute/acceleration.csv", "responses.csv", "stages.csv",
            "steps.csv"]
        header = (tmp_path / "csv/recorders/nodes_absolute/acceleration.csv").read_text()
        assert header.splitlines()[0] == "time,node1_uy,node2_uy"
    case = small_file(tmp_path / "case.h5", [NodeRecorder("Nodes"), NodeRecorder("nodes")])
    with fem.results.open(case) as res, pytest.raises(
            ResultsFileError, match="CSV files recorders/Nodes/displacement.csv and "
                                    "recorders/nodes/displacement.csv would be the same file"):
        layout(res)


def test_a_response_passing_its_limit_warns_once_on_stderr_and_in_the_file(tmp_path, caplog):
    m = Model(ndm=2)
    m.node(1, 0.0, 0.0)
    m.node(2, 1000.0, 0.0)
    m.fix(1)
    m.fix(2, "uy", "rz")
    m.element("truss", 1, (1, 2), E=1.0, A=1.0)  # k = 1e-3 kN/mm
    m.pattern("p", series=Linear()).load(2, fx=0.1)  # u = 100 t mm
    m.response("stroke", lambda s: s.disp(2, "ux"), units="mm", description="actuator stroke",
               limit=50.0)
    path = tmp_path / "limit.h5"
    with caplog.at_level(logging.WARNING, logger="fem"):
        with ResultsWriter(path, m) as w:
            StaticAnalysis(m, LoadControl(0.1), recorders=[w]).analyze(10)
    message = ("named response 'stroke' = 60 mm at time 0.6 passes its limit 50 mm (actuator "
               "stroke): the results beyond it are physically meaningless")
    assert [r.getMessage() for r in caplog.records] == [message]  # once, at its first step
    with h5py.File(path, "r") as f:
        assert json.loads(f.attrs["warnings"]) == [message]
    with pytest.raises(fem.ModelError, match="limit must be a positive number"):
        m.response("other", lambda s: 0.0, limit=float("nan"))


def test_dt_beyond_the_record_step_warns_once(caplog):
    m = Model(ndm=2, ndf=2)
    m.node(1, 0.0, 0.0)
    m.node(2, 1.0, 0.0)
    m.fix(1)
    m.fix(2, "uy")
    m.element("truss", 1, (1, 2), E=40.0, A=1.0)
    m.mass(2, 0.1)
    record = GroundMotion(np.sin(np.arange(200) * 0.3), 0.01, units="mm/s^2", name="test rec")
    m.uniform_excitation("x", record)
    with caplog.at_level(logging.WARNING, logger="fem"):
        TransientAnalysis(m, Newmark()).analyze(0.5, 0.005)
    assert caplog.records == []
    with caplog.at_level(logging.WARNING, logger="fem"):
        analysis = TransientAnalysis(m, Newmark())
        analysis.analyze(0.2, 0.02)
        analysis.analyze(0.2, 0.02)
    assert [r.getMessage() for r in caplog.records] == [
        "time step dt = 0.02 s exceeds the time step 0.01 s of record test rec: the analysis "
        "steps over its samples (use dt <= 0.01 s)"]
