"""bench/opensees_building.py's building (the paper's, on four TripleFrictionPendulum
elements) run by its own functions under real OpenSees and under fem.opensees (the module
passed in place of openseespy's: the import swapped, nothing else).

Constant friction at the fast values (both programs run it to the end): the peaks of the first
8 s of El Centro x 2.15 (the 40 s run's peaks are all reached by then; the full run is the
`slow` test and bench/run.py). Claim (the issue's): within 0.5 % of OpenSees's; measured 0.028 %
(isolation displacement, 163.137 / 163.183 mm), 0.089 % (roof acceleration), 0.092 % (drift),
asserted with a regression bound of 0.15 %. The programs' HHT differ for nonlinear elements
(OpenSees evaluates the forces at the interpolated state, fem averages the forces;
docs/opensees.md), which is most of the difference, with the elements' own."""

from __future__ import annotations

import os

import pytest

import fem.opensees
from bench import opensees_building as building

CLAIM, BOUND = 0.005, 0.0015
slow = pytest.mark.skipif(not os.environ.get("FEM_SLOW"), reason="slow: set FEM_SLOW=1")

def _run(ops, friction: str, duration: float):
    building.build(ops, friction)
    building.apply_gravity(ops)
    return building.earthquake(ops, 0.005, duration)

@pytest.mark.parametrize("duration", [8.0, pytest.param(40.0, marks=slow)])
def test_constant_friction_peaks_against_opensees(openseespy, duration):
    steps, stepper, ours = _run(fem.opensees, "fast", duration)
    _, theirs_stepper, theirs = _run(openseespy, "fast", duration)
    assert stepper.failed == 0 and theirs_stepper.failed == 0
    for name, value in ours.items():
        error = abs(value / theirs[name] - 1)
        assert error <= CLAIM, (name, value, theirs[name])
        assert error <= BOUND, (name, value, theirs[name])
    assert ours["isolator_displacement_x"] == pytest.approx(163.137, abs=2e-3)

def test_velocity_dependent_friction_runs_under_fem():
    """The native element under fem.opensees passes t = 1.1 s, where OpenSees's element fails
    with every fallback and dt / 8 (the next test; the bench's record, README), with plain
    Newton and no failed step."""
    steps, stepper, peaks = _run(fem.opensees, "velocity", 1.5)
    assert steps == 300 and stepper.failed == 0
    assert not any(stepper.used.values())


@slow  # OpenSees takes minutes through its fallbacks before it gives up
def test_velocity_dependent_friction_fails_in_opensees(openseespy):
    # measured: "no convergence at t = 1.1050 s with every fallback and dt / 8" (README)
    with pytest.raises(building.NotConverged, match=r"t = 1\.10\d* s"):
        _run(openseespy, "velocity", 1.5)
