"""What runs one variant, in a worker process of the pool or on a Dask worker.

The worker may not share a file system with the client: the task carries the script's source
(used when the script's path does not hold that same text there), the run is written to a
temporary file, and its bytes come back to the client with the peaks of its named responses.

A local pool's worker dies with its client (`init_worker`): the platform's parent-death signal
(Linux `PR_SET_PDEATHSIG`, SIGKILL) and, everywhere, a thread that polls the parent pid. While
it runs a variant it leaves a claim file (`claims`, the task's ``claims`` folder), so that the
client can tell which variant a worker that died was running.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import sys
import tempfile
import threading
import time
from pathlib import Path

import fem.results
from fem.cli_errors import one_line
from fem.script import STOP_SIGNALS, run_script


def ignore_terminal_signals() -> None:
    """Pool-process initializer: an idle worker ignores Ctrl-C, and the terminal's SIGHUP and
    SIGQUIT (sent to the whole process group; the client decides); a running variant still
    stops cleanly, since `run_script` handles them while it runs."""
    for sig in STOP_SIGNALS:
        if sig != signal.SIGTERM:
            signal.signal(sig, signal.SIG_IGN)


PR_SET_PDEATHSIG = 1  # linux/prctl.h
PARENT_POLL_S = 1.0


def init_worker(parent: int) -> None:
    """Pool-process initializer: ignore the terminal's signals when idle
    (`ignore_terminal_signals`) and die when the client process `parent` dies, however it dies
    (kill -9 included)."""
    ignore_terminal_signals()
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL))
    if os.getppid() != parent:  # it died before the signal was set up
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True,
                     name="fem-watch-parent").start()


def _watch_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(PARENT_POLL_S)
    os._exit(1)


@contextlib.contextmanager
def _claim(folder, name: str):
    """The claim file ``<folder>/<name>`` (holding this pid) while the variant runs."""
    if not folder:
        yield
        return
    path = Path(folder) / name
    with contextlib.suppress(OSError):
        path.write_text(str(os.getpid()), encoding="utf-8")
    try:
        yield
    finally:
        with contextlib.suppress(OSError):
            path.unlink()


@contextlib.contextmanager
def _time_limit(seconds):
    """SIGINT to this process after `seconds` (the run stops after its current step) and, if
    it still runs, again a tenth of that plus 1 s later (it stops at once); yields a list that
    holds True once it fired.
    Only in the main thread of a pool process, where `run_script` handles SIGINT."""
    fired: list[bool] = []
    if not seconds or threading.current_thread() is not threading.main_thread():
        yield fired
        return

    def stop():
        fired.append(True)
        os.kill(os.getpid(), signal.SIGINT)
    timers = [threading.Timer(t, stop) for t in (seconds, seconds * 1.1 + 1.0)]
    for t in timers:
        t.daemon = True
        t.start()
    try:
        yield fired
    finally:
        for t in timers:
            t.cancel()


def run_variant(task: dict) -> dict:
    """Run one variant. `task`: ``name``, ``script`` (path on the client), ``source`` (its
    text), ``parameters`` (overrides). Returns ``name``, ``status``, ``message`` (one line),
    ``runtime_s``, ``rows``, ``peaks`` ({name: signed peak or None}) and ``data`` (the results
    file's bytes; None if the run could not start). Optional in `task`: ``timeout`` (s: the
    run is stopped then, status ``timeout``) and ``claims`` (`_claim`)."""
    with _claim(task.get("claims"), task["name"]):
        return _run_variant(task)


def _run_variant(task: dict) -> dict:
    start = time.perf_counter()
    limit = task.get("timeout")
    out = {"name": task["name"], "status": "failed", "message": "", "rows": 0, "peaks": {},
           "data": None}
    # (in the client's claims folder, when there is one, which the client removes at the end:
    # so a worker killed mid-run leaves nothing behind)
    with tempfile.TemporaryDirectory(prefix="fem-study-", dir=task.get("claims")) as tmp:
        script = Path(task["script"])
        try:
            same = script.is_file() and script.read_text(encoding="utf-8") == task["source"]
        except (OSError, UnicodeDecodeError):
            same = False
        if not same:
            script = Path(tmp) / script.name
            script.write_text(task["source"], encoding="utf-8")
        path = Path(tmp) / "variant.h5"
        with _time_limit(limit) as fired:
            try:
                result = run_script(script, path, task["parameters"])
            except Exception as exc:  # the run could not start (bad parameters, broken script)
                out["message"] = one_line(exc)
            else:
                out.update(status=result.status, message=" ".join(result.message.split()),
                           rows=result.rows)
        out["runtime_s"] = time.perf_counter() - start
        if fired and out["status"] in ("interrupted", "failed"):
            out.update(status="timeout", message=f"stopped at its time limit of {limit:g} s "
                                                 f"after {out['rows']} steps")
        if path.is_file():
            try:
                with fem.results.open(path) as res:
                    out["peaks"] = {n: p.value for n, p in res.peaks().items()}
                out["data"] = path.read_bytes()
            except Exception as exc:
                out.update(status="failed", message=f"reading its results: {one_line(exc)}")
    return out
