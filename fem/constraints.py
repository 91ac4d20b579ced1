"""Constraint records: equal DOFs and rigid beams between a master and a slave node.

`fem.model.Model` declares them (``equal_dof``, ``rigid_beam``); `fem.dofs` turns them into rows
of the exact constraint transformation.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class EqualDOF:
    """DOF components `dofs` (0-based) of `slave` equal those of `master`."""

    master: int
    slave: int
    dofs: tuple[int, ...]


@dataclass(frozen=True)
class RigidBeam:
    """Slave node moves with the master as a rigid body (linearized, small rotations)."""

    master: int
    slave: int
