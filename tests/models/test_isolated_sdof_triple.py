"""The building along X (one bearing and its quarter, `models/scripts/isolated_sdof.py`) on the
native `triple_fp` element against the Figure 4 series assembly: El Centro 180 x 2.15 up to
7 s (the peaks come at 6.1 s), velocity-dependent friction, dt = 0.005 s; and the native
element's peaks as dt shrinks."""

from pathlib import Path

import pytest

import fem.results
from fem.script import run_script

SCRIPT = Path(__file__).parents[2] / "models" / "scripts" / "isolated_sdof.py"
NAMES = ("isolator_displacement_x", "roof_acceleration_x", "drift_x", "fp2_displacement_x",
         "fp3_displacement_x")


def run_peaks(folder, bearing, dt=0.005):
    result = run_script(SCRIPT, folder / f"{bearing}_{dt}.h5", {"duration": 7.0, "dt": dt,
                                                                 "bearing": bearing})
    assert result.status == "complete", result.message
    with fem.results.open(result.path) as res:
        return {name: p.value for name, p in res.peaks().items()}


@pytest.fixture(scope="module")
def peaks(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sdof_triple")
    return {bearing: run_peaks(folder, bearing) for bearing in ("series", "triple")}


@pytest.mark.parametrize("name", NAMES)
def test_native_element_matches_the_series_model(peaks, name):
    """Within 2 % (isolator 0.85 %, roof acceleration and drift 1.7 % here)."""
    assert peaks["triple"][name] == pytest.approx(peaks["series"][name], rel=0.02)


def test_native_element_converges_as_dt_shrinks(peaks, tmp_path):
    """The surfaces' own sliding speeds (increments over dt) make the peaks settle: isolator
    165.495, 165.574, 165.569 mm and roof -0.6617, -0.6713, -0.6728 g at dt = 5, 2.5, 1 ms.
    (With speeds tied to the bearing's velocity they did not: 162.72, 166.87, 167.39 mm and
    -0.645, -1.111, -1.443 g.) Regression bounds about twice what is achieved."""
    fine = {dt: run_peaks(tmp_path, "triple", dt) for dt in (0.0025, 0.001)}
    iso, roof = "isolator_displacement_x", "roof_acceleration_x"
    assert peaks["triple"][iso] == pytest.approx(fine[0.001][iso], rel=1e-3)  # 4.5e-4
    assert fine[0.0025][iso] == pytest.approx(fine[0.001][iso], rel=1e-4)  # 3e-5
    assert fine[0.0025][roof] == pytest.approx(fine[0.001][roof], rel=5e-3)  # 2.2e-3


def test_surfaces_reach_the_outer_restrainers(peaks):
    """The slide plates reach the restrainers of surfaces 1 and 4 (d = 64 mm), as the series
    model's elements 2 and 3 reach their gaps (dbar = 56.2 mm)."""
    for i in (1, 4):
        assert abs(peaks["triple"][f"surface{i}_displacement_x"]) > 64.0
    assert abs(peaks["series"]["fp2_displacement_x"]) > 56.2
