"""The Figure 4 assembly of Fenz & Constantinou (2008): a triple FP bearing from FP links,
rigid beams and gaps (spec sections 5 and 6). Units kN, mm, s.

Between a bottom and a top node the builder stacks one `fp_link` per series element, bottom to
top in the order of the surfaces they stand for (surface 1, surfaces 2+3, surface 4), at the
heights of spec section 5 (scaled to the bottom-top distance). Across every link whose series
element has a displacement capacity (the restrainers of surfaces 1 and 4: elements 2 and 3),
it adds the restrainer gaps:

* ``gaps=N`` (N >= 2, even): N pin-ended gap elements of length 150 mm at 360/N degree steps
  about the vertical axis, starting at ``axis`` degrees from X. Each gap runs radially outwards
  from an inner node rigidly tied to the link's lower node to an outer node rigidly tied to its
  upper node, both at the link's mid-height, so a gap closes when the relative displacement
  across the link reaches ``dbar`` against its direction. N = 2 is the unidirectional model
  (one gap on each side along ``axis``); N gaps bound the relative displacement by a regular
  N-gon whose inscribed circle has radius dbar (error up to sec(pi/N) - 1, spec section 6).
* ``gaps="circle"``: one `circular_gap` across the link, an exact circle of radius dbar.
* ``gaps=0``: no restrainers.

2D models (ndm = 2, Y vertical) take ``gaps`` 0 or 2 (along X).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from fem.models.bearings import SeriesElement, SeriesModel

from fem.errors import ModelError


@dataclass(frozen=True)
class LinkProperties:
    """Properties of one FP link besides friction and radius (spec section 5, Table 4)."""

    height: float  # mm
    kv: float  # vertical stiffness, kN/mm
    k_eff: float  # first-guess horizontal stiffness, kN/mm (never changes a force)
    uy: float = 0.01  # Bouc-Wen yield displacement, mm
    k_rot: float = 3.0e6  # rotational stiffness, kN mm/rad
    mass: float = 5.0e-7  # kN s^2/mm


@dataclass(frozen=True)
class GapProperties:
    """Restrainer gap links G2, G3 (spec section 5)."""

    length: float = 150.0  # mm
    k: float = 250.0  # stiffness after closing, kN/mm
    mass: float = 1.0e-9  # kN s^2/mm


# Spec section 5 (Table 4), keyed by the surfaces a series element stands for.
PAPER_LINKS = {
    (2, 3): LinkProperties(height=50.0, kv=4000.0, k_eff=0.524),
    (1,): LinkProperties(height=25.0, kv=8000.0, k_eff=0.202),
    (4,): LinkProperties(height=50.0, kv=4000.0, k_eff=0.362),
}
PAPER_LINKS[(1, 4)] = PAPER_LINKS[(1,)]  # two-element model: the combined outer element


@dataclass
class TripleFPAssembly:
    """Tags created by `add_triple_fp`: what recorders and post-processing look up."""

    bottom: int
    top: int
    W: float
    link_nodes: list[int] = field(default_factory=list)  # bottom .. top
    links: dict[tuple, int] = field(default_factory=dict)  # series surfaces -> element tag
    gaps: dict[tuple, list[int]] = field(default_factory=dict)  # surfaces -> gap tags
    gap_nodes: list[int] = field(default_factory=list)
    gap_angles: list[float] = field(default_factory=list)  # degrees, per gap of one set

    def link_ends(self, surfaces: tuple) -> tuple[int, int]:
        """Lower and upper node of the link of the series element standing for `surfaces`."""
        i = list(self.links).index(surfaces)
        return self.link_nodes[i], self.link_nodes[i + 1]


def _next_tag(existing) -> int:
    return (max(existing) + 1) if len(existing) else 1


def _gap_count(gaps, ndm: int):
    if gaps == "circle":
        if ndm != 3:
            raise ModelError("triple FP assembly: gaps='circle' needs a 3D model")
        return "circle"
    if isinstance(gaps, bool) or not isinstance(gaps, (int, np.integer)):
        raise ModelError(f"triple FP assembly: gaps must be an even number or 'circle', got "
                         f"{gaps!r}")
    gaps = int(gaps)
    if gaps < 0 or gaps % 2 or (ndm == 2 and gaps not in (0, 2)):
        allowed = "0 or 2" if ndm == 2 else "0, 2, 4, 8, 16, ... or 'circle'"
        raise ModelError(f"triple FP assembly: gaps must be {allowed}, got {gaps}")
    return gaps


def add_triple_fp(model, bottom: int, top: int, series: SeriesModel, *, gaps=2,
                  axis: float = 0.0, hysteresis: str = "bouc_wen",
                  links: dict | None = None, gap: GapProperties = GapProperties(),
                  inner_stop: bool = False, first_node: int | None = None,
                  first_element: int | None = None) -> TripleFPAssembly:
    """Add the Figure 4 assembly of `series` between nodes `bottom` and `top` of `model`.

    `top` must lie directly above `bottom` (along Z in 3D, Y in 2D). `hysteresis` is passed to
    every `fp_link` ("bouc_wen", or "plastic" with the unloading stiffness mu_slow W / uy of
    spec section 5). `inner_stop` also adds gaps across the inner element (surfaces 2+3) when
    its capacity is finite (the paper leaves it unlimited). New node and element tags start
    after the largest existing ones unless `first_node` / `first_element` are given.
    """
    links = PAPER_LINKS if links is None else links
    ndm = model.ndm
    n_gaps = _gap_count(gaps, ndm)
    for tag in (bottom, top):
        model._require_node(tag, "triple FP assembly")
    x0, x1 = np.array(model.nodes[bottom]), np.array(model.nodes[top])
    up = x1 - x0
    vertical = ndm - 1
    if up[vertical] <= 0 or np.linalg.norm(np.delete(up, vertical)) > 1e-9 * up[vertical]:
        raise ModelError(f"triple FP assembly: top node {top} must be directly above bottom "
                         f"node {bottom}")
    elements = sorted(series.elements, key=lambda e: min(e.surfaces))
    missing = [e.surfaces for e in elements if e.surfaces not in links]
    if missing:
        raise ModelError(f"triple FP assembly: no link properties for series element(s) "
                         f"standing for surfaces {missing}")
    node = first_node if first_node is not None else _next_tag(model.nodes)
    elem = first_element if first_element is not None else _next_tag(model.elements)
    out = TripleFPAssembly(bottom, top, series.W)

    nominal = np.array([links[e.surfaces].height for e in elements])
    heights = up[vertical] * nominal / nominal.sum()
    levels = x0[vertical] + np.concatenate([[0.0], np.cumsum(heights)])
    out.link_nodes = [bottom]
    for z in levels[1:-1]:
        p = x0.copy()
        p[vertical] = z
        out.link_nodes.append(model.node(node, *p))
        node += 1
    out.link_nodes.append(top)

    for i, e in enumerate(elements):
        lower, upper = out.link_nodes[i], out.link_nodes[i + 1]
        out.links[e.surfaces] = model.element("fp_link", elem, (lower, upper),
                                              **_link_params(e, links[e.surfaces], heights[i],
                                                             series.W, hysteresis))
        elem += 1
        if n_gaps == 0 or not math.isfinite(e.d) or (e.surfaces == (2, 3) and not inner_stop):
            continue
        tags = []
        if n_gaps == "circle":
            tags.append(model.element("circular_gap", elem, (lower, upper), gap=e.d, k=gap.k))
            elem += 1
        else:
            mid = 0.5 * (levels[i] + levels[i + 1])
            out.gap_angles = [axis + 360.0 * k / n_gaps for k in range(n_gaps)]
            for angle in out.gap_angles:
                inner, outer, node = node, node + 1, node + 2
                for tag, radius in ((inner, 0.0), (outer, gap.length)):
                    p = x0.copy()
                    p[vertical] = mid
                    p[0] += radius * math.cos(math.radians(angle))
                    if ndm == 3:
                        p[1] += radius * math.sin(math.radians(angle))
                    model.node(tag, *p)
                model.rigid_beam(lower, inner)
                model.rigid_beam(upper, outer)
                tags.append(model.element("gap", elem, (inner, outer), gap=e.d, k=gap.k,
                                          mass=gap.mass))
                out.gap_nodes += [inner, outer]
                elem += 1
        out.gaps[e.surfaces] = tags
    return out


def _link_params(e: SeriesElement, props: LinkProperties, height: float, W: float,
                 hysteresis: str) -> dict:
    params = dict(R=e.R, mu_slow=e.mu_slow, mu_fast=e.mu_fast, rate=e.rate, kv=props.kv,
                  hysteresis=hysteresis, uy=props.uy, k_eff=props.k_eff,
                  shear_location=0.5 * height, k_rot=props.k_rot, mass=props.mass)
    if hysteresis == "plastic":
        params["k_elastic"] = e.mu_slow * W / props.uy  # spec section 5 (derived)
    return params
