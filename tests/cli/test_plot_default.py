"""`fem plot FILE` with no options (issue 24, item 14): the main responses only (no round-off
components, no resultant that repeats its one component, at most six panels, the rest named
on stderr), the time axis with its units, the script's title."""

from pathlib import Path

import pytest
from click.testing import CliRunner

import fem.results
from fem import plotting
from fem.cli import main
from fem.results.reader import Peak
from fem.script import run_script

SDOF = Path(__file__).parents[2] / "models" / "scripts" / "isolated_sdof.py"


def test_main_responses_leave_out_round_off_and_repeated_resultants():
    peaks = {"d_x": Peak(150.0, 6.0, "mm"), "d_y": Peak(1e-12, 3.0, "mm"),
             "d": Peak(150.0, 6.0, "mm"), "a_x": Peak(0.4, 3.0, "g"), "a_y": Peak(0.3, 2.0, "g"),
             "a": Peak(0.45, 3.0, "g"), "none": Peak(None, None, "kN"), "zero": Peak(0.0, 0.0,
                                                                                  "kN")}
    assert plotting.main_responses(peaks) == (["d_x", "a_x", "a_y", "a"], [])
    assert plotting.main_responses(peaks, limit=2) == (["d_x", "a_x"], ["a_y", "a"])


@pytest.fixture(scope="module")
def sdof(tmp_path_factory):
    out = tmp_path_factory.mktemp("plot") / "sdof.h5"
    assert run_script(SDOF, out, {"duration": 1.0}).status == "complete"
    return out


def test_plot_without_options_draws_the_main_responses(sdof, monkeypatch):
    drawn = {}
    real = plotting.figure

    def figure(histories, loops, trajectories, title=None, time_units=""):
        drawn.update(labels=[h.label for h in histories], title=title, units=time_units)
        fig = real(histories, loops, trajectories, title=title, time_units=time_units)
        drawn["xlabel"] = fig.axes[0].get_xlabel()
        return fig

    monkeypatch.setattr(plotting, "figure", figure)
    result = CliRunner().invoke(main, ["plot", str(sdof)])
    assert result.exit_code == 0, result.output
    with fem.results.open(sdof) as res:
        every = list(res.responses)
        title = res.attrs["title"]
    assert len(every) == 12  # what the old default drew, one panel each
    assert drawn["labels"] == ["isolator_displacement_x", "isolator_force_ratio_x",
                               "roof_acceleration_x", "drift_x", "fp2_displacement_x",
                               "fp3_displacement_x"]
    assert not any(name.endswith("_y") for name in drawn["labels"])
    assert drawn["title"] == title and title.startswith("One triple FP bearing")
    assert drawn["xlabel"] == "time [s]"
    note = [line for line in result.output.splitlines() if line.startswith("note:")]
    assert len(note) == 1 and "plotted 6 of the 12 responses; not plotted: energy_input" \
        in note[0]
