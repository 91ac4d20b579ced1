"""Every `fem` command on a small model, and its error paths (click's CliRunner, in-process).

The model is the example script models/scripts/portal_pushover.py, shortened to 400 pushover
steps; its closed-form checks are in test_portal_pushover.py.
"""

import csv
import io
import json
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

import fem
import fem.results
from fem import plotting
from fem.cli import _ProgressBar, main

ROOT = Path(__file__).resolve().parents[2]
PORTAL = ROOT / "models" / "scripts" / "portal_pushover.py"
SPRING = Path(__file__).parent / "scripts" / "spring_push.py"
STEPS = 400


def fem_cli(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def one_error_line(result, *words):
    """The run failed with exit code 1 and one `error:` line naming `words`, no traceback."""
    assert result.exit_code == 1, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    assert "Traceback" not in result.output
    for w in words:
        assert str(w) in lines[0]
    return lines[0]


@pytest.fixture(scope="module")
def portal(tmp_path_factory):
    path = tmp_path_factory.mktemp("cli") / "portal.h5"
    result = fem_cli("run", PORTAL, "--out", path, "--set", f"steps={STEPS}",
                     "--set", "record_every=7")
    assert result.exit_code == 0, result.output
    assert result.stdout.strip() == f"{path}: complete, {STEPS + 10} steps"
    return path


def test_help_and_version():
    result = fem_cli("--help")
    for command in ("run", "info", "peaks", "plot", "export", "demo"):
        assert command in result.output
    assert fem_cli("--version").output.strip() == f"fem, version {fem.__version__}"


def test_info(portal):
    result = fem_cli("info", portal)
    assert result.exit_code == 0
    out = result.output
    for words in ["status:     complete", f"steps:      {STEPS + 10}, time 0.1 to 2",
                  "stage 'gravity': 10 steps (StaticAnalysis)",
                  f"stage 'pushover': {STEPS} steps (StaticAnalysis)", "units:      kN, mm, s",
                  "roof_drift [mm], base_shear [kN], base_shear_ratio [-]",
                  "recorder 'nodes' (node, every 1, 410 rows): displacement (4 x 3); "
                  "reaction (4 x 3)",
                  # every 7th step of each stage and each stage's last: 1 + 1 + 57 + 1
                  "recorder 'frame' (element elastic_beam_2d, every 7, 60 rows)",
                  '"steps": 400', "model:      4 nodes (ndm 2, 3 DOFs/node); elements: "
                                  "elastic_beam_2d x 3"]:
        assert words in out, out


def test_peaks_json_parses_and_matches_the_file(portal):
    result = fem_cli("peaks", portal, "--json")
    assert result.exit_code == 0
    peaks = json.loads(result.stdout)
    assert peaks.pop("@file") == {"path": str(portal), "status": "complete", "complete": True,
                                  "truncated": False, "message": ""}
    assert result.stderr == ""  # a complete file: no warning
    with fem.results.open(portal) as res:
        assert list(peaks) == list(res.responses)
        for name, p in peaks.items():
            values, t = res.response(name).values, res.time
            i = int(np.argmax(np.abs(values)))
            assert p == {"value": values[i], "time": t[i], "units": res.responses[name]}
    assert peaks["base_shear_ratio"]["value"] == pytest.approx(0.1, rel=1e-9)
    assert peaks["left_column_axial"]["time"] == pytest.approx(1.0, abs=1e-12)


def test_peaks_text(portal):
    lines = fem_cli("peaks", portal).stdout.splitlines()
    assert len(lines) == 4
    assert lines[1].split() == ["base_shear", "50", "kN", "at", "time", "2"]


def test_plot_default_and_requested_panels(portal, tmp_path):
    result = fem_cli("plot", portal)
    assert result.exit_code == 0
    png = portal.with_suffix(".png")
    assert result.stdout.strip() == f"wrote {png}"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    pdf = tmp_path / "fig.pdf"
    result = fem_cli("plot", portal, "nodes/displacement/3/ux", "--hysteresis", "roof_drift",
                     "base_shear", "--trajectory", "nodes/displacement/3/ux",
                     "nodes/displacement/3/uy", "--out", pdf, "--title", "portal")
    assert result.exit_code == 0, result.output
    assert pdf.read_bytes()[:5] == b"%PDF-"


def test_plotted_lines_are_the_recorded_data(portal):
    with fem.results.open(portal) as res:
        ux, drift, shear = (res.series(s) for s in
                            ("nodes/displacement/3/ux", "roof_drift", "base_shear"))
    fig = plotting.figure([ux], [(drift, shear)], [(ux, drift)])
    history, loop, orbit = fig.axes
    np.testing.assert_array_equal(history.lines[0].get_xydata(),
                                  np.column_stack([ux.time, ux.values]))
    np.testing.assert_array_equal(loop.lines[0].get_xydata(),
                                  np.column_stack([drift.values, shear.values]))
    assert loop.get_xlabel() == "roof_drift [mm]" and loop.get_ylabel() == "base_shear [kN]"
    np.testing.assert_array_equal(orbit.lines[0].get_xydata(),
                                  np.column_stack([ux.values, drift.values]))


def test_plot_errors(portal, tmp_path):
    one_error_line(fem_cli("plot", portal, "nope"), "no named response 'nope'", "roof_drift")
    one_error_line(fem_cli("plot", portal, "--hysteresis", "frame/local_force/1/N_i",
                           "base_shear"), "not recorded at the same steps", "60 and 410 rows")
    one_error_line(fem_cli("plot", portal, "--out", tmp_path / "x.jpg"),
                   "use one of .png, .pdf, .svg")


def test_export_csv(portal, tmp_path):
    folder = tmp_path / "csv"
    result = fem_cli("export", portal, "--csv", folder)
    assert result.exit_code == 0
    assert result.stdout.strip() == f"wrote 6 CSV files to {folder}"
    assert sorted(str(p.relative_to(folder)) for p in folder.rglob("*.csv")) == [
        "recorders/frame/local_force.csv", "recorders/nodes/displacement.csv",
        "recorders/nodes/reaction.csv", "responses.csv", "stages.csv", "steps.csv"]

    def read(name):
        with (folder / name).open() as f:
            rows = list(csv.reader(f))
        return rows[0], rows[1:]

    with fem.results.open(portal) as res:
        header, rows = read("responses.csv")
        assert header == ["time", *res.responses]
        data = np.array(rows, dtype=float)
        np.testing.assert_array_equal(data[:, 0], res.time)  # exact: shortest repr
        np.testing.assert_array_equal(data[:, 1], res.response("roof_drift").values)
        header, rows = read("recorders/nodes/displacement.csv")
        assert header[:4] == ["time", "node1_ux", "node1_uy", "node1_rz"]
        col = header.index("node3_ux")
        np.testing.assert_array_equal(np.array(rows, float)[:, col],
                                      res.node(3, "displacement", "ux").values)
        header, rows = read("recorders/frame/local_force.csv")
        assert len(rows) == 60 and header[1] == "element1_N_i"
        assert read("stages.csv")[1] == [["0", "gravity", "0", "10"],
                                         ["1", "pushover", "10", str(STEPS)]]
        header, rows = read("steps.csv")
        assert header == ["row", "time", "step", "stage", "dt", "iterations", "substeps",
                          "retries"]
        assert rows[10][:4] == ["10", repr(float(res.time[10])), "1", "1"]


@pytest.mark.parametrize("command", ["info", "peaks", "plot", "export"])
def test_every_file_command_refuses_bad_files(tmp_path, portal, command):
    text = tmp_path / "text.h5"
    text.write_text("not hdf5")
    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as f:
        f["x"] = 1
    truncated = tmp_path / "cut.h5"  # its root group is beyond the cut
    truncated.write_bytes(portal.read_bytes()[: portal.stat().st_size // 10])
    extra = ["--csv", tmp_path / "out"] if command == "export" else []
    for path, words in [(tmp_path / "missing.h5", "no such file"),
                        (text, "not an HDF5 file"), (foreign, "not a fem results file"),
                        (truncated, "truncated file")]:
        one_error_line(fem_cli(command, path, *extra), path, words)
    debug = fem_cli(command, text, *extra, "--debug")
    assert debug.exit_code == 1 and isinstance(debug.exception, fem.results.ResultsFileError)


def test_run_errors_before_the_script_runs(tmp_path):
    one_error_line(fem_cli("run", tmp_path / "nope.py"), "nope.py: no such file")
    one_error_line(fem_cli("run", SPRING, "--set", "stpes=3"),
                   "unknown parameter 'stpes'", "valid: steps, load, k, Fy, pause")
    one_error_line(fem_cli("run", SPRING, "--set", "steps"), "--set expects name=value")
    bad = tmp_path / "bad.py"
    bad.write_text("def run(session:\n")
    one_error_line(fem_cli("run", bad), "bad.py: syntax error at line 1")
    one_error_line(fem_cli("run", SPRING, "--out", tmp_path / "no" / "x.h5"), "does not exist")


def test_run_never_evaluates_set_values(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = fem_cli("run", SPRING, "--set", "label=__import__('os').system('touch pwned')")
    one_error_line(result, "--set label", "is not a Python literal")
    assert list(tmp_path.iterdir()) == []  # neither a results file nor 'pwned'
    result = fem_cli("run", SPRING, "-q", "--set", "label='__import__(\"os\")'",
                     "--set", "steps=5")
    assert result.exit_code == 0
    with fem.results.open(tmp_path / "spring_push.h5") as res:
        assert res.parameters["label"] == '__import__("os")'
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spring_push.h5"]


def test_run_failures_print_one_line_and_keep_the_file(tmp_path):
    out = tmp_path / "f.h5"
    line = one_error_line(fem_cli("run", SPRING, "-q", "--out", out, "--set", "load=1.6"),
                          "run failed: static step 63 (pseudo-time 0.63) failed",
                          f"62 steps saved in {out}")
    assert "did not converge" in line
    with fem.results.open(out) as res:
        assert (res.status, res.rows) == ("failed", 62)
    debug = fem_cli("run", SPRING, "-q", "--out", out, "--set", "load=1.6", "--debug")
    assert debug.exit_code == 1
    assert "Traceback" in debug.stderr and "ConvergenceError" in debug.stderr
    script = tmp_path / "raises.py"
    script.write_text("def run(session):\n    raise RuntimeError('no model yet')\n")
    one_error_line(fem_cli("run", script, "--out", tmp_path / "r.h5"),
                   "run failed: RuntimeError: no model yet (raises.py, line 2)",
                   "no results file written")


def test_demo_prints_peaks_beside_the_paper_and_the_ode_and_checks_them(tmp_path, script_runs):
    """The 3D building; the first 6.5 s of the record hold the peaks (t = 6.1 s): the check
    against the paper's direct integration and the ODE integration passes; at scale 1 (1 s
    of it) the paper check must fail. The two runs are those tests/models checks further
    (tests/conftest.py: made once)."""
    out = tmp_path / "demo.h5"
    result = fem_cli("demo", "--check", "-q", "--out", out, "--set", "duration=6.5")
    assert result.exit_code == 0, result.output + result.stderr
    script_runs.add("shear_building.py", {"duration": 6.5}, out)
    script_runs.add("shear_building_ode.py", {"duration": 6.5}, tmp_path / "demo_ode.h5")
    rows = {line.split("(")[0].strip(): line.split(")")[1].split() for line in
            result.output.splitlines() if line.startswith("peak")}
    assert set(rows) == {"peak isolation-system displacement", "peak roof absolute acceleration",
                         "peak superstructure drift"}
    fem, sap, direct, _, ode, _ = rows["peak isolation-system displacement"]
    assert float(fem) == pytest.approx(163.6, rel=0.03)
    assert float(fem) == pytest.approx(float(ode), rel=0.03)
    assert [sap, direct] == ["160.5", "163.6"]
    assert (tmp_path / "demo_ode.h5").is_file()
    failing = fem_cli("demo", "--check", "-q", "--out", tmp_path / "scale1.h5", "--set",
                      "duration=1.0", "--set", "scale=1.0")
    assert failing.exit_code == 1 and "--check" in failing.stderr


def test_progress_bar_shows_each_stage(monkeypatch):
    err = io.StringIO()
    monkeypatch.setattr(sys, "stderr", err)
    bar = _ProgressBar()
    for stage in ("gravity", "pushover"):
        bar.start(stage)
        for k in range(1, 11):
            bar.update(k / 10)
        assert bar._done == _ProgressBar.STEPS
        bar.finish()
    assert "gravity" in err.getvalue() and "pushover" in err.getvalue()
