"""``fem run`` on openseespy scripts: detected by their import (or --opensees), every analysis
step in one HDF5 results file, a stage per analysis, with progress."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

from fem.cli import main
from fem.script import run_script

DATA = Path(__file__).resolve().parents[1] / "data" / "opensees"

# a truss of one bar with a mass at its free end, the model of both scripts below
TRUSS = '''ops.wipe()
ops.model("basic", "-ndm", 2, "-ndf", 2)
ops.node(1, 0.0, 0.0)
ops.node(2, 100.0, 0.0, "-mass", 0.01, 0.01)
ops.fix(1, 1, 1)
ops.fix(2, 0, 1)
ops.uniaxialMaterial("Elastic", 1, 300.0)
ops.element("truss", 1, 1, 2, 1.0, 1)
'''

TRANSIENT = '''import openseespy.opensees as ops
''' + TRUSS + '''ops.timeSeries("Linear", 1)
ops.pattern("Plain", 1, 1)
ops.load(2, 5.0, 0.0)
ops.test("NormDispIncr", 1e-12, 10)
ops.algorithm("Newton")
ops.integrator("LoadControl", 0.5)
ops.analysis("Static")
ops.analyze(2)
ops.loadConst("-time", 0.0)
ops.wipeAnalysis()
ops.timeSeries("Path", 2, "-dt", 0.1, "-values", 0.0, 1.0, 0.0)
ops.pattern("UniformExcitation", 2, 1, "-accel", 2)
ops.integrator("Newmark", 0.5, 0.25)
ops.analysis("Transient")
for _ in range(50):
    ops.analyze(1, 0.01)
'''


class Progress:
    def __init__(self):
        self.stages, self.fractions = [], []

    def start(self, stage):
        self.stages.append(stage)

    def update(self, fraction):
        self.fractions.append(fraction)

    def finish(self):
        pass


def test_truss_example_into_one_file(tmp_path):
    result = run_script(DATA / "ElasticTruss.py", tmp_path / "truss.h5")
    assert result.status == "complete" and result.rows == 1
    with h5py.File(result.path) as f:
        disp = f["recorders/nodes/displacement"][-1]
        tags = list(f["recorders/nodes/displacement"].attrs["tags"])
    node4 = disp[tags.index(4)]
    assert node4 == pytest.approx([0.53009277713228375450, -0.17789363846931768864], rel=1e-12)


def test_static_then_transient_stages_and_progress(tmp_path):
    script = tmp_path / "osc.py"
    script.write_text(TRANSIENT)
    progress = Progress()
    result = run_script(script, tmp_path / "osc.h5", progress=progress)
    assert result.status == "complete", result.message
    assert result.rows == 2 + 50
    assert progress.stages == ["static 1", "transient 2"]
    assert progress.fractions[-1] == 1.0  # the time past the Path's end
    assert progress.fractions[-31] == pytest.approx(0.2 / 0.2)
    with h5py.File(result.path) as f:
        time = f["time"][:]
    np.testing.assert_allclose(time[2:], 0.01 * np.arange(1, 51), atol=1e-12)


def test_cli_opensees_flag_for_a_script_without_import(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the script writes modes/Periods.txt
    out = tmp_path / "eig.h5"
    got = CliRunner().invoke(main, ["run", "--opensees", str(DATA / "EigenAnal_twoStoreyFrame1.py"),
                                    "--out", str(out)], catch_exceptions=False)
    assert got.exit_code == 0, got.output
    assert "complete, 1 steps" in got.output


def test_hdf5_recorder_writes_a_results_file(tmp_path):
    import fem.opensees as ops

    path = tmp_path / "osc.h5"
    source = TRANSIENT.replace('ops.timeSeries("Linear", 1)',
                               f'ops.recorder("hdf5", "-file", {str(path)!r})\n'
                               'ops.timeSeries("Linear", 1)')
    exec(compile(source.replace("openseespy.opensees", "fem.opensees"), "osc", "exec"), {})
    ops.wipe()
    got = CliRunner().invoke(main, ["info", str(path)])
    assert got.exit_code == 0 and "complete" in got.output, got.output
    with h5py.File(path) as f:
        assert len(f["time"]) == 52


PARAMETRIZED = '''import openseespy.opensees as ops
PARAMETERS = {"load": 5.0, "steps": 20, "label": "base"}
''' + TRUSS + '''ops.timeSeries("Constant", 1)
ops.pattern("Plain", 1, 1)
ops.load(2, PARAMETERS["load"], 0.0)
ops.test("NormDispIncr", 1e-12, 10)
ops.algorithm("Newton")
ops.integrator("Newmark", 0.5, 0.25)
ops.analysis("Transient")
for _ in range(PARAMETERS["steps"]):
    ops.analyze(1, 0.01)
final = ops.nodeDisp(2, 1)
'''


def _final_displacement(path):
    with h5py.File(path) as f:
        disp = f["recorders/nodes/displacement"][:]
        tags = list(f["recorders/nodes/displacement"].attrs["tags"])
    return disp[:, tags.index(2), 0]


def test_cli_set_reaches_an_opensees_script(tmp_path, openseespy):
    """--set name=value fills the script's PARAMETERS dict (checked against the defaults'
    types); the defaults are what the unchanged script computes under real OpenSees."""
    script = tmp_path / "step.py"
    script.write_text(PARAMETRIZED)
    base, pushed = tmp_path / "base.h5", tmp_path / "pushed.h5"
    for out, sets in ((base, []), (pushed, ["--set", "load=10.0", "--set", "steps=30"])):
        got = CliRunner().invoke(main, ["run", str(script), "--out", str(out), *sets],
                                 catch_exceptions=False)
        assert got.exit_code == 0, got.output
    info = CliRunner().invoke(main, ["info", str(pushed)]).output
    assert 'parameters: {"load": 10.0, "steps": 30, "label": "base"}' in info
    u0, u1 = _final_displacement(base), _final_displacement(pushed)
    assert (len(u0), len(u1)) == (20, 30)
    np.testing.assert_allclose(u1[:20], 2.0 * u0, rtol=1e-12)  # a linear model: twice the load
    namespace = {}
    exec(compile(PARAMETRIZED, "step", "exec"), namespace)  # real openseespy, the defaults
    assert u0[-1] == pytest.approx(namespace["final"], rel=1e-10)


@pytest.mark.parametrize("sets,words", [
    (["--set", "load=heavy"], "--set load: expected a number (default 5.0), got 'heavy'"),
    (["--set", "steep=3"], "unknown parameter 'steep' for script step.py (valid: load, steps, "
                           "label)"),
])
def test_cli_set_on_an_opensees_script_refuses_bad_values(tmp_path, sets, words):
    script = tmp_path / "step.py"
    script.write_text(PARAMETRIZED)
    got = CliRunner().invoke(main, ["run", str(script), "--out", str(tmp_path / "x.h5"), *sets])
    assert got.exit_code != 0
    assert words in got.output and len(got.output.strip().splitlines()) == 1, got.output


def test_opensees_script_parameters_must_be_a_literal(tmp_path):
    script = tmp_path / "bad.py"
    script.write_text(PARAMETRIZED.replace('PARAMETERS = {"load": 5.0, "steps": 20, '
                                           '"label": "base"}', "PARAMETERS = dict(load=5.0)"))
    got = CliRunner().invoke(main, ["run", str(script), "--set", "load=1.0"])
    assert got.exit_code != 0 and "PARAMETERS (line 2) must be a dict literal" in got.output
