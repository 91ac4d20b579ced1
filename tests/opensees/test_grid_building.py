"""bench/opensees_grid.py's k x k x S grid building in OpenSees against fem's
(`fem.models.grid_building`), input by input (bench/grid_family.py's `check_inputs`), and the
peak isolation displacement of a short window of El Centro x 2.15 on the 2 x 2-bay,
one-storey grid. Claim (the issue's): peaks within 1 %; measured +0.52 % on the bench's 1 s
window (112.333 / 111.753 mm), +0.27 % on this test's 0.4 s (80 steps: 140.346 / 139.973 mm),
asserted with a regression bound of 0.4 %. The inputs agree to round-off (measured <= 3e-11:
the periods, from two eigensolvers)."""

from __future__ import annotations

import pytest

from bench import grid_family


def test_grid_building_inputs_are_the_same_problem(openseespy):
    out = grid_family.check_inputs(2, 1)
    assert out["mass"]["rel"] <= 1e-14
    assert out["gravity_reactions"]["rel"] <= 1e-12
    assert out["gravity_reactions"]["fem_total"] == pytest.approx(9 * 50.0, rel=1e-12)
    assert out["bearing"]["rel"] == 0.0
    assert out["bearing"]["mu_fem"] == [0.04, 0.02, 0.02, 0.13]
    assert out["frame_periods"]["rel"] <= 1e-9
    assert out["frame_periods"]["fem"][0] == pytest.approx(0.27263, rel=1e-4)


def test_grid_building_peak_against_opensees(openseespy):
    fem = grid_family.worker(2, 1, 0.4, "condensed")
    theirs = grid_family.opensees_worker(2, 1, 0.4)
    assert fem["steps"] == theirs["steps"] == 80 and theirs["failed"] == 0
    error = fem["peak"] / theirs["peak"] - 1
    assert abs(error) <= 0.01, (fem["peak"], theirs["peak"])
    assert abs(error) <= 0.004, (fem["peak"], theirs["peak"])
    assert fem["peak"] == pytest.approx(140.346, abs=2e-3)
