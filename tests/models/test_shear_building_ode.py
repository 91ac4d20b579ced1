"""The finite-element building (`shear_building.py`) against the independent ODE integration
(`shear_building_ode.py`, scipy LSODA, no finite-element code): the issue asks for peaks within
3 %. Default suite: the first 6.5 s of El Centro (every peak of the full record falls at
6.1 s). The full 40 s runs are marked `slow` and run only with FEM_SLOW=1 (README). The runs
are made once per session (tests/conftest.py): the demo test and test_shear_building.py check
the same ones."""

import os

import numpy as np
import pytest

import fem.results

slow = pytest.mark.skipif(not os.environ.get("FEM_SLOW"), reason="slow: set FEM_SLOW=1")


WINDOW = 6.5  # s


def peaks(runs, script, **params):
    with fem.results.open(runs(script, **params)) as res:
        return {n: p.value for n, p in res.peaks().items()}


# name: (the 3 %, a regression bound at about 2-3x what is achieved at dt = 0.005 s)
ALONG_X = {"isolator_displacement_x": 0.001, "roof_acceleration_x": 0.02, "drift_x": 0.025,
           "fp2_displacement_x": 0.002, "fp3_displacement_x": 0.002,
           "base_shear_ratio": 0.005}
RESULTANTS = {"isolator_displacement": 0.01, "roof_acceleration": 0.02, "drift": 0.025,
              "fp2_displacement": 0.005, "fp3_displacement": 0.005, "base_shear_ratio": 0.01}


def check(fe, ode, bounds):
    for name, bound in bounds.items():
        assert abs(fe[name]) == pytest.approx(abs(ode[name]), rel=0.03), name
        assert abs(fe[name]) == pytest.approx(abs(ode[name]), rel=bound), name


def test_fe_and_ode_agree_along_x(script_runs):
    fe = peaks(script_runs, "shear_building.py", duration=WINDOW)
    ode = peaks(script_runs, "shear_building_ode.py", duration=WINDOW)
    check(fe, ode, ALONG_X)
    assert abs(ode["isolator_displacement_x"]) == pytest.approx(163.6, rel=0.03)


def test_fe_and_ode_agree_in_two_directions_with_a_circular_restrainer(script_runs):
    fe = peaks(script_runs, "shear_building.py", direction="xy", gaps="circle",
               duration=WINDOW)
    ode = peaks(script_runs, "shear_building_ode.py", direction="xy", gaps="circle",
                duration=WINDOW)
    check(fe, ode, RESULTANTS)


def test_ode_tolerances_are_converged(script_runs):
    """Ten-fold tighter tolerances move no peak by more than 0.5 % (achieved: 1e-5)."""
    loose = peaks(script_runs, "shear_building_ode.py", duration=WINDOW)
    tight = peaks(script_runs, "shear_building_ode.py", duration=WINDOW, rtol=1e-7,
                  atol=1e-8)
    for name in ALONG_X:
        assert loose[name] == pytest.approx(tight[name], rel=0.005), name
        assert loose[name] == pytest.approx(tight[name], rel=1e-4), name


@slow
@pytest.mark.slow
@pytest.mark.parametrize("direction,gaps,bounds", [("x", 2, ALONG_X),
                                                   ("xy", "circle", RESULTANTS),
                                                   ("xy", 8, RESULTANTS)])
def test_full_record(script_runs, direction, gaps, bounds):
    fe = peaks(script_runs, "shear_building.py", direction=direction, gaps=gaps)
    ode = peaks(script_runs, "shear_building_ode.py", direction=direction, gaps=gaps)
    check(fe, ode, {n: max(b, 0.03) if direction == "xy" else b for n, b in bounds.items()})
    if direction == "x":
        for name, value, tol in (("isolator_displacement_x", 163.6, 0.03),
                                 ("roof_acceleration_x", -0.644, 0.06), ("drift_x", 6.40, 0.06)):
            assert fe[name] == pytest.approx(value, rel=tol)
    assert np.isfinite(list(ode.values())).all()
