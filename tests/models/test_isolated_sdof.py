"""Gravity, then El Centro 180 x 2.15 on the Figure 4 assembly with velocity-dependent friction
and uy = 0.01 mm (`models/scripts/isolated_sdof.py`): the run completes at every step size, its
peak displacement has converged in dt, and it agrees with the paper's independent direct
integration (Fenz & Constantinou 2008, spec section 7: 163.6 mm).

The coarsest step runs the whole 40 s record; the finer ones its first 8 s (every peak checked
here falls at 6.1 s, and is the same to the last bit as over 40 s: measured at dt = 0.005 and
0.002 s), or the whole record with FEM_SLOW=1 (README)."""

import os
from pathlib import Path

import pytest

import fem.results
from fem.script import run_script

SCRIPT = Path(__file__).parents[2] / "models" / "scripts" / "isolated_sdof.py"
STEPS = (0.01, 0.005, 0.002, 0.001)
# regression bounds on the relative error against 163.6 mm, 2-3x what each dt achieves
# (0.19 %, 0.31 %, 0.34 %, 0.34 %), beside the paper's 3 %
REGRESSION = {0.01: 0.005, 0.005: 0.008, 0.002: 0.008, 0.001: 0.008}
RECORD, WINDOW = 40.0, 8.0  # s


def duration(dt):
    return RECORD if dt == max(STEPS) or os.environ.get("FEM_SLOW") else WINDOW


@pytest.fixture(scope="module")
def peaks(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sdof")
    out = {}
    for dt in STEPS:
        result = run_script(SCRIPT, folder / f"dt{dt}.h5", {"dt": dt, "duration": duration(dt)})
        assert result.status == "complete", result.message
        assert result.rows == round(duration(dt) / dt)
        with fem.results.open(result.path) as res:
            out[dt] = {name: p.value for name, p in res.peaks().items()}
    return out


@pytest.mark.parametrize("dt", STEPS)
def test_completes_and_matches_the_direct_integration(peaks, dt):
    peak = abs(peaks[dt]["isolator_displacement_x"])
    assert peak == pytest.approx(163.6, rel=0.03)
    assert peak == pytest.approx(163.6, rel=REGRESSION[dt])


def test_peak_displacement_converged_in_dt(peaks):
    fine, finer = (abs(peaks[dt]["isolator_displacement_x"]) for dt in (0.002, 0.001))
    assert abs(fine - finer) / finer < 0.01
    assert abs(fine - finer) / finer < 3e-5  # regression: achieved 9.5e-6


@pytest.mark.parametrize("name,direct", [("roof_acceleration_x", -0.644), ("drift_x", 6.40)])
def test_acceleration_and_drift_match_the_direct_integration(peaks, name, direct):
    """The paper reports SAP2000 and its direct integration within 5 % of each other."""
    assert peaks[0.001][name] == pytest.approx(direct, rel=0.05)
