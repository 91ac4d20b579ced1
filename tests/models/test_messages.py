"""What users read names what ran and cites the paper (issue 24, item 13): the cyclic test's
loop label names the model that ran; no message or warning in the code cites "spec section"
or "spec eq." (the project's reference, which users do not have)."""

import ast
import re
import warnings
from pathlib import Path

import matplotlib
import pytest
from fem.models.bearings import NotAdaptiveWarning, SurfaceFriction, TripleFPBearing

from fem.script import load_script, run_script

matplotlib.use("Agg")
ROOT = Path(__file__).parents[2]
SPEC = re.compile(r"\bspec\s+(section|sec\.|eq)", re.IGNORECASE)


def docstrings(tree) -> set[int]:
    """ids of the docstring nodes of a module tree."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value,
                                                                     ast.Constant):
                out.add(id(body[0].value))
    return out


def test_no_message_cites_the_spec():
    found = []
    for folder in ("fem", "elements", "materials", "integrators", "models"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            tree = ast.parse(path.read_text(encoding="utf-8"))
            skip = docstrings(tree)
            for node in ast.walk(tree):
                if (isinstance(node, ast.Constant) and isinstance(node.value, str)
                        and id(node) not in skip and SPEC.search(node.value)):
                    found.append(f"{path.relative_to(ROOT)}:{node.lineno}: {node.value!r}")
    assert not found, "\n".join(found)


def test_not_adaptive_warning_cites_the_paper():
    with pytest.warns(NotAdaptiveWarning) as caught:
        TripleFPBearing((435, 53, 53, 435), (SurfaceFriction.single(0.02),) * 4,
                        (64, 19, 19, 64), 700.0)
    text = str(caught[0].message)
    assert "Fenz & Constantinou 2008" in text and "Table 2" in text and "spec" not in text


@pytest.mark.parametrize("bearing, label", [("series", "fem (Figure 4 assembly)"),
                                            ("triple", "fem (triple_fp element)")])
def test_the_cyclic_test_loop_names_the_model_that_ran(tmp_path, bearing, label):
    script = load_script(ROOT / "models" / "scripts" / "cyclic_test.py")
    drawn = []

    def plot_loop(u, f, series, path, title="", bearing="series"):  # the script's call
        import matplotlib.pyplot as plt
        from fem.models.loops import axes_loop
        fig, ax = plt.subplots()
        axes_loop(ax, u, f, series, title, bearing)
        drawn.append([line.get_label() for line in ax.get_lines()])
        plt.close(fig)

    script.module.plot_loop = plot_loop
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = run_script(script, tmp_path / "c.h5",
                            {"bearing": bearing, "cycles": 1, "steps_per_cycle": 40,
                             "amplitude": 10.0, "plot": str(tmp_path / "loop.png")})
    assert result.status == "complete", result.message
    assert drawn == [["closed form", label]]


def test_the_series_model_pushed_past_its_capacity_says_what_physically_happened(tmp_path):
    """The shear building on the Figure 4 assembly at 8 times El Centro: the bearings lift off
    and their restrainers are overrun (displacements of 10^8 mm) before Newton fails; the
    failure names that (uplift, capacity) before the local solve's numbers (Bouc-Wen)."""
    out = tmp_path / "past.h5"
    result = run_script(ROOT / "models" / "scripts" / "shear_building.py", out,
                        {"scale": 8.0, "duration": 8.0})
    assert result.status == "failed"
    text = result.message
    physical = text.index("after the model passed a physical limit: fp_link ")
    assert "lifted off (uplift: axial force N <= 0, the slider carries no shear)" in text
    assert ("pressed into the restrainer by more than the gap (the restrainer was overrun: "
            "the bearing passed its displacement capacity; gap ") in text
    assert physical < text.index("last norms") < text.index("Bouc-Wen")
    assert result.rows > 700  # the steps before it stay in the file
