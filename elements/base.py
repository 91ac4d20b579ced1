"""The element plug-in interface: a group of elements of one type, evaluated together.

An element type is an `ElementGroup` subclass. The domain makes one group per type holding every
element of that type, and calls it with stacked arrays, element axis first:

* ``set_domain(coords)`` once, ``coords`` of shape ``(n, nodes_per_element, ndm)``;
* ``begin_step(ctx)`` whenever the trial time is set, with the immutable
  `fem.context.StepContext` (``time``, ``dt``, ``c_v``) of the step the next updates belong
  to; the default stores it as ``self.context``;
* ``update(u, v)`` in every iteration with the total trial displacements and velocities of the
  element DOFs, shape ``(n, nedof)``, ordered node by node and, within a node, as the components
  returned by `node_dofs`. Trial state is computed from the committed state and these, never
  accumulated from a previous trial, so calling ``update`` twice with the same input gives the
  same state;
* ``resisting_force() -> (n, nedof)``, the whole internal force F(u, v) (rate-dependent parts
  such as velocity-dependent friction included), and its derivatives ``tangent_stiffness()`` =
  dF/du and ``damping()`` = dF/dv (``None`` when F does not depend on v), both
  ``(n, nedof, nedof)`` in global axes, for the last ``update``; the integrator combines them
  with its own coefficients (for Newmark, K_T + gamma/(beta dt) C_T) into a consistent
  effective tangent. ``initial_stiffness()`` (required when ``linear = False``: the registry
  refuses a nonlinear type without it); ``mass()`` (constant, or ``None``);
* ``commit_state()``, ``revert_to_last_commit()``, ``revert_to_start()``;
* ``response_components()`` and ``get_response(name) -> (n, ncomp)`` for recorders.

Parameters are declared once per class in `params` (a dict of `Param`); the model validates each
element's keywords against it when the element is added, and the group receives them stacked in
``self.p[name]`` with shape ``(n, *Param.shape)``.

Minimal worked example - a linear spring between two nodes along global X::

    import numpy as np
    from fem.elements.base import ElementGroup, Param, positive
    from fem import registry

    class XSpring(ElementGroup):
        params = {"k": Param(check=positive, doc="stiffness (force/length)")}
        linear = True

        @classmethod
        def node_dofs(cls, ndm, ndf):
            return (0,)                       # only ux at each node

        def update(self, u, v):
            self.du = u[:, 1] - u[:, 0]

        def resisting_force(self):
            f = self.p["k"] * self.du
            return np.stack([-f, f], axis=1)

        def tangent_stiffness(self):
            k = self.p["k"][:, None, None]
            return k * np.array([[1.0, -1.0], [-1.0, 1.0]])

    registry.register("x_spring", XSpring)   # or an entry point in group "fem.elements"

A packaged plug-in declares the entry point instead of calling `register`. The failure
protocol and the contract checker `fem.testing.check_element_type` are in docs/plugins.md.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from fem.context import StepContext

REQUIRED = object()


@dataclass(frozen=True)
class Param:
    """Declaration of one element parameter.

    `default` is `REQUIRED` for a parameter that must be given; `shape` is the shape of one
    element's value (``()`` for a scalar); `check`, if given, maps the value to an error message
    (or ``None`` when the value is fine); `kind` is ``float``, ``bool`` or ``object`` (kept as a
    Python object per element, stacked in a list).
    """

    default: Any = REQUIRED
    shape: tuple = ()
    check: Callable[[Any], str | None] | None = None
    kind: type = float
    doc: str = ""


def _check_kind(name: str, value, kind: type) -> None:
    """Refuse text where numbers are declared (numpy would read "0.05" as a number) and
    anything but True, False, 0 or 1 where a bool is (numpy reads "no" as True)."""
    try:
        arr = np.asarray(value)
    except ValueError:  # ragged: the shape check reports it
        return
    if arr.dtype.kind in "USO" and any(isinstance(x, (str, bytes)) for x in arr.flat):
        what = "True or False" if kind is bool else "numeric"
        raise ValueError(f"parameter {name!r} must be {what}, got the text {value!r}")
    if kind is bool and not (arr.dtype.kind == "b" or (arr.dtype.kind in "iu"
                                                        and np.isin(arr, (0, 1)).all())):
        raise ValueError(f"parameter {name!r} must be True or False, got {value!r}")


def coefficient(x) -> str | None:
    """A friction coefficient (every value of `x`): in [0, 1)."""
    x = np.asarray(x, float)
    return None if np.all((x >= 0.0) & (x < 1.0)) else "must be in [0, 1)"


def positive(x) -> str | None:
    return None if np.all(np.asarray(x) > 0) else "must be positive"


def non_negative(x) -> str | None:
    return None if np.all(np.asarray(x) >= 0) else "must be non-negative"


def lumped_mass(mass: np.ndarray, ndm: int, dofs_per_node: int) -> np.ndarray | None:
    """Mass matrices (n, 2 dofs_per_node, ...) of two-node elements: half of each element's
    `mass` on every translation of each node (the first `ndm` components), or None if all
    are zero."""
    mass = np.asarray(mass, float)
    if not np.any(mass):
        return None
    diag = np.zeros((len(mass), 2, dofs_per_node))
    diag[:, :, : min(ndm, dofs_per_node)] = 0.5 * mass[:, None, None]
    return diag.reshape(len(mass), -1)[:, :, None] * np.eye(2 * dofs_per_node)


class ElementGroup:
    """Base class of every element type (see the module docstring for the interface)."""

    type_name: str = "?"  # set on each group by `fem.registry.create`, not on the class
    context: StepContext = StepContext()  # the step of the trial state (see `begin_step`)
    nodes_per_element: int = 2
    requires_length: bool = False
    linear: bool = False  # True: the tangent is constant (assembled once) and F = K u
    rotation_invariant: bool = True  # False: geometric (P-Delta) terms; fem.testing then
    # checks rigid-body translations only
    params: dict[str, Param] = {}

    # ----------------------------------------------------------------- class-level description
    @classmethod
    def node_dofs(cls, ndm: int, ndf: int) -> tuple[int, ...]:
        """Components (0-based, within a node's ndf DOFs) this type uses at each node."""
        return tuple(range(ndf))

    @classmethod
    def check_params(cls, params: dict, ndm: int, ndf: int) -> dict:
        """Validate one element's keywords; return them complete (defaults filled in).

        Raises ``ValueError`` whose message names the parameter; the model adds the tag.
        """
        unknown = sorted(set(params) - set(cls.params))
        if unknown:
            valid = ", ".join(sorted(cls.params)) or "none"
            raise ValueError(f"unknown parameter(s) {', '.join(unknown)} (valid: {valid})")
        out = {}
        for name, spec in cls.params.items():
            value = params.get(name, spec.default)
            if value is REQUIRED:
                raise ValueError(f"parameter {name!r} is required ({spec.doc or 'no default'})")
            if value is not None and spec.kind is not object:
                _check_kind(name, value, spec.kind)
                try:
                    arr = np.asarray(value, dtype=spec.kind)
                except (TypeError, ValueError):
                    raise ValueError(f"parameter {name!r} must be numeric, got {value!r}") from None
                if arr.shape != tuple(spec.shape):
                    raise ValueError(
                        f"parameter {name!r} must have shape {tuple(spec.shape)}, got {arr.shape}"
                    )
                if spec.kind is float and not np.all(np.isfinite(arr)):
                    raise ValueError(f"parameter {name!r} must be finite, got {value!r}")
                value = arr if arr.shape else arr.item()
            if value is not None and spec.check is not None:
                problem = spec.check(value)
                if problem:
                    given = params.get(name, spec.default)
                    raise ValueError(f"parameter {name!r} {problem}, got {given!r}")
            out[name] = value
        cls.check_element(out, ndm, ndf)
        return out

    @classmethod
    def check_element(cls, params: dict, ndm: int, ndf: int) -> None:
        """Cross-parameter checks of one element (raise ``ValueError``); override as needed."""

    @classmethod
    def implausible(cls, params: dict) -> list[str]:
        """Warnings about one element's (checked) parameters that are possible but unlikely to
        be meant; the model logs each with the element's tag."""
        return []

    @classmethod
    def check_geometry(cls, coords: np.ndarray, params: dict) -> None:
        """Checks that need the node coordinates, shape ``(nodes_per_element, ndm)``."""

    @classmethod
    def example(cls, ndm: int) -> tuple[np.ndarray, dict, float]:
        """A typical element for generic tests: node coordinates ``(nodes_per_element, ndm)``,
        parameters, and a displacement scale at which its response is interesting."""
        raise NotImplementedError(f"element type {cls.__name__} provides no example")

    @classmethod
    def example_states(cls, ndm: int) -> list:
        """Trial kinematics ``(u, v)``, each ``(nedof,)``, of the `example` element a little
        away from the type's kinks (contact, closure, stick-slip), where `fem.testing` checks
        the tangent too."""
        return []

    # ----------------------------------------------------------------------- construction
    def __init__(self, tags, params: list[dict], ndm: int, ndf: int):
        self.tags = np.asarray(tags, dtype=np.int64)
        self.n = len(self.tags)
        self.ndm, self.ndf = ndm, ndf
        self.dofs_per_node = len(self.node_dofs(ndm, ndf))
        self.nedof = self.nodes_per_element * self.dofs_per_node
        self.p: dict[str, Any] = {}
        for name, spec in self.params.items():
            values = [prm[name] for prm in params]
            if spec.kind is object or any(v is None for v in values):
                self.p[name] = values
            else:
                self.p[name] = np.array(values, dtype=spec.kind).reshape(self.n, *spec.shape)

    def _filled(self, name: str, fill) -> np.ndarray:
        """Optional parameter `name` as a float array (n,), None values replaced by `fill`."""
        values = self.p[name]
        if isinstance(values, np.ndarray):
            return values.astype(float)
        fill = np.broadcast_to(np.asarray(fill, float), (self.n,))
        return np.array([fill[i] if v is None else v for i, v in enumerate(values)], float)

    def set_domain(self, coords: np.ndarray) -> None:
        """Receive node coordinates, shape ``(n, nodes_per_element, ndm)``."""
        self.coords = np.asarray(coords, dtype=float)

    # --------------------------------------------------------------------------- state
    def begin_step(self, ctx: StepContext) -> None:
        """Receive the context of the step the following ``update`` calls belong to.

        Called whenever the domain sets the trial time (possibly more than once per step, and
        with ``dt = 0`` at the committed time); must not change committed state."""
        self.context = ctx

    def update(self, u: np.ndarray, v: np.ndarray) -> None:
        raise NotImplementedError

    def resisting_force(self) -> np.ndarray:
        raise NotImplementedError

    def tangent_stiffness(self) -> np.ndarray:
        raise NotImplementedError

    def initial_stiffness(self) -> np.ndarray:
        """Stiffness at the start of the analysis: the tangent for linear types; nonlinear
        types must override it (initial-tangent Newton relies on it)."""
        if not self.linear:
            raise NotImplementedError(f"element type {self.type_name!r} is nonlinear and "
                                      "defines no initial_stiffness()")
        return self.tangent_stiffness()

    def mass(self) -> np.ndarray | None:
        return None

    def damping(self) -> np.ndarray | None:
        """dF/dv of the last update, or None when the resisting force is rate independent."""
        return None

    def commit_state(self) -> None:
        pass

    def revert_to_last_commit(self) -> None:
        pass

    def revert_to_start(self) -> None:
        pass

    # ------------------------------------------------------------------------ responses
    def response_components(self) -> dict[str, tuple[str, ...]]:
        """Names of the responses this type reports, each with its component names."""
        return {"force": tuple(f"f{i}" for i in range(self.nedof))}

    #: response -> a function of the group giving its values (the group's own array or a view
    #: of it, flags possibly bool), for responses that need no computing; `get_response` copies
    response_readers: dict = {}

    def get_response(self, name: str) -> np.ndarray:
        """Response `name` of every element, shape ``(n, ncomp)``, for the committed state."""
        read = self.response_readers.get(name)
        if read is not None:
            return np.array(read(self), float)
        if name == "force":
            return self.resisting_force()
        raise KeyError(f"element type {self.type_name!r} has no response {name!r}")

    def response_values(self, name: str) -> np.ndarray:
        """The values of `get_response(name)` for a caller that copies them at once (the
        results writer, every step): those of `response_readers` as they are, uncopied."""
        read = self.response_readers.get(name)
        return self.get_response(name) if read is None else read(self)


def listed(tags, limit: int) -> str:
    """`tags` as "1, 2, 3" (the first `limit`, then "and N more")."""
    tags = [int(t) for t in tags]
    text = ", ".join(map(str, tags[:limit]))
    return text + (f" and {len(tags) - limit} more" if len(tags) > limit else "")
