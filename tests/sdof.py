"""Shared test model: the two-node line along X that many analysis tests drive."""

from fem import Model


def line_model(mass: float | None = 1.0, length: float = 1.0) -> Model:
    """Nodes 1 (fixed) and 2 at x = `length`, node 2 free along X only, with `mass` on it
    (None: no mass). Tests add the element(s) between 1 and 2 and the loading."""
    m = Model(ndm=2, ndf=2)
    m.node(1, 0.0, 0.0)
    m.node(2, length, 0.0)
    m.fix(1)
    m.fix(2, "uy")
    if mass is not None:
        m.mass(2, mass)
    return m
