"""Kernels loaded from the cache (fem.jit `_CachedLibrary`, `_environment`, `_runtime_library`):
machine code without numba's bitcode parse, environments without importing their modules,
numba's runtime (NRT) without compiling it, and all of it still linkable into a new kernel.

Each case runs in fresh processes with their own NUMBA_CACHE_DIR: one fills the cache, the
next loads from it."""

import json
import os
import subprocess
import sys
import textwrap

KERNELS = textwrap.dedent("""
    import numpy as np
    from fem.jit import kernel

    @kernel
    def ramp(n):
        out = np.empty(n)  # allocates: numba's runtime, np.empty's environment
        for i in range(n):
            out[i] = 0.5 * i
        return out

    @kernel
    def total(x):
        return x.sum()
""")

MAIN = textwrap.dedent("""
    import json, sys
    import kernels
    from numba.core.runtime import rtsys
    values = kernels.ramp(5)
    report = {"ramp": values.tolist(), "total": kernels.total(values),
              "hits": sum(kernels.ramp.stats.cache_hits.values()),
              "runtime": type(rtsys.library).__name__,
              "arrayobj": "numba.np.arrayobj" in sys.modules}
    if sys.argv[1] == "new":  # a kernel compiled here, calling loaded ones: links their bitcode
        from fem.jit import kernel
        total, ramp = kernels.total, kernels.ramp

        @kernel(cache=False)
        def both(n):
            return total(ramp(n)) + ramp(n)[-1]

        report["both"] = both(4)
    print(json.dumps(report))
""")


def run(tmp_path, mode="load"):
    (tmp_path / "kernels.py").write_text(KERNELS)
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"), PYTHONPATH=str(tmp_path))
    out = subprocess.run([sys.executable, "-c", MAIN, mode], env=env, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert "warning" not in out.stderr, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_a_loaded_kernel_needs_no_compiled_runtime_nor_its_modules(tmp_path):
    first = run(tmp_path)
    assert first["hits"] == 0 and first["runtime"] == "JITCodeLibrary"  # compiled
    assert list((tmp_path / "cache").glob("kernels-*/nrt-*.nbc"))
    loaded = run(tmp_path)
    assert loaded["hits"] == 1 and loaded["runtime"] == "_CachedLibrary"
    assert loaded["ramp"] == first["ramp"] == [0.0, 0.5, 1.0, 1.5, 2.0]
    assert loaded["total"] == 5.0
    assert loaded["arrayobj"] is False  # np.empty's environment stood in for


def test_a_new_kernel_links_loaded_ones(tmp_path):
    run(tmp_path)
    report = run(tmp_path, "new")
    assert report["hits"] == 1 and report["runtime"] == "_CachedLibrary"
    assert report["both"] == 3.0 + 1.5
