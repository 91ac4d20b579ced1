"""The restrainer models the N-gon study compares (spec section 6): an N-gon of gaps stops the
element-2 slider at dbar / cos(angle from the nearest gap normal), so its largest excess over
the true capacity, halfway between two gaps, is sec(pi/N) - 1 for every N of the study (41.4 %
for 4, 2.0 % for 16, 0.48 % for 32, 0.12 % for 64; the octagon's 8.2 % is in test_assembly.py),
and the circular gap stops it at dbar in every direction. Same probe as test_assembly.py.
"""

import math

import numpy as np
import pytest

from tests.models.test_assembly import DBAR, build, closing_travel

# spec section 6, as printed (41.4 %, 2.0 %, 0.48 %, 0.12 %): value, half its last digit
SPEC = {4: (0.414, 5e-4), 16: (0.020, 5e-4), 32: (0.0048, 5e-5), 64: (0.0012, 5e-5)}


@pytest.mark.parametrize("n", sorted(SPEC))
def test_largest_excess_of_the_polygon_is_sec_pi_over_n(n):
    model, assembly = build(n)
    worst = closing_travel(model, assembly, math.pi / n)  # halfway between two gap normals
    assert worst / DBAR - 1 == pytest.approx(1 / math.cos(math.pi / n) - 1, rel=1e-9)
    assert worst / DBAR - 1 == pytest.approx(SPEC[n][0], abs=SPEC[n][1])
    # and in any direction, the polygon: dbar / cos(angle from the nearest normal)
    for theta in np.random.default_rng(n).uniform(0.0, 2.0 * math.pi, 3):
        offset = (theta + math.pi / n) % (2 * math.pi / n) - math.pi / n
        assert closing_travel(model, assembly, theta) == pytest.approx(
            DBAR / math.cos(offset), rel=1e-9)


def test_circular_gap_stops_the_slider_at_dbar_in_every_direction():
    model, assembly = build("circle")
    for theta in np.random.default_rng(1).uniform(0.0, 2.0 * math.pi, 6):
        assert closing_travel(model, assembly, theta) == pytest.approx(DBAR, rel=1e-9)
