"""Named responses declared as expressions (fem.expressions), evaluated per block by the writer.

Independent check: the same expressions evaluated per step through `StateView` (the path of a
function response, `lambda s: ...`), and the closed form of a cantilever."""

import logging
import math

import h5py
import numpy as np
import pytest
from fem.integrators.load_control import LoadControl
from fem.models import scripts

import fem.results
from fem import Linear, Model, StaticAnalysis
from fem.errors import ModelError
from fem.expressions import Expression, accel, disp, element, energy, hypot, reaction, vel
from fem.responses import ResponseSet
from fem.results import ResultsWriter
from fem.script import run_script

L, E, I, A, P = 2000.0, 200.0, 1.0e7, 1.0e4, 10.0
TIP = P * L**3 / (3 * E * I)


def cantilever(bulk: bool = True) -> Model:
    m = Model(ndm=2)
    m.node(1, 0.0, 0.0)
    m.node(2, L, 0.0)
    m.fix(1)
    m.element("elastic_beam_2d", 1, (1, 2), E=E, A=A, Iz=I)
    m.pattern("push", series=Linear()).load(2, fy=P).load(2, fx=P)
    tip = disp(2, "uy")
    responses = {
        "tip": tip,
        "tip_resultant": hypot(disp(2, "ux"), tip),
        "base_moment": reaction(1, "rz"),
        "shear_sum": -(reaction(1, "uy") + reaction(1, "ux")) / P,
        "axial": element(1, "local_force", "N_i"),
        "abs_shift": abs(tip - 1.0) * 2 + 3.0,
        "velocity": vel(2, "uy") + accel(2, "uy", absolute=True),
    }
    for name, e in responses.items():
        m.response(name, e if bulk else (lambda s, e=e: e(s)), units="mm")
    return m


def write(path, model, flush_every=4, steps=10):
    with ResultsWriter(path, model, units="kN, mm, s", flush_every=flush_every) as w:
        StaticAnalysis(model, LoadControl(1.0 / steps), recorders=[w]).analyze(steps)
    return path


def test_expression_responses_match_the_closed_form_and_the_per_step_path(tmp_path):
    bulk = write(tmp_path / "bulk.h5", cantilever(True), flush_every=3)  # 10 = 3+3+3+1
    step = write(tmp_path / "step.h5", cantilever(False))
    with fem.results.open(bulk) as a, fem.results.open(step) as b:
        assert list(a.responses) == list(b.responses)
        for name in a.responses:
            x, y = a.series(name).values, b.series(name).values
            assert x.shape == (10,)
            np.testing.assert_allclose(x, y, rtol=1e-14, atol=1e-14 * np.abs(y).max())
        t = np.arange(1, 11) / 10
        # linear elastic cantilever: tip deflection P L^3 / (3 E I), base moment -P L
        np.testing.assert_allclose(a.series("tip").values, t * TIP, rtol=1e-9)
        np.testing.assert_allclose(a.series("base_moment").values, -t * P * L, rtol=1e-9)
        np.testing.assert_allclose(a.series("shear_sum").values, 2 * t, rtol=1e-9)
        np.testing.assert_allclose(a.series("abs_shift").values, np.abs(t * TIP - 1) * 2 + 3,
                                   rtol=1e-9)
        assert a.responses["tip"] == "mm"


def test_expression_algebra_and_its_refusals():
    e = 2 * disp(1, "ux") - disp(1, "ux") / 4 + 1.5
    assert isinstance(e, Expression) and e.constant == 1.5
    assert list(e.terms.values()) == [1.75]
    assert isinstance(sum(reaction(n, "ux") for n in (1, 2, 3)), Expression)
    with pytest.raises(ModelError, match="multiplied by a number only"):
        disp(1, "ux") * disp(2, "ux")
    with pytest.raises(ModelError, match="divided by a number only"):
        disp(1, "ux") / disp(2, "ux")
    with pytest.raises(ModelError, match="one node tag"):
        disp([1, 2], "ux")
    with pytest.raises(ModelError, match="DOF name"):
        disp(1, 0)
    with pytest.raises(ModelError, match="two or more"):
        hypot(disp(1, "ux"))
    with pytest.raises(ModelError, match="the terms are input, kinetic"):
        energy("potential")


@pytest.mark.parametrize("expression, words", [
    (disp(9, "ux"), "'bad'.*node 9 does not exist"),
    (disp(2, "uq"), "'bad'.*uq"),
    (element(7, "local_force", "N_i"), "'bad'.*element 7 does not exist"),
    (element(1, "local_force", "Q"), "'bad'.*no component 'Q'"),
])
def test_a_channel_that_does_not_exist_is_refused_before_any_file(tmp_path, expression, words):
    m = cantilever()
    m.response("bad", expression)
    with pytest.raises(ModelError, match=words):
        ResultsWriter(tmp_path / "x.h5", m)
    assert not list(tmp_path.iterdir())


def test_a_limit_of_an_expression_response_is_warned_once_with_its_step_time(tmp_path, caplog):
    m = cantilever()
    m.response("capped", disp(2, "uy"), units="mm", limit=0.55 * TIP)
    with caplog.at_level(logging.WARNING):
        write(tmp_path / "lim.h5", m, flush_every=3)
    lines = [r.getMessage() for r in caplog.records if "'capped'" in r.getMessage()]
    assert len(lines) == 1 and "at time 0.6 passes its limit" in lines[0]


def test_a_killed_run_keeps_every_flushed_row_of_expression_responses(tmp_path):
    """The rows of a flush are derived before they are written, so a copy of the file taken
    while it is written (what a SIGKILL leaves) holds the responses of every flushed step."""
    m = cantilever()
    path = tmp_path / "run.h5"
    w = ResultsWriter(path, m, flush_every=4)
    analysis = StaticAnalysis(m, LoadControl(0.1), recorders=[w])
    analysis.analyze(6)  # rows 1-4 flushed, 5-6 buffered
    with h5py.File(w.temp_path, "r", swmr=True) as f:
        tip = f["responses/tip"][()]
        assert len(tip) == 4 and len(f["time"]) == 4
        np.testing.assert_allclose(tip, np.arange(1, 5) / 10 * TIP, rtol=1e-9)
    w.close("complete")


SHIPPED = [
    ("shear_building.py", {"duration": 0.3}),
    ("shear_building.py", {"duration": 0.3, "bearing": "triple", "friction": "fast",
                           "direction": "xy"}),
    ("isolated_sdof.py", {"duration": 0.3}),
    ("isolated_sdof.py", {"duration": 0.3, "bearing": "triple"}),
    ("cyclic_test.py", {"cycles": 1, "steps_per_cycle": 40}),
    ("portal_pushover.py", {"steps": 20}),
]


@pytest.mark.parametrize("script, params", SHIPPED, ids=lambda x: str(x))
def test_shipped_scripts_record_the_same_values_as_their_per_step_form(tmp_path, monkeypatch,
                                                                        script, params):
    """Every shipped script's file with its expression responses against the same script with
    every expression declared as a function (evaluated per step through the state view, as
    the scripts' lambdas were): all datasets agree to round-off."""
    path = f"{scripts.__path__[0]}/{script}"
    bulk = run_script(path, tmp_path / "bulk.h5", params)
    add = ResponseSet.add
    declared = []

    def as_function(self, name, function, *args, **kwargs):
        if isinstance(function, Expression):
            declared.append(name)
            expression = function

            def function(s):
                return expression(s)
        return add(self, name, function, *args, **kwargs)

    monkeypatch.setattr(ResponseSet, "add", as_function)
    step = run_script(path, tmp_path / "step.h5", params)
    assert bulk.status == step.status == "complete", (bulk.message, step.message)
    assert declared, "the script declares no expression response"
    with h5py.File(bulk.path, "r") as a, h5py.File(step.path, "r") as b:
        names = []
        a.visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset) else None)
        assert set(names) == set(_datasets(b))
        for name in names:
            if name.startswith(("responses/", "recorders/")) or name == "time":
                x, y = a[name][()], b[name][()]
                scale = max(float(np.abs(y).max(initial=0.0)), math.ulp(1.0))
                assert x.shape == y.shape and len(x) > 0, name
                assert np.abs(x - y).max(initial=0.0) <= 1e-13 * scale, name


def _datasets(f):
    out = []
    f.visititems(lambda n, o: out.append(n) if isinstance(o, h5py.Dataset) else None)
    return out
