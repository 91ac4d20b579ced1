"""Study files as safe as run files: one writer (the lock), `.part`-then-rename (a lesser study
never replaces a complete study or run), a kill -9 of the client (its workers die with it, the
file says so, --resume continues), a file-size limit mid-study (the finished variants stay
readable), linear growth, and a grid size that needs --yes.

The variants run tests/cli/scripts/spring_push.py, u(t) = (Fy / k) atanh(load t / Fy) (loads
above Fy = 1 fail to converge), or a trivial one-truss script written into tmp_path.
"""

import json
import math
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import pytest
from click.testing import CliRunner

import fem.results
from fem.cli import main
from fem.results.study import Row, StudyResults, StudyWriter
from fem.results.writer import temporary_path
from fem.script import run_script

ROOT = Path(__file__).resolve().parents[2]
SPRING = ROOT / "tests" / "cli" / "scripts" / "spring_push.py"
FEM = [sys.executable, "-c", "from fem.cli import console; console()"]  # the `fem` command

TRIVIAL = '''
from fem import Linear, Model, StaticAnalysis
from fem.integrators.load_control import LoadControl

PARAMETERS = {"x": 1.0}


def run(session, x):
    m = Model(ndm=2, ndf=2)
    m.node(1, 0.0, 0.0)
    m.node(2, 1.0, 0.0)
    m.fix(1)
    m.fix(2, "uy")
    m.element("truss", 1, (1, 2), E=1.0, A=1.0)
    m.pattern("push", series=Linear()).load(2, fx=x)
    m.response("tip", lambda s: s.disp(2, "ux"))
    recorders = session.start(m)
    analysis = StaticAnalysis(m, LoadControl(0.5), recorders=recorders)
    with session.stage("push", analysis) as progress:
        analysis.analyze(2, progress=progress)
'''


def tip(load, k=2.0, Fy=1.0):
    return Fy / k * math.atanh(load / Fy)


def study(*args):
    return CliRunner().invoke(main, ["study", "run", *map(str, args)])


def study_process(*args, preexec=None):
    return subprocess.Popen([*FEM, "study", "run", *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, preexec_fn=preexec)


def wait_for_line(proc, text: str, count: int = 1) -> list[str]:
    """Lines of `proc`'s stderr up to the `count`-th that holds `text`."""
    lines, seen = [], 0
    while seen < count:
        line = proc.stderr.readline()
        assert line, f"the study ended early: {lines} {proc.communicate()}"
        lines.append(line)
        seen += text in line
    return lines


def children(pid: int) -> list[int]:
    """Processes whose parent is `pid` (Linux /proc)."""
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(entry.name))
    return out


def alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def test_a_second_study_into_the_same_file_refuses_and_the_first_completes(tmp_path):
    out = tmp_path / "s.h5"
    # variant 1 takes 10 s (100 steps of 0.1 s): the second study starts while it runs, on a
    # loaded machine too (with 2 s, it once found the first study finished)
    (tmp_path / "v.json").write_text(json.dumps([{"load": 0.5}, {"load": 0.8, "pause": 0.1}]))
    first = study_process(SPRING, "--variants", tmp_path / "v.json", "--set", "steps=100",
                          "--out", out, "--workers", 1)
    try:
        wait_for_line(first, "variant 0")  # running, its first variant stored
        second = study(SPRING, "--vary", "load=0.6", "--set", "steps=5", "--out", out)
        assert second.exit_code == 1
        assert f"results file {out} is being written by process {first.pid}" in second.output
        _, err = first.communicate(timeout=120)
    finally:
        first.kill()
    assert first.returncode == 0, err
    with fem.results.open(out) as res:
        assert res.status == "complete" and res.names == ["0", "1"]
        assert [r.parameters for r in res.rows] == [{"load": 0.5}, {"load": 0.8, "pause": 0.1}]
        with res.variant("1") as run:
            assert run.response("tip").values[-1] == pytest.approx(tip(0.8), abs=1e-8)
    assert not temporary_path(out).exists()


def test_a_failed_study_replaces_neither_a_complete_study_nor_a_complete_run(tmp_path):
    out = tmp_path / "s.h5"
    # one worker process per study: the variants take milliseconds, a worker's start seconds
    assert study(SPRING, "--vary", "load=0.5,0.8", "--set", "steps=5", "--workers", 1,
                 "--out", out).exit_code == 0
    r = study(SPRING, "--vary", "load=2.0", "--set", "steps=10", "--out", out)
    assert r.exit_code == 1
    part = temporary_path(out)
    assert (f"{part}: study failed (1 of 1 variants failed: 0; s.h5 holds a complete run or "
            "study, which a lesser one does not replace: this study is kept in s.h5.part)") \
        in r.stderr
    with fem.results.open(out) as res:  # the complete study, untouched
        assert res.status == "complete"
        assert [r.parameters for r in res.rows] == [{"load": 0.5}, {"load": 0.8}]
    with fem.results.open(part) as res:
        assert res.status == "failed" and [r.status for r in res.rows] == ["failed"]
    # the kept .part is not overwritten by the next study; --resume continues it
    r = study(SPRING, "--vary", "load=0.5,0.8", "--set", "steps=5", "--workers", 1, "--out", out)
    assert r.exit_code == 1
    assert (f"{part} holds the variants of an earlier study into s.h5 that did not finish (1 "
            "variants stored, status failed): continue it with --resume") in r.output
    r = study(SPRING, "--vary", "load=0.5,0.6", "--set", "steps=5", "--workers", 1, "--out", out,
              "--resume")
    assert r.exit_code == 0, r.output
    assert not part.exists()
    with fem.results.open(out) as res:
        assert res.status == "complete"
        assert [r.parameters for r in res.rows] == [{"load": 0.5}, {"load": 0.6}]
    # a complete `fem run` file is not replaced by a failed study either
    run_file = tmp_path / "r.h5"
    assert CliRunner().invoke(main, ["run", str(SPRING), "--out", str(run_file), "-q",
                                     "--set", "steps=5"]).exit_code == 0
    assert study(SPRING, "--vary", "load=2.0", "--set", "steps=10",
                 "--out", run_file).exit_code == 1
    with fem.results.open(run_file) as res:
        assert res.complete and not isinstance(res, StudyResults) and res.rows == 5


def test_kill_9_of_the_client_kills_its_workers_and_resume_continues(tmp_path):
    out = tmp_path / "s.h5"
    # variants 1 and 2 take 10 s (200 steps of 0.05 s): still running when variant 0 is done
    grid = ["--vary", "pause=0.0,0.05,0.05", "--set", "steps=200", "--out", out]
    proc = study_process(SPRING, *grid, "--workers", 2)
    try:
        wait_for_line(proc, "variant 0 (pause=0.0): complete")
        workers = children(proc.pid)
        assert len(workers) >= 2
        os.kill(proc.pid, signal.SIGKILL)
        proc.communicate(timeout=30)
    finally:
        proc.kill()
    deadline = time.monotonic() + 15.0  # PR_SET_PDEATHSIG: at once; the poll: within 1 s
    while any(alive(p) for p in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [p for p in workers if alive(p)]
    part = temporary_path(out)
    assert not out.exists()
    info = CliRunner().invoke(main, ["info", str(part)])
    assert info.exit_code == 0
    assert (f"status:     running (killed: its client, process {proc.pid}, is gone; the file "
            "holds the variants stored before, and --resume continues it)") in info.output
    with h5py.File(part, "r") as f:
        assert f.attrs["pid"] == proc.pid and f.attrs["host"] == os.uname().nodename
    again = study(SPRING, *grid, "--workers", 2, "--resume")
    assert again.exit_code == 0, again.output
    assert "variant 0 " not in again.stderr and "variant 1 (pause=0.05): complete" in \
        again.stderr
    with fem.results.open(out) as res:
        assert res.status == "complete" and res.names == ["0", "1", "2"]
        assert "pid" in res.attrs and res.attrs["pid"] != proc.pid


def test_a_file_size_limit_stops_the_study_and_keeps_the_finished_variants(tmp_path):
    """RLIMIT_FSIZE stands for a full disk: the study stops at the variant that does not fit,
    as `failed`, and says what it saved; the variants before are readable."""
    script = tmp_path / "trivial.py"
    script.write_text(TRIVIAL)
    one = run_script(script, tmp_path / "one.h5", {})
    assert one.status == "complete"
    size = (tmp_path / "one.h5").stat().st_size
    limit = 4 * size + 150_000  # the study's own attributes and summary, and 3 to 4 variants

    def preexec():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    out = tmp_path / "s.h5"
    proc = study_process(script, "--vary", "x=" + ",".join(str(i) for i in range(1, 13)),
                         "--out", out, "--workers", 1, preexec=preexec)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 1, err
    with fem.results.open(out) as res:
        stored = res.names
        assert res.status == "failed" and 1 <= len(stored) < 12
        assert res.message == (f"cannot write study file {temporary_path(out)}: the file-size "
                               f"limit is reached; the study stopped with {len(stored)} of 12 "
                               f"variants stored ({len(stored)} complete)")
        assert f"{out}: study failed ({res.message})" in err
        statuses = [r.status for r in res.rows]
        assert statuses[:len(stored)] == ["complete"] * len(stored)
        assert statuses[len(stored)] == "failed"
        assert res.rows[len(stored)].message.startswith("not stored: cannot write study file")
        for name in stored:  # x u = 1 (E A = L = 1)
            with res.variant(name) as run:
                assert run.response("tip").values[-1] == pytest.approx(
                    float(int(name) + 1), rel=1e-12)
    assert out.stat().st_size <= limit


def test_the_file_grows_linearly_with_the_variants(tmp_path):
    """500 variants of a trivial script: the file holds no more than the variants' own files
    (and their summary rows), not many times that as when /summary was rewritten each time
    (44 times at 2,000 variants). Measured now: 0.74 of the variants' files at 250, 500, 1,000
    and 2,000 variants alike (2,000 took 4x the time of 500)."""
    script = tmp_path / "trivial.py"
    script.write_text(TRIVIAL)
    run_script(script, tmp_path / "one.h5", {})
    data = (tmp_path / "one.h5").read_bytes()
    n = 500
    writer = StudyWriter(tmp_path / "s.h5", {"script": str(script), "script_source": TRIVIAL})
    rows = [Row(str(i), {"x": float(i)}) for i in range(n)]
    writer.begin(rows)
    for row in rows:
        row.status, row.values, row.runtime_s = "complete", {"peak_tip": 1.0}, 0.01
        writer.store(row.variant, data, {"variant": row.variant}, row, rows)
    writer.close("complete", "", rows)
    size = (tmp_path / "s.h5").stat().st_size
    assert size < 2.0 * n * len(data)
    assert size < 0.85 * n * len(data)  # regression: measured 0.74
    with fem.results.open(tmp_path / "s.h5") as res:
        assert len(res.names) == n and res.rows[-1].values == {"peak_tip": 1.0}
        assert res.rows[345].parameters == {"x": 345.0}


def test_a_grid_of_more_than_ten_thousand_variants_needs_yes(tmp_path):
    out = tmp_path / "s.h5"
    values = ",".join(str(i) for i in range(101))
    r = study(SPRING, "--vary", f"load={values}", "--vary", f"k={values}", "--out", out)
    assert r.exit_code == 2
    assert ("--vary makes a grid of 10,201 variants, more than 10,000: give --yes to run them "
            "all") in r.output
    assert not out.exists() and not temporary_path(out).exists()
    items = [{"load": 0.5}] * 10_001
    (tmp_path / "v.json").write_text(json.dumps(items))
    r = study(SPRING, "--variants", tmp_path / "v.json", "--out", out)
    assert r.exit_code == 2 and "lists 10,001 variants, more than 10,000" in r.output
