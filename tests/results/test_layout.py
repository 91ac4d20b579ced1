"""The file `fem run` writes matches docs/results.md, both ways, and plain h5py reads it.

Runs the example script models/scripts/portal_pushover.py with its defaults (2010 steps).
"""

import json
import re
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

import fem.results
from fem.script import run_script

ROOT = Path(__file__).resolve().parents[2]
DOC = (ROOT / "docs" / "results.md").read_text()
SCRIPT = ROOT / "models" / "scripts" / "portal_pushover.py"


@pytest.fixture(scope="module")
def portal(tmp_path_factory):
    path = tmp_path_factory.mktemp("layout") / "portal_pushover.h5"
    result = run_script(SCRIPT, path)
    assert (result.status, result.rows) == ("complete", 2010)
    return path


def section(title: str) -> str:
    return DOC.split(f"## {title}\n", 1)[1].split("\n## ", 1)[0]


def documented_paths() -> list[str]:
    return re.findall(r"^\| `(/[^`]*)` \|", section("Datasets and groups"), flags=re.M)


def pattern(path: str) -> re.Pattern:
    return re.compile("".join("[^/]+" if p.startswith("<") else re.escape(p)
                              for p in re.split(r"(<[^>]+>)", path)) + r"\Z")


def test_every_object_in_the_file_is_documented_and_every_documented_path_exists(portal):
    paths = documented_paths()
    assert len(paths) > 40
    patterns = [pattern(p) for p in paths]
    objects = []
    with h5py.File(portal, "r") as f:
        f.visit(lambda name: objects.append("/" + name))
    undocumented = [o for o in objects if not any(p.match(o) for p in patterns)]
    assert undocumented == []
    missing = [d for d, p in zip(paths, patterns, strict=True)
               if not any(p.match(o) for o in objects)]
    # written only for a model that has one (the portal has none): the next test's
    assert missing == ["/model/constraints/rigid_diaphragm_nodes"]


def test_root_attributes_are_the_documented_ones(portal):
    table = section("Root attributes")
    documented = set(re.findall(r"`([a-z0-9_]+)`", "\n".join(
        line.split("|")[1] for line in table.splitlines() if line.startswith("| `"))))
    with h5py.File(portal, "r") as f:
        assert set(f.attrs) | {"warnings"} == documented  # warnings: only when there were any
        assert f.attrs["script_source"] == SCRIPT.read_text()
        assert json.loads(f.attrs["parameters"])["steps"] == 2000


def test_shapes_and_attributes_follow_the_documentation(portal):
    with h5py.File(portal, "r") as f:
        rows = len(f["time"])
        for name in ("step", "stage", "dt", "iterations", "substeps", "retries"):
            assert f[name].shape == (rows,)
        for name in f["responses"]:
            assert f["responses"][name].shape == (rows,)
            assert isinstance(f["responses"][name].attrs["units"], str)
        for g in f["recorders"].values():
            r = len(g["time"])
            assert g["row"].shape == (r,) and np.all(np.diff(g["row"][:]) > 0)
            for q in set(g) - {"time", "row"}:
                tags, comps = g[q].attrs["tags"], g[q].attrs["components"]
                assert g[q].shape == (r, len(tags), len(comps))
                # documented filters: float values unfiltered, integers and flags gzip
                assert g[q].chunks is not None
                assert g[q].compression == (None if g[q].dtype.kind == "f" else "gzip")
            assert g["time"].compression == g["row"].compression == "gzip"
        assert f["time"].compression == f["step"].compression == "gzip"
        assert f["status"].shape == () and f["stages/name"].shape == (2,)


def test_the_plain_h5py_example_of_the_documentation_runs_without_this_package(portal):
    """The docs' snippet, run in a fresh interpreter in which fem cannot be imported."""
    snippet = re.search(r"```python\n(import h5py.*?)```", DOC, flags=re.S).group(1)
    blocked = "import sys\nfor m in ('fem', 'elements', 'integrators', 'materials', 'models'):" \
              "\n    sys.modules[m] = None\n"
    dump = "\nimport json\nprint(json.dumps([t.tolist(), drift.tolist(), ux.tolist(), " \
           "t_ux.tolist()]))\n"
    out = subprocess.run([sys.executable, "-c", blocked + snippet + dump], cwd=portal.parent,
                         capture_output=True, text=True, timeout=60, check=True).stdout
    status_line, data = out.splitlines()[0], json.loads(out.splitlines()[-1])
    assert status_line == "complete kN, mm, s"
    with fem.results.open(portal) as res:
        np.testing.assert_array_equal(data[0], res.time)
        np.testing.assert_array_equal(data[1], res.response("roof_drift").values)
        ux = res.node(3, "displacement", "ux")
        np.testing.assert_array_equal(data[2], ux.values)
        np.testing.assert_array_equal(data[3], ux.time)


def test_a_rigid_diaphragm_is_written_as_documented(tmp_path):
    """The one conditional row of the table: `/model/constraints/rigid_diaphragm_nodes`,
    written only for a model with a rigid diaphragm (master, slave, perpendicular axis)."""
    from fem import Model
    from fem.results.writer import write_model

    m = Model(ndm=3)
    for tag, x, y in ((1, 0.0, 0.0), (2, 1000.0, 0.0), (3, 0.0, 1000.0)):
        m.node(tag, x, y, 0.0)
    m.rigid_diaphragm("z", 1, 2, 3)
    with h5py.File(tmp_path / "d.h5", "w") as f:
        write_model(f.create_group("model"), m)
        assert f["model/constraints/rigid_diaphragm_nodes"][:].tolist() == [[1, 2, 2], [1, 3, 2]]
    assert "`/model/constraints/rigid_diaphragm_nodes`" in section("Datasets and groups")
