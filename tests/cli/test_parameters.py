"""`--set` values checked against the default's type and the script's declared CHECKS, before
anything is built or written (one line, exit code 1, no results file)."""

import math
from pathlib import Path

import pytest
from click.testing import CliRunner

from fem.cli import main
from fem.script import (
    Choice,
    Range,
    ScriptError,
    at_least,
    between,
    check_value,
    either,
    load_script,
    one_of,
    parse_value,
    positive,
)

SCRIPTS = Path(__file__).resolve().parents[2] / "models" / "scripts"


@pytest.mark.parametrize("text, value", [("nan", math.nan), ("inf", math.inf),
                                         ("-inf", -math.inf), ("+Inf", math.inf)])
def test_nan_and_inf_are_numbers_not_words(text, value):
    got = parse_value(text)
    assert isinstance(got, float) and (math.isnan(got) if math.isnan(value) else got == value)


@pytest.mark.parametrize("name, value, default, check, message", [
    ("steps", 2.5, 2000, None, "--set steps: expected an integer (default 2000), got 2.5"),
    ("steps", True, 2000, None, "--set steps: expected an integer (default 2000), got True"),
    ("dt", "abc", 0.005, None, "--set dt: expected a number (default 0.005), got 'abc'"),
    ("dt", True, 0.005, None, "--set dt: expected a number (default 0.005), got True"),
    ("dt", math.inf, 0.005, None, "--set dt: expected a finite number (default 0.005), got inf"),
    ("dt", -1.0, 0.005, positive(), "--set dt: expected a number > 0 (default 0.005), got -1.0"),
    ("steps", 0, 10, at_least(1), "--set steps: expected an integer >= 1 (default 10), got 0"),
    ("gaps", 3, 2, one_of(2, 4, 8, "circle"),
     "--set gaps: expected one of 2, 4, 8, 'circle' (default 2), got 3"),
    ("gaps", 4.0, 2, one_of(2, 4, 8, "circle"),
     "--set gaps: expected one of 2, 4, 8, 'circle' (default 2), got 4.0"),
    ("flag", 1, False, None, "--set flag: expected True or False (default False), got 1"),
    ("gaps", 2.5, 2, either(one_of("circle"), at_least(2)),
     "--set gaps: expected one of 'circle' or an integer >= 2 (default 2), got 2.5"),
    ("gaps", "square", 2, either(one_of("circle"), at_least(2)),
     "--set gaps: expected one of 'circle' or an integer >= 2 (default 2), got 'square'"),
    ("name", [1], "x", None, "--set name: expected a string (default 'x'), got [1]"),
])
def test_bad_values_name_parameter_expectation_and_default(name, value, default, check,
                                                          message):
    with pytest.raises(ScriptError) as err:
        check_value(name, value, default, check)
    assert str(err.value) == message


def test_good_values_take_the_default_type():
    assert check_value("Fy", 2, 1.0) == 2.0 and isinstance(check_value("Fy", 2, 1.0), float)
    assert check_value("steps", 4e3, 10, at_least(1)) == 4000
    assert check_value("gaps", "circle", 2, one_of(2, 4, 8, "circle")) == "circle"
    assert check_value("gaps", "circle", 2, either(one_of("circle"), at_least(2))) == "circle"
    assert check_value("gaps", 64.0, 2, either(one_of("circle"), at_least(2))) == 64
    assert check_value("component", 270, "180", one_of("180", "270")) == "270"
    assert check_value("plot", "/tmp/x.png", None) == "/tmp/x.png"
    assert check_value("alpha", -0.1, -0.05, between(-1 / 3, 0)) == -0.1
    assert Range(0, 1, low_open=True).text == "in (0, 1]" and not Range(0, 1).ok(True)
    assert Choice(2).ok(2) and not Choice(2).ok(True)


def fem_cli(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


@pytest.mark.parametrize("script, assignment, message", [
    ("isolated_sdof.py", "duration=nan",
     "--set duration: expected a finite number > 0 (default 40.0), got nan"),
    ("isolated_sdof.py", "dt=1e-300",
     "--set dt: expected a number in [1e-05, 0.1] (default 0.005), got 1e-300"),
    ("isolated_sdof.py", "dt=abc",
     "--set dt: expected a number in [1e-05, 0.1] (default 0.005), got 'abc'"),
    ("isolated_sdof.py", "component=271",
     "--set component: expected one of '180', '270' (default '180'), got 271"),
    ("portal_pushover.py", "steps=0",
     "--set steps: expected an integer in [1, 1e+07] (default 2000), got 0"),
    ("portal_pushover.py", "steps=2.5",
     "--set steps: expected an integer in [1, 1e+07] (default 2000), got 2.5"),
    ("cyclic_test.py", "amplitude=nan",
     "--set amplitude: expected a finite number > 0 (default 140.0), got nan"),
])
def test_shipped_scripts_refuse_meaningless_values_in_one_line(tmp_path, script, assignment,
                                                               message):
    out = tmp_path / "f.h5"
    result = fem_cli("run", SCRIPTS / script, "--out", out, "--set", assignment)
    assert result.exit_code == 1
    assert result.stderr.strip().splitlines() == [f"error: {message}"]
    assert list(tmp_path.iterdir()) == []


def test_declared_checks_are_validated_when_the_script_loads(tmp_path):
    bad = tmp_path / "bad_default.py"
    bad.write_text("from fem.script import positive\nPARAMETERS = {'dt': 0.0}\n"
                   "CHECKS = {'dt': positive()}\ndef run(session, dt):\n    pass\n")
    with pytest.raises(ScriptError, match=r"bad_default.py: default of dt: expected a number "
                                          r"> 0 \(default 0.0\), got 0.0"):
        load_script(bad)
    unknown = tmp_path / "unknown_check.py"
    unknown.write_text("PARAMETERS = {'dt': 0.1}\nCHECKS = {'dx': 1}\n"
                       "def run(session, dt):\n    pass\n")
    with pytest.raises(ScriptError, match="CHECKS must be a dict of parameter names"):
        load_script(unknown)
    for path in SCRIPTS.glob("[a-z]*.py"):  # every shipped script declares its checks
        assert load_script(path).checks, path.name
