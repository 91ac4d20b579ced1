"""What runs one variant, in a worker process of the pool or on a Dask worker.

The worker may not share a file system with the client: the task carries the script's source
(used when the script's path does not hold that same text there), the run is written to a
temporary file, and its bytes come back to the client with the peaks of its named responses.
"""

from __future__ import annotations

import signal
import tempfile
import time
from pathlib import Path

import fem.results
from fem.cli_errors import one_line
from fem.script import run_script


def ignore_sigint() -> None:
    """Pool-process initializer: an idle worker ignores Ctrl-C (the client decides); a running
    variant still stops cleanly, since `run_script` handles SIGINT while it runs."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def run_variant(task: dict) -> dict:
    """Run one variant. `task`: ``name``, ``script`` (path on the client), ``source`` (its
    text), ``parameters`` (overrides). Returns ``name``, ``status``, ``message`` (one line),
    ``runtime_s``, ``rows``, ``peaks`` ({name: signed peak or None}) and ``data`` (the results
    file's bytes; None if the run could not start)."""
    start = time.perf_counter()
    out = {"name": task["name"], "status": "failed", "message": "", "rows": 0, "peaks": {},
           "data": None}
    with tempfile.TemporaryDirectory(prefix="fem-study-") as tmp:
        script = Path(task["script"])
        try:
            same = script.is_file() and script.read_text(encoding="utf-8") == task["source"]
        except (OSError, UnicodeDecodeError):
            same = False
        if not same:
            script = Path(tmp) / script.name
            script.write_text(task["source"], encoding="utf-8")
        path = Path(tmp) / "variant.h5"
        try:
            result = run_script(script, path, task["parameters"])
        except Exception as exc:  # the run could not start (bad parameters, broken script)
            out["message"] = one_line(exc)
        else:
            out.update(status=result.status, message=" ".join(result.message.split()),
                       rows=result.rows)
        out["runtime_s"] = time.perf_counter() - start
        if path.is_file():
            try:
                with fem.results.open(path) as res:
                    out["peaks"] = {n: p.value for n, p in res.peaks().items()}
                out["data"] = path.read_bytes()
            except Exception as exc:
                out.update(status="failed", message=f"reading its results: {one_line(exc)}")
    return out
