"""The native `triple_fp` element in the paper's displacement-controlled test (Figure 5,
`bearing=triple`), against the closed-form oracle, measured as the series model is in
`test_cyclic_test` (same helpers, same tolerances)."""

from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import fem.results
from fem.cli import main
from tests.models.test_cyclic_test import (
    CURVE,
    PEAKS,
    branch_line,
    cycle_energy,
    loop_error,
)

SCRIPT = str(Path(__file__).parents[2] / "models" / "scripts" / "cyclic_test.py")
STEPS = {25.0: 800}  # steps per cycle (period 10 s); 400 unless given here


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cyclic_triple")
    out = {}
    cli = CliRunner()
    for amplitude in PEAKS:
        path = folder / f"a{amplitude:g}.h5"
        result = cli.invoke(main, ["run", SCRIPT, "--set", "bearing=triple", "--set",
                                   f"amplitude={amplitude}", "--set",
                                   f"steps_per_cycle={STEPS.get(amplitude, 400)}", "--out",
                                   str(path)])
        assert result.exit_code == 0, result.output
        with fem.results.open(path) as res:
            u = res.response("bearing_displacement").values
            f = res.response("bearing_force_ratio").values
            t = res.response("bearing_force_ratio").time
            surfaces = np.stack([res.element(1, "surface_displacement", f"u{i}y").values
                                 for i in range(1, 5)], axis=1)
            regime = res.element(1, "regime", "regime").values
        out[amplitude] = dict(u=u, f=f, t=t, surfaces=surfaces, regime=regime)
    return out


@pytest.mark.parametrize("amplitude", list(PEAKS))
def test_peak_force_ratio(runs, amplitude):
    """The spec's loading-curve peak F/W within 1 %."""
    peak = np.max(np.abs(runs[amplitude]["f"]))
    assert peak == pytest.approx(PEAKS[amplitude], rel=0.01)


@pytest.mark.parametrize("amplitude", list(PEAKS))
def test_loop_follows_the_closed_form(runs, amplitude):
    """The play-operator oracle for the same history (bounds as for the series model)."""
    error = loop_error(runs[amplitude])
    assert error < (0.03 if amplitude == 1.2 else 0.01) * PEAKS[amplitude]


@pytest.mark.parametrize("amplitude", [25.0, 75.0, 115.0, 140.0])
def test_energy_per_cycle(runs, amplitude):
    """The steady cycle +A -> -A -> +A dissipates the oracle's energy within 2 %."""
    fe, reference = cycle_energy(runs[amplitude])
    assert fe == pytest.approx(reference, rel=0.02)


def test_stiffness_changes_at_the_closed_form_displacements(runs):
    """u*, u**, u_dr1, u_dr4 within 0.5 mm, fitted as in `test_cyclic_test`."""
    ff = np.array(CURVE.Ff) / CURVE.W
    start = float(CURVE.force(1e-9)) / CURVE.W
    levels = [start, ff[0], ff[3], CURVE.F_dr1 / CURVE.W, CURVE.F_dr4 / CURVE.W, 0.27]
    expected = [CURVE.u_star, CURVE.u_star2, CURVE.u_dr1, CURVE.u_dr4]
    for i, u_exact in enumerate(expected):
        r = runs[25.0] if i == 0 else runs[140.0]
        first = r["t"] <= 2.5
        u, f = r["u"][first], r["f"][first]
        m1 = 0.1 * (levels[i + 1] - levels[i])
        m2 = 0.1 * (levels[i + 2] - levels[i + 1])
        a1, b1 = branch_line(u, f, levels[i] + m1, levels[i + 1] - m1)
        a2, b2 = branch_line(u, f, levels[i + 1] + m2, levels[i + 2] - m2)
        assert (b2 - b1) / (a1 - a2) == pytest.approx(u_exact, abs=0.5), f"transition {i}"


def test_surfaces_add_up_and_pass_through_every_regime(runs):
    """The four surface displacements add up to the imposed one; the first loading passes
    through regimes I-III at 25 mm (fine steps near zero) and II-V at 140 mm, in order."""
    for amplitude, regimes in ((25.0, [1, 2, 3]), (140.0, [2, 3, 4, 5])):
        r = runs[amplitude]
        np.testing.assert_allclose(r["surfaces"].sum(axis=1), r["u"], atol=1e-9)
        seen = r["regime"][(r["t"] <= 2.5) & (r["regime"] > 0)]
        order = seen[np.r_[True, np.diff(seen) != 0]]
        assert order.tolist() == regimes, amplitude
