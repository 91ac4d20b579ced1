"""`friction_factor`: every friction coefficient of the bearing multiplied, in the series model
and the native element alike."""

import pytest
from fem.models.bearings import BearingError, paper_bearing
from fem.models.isolated_building import build_isolated_building

SLOW = [0.02, 0.01, 0.01, 0.06]
FAST = [0.04, 0.02, 0.02, 0.13]


@pytest.mark.parametrize("factor", [0.8, 1.3])
def test_native_element_gets_every_coefficient_scaled(factor):
    model = build_isolated_building(bearing="triple", friction_factor=factor).model
    bearings = [r for r in model.elements.values() if r.type_name == "triple_fp"]
    assert len(bearings) == 4
    for r in bearings:
        assert list(r.params["mu_slow"]) == pytest.approx([factor * m for m in SLOW], rel=1e-15)
        assert list(r.params["mu_fast"]) == pytest.approx([factor * m for m in FAST], rel=1e-15)


@pytest.mark.parametrize("factor", [0.8, 1.3])
def test_series_model_gets_every_coefficient_scaled(factor):
    model = build_isolated_building(bearing="series", friction_factor=factor).model
    links = [r.params for r in model.elements.values() if r.type_name == "fp_link"]
    assert len(links) == 12  # three FP elements in series per bearing
    # spec section 3: element 1 has mu2 = mu3, element 2 mu1, element 3 mu4
    found = sorted({(p["mu_slow"], p["mu_fast"]) for p in links})
    want = sorted((factor * SLOW[i], factor * FAST[i]) for i in (1, 0, 3))
    assert [m for pair in found for m in pair] == pytest.approx(
        [m for pair in want for m in pair], rel=1e-15)


def test_bad_friction_factor_is_named():
    with pytest.raises(BearingError, match="friction_factor"):
        paper_bearing(friction_factor=0.0)
