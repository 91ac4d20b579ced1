"""`fem run` against odd results paths and odd scripts (issue 24, items 1, 8 and 11): devices,
FIFOs, symbolic links, an empty name and the script itself as ``--out``; SIGHUP and SIGQUIT; the
``.part`` of a killed run kept aside; ``os._exit``, ``sys.exit`` at module level, ``chdir`` and
threads left running in a script. Script: tests/cli/scripts/spring_push.py,
u(t) = 0.5 atanh(0.5 t)."""

import json
import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import fem.results
from fem.results.lock import lock_path
from fem.results.writer import temporary_path
from fem.script import ScriptError, run_script
from tests.cli.test_safe_writes import wait_for_rows

SPRING = Path(__file__).parent / "scripts" / "spring_push.py"
FEM = [sys.executable, "-c", "from fem.cli import console; console()"]  # the `fem` command


def fem_run(*args, cwd=None, timeout=120):
    return subprocess.run([*FEM, "run", *map(str, args), "-q"], capture_output=True, text=True,
                          timeout=timeout, cwd=cwd)


def one_error_line(proc) -> str:
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 1 and len(lines) == 1 and "Traceback" not in proc.stderr, \
        proc.stderr
    assert lines[0].startswith("error: ")
    return lines[0]


def special_files(tmp_path):
    """(path, kind) of a FIFO and, when we may create one (root), a character device that is
    a copy of /dev/null's numbers (never /dev/null itself)."""
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    out = [(fifo, "a FIFO (named pipe)")]
    if os.geteuid() == 0:
        dev = tmp_path / "mynull"
        os.mknod(dev, stat.S_IFCHR | 0o666, os.makedev(1, 3))
        out.append((dev, "a device"))
    return out


def test_a_device_or_fifo_as_out_is_refused_before_anything_runs(tmp_path):
    for path, kind in special_files(tmp_path):
        mode = os.lstat(path).st_mode
        line = one_error_line(fem_run(SPRING, "--out", path))
        assert line == (f"error: results file {path} is {kind}: a run replaces its results "
                        "file, so give a regular file or a new name")
        assert os.lstat(path).st_mode == mode  # still the device / FIFO
        link = tmp_path / f"link_to_{path.name}"
        link.symlink_to(path)
        line = one_error_line(fem_run(SPRING, "--out", link))
        assert f"results file {link} (a link to {path}) is {kind}" in line
        assert link.is_symlink() and os.lstat(path).st_mode == mode
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.endswith((".part", ".lock"))) \
        == []


def test_a_symlink_as_out_is_written_through_and_stays_a_link(tmp_path):
    target = tmp_path / "store" / "real.h5"
    target.parent.mkdir()
    link = tmp_path / "link.h5"
    link.symlink_to(target)  # dangling until the run
    for steps in (5, 7):
        proc = fem_run(SPRING, "--out", link, "--set", f"steps={steps}")
        assert proc.returncode == 0, proc.stderr
        assert link.is_symlink() and target.is_file() and not target.is_symlink()
        with fem.results.open(link) as res:
            assert (res.status, res.rows) == ("complete", steps)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.h5", "store"]
    assert sorted(p.name for p in target.parent.iterdir()) == ["real.h5"]


def test_an_empty_out_and_the_script_itself_are_refused(tmp_path):
    line = one_error_line(fem_run(SPRING, "--out", ""))
    assert line == "error: results file '': give a file name (--out)"
    script = tmp_path / "s.py"
    script.write_text(SPRING.read_text())
    before = script.read_bytes()
    for out in (script, "s.py"):
        line = one_error_line(fem_run(script, "--out", out, cwd=tmp_path))
        assert line == f"error: results file {out} is the script itself: give another name " \
                       "(--out)"
    link = tmp_path / "to_script.h5"
    link.symlink_to(script)
    assert "is the script itself" in one_error_line(fem_run(script, "--out", link))
    assert script.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.py", "to_script.h5"]


# ---------------------------------------------------------------------- signals, kept .part
def start(out, *sets):
    args = [*FEM, "run", str(SPRING), "--out", str(out), "-q", "--set", "steps=100000",
            "--set", "pause=0.002", "--set", "flush_every=20", *sum((["--set", s] for s in
                                                                     sets), [])]
    return subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


@pytest.mark.parametrize("sig", [signal.SIGHUP, signal.SIGQUIT], ids=["SIGHUP", "SIGQUIT"])
def test_sighup_and_sigquit_stop_a_run_as_sigterm_does(tmp_path, sig):
    out = tmp_path / "run.h5"
    proc = start(out)
    wait_for_rows(out, proc, rows=40)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert err.strip().startswith(f"error: run interrupted: interrupted by {sig.name} at time")
    assert not lock_path(out).exists() and not temporary_path(out).exists()
    with fem.results.open(out) as res:
        assert (res.status, res.attrs["status"]) == ("interrupted", "interrupted")
        assert res.rows >= 40
        np.testing.assert_allclose(res.response("tip").values,
                                   0.5 * np.arctanh(0.5 * res.time), rtol=1e-7)


def test_the_part_file_of_a_killed_run_is_kept_aside_not_overwritten(tmp_path):
    out = tmp_path / "run.h5"
    proc = start(out)
    wait_for_rows(out, proc, rows=40)
    proc.kill()
    proc.communicate(timeout=60)
    part = temporary_path(out)
    with fem.results.open(part) as res:
        killed_rows = res.rows
    before = part.read_bytes()
    for n in (1, 2):  # a second killed run's .part goes to .2.part
        if n == 2:
            proc = start(out)
            wait_for_rows(out, proc, rows=40)
            proc.kill()
            proc.communicate(timeout=60)
            before = part.read_bytes()
        done = fem_run(SPRING, "--out", out, "--set", "steps=5")
        assert done.returncode == 0, done.stderr
        kept = tmp_path / f"run.h5.{n}.part"
        assert done.stderr.strip() == (f"warning: kept the unfinished results of an earlier "
                                       f"run (run.h5.part) as {kept}")
        assert kept.read_bytes() == before and not part.exists()
    with fem.results.open(tmp_path / "run.h5.1.part") as res:
        assert res.rows == killed_rows and res.status == "running"
    with fem.results.open(out) as res:
        assert (res.status, res.rows) == ("complete", 5)
        assert any("kept the unfinished results" in w for w in json.loads(res.attrs["warnings"]))


# ---------------------------------------------------------------------- odd scripts
def write(tmp_path, body: str, name="odd.py") -> Path:
    path = tmp_path / name
    path.write_text(SPRING.read_text() + "\n" + body)
    return path


def test_os_exit_in_a_script_fails_the_run_and_keeps_its_steps(tmp_path):
    script = write(tmp_path, "_run = run\n\n\ndef run(session, **p):\n"
                             "    _run(session, **p)\n    os._exit(0)\n\n\nimport os\n")
    line_no = script.read_text().splitlines().index("    os._exit(0)") + 1
    proc = fem_run(script, "--out", tmp_path / "x.h5", "--set", "steps=5")
    line = proc.stderr.strip()
    assert proc.returncode == 1 and "\n" not in line
    assert line == (f"error: run failed: the script called os._exit(0) (odd.py, line {line_no})"
                    ", which would end fem without closing the results file; end run() with "
                    f"return instead; 5 steps saved in {tmp_path / 'x.h5'}")
    with fem.results.open(tmp_path / "x.h5") as res:
        assert (res.status, res.rows) == ("failed", 5)
    os_exit = os._exit
    result = run_script(script, tmp_path / "y.h5", {"steps": 3})  # in process
    assert (result.status, result.rows) == ("failed", 3)
    assert os._exit is os_exit  # put back after the run


@pytest.mark.parametrize("call", ["sys.exit(4)", "sys.exit(0)", "os._exit(0)"])
def test_an_exit_at_module_level_is_a_clear_error(tmp_path, call):
    script = write(tmp_path, f"import os\nimport sys\n{call}\n")
    line_no = len(script.read_text().splitlines())
    proc = fem_run(script, "--out", tmp_path / "x.h5")
    what = "called" if call.startswith("os") else "exited with"
    assert one_error_line(proc) == (f"error: script {script}: {what} {call} while loading "
                                    f"(odd.py, line {line_no}); a script only defines run()")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["odd.py"]


def test_a_script_that_chdirs_writes_where_fem_was_started(tmp_path):
    (tmp_path / "elsewhere").mkdir()
    script = write(tmp_path, "_run = run\n\n\ndef run(session, **p):\n"
                             "    os.chdir(os.path.join(os.path.dirname(__file__), 'elsewhere'))"
                             "\n    _run(session, **p)\n\n\nimport os\n")
    proc = fem_run(script, "--out", "x.h5", "--set", "steps=5", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "x.h5: complete, 5 steps"
    assert proc.stderr.strip() == (f"warning: script odd.py changed the working folder to "
                                   f"{tmp_path / 'elsewhere'}; fem changed it back to {tmp_path}"
                                   " (results file paths are taken from where fem was started)")
    assert (tmp_path / "x.h5").is_file() and not list((tmp_path / "elsewhere").iterdir())
    cwd = os.getcwd()  # in process too, and the working folder is put back
    result = run_script(script, tmp_path / "y.h5", {"steps": 3})
    assert (result.status, result.rows, os.getcwd()) == ("complete", 3, cwd)


def test_a_thread_left_running_does_not_hang_fem_run(tmp_path):
    script = write(tmp_path, "_run = run\n\n\ndef run(session, **p):\n    _run(session, **p)\n"
                             "    threading.Thread(target=time.sleep, args=(600,),"
                             " name='sleeper').start()\n\n\nimport threading\n")
    started = time.monotonic()
    proc = fem_run(script, "--out", tmp_path / "x.h5", "--set", "steps=5", timeout=60)
    assert time.monotonic() - started < 60
    assert proc.returncode == 0
    assert proc.stdout.strip() == f"{tmp_path / 'x.h5'}: complete, 5 steps"
    assert proc.stderr.strip().splitlines() == [
        "warning: script odd.py left 1 thread(s) running (sleeper)",
        "warning: the script left threads running; fem exits without waiting for them"]
    with fem.results.open(tmp_path / "x.h5") as res:
        assert (res.status, res.rows) == ("complete", 5)


def test_out_checks_apply_to_run_script_too(tmp_path):
    os.mkfifo(tmp_path / "p")
    with pytest.raises(ScriptError, match="is a FIFO"):
        run_script(SPRING, tmp_path / "p")
    with pytest.raises(ScriptError, match="give a file name"):
        run_script(SPRING, "")
