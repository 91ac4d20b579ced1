"""What a study file gives back besides `fem info`: `fem export` (summary.csv and every variant's
CSV files) and `fem study plot` of any study (the summary against the varied parameters). The
study: tests/cli/scripts/spring_push.py over load x k, u = (Fy / k) atanh(load / Fy)."""

import csv
import json
import math
from pathlib import Path

import pytest
from click.testing import CliRunner

import fem.results
from fem.cli import main
from fem.study import plots

ROOT = Path(__file__).resolve().parents[2]
SPRING = ROOT / "tests" / "cli" / "scripts" / "spring_push.py"


@pytest.fixture(scope="module")
def study_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("outputs") / "s.h5"
    r = CliRunner().invoke(main, ["study", "run", str(SPRING), "--vary", "k=2.0,4.0",
                                  "--vary", "load=0.5,0.8,1.5", "--set", "steps=6",
                                  "--out", str(out), "--workers", "2", "--json"])
    assert r.exit_code == 1, r.output  # load 1.5 > Fy fails
    return out, json.loads(r.stdout)


def test_export_of_a_study_writes_the_summary_and_every_variant(study_file, tmp_path):
    out, rows = study_file
    r = CliRunner().invoke(main, ["export", str(out), "--csv", str(tmp_path / "csv")])
    assert r.exit_code == 0, r.output
    with (tmp_path / "csv" / "summary.csv").open() as f:
        table = list(csv.DictReader(f))
    assert [t["variant"] for t in table] == [str(i) for i in range(6)]
    assert [t["status"] for t in table] == [row["status"] for row in rows]
    for t, row in zip(table, rows, strict=True):
        assert float(t["k"]) == row["parameters"]["k"]
        assert float(t["load"]) == row["parameters"]["load"]
        if row["status"] == "complete":  # numbers read back exactly
            assert float(t["peak_tip"]) == row["peaks"]["tip"]
            k, load = row["parameters"]["k"], row["parameters"]["load"]
            assert float(t["peak_tip"]) == pytest.approx(math.atanh(load) / k, abs=1e-8)
    with fem.results.open(out) as res:
        names = res.names
        with res.variant("4") as run:
            tip = run.response("tip").values
    for name in names:
        assert (tmp_path / "csv" / "variants" / name / "responses.csv").is_file()
    with (tmp_path / "csv" / "variants" / "4" / "responses.csv").open() as f:
        assert [float(t["tip"]) for t in csv.DictReader(f)] == tip.tolist()
    # stages, steps, responses and 5 recorded quantities per variant (the failed ones too)
    assert len(names) == 6
    assert len(list((tmp_path / "csv").rglob("*.csv"))) == 1 + 8 * 6
    assert r.stdout.startswith(f"wrote {1 + 8 * 6} CSV files")


def test_study_plot_of_any_study_draws_its_summary_against_the_parameters(study_file,
                                                                          tmp_path):
    out, rows = study_file
    r = CliRunner().invoke(main, ["study", "plot", str(out), "--out",
                                  str(tmp_path / "s.png")])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "s.png").stat().st_size > 10_000
    with fem.results.open(out) as res:
        fig = plots.study_summary(res.rows)
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_ylabel() for ax in axes] == ["peak_tip", "peak_spring_force"]
    assert axes[-1].get_xlabel() == "load"  # the last --vary, one line per k
    lines = axes[0].get_lines()
    assert [line.get_label() for line in lines] == ["k=2.0", "k=4.0"]
    for line, k in zip(lines, (2.0, 4.0), strict=True):  # the complete loads, 0.5 and 0.8
        assert line.get_xdata().tolist() == [0.5, 0.8]
        assert line.get_ydata() == pytest.approx([math.atanh(x) / k for x in (0.5, 0.8)],
                                                 abs=1e-8)
    r = CliRunner().invoke(main, ["study", "plot", str(out), "--trajectories",
                                  str(tmp_path / "t.png")])
    assert r.exit_code == 2 and "--trajectories: only for" in r.output
