"""Triple FP bearing description and its series-model parameters (spec sections 1, 3, 4)."""

import math
import warnings

import numpy as np
import pytest
from fem.models.bearings import (
    BearingError,
    ImplausibleGeometryWarning,
    NotAdaptiveWarning,
    SurfaceFriction,
    TripleFPBearing,
    paper_bearing,
    series_parameters,
)


def bearing(mu=(0.02, 0.01, 0.01, 0.06), d=(64, 19, 19, 64), R_eff=(435, 53, 53, 435), W=50):
    return TripleFPBearing(R_eff, tuple(SurfaceFriction.single(m) for m in mu), d, W)


def test_constant_friction_variants_take_the_slow_or_the_fast_values():
    """friction="single": the slow values of spec section 4 as constants; "fast": the fast."""
    velocity = paper_bearing("velocity").friction
    for kind, level in (("single", "mu_slow"), ("fast", "mu_fast")):
        constant = paper_bearing(kind).friction
        assert all(f.is_single_valued for f in constant)
        assert [f.mu_slow for f in constant] == [getattr(f, level) for f in velocity]
    with pytest.raises(BearingError, match="'single', 'fast' or 'velocity'"):
        paper_bearing("slow")


def test_paper_series_parameters_reproduce_table_3():
    """Spec section 4: Rbar 106/382/382 mm, dbar2 = dbar3 = 56.2 mm, abar 0.05/0.114/0.114."""
    el1, el2, el3 = series_parameters(paper_bearing("velocity")).elements
    assert [el1.surfaces, el2.surfaces, el3.surfaces] == [(2, 3), (1,), (4,)]
    assert [el1.R, el2.R, el3.R] == pytest.approx([106.0, 382.0, 382.0], abs=1e-12)
    assert [el2.d, el3.d] == pytest.approx([56.2, 56.2], abs=0.05)
    assert el2.d == pytest.approx(64 * 382 / 435, rel=1e-12)
    assert el1.rate == pytest.approx(0.05, abs=0.0005)
    assert [el2.rate, el3.rate] == pytest.approx([0.114, 0.114], abs=0.0005)
    assert [e.mu_slow for e in (el1, el2, el3)] == pytest.approx([0.01, 0.02, 0.06], abs=1e-15)
    assert [e.mu_fast for e in (el1, el2, el3)] == pytest.approx([0.02, 0.04, 0.13], abs=1e-15)


def test_inner_capacity_limited_gives_the_bearing_total_capacity():
    limited = series_parameters(paper_bearing())
    assert limited.elements[0].d == pytest.approx(166.0 - 2 * 64 * 382 / 435, rel=1e-12)
    assert limited.capacity == pytest.approx(166.0, rel=1e-12)
    unlimited = series_parameters(paper_bearing(), inner_capacity="unlimited")
    assert unlimited.elements[0].d == math.inf
    assert unlimited.capacity == math.inf


def test_stop_forces_eq1_match_the_real_restrainer_forces():
    """Eq. 1 on el. 2 and 3 gives Fdr1 = W d1/Reff1 + Ff1 and Fdr4; el. 1 ends regime V."""
    W = 50.0
    el1, el2, el3 = series_parameters(paper_bearing(W=W)).elements
    assert el2.stop_force(W) / W == pytest.approx(64 / 435 + 0.02, rel=1e-12)
    assert el3.stop_force(W) / W == pytest.approx(0.20713, abs=5e-6)
    assert el1.stop_force(W) / W == pytest.approx(64 / 435 + 19 / 53 + 0.01, rel=1e-12)
    el3_velocity = series_parameters(paper_bearing("velocity", W=W)).elements[2]
    assert el3_velocity.stop_force(W, "fast") / W == pytest.approx(64 / 435 + 0.13, rel=1e-12)


def test_two_element_model_when_outer_surfaces_are_alike():
    """mu1 = mu4 and d1/Reff1 = d4/Reff4: (mu2, Reff2+Reff3) and (mu1, Reff1+Reff4-Reff2-Reff3)."""
    b = bearing(mu=(0.04, 0.01, 0.01, 0.04))
    inner, outer = series_parameters(b).elements
    assert (inner.R, outer.R) == pytest.approx((106.0, 764.0), abs=1e-12)
    assert (inner.mu_slow, outer.mu_slow) == pytest.approx((0.01, 0.04), abs=1e-15)
    assert outer.d == pytest.approx(64 * 764 / 435, rel=1e-12)
    assert outer.stop_force(b.W) / b.W == pytest.approx(64 / 435 + 0.04, rel=1e-12)
    assert len(series_parameters(b, combine_outer=False).elements) == 3
    unequal_stops = bearing(mu=(0.04, 0.01, 0.01, 0.04), d=(64, 19, 19, 50))
    assert len(series_parameters(unequal_stops).elements) == 3


def test_surface_friction_law_eq12():
    f = SurfaceFriction(0.02, 0.04, 0.10)
    assert f.mu(0.0) == pytest.approx(0.02, abs=1e-15)
    assert f.mu(-10.0) == pytest.approx(0.04 - 0.02 * math.exp(-1.0), rel=1e-12)
    assert f.mu(np.array([1e4]))[0] == pytest.approx(0.04, abs=1e-12)
    single = SurfaceFriction.single(0.06)
    assert (single.mu_slow, single.mu_fast, single.rate) == (0.06, 0.06, 0.0)


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: bearing(R_eff=(435, 53, -53, 435)), r"R_eff\[2\] \(surface 3\).*positive.*-53"),
        (lambda: bearing(d=(64, 19, 19)), r"d must have 4 values.*got 3"),
        (lambda: bearing(d=(64, 19, 19, math.inf)), r"d\[3\] \(surface 4\).*finite"),
        (lambda: bearing(W=0.0), r"W must be positive.*0\.0"),
        (lambda: TripleFPBearing((435, 53, 53, 435), (0.02,) * 4, (64, 19, 19, 64), 50),
         r"friction\[0\] \(surface 1\) must be a SurfaceFriction"),
        (lambda: SurfaceFriction(0.05, 0.04, 0.1), r"mu_slow must not exceed mu_fast.*0\.05"),
        (lambda: SurfaceFriction.single(1.0), r"mu_slow must be in \[0, 1\), got 1\.0"),
        (lambda: SurfaceFriction(0.01, 0.02, -0.1), r"rate must be.*>= 0, got -0\.1"),
        (lambda: series_parameters(paper_bearing(), inner_capacity="none"), r"inner_capacity"),
    ],
)
def test_validation_errors_name_the_parameter(make, match):
    with pytest.raises(BearingError, match=match):
        make()


def test_bearing_error_is_a_value_error():
    assert issubclass(BearingError, ValueError)


@pytest.mark.parametrize("friction", ["single", "velocity"])
def test_paper_bearing_and_less_adaptive_bearing_do_not_warn(friction):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        b = paper_bearing(friction)
        less_adaptive = bearing(mu=(0.04, 0.01, 0.01, 0.04))
    assert b.failed_assumptions() == [] and less_adaptive.failed_assumptions() == []


@pytest.mark.parametrize(
    ("kwargs", "tag"),
    [
        ({"mu": (0.02, 0.03, 0.03, 0.06)}, "(b)"),  # mu2 > mu1
        ({"mu": (0.02, 0.01, 0.015, 0.06)}, "(b)"),  # mu2 != mu3
        ({"d": (64, 0.4, 19, 64)}, "(c) d2"),  # d2 < (mu1 - mu2) Reff2 = 0.53 mm
        ({"d": (64, 19, 2.0, 64)}, "(c) d3"),  # d3 < (mu4 - mu3) Reff3 = 2.65 mm
        ({"d": (15, 19, 19, 64)}, "(d)"),  # d1 < (mu4 - mu1) Reff1 = 17.4 mm
        ({"R_eff": (435, 53, 60, 435)}, "(a)"),
    ],
)
def test_non_adaptive_bearing_warns_which_assumption_fails(kwargs, tag):
    with pytest.warns(NotAdaptiveWarning, match="series model") as record:
        b = bearing(**kwargs)
    failed = b.failed_assumptions()
    assert len(record) == 1 and len(failed) == 1
    assert failed[0].startswith(tag) and tag in str(record[0].message)


def test_capacity_beyond_the_effective_radius_warns_as_implausible():
    with pytest.warns(ImplausibleGeometryWarning, match=r"d2 = 60 mm > Reff2 = 53 mm"):
        b = bearing(d=(64, 60, 19, 64))
    assert b.capacity == 64 + 60 + 19 + 64


def test_velocity_bearing_checked_at_fast_friction_too():
    """d2 = 0.8 mm clears (mu1 - mu2) Reff2 at mu_slow (0.53 mm) but not at mu_fast (1.06 mm)."""
    friction = paper_bearing("velocity").friction
    with pytest.warns(NotAdaptiveWarning):
        b = TripleFPBearing((435, 53, 53, 435), friction, (64, 0.8, 19, 64), 50)
    (failed,) = b.failed_assumptions()
    assert "(c) d2" in failed and "mu_fast" in failed and "1.06 mm" in failed
