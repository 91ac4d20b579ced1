"""Benchmark (run by hand): one Newton iteration's work of n FP links, n = 1, 100, 10000.

Times update(u, v) + resisting_force() + tangent_stiffness() + damping() of a group of 3D FP
links (series element 2 of the paper) at a random compressed, sliding state, for the Bouc-Wen
model with eta = 2 (closed-form step), eta = 3 (local Newton) and the plastic model::

    .venv/bin/python bench/bench_fp_link.py
"""

from __future__ import annotations

import time

import numpy as np

from fem import registry

PARAMS = dict(R=382.0, mu_slow=0.02, mu_fast=0.04, rate=0.112, kv=8000.0, uy=0.01,
              k_rot=3e6, shear_location=12.5)
VARIANTS = {"bouc_wen eta=2": {}, "bouc_wen eta=3": {"eta": 3.0},
            "plastic": {"hysteresis": "plastic", "k_elastic": 100.0}}


def make_group(n: int, extra: dict):
    cls = registry.get("fp_link")
    full = cls.check_params(dict(PARAMS, **extra), 3, 6)
    group = cls(np.arange(1, n + 1), [full] * n, 3, 6)
    coords = np.zeros((n, 2, 3))
    coords[:, 1, 2] = 25.0
    group.set_domain(coords)
    return group


def one_iteration(group, u, v):
    group.update(u, v)
    group.resisting_force()
    group.tangent_stiffness()
    group.damping()


def main() -> None:
    rng = np.random.default_rng(0)
    print(f"{'variant':<16} {'n':>6} {'ms / call':>10} {'us / link':>10}")
    for name, extra in VARIANTS.items():
        for n in (1, 100, 10000):
            group = make_group(n, extra)
            u = np.zeros((n, 12))
            u[:, 6:8] = rng.uniform(-50, 50, (n, 2))
            u[:, 8] = -50.0 / 8000.0
            v = np.zeros((n, 12))
            v[:, 6:8] = rng.uniform(-300, 300, (n, 2))
            one_iteration(group, u, v)  # warm up
            repeats = max(3, int(2e4 // n))
            start = time.perf_counter()
            for _ in range(repeats):
                one_iteration(group, u, v)
            per_call = (time.perf_counter() - start) / repeats
            print(f"{name:<16} {n:>6} {1e3 * per_call:>10.3f} {1e6 * per_call / n:>10.2f}")


if __name__ == "__main__":
    main()
