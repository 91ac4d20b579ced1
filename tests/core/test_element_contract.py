"""Every registered element type honours the plug-in contract, checked with `fem.testing`
(looped over the registry), and the checker itself catches each kind of broken element."""

from importlib.metadata import entry_points

import numpy as np
import pytest
from fem.elements.base import ElementGroup, Param, positive

from fem import registry, testing

# the product's types (tests may register fixtures of their own at run time)
TYPES = sorted(ep.name for ep in entry_points(group=registry.ENTRY_POINT_GROUP))
CASES = [(name, ndm, ndf) for name in TYPES for ndm, ndf in testing.supported_dims(name)]


def test_every_type_has_an_example():
    assert {"truss", "fp_link", "gap", "circular_gap", "elastic_beam_3d"} <= set(TYPES)
    missing = [n for n in TYPES if not testing.supported_dims(n)]
    assert not missing, f"element types without a usable example(): {missing}"


@pytest.mark.parametrize("name,ndm,ndf", CASES)
def test_tangent_matches_finite_differences(name, ndm, ndf):
    testing.check_tangents(name, ndm, ndf)


@pytest.mark.parametrize("name,ndm,ndf", CASES)
def test_trial_state_is_pure_and_commit_revert_hold(name, ndm, ndf):
    testing.check_state(name, ndm, ndf)


@pytest.mark.parametrize("name,ndm,ndf", CASES)
def test_rigid_body_motion_gives_no_force(name, ndm, ndf):
    testing.check_rigid_body(name, ndm, ndf)


@pytest.mark.parametrize("name", TYPES)
def test_one_line_check_of_every_builtin(name):
    assert testing.check_element_type(name) == testing.supported_dims(name)


def test_nonlinear_builtins_define_initial_stiffness():
    for name in TYPES:
        cls = registry.get(name)
        assert cls.linear or cls.initial_stiffness is not ElementGroup.initial_stiffness, name


# ------------------------------------------------------------------ the checker can fail
PAIR = np.array([[1.0, -1.0], [-1.0, 1.0]])


class CubicSpring(ElementGroup):
    """F = k du + c du^3 along X (a correct nonlinear type, varied below)."""

    params = {"k": Param(1.0, check=positive), "c": Param(0.5)}

    @classmethod
    def node_dofs(cls, ndm, ndf):
        return (0,)

    @classmethod
    def example(cls, ndm):
        coords = np.zeros((2, ndm))
        coords[1, 0] = 1.0
        return coords, {}, 1.0

    def update(self, u, v):
        self.du = u[:, 1] - u[:, 0]

    def resisting_force(self):
        f = self.p["k"] * self.du + self.p["c"] * self.du**3
        return np.stack([-f, f], axis=1)

    def tangent_stiffness(self):
        return (self.p["k"] + 3 * self.p["c"] * self.du**2)[:, None, None] * PAIR

    def initial_stiffness(self):
        return self.p["k"][:, None, None] * PAIR


class WrongTangent(CubicSpring):
    def tangent_stiffness(self):
        return (self.p["k"] + 2 * self.p["c"] * self.du**2)[:, None, None] * PAIR


class HiddenDamping(CubicSpring):
    def update(self, u, v):
        self.du = u[:, 1] - u[:, 0] + 0.1 * (v[:, 1] - v[:, 0])


class Accumulating(CubicSpring):
    """Adds each trial increment to the state: impure."""

    def update(self, u, v):
        self.du = getattr(self, "du", 0.0) + 0.5 * (u[:, 1] - u[:, 0])


class ToGround(CubicSpring):
    """Force on node j's absolute displacement: not invariant under a rigid translation."""

    def update(self, u, v):
        self.du = u[:, 1]

    def tangent_stiffness(self):
        kt = self.p["k"] + 3 * self.p["c"] * self.du**2
        return kt[:, None, None] * np.array([[0.0, -1.0], [0.0, 1.0]])


def test_checker_passes_a_correct_type():
    assert testing.check_element_type(CubicSpring) == [(3, 6), (2, 3)]


@pytest.mark.parametrize("cls,check,message", [
    (WrongTangent, testing.check_tangents, r"CubicSpring.*dF/du\[.*finite differences give"),
    (HiddenDamping, testing.check_tangents, r"damping\(\) is None but dF/dv is not zero"),
    (Accumulating, testing.check_state, r"update\(a\) twice"),
    (ToGround, testing.check_rigid_body, r"rigid-body motion changes the resisting force"),
])
def test_checker_catches_a_broken_type(cls, check, message):
    with pytest.raises(testing.ContractError, match=message):
        check(cls, 3, 6, type_name="CubicSpring")
    with pytest.raises(testing.ContractError):
        testing.check_element_type(cls)


def test_checker_catches_a_missing_initial_stiffness():
    class NoInitial(CubicSpring):
        initial_stiffness = ElementGroup.initial_stiffness

    with pytest.raises(testing.ContractError, match="no initial_stiffness"):
        testing.check_element_type(NoInitial)
