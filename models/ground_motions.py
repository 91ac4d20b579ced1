"""Ground motions shipped with the package (``models/data/``; provenance in its README.md)."""

from __future__ import annotations

from pathlib import Path

from fem.groundmotion import GroundMotion, read_at2

DATA = Path(__file__).resolve().parent / "data"
EL_CENTRO_FILES = {"180": "I-ELC180.AT2", "270": "I-ELC270.AT2"}


def el_centro(component: str = "180") -> GroundMotion:
    """El Centro 1940, Array #9, PEER record (values in g, dt = 0.01 s, 4000 points).

    `component` "180" (PGA 0.313 g; the paper's unidirectional input, scaled by 2.15) or
    "270" (PGA 0.215 g; the paper's Y input in the bidirectional run).
    """
    key = str(component)
    if key not in EL_CENTRO_FILES:
        raise ValueError(f"El Centro component must be one of {', '.join(EL_CENTRO_FILES)}, "
                         f"got {component!r}")
    return read_at2(DATA / EL_CENTRO_FILES[key])
