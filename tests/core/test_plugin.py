"""Element types from third-party packages: found through the `fem.elements` entry point,
imported one by one, so that a broken plug-in breaks only its own type."""

import importlib
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from fem.elements.base import ElementGroup

from fem import Linear, Model, StaticAnalysis, registry
from fem.errors import ModelError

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


BROKEN = "import numpy as np\nraise ImportError('this plug-in needs a library not installed')\n"


def install_plugins(root):
    """Two packages installed as distributions under `root`: xspring_plugin (good) and
    broken_plugin (fails on import), each with its dist-info and entry points."""
    for pkg, dist, source, entry in (
            ("xspring_plugin", "xspring_plugin-0.1", PLUGIN,
             "x_spring = xspring_plugin:XSpring\nx_spring_too = xspring_plugin:XSpring\n"),
            ("broken_plugin", "broken_plugin-0.1", BROKEN,
             "broken_spring = broken_plugin:Spring\n")):
        (root / pkg).mkdir()
        (root / pkg / "__init__.py").write_text(textwrap.dedent(source))
        info = root / f"{dist}.dist-info"
        info.mkdir()
        (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {pkg}\nVersion: 0.1\n")
        (info / "entry_points.txt").write_text(f"[fem.elements]\n{entry}")


@pytest.fixture
def plugin_on_path(tmp_path, monkeypatch):
    install_plugins(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(registry, "_types", {})  # a fresh process: nothing loaded yet
    monkeypatch.setattr(registry, "_broken", {})
    monkeypatch.setattr(registry, "_declared", None)
    importlib.invalidate_caches()
    yield
    for name in ("xspring_plugin", "broken_plugin"):
        sys.modules.pop(name, None)


def spring_chain(type_name="x_spring", second="x_spring"):
    m = Model(ndm=3)
    m.node(1, 0, 0, 0)
    m.node(2, 1, 0, 0)
    m.node(3, 2, 0, 0)
    m.fix(1)
    m.fix(2, "uy", "uz")
    m.fix(3, "uy", "uz")
    m.element(type_name, 1, (1, 2), k=2.0)
    m.element(second, 2, (2, 3), k=3.0)
    m.pattern("p", Linear()).load(3, fx=6.0)
    return m


def test_entry_point_type_is_found_and_used(plugin_on_path):
    assert "x_spring" in registry.names()
    assert registry.get("x_spring").__module__ == "xspring_plugin"
    m = spring_chain()
    StaticAnalysis(m).analyze(10)
    # springs in series: 6/2 + 6/3
    assert m.node_disp(3, "ux") == pytest.approx(5.0, rel=1e-12)
    assert m.node_disp(2, "ux") == pytest.approx(3.0, rel=1e-12)


def test_builtin_types_come_from_entry_points():
    from importlib.metadata import entry_points

    declared = {ep.name for ep in entry_points(group=registry.ENTRY_POINT_GROUP)}
    assert {"elastic_beam_3d", "elastic_beam_2d", "truss"} <= declared
    assert declared <= set(registry.names())


def test_a_broken_plugin_breaks_only_its_own_type(plugin_on_path):
    # nothing is imported by listing; the good plug-in and the built-ins work
    assert {"broken_spring", "x_spring", "truss"} <= set(registry.names())
    m = spring_chain()
    m.node(4, 0, 1, 0)
    m.fix(4)
    m.element("truss", 3, (4, 2), A=1.0, E=1.0)
    StaticAnalysis(m).analyze(1)
    assert "broken_plugin" not in sys.modules
    with pytest.warns(RuntimeWarning, match="broken_spring"):
        with pytest.raises(ModelError, match="element type 'broken_spring': cannot load entry "
                                             "point 'broken_plugin:Spring'.*not installed"):
            m.element("broken_spring", 9, (1, 2), k=1.0)
    with pytest.raises(ModelError, match="broken_spring"):  # asked again: the same error
        registry.get("broken_spring")
    assert set(registry.broken()) == {"broken_spring"}
    assert "broken_spring" not in registry.available()
    assert {"x_spring", "truss", "fp_link"} <= set(registry.available())


def test_broken_sibling_installed_in_a_fresh_process(tmp_path):
    """The whole story in a new interpreter, where the first lookup happens for real."""
    install_plugins(tmp_path)
    script = textwrap.dedent("""
        import sys, warnings
        sys.path.insert(0, sys.argv[1])
        warnings.simplefilter("error")   # a warning now would fail the run
        from fem import Model, StaticAnalysis, Linear
        m = Model(ndm=2)
        m.node(1, 0, 0); m.node(2, 1, 0)
        m.fix(1); m.fix(2, "uy", "rz")
        m.element("x_spring", 1, (1, 2), k=2.0)
        m.element("truss", 2, (1, 2), A=1.0, E=2.0)
        m.pattern("p", Linear()).load(2, fx=4.0)
        StaticAnalysis(m).analyze(10)
        print(m.node_disp(2, "ux"))
    """)
    out = subprocess.run([sys.executable, "-c", script, str(tmp_path)], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert float(out.stdout) == pytest.approx(1.0, rel=1e-12)  # 4 / (2 + 2)


def test_one_class_under_two_names_makes_two_groups(plugin_on_path):
    assert registry.get("x_spring") is registry.get("x_spring_too")
    m = spring_chain(second="x_spring_too")  # element 2: the same class under another name
    d = m.domain()
    assert sorted(g.type_name for g in d.groups) == ["x_spring", "x_spring_too"]
    assert d.group_by_type["x_spring"].tags.tolist() == [1]
    assert d.group_by_type["x_spring_too"].tags.tolist() == [2]
    StaticAnalysis(m).analyze(10)
    assert m.node_disp(3, "ux") == pytest.approx(5.0, rel=1e-12)


class _NoInitial(ElementGroup):
    @classmethod
    def node_dofs(cls, ndm, ndf):
        return (0,)

    def tangent_stiffness(self):
        return np.zeros((self.n, 2, 2))


def test_a_nonlinear_type_must_define_initial_stiffness():
    with pytest.raises(ModelError, match="'no_initial'.*nonlinear.*initial_stiffness"):
        registry.register("no_initial", _NoInitial)
    assert "no_initial" not in registry.names()
