"""The example input script models/scripts/portal_pushover.py, with its defaults (2010 steps),
against the slope-deflection solution of a fixed-base portal with axially rigid members:

  kc = E Ic / h, kb = E Ib / L
  sway            Delta = P h^2 (4 kc + 6 kb) / (4 kc (6 kc + 36 kb))
  joint rotation  theta = 6 kc (Delta / h) / (4 kc + 6 kb)   (both joints, clockwise)
  base moments    M = 2 kc (3 Delta / h - theta)
  column axial    N = W / 2 -+ 12 kb theta / L  (the beam's shear; windward column unloads)

The script's members have A = 1e6 mm^2, so axial shortening changes these by ~1e-4.
"""

from pathlib import Path

import numpy as np
import pytest

import fem.results
from fem.script import load_script, run_script

SCRIPT = Path(__file__).resolve().parents[2] / "models" / "scripts" / "portal_pushover.py"


@pytest.fixture(scope="module")
def res(tmp_path_factory):
    result = run_script(SCRIPT, tmp_path_factory.mktemp("portal") / "portal.h5")
    assert (result.status, result.rows) == ("complete", 2010)
    with fem.results.open(result.path) as r:
        yield r


def closed_form():
    p = load_script(SCRIPT)
    prm, module = p.parameters, p.module
    E, Ic, Ib = module.E, module.COLUMN["Iz"], module.BEAM["Iz"]
    h, L, P, W = prm["height"], prm["span"], prm["lateral_load"], prm["weight"]
    kc, kb = E * Ic / h, E * Ib / L
    sway = P * h**2 * (4 * kc + 6 * kb) / (4 * kc * (6 * kc + 36 * kb))
    theta = 6 * kc * (sway / h) / (4 * kc + 6 * kb)
    return dict(P=P, W=W, sway=sway, theta=theta, moment=2 * kc * (3 * sway / h - theta),
                dN=12 * kb * theta / L)


def test_stages_and_steps(res):
    gravity, push = res.stages
    assert (gravity.name, gravity.rows, push.name, push.first_row, push.rows) == (
        "gravity", 10, "pushover", 10, 2000)
    np.testing.assert_allclose(res.time, np.r_[np.arange(1, 11) / 10, 1 + np.arange(1, 2001)
                                               / 2000], atol=1e-12)
    assert res.recorder("frame").rows == 1 + 200  # every 10th step of each stage


def test_pushover_against_slope_deflection(res):
    c = closed_form()
    t = res.time
    load = np.clip(t - 1.0, 0.0, 1.0)  # lateral load factor
    np.testing.assert_allclose(res.response("roof_drift").values, c["sway"] * load,
                               rtol=1e-4, atol=1e-12)
    np.testing.assert_allclose(res.response("base_shear").values, c["P"] * load,
                               rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(res.response("base_shear_ratio").values, c["P"] * load / c["W"],
                               rtol=1e-9, atol=1e-12)
    for node in (3, 4):
        np.testing.assert_allclose(res.node(node, "displacement", "rz").values[-1],
                                   -c["theta"], rtol=5e-4)
    for node in (1, 2):
        assert abs(res.node(node, "reaction", "rz").values[-1]) == pytest.approx(
            c["moment"], rel=5e-4)
    axial = res.response("left_column_axial")
    assert axial.values[9] == pytest.approx(c["W"] / 2, rel=1e-9)  # after gravity, t = 1
    assert axial.values[-1] == pytest.approx(c["W"] / 2 - c["dN"], rel=1e-5)
    assert res.element(2, "local_force", "N_i").values[-1] == pytest.approx(
        c["W"] / 2 + c["dN"], rel=1e-5)


def test_peaks(res):
    c = closed_form()
    peaks = res.peaks()
    assert peaks["roof_drift"].value == pytest.approx(c["sway"], rel=1e-4)
    assert peaks["roof_drift"].time == pytest.approx(2.0, abs=1e-9)
    assert peaks["left_column_axial"].time == pytest.approx(1.0, abs=1e-9)
