"""An element type from a third-party package is found through the `fem.elements` entry point."""

import importlib
import sys
import textwrap

import pytest

from fem import Linear, Model, StaticAnalysis, registry

PLUGIN = '''
import numpy as np
from fem.elements.base import ElementGroup, Param, positive


class XSpring(ElementGroup):
    params = {"k": Param(check=positive, doc="stiffness (force/length)")}
    linear = True

    @classmethod
    def node_dofs(cls, ndm, ndf):
        return (0,)

    def update(self, u, v):
        self.du = u[:, 1] - u[:, 0]

    def resisting_force(self):
        f = self.p["k"] * self.du
        return np.stack([-f, f], axis=1)

    def tangent_stiffness(self):
        return self.p["k"][:, None, None] * np.array([[1.0, -1.0], [-1.0, 1.0]])
'''


@pytest.fixture
def plugin_on_path(tmp_path, monkeypatch):
    pkg = tmp_path / "xspring_plugin"
    pkg.mkdir()
    (pkg / "__init__.py").write_text(textwrap.dedent(PLUGIN))
    info = tmp_path / "xspring_plugin-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: xspring-plugin\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(
        "[fem.elements]\nx_spring = xspring_plugin:XSpring\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(registry, "_types", dict(registry._types))
    monkeypatch.setattr(registry, "_loaded", False)
    importlib.invalidate_caches()
    registry.reload()
    yield
    sys.modules.pop("xspring_plugin", None)


def test_entry_point_type_is_found_and_used(plugin_on_path):
    assert "x_spring" in registry.names()
    assert registry.get("x_spring").__module__ == "xspring_plugin"
    m = Model(ndm=3)
    m.node(1, 0, 0, 0)
    m.node(2, 1, 0, 0)
    m.node(3, 2, 0, 0)
    m.fix(1)
    m.fix(2, "uy", "uz")
    m.fix(3, "uy", "uz")
    m.element("x_spring", 1, (1, 2), k=2.0)
    m.element("x_spring", 2, (2, 3), k=3.0)
    m.pattern("p", Linear()).load(3, fx=6.0)
    StaticAnalysis(m).analyze(10)
    # springs in series: 6/2 + 6/3
    assert m.node_disp(3, "ux") == pytest.approx(5.0, rel=1e-12)
    assert m.node_disp(2, "ux") == pytest.approx(3.0, rel=1e-12)


def test_builtin_types_come_from_entry_points():
    from importlib.metadata import entry_points

    declared = {ep.name for ep in entry_points(group=registry.ENTRY_POINT_GROUP)}
    assert {"elastic_beam_3d", "elastic_beam_2d", "truss"} <= declared
    assert declared <= set(registry.names())
