"""A user's own files never shadow the framework (issue 9 item 1).

Everything installs under the one namespace `fem` (`fem.elements`, `fem.materials`,
`fem.integrators`, `fem.models`), so a folder of an engineer's own `elements.py`, `models.py`,
`materials.py` and `integrators.py` beside an input script - first on ``sys.path`` while the
script runs - changes nothing. Here those files raise on import, so any lookup through them fails.
"""

import subprocess
import sys
from pathlib import Path

import h5py
import pytest

ROOT = Path(__file__).resolve().parents[2]
GENERIC = ("elements", "models", "materials", "integrators")

SCRIPT = '''
"""A truss and a gap under a static push, from a folder full of generic names."""
from fem import Linear, Model, StaticAnalysis
from fem.integrators.load_control import LoadControl
from fem.materials.friction import VelocityDependent  # noqa: F401  (fem.materials.*)
from fem.models.bearings import paper_bearing, series_parameters

PARAMETERS = {"steps": 5}


def run(session, steps):
    series_parameters(paper_bearing("single"))      # fem.models.* imported after the script
    m = Model(ndm=2)
    m.node(1, 0.0, 0.0)
    m.node(2, 1000.0, 0.0)
    m.fix(1)
    m.fix(2, "uy", "rz")
    m.element("truss", 1, (1, 2), E=200.0, A=100.0)
    m.element("gap", 2, (1, 2), k=10.0, gap=0.01, tension=True)
    m.pattern("push", series=Linear()).load(2, fx=100.0)
    m.response("tip", lambda s: float(s.disp([2], "ux")[0]), units="mm")
    recorders = session.start(m)
    push = StaticAnalysis(m, LoadControl(1.0 / steps), recorders=recorders)
    with session.stage("push", push) as progress:
        push.analyze(steps, progress=progress)
'''


@pytest.mark.parametrize("entry", ["console_script", "cwd_first_on_path"])
def test_generic_user_modules_beside_a_script_change_nothing(tmp_path, entry):
    for name in GENERIC:
        (tmp_path / f"{name}.py").write_text(f"raise ImportError('user file {name}.py was used')\n")
    (tmp_path / "models").mkdir()   # a folder of the same name too
    (tmp_path / "models" / "__init__.py").write_text("raise ImportError('user models/')\n")
    script = tmp_path / "push.py"
    script.write_text(SCRIPT)
    out = tmp_path / "push.h5"
    if entry == "console_script":
        cmd = [str(Path(sys.executable).parent / "fem"), "run", str(script), "--out", str(out)]
    else:  # the user's folder first on sys.path from the start, as `python push.py` would do
        cmd = [sys.executable, "-c", "import fem.cli; fem.cli.main()", "run", str(script),
               "--out", str(out)]
    done = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    with h5py.File(out, "r") as f:
        assert f.attrs["status"] == "complete"


def test_no_generic_top_level_package_is_installed():
    """The installed distribution maps every folder under `fem`; none is importable bare from
    outside the repository."""
    code = ("import importlib.util, sys; "
            f"print([n for n in {GENERIC!r} if importlib.util.find_spec(n) is not None])")
    done = subprocess.run([sys.executable, "-c", code], cwd="/", capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"
