"""Run a study: every variant as one analysis in its own process, on a local process pool or a
Dask distributed cluster, all stored in one study file (`fem.results.study`).

Ctrl-C (SIGINT, or SIGTERM) stops a study: no new variant starts, the running ones are asked
to stop after their current step (a second Ctrl-C kills them), and the study file keeps every
finished variant; the study's status is then ``interrupted``. On a Dask cluster the variants
not finished are cancelled. With ``resume`` the variants already complete in the file (same
name, same parameters, same script) are not run again.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import threading
import uuid
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path

from fem.errors import FEMError
from fem.results.reader import Results
from fem.results.study import Row, StudyWriter
from fem.results.writer import to_json
from fem.script import ScriptError, load_script
from fem.study.variants import Variant
from fem.study.worker import ignore_sigint, run_variant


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
              report: Callable | None = None) -> StudyOutcome:
    """Run `study` into the study file `out`, on `workers` local processes (default: the
    number of cores) or on the Dask scheduler at `scheduler`. `progress(done, failed, total)`
    is called as variants finish, `report(row)` once for each variant that finishes here."""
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
        return _run(study, out, attrs, resolved, client, workers, resume, progress, report)
    finally:
        if client is not None:
            client.close()


def _run(study, out, attrs, resolved, client, workers, resume, progress,
         report) -> StudyOutcome:
    """`run_study` once the script is loaded (`attrs`) and its variants resolved (their
    parameters' JSON by name)."""
    writer = StudyWriter(out, attrs, resume=resume)
    rows = {v.name: Row(v.name, dict(v.parameters)) for v in study.variants}
    peaks: dict[str, dict] = {}
    todo = []
    for v in study.variants:
        if resume and writer.stored(v.name) == ("complete", resolved[v.name]):
            with Results(writer.path, f"variants/{v.name}") as res:
                peaks[v.name] = {n: p.value for n, p in res.peaks().items()}
                runtime = float(res.attrs.get("runtime_s", float("nan")))
            rows[v.name] = Row(v.name, dict(v.parameters), "complete",
                               study.summarize(peaks[v.name]), runtime)
        else:
            todo.append({"name": v.name, "script": attrs["script"],
                         "source": attrs["script_source"],
                         "parameters": {**study.fixed, **v.parameters}})
    total = len(rows)

    def tally():
        if progress is not None:
            progress(sum(r.status == "complete" for r in rows.values()),
                     sum(r.status in ("failed", "interrupted") for r in rows.values()), total)

    def on_result(result: dict) -> None:
        name = result["name"]
        row = rows[name]
        row.status, row.message = result["status"], result["message"]
        row.runtime_s = result.get("runtime_s", float("nan"))
        if result["data"] is not None:
            peaks[name] = result["peaks"]
        row.values = study.summarize(result["peaks"]) if result["data"] is not None else {}
        writer.store(name, result["data"], {"script": attrs["script"],
                                            "runtime_s": row.runtime_s, "variant": name},
                     list(rows.values()))
        tally()
        if report is not None:
            report(row)

    writer.store_summary(list(rows.values()))
    tally()
    interrupted = False
    if todo:
        with _stop_signals_as_interrupt():
            if client is not None:
                interrupted = _run_dask(todo, client, on_result)
            else:
                interrupted = _run_local(todo, workers or os.cpu_count() or 1, on_result)
    done = [r for r in rows.values() if r.status == "complete"]
    failed = [r for r in rows.values() if r.status == "failed"]
    if interrupted:
        status = "interrupted"
        message = f"interrupted: {len(done)} of {total} variants complete"
    elif failed:
        status = "failed"
        message = (f"{len(failed)} of {total} variants failed: "
                   + ", ".join(r.variant for r in failed))
    else:
        status, message = "complete", ""
    writer.close(status, message, list(rows.values()))
    return StudyOutcome(writer.path, status, message, list(rows.values()), peaks)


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
    """SIGINT and SIGTERM stop a study as Ctrl-C does (in the main thread only), also in a
    process started with SIGINT ignored (a background job of a script, which Python leaves
    ignoring it), as `fem.script.run_script` does for a single run."""
    def handle(signum, frame):
        raise KeyboardInterrupt(signal.Signals(signum).name)
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {sig: signal.signal(sig, handle) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)


def _run_local(tasks: list[dict], workers: int, on_result) -> bool:
    """Run `tasks` on a pool of `workers` processes, at most one queued task per worker (so
    that a stop starts nothing new); returns whether the study was interrupted."""
    if workers < 1:
        raise StudyError(f"--workers must be at least 1, got {workers}")
    pool = ProcessPoolExecutor(max_workers=min(workers, len(tasks)), initializer=ignore_sigint,
                               mp_context=multiprocessing.get_context("spawn"))
    queue, running = list(tasks), {}
    interrupted = killed = False

    def submit():
        while queue and len(running) < workers:
            task = queue.pop(0)
            try:
                running[pool.submit(run_variant, task)] = task
            except Exception as exc:  # a broken pool: a worker process died
                on_result(_failed(task, exc))

    def collect(futures):
        for fut in futures:  # stored before it leaves `running`, whatever interrupts
            try:
                result = fut.result()
            except Exception as exc:
                result = _failed(running[fut], exc)
            on_result(result)
            del running[fut]

    try:
        submit()
        while running:
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            collect(finished)
            submit()
    except KeyboardInterrupt:
        interrupted = True
        queue.clear()
        # Ctrl-C in a terminal reached the workers too; a signal sent to this process alone
        # is passed on, so that the running variants stop after their current step.
        for proc in list(getattr(pool, "_processes", {}).values()):
            with contextlib.suppress(OSError):
                os.kill(proc.pid, signal.SIGINT)
        try:
            while running:
                finished, _ = wait(running, return_when=FIRST_COMPLETED)
                collect(finished)
        except KeyboardInterrupt:  # a second one: stop at once
            killed = True
            for proc in list(getattr(pool, "_processes", {}).values()):
                with contextlib.suppress(OSError):
                    proc.kill()
    finally:
        pool.shutdown(wait=not killed, cancel_futures=True)
    return interrupted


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
    return False
