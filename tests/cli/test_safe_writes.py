"""Results files that are never lost and never lie, with real `fem run` processes: one writer
per file, a stale lock taken over, a file-size limit mid-run, a complete file never replaced by
a lesser run. The script is tests/cli/scripts/spring_push.py, u(t) = 0.5 atanh(0.5 t)."""

import json
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import fem.results
from fem.results.lock import lock_path
from fem.results.writer import temporary_path

SPRING = Path(__file__).parent / "scripts" / "spring_push.py"
FEM = [sys.executable, "-c", "from fem.cli import console; console()"]  # the `fem` command


def fem_run(out, *sets, limit=None, wait=True):
    args = [*FEM, "run", str(SPRING), "--out", str(out), "-q"]
    for s in sets:
        args += ["--set", s]
    preexec = None
    if limit is not None:
        def preexec():
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=preexec)
    if not wait:
        return proc
    out, err = proc.communicate(timeout=120)
    return proc.returncode, out, err


def fem_cmd(*args):
    return subprocess.run([*FEM, *map(str, args)], capture_output=True, text=True, timeout=120)


def wait_for_rows(out: Path, proc, rows: int, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()
        try:
            with fem.results.open(temporary_path(out)) as res:
                if res.rows >= rows:
                    return
        except (fem.results.ResultsFileError, OSError, KeyError):
            pass
        time.sleep(0.05)
    proc.kill()
    pytest.fail(f"the run did not reach {rows} steps")


def test_a_second_writer_refuses_at_once_naming_file_and_process(tmp_path):
    out = tmp_path / "f.h5"
    first = fem_run(out, "steps=100000", "pause=0.002", "flush_every=20", wait=False)
    try:
        wait_for_rows(out, first, 20)
        start = time.monotonic()
        code, _, err = fem_run(out, "steps=5")
        assert time.monotonic() - start < 30  # at once (the time of starting python)
        assert code == 1
        assert err.strip().splitlines() == [
            f"error: results file {out} is being written by process {first.pid} on "
            f"{os.uname().nodename} (lock f.h5.lock); wait for that run to end or write "
            "another file"]
        wait_for_rows(out, first, 60)  # the first run goes on, undisturbed
    finally:
        first.send_signal(signal.SIGTERM)
        first.communicate(timeout=60)
    assert first.returncode == 130
    with fem.results.open(out) as res:
        assert res.status == "interrupted" and res.rows >= 60
        np.testing.assert_allclose(res.response("tip").values,
                                   0.5 * np.arctanh(0.5 * res.time), rtol=1e-7)
    assert not lock_path(out).exists() and not temporary_path(out).exists()


def test_the_stale_lock_of_a_killed_run_is_taken_over(tmp_path):
    out = tmp_path / "f.h5"
    killed = fem_run(out, "steps=100000", "pause=0.002", "flush_every=20", wait=False)
    wait_for_rows(out, killed, 20)
    killed.send_signal(signal.SIGKILL)
    killed.communicate(timeout=60)
    assert lock_path(out).read_text().split()[0] == str(killed.pid)  # left behind
    code, stdout, err = fem_run(out, "steps=7")
    assert code == 0, err
    assert stdout.strip() == f"{out}: complete, 7 steps"
    assert not lock_path(out).exists()
    with fem.results.open(out) as res:
        assert (res.status, res.rows) == ("complete", 7)


LIMIT = 120 * 1024  # as `ulimit -f 120`


def test_a_file_size_limit_ends_the_run_failed_with_the_steps_saved(tmp_path):
    out = tmp_path / "f.h5"
    code, _, err = fem_run(out, "steps=100000", "flush_every=20", limit=LIMIT)
    assert code == 1
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    with fem.results.open(out) as res:
        rows = res.rows
        assert res.status == "failed" and rows > 100 and rows % 20 == 0
        assert res.message == (f"cannot write results file {out}: the file-size limit is "
                               f"reached after {rows} steps")
        np.testing.assert_allclose(res.time, np.arange(1, rows + 1) / 100000, rtol=1e-9)
        np.testing.assert_allclose(res.response("tip").values,
                                   0.5 * np.arctanh(0.5 * res.time), rtol=1e-7)
        assert lines[0] == f"error: run failed: {res.message}; {rows} steps saved in {out}"
    assert out.stat().st_size <= LIMIT
    assert not lock_path(out).exists() and not temporary_path(out).exists()

    # every command reads it, and those that report values warn that it is not complete
    info = fem_cmd("info", out)
    assert info.returncode == 0 and "status:     failed" in info.stdout
    peaks = fem_cmd("peaks", out, "--json")
    assert peaks.returncode == 0
    assert peaks.stderr.strip() == (f"warning: {out} is not a complete run: status 'failed' "
                                    f"({rows} steps); what follows is from the steps it holds")
    found = json.loads(peaks.stdout)
    assert found["@file"]["status"] == "failed" and not found["@file"]["complete"]
    assert found["tip"]["time"] == pytest.approx(rows / 100000, rel=1e-9)
    for args in (("plot", out, "tip", "--out", tmp_path / "p.png"),
                 ("export", out, "--csv", tmp_path / "csv")):
        done = fem_cmd(*args)
        assert done.returncode == 0 and done.stderr.startswith(f"warning: {out} is not a "
                                                               "complete run"), done.stderr


def test_a_complete_file_is_never_replaced_by_a_lesser_run(tmp_path):
    out = tmp_path / "f.h5"
    assert fem_run(out, "steps=50")[0] == 0
    before = out.read_bytes()
    # fails at once: bad parameter; fails before its first step: no convergence
    assert fem_run(out, "steps=abc")[0] == 1
    code, _, err = fem_run(out, "steps=5", "load=50.0")
    assert code == 1 and err.strip().endswith("; no results file written "
                                              f"({out} left as it was)"), err
    # a file-size limit after some steps: its steps stay beside the complete file
    code, _, err = fem_run(out, "steps=100000", "flush_every=20", limit=LIMIT)
    part = temporary_path(out)
    assert code == 1 and err.strip().endswith(
        f"steps saved in {part} ({out} holds a complete run: left as it was)"), err
    assert out.read_bytes() == before
    with fem.results.open(part) as res:
        assert res.status == "failed" and res.rows > 100
    # interrupted at once by SIGINT (before its first step is flushed)
    part.unlink()
    proc = fem_run(out, "steps=100000", "pause=0.5", wait=False)
    while not part.exists():  # session.start has created the file
        assert proc.poll() is None
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=60)
    assert proc.returncode == 130 and out.read_bytes() == before
