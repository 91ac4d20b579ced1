"""The Figure 4 assembly in the paper's displacement-controlled test (Figure 5), against the
closed-form oracle (`fem.models.oracle`, no finite elements) and the spec's numbers.

Each amplitude runs once through the command line (`fem run ... --set amplitude=A`, then
`fem peaks --json`, the issue's "done when"), and the recorded loop is compared with the exact
loop of the rate-independent series model for the same displacement history.
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from fem.models.bearings import paper_bearing, series_parameters
from fem.models.oracle import LoadingCurve, loop_energy, series_response

import fem.results
from fem.cli import main

SCRIPT = str(Path(__file__).parents[2] / "models" / "scripts" / "cyclic_test.py")
PEAKS = {1.2: 0.02029, 25.0: 0.06508, 75.0: 0.12255, 115.0: 0.16963, 140.0: 0.27033}
SERIES = series_parameters(paper_bearing("single"), inner_capacity="unlimited")
CURVE = LoadingCurve.from_bearing(paper_bearing("single"))
STEPS = {25.0: 800}  # steps per cycle (period 10 s); 400 unless given here
# regression bounds, 2-3x the relative errors achieved (in brackets) against the references,
# beside the claimed tolerances (1 %, 1 % / 3 %, 2 %); None where the claim is already as tight
PEAK_REGRESSION = {1.2: 1.5e-3, 25.0: 2e-4, 75.0: 2e-4, 115.0: 4e-4, 140.0: 4e-3}
#                 [6.2e-4,      6.7e-5,    6.0e-5,    1.6e-4,     1.7e-3]
LOOP_REGRESSION = {1.2: None, 25.0: 5e-3, 75.0: 1e-3, 115.0: 7e-4, 140.0: 3.5e-3}
#                 [1.7e-2,    2.1e-3,     4.0e-4,     2.7e-4,      1.4e-3]
ENERGY_REGRESSION = {25.0: 5e-3, 75.0: 1.5e-3, 115.0: 1e-3, 140.0: 3e-4}
#                   [2.0e-3,     5.8e-4,       4.4e-4,      1.1e-4]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cyclic")
    out = {}
    cli = CliRunner()
    for amplitude in PEAKS:
        path = folder / f"a{amplitude:g}.h5"
        steps = STEPS.get(amplitude, 400)
        result = cli.invoke(main, ["run", SCRIPT, "--set", f"amplitude={amplitude}", "--set",
                                   f"steps_per_cycle={steps}", "--out", str(path)])
        assert result.exit_code == 0, result.output
        peaks = cli.invoke(main, ["peaks", str(path), "--json"])
        assert peaks.exit_code == 0, peaks.output
        with fem.results.open(path) as res:
            u = res.response("bearing_displacement").values
            f = res.response("bearing_force_ratio").values
            t = res.response("bearing_force_ratio").time
            links = res.elements["fp_link"][0]
            gaps = res.elements["gap"][0]
            link_u = {tag: res.element(tag, "basic_deformation", "shear_y").values
                      for tag in links}
            gap_f = {tag: res.element(tag, "axial_force").values for tag in gaps}
        out[amplitude] = dict(json=json.loads(peaks.output), u=u, f=f, t=t, links=links,
                              link_u=link_u, gap_f=gap_f)
    return out


@pytest.mark.parametrize("amplitude", list(PEAKS))
def test_peak_force_ratio_from_the_command_line(runs, amplitude):
    """`fem peaks --json` gives the spec's loading-curve peak F/W within 1 % (the signed value
    of max |F/W|: at small amplitudes the steady loop's negative peak is a hair larger)."""
    peak = runs[amplitude]["json"]["bearing_force_ratio"]
    assert peak["units"] == "-"
    assert abs(peak["value"]) == pytest.approx(PEAKS[amplitude], rel=0.01)
    assert abs(peak["value"]) == pytest.approx(PEAKS[amplitude], rel=PEAK_REGRESSION[amplitude])
    assert runs[amplitude]["json"]["bearing_displacement"]["value"] == pytest.approx(amplitude)


def loop_error(r) -> float:
    """90th percentile of |F/W - oracle| over a run `r` (10 %: the samples at the reversals)."""
    exact = series_response(SERIES, r["u"]).F / SERIES.W
    return float(np.percentile(np.abs(r["f"] - exact), 90))


def cycle_energy(r, period: float = 10.0) -> tuple[float, float]:
    """Energy / W of the steady cycle +A -> -A -> +A (t = T/4 .. 5T/4) of run `r`, and the
    oracle's for the same displacements."""
    t = r["t"]
    cycle = (t >= period / 4 - 1e-9) & (t <= 5 * period / 4 + 1e-9)
    exact = series_response(SERIES, r["u"][cycle])
    return (loop_energy(r["u"][cycle], r["f"][cycle]),
            loop_energy(exact.path_u, exact.path_F / SERIES.W))


@pytest.mark.parametrize("amplitude", list(PEAKS))
def test_loop_follows_the_closed_form(runs, amplitude):
    """Same displacement history through the play-operator oracle: the loops agree but for the
    rounding of the corners by the links' elastic stiffness (Bouc-Wen uy = 0.01 mm each),
    which shows most at the reversals, where the rigid-plastic oracle drops vertically."""
    error = loop_error(runs[amplitude])
    # at 1.2 mm the links' elastic deformation (3 x ~0.01 mm) is 2.5 % of the amplitude
    assert error < (0.03 if amplitude == 1.2 else 0.01) * PEAKS[amplitude]
    if LOOP_REGRESSION[amplitude] is not None:
        assert error < LOOP_REGRESSION[amplitude] * PEAKS[amplitude]


@pytest.mark.parametrize("amplitude", [25.0, 75.0, 115.0, 140.0])
def test_energy_per_cycle(runs, amplitude):
    """The steady cycle +A -> -A -> +A (t = T/4 .. 5T/4) dissipates the oracle's energy."""
    fe, reference = cycle_energy(runs[amplitude])
    assert fe == pytest.approx(reference, rel=0.02)
    assert fe == pytest.approx(reference, rel=ENERGY_REGRESSION[amplitude])


def branch_line(u, f, f_low, f_high):
    """Least-squares line F = a u + b through loading samples with f_low < F < f_high."""
    sel = (f > f_low) & (f < f_high)
    assert sel.sum() >= 2, (f_low, f_high)
    return np.polyfit(u[sel], f[sel], 1)


def test_stiffness_changes_at_the_closed_form_displacements(runs):
    """u*, u**, u_dr1, u_dr4 within 0.5 mm: where the fitted branches of the first loading
    intersect. u* from the 25 mm test (finer steps near zero), the others from the 140 mm test."""
    ff = np.array(CURVE.Ff) / CURVE.W
    start = float(CURVE.force(1e-9)) / CURVE.W  # regime I starts at (Ff2 R2 + Ff3 R3)/(R2 + R3)
    levels = [start, ff[0], ff[3], CURVE.F_dr1 / CURVE.W, CURVE.F_dr4 / CURVE.W, 0.27]
    expected = [CURVE.u_star, CURVE.u_star2, CURVE.u_dr1, CURVE.u_dr4]
    for i, u_exact in enumerate(expected):
        r = runs[25.0] if i == 0 else runs[140.0]
        first = r["t"] <= 2.5  # loading 0 -> +A
        u, f = r["u"][first], r["f"][first]
        m1 = 0.1 * (levels[i + 1] - levels[i])  # keep clear of the rounded corners
        m2 = 0.1 * (levels[i + 2] - levels[i + 1])
        a1, b1 = branch_line(u, f, levels[i] + m1, levels[i + 1] - m1)
        a2, b2 = branch_line(u, f, levels[i + 1] + m2, levels[i + 2] - m2)
        u_fe = (b2 - b1) / (a1 - a2)
        assert u_fe == pytest.approx(u_exact, abs=0.5), f"transition {i}"


def test_gap_force_is_zero_until_the_link_reaches_its_capacity(runs):
    """G2 (G3) carries force only once the element-2 (element-3) link has moved dbar = 56.2 mm,
    and then it does carry it."""
    r = runs[140.0]
    dbar = SERIES.elements[1].d
    assert dbar == pytest.approx(56.2, abs=0.05)
    link_fp2, link_fp3 = r["links"][0], r["links"][2]  # bottom (surface 1), top (surface 4)
    gaps = list(r["gap_f"])
    for link, gap_tags in ((link_fp2, gaps[:2]), (link_fp3, gaps[2:])):
        travel = np.abs(r["link_u"][link])
        force = np.abs(sum(r["gap_f"][g] for g in gap_tags))
        assert np.all(force[travel < dbar - 1e-6] == 0.0)
        engaged = travel > dbar + 1e-3
        assert engaged.any() and np.all(force[engaged] > 0.0)
        # the link never goes much past its capacity: the gap stiffness holds it
        assert travel.max() < dbar + 0.3 * SERIES.W / 250.0 + 1e-3


def test_velocity_friction_lies_between_slow_and_fast(tmp_path):
    """With eq. 12 friction (the nodes between links get the test's rate), the peak force lies
    between the closed forms with all-slow and all-fast coefficients."""
    path = tmp_path / "v.h5"
    result = CliRunner().invoke(main, ["run", SCRIPT, "--set", "amplitude=75", "--set",
                                       "friction=velocity", "--set", "cycles=1", "--out",
                                       str(path)])
    assert result.exit_code == 0, result.output
    with fem.results.open(path) as res:
        peak = abs(res.peaks()["bearing_force_ratio"].value)
    velocity = paper_bearing("velocity")
    slow = LoadingCurve.from_bearing(velocity, "slow").force(75.0) / velocity.W
    fast = LoadingCurve.from_bearing(velocity, "fast").force(75.0) / velocity.W
    assert slow < peak < fast
    assert not math.isclose(peak, slow, rel_tol=0.05)
