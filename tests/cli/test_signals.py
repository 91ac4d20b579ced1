"""Runs stopped part-way by SIGINT, SIGTERM and SIGKILL, in real subprocesses of `fem run`.

The script (tests/cli/scripts/spring_push.py) pauses 2 ms per step and flushes every 20 steps;
the test process watches the file while it is written (SWMR; a live run writes ``<out>.part``,
renamed onto ``<out>`` when it ends) and stops the run once it holds 40 steps. Every recorded
step is checked against u(t) = 0.5 atanh(0.5 t) (k = 2, Fy = 1, load 0.5).
"""

import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

import fem.results
from fem.results.writer import temporary_path

SPRING = Path(__file__).parent / "scripts" / "spring_push.py"
FEM = [sys.executable, "-c", "from fem.cli import console; console()"]  # the `fem` command
FLUSH = 20


def start(out: Path, steps=100000, pause=0.002):
    return subprocess.Popen(
        [*FEM, "run", str(SPRING), "--out", str(out), "-q", "--set", f"steps={steps}",
         "--set", f"pause={pause}", "--set", f"flush_every={FLUSH}"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for_rows(out: Path, proc, rows: int, timeout: float = 60.0) -> int:
    """Watch the run writing `out` until it holds `rows` steps; returns how many it held."""
    path = temporary_path(out)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()
        try:
            with fem.results.open(path) as res:
                if res.rows >= rows:
                    assert res.status == "running" and res.writer_alive()
                    return res.rows
        except (fem.results.ResultsFileError, OSError, KeyError):
            pass  # not created yet, or created but not yet in SWMR mode
        time.sleep(0.05)
    proc.kill()
    pytest.fail(f"the run did not reach {rows} steps in {timeout} s")


def check_steps(res, steps=100000, complete=False) -> None:
    t = res.time
    np.testing.assert_allclose(t, np.arange(1, res.rows + 1) / steps, rtol=1e-9)
    np.testing.assert_allclose(res.response("tip").values, 0.5 * np.arctanh(0.5 * t),
                               rtol=1e-7)
    assert res.recorder("tip_node").rows == res.rows
    # the spring every 3rd step, plus the last step of a stage that completes
    assert res.recorder("spring").rows == res.rows // 3 + (complete and res.rows % 3 != 0)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_interrupted_run_keeps_every_converged_step(tmp_path, sig):
    out = tmp_path / "run.h5"
    proc = start(out)
    seen = wait_for_rows(out, proc, 2 * FLUSH)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    assert lines[0].startswith(f"error: run interrupted: interrupted by {sig.name} at time ")
    with fem.results.open(out) as res:
        assert (res.status, res.attrs["status"]) == ("interrupted", "interrupted")
        assert sig.name in res.message and res.rows >= seen
        assert f"{res.rows} steps saved in {out}" in lines[0]
        check_steps(res)


def test_killed_run_leaves_a_readable_file_with_the_flushed_steps(tmp_path):
    out = tmp_path / "run.h5"
    proc = start(out)
    seen = wait_for_rows(out, proc, 2 * FLUSH)
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    assert not out.exists()  # the killed run's steps stay in its .part file
    out = temporary_path(out)
    with h5py.File(out, "r", swmr=True) as f:  # plain h5py opens it
        assert f["status"][()] == b"running" and f.attrs["status"] == "running"
        assert len(f["time"]) >= seen
    with fem.results.open(out) as res:
        assert res.status == "running" and res.writer_alive() is False
        assert res.rows >= seen and res.rows % FLUSH == 0  # every step up to the last flush
        check_steps(res)
    info = subprocess.run([*FEM, "info", str(out)], capture_output=True, text=True, timeout=60)
    assert info.returncode == 0
    assert f"process {proc.pid} is gone: the run was killed or crashed" in info.stdout


def test_final_status_survives_a_reader_holding_the_file(tmp_path):
    """While another process has the file open the writer cannot add its closing attributes;
    the /status dataset still says how the run ended."""
    out = tmp_path / "run.h5"
    proc = start(out, steps=400, pause=0.004)
    wait_for_rows(out, proc, FLUSH)
    with fem.results.open(temporary_path(out)) as watching:
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 0
        watching.refresh()  # follows the .part file to where the run renamed it
        assert watching.path == out
        assert (watching.status, watching.rows) == ("complete", 400)
    locked = "could not write the final status attributes" in err  # HDF5 file locking
    with h5py.File(out, "r") as f:
        assert f.attrs["status"] == ("running" if locked else "complete")
        assert f["status"][()] == b"complete"
    with fem.results.open(out) as res:
        assert res.status == "complete"
        check_steps(res, 400, complete=True)
