"""Closed-form oracle: Table 1 loading curve and the play-operator series model (spec section 2)."""

import numpy as np
import pytest
from fem.models.bearings import (
    NotAdaptiveWarning,
    SurfaceFriction,
    TripleFPBearing,
    paper_bearing,
    series_parameters,
)
from fem.models.oracle import (
    LoadingCurve,
    OracleError,
    loop_energy,
    series_response,
    steady_cycle,
)
from hypothesis import given, settings
from hypothesis import strategies as st

W = 50.0
CURVE = LoadingCurve.from_bearing(paper_bearing(W=W))
MODEL = series_parameters(paper_bearing(W=W))
AMPLITUDES = (1.2, 25.0, 75.0, 115.0, 140.0)
SPEC_ENERGY_OVER_W = (0.0523, 2.077, 9.346, 15.22, 19.09)  # mm, spec section 2


def general_bearing():
    """Reff1 != Reff4, Reff2 != Reff3, unequal d: Table 1's formulas in their general form."""
    friction = tuple(SurfaceFriction.single(m) for m in (0.03, 0.01, 0.01, 0.07))
    with pytest.warns(NotAdaptiveWarning, match=r"\(a\)"):
        return TripleFPBearing((480, 50, 56, 400), friction, (70, 18, 20, 60), 40)


def dissipation(model, u_elements):
    """Sum over elements of mubar_i W times the distance slid (elements are monotone per step)."""
    f = np.array([e.mu_slow * model.W for e in model.elements])
    return float(np.sum(f * np.abs(np.diff(u_elements, axis=0)).sum(axis=0)))


def test_transitions_match_the_spec_derived_values():
    """Spec section 2: u* = 1.06, u** = 20.58, u_dr1 = 113.78, u_dr4 = 133.30, end at 166.0."""
    c = CURVE
    assert (c.u_star, c.u_star2, c.u_dr1, c.u_dr4) == pytest.approx(
        (1.06, 20.58, 113.78, 133.30), abs=0.005)
    assert c.u_end == pytest.approx(166.0, abs=0.05)
    assert c.u_end == pytest.approx(sum(paper_bearing().d), rel=1e-12)
    assert (c.F_dr1 / W, c.F_dr4 / W) == pytest.approx((0.16713, 0.20713), abs=5e-6)
    assert c.F_end / W == pytest.approx(0.5156, abs=5e-5)


@pytest.mark.parametrize("make", [lambda: CURVE, lambda: LoadingCurve.from_bearing(
    general_bearing())], ids=["paper", "general"])
def test_closed_form_is_continuous_at_every_transition(make):
    c = make()
    u_bp, F_bp = c.breakpoints
    for regime in range(1, 5):
        u_k = u_bp[regime]
        left, right = c.regime_force(regime, u_k), c.regime_force(regime + 1, u_k)
        assert left == pytest.approx(F_bp[regime], rel=1e-9)
        assert right == pytest.approx(F_bp[regime], rel=1e-9)
        limits = c.force(u_k * np.array([1 - 1e-12, 1 + 1e-12]))
        assert limits == pytest.approx([F_bp[regime]] * 2, rel=1e-9)
    assert c.regime_force(5, u_bp[5]) == pytest.approx(F_bp[5], rel=1e-9)


def test_peak_force_on_the_loading_curve():
    peaks = CURVE.force(np.array(AMPLITUDES)) / W
    assert peaks == pytest.approx([0.02029, 0.06508, 0.12255, 0.16963, 0.27033], abs=5e-5)
    assert CURVE.force(-25.0) == pytest.approx(-CURVE.force(25.0), rel=1e-15)


def test_loading_curve_is_rigid_beyond_regime_v():
    with pytest.raises(OracleError, match="beyond the end of regime V.*166"):
        CURVE.force([10.0, 166.5])
    with pytest.raises(OracleError, match="rigid"):
        CURVE.displacement(0.52 * W)


def test_displacement_inverts_force():
    u = np.linspace(-165.0, 165.0, 331)
    assert CURVE.displacement(CURVE.force(u)) == pytest.approx(u, abs=1e-9)
    assert CURVE.displacement(0.009 * W) == 0.0  # below mu2 W nothing moves


@pytest.mark.parametrize("friction", ["slow", "fast"])
def test_series_model_loading_equals_table_1(friction):
    """Independent cross-check: Table 1 from the real bearing, play operators from Table 2."""
    b = paper_bearing("velocity", W=W)
    curve = LoadingCurve.from_bearing(b, friction)
    u = np.linspace(0.0, 165.0, 3301)
    response = series_response(series_parameters(b), u, friction)
    assert np.max(np.abs(response.F - curve.force(u))) / W < 1e-12


def test_series_model_loading_equals_table_1_for_a_general_bearing():
    """Exact to the end of regime V even with Reff1 != Reff4 and Reff2 != Reff3."""
    b = general_bearing()
    curve = LoadingCurve.from_bearing(b)
    u = np.linspace(0.0, curve.u_end, 2001)
    assert np.max(np.abs(series_response(series_parameters(b), u).F - curve.force(u))) < 1e-12


@pytest.mark.parametrize("amplitude", [25.0, 75.0])
def test_loops_obey_masing_rule_in_regimes_i_to_iii(amplitude):
    """u = u_r - 2 g((F_r - F)/2) after the reversals at +A and -A (spec section 2)."""
    loop = steady_cycle(MODEL, amplitude, 801)
    half = len(loop.u) // 2
    down, up = slice(0, half + 1), slice(half, None)
    F_top, F_bottom = loop.F[0], loop.F[half]
    u_down = amplitude - 2 * CURVE.displacement((F_top - loop.F[down]) / 2)
    u_up = -amplitude + 2 * CURVE.displacement((loop.F[up] - F_bottom) / 2)
    assert np.max(np.abs(u_down - loop.u[down])) < 1e-9
    assert np.max(np.abs(u_up - loop.u[up])) < 1e-9


def test_masing_rule_fails_once_restrainers_are_engaged():
    """At 140 mm the slide plates stay on restrainers 1 and 4 until the force has dropped by
    2 mu1 W and 2 mu4 W below Fdr1 and Fdr4; Masing's rule would release them much earlier."""
    amplitude = 140.0
    loop = steady_cycle(MODEL, amplitude, 801)
    down = slice(0, len(loop.u) // 2 + 1)
    u_masing = amplitude - 2 * CURVE.displacement((loop.F[0] - loop.F[down]) / 2)
    assert np.max(np.abs(u_masing - loop.u[down])) > 50.0  # 63.6 mm
    released = {round(F / W, 9) for F in loop.path_F}
    assert round(CURVE.F_dr1 / W - 2 * 0.02, 9) in released
    assert round(CURVE.F_dr4 / W - 2 * 0.06, 9) in released


def test_reversal_drops_the_force_by_twice_the_lowest_friction_before_anything_moves():
    loop = steady_cycle(MODEL, 25.0, 11)
    assert loop.path_u[1] == pytest.approx(25.0, abs=1e-12)
    assert loop.path_F[0] - loop.path_F[1] == pytest.approx(2 * 0.01 * W, rel=1e-12)


@pytest.mark.parametrize(("amplitude", "spec_energy"),
                         tuple(zip(AMPLITUDES, SPEC_ENERGY_OVER_W, strict=True)))
def test_energy_per_cycle(amplitude, spec_energy):
    loop = steady_cycle(MODEL, amplitude, 401)
    energy = loop_energy(loop.path_u, loop.path_F)
    assert energy / W == pytest.approx(spec_energy, rel=5e-3)
    assert energy == pytest.approx(dissipation(MODEL, loop.u_elements), rel=1e-12)
    sampled = loop_energy(loop.u, loop.F)  # trapezoid on samples misses the vertical segments
    assert energy * (1 - 1e-2) < sampled < energy


def test_steady_cycle_closes():
    loop = steady_cycle(MODEL, 115.0, 200)
    assert len(loop.u) == 201 and loop.u[100] == -115.0
    assert loop.F[-1] == pytest.approx(loop.F[0], abs=1e-12)
    assert loop.u_elements[-1] == pytest.approx(loop.u_elements[0], abs=1e-12)


def test_rigid_beyond_total_capacity():
    with pytest.raises(OracleError, match=r"u_history\[2\] = -166.5 mm exceeds.*capacity 166"):
        series_response(MODEL, [10.0, 100.0, -166.5])
    at_capacity = series_response(MODEL, [166.0])
    assert at_capacity.F[0] == pytest.approx(CURVE.F_end, rel=1e-12)
    unlimited = series_parameters(paper_bearing(W=W), inner_capacity="unlimited")
    beyond = series_response(unlimited, [170.0])
    assert beyond.F[0] == pytest.approx(CURVE.F_dr4 + W * (170.0 - CURVE.u_dr4) / 106, rel=1e-12)


def test_two_and_three_element_models_agree():
    b = TripleFPBearing((435, 53, 53, 435), tuple(SurfaceFriction.single(m) for m in
                        (0.04, 0.01, 0.01, 0.04)), (64, 19, 19, 64), W)
    history = [30.0, -12.0, 150.0, 149.0, -160.0, 20.0, 165.0]
    two = series_response(series_parameters(b), history)
    three = series_response(series_parameters(b, combine_outer=False), history)
    assert two.F == pytest.approx(three.F, abs=1e-12)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-0.999, 0.999), min_size=1, max_size=12),
       st.sampled_from(["limited", "unlimited"]))
def test_play_operator_properties(fractions, inner_capacity):
    model = series_parameters(paper_bearing(W=W), inner_capacity=inner_capacity)
    history = 166.0 * np.array(fractions)
    passes = series_response(model, np.tile(history, 3))
    n = len(history)
    k = np.array([W / e.R for e in model.elements])
    f = np.array([e.mu_slow * W for e in model.elements])
    d = np.array([e.d for e in model.elements])
    u_el, F = passes.u_elements, passes.F

    assert np.all(np.abs(u_el) <= d + 1e-12)
    assert u_el.sum(axis=1) == pytest.approx(passes.u, abs=1e-9)
    # Replaying each element's play operator (spec section 2) under the common force.
    previous = np.vstack([np.zeros(len(k)), u_el[:-1]])
    rising = np.minimum(d, np.maximum(previous, (F[:, None] - f) / k))
    falling = np.maximum(-d, np.minimum(previous, (F[:, None] + f) / k))
    dF = np.diff(np.r_[0.0, F])[:, None]
    assert u_el == pytest.approx(np.where(dF >= 0, rising, falling), abs=1e-9)

    # Periodic from the second pass on, so the third pass is a closed path.
    assert u_el[-1] == pytest.approx(u_el[2 * n - 1], abs=1e-9)
    assert F[-1] == pytest.approx(F[2 * n - 1], abs=1e-9)
    two_passes = series_response(model, np.tile(history, 2))
    closed = loop_energy(passes.path_u, passes.path_F) - loop_energy(
        two_passes.path_u, two_passes.path_F)
    assert closed >= -1e-9
    assert closed == pytest.approx(dissipation(model, u_el[2 * n - 1:]), abs=1e-7)
