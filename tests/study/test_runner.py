"""The general study runner (`fem study run`): variants in their own processes, one study file.

Checked on tests/cli/scripts/spring_push.py, a saturating spring F = Fy tanh(k u / Fy) pushed by
a load: its tip displacement has the closed form u = (Fy / k) atanh(load / Fy), and a load above
Fy cannot be carried (the analysis fails to converge), which makes a failing variant.
"""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

import fem.results
from fem.cli import main
from fem.results.study import StudyResults
from fem.script import ScriptError
from fem.study import Study, grid, parse_vary, run_study
from fem.study.variants import Variant, parse_values

ROOT = Path(__file__).resolve().parents[2]
SPRING = ROOT / "tests" / "cli" / "scripts" / "spring_push.py"


def tip(load, k=2.0, Fy=1.0):
    return Fy / k * math.atanh(load / Fy)


def study(*args):
    result = CliRunner().invoke(main, ["study", "run", *map(str, args)])
    return result


def test_values_and_grids():
    assert parse_values("1.0,1.5,2") == [1.0, 1.5, 2]
    assert parse_values("4,circle") == [4, "circle"]
    assert parse_values("[1, 2],'a,b'") == [[1, 2], "a,b"]
    variants = grid(parse_vary(["a=1,2", "b=x,y,z"]))
    assert [v.parameters for v in variants[:4]] == [
        {"a": 1, "b": "x"}, {"a": 1, "b": "y"}, {"a": 1, "b": "z"}, {"a": 2, "b": "x"}]
    assert [v.name for v in variants] == [str(i) for i in range(6)]
    with pytest.raises(ScriptError, match="--vary a: given twice"):
        parse_vary(["a=1", "a=2"])
    with pytest.raises(ScriptError, match="--vary expects name=v1,v2"):
        parse_vary(["1a=3"])


def test_unknown_parameter_stops_the_study_before_it_starts(tmp_path):
    r = study(SPRING, "--vary", "lod=1,2", "--out", tmp_path / "s.h5")
    assert r.exit_code == 1
    assert "variant 0 (lod=1): unknown parameter 'lod'" in r.output
    assert not (tmp_path / "s.h5").exists()


def test_a_failing_variant_is_reported_and_the_others_complete(tmp_path):
    out = tmp_path / "s.h5"
    r = study(SPRING, "--vary", "load=0.5,2.0,0.8", "--set", "steps=10", "--out", out,
              "--workers", 2, "--json")
    assert r.exit_code == 1, r.output
    assert "variant 1 (load=2.0): failed in " in r.stderr
    assert ": static step 5 (pseudo-time 0.5) failed: Newton " \
           "did not converge" in r.stderr
    rows = json.loads(r.stdout)
    assert [row["status"] for row in rows] == ["complete", "failed", "complete"]
    assert [row["parameters"] for row in rows] == [{"load": x} for x in (0.5, 2.0, 0.8)]
    for row, load in ((rows[0], 0.5), (rows[2], 0.8)):
        # the closed form; Newton converges to 1e-8 in displacement
        assert row["peaks"]["tip"] == pytest.approx(tip(load), abs=1e-8)
        assert row["peaks"]["spring_force"] == pytest.approx(load, abs=1e-12)
        assert 0.0 < row["runtime_s"] < 60.0
    # the summary table with plain h5py; every variant's run in the layout of a `fem run` file
    with h5py.File(out, "r") as f:
        assert f.attrs["format"] == "fem-study" and f.attrs["status"] == "failed"
        table = f["summary"][()]
        assert [s.decode() for s in table["status"]] == ["complete", "failed", "complete"]
        np.testing.assert_array_equal(table["load"], [0.5, 2.0, 0.8])
        assert table["peak_tip"][2] == rows[2]["peaks"]["tip"]
        assert "Newton did not converge" in table["message"][1].decode()
        assert f["variants/1/status"][()].rstrip(b"\0") == b"failed"
        assert f["variants/0/responses/tip"].shape == (10,)
    with fem.results.open(out) as res:
        assert isinstance(res, StudyResults)
        with res.variant("2") as run:
            assert run.status == "complete" and run.parameters["load"] == 0.8
            assert run.response("tip").peak().value == rows[2]["peaks"]["tip"]
    info = CliRunner().invoke(main, ["info", str(out)])
    assert info.exit_code == 0 and "2 complete, 1 failed" in info.output
    peaks = CliRunner().invoke(main, ["peaks", str(out), "--json"])
    assert peaks.exit_code == 0
    assert peaks.stderr.startswith(f"warning: {out} is not a complete run: status 'failed' "
                                   "(2 of 3 variants complete)")
    assert json.loads(peaks.stdout)["0/tip"]["value"] == rows[0]["peaks"]["tip"]


def test_resume_skips_complete_variants(tmp_path):
    out = tmp_path / "s.h5"
    first = run_study(Study(SPRING, grid({"load": [0.5, 2.0]}), {"steps": 10}), out, workers=1)
    assert [r.status for r in first.rows] == ["complete", "failed"]
    with h5py.File(out, "r") as f:
        started = f["variants/0"].attrs["start_time"], f["variants/1"].attrs["start_time"]
    time.sleep(1.1)  # start times are to the second
    ran = []
    second = run_study(Study(SPRING, grid({"load": [0.5, 2.0, 0.8]}), {"steps": 10}), out,
                       workers=1, resume=True, report=lambda row: ran.append(row.variant))
    assert ran == ["1", "2"]  # the failed one again, and the new one; not the complete one
    assert [r.status for r in second.rows] == ["complete", "failed", "complete"]
    assert second.rows[0].values == first.rows[0].values
    assert second.rows[0].runtime_s == first.rows[0].runtime_s
    with h5py.File(out, "r") as f:
        assert f["variants/0"].attrs["start_time"] == started[0]
        assert f["variants/1"].attrs["start_time"] != started[1]
    # a variant whose parameters changed is not complete any more
    ran.clear()
    run_study(Study(SPRING, [Variant("0", {"load": 0.6})], {"steps": 10}), out, workers=1,
              resume=True, report=lambda row: ran.append(row.variant))
    assert ran == ["0"]
    with fem.results.open(out) as res:
        assert [r.parameters for r in res.rows] == [{"load": 0.6}]


def test_resume_refuses_a_changed_script(tmp_path):
    script = tmp_path / "spring.py"
    script.write_text(SPRING.read_text())
    out = tmp_path / "s.h5"
    assert study(script, "--vary", "steps=5", "--out", out).exit_code == 0
    script.write_text(SPRING.read_text() + "\n# changed\n")
    r = study(script, "--vary", "steps=5", "--out", out, "--resume")
    assert r.exit_code == 1 and "the script changed since this study was run" in r.output


def test_a_record_scale_over_a_list_matches_fem_run(tmp_path):
    """isolated_sdof.py under 2 s of El Centro at two scales: each variant is the very run
    `fem run` makes (same code), stored dataset for dataset."""
    script = ROOT / "models" / "scripts" / "isolated_sdof.py"
    out = tmp_path / "s.h5"
    r = study(script, "--vary", "scale=1.0,2.15", "--set", "duration=2.0", "--set", "dt=0.01",
              "--out", out, "--json")
    assert r.exit_code == 0, r.output
    rows = json.loads(r.stdout)
    single = tmp_path / "single.h5"
    assert CliRunner().invoke(main, ["run", str(script), "--out", str(single), "--set",
                                     "duration=2.0", "--set", "dt=0.01", "--set",
                                     "scale=2.15"]).exit_code == 0
    with fem.results.open(single) as res:
        assert rows[1]["peaks"] == {n: p.value for n, p in res.peaks().items()}
    # the larger scale moves the isolator further (the first 2 s are nearly linear)
    assert abs(rows[1]["peaks"]["isolator_displacement_x"]) > \
        abs(rows[0]["peaks"]["isolator_displacement_x"])
    with h5py.File(out, "r") as study_file, h5py.File(single, "r") as run_file:
        variant, names = study_file["variants/1"], []
        run_file.visit(names.append)
        assert sorted(names) == sorted(_visit(variant))
        for name in names:
            if isinstance(run_file[name], h5py.Dataset) and name not in ("status", "message"):
                np.testing.assert_array_equal(variant[name][()], run_file[name][()],
                                              err_msg=name)
        assert set(run_file.attrs) <= set(variant.attrs)


def _visit(group):
    names = []
    group.visit(names.append)
    return names


@pytest.mark.parametrize(("stop", "inherited"),
                         [(signal.SIGINT, signal.SIG_DFL), (signal.SIGINT, signal.SIG_IGN),
                          (signal.SIGHUP, signal.SIG_DFL), (signal.SIGQUIT, signal.SIG_DFL)],
                         ids=["default", "ignored", "sighup", "sigquit"])
def test_ctrl_c_stops_the_study_and_keeps_the_finished_variants(tmp_path, stop, inherited):
    """SIGINT to the client alone: it passes it on to the running variant, which stops after
    its current step; the finished variants stay complete, the rest is not run. Also when the
    client starts with SIGINT ignored, as a background job of a script does (Python then
    leaves it ignored unless the program installs a handler), and for SIGHUP (the terminal
    closed) and SIGQUIT (Ctrl-\\), which stop a study as they stop a run."""
    out = tmp_path / "s.h5"
    fem_cli = [sys.executable, "-c", "from fem.cli import console; console()"]
    proc = subprocess.Popen(
        [*fem_cli, "study", "run", str(SPRING), "--vary", "pause=0.0,0.0,0.1,0.1",
         "--set", "steps=200", "--out", str(out), "--workers", "1"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path,
        preexec_fn=lambda: signal.signal(signal.SIGINT, inherited))
    seen = []
    while len(seen) < 2:  # a line per finished variant on stderr (no terminal, no bar)
        line = proc.stderr.readline()
        assert line, f"the study ended early: {proc.communicate()}"
        if "complete" in line:
            seen.append(line)
    time.sleep(0.5)
    os.kill(proc.pid, stop)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "study interrupted (interrupted: 2 of 4 variants complete)" in err
    assert not (tmp_path / "s.h5.lock").exists()
    with fem.results.open(out) as res:
        assert res.status == "interrupted"
        assert [r.status for r in res.rows] == ["complete", "complete", "interrupted",
                                                "pending"]
        assert res.names == ["0", "1", "2"]
        with res.variant("2") as run:
            assert run.status == "interrupted" and 0 < run.rows < 200
        with res.variant("1") as run:
            assert run.rows == 200
