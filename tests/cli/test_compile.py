"""`fem compile` (fem.precompile): it compiles into the kernel cache, a second call compiles
nothing, and its table covers every shipped script that runs element kernels (issue 22, item 4).

Each call runs in a fresh interpreter on its own empty cache (NUMBA_CACHE_DIR), so the first
call really compiles; it compiles one small entry of the table (the portal frame, about 2 s of
CPU), not the whole table (minutes)."""

import os
import subprocess
import sys
from pathlib import Path

from fem.models import scripts

from fem.precompile import SHIPPED

PROBE = ("from fem.precompile import compile_shipped\n"
         "from fem.jit import compile_seconds\n"
         "compile_shipped(scripts={'portal_pushover.py': [{'steps': 2}]})\n"
         "print('compile seconds', compile_seconds())\n")


def compile_portal(cache: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    out = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True,
                         env=env, timeout=600)
    assert out.returncode == 0, out.stderr
    return out


def seconds(out: subprocess.CompletedProcess) -> float:
    """`fem.jit.compile_seconds()` at the end of the call: CPU spent compiling."""
    return float(out.stdout.rsplit("compile seconds", 1)[1])


def cached(cache: Path) -> dict:
    return {p: p.stat().st_mtime_ns for p in cache.rglob("*") if p.is_file()}


def test_compile_fills_the_cache_and_a_second_call_compiles_nothing(tmp_path):
    first = compile_portal(tmp_path)
    assert "fem: compiling" in first.stderr  # the notice: it compiled
    assert "portal_pushover.py (steps=2)" in first.stdout
    assert seconds(first) > 0.0
    files = cached(tmp_path)
    assert any(p.suffix == ".nbi" for p in files)  # numba's cache index
    second = compile_portal(tmp_path)
    assert "fem: compiling" not in second.stderr, second.stderr
    assert seconds(second) == 0.0 and "fem: compiled for" not in second.stderr
    assert cached(tmp_path) == files  # nothing compiled, nothing rewritten


def test_the_table_covers_every_shipped_script_that_runs_kernels():
    """Every script under models/scripts has an entry, except the ODE check (scipy's LSODA,
    no element kernels); each entry's parameters are ones the script takes."""
    from fem.script import load_script

    folder = Path(scripts.__file__).parent
    shipped = {p.name for p in folder.glob("*.py") if p.name != "__init__.py"}
    assert set(SHIPPED) == shipped - {"shear_building_ode.py"}
    for name, variants in SHIPPED.items():
        accepted = load_script(folder / name).parameters
        for params in variants:
            assert set(params) <= set(accepted), (name, params)
