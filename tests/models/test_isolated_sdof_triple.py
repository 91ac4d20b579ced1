"""The building along X (one bearing and its quarter, `models/scripts/isolated_sdof.py`) on the
native `triple_fp` element against the Figure 4 series assembly: El Centro 180 x 2.15 up to
7 s (the peaks come at 6.1 s), velocity-dependent friction, dt = 0.005 s."""

from pathlib import Path

import pytest

import fem.results
from fem.script import run_script

SCRIPT = Path(__file__).parents[2] / "models" / "scripts" / "isolated_sdof.py"
NAMES = ("isolator_displacement_x", "roof_acceleration_x", "drift_x", "fp2_displacement_x",
         "fp3_displacement_x")


@pytest.fixture(scope="module")
def peaks(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sdof_triple")
    out = {}
    for bearing in ("series", "triple"):
        result = run_script(SCRIPT, folder / f"{bearing}.h5", {"duration": 7.0,
                                                                "bearing": bearing})
        assert result.status == "complete", result.message
        with fem.results.open(result.path) as res:
            out[bearing] = {name: p.value for name, p in res.peaks().items()}
    return out


@pytest.mark.parametrize("name", NAMES)
def test_native_element_matches_the_series_model(peaks, name):
    """Within 2 % (0.9 % achieved on the full 40 s record)."""
    assert peaks["triple"][name] == pytest.approx(peaks["series"][name], rel=0.02)


def test_surfaces_reach_the_outer_restrainers(peaks):
    """The slide plates reach the restrainers of surfaces 1 and 4 (d = 64 mm), as the series
    model's elements 2 and 3 reach their gaps (dbar = 56.2 mm)."""
    for i in (1, 4):
        assert abs(peaks["triple"][f"surface{i}_displacement_x"]) > 64.0
    assert abs(peaks["series"]["fp2_displacement_x"]) > 56.2
