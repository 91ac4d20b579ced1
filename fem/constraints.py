"""Constraint records: equal DOFs, rigid beams and rigid diaphragms between a master and a
slave node.

`fem.model.Model` declares them (``equal_dof``, ``rigid_beam``, ``rigid_diaphragm``); `fem.dofs`
turns them into rows of the exact constraint transformation.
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


@dataclass(frozen=True)
class RigidDiaphragm:
    """Slave node moves with the master as a rigid body in the plane normal to axis `perp`
    (0-based: 2 for a floor in X-Y): the two in-plane translations and the rotation about
    `perp` (linearized, small rotations); its other DOFs stay free."""

    master: int
    slave: int
    perp: int
