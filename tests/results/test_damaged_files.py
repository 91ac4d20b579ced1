"""Damaged and truncated files (issue 24, item 10): whatever part of a run or study file is
missing, every `fem` command that reads it ends with one error line naming the file and saying
"damaged" or "truncated" (never a KeyError or traceback), or reads what the file holds."""

from pathlib import Path

import h5py
import pytest
from click.testing import CliRunner

from fem.cli import main
from fem.script import run_script

SPRING = Path(__file__).parents[1] / "cli" / "scripts" / "spring_push.py"


def fem(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "run.h5"
    assert run_script(SPRING, out, {"steps": 400, "flush_every": 50}).status == "complete"
    return out


def test_a_truncated_run_file_is_reported_as_truncated_with_its_name(run_file, tmp_path):
    data = run_file.read_bytes()
    refused = read = 0
    for fraction in (0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.97):
        cut = tmp_path / f"cut{int(fraction * 100)}.h5"
        cut.write_bytes(data[: int(fraction * len(data))])
        for command in (["info"], ["peaks"], ["plot", "--out", tmp_path / "p.png"],
                        ["export", "--csv", tmp_path / "csv"]):
            result = fem(command[0], cut, *command[1:])
            lines = result.output.strip().splitlines()
            assert "Traceback" not in result.output and "KeyError" not in result.output
            if result.exit_code and lines[-1] == f"error: {cut}: no recorded steps to plot":
                assert "truncated" in lines[0] and len(lines) == 2  # the warning, then why
                refused += 1
            elif result.exit_code:
                assert result.exit_code == 1 and len(lines) == 1, result.output
                assert lines[0].startswith(f"error: {cut}: truncated file ("), lines[0]
                refused += 1
            else:
                assert "truncated" in result.output, result.output
                read += 1
    assert refused and read  # both kinds of cut occur


def test_a_file_without_stages_is_called_damaged(run_file, tmp_path):
    crafted = tmp_path / "nostages.h5"
    crafted.write_bytes(run_file.read_bytes())
    with h5py.File(crafted, "r+") as f:
        del f["stages"]
    result = fem("info", crafted)
    assert (result.exit_code, result.output.strip()) == (
        1, f"error: {crafted}: damaged file (no group /stages)")
    crafted.write_bytes(run_file.read_bytes())
    with h5py.File(crafted, "r+") as f:
        del f["model/nodes"]
    result = fem("info", crafted)
    assert result.exit_code == 1
    assert result.output.startswith(f"error: {crafted}: damaged file (")


def test_a_truncated_study_file_is_called_truncated(tmp_path):
    study = tmp_path / "st.h5"
    result = fem("study", "run", SPRING, "--vary", "steps=5,6", "--out", study, "-q", "-j", "1")
    assert result.exit_code == 0, result.output
    data = study.read_bytes()
    for cut_at in (4000, 20000, len(data) // 2):
        cut = tmp_path / f"st{cut_at}.h5"
        cut.write_bytes(data[:cut_at])
        result = fem("info", cut)
        assert result.exit_code == 1 and len(result.output.strip().splitlines()) == 1
        if cut_at < 8000:  # its root attributes lie beyond the cut
            assert result.output.startswith(f"error: {cut}: truncated file ({cut_at} bytes")
        else:
            assert result.output.strip() == (f"error: {cut}: truncated study file ({cut_at} "
                                             f"bytes of {len(data)}): cannot be read")


def test_a_study_file_without_its_summary_is_called_damaged(tmp_path):
    """Without ``/summary`` (or with one that is not a table of variants) a study file is
    damaged, not a study of "0 variants"."""
    study = tmp_path / "st.h5"
    result = fem("study", "run", SPRING, "--vary", "steps=5,6", "--out", study, "-q", "-j", "1")
    assert result.exit_code == 0, result.output
    data = study.read_bytes()
    crafted = tmp_path / "nosummary.h5"
    for replace in (None, [1, 2, 3]):
        crafted.write_bytes(data)
        with h5py.File(crafted, "r+") as f:
            del f["summary"]
            if replace is not None:
                f["summary"] = replace
        for command in (["info"], ["peaks"], ["study", "summary"]):
            result = fem(*command, crafted)
            assert result.exit_code == 1, result.output
            if replace is None:
                assert result.output.strip() == (f"error: {crafted}: damaged study file "
                                                 "(no /summary)")
            else:
                assert result.output.startswith(f"error: {crafted}: damaged study file (its "
                                                "/summary cannot be read: ")
                assert len(result.output.strip().splitlines()) == 1
