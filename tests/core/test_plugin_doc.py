"""The Python examples of docs/plugins.md run as written (in order, one namespace)."""

import math
import re
from pathlib import Path

import numpy as np
import pytest

from fem import registry

DOC = Path(__file__).resolve().parents[2] / "docs" / "plugins.md"


def python_blocks():
    return re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.S)


def test_plugin_doc_examples_run(monkeypatch):
    monkeypatch.setattr(registry, "_types", dict(registry._types))
    blocks = python_blocks()
    assert len(blocks) >= 4  # the linear spring, the Maxwell element, its check, its creep run
    namespace = {}
    for block in blocks:
        exec(compile(block, str(DOC), "exec"), namespace)
    assert "maxwell_spring" in registry.names()


def test_maxwell_example_is_checked_against_its_own_closed_form(monkeypatch):
    """The doc's Maxwell element relaxes as backward Euler says, F_n = k e0 / (1 + dt k/c)^n,
    within O(dt) of the exact k e0 exp(-k t / c)."""
    monkeypatch.setattr(registry, "_types", dict(registry._types))
    namespace = {}
    for block in python_blocks():
        exec(compile(block, str(DOC), "exec"), namespace)
    from fem import testing
    from fem.context import StepContext

    group = testing.make_group(namespace["MaxwellSpring"], [[[0.0, 0.0], [100.0, 0.0]]],
                               {"k": 2.0, "c": 0.5}, 2)
    dt, e0, a = 0.01, 0.3, 0.01 * 2.0 / 0.5
    group.begin_step(StepContext(time=dt, dt=dt, c_v=0.0))
    for _ in range(50):
        group.update(np.array([[0.0, e0]]), np.zeros((1, 2)))
        group.commit_state()
    f = group.resisting_force()[0, 1]
    assert f == pytest.approx(2.0 * e0 / (1 + a) ** 50, rel=1e-12)
    # backward Euler's first-order error at dt k / c = 0.04 over t = c / k: 3.9 %
    assert f == pytest.approx(2.0 * e0 * math.exp(-2.0 * 0.5 / 0.5), rel=0.05)
