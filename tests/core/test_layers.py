"""Imports point one way (issue 9 item 4): core <- elements/materials/integrators <- drivers
<- models <- CLI.

The static check reads every module of the package (also the imports inside functions, which
hide cycles until the function runs) and asserts that no import goes to a higher layer and
that the module graph has no cycle. The subprocess checks import the drivers and the
integrators in either order in a fresh interpreter, with `TransientAnalysis` exported from
`fem` (the export that made ``import fem.integrators.newmark`` fail when the integrators were
a top-level package).
"""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FOLDERS = {"fem": "fem", "elements": "fem.elements", "materials": "fem.materials",
           "integrators": "fem.integrators", "models": "fem.models"}

# the element plug-in interface is part of the core contract (the registry checks against it)
CORE_EXTRA = {"fem.elements.base"}
DRIVERS = {"fem.analysis", "fem.transient", "fem"}  # `fem` = the public API facade
CLI = {"fem.cli", "fem.cli_errors", "fem.script",  # and the study runner, fem.study.*
       "fem.precompile"}  # `fem compile`: runs the shipped scripts
LAYERS = ("core", "elements/materials/integrators", "drivers", "models", "CLI")


def modules() -> dict[str, Path]:
    out = {}
    for folder, package in FOLDERS.items():
        for path in (ROOT / folder).rglob("*.py"):
            parts = list(path.relative_to(ROOT / folder).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join([package, *parts])] = path
    return out


def layer(module: str) -> int:
    # studies run scripts, like `fem run`; fem.opensees is a front end (it runs analyses)
    if module in CLI or module.startswith(("fem.study", "fem.opensees")):
        return 4
    if module.startswith("fem.models"):
        return 3
    if module in DRIVERS:
        return 2
    if module in CORE_EXTRA:
        return 0
    if module.split(".")[1] in ("elements", "materials", "integrators"):
        return 1
    return 0


def imports(path: Path, known) -> set[str]:
    """The package modules `path` imports, anywhere in it (lazy imports included)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            # `from fem import registry` imports the submodule; `from fem import Model`, fem
            names = [f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in known
                     else node.module for a in node.names]
        else:
            continue
        out.update(n for n in names if n in known)
    return out


@pytest.fixture(scope="module")
def graph():
    mods = modules()
    return {m: imports(p, mods) - {m} for m, p in mods.items()}


def test_every_import_points_down_the_layers(graph):
    wrong = sorted(f"{m} ({LAYERS[layer(m)]}) imports {n} ({LAYERS[layer(n)]})"
                   for m, deps in graph.items() for n in deps if layer(n) > layer(m))
    assert not wrong, "\n".join(wrong)


def test_no_import_cycle(graph):
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    names = sorted(graph)
    index = {m: i for i, m in enumerate(names)}
    rows = [index[m] for m, deps in graph.items() for _ in deps]
    cols = [index[n] for deps in graph.values() for n in deps]
    adj = csr_matrix(([1] * len(rows), (rows, cols)), shape=(len(names), len(names)))
    _, labels = connected_components(adj, directed=True, connection="strong")
    cycles = [sorted(names[i] for i in range(len(names)) if labels[i] == c)
              for c in set(labels.tolist()) if (labels == c).sum() > 1]
    assert not cycles, f"import cycles: {cycles}"


def test_the_check_sees_a_lazy_cycle(tmp_path):
    """The parser finds an import inside a function (what the two lazy cycles were)."""
    path = tmp_path / "m.py"
    path.write_text("def f():\n    from fem.model import EqualDOF\n    return EqualDOF\n")
    assert imports(path, {"fem.model", "fem"}) == {"fem.model"}


ORDERS = {
    "integrator first": "import fem.integrators.newmark, fem.integrators.generalized_alpha\n"
                        "import fem.transient, fem.analysis",
    "drivers first": "import fem.transient, fem.analysis\n"
                     "import fem.integrators.newmark, fem.integrators.generalized_alpha",
    "hht alone": "import fem.integrators.hht",
    "core module alone": "import fem.damping, fem.groundmotion",
    "facade": "from fem import TransientAnalysis, StaticAnalysis, Model",
}


@pytest.mark.parametrize("order", list(ORDERS))
def test_drivers_and_integrators_import_in_either_order(order):
    code = ORDERS[order] + "\nimport fem\nassert fem.TransientAnalysis.__module__ == " \
                           "'fem.transient'\nprint('ok')"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


def test_transient_analysis_is_exported_from_fem():
    import fem
    from fem.transient import TransientAnalysis, static_gravity

    assert fem.TransientAnalysis is TransientAnalysis and "TransientAnalysis" in fem.__all__
    assert fem.static_gravity is static_gravity
