"""Parameter checks of the native triple FP element and of TripleFPBearing as fp_link has them
(issue 24, item 10): friction in [0, 1), text refused where numbers are declared, only True /
False (or 0 / 1) for a bool, a warning naming the element when d_i > R_eff_i."""

import logging

import numpy as np
import pytest
from fem.models.bearings import (
    BearingError,
    ImplausibleGeometryWarning,
    SurfaceFriction,
    TripleFPBearing,
)

from fem import Model
from fem.errors import ModelError

BEARING = dict(R_eff=(435.0, 53.0, 53.0, 435.0), mu_slow=(0.02, 0.01, 0.01, 0.06),
               d=(64.0, 19.0, 19.0, 64.0), kv=80.0)


def add(type_name="triple_fp", **changes):
    model = Model(ndm=3, ndf=6)
    model.node(1, 0.0, 0.0, 0.0)
    model.node(2, 0.0, 0.0, 100.0)
    base = BEARING if type_name == "triple_fp" else dict(R=382.0, mu_slow=0.02, kv=80.0)
    return model.element(type_name, 7, (1, 2), **{**base, **changes})


@pytest.mark.parametrize("changes, message", [
    (dict(mu_slow=(0.02, 0.01, 0.01, 1.2)), "parameter 'mu_slow' must be in [0, 1), got "
                                            "(0.02, 0.01, 0.01, 1.2)"),
    (dict(mu_fast=(0.04, 0.02, 0.02, 1.0)), "parameter 'mu_fast' must be in [0, 1)"),
    (dict(mu_slow=("0.02", 0.01, 0.01, 0.06)), "parameter 'mu_slow' must be numeric, got the "
                                               "text ('0.02', 0.01, 0.01, 0.06)"),
    (dict(kv="80"), "parameter 'kv' must be numeric, got the text '80'"),
    (dict(inner_restrainer="no"), "parameter 'inner_restrainer' must be True or False, got the "
                                  "text 'no'"),
    (dict(inner_restrainer=2), "parameter 'inner_restrainer' must be True or False, got 2"),
    (dict(inner_restrainer=0.5), "parameter 'inner_restrainer' must be True or False"),
])
def test_the_native_element_refuses_what_fp_link_refuses(changes, message):
    with pytest.raises(ModelError) as err:
        add(**changes)
    assert str(err.value).startswith(f"element 7 (triple_fp): {message}")


@pytest.mark.parametrize("changes, message", [
    (dict(mu_slow=1.0), "parameter 'mu_slow' must be in [0, 1), got 1.0"),
    (dict(mu_slow="0.02"), "parameter 'mu_slow' must be numeric, got the text '0.02'"),
])
def test_fp_link_keeps_its_checks(changes, message):
    with pytest.raises(ModelError, match=r"^element 7 \(fp_link\): " + message.replace(
            "(", r"\(").replace(")", r"\)").replace("[", r"\[")):
        add("fp_link", **changes)


@pytest.mark.parametrize("flag", [True, False, 0, 1, np.True_])
def test_bools_and_zero_one_are_accepted(flag):
    add(inner_restrainer=flag)


def test_capacity_beyond_the_radius_warns_naming_the_element(caplog):
    with caplog.at_level(logging.WARNING, logger="fem"):
        add(d=(64.0, 19.0, 19.0, 500.0))
    assert [r.getMessage() for r in caplog.records] == [
        "element 7 (triple_fp): implausible geometry: displacement capacity beyond the "
        "effective radius (d4 = 500 > R_eff4 = 435)"]
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="fem"):
        add()
    assert not caplog.records


def test_bearing_friction_must_be_numbers():
    for args, message in [(("0.05", 0.06, 0.0), "mu_slow must be a number, got '0.05'"),
                          ((0.05, 0.06, "1"), "rate must be a number, got '1'"),
                          ((True, 0.06, 0.0), "mu_slow must be a number, got True"),
                          ((0.05, 1.0, 0.0), "mu_fast must be in [0, 1), got 1.0")]:
        with pytest.raises(BearingError) as err:
            SurfaceFriction(*args)
        assert str(err.value) == message
    with pytest.raises(BearingError, match="R_eff\\[0\\] \\(surface 1\\) must be a number"):
        TripleFPBearing(("435", 53, 53, 435), (SurfaceFriction.single(0.02),) * 4,
                        (64, 19, 19, 64), 700.0)
    with pytest.warns(ImplausibleGeometryWarning, match="d4 = 500 mm > Reff4 = 435 mm"):
        TripleFPBearing((435, 53, 53, 435),  # the paper's fully adaptive friction: one warning
                        tuple(SurfaceFriction.single(m) for m in (0.02, 0.01, 0.01, 0.06)),
                        (64, 19, 19, 500), 700.0)
