"""Suite studies (`fem study suite`, `fem study summary`): suite files, targets, the scaling
rule (to 1e-6), variants and labels, on a fast stand-in script; and one short run of the 3D
building with native bearings."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from fem.models.ground_motions import DATA

import fem.results
from fem import spectrum
from fem.cli import main
from fem.study import suite as suites
from fem.study.summary import summarize

ROOT = Path(__file__).resolve().parents[2]
PUSH = ROOT / "tests" / "study" / "scripts" / "suite_push.py"
BUILDING = ROOT / "models" / "scripts" / "shear_building.py"
SUITE = DATA / "suite.json"


def write_suite(tmp_path, entries, name="suite.json"):
    path = tmp_path / name
    path.write_text(json.dumps(entries))
    return path


def invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


# ---------------------------------------------------------------------- inputs
def test_bundled_suite_reads_with_paths_relative_to_it():
    entries = suites.read_suite(SUITE)
    assert len(entries) == 7 and entries[0].name == "elcentro_1940"
    assert entries[0].x == (DATA / "I-ELC180.AT2").resolve() and entries[0].scale == 1.0


@pytest.mark.parametrize("entry, message", [
    ({"name": "a", "x": "nope.AT2"}, "does not exist"),
    ({"name": "a", "x": "I-ELC180.AT2", "scale": -1}, "scale must be a positive"),
    ({"name": "a", "x": "I-ELC180.AT2", "z": 1}, "unknown key 'z'"),
    ({"x": "I-ELC180.AT2"}, 'needs "name"'),
])
def test_bad_suite_entries_are_named(tmp_path, entry, message):
    path = write_suite(tmp_path, [entry])
    (tmp_path / "I-ELC180.AT2").write_bytes((DATA / "I-ELC180.AT2").read_bytes())
    with pytest.raises(suites.SuiteError, match=message) as err:
        suites.read_suite(path)
    assert str(path) in str(err.value) and "entry 0" in str(err.value)


def test_asce7_shape():
    t = suites.parse_target("1.5,0.9,8")
    T0, TS = 0.2 * 0.9 / 1.5, 0.9 / 1.5
    assert t([0.0, T0, TS, 1.0, 8.0, 10.0]) == pytest.approx(
        [0.6, 1.5, 1.5, 0.9, 0.9 / 8, 0.9 * 8 / 100], rel=1e-14)


def test_target_csv_and_its_errors(tmp_path):
    good = tmp_path / "t.csv"
    good.write_text("period_s,sa_g\n1.0,0.6\n3.0,0.2\n")
    assert suites.parse_target(str(good))([1.0, 2.0, 3.0]) == pytest.approx([0.6, 0.4, 0.2])
    with pytest.raises(suites.SuiteError, match="defined from 1 to 3 s"):
        suites.parse_target(str(good))([4.0])
    bad = tmp_path / "bad.csv"
    bad.write_text("1.0,0.6\n2.0,x\n")
    with pytest.raises(suites.SuiteError, match=r"bad.csv, line 2"):
        suites.parse_target(str(bad))


def test_period_range_sampling_and_from_the_bearing():
    periods = suites.range_periods(2.0, 3.0)
    assert len(periods) == 101 and periods[0] == 2.0 and periods[-1] == 3.0
    assert np.allclose(np.diff(periods), 0.01)
    lo, hi, how = suites.parse_period_range("D=80")
    T = suites.effective_period(80.0)
    assert (lo, hi) == (round(0.75 * T, 2), round(1.25 * T, 2)) and "D = 80 mm" in how
    # closed form at 80 mm, regime III (all three series elements slide, no restrainer; spec
    # section 3): u = sum (F - mu_i W) Rbar_i / W with the fast values 0.02, 0.04, 0.13 on
    # Rbar = 106, 382, 382 mm -> F / W = (u + 67.06) / 870
    force = (80.0 + 0.02 * 106 + 0.04 * 382 + 0.13 * 382) / 870
    assert T == pytest.approx(2 * math.pi * math.sqrt(80.0 / (9806.65 * force)), rel=1e-12)
    with pytest.raises(suites.SuiteError, match="capacity 166 mm"):
        suites.effective_period(200.0)


def test_bounds():
    assert suites.parse_bounds("lower=0.8,upper=1.3") == {"lower": 0.8, "nominal": 1.0,
                                                          "upper": 1.3}
    assert suites.parse_bounds(None) == {"nominal": 1.0}
    assert suites.parse_bounds("be=1.0,ub=1.2") == {"be": 1.0, "ub": 1.2}
    with pytest.raises(suites.SuiteError, match="name=factor"):
        suites.parse_bounds("lower=-1")


# ---------------------------------------------------------------------- the scaling rule
def check_rule(spectra, target, factors, raised):
    """The stated rule, to 1e-6: each pair matched on average, then raised together until
    the mean is nowhere below the target (and touches it, when raised)."""
    spectra, target, factors = map(np.asarray, (spectra, target, factors))
    scaled = factors[:, None] * spectra
    assert scaled.mean(axis=1) / target.mean() == pytest.approx(raised, rel=1e-6)
    ratio = scaled.mean(axis=0) / target
    assert ratio.min() >= 1 - 1e-6
    if raised > 1:
        assert ratio.min() == pytest.approx(1.0, abs=1e-6)


def test_scale_factors_satisfy_the_rule_on_bundled_pairs():
    entries = suites.read_suite(SUITE)[:3]
    target = suites.parse_target("1.0,0.6,8")
    scaling = suites.scale_suite(entries, target, 2.0, 3.0)
    assert scaling.raised > 1  # the mean of matched pairs dips below the target somewhere
    check_rule(list(scaling.spectra.values()), scaling.target,
               list(scaling.factors.values()), scaling.raised)
    # the spectrum scaled is the pair's RotD100
    e = entries[1]
    assert scaling.spectra[e.name] == pytest.approx(
        spectrum.rotd100(*e.motions(), scaling.periods), rel=1e-12)


# ---------------------------------------------------------------------- runs and labels
@pytest.fixture(scope="module")
def push_study(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("suite")
    path = write_suite(tmp, [
        {"name": "elc", "x": str(DATA / "I-ELC180.AT2"), "y": str(DATA / "I-ELC270.AT2")},
        {"name": "mam", "x": str(DATA / "RSN249_MAMMOTH.L_L-FIS000.AT2"),
         "y": str(DATA / "RSN249_MAMMOTH.L_L-FIS090.AT2")}])
    out = tmp / "s.h5"
    result = invoke("study", "suite", PUSH, "--suite", path, "--target", "1.0,0.6,8",
                    "--period-range", "2.0,3.0", "--bounds", "lower=0.8,upper=1.3",
                    "--out", out, "--workers", 2, "--json", "-q")
    return out, result


def test_suite_json_one_object_per_variant(push_study):
    out, result = push_study
    assert result.exit_code == 0, result.output
    rows = json.loads(result.stdout)
    assert len(rows) == 2 * 2 * 3  # pairs x orientations x bounds
    with fem.results.open(out) as res:
        record = json.loads(res.attrs["suite"])
    for r in rows:
        assert r["bound"] in ("lower", "nominal", "upper")
        assert r["parameters"]["friction_factor"] == {"lower": 0.8, "nominal": 1.0,
                                                      "upper": 1.3}[r["bound"]]
        assert r["scale_factor"] == record["factors"][r["record"]]
        assert r["parameters"]["scale"] == r["scale_factor"]
        x, y = r["parameters"]["record_x"], r["parameters"]["record_y"]
        assert ("180" in x or "FIS000" in x) == (r["orientation"] == 1)  # 2: swapped
        assert "FIS" in y or "270" in y or "180" in y
    check_rule(list(record["spectra_g"].values()), record["target_g"],
               list(record["factors"].values()), record["raise"])
    # the stand-in's displacement is 100 PGA scale / friction_factor
    elc = [r for r in rows if r["record"] == "elc" and r["orientation"] == 1]
    for r in elc:
        want = 100 * 0.3128806 * r["scale_factor"] / r["parameters"]["friction_factor"]
        assert abs(r["peaks"]["displacement_x"]) == pytest.approx(want, rel=1e-6)
        assert r["label"] == ("limit" if math.hypot(want, want * 0.2147565 / 0.3128806) >= 100
                              else "ok")


def test_summary_json_layout_and_values(push_study):
    out, result = push_study
    rows = json.loads(result.stdout)
    s = json.loads(invoke("study", "summary", out, "--json").stdout)
    assert list(s) == ["lower", "nominal", "upper"]
    for bound, per in s.items():
        mine = [r for r in rows if r["bound"] == bound]
        values = [abs(r["peaks"]["displacement"]) for r in mine]
        assert per["displacement"]["runs"] == 4
        assert per["displacement"]["mean"] == pytest.approx(np.mean(values), rel=1e-12)
        assert per["displacement"]["max"] == pytest.approx(max(values), rel=1e-12)
        assert per["labels"] == {k: sum(r["label"] == k for r in mine)
                                 for k in ("ok", "limit", "failed")}
    text = invoke("study", "summary", out).output
    assert "governing bound" in text and "displacement: lower" in text  # least friction


def test_labels_ok_limit_failed(tmp_path):
    """Over-scaled: limit (complete, or stopped with the limit passed); a numerical failure
    below every limit: failed, with its message."""
    path = write_suite(tmp_path, [{"name": "elc", "x": str(DATA / "I-ELC180.AT2"),
                                   "y": str(DATA / "I-ELC270.AT2"), "scale": 1.0}])
    out = tmp_path / "ida.h5"
    result = invoke("study", "suite", PUSH, "--suite", path, "--orientations", 1,
                    "--scales", "1,2,4,60", "--set", "fail_above=3", "--out", out,
                    "--workers", 2, "--json", "-q")
    assert result.exit_code == 1  # failed variants make a failed study
    rows = {r["variant"]: r for r in json.loads(result.stdout)}
    # displacement = 100 * 0.379 * s (resultant of both PGAs): 37.9, 75.8, 152, 2275 mm
    assert rows["elc_o1_nominal_s1"]["label"] == "ok"
    assert rows["elc_o1_nominal_s2"]["label"] == "ok"
    assert rows["elc_o1_nominal_s4"]["label"] == "limit"  # stopped, capacity passed
    assert rows["elc_o1_nominal_s4"]["status"] == "failed"
    assert "displacement capacity" in rows["elc_o1_nominal_s4"]["label_reason"]
    assert rows["elc_o1_nominal_s60"]["label"] == "limit"
    assert "uplift" in rows["elc_o1_nominal_s60"]["label_reason"]
    with fem.results.open(out) as res:
        s = summarize(res)
    assert list(s["nominal"]) == ["1", "2", "4", "60"]
    assert s["nominal"]["4"]["labels"] == {"ok": 0, "limit": 1, "failed": 0}
    assert s["nominal"]["4"]["displacement"]["runs"] == 0  # stopped: no peaks taken
    assert s["nominal"]["1"]["displacement"]["runs"] == 1
    text = invoke("study", "summary", out).output
    assert "fraction limit or failed, nominal: scale 1 0.00, scale 2 0.00, scale 4 1.00" in text


def test_failed_label(tmp_path):
    path = write_suite(tmp_path, [{"name": "elc", "x": str(DATA / "I-ELC180.AT2")}])
    result = invoke("study", "suite", PUSH, "--suite", path, "--orientations", 2,
                    "--set", "fail_above=0.5", "--out", tmp_path / "f.h5", "--workers", 1,
                    "--json", "-q")
    rows = json.loads(result.stdout)
    assert [r["label"] for r in rows] == ["failed", "failed"]
    assert "made to fail" in rows[0]["label_reason"]
    # one component: orientation 1 along X, 2 along Y
    assert [r["parameters"]["direction"] for r in rows] == ["x", "y"]


def test_script_without_suite_parameters_is_refused(tmp_path):
    path = write_suite(tmp_path, [{"name": "elc", "x": str(DATA / "I-ELC180.AT2")}])
    spring = ROOT / "tests" / "cli" / "scripts" / "spring_push.py"
    result = invoke("study", "suite", spring, "--suite", path, "--out", tmp_path / "x.h5")
    assert result.exit_code == 1 and "needs the parameters" in result.output


def test_building_with_native_bearings_short_window(tmp_path):
    """Two bundled pairs, 1.5 s of each, native bearings, both orientations, nominal: the
    3D building runs under the suite; its LIMITS label an over-scaled pair 'limit'."""
    path = write_suite(tmp_path, [
        {"name": "elc", "x": str(DATA / "I-ELC180.AT2"), "y": str(DATA / "I-ELC270.AT2")},
        {"name": "elc_x8", "x": str(DATA / "I-ELC180.AT2"), "y": str(DATA / "I-ELC270.AT2"),
         "scale": 8.0}])
    result = invoke("study", "suite", BUILDING, "--suite", path, "--orientations", 1,
                    "--set", "bearing=triple", "--set", "duration=2.0", "--out",
                    tmp_path / "b.h5", "--workers", 2, "--json", "-q")
    assert result.exit_code == 0, result.output
    rows = {r["record"]: r for r in json.loads(result.stdout)}
    assert rows["elc"]["label"] == "ok" and rows["elc"]["status"] == "complete"
    assert rows["elc_x8"]["label"] == "limit"  # not 'failed'
    assert "bearing displacement capacity" in rows["elc_x8"]["label_reason"]


def test_plot_of_a_suite(push_study, tmp_path):
    out, _ = push_study
    figure = tmp_path / "suite.png"
    result = invoke("study", "plot", out, "--out", figure)
    assert result.exit_code == 0, result.output
    assert figure.stat().st_size > 10_000


def test_pandas_views(push_study):
    pytest.importorskip("pandas")
    from fem.results.frames import responses_frame
    from fem.study.summary import suite_frame

    out, result = push_study
    rows = {r["variant"]: r for r in json.loads(result.stdout)}
    with fem.results.open(out) as res:
        frame = suite_frame(res)
        with res.variant("elc_o1_upper") as run:
            history = responses_frame(run)
    assert len(frame) == 12 and set(frame["label"]) <= {"ok", "limit"}
    assert frame.loc["elc_o1_upper", "bound"] == "upper"
    assert frame.loc["elc_o2_lower", "scale_factor"] == rows["elc_o2_lower"]["scale_factor"]
    assert history.index.name == "time" and len(history) == 10  # the 10 steps of the push
    assert history["displacement_x"].abs().max() == pytest.approx(
        abs(rows["elc_o1_upper"]["peaks"]["displacement_x"]), rel=1e-12)
    assert history.attrs["units"]["displacement"] == "mm"
