"""``fem compile``: compile ahead of time every kernel the shipped scripts use.

numba compiles a kernel on its first call and caches it on disk (`fem.jit`); the compiled Newton
step is generated and compiled once per combination of element kernels
(`fem.compiled_newton`). `compile_shipped` runs each shipped script (models/scripts/) briefly for
each of its element-type combinations (series or native bearing, Bouc-Wen or plastic friction
links), in memory and without a results file, so that every later run of those finds its
kernels and steps in the cache (e.g. in a Docker build, or before a study starts its workers).
A model with another combination of element types still compiles its own step once.
"""

from __future__ import annotations

import contextlib
import time
from pathlib import Path

# script -> parameter sets, each one combination of element types and kernels
SHIPPED = {
    "shear_building.py": [{"duration": 0.01}, {"duration": 0.01, "bearing": "triple"}],
    "isolated_sdof.py": [{"duration": 0.01}, {"duration": 0.01, "bearing": "triple"},
                         {"duration": 0.01, "hysteresis": "plastic"}],
    "cyclic_test.py": [{"cycles": 1, "steps_per_cycle": 40},
                       {"cycles": 1, "steps_per_cycle": 40, "bearing": "triple"},
                       {"cycles": 1, "steps_per_cycle": 40, "friction": "velocity"}],
    "portal_pushover.py": [{"steps": 2}],
}


class _Quiet:
    """The session a script receives (docs/scripts.md), keeping nothing."""

    def start(self, model, recorders=(), **_):
        return []

    @contextlib.contextmanager
    def stage(self, name, analysis=None, **_):
        yield lambda fraction: None


def compile_shipped(echo=print, scripts=None) -> list[tuple[str, dict, float]]:
    """Run every entry of `SHIPPED` (or of `scripts`, a dict like it), printing one line each
    through `echo`; returns (script, parameters, CPU seconds) per entry."""
    from fem.jit import cache_folder
    from fem.models import scripts as folder
    from fem.script import load_script

    echo(f"compiling the kernels of the shipped scripts into {cache_folder()} (what is cached "
         "already loads in a second; a cold cache takes a few minutes on 2 cores)")
    done = []
    for name, variants in (scripts or SHIPPED).items():
        script = load_script(Path(folder.__file__).parent / name)
        for params in variants:
            cpu = time.process_time()
            script.module.run(_Quiet(), **script.resolve(params))
            cpu = time.process_time() - cpu
            done.append((name, params, cpu))
            shown = ", ".join(f"{k}={v}" for k, v in params.items())
            echo(f"  {name} ({shown}): {cpu:.1f} s CPU")
    return done
