"""One writer per results file: the lock file ``<file>.lock``, held while a run writes it.

The lock is an exclusive `fcntl.flock` on ``<file>.lock``, which names the holding process
(``pid host`` on its one line). The kernel releases a flock when its process ends however it
ends, so the lock of a killed run is stale by construction: the next writer simply takes it
over. A second writer that finds the lock held refuses at once with `ResultsFileLocked`, naming
the file and the holding process. Locks are re-entrant within a process (`fem run` takes the
lock before the script runs; the `ResultsWriter` that the script's ``session.start`` creates
shares it).
"""

from __future__ import annotations

import contextlib
import os
import socket
from pathlib import Path

from fem.errors import FEMError

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no locking
    fcntl = None


class ResultsFileLocked(FEMError):
    """Another process is writing this results file."""


def lock_path(path) -> Path:
    """The lock file of the results file `path`."""
    path = Path(path)
    return path.with_name(path.name + ".lock")


_held: dict[Path, list] = {}  # resolved results path -> [fd, count] held by this process


def _holder(lock: Path) -> str:
    with contextlib.suppress(OSError):
        text = lock.read_text(encoding="utf-8").split()
        if text:
            return f"process {text[0]}" + (f" on {text[1]}" if len(text) > 1 else "")
    return "another process"


def acquire(path) -> Path:
    """Take the write lock of results file `path` (re-entrant); raises `ResultsFileLocked`
    when another process holds it. Returns the key to give to `release`."""
    key = Path(path).resolve()
    if key in _held:
        _held[key][1] += 1
        return key
    lock = lock_path(key)
    if fcntl is None:  # pragma: no cover
        _held[key] = [None, 1]
        return key
    while True:
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise OSError(exc.errno, f"cannot create results file {path}: its lock file "
                          f"{lock.name} cannot be created ({exc.strerror})") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            raise ResultsFileLocked(f"results file {path} is being written by {_holder(lock)} "
                                    f"(lock {lock.name}); wait for that run to end or write "
                                    "another file") from None
        try:  # the holder before us may have removed the file we locked: lock the new one
            same = os.stat(lock).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    os.ftruncate(fd, 0)
    os.write(fd, f"{os.getpid()} {socket.gethostname()}\n".encode())
    _held[key] = [fd, 1]
    return key


def release(key: Path) -> None:
    """Release one hold of the lock `key` (from `acquire`); the last removes the lock file."""
    entry = _held.get(key)
    if entry is None:
        return
    entry[1] -= 1
    if entry[1] > 0:
        return
    del _held[key]
    fd = entry[0]
    if fd is not None:
        with contextlib.suppress(OSError):
            os.unlink(lock_path(key))  # while still holding it (see the inode check above)
        os.close(fd)


@contextlib.contextmanager
def held(path):
    """The write lock of `path` for the duration of a ``with`` block."""
    key = acquire(path)
    try:
        yield key
    finally:
        release(key)
