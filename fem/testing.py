"""The element contract checker: a plug-in author tests an element type in one line::

    from fem.testing import check_element_type
    check_element_type(MySpring)            # a class, or a registered name such as "fp_link"

It builds one element from the type's ``example(ndm)`` (node coordinates, parameters, a
displacement scale) in every dimension the type supports, and checks, raising
`ContractError` (an `AssertionError`) naming the type, the dimension and what is wrong:

* tangents: ``tangent_stiffness()`` = dF/du and ``damping()`` = dF/dv against central
  differences of ``resisting_force()`` at random trial states and at the states near the
  type's kinks listed by its optional ``example_states(ndm)``; ``damping() is None`` only if
  F does not depend on v; ``initial_stiffness()`` exists and has the right shape;
* purity: ``update`` twice with the same input gives the same output, and ``update(a)`` then
  ``update(b)`` equals a fresh ``update(b)`` (trial state computed from the committed state);
* commit and revert: after a commit, the committed state evaluated at the committed time
  (``dt = 0``) gives back the trial force, ``revert_to_last_commit`` goes back to the
  committed state, ``revert_to_start`` to the virgin one;
* rigid-body motion: a random small rigid-body motion (and rigid velocity field) of the
  element's nodes, alone or added to the deformed and near-kink states, changes no resisting
  force (skip with ``rigid_body=False`` for types that are
  not invariant, e.g. a spring to the ground; translations only for a type with
  ``rotation_invariant = False``, one with P-Delta terms).

Every update happens inside a `StepContext` handed to ``begin_step``, as in an analysis.
"""

from __future__ import annotations

import numpy as np

from fem import registry
from fem.context import StepContext

DIMS = ((3, 6), (2, 3))  # (ndm, ndf) tried in turn
SEEDS = (7, 8, 9, 10)  # several random states, so that state-dependent branches are visited
CONTEXT = StepContext(time=0.01, dt=0.01, c_v=0.5 / (0.25 * 0.01))  # a Newmark step


class ContractError(AssertionError):
    """An element type breaks the plug-in contract."""


def _class_and_name(element_type, type_name=None):
    if isinstance(element_type, str):
        return registry.get(element_type), element_type
    return element_type, type_name or element_type.__name__


def supported_dims(element_type) -> list[tuple[int, int]]:
    """The (ndm, ndf) of `DIMS` in which the type has DOFs and an example."""
    cls, _ = _class_and_name(element_type)
    out = []
    for ndm, ndf in DIMS:
        try:
            cls.node_dofs(ndm, ndf)
            cls.example(ndm)
        except ValueError:
            continue
        out.append((ndm, ndf))
    return out


def make_group(element_type, coords, params, ndm: int, ndf: int | None = None, tags=None,
               type_name: str | None = None):
    """A group of `element_type` (class or registered name) with one element per entry of
    `coords` ``(n, nodes_per_element, ndm)`` and `params` (one dict for all, or a list),
    parameters checked as the model checks them, ``type_name`` set as the domain sets it."""
    cls, name = _class_and_name(element_type, type_name)
    ndf = {2: 3, 3: 6}[ndm] if ndf is None else ndf
    coords = np.asarray(coords, float)
    if isinstance(params, dict):
        params = [params] * len(coords)
    full = [cls.check_params(dict(p), ndm, ndf) for p in params]
    for c, p in zip(coords, full, strict=True):
        cls.check_geometry(c, p)
    tags = list(range(1, len(coords) + 1)) if tags is None else tags
    group = registry.create(name, tags, full, ndm, ndf, cls=cls)
    group.set_domain(coords)
    group.begin_step(CONTEXT)
    return group


def example_group(element_type, ndm: int, ndf: int, type_name: str | None = None):
    """One element of the type's example: (group, displacement scale)."""
    cls, name = _class_and_name(element_type, type_name)
    coords, params, scale = cls.example(ndm)
    return make_group(cls, np.asarray(coords, float)[None], params, ndm, ndf,
                      type_name=name), float(scale)


# ---------------------------------------------------------------------- tangents
def fd_jacobian(group, u, v, which: str = "u", h: float = 1e-7) -> np.ndarray:
    """Central differences of the resisting force w.r.t. u or v, all elements at once."""
    n, m = u.shape
    jac = np.zeros((n, m, m))
    for j in range(m):
        d = np.zeros_like(u)
        d[:, j] = h
        group.update(*((u + d, v) if which == "u" else (u, v + d)))
        fp = group.resisting_force().copy()
        group.update(*((u - d, v) if which == "u" else (u, v - d)))
        fm = group.resisting_force().copy()
        jac[:, :, j] = (fp - fm) / (2 * h)
    group.update(u, v)
    return jac


def assert_tangents(group, u, v, rtol: float = 1e-6, h: float = 1e-7, h_v: float = 1e-4):
    """K = dF/du and C = dF/dv of every element equal finite differences, element by element.

    Each element's error is measured against its largest entry, plus the round-off that
    central differences with step h can resolve (of the force, and of the perturbed variable).
    """
    group.update(u, v)
    k = group.tangent_stiffness().copy()
    c = group.damping()
    c = None if c is None else c.copy()
    eps = np.finfo(float).eps
    force = np.max(np.abs(group.resisting_force()), axis=1)[:, None, None]
    for which, analytic, step, x in (("u", k, h, u), ("v", c, h_v, v)):
        fd = fd_jacobian(group, u, v, which, step)
        noise = 1e3 * eps * force / step
        if analytic is None:
            if not np.all(np.abs(fd) <= noise):
                raise ContractError(f"{group.type_name}: damping() is None but dF/d{which} "
                                    f"is not zero (max {np.max(np.abs(fd)):.3g})")
            continue
        scale = np.max(np.abs(fd), axis=(1, 2))[:, None, None]
        resolution = 10 * eps * np.max(np.abs(x), axis=1)[:, None, None] / step
        bound = (rtol + resolution) * scale + noise
        diff = np.abs(analytic - fd)
        err = np.divide(diff, bound, out=np.where(diff > 0, np.inf, 0.0), where=bound > 0)
        if np.max(err) > 1.0:
            e, i, j = np.unravel_index(np.argmax(err), err.shape)
            raise ContractError(
                f"{group.type_name}: dF/d{which}[{i}, {j}] of element {group.tags[e]} is "
                f"{analytic[e, i, j]:.6g}, finite differences give {fd[e, i, j]:.6g} (relative "
                f"error {float(np.max(np.abs(analytic - fd) / scale)):.2g} > {rtol:g})")


def trial_states(cls, ndm: int, nedof: int, scale: float) -> list:
    """Random trial states (u, v) ``(1, nedof)`` and the type's near-kink states."""
    out = []
    for seed in SEEDS:
        rng = np.random.default_rng(seed)
        out.append((scale * rng.uniform(-1, 1, (1, nedof)),
                    scale * rng.uniform(-1, 1, (1, nedof))))
    for u, v in cls.example_states(ndm):
        out.append((np.asarray(u, float).reshape(1, nedof),
                    np.asarray(v, float).reshape(1, nedof)))
    return out


def check_tangents(element_type, ndm: int, ndf: int, rtol: float = 1e-6,
                   type_name: str | None = None) -> None:
    """Tangents against finite differences at random and near-kink states; initial stiffness."""
    cls, name = _class_and_name(element_type, type_name)
    group, scale = example_group(cls, ndm, ndf, name)
    for u, v in trial_states(cls, ndm, group.nedof, scale):
        group.revert_to_start()
        assert_tangents(group, u, v, rtol=rtol, h=1e-6 * scale, h_v=1e-6 * scale)
    try:
        k0 = group.initial_stiffness()
    except NotImplementedError as exc:
        raise ContractError(f"{group.type_name}: {exc}") from None
    if np.shape(k0) != (1, group.nedof, group.nedof) or not np.all(np.isfinite(k0)):
        raise ContractError(f"{group.type_name}: initial_stiffness() must be finite, shape "
                            f"(n, {group.nedof}, {group.nedof}), got {np.shape(k0)}")


# ---------------------------------------------------------------------- state
def _output(group):
    return group.resisting_force().copy(), group.tangent_stiffness().copy()


def _same(group, what, got, expected):
    for name, a, b in zip(("resisting force", "tangent"), got, expected, strict=False):
        if not np.allclose(a, b, rtol=1e-12, atol=1e-12 * max(np.max(np.abs(b)), 1e-300)):
            raise ContractError(f"{group.type_name}: {what}: the {name} differs "
                                f"(max difference {np.max(np.abs(a - b)):.3g})")


def check_state(element_type, ndm: int, ndf: int, type_name: str | None = None) -> None:
    """`update` purity and commit/revert semantics (see the module docstring)."""
    group, scale = example_group(element_type, ndm, ndf, type_name)
    rng = np.random.default_rng(3)
    a, b, c = (scale * rng.uniform(-1, 1, (1, group.nedof)) for _ in range(3))
    va, vb, vc = a / CONTEXT.dt, b / CONTEXT.dt, c / CONTEXT.dt
    group.update(b, vb)
    fresh_b = _output(group)
    group.revert_to_start()
    group.update(a, va)
    at_a = _output(group)
    group.update(a, va)
    _same(group, "update(a) twice", _output(group), at_a)
    group.update(b, vb)
    _same(group, "update(a), update(b) vs a fresh update(b)", _output(group), fresh_b)
    group.update(a, va)
    group.revert_to_last_commit()
    group.update(b, vb)
    _same(group, "update(a), revert_to_last_commit, update(b) vs a fresh update(b)",
          _output(group), fresh_b)
    group.update(a, va)
    group.commit_state()
    # at the committed time (dt = 0) the committed state gives back the trial force at a
    # (the force only: the tangent at a zero increment may be one-sided)
    group.begin_step(StepContext(time=CONTEXT.time, dt=0.0, c_v=0.0))
    group.update(a, va)
    _same(group, "commit at a, update(a) with dt = 0 vs the trial output at a",
          _output(group)[:1], at_a)
    group.begin_step(CONTEXT)
    group.update(b, vb)
    from_a = _output(group)
    group.update(c, vc)
    group.revert_to_last_commit()
    group.update(b, vb)
    _same(group, "commit at a, update(c), revert_to_last_commit, update(b) vs update(b) "
          "right after the commit", _output(group), from_a)
    group.revert_to_start()
    group.update(b, vb)
    _same(group, "revert_to_start, update(b) vs a fresh update(b)", _output(group), fresh_b)


# ---------------------------------------------------------------------- rigid-body motion
def rigid_body_field(coords, ndm, translation, rotation):
    """Small-rotation rigid-body displacements of points `coords` ``(..., ndm)``: per point the
    translation and (3D: 3, 2D: 1) rotation components, ``(..., ndm + nrot)`` stacked as a
    node's DOFs are (u.., r..). Rotation about the origin."""
    coords = np.asarray(coords, float)
    if ndm == 3:
        trans = translation + np.cross(rotation, coords)
        rot = np.broadcast_to(rotation, coords.shape)
    else:
        theta = float(np.ravel(rotation)[0])
        trans = translation + theta * np.stack([-coords[..., 1], coords[..., 0]], axis=-1)
        rot = np.full(coords.shape[:-1] + (1,), theta)
    return np.concatenate([trans, rot], axis=-1)


def force_scale(group, states) -> float:
    """The largest force of `group` over trial `states` (or of its initial stiffness at the
    states' size), the yardstick of `assert_rigid_invariant`."""
    ref = 0.0
    for u, v in states:
        group.revert_to_start()
        group.update(u, v)
        ref = max(ref, float(np.max(np.abs(group.resisting_force()))),
                  float(np.max(np.abs(group.initial_stiffness()))) * float(np.max(np.abs(u))))
    return max(ref, 1e-300)


def assert_rigid_invariant(group, states, u_rigid, v_rigid, ref: float, tol: float = 1e-9):
    """A rigid-body motion (u_rigid, v_rigid) ``(n, nedof)`` added to each trial state leaves
    the resisting force unchanged, within ``tol * ref`` (exact for the linearized, small-
    rotation kinematics the constraints also use)."""
    for u, v in [(np.zeros_like(u_rigid), np.zeros_like(v_rigid)), *states]:
        group.revert_to_start()
        group.update(u, v)
        f0 = group.resisting_force().copy()
        group.revert_to_start()
        group.update(u + u_rigid, v + v_rigid)
        diff = float(np.max(np.abs(group.resisting_force() - f0)))
        if diff > tol * ref:
            raise ContractError(f"{group.type_name}: a rigid-body motion changes the resisting "
                                f"force by {diff:.3g} (forces of deformations of that size: "
                                f"{ref:.3g})")


def check_rigid_body(element_type, ndm: int, ndf: int, trials: int = 5, tol: float = 1e-9,
                     type_name: str | None = None) -> None:
    """Random small rigid-body motions of the example element's nodes, alone and added to
    deformed and near-kink states, change no resisting force."""
    cls, name = _class_and_name(element_type, type_name)
    group, scale = example_group(cls, ndm, ndf, name)
    coords = group.coords[0]
    comps = np.array(cls.node_dofs(ndm, ndf))
    size = max(float(np.max(np.ptp(coords, axis=0))), scale)
    states = trial_states(cls, ndm, group.nedof, scale)
    ref = force_scale(group, states)
    rng = np.random.default_rng(11)
    nrot = 3 if ndm == 3 else 1
    for _ in range(trials):
        kin = []
        for _ in range(2):  # displacement, velocity fields
            t = scale * rng.uniform(-1, 1, ndm)
            r = scale / size * rng.uniform(-1, 1, nrot) * cls.rotation_invariant
            kin.append(rigid_body_field(coords, ndm, t, r)[:, comps].reshape(1, -1))
        assert_rigid_invariant(group, states, *kin, ref, tol)


# ---------------------------------------------------------------------- all at once
def check_element_type(element_type, *, type_name: str | None = None, rigid_body: bool = True,
                       rtol: float = 1e-6) -> list[tuple[int, int]]:
    """Run every contract check on `element_type` (class or registered name) in each
    dimension it supports; returns those dimensions. Raises `ContractError`."""
    cls, name = _class_and_name(element_type, type_name)
    if not cls.linear and cls.initial_stiffness is _base_initial_stiffness():
        raise ContractError(f"{name}: nonlinear (linear = False) and no initial_stiffness()")
    dims = supported_dims(cls)
    if not dims:
        raise ContractError(f"{name}: no example() usable in 3D (ndf 6) or 2D (ndf 3)")
    for ndm, ndf in dims:
        check_tangents(cls, ndm, ndf, rtol, type_name=name)
        check_state(cls, ndm, ndf, type_name=name)
        if rigid_body:
            check_rigid_body(cls, ndm, ndf, type_name=name)
    return dims


def _base_initial_stiffness():
    from fem.elements.base import ElementGroup

    return ElementGroup.initial_stiffness
