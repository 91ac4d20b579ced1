"""The N-gon preset (`fem study ngon`), its figures, and the same study on a Dask cluster.

Run on tests/study/scripts/fake_building.py, a fast stand-in for shear_building.py with its
parameters and named responses: its slider goes once round the restrainer outline, so the
preset's overshoot ratio must come out as sec(pi/N) for an N-gon (the corner of the polygon,
spec section 6) and 1 for the circle.
"""

import json
import math
import os
import re
from pathlib import Path

import h5py
import pytest
from click.testing import CliRunner

import fem.results
from fem.cli import main
from fem.study import plots
from fem.study.ngon import parse_gaps, restrainer_gaps

FAKE = Path(__file__).resolve().parent / "scripts" / "fake_building.py"
# 128 steps: 2N divides it for every N up to 64, so the polygon corners are sampled exactly
ARGS = ["--script", str(FAKE), "--duration", "0.64", "--dt", "0.005"]
KEYS = {"variant", "status", "peak_fp2_resultant", "peak_fp3_resultant", "overshoot_ratio",
        "peak_isolator_displacement", "peak_roof_acceleration", "peak_drift",
        "peak_base_shear_ratio", "runtime_s"}


def ngon(*args):
    return CliRunner().invoke(main, ["study", "ngon", *ARGS, *map(str, args)])


@pytest.fixture(scope="module")
def study_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("ngon") / "s.h5"
    r = ngon("--gaps", "4,8,16,32,64,circle", "--out", out, "--workers", 2, "--json")
    assert r.exit_code == 0, r.output
    return out, json.loads(r.stdout)


def test_dbar_of_elements_2_and_3():
    # dbar = d1 (Reff1 - Reff2) / Reff1, Table 3 (spec section 3)
    assert restrainer_gaps() == pytest.approx((64.0 * 382.0 / 435.0,) * 2, rel=1e-15)
    assert restrainer_gaps()[0] == pytest.approx(56.2, abs=0.05)


def test_overshoot_ratio_is_the_polygon_reach(study_file):
    _, rows = study_file
    assert [r["variant"] for r in rows] == ["4", "8", "16", "32", "64", "circle"]
    assert all(KEYS <= set(r) for r in rows) and all(r["status"] == "complete" for r in rows)
    # as `study run --json` rows: parameters and peaks (signed, of every named response)
    assert [r["parameters"] for r in rows] == [{"gaps": g} for g in (4, 8, 16, 32, 64,
                                                                     "circle")]
    assert all(r["peaks"]["fp2_displacement"] == r["peak_fp2_resultant"] for r in rows)
    dbar = restrainer_gaps()[0]
    for r in rows[:-1]:
        n = int(r["variant"])
        assert r["overshoot_ratio"] == pytest.approx(1.0 / math.cos(math.pi / n), rel=1e-12)
        assert r["peak_fp2_resultant"] == pytest.approx(dbar / math.cos(math.pi / n),
                                                        rel=1e-12)
    assert rows[-1]["overshoot_ratio"] == pytest.approx(1.0, rel=1e-12)
    ratios = [r["overshoot_ratio"] for r in rows]
    assert ratios == sorted(ratios, reverse=True)
    # the other columns are the unsigned peaks of the named responses
    with fem.results.open(study_file[0]) as res, res.variant("8") as run:
        assert rows[1]["peak_roof_acceleration"] == abs(run.response("roof_acceleration")
                                                        .peak().value)
        assert rows[1]["peak_base_shear_ratio"] == run.response("base_shear_ratio").peak().value


def test_gaps_option():
    assert parse_gaps("4,8,circle") == [4, 8, "circle"]
    r = ngon("--gaps", "4,1,circle", "--out", "x.h5")
    assert r.exit_code == 2 and "'1' is neither a number of gaps" in r.output


def test_study_figures_from_the_file(study_file, tmp_path):
    out, rows = study_file
    with fem.results.open(out) as res:
        fig = plots.ngon_summary(res.rows)
        line = fig.axes[0].lines[0]
        assert list(line.get_xdata()) == [4, 8, 16, 32, 64]
        assert list(line.get_ydata()) == [r["overshoot_ratio"] for r in rows[:-1]]
        assert fig.axes[0].lines[1].get_ydata()[0] == rows[-1]["overshoot_ratio"]  # circle
        page = plots.ngon_trajectories(res, ["4", "8", "circle"])
        assert [ax.get_title() for ax in page.axes if ax.get_visible()] == [
            "N = 4", "N = 8", "circle"]
    r = CliRunner().invoke(main, ["study", "plot", str(out), "--out", str(tmp_path / "s.png"),
                                  "--trajectories", str(tmp_path / "t.png")])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "s.png").stat().st_size > 10_000
    assert (tmp_path / "t.png").stat().st_size > 10_000


def test_outline_reach_is_dbar_over_cos_of_the_angle_from_the_nearest_normal():
    for n in (4, 8, 16):
        pts = plots.boundary(n, 56.2)
        r = (pts[:, 0] ** 2 + pts[:, 1] ** 2) ** 0.5
        assert r == pytest.approx(56.2 / math.cos(math.pi / n), rel=1e-14)  # the corners
        mid = 0.5 * (pts[0] + pts[1])
        assert math.hypot(*mid) == pytest.approx(56.2, rel=1e-14)  # an edge at dbar


def test_a_dask_local_cluster_gives_the_same_summary_as_the_process_pool(study_file,
                                                                          tmp_path):
    distributed = pytest.importorskip("distributed")
    out, rows = study_file
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        r = ngon("--gaps", "4,8,16,32,64,circle", "--out", tmp_path / "d.h5",
                 "--scheduler", cluster.scheduler_address, "--json")
        with distributed.Client(cluster) as client:
            pids = set(client.run(os.getpid).values())
    assert r.exit_code == 0, r.output
    on_dask = json.loads(r.stdout)
    for a, b in zip(rows, on_dask, strict=True):
        assert {k: v for k, v in a.items() if k != "runtime_s"} == \
            {k: v for k, v in b.items() if k != "runtime_s"}
    with h5py.File(out, "r") as f, h5py.File(tmp_path / "d.h5", "r") as g:
        local, remote = f["summary"][()], g["summary"][()]
        for column in local.dtype.names:
            if column != "runtime_s":
                assert list(local[column]) == list(remote[column]), column
        assert {int(v.attrs["pid"]) for v in g["variants"].values()} <= pids  # ran there


def test_a_worker_without_the_script_file_runs_its_source(tmp_path):
    """Dask workers need not share a file system: the task carries the script's text."""
    from fem.study.worker import run_variant

    task = {"name": "a", "script": str(tmp_path / "elsewhere" / "fake_building.py"),
            "source": FAKE.read_text(), "parameters": {"duration": 0.64, "gaps": "circle"}}
    result = run_variant(task)
    assert result["status"] == "complete", result["message"]
    assert result["peaks"]["fp2_displacement"] == pytest.approx(restrainer_gaps()[0],
                                                                rel=1e-12)
    assert result["data"][:8] == b"\x89HDF\r\n\x1a\n"


def test_the_study_file_is_the_documented_layout(study_file):
    doc = (Path(__file__).resolve().parents[2] / "docs" / "results.md").read_text()
    section = doc.split("## Study files\n", 1)[1]
    with h5py.File(study_file[0], "r") as f:
        top = sorted(f)
        documented_attrs = set(re.findall(r"`([a-z_]+)`", "\n".join(
            line.split("|")[1] for line in section.splitlines() if line.startswith("| root"))))
        assert set(f.attrs) == documented_attrs
        names = f["summary"].dtype.names
        variant_attrs = set(f["variants/8"].attrs)
    assert top == ["summary", "variants"]
    assert "| `/variants/<name>` |" in section and "| `/summary` |" in section
    for column in names:
        if column != "gaps":  # a varied parameter, by its name
            assert f"`{column}`" in section, column
    assert {"variant", "runtime_s", "script", "parameters", "status"} <= variant_attrs
