"""A kernel cache that cannot be used (damaged, full, read-only) never stops a run (fem.jit).

Each case runs a small module of kernels in a fresh process with its own NUMBA_CACHE_DIR:
the result must be right, the exit status 0, and a damaged or full cache must be warned about
once, naming the folder to delete."""

import os
import subprocess
import sys
import textwrap

import pytest

KERNELS = textwrap.dedent("""
    from fem.jit import kernel

    @kernel
    def twice(x):
        return 2.0 * x

    @kernel
    def thrice(x):
        return 3.0 * x
""")

MAIN = textwrap.dedent("""
    import errno, sys
    from numba.core import caching
    fault = sys.argv[1]
    if fault == "full":
        def save(self, key, data):
            raise OSError(errno.ENOSPC, "No space left on device")
        caching.IndexDataCacheFile.save = save
    elif fault == "read-only":  # what numba meets in a folder it cannot write
        def ensure(self):
            raise PermissionError(errno.EACCES, "Permission denied", self.get_cache_path())
        caching._CacheLocator.ensure_cache_path = ensure
    import kernels
    print(kernels.twice(2.0) + kernels.thrice(1.0),
          kernels.twice.stats.cache_hits.most_common(1)[0][1]
          if kernels.twice.stats.cache_hits else 0)
""")


@pytest.fixture
def project(tmp_path):
    (tmp_path / "kernels.py").write_text(KERNELS)
    (tmp_path / "main.py").write_text(MAIN)
    return tmp_path


def run(project, fault="none"):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(project / "cache"), PYTHONPATH=str(project))
    out = subprocess.run([sys.executable, str(project / "main.py"), fault], env=env,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    value, hits = out.stdout.split()
    assert float(value) == 7.0
    warnings = [line for line in out.stderr.splitlines() if "warning" in line]
    return int(hits), warnings


def cache_files(project):
    return [p for p in (project / "cache").rglob("*") if p.suffix in (".nbi", ".nbc")]


def test_a_cache_is_written_then_read(project):
    assert run(project) == (0, [])
    assert cache_files(project)
    assert run(project) == (1, [])


def test_a_damaged_cache_warns_once_naming_the_folder_and_recompiles(project):
    run(project)
    for path in cache_files(project):
        path.write_bytes(b"\x80\x04not a pickle")
    hits, warnings = run(project)
    assert hits == 0 and len(warnings) == 1
    folder = next((project / "cache").glob("kernels-*"))
    assert f"Delete the folder {folder}" in warnings[0] and "cannot be read" in warnings[0]


def test_a_full_disk_warns_once_and_runs_uncached(project):
    hits, warnings = run(project, "full")
    assert hits == 0 and len(warnings) == 1
    assert "cannot be written" in warnings[0] and "No space left" in warnings[0]


def test_a_read_only_cache_is_read_and_not_warned_about(project):
    run(project)  # fill it
    assert run(project, "read-only") == (1, [])


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only folder anyway")
def test_a_cache_folder_without_write_permission_is_read(project):
    run(project)
    folders = [p for p in (project / "cache").rglob("*") if p.is_dir()]
    for p in folders:
        p.chmod(0o555)
    try:
        assert run(project) == (1, [])
    finally:
        for p in folders:
            p.chmod(0o755)


def test_a_new_kernel_folder_removes_the_long_unused_ones(tmp_path):
    """A process that makes its kernel folder (new sources: an upgrade) removes the folders of
    other sources no process has used for `fem.jit.UNUSED_DAYS` days, and keeps the recent
    ones and anything else in the cache; a process using its folder keeps it recent."""
    import time

    from fem import jit

    cache = tmp_path / "cache"
    old, recent, other = cache / "kernels-0123456789abcdef", cache / "kernels-recent", \
        cache / "notes"
    for folder in (old, recent, other):
        (folder / "sub").mkdir(parents=True)
        (folder / "sub" / "index.nbi").write_bytes(b"x" * 100)
    month = time.time() - (jit.UNUSED_DAYS + 1) * 86400.0
    for folder in (old, other):
        os.utime(folder, (month, month))
    probe = "from fem import jit; print(jit.cache_folder())"
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    out = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True,
                         text=True, timeout=120, check=True)
    mine = out.stdout.strip()
    assert sorted(p.name for p in cache.iterdir()) == sorted(
        [os.path.basename(mine), recent.name, other.name])
    os.utime(mine, (month, month))  # a run started in it makes it recent again
    subprocess.run([sys.executable, "-c", probe], env=env, check=True, timeout=120,
                   capture_output=True)
    assert os.stat(mine).st_mtime > time.time() - 3600
