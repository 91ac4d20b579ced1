"""Run a study: every variant as one analysis in its own process, on a local process pool or a
Dask distributed cluster, all stored in one study file (`fem.results.study`).

Ctrl-C (SIGINT, or SIGTERM, SIGHUP, SIGQUIT: `fem.script.STOP_SIGNALS`) stops a study: no new
variant starts, the running ones are asked to stop after their current step (a second Ctrl-C
kills them), and the study file keeps every finished variant; the study's status is then
``interrupted``. On a Dask cluster the variants not finished are cancelled. With ``resume`` the
variants already complete in the file (same name, same parameters, same script) are not run
again.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import tempfile
import threading
import uuid
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path

from fem.errors import FEMError
from fem.results.reader import Results
from fem.results.study import Row, StudyWriteError, StudyWriter
from fem.results.writer import to_json
from fem.script import STOP_SIGNALS, ScriptError, load_script
from fem.study.variants import Variant
from fem.study.worker import init_worker, run_variant

NOT_DONE = ("failed", "interrupted", "timeout")  # a variant that ran and did not complete


class StudyError(FEMError):
    """A study cannot be run (bad variants, no scheduler, missing dependency)."""


def peak_columns(peaks: dict) -> dict:
    """The summary values of a general study: ``peak_<name>``, the signed peak of every named
    response."""
    return {f"peak_{name}": value for name, value in peaks.items()}


@dataclass
class Study:
    """A script, its variants, the overrides they share (`fixed`), and `summarize`: the
    function from a variant's peaks ({name: signed peak}) to its summary values; `attrs`:
    more root attributes of the study file (e.g. a suite's scaling, `fem.study.suite`)."""

    script: Path
    variants: list[Variant]
    fixed: dict = field(default_factory=dict)
    preset: str = ""
    summarize: Callable[[dict], dict] = peak_columns
    attrs: dict = field(default_factory=dict)


@dataclass
class StudyOutcome:
    """How a study ended: its file, status (complete, failed, interrupted), the summary rows
    (in the study's order) and the peaks of every variant that has them."""

    path: Path
    status: str
    message: str
    rows: list[Row]
    peaks: dict[str, dict]


def run_study(study: Study, out, *, workers: int | None = None, scheduler: str | None = None,
              resume: bool = False, progress: Callable | None = None,
              report: Callable | None = None, timeout: float | None = None) -> StudyOutcome:
    """Run `study` into the study file `out`, on `workers` local processes (default: the
    number of cores) or on the Dask scheduler at `scheduler`. `progress(done, failed, total)`
    is called as variants finish, `report(row)` once for each variant that finishes here.
    `timeout` (s, local workers only): a variant still running then is stopped, with the
    status ``timeout``."""
    if timeout is not None and scheduler:
        raise StudyError("--timeout works with local workers, not with --scheduler")
    if timeout is not None and not timeout > 0:
        raise StudyError(f"--timeout must be positive, got {timeout}")
    script = load_script(study.script)
    _check_variants(study.variants)
    resolved = {}
    for v in study.variants:
        try:
            resolved[v.name] = to_json(script.resolve({**study.fixed, **v.parameters}))
        except ScriptError as exc:
            raise ScriptError(f"variant {v.name} ({v.label()}): {exc}") from None
    attrs = {"script": str(script.path.resolve()), "script_source": script.source,
             "title": script.title, "preset": study.preset, "fixed": to_json(study.fixed),
             "defaults": to_json(script.parameters), **study.attrs}
    client = _connect(scheduler) if scheduler else None
    try:
        return _run(study, out, attrs, resolved, client, workers, resume, progress, report,
                    timeout)
    finally:
        if client is not None:
            client.close()


def _run(study, out, attrs, resolved, client, workers, resume, progress, report,
         timeout=None) -> StudyOutcome:
    """`run_study` once the script is loaded (`attrs`) and its variants resolved (their
    parameters' JSON by name)."""
    xfsz = hasattr(signal, "SIGXFSZ") and threading.current_thread() is threading.main_thread()
    # a file-size limit: the writes fail with EFBIG (and say so) instead of killing us
    old = signal.signal(signal.SIGXFSZ, signal.SIG_IGN) if xfsz else None
    try:
        writer = StudyWriter(out, attrs, resume=resume)
        rows = {v.name: Row(v.name, dict(v.parameters)) for v in study.variants}
        try:
            return _run_into(writer, study, rows, attrs, resolved, client, workers, resume,
                             progress, report, timeout)
        except BaseException as exc:  # keep what was stored (close does nothing twice)
            writer.close("interrupted" if isinstance(exc, KeyboardInterrupt) else "failed",
                         f"{type(exc).__name__}: {exc}", list(rows.values()))
            raise
    finally:
        if xfsz:
            signal.signal(signal.SIGXFSZ, old)


def _run_into(writer, study, rows, attrs, resolved, client, workers, resume, progress,
              report, timeout) -> StudyOutcome:
    peaks: dict[str, dict] = {}
    todo = []
    for v in study.variants:
        if resume and writer.stored(v.name) == ("complete", resolved[v.name]):
            with Results(writer.temp_path, f"variants/{v.name}") as res:
                peaks[v.name] = {n: p.value for n, p in res.peaks().items()}
                runtime = float(res.attrs.get("runtime_s", float("nan")))
            rows[v.name] = Row(v.name, dict(v.parameters), "complete",
                               study.summarize(peaks[v.name]), runtime)
        else:
            todo.append({"name": v.name, "script": attrs["script"],
                         "source": attrs["script_source"],
                         "parameters": {**study.fixed, **v.parameters}, "timeout": timeout})
    total = len(rows)

    def tally():
        if progress is not None:
            progress(sum(r.status == "complete" for r in rows.values()),
                     sum(r.status in NOT_DONE for r in rows.values()), total)

    def on_result(result: dict) -> None:
        name = result["name"]
        row = rows[name]
        row.status, row.message = result["status"], result["message"]
        row.runtime_s = result.get("runtime_s", float("nan"))
        if result["data"] is not None:
            peaks[name] = result["peaks"]
        row.values = study.summarize(result["peaks"]) if result["data"] is not None else {}
        try:
            writer.store(name, result["data"], {"script": attrs["script"],
                                                "runtime_s": row.runtime_s, "variant": name},
                         row, list(rows.values()))
        except StudyWriteError as exc:
            row.status, row.message, row.values = "failed", f"not stored: {exc}", {}
            peaks.pop(name, None)
            raise
        tally()
        if report is not None:
            report(row)

    writer.begin(list(rows.values()))
    tally()
    interrupted, write_error = False, None
    if todo:
        with _stop_signals_as_interrupt():
            try:
                if client is not None:
                    interrupted = _run_dask(todo, client, on_result)
                else:
                    interrupted = _run_local(todo, workers or os.cpu_count() or 1, on_result)
            except StudyWriteError as exc:
                write_error = str(exc)
    done = [r for r in rows.values() if r.status == "complete"]
    failed = [r for r in rows.values() if r.status in ("failed", "timeout")]
    if write_error is not None:
        status = "failed"
        message = (f"{write_error}; the study stopped with {writer.stored_count} of {total} "
                   f"variants stored ({len(done)} complete)")
    elif interrupted:
        status = "interrupted"
        message = f"interrupted: {len(done)} of {total} variants complete"
    elif failed:
        status = "failed"
        message = (f"{len(failed)} of {total} variants failed: "
                   + ", ".join(r.variant + (" (timeout)" if r.status == "timeout" else "")
                               for r in failed))
    else:
        status, message = "complete", ""
    writer.close(status, message, list(rows.values()))
    if writer.saved_path == writer.temp_path:
        message += (f"; {writer.path.name} holds a complete run or study, which a lesser one "
                    f"does not replace: this study is kept in {writer.temp_path.name}")
    return StudyOutcome(writer.saved_path or writer.path, status, message, list(rows.values()),
                        peaks)


def _check_variants(variants: list[Variant]) -> None:
    if not variants:
        raise StudyError("a study needs at least one variant")
    seen = set()
    for v in variants:
        if not v.name or "/" in v.name or v.name in (".", ".."):
            raise StudyError(f"variant name {v.name!r}: must be non-empty, without '/'")
        if v.name in seen:
            raise StudyError(f"variant name {v.name!r} is used twice")
        seen.add(v.name)


def _failed(task: dict, exc: BaseException) -> dict:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return {"name": task["name"], "status": "failed", "message": f"worker: {text}",
            "rows": 0, "peaks": {}, "data": None}


@contextlib.contextmanager
def _stop_signals_as_interrupt():
    """SIGINT, SIGTERM, SIGHUP (the terminal closed) and SIGQUIT (Ctrl-\\) stop a study as
    Ctrl-C does (in the main thread only), also in a process started with SIGINT ignored (a
    background job of a script, which Python leaves ignoring it), as `fem.script.run_script`
    does for a single run."""
    def handle(signum, frame):
        raise KeyboardInterrupt(signal.Signals(signum).name)
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {sig: signal.signal(sig, handle) for sig in STOP_SIGNALS}
    try:
        yield
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)


LOST_LIMIT = 3  # a variant lost with its pool this often, without a culprit, fails


def _run_local(tasks: list[dict], workers: int, on_result) -> bool:
    """Run `tasks` on a pool of `workers` processes, at most one queued task per worker (so
    that a stop starts nothing new); returns whether the study was interrupted.

    A worker that dies (the out-of-memory killer, a crash) breaks the pool: the variant it was
    running fails (its claim file names it, `fem.study.worker`), the others that were running
    go back to the queue, and a new pool runs them."""
    if workers < 1:
        raise StudyError(f"--workers must be at least 1, got {workers}")
    claims = tempfile.TemporaryDirectory(prefix="fem-study-claims-", ignore_cleanup_errors=True)
    queue = [{**t, "claims": claims.name} for t in tasks]
    running: dict = {}
    lost: dict[str, int] = {}
    interrupted = killed = False

    def new_pool():
        return ProcessPoolExecutor(max_workers=min(workers, len(queue) + len(running)),
                                   initializer=init_worker, initargs=(os.getpid(),),
                                   mp_context=multiprocessing.get_context("spawn"))

    pool = new_pool()

    def submit():
        while queue and len(running) < workers:
            task = queue.pop(0)
            try:
                running[pool.submit(run_variant, task)] = task
            except BrokenProcessPool:  # seen at the next collect
                queue.insert(0, task)
                return
            except Exception as exc:
                on_result(_failed(task, exc))

    def collect(futures):
        broken = False
        for fut in futures:  # stored before it leaves `running`, whatever interrupts
            try:
                result = fut.result()
            except BrokenProcessPool:
                broken = True
                continue
            except Exception as exc:
                result = _failed(running[fut], exc)
            on_result(result)
            del running[fut]
        return broken

    def recover():
        """After a worker died: fail the variant it ran, requeue the others, new pool."""
        nonlocal pool
        processes = _processes(pool)
        wait(running)  # a broken pool ends every future at once
        pool.shutdown(wait=True)
        again = []
        for fut, task in list(running.items()):
            del running[fut]
            if fut.exception() is None or not isinstance(fut.exception(), BrokenProcessPool):
                try:
                    on_result(fut.result())
                except Exception as exc:
                    on_result(_failed(task, exc))
                continue
            why = _culprit(Path(claims.name) / task["name"], processes)
            lost[task["name"]] = lost.get(task["name"], 0) + 1
            if why is None and lost[task["name"]] >= LOST_LIMIT:
                why = f"lost with its worker pool {LOST_LIMIT} times"
            if why is not None:
                on_result({"name": task["name"], "status": "failed",
                           "message": f"worker: {why}", "rows": 0, "peaks": {},
                           "data": None})
            else:
                again.append(task)
        queue[:0] = again
        if queue:
            pool = new_pool()

    try:
        submit()
        while running:
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            if collect(finished):
                recover()
            submit()
    except KeyboardInterrupt:
        interrupted = True
        queue.clear()
        # Ctrl-C in a terminal reached the workers too; a signal sent to this process alone
        # is passed on, so that the running variants stop after their current step.
        for proc in _processes(pool).values():
            with contextlib.suppress(OSError):
                os.kill(proc.pid, signal.SIGINT)
        try:
            while running:
                finished, _ = wait(running, return_when=FIRST_COMPLETED)
                if collect(finished):
                    for fut in [f for f in running if f.done()]:
                        on_result(_failed(running.pop(fut), fut.exception()))
        except KeyboardInterrupt:  # a second one: stop at once
            killed = True
            _kill(pool)
    except StudyWriteError:  # the file cannot take more: what runs is lost anyway
        killed = True
        _kill(pool)
        raise
    finally:
        pool.shutdown(wait=not killed, cancel_futures=True)
        claims.cleanup()
    return interrupted


def _culprit(claim: Path, processes: dict) -> str | None:
    """Why the variant of `claim` (left by the worker that ran it, if that one died while
    running it) failed, or None if it did not die with its worker (then it runs again).
    `processes`: the broken pool's processes by pid. A worker that the pool terminated itself
    (SIGTERM, after another died) is no culprit."""
    try:
        pid = int(claim.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    proc = processes.get(pid)
    code = None if proc is None else proc.exitcode
    if code == -signal.SIGTERM or code in (0, 1):
        return None
    if code is not None and code < 0:
        how = f"killed by {signal.Signals(-code).name}"
        if code == -signal.SIGKILL:
            how += " (by the out-of-memory killer?)"
    else:
        how = "gone" if code is None else f"ended with status {code}"
    return f"its worker process {pid} died while running it: {how}"


def _processes(pool) -> dict:
    """The worker processes of `pool` by pid (a copy; none once it is shut down)."""
    return dict(getattr(pool, "_processes", None) or {})


def _kill(pool) -> None:
    for proc in _processes(pool).values():
        with contextlib.suppress(OSError):
            proc.kill()


def _connect(address: str):
    """A Dask distributed client of the scheduler at `address`."""
    try:
        from distributed import Client
    except ImportError:
        raise StudyError("--scheduler needs Dask distributed: pip install 'fem[cluster]' "
                         "(dask[distributed])") from None
    try:
        return Client(address, timeout=30)
    except (OSError, TimeoutError, ValueError) as exc:
        raise StudyError(f"--scheduler {address}: cannot connect ({exc})") from None


def _run_dask(tasks: list[dict], client, on_result) -> bool:
    """Run `tasks` on the Dask cluster of `client`; the results come back to this process (the
    workers need no shared file system). Returns whether interrupted."""
    from distributed import as_completed

    study = uuid.uuid4().hex[:8]
    futures = {client.submit(run_variant, t, key=f"fem-study-{study}-{t['name']}",
                             pure=False): t for t in tasks}
    try:
        for fut in as_completed(list(futures)):
            try:
                result = fut.result()
            except Exception as exc:
                result = _failed(futures[fut], exc)
            on_result(result)
    except KeyboardInterrupt:
        client.cancel(list(futures))
        return True
    except StudyWriteError:
        client.cancel(list(futures))
        raise
    return False
