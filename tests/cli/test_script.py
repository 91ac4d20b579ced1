"""Input scripts: --set parsing, loading checks, and runs from Python (fem.script).

The run tests use tests/cli/scripts/spring_push.py: a spring F = Fy tanh(k u / Fy) under a load
`load` x t, so u(t) = (Fy / k) atanh(load t / Fy) while load t < Fy, and no equilibrium beyond.
"""

import math
from pathlib import Path

import numpy as np
import pytest

import fem.results
from fem.script import ScriptError, load_script, parse_assignments, parse_value, run_script

SPRING = Path(__file__).parent / "scripts" / "spring_push.py"


@pytest.mark.parametrize("text, value", [
    ("12", 12), ("-1.5e3", -1500.0), ("'two words'", "two words"), ("True", True),
    ("None", None), ("[1, 2.5]", [1, 2.5]), ("(1, 'a')", (1, "a")), ("{'a': 1}", {"a": 1}),
    ("velocity", "velocity"), ("circle", "circle"), ("data/el_centro.at2", "data/el_centro.at2"),
    ("x-y", "x-y"), ("'__import__(\"os\")'", '__import__("os")'),
    ("/tmp/loop.png", "/tmp/loop.png"), ("./out/a.pdf", "./out/a.pdf"), ("~/a.png", "~/a.png"),
])
def test_set_values_are_literals_or_bare_words(text, value):
    assert parse_value(text) == value
    assert type(parse_value(text)) is type(value)


@pytest.mark.parametrize("text", [
    "__import__('os').system('touch pwned')", "open('x')", "1 + ", "a b", "[1, 2", "2 ** 8",
    "x.y()", "lambda: 0",
])
def test_set_values_that_are_code_are_rejected_never_run(tmp_path, monkeypatch, text):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ScriptError, match="is not a Python literal"):
        parse_value(text)
    assert list(tmp_path.iterdir()) == []  # nothing was executed


def test_parse_assignments():
    assert parse_assignments(["steps=10", "friction = velocity", "t='a=b'", "steps=20"]) == {
        "steps": 20, "friction": "velocity", "t": "a=b"}
    with pytest.raises(ScriptError, match="--set t: value 'a=b' is not a Python literal"):
        parse_assignments(["t=a=b"])
    for bad in ["steps", "=3", "2x=1", "a.b=1"]:
        with pytest.raises(ScriptError, match="--set expects name=value"):
            parse_assignments([bad])


def write(tmp_path, text, name="s.py") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("text, words", [
    ("def run(session:\n", "syntax error at line 1"),
    ("x = 1 / 0\ndef run(session): pass\n", "ZeroDivisionError while loading: division by zero "
                                          "(s.py, line 1)"),
    ("PARAMETERS = {'steps': 1}\n", "defines no run(session, **parameters) function"),
    ("PARAMETERS = [1]\ndef run(session): pass\n", "PARAMETERS must be a dict"),
    ("UNITS = 3\ndef run(session): pass\n", "UNITS must be a string"),
    ("PARAMETERS = {'a': 1}\ndef run(session, b): pass\n",
     "run() must take the session and the parameters a as keywords"),
])
def test_broken_scripts_are_refused_with_one_clear_message(tmp_path, text, words):
    with pytest.raises(ScriptError) as err:
        load_script(write(tmp_path, text))
    assert words in str(err.value) and "s.py" in str(err.value)
    assert "\n" not in str(err.value)


def test_missing_script():
    with pytest.raises(ScriptError, match="script nope.py: no such file"):
        load_script("nope.py")


def test_parameters_resolve_against_the_declared_ones():
    script = load_script(SPRING)
    assert script.units == "kN, mm, s"
    assert script.title.startswith("Load-controlled push of a saturating spring")
    values = script.resolve({"steps": 7, "Fy": 2})
    assert values["steps"] == 7 and values["Fy"] == 2.0 and isinstance(values["Fy"], float)
    with pytest.raises(ScriptError) as err:
        script.resolve({"stpes": 7})
    assert "unknown parameter 'stpes' for script spring_push.py (valid: steps, load, k, Fy, " \
           "pause, flush_every, label)" in str(err.value)


def test_run_records_every_step_against_the_closed_form(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # default output: the script's name, in the current folder
    result = run_script(SPRING, params={"steps": 100, "load": 0.9})
    assert (result.status, result.message, result.rows) == ("complete", "", 100)
    assert result.path == tmp_path / "spring_push.h5"
    with fem.results.open(result.path) as res:
        t = res.time
        np.testing.assert_allclose(t, np.arange(1, 101) / 100, atol=1e-12)
        exact = (1.0 / 2.0) * np.arctanh(0.9 * t / 1.0)  # (Fy / k) atanh(load t / Fy)
        np.testing.assert_allclose(res.response("tip").values, exact, rtol=1e-7)
        np.testing.assert_allclose(res.response("spring_force").values, 0.9 * t, rtol=1e-7)
        # element responses every 3rd step plus the last: steps 3, 6, ..., 99, 100
        assert res.recorder("spring").rows == 34
        np.testing.assert_allclose(res.element(1, "deformation").values,
                                   exact[[*range(2, 100, 3), 99]], rtol=1e-7)
        flag = res.element(1, "saturated")
        assert flag.values.dtype == np.int8
        np.testing.assert_array_equal(flag.values, (0.9 * flag.time > 0.9).astype(np.int8))
        assert res.parameters == {"steps": 100, "load": 0.9, "k": 2.0, "Fy": 1.0,
                                  "pause": 0.0, "flush_every": 100, "label": "plain"}
        (stage,) = res.stages
        assert stage.settings["integrator"] == {"type": "LoadControl", "increment": 0.01}


def test_a_run_that_fails_to_converge_says_failed_with_the_time(tmp_path):
    """load 1.6 Fy: equilibrium up to load t < Fy, i.e. t < 0.625: step 63 (t = 0.63) fails."""
    result = run_script(SPRING, tmp_path / "f.h5", {"steps": 100, "load": 1.6})
    assert (result.status, result.rows) == ("failed", 62)
    assert "step 63" in result.message and "0.63" in result.message
    assert "did not converge" in result.message
    assert isinstance(result.exception, fem.AnalysisError)
    with fem.results.open(result.path) as res:
        assert (res.status, res.attrs["status"]) == ("failed", "failed")
        assert res.message == result.message
        assert res.time[-1] == pytest.approx(0.62, abs=1e-12)
        assert res.response("tip").values[-1] == pytest.approx(0.5 * math.atanh(0.992),
                                                               rel=1e-7)


def test_an_exception_inside_the_script_says_failed_with_its_line(tmp_path):
    script = write(tmp_path, SPRING.read_text().replace(
        "    analysis = StaticAnalysis(", "    if label == 'boom':\n        {}['boom']\n"
        "    analysis = StaticAnalysis("), "boom.py")
    result = run_script(script, tmp_path / "b.h5", {"label": "boom"})
    line = script.read_text().splitlines().index("        {}['boom']") + 1
    assert result.status == "failed" and result.rows == 0
    assert result.message == f"KeyError: 'boom' (boom.py, line {line})"
    assert not result.saved and not result.path.exists()  # nothing recorded: no file
    assert not list(tmp_path.glob("b.h5*"))  # nor its .part or .lock


def test_a_script_that_fails_before_its_first_step_leaves_an_earlier_file_intact(tmp_path):
    out = tmp_path / "e.h5"
    assert run_script(SPRING, out, {"steps": 5}).status == "complete"
    before = out.read_bytes()
    script = write(tmp_path, "from fem import Model\n\ndef run(session):\n"
                             "    Model(ndm=2).fix(4)\n", "early.py")
    result = run_script(script, out)
    assert result.status == "failed" and not result.saved and result.rows == 0
    assert result.message == "ModelError: fix: node 4 does not exist (early.py, line 4)"
    assert out.read_bytes() == before
    bad = run_script(SPRING, out, {"steps": 5, "load": 50.0})  # fails at the first step
    assert (bad.status, bad.rows, bad.saved) == ("failed", 0, False)
    assert out.read_bytes() == before
    with fem.results.open(out) as res:
        assert (res.status, res.rows) == ("complete", 5)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["e.h5", "early.py"]


def test_output_folder_must_exist(tmp_path):
    with pytest.raises(ScriptError, match="folder .*missing does not exist"):
        run_script(SPRING, tmp_path / "missing" / "x.h5")


@pytest.mark.parametrize("code, status", [(0, "complete"), (3, "failed")])
def test_sys_exit_in_a_script(tmp_path, code, status):
    script = write(tmp_path, f"import sys\n\ndef run(session):\n    sys.exit({code})\n", "ex.py")
    result = run_script(script, tmp_path / "x.h5")
    assert result.status == status
    if code:
        assert result.message == "the script exited with sys.exit(3) (ex.py, line 4)"
        assert not result.path.exists()  # failed before any step: no file
        return
    with fem.results.open(result.path) as res:  # complete without steps: a file says so
        assert res.status == status


IMPLAUSIBLE = '''
from fem.integrators.load_control import LoadControl
from fem.models.bearings import SurfaceFriction, TripleFPBearing

from fem import Linear, Model, StaticAnalysis


def run(session):
    friction = tuple(SurfaceFriction.single(m) for m in (0.02, 0.01, 0.01, 0.06))
    for _ in range(2):  # the same warning twice: printed and stored once
        TripleFPBearing((435, 53, 53, 435), friction, (64, 60, 19, 64), 50)
    m = Model(ndm=2, ndf=2)
    m.node(1, 0.0, 0.0)
    m.node(2, 1.0, 0.0)
    m.fix(1)
    m.fix(2, "uy")
    m.element("truss", 1, (1, 2), E=1.0, A=1.0)
    m.pattern("p", series=Linear()).load(2, fx=1.0)
    m.response("u", lambda s: s.disp(2, "ux"))
    recorders = session.start(m)
    analysis = StaticAnalysis(m, LoadControl(0.5), recorders=recorders)
    with session.stage("push", analysis) as progress:
        analysis.analyze(2, progress=progress)
'''


def test_warnings_of_a_run_are_printed_once_and_stored_in_the_file(tmp_path, capsys):
    import json
    import logging

    printed = logging.StreamHandler()  # as the command line prints warnings
    logging.getLogger("fem").addHandler(printed)
    try:
        script = write(tmp_path, IMPLAUSIBLE, "implausible.py")
        result = run_script(script, tmp_path / "w.h5")
    finally:
        logging.getLogger("fem").removeHandler(printed)
    assert result.status == "complete"
    message = ("implausible triple FP bearing geometry: displacement capacity beyond the "
               "effective radius (d2 = 60 mm > Reff2 = 53 mm)")
    assert result.warnings == (message,)
    assert capsys.readouterr().err.count(message) == 1
    with fem.results.open(result.path) as res:
        assert json.loads(res.attrs["warnings"]) == [message]


def test_readme_and_script_docs_say_scripts_run_with_the_users_rights():
    root = Path(__file__).resolve().parents[2]
    for doc in (root / "README.md", root / "docs" / "scripts.md"):
        text = " ".join(doc.read_text(encoding="utf-8").split())
        assert "Python run with" in text and "rights, so run only scripts you trust" in text, doc
