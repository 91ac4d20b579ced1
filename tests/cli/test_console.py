"""The ``fem`` console script (fem.cli.console): click's exit status, exit handlers and
flushed output, without the interpreter's teardown."""

import subprocess
import sys
import textwrap

import pytest
from click.testing import CliRunner

from fem._version import __version__
from fem.cli import main

PROBE = textwrap.dedent("""
    import atexit, sys, threading, time
    from fem.cli import console

    class Teardown:
        def __del__(self):
            print("torn down")

    kept = Teardown()  # freed only by the interpreter's teardown
    atexit.register(lambda: print("exit handler"))  # buffered: flushed after the handlers
    args = sys.argv[1:]
    if args[0] == "--with-thread":
        threading.Thread(target=time.sleep, args=(0.3,)).start()
        args = args[1:]
    sys.argv = ["fem", *args]
    console()
""")


def fem(*args):
    out = subprocess.run([sys.executable, "-c", PROBE, *args], capture_output=True, text=True,
                         timeout=120)
    return out.returncode, out.stdout.splitlines(), out.stderr


def test_a_command_exits_with_its_output_and_handlers_but_no_teardown():
    code, lines, _ = fem("--version")
    assert code == 0
    assert lines == [f"fem, version {__version__}", "exit handler"]


@pytest.mark.parametrize("args", [["run", "no_such_script.py"], ["no-such-command"]])
def test_a_failing_command_keeps_clicks_status_and_message(args):
    code, lines, stderr = fem(*args)
    expected = CliRunner().invoke(main, args, prog_name="fem")
    assert code == expected.exit_code != 0
    assert stderr.strip() == expected.output.strip()
    assert lines == ["exit handler"]


def test_with_another_thread_alive_it_exits_the_usual_way():
    code, lines, _ = fem("--with-thread", "--version")
    assert code == 0
    assert lines == [f"fem, version {__version__}", "exit handler", "torn down"]
