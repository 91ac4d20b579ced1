"""Faults of a study's workers: one killed (as by the out-of-memory killer) fails only the variant
it was running, the others run again on a new pool; a variant past its --timeout is stopped and
recorded as ``timeout``. The script, written into tmp_path, pushes one truss (E A = L = 1, so
the tip moves x at the end) in `steps` steps of `pause` seconds; `die` makes it SIGKILL its own
process at its second step.
"""

import json

import pytest
from click.testing import CliRunner

import fem.results
from fem.cli import main

SCRIPT = '''
import os
import signal
import time

from fem import Linear, Model, StaticAnalysis
from fem.integrators.load_control import LoadControl

PARAMETERS = {"x": 1.0, "steps": 4, "pause": 0.0, "die": False}


def run(session, x, steps, pause, die):
    m = Model(ndm=2, ndf=2)
    m.node(1, 0.0, 0.0)
    m.node(2, 1.0, 0.0)
    m.fix(1)
    m.fix(2, "uy")
    m.element("truss", 1, (1, 2), E=1.0, A=1.0)
    m.pattern("push", series=Linear()).load(2, fx=x)
    m.response("tip", lambda s: s.disp(2, "ux"))
    recorders = session.start(m, flush_every=1)
    analysis = StaticAnalysis(m, LoadControl(1.0 / steps), recorders=recorders)
    done = []
    with session.stage("push", analysis) as progress:
        def slow(fraction):
            done.append(fraction)
            if die and len(done) == 2:
                os.kill(os.getpid(), signal.SIGKILL)
            time.sleep(pause)
            progress(fraction)
        analysis.analyze(steps, progress=slow)
'''


def run_study(tmp_path, variants, *options):
    script = tmp_path / "push.py"
    script.write_text(SCRIPT)
    (tmp_path / "v.json").write_text(json.dumps(variants))
    out = tmp_path / "s.h5"
    r = CliRunner().invoke(main, ["study", "run", str(script), "--variants",
                                  str(tmp_path / "v.json"), "--out", str(out), "--json",
                                  *map(str, options)])
    return r, out


def test_a_killed_worker_fails_only_the_variant_it_ran(tmp_path):
    variants = [{"x": 1.0, "pause": 0.4}, {"x": 2.0, "pause": 0.1, "die": True},
                {"x": 3.0, "pause": 0.1}, {"x": 4.0, "pause": 0.1}, {"x": 5.0}]
    r, out = run_study(tmp_path, variants, "--workers", 2)
    assert r.exit_code == 1, r.output
    rows = json.loads(r.stdout)
    assert [row["status"] for row in rows] == ["complete", "failed", "complete", "complete",
                                               "complete"]
    assert rows[1]["message"].startswith("worker: its worker process ")
    assert rows[1]["message"].endswith(" died while running it: killed by SIGKILL (by the "
                                       "out-of-memory killer?)")
    for row, x in zip(rows, (1.0, 2.0, 3.0, 4.0, 5.0), strict=True):
        if row["status"] == "complete":
            assert row["peaks"]["tip"] == pytest.approx(x, rel=1e-12)
    assert "study failed (1 of 5 variants failed: 1)" in r.stderr
    with fem.results.open(out) as res:
        assert res.names == ["0", "2", "3", "4"]
        with res.variant("0") as run:
            assert run.status == "complete" and run.rows == 4


def test_a_variant_past_its_timeout_is_stopped_and_recorded_as_timeout(tmp_path):
    # (the limit leaves the quick variant the time of a cold worker on a loaded machine)
    r, out = run_study(tmp_path, [{"x": 1.0}, {"x": 2.0, "steps": 200, "pause": 0.05}],
                       "--workers", 2, "--timeout", 6)
    assert r.exit_code == 1, r.output
    rows = json.loads(r.stdout)
    assert [row["status"] for row in rows] == ["complete", "timeout"]
    assert rows[1]["message"].startswith("stopped at its time limit of 6 s after ")
    assert 6.0 < rows[1]["runtime_s"] < 9.0
    assert "study failed (1 of 2 variants failed: 1 (timeout))" in r.stderr
    with fem.results.open(out) as res:
        assert [row.status for row in res.rows] == ["complete", "timeout"]
        with res.variant("1") as run:  # the steps it made, as an interrupted run
            assert run.status == "interrupted" and 0 < run.rows < 200
            assert rows[1]["message"].endswith(f" after {run.rows} steps")
            assert run.response("tip").values[-1] == pytest.approx(2.0 * run.rows / 200,
                                                                   rel=1e-12)
    r = CliRunner().invoke(main, ["study", "run", str(tmp_path / "push.py"), "--vary", "x=1",
                                  "--out", str(tmp_path / "t.h5"), "--timeout", "1",
                                  "--scheduler", "tcp://127.0.0.1:1"])
    assert r.exit_code == 1
    assert "--timeout works with local workers, not with --scheduler" in r.output
