"""The Figure 4 builder: links, rigid beams and gaps where the paper puts them.

The restrainer of a link closes when the relative displacement across the link reaches the
boundary drawn by its gaps: a regular N-gon whose inscribed circle has radius dbar (so, at an
angle t from the nearest gap direction, at dbar / cos t; spec section 6), or an exact circle.
Checked by moving the upper node of the element-2 link in a given direction and finding the
travel at which a gap first closes.
"""

import math

import numpy as np
import pytest
from fem.models.assembly import add_triple_fp
from fem.models.bearings import paper_bearing, series_parameters

from fem import Model, ModelError

SERIES = series_parameters(paper_bearing("single"), inner_capacity="unlimited")
DBAR = SERIES.elements[1].d  # element 2 (surface 1): 56.2 mm


def build(gaps, axis=0.0):
    m = Model(ndm=3)
    m.node(1, 0.0, 0.0, 0.0)
    m.node(2, 0.0, 0.0, 125.0)
    m.fix(1)
    return m, add_triple_fp(m, 1, 2, SERIES, gaps=gaps, axis=axis)


def closing_travel(model, assembly, theta):
    """Travel of the element-2 link's upper node along direction theta at first gap contact."""
    d = model.domain()
    lower, upper = assembly.link_ends((1,))
    assert lower == 1
    free = {int(a): i for i, a in enumerate(d.dofmap.free)}
    ix = free[d.node_index[upper] * 6 + 0]
    iy = free[d.node_index[upper] * 6 + 1]
    gaps = d.group_by_type.get("gap") or d.group_by_type["circular_gap"]

    def closed(travel):
        q = np.zeros(d.nfree)
        q[ix], q[iy] = travel * math.cos(theta), travel * math.sin(theta)
        d.set_trial(q)
        own = np.isin(gaps.tags, assembly.gaps[(1,)])
        return bool(np.any(gaps.get_response("closed")[own, 0]))

    lo, hi = 0.0, 2.0 * DBAR
    assert not closed(lo) and closed(hi)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if closed(mid) else (mid, hi)
    return hi


@pytest.mark.parametrize("n", [2, 4, 8, 16])
def test_gaps_bound_the_link_by_a_regular_polygon(n):
    model, assembly = build(n)
    assert len(assembly.gaps[(1,)]) == n and len(assembly.gaps[(4,)]) == n
    assert (2, 3) not in assembly.gaps  # the inner element is unlimited (Figure 4)
    for theta in np.radians([0.0, 10.0, 22.5, 45.0, 100.0, 200.0]):
        if n == 2 and not np.isclose(abs(math.cos(theta)), 1.0):
            continue  # unidirectional: only along its axis
        offset = (theta + math.pi) % (2 * math.pi / n)
        offset = min(offset, 2 * math.pi / n - offset)
        expected = DBAR / math.cos(offset)
        assert closing_travel(model, assembly, theta) == pytest.approx(expected, rel=1e-9)


def test_largest_polygon_error_is_sec_pi_over_n():
    """Between two gaps of an octagon the capacity is 8.2 % too large (spec section 6)."""
    model, assembly = build(8)
    worst = closing_travel(model, assembly, math.radians(22.5 + 180.0))
    assert worst / DBAR - 1 == pytest.approx(1 / math.cos(math.pi / 8) - 1, rel=1e-9)
    assert worst / DBAR - 1 == pytest.approx(0.082, abs=5e-4)


def test_circular_gap_is_exact_in_every_direction():
    model, assembly = build("circle")
    for theta in np.radians([0.0, 22.5, 45.0, 137.0]):
        assert closing_travel(model, assembly, theta) == pytest.approx(DBAR, rel=1e-9)


def test_assembly_geometry_and_properties():
    model, assembly = build(2, axis=30.0)
    z = [model.nodes[n][2] for n in assembly.link_nodes]
    assert np.diff(z) == pytest.approx([25.0, 50.0, 50.0])  # FP2, FP1, FP3 (spec section 5)
    for surfaces, radius in (((1,), 382.0), ((2, 3), 106.0), ((4,), 382.0)):
        params = model.elements[assembly.links[surfaces]].params
        assert params["R"] == pytest.approx(radius, abs=0.05)
    gap = model.elements[assembly.gaps[(1,)][0]]
    inner, outer = (np.array(model.nodes[t]) for t in gap.nodes)
    assert np.linalg.norm(outer - inner) == pytest.approx(150.0)
    assert math.degrees(math.atan2(*(outer - inner)[1::-1])) == pytest.approx(30.0)
    assert gap.params["k"] == 250.0 and gap.params["gap"] == pytest.approx(56.2, abs=0.05)


def test_bad_requests_name_the_problem():
    m = Model(ndm=3)
    m.node(1, 0.0, 0.0, 0.0)
    m.node(2, 10.0, 0.0, 125.0)
    with pytest.raises(ModelError, match="must be directly above"):
        add_triple_fp(m, 1, 2, SERIES)
    with pytest.raises(ModelError, match="gaps must be"):
        add_triple_fp(m, 1, 2, SERIES, gaps=3)
    with pytest.raises(ModelError, match="node 7 does not exist"):
        add_triple_fp(m, 1, 7, SERIES)
