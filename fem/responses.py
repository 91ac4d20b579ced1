"""Named derived responses, and the view of the committed state that recorders read.

A named response is a scalar function of the committed state that a model declares::

    model.response("roof_drift", lambda s: s.disp(3, "ux") - s.disp(1, "ux"), units="mm")
    model.response("base_shear_ratio", lambda s: -s.reaction([1, 2], "ux").sum() / W)

The function receives a `StateView` `s` of the domain after a committed step and returns a
number. A `limit` (e.g. a bearing's displacement capacity) is the magnitude beyond which the
value is physically meaningless: the results writer warns once when a step passes it. Names are
restricted to `SAFE_NAME_TEXT`. Results files store every named response at every committed step, at
``/responses/<name>`` with its ``units`` (see docs/results.md). Responses are stored in the
model's `ResponseSet` (``model.responses``); declaring one does not change the model.

`StateView` gives nodal values by node tag and DOF name in model units: displacements, velocities,
relative or absolute accelerations (relative + ground acceleration on the translations; see
``Domain.ground_acceleration``), and support reactions (internal force minus applied load,
static part, as ``Domain.reactions``); and element responses by element tag.
"""

from __future__ import annotations

import functools
import math
import re
import weakref
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from fem.errors import FEMError, ModelError


class ResponseError(FEMError):
    """A named response could not be evaluated (its function raised or returned a non-number)."""


SAFE_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.\-]{0,63}\Z")
SAFE_NAME_TEXT = ("1 to 64 characters among letters, digits, '_', '.', '-', not starting with "
                  "'.' or '-'")


def is_safe_name(name) -> bool:
    """Whether `name` is usable as an HDF5 path component and a file name on every OS."""
    return isinstance(name, str) and SAFE_NAME.match(name) is not None


def check_name(name, what: str) -> str:
    """A recorder or response name: `SAFE_NAME_TEXT` (no path separator of any OS)."""
    if not is_safe_name(name):
        raise ModelError(f"{what} name must be {SAFE_NAME_TEXT}, got {name!r}")
    return name


@dataclass(frozen=True)
class Response:
    """A named scalar response: ``function(StateView) -> float`` in `units`."""

    name: str
    function: Callable
    units: str = ""
    description: str = ""
    limit: float | None = None

    def evaluate(self, view: StateView) -> float:
        try:
            value = self.function(view)
            if isinstance(value, float):
                return value
            return float(np.asarray(value, dtype=float).item())
        except Exception as exc:
            raise ResponseError(f"named response {self.name!r} at time {view.time:g}: "
                                f"{type(exc).__name__}: {exc}") from exc


class ResponseSet:
    """The named responses of a model, in declaration order."""

    def __init__(self):
        self._items: dict[str, Response] = {}

    def add(self, name: str, function: Callable, units: str = "",
            description: str = "", limit: float | None = None) -> Response:
        check_name(name, "response")
        if name in self._items:
            raise ModelError(f"named response {name!r} already exists")
        if not callable(function):
            raise ModelError(f"named response {name!r}: function must be callable, got "
                             f"{type(function).__name__}")
        if not isinstance(units, str) or not isinstance(description, str):
            raise ModelError(f"named response {name!r}: units and description must be strings")
        if limit is not None:
            try:
                limit = float(limit)
            except (TypeError, ValueError):
                limit = math.nan
            if not limit > 0:
                raise ModelError(f"named response {name!r}: limit must be a positive number "
                                 "or None")
        self._items[name] = Response(name, function, units, description, limit)
        return self._items[name]

    def __iter__(self) -> Iterator[Response]:
        return iter(self._items.values())

    def __len__(self) -> int:
        return len(self._items)

    def __contains__(self, name) -> bool:
        return name in self._items

    def __getitem__(self, name: str) -> Response:
        return self._items[name]


_element_index: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
# domain -> where a nodal or element value lies: (tags, dof) -> index into the full nodal
# vector, (tag, response, component) -> (group, row, column); see StateView.nodal, element
_lookups: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_MISSING = object()


def element_locations(domain) -> dict[int, tuple[object, int]]:
    """Element tag -> (its group, its row in the group), cached per domain."""
    index = _element_index.get(domain)
    if index is None:
        index = {int(t): (g, i) for g in domain.groups for i, t in enumerate(g.tags)}
        _element_index[domain] = index
    return index


ENTRY_LIMIT = 8
"""Single nodal values a view computes from the reduced state before it computes full nodal
vectors (and takes the values from them): a few values cost less that way."""
_REDUCED = ("displacement", "velocity", "acceleration", "absolute_acceleration")


class _Entry(NamedTuple):
    """One DOF of the full nodal vector: its `index`, and the (coefficient, column) terms of
    its rows of T_f and T_p, in the order of the product (U = T_f q + T_p u_p)."""

    index: int
    free: tuple
    prescribed: tuple


def _entry_of(domain, a: int) -> _Entry:
    from fem.assembler import operator  # scipy and numba: not for `fem info`

    rows = []
    for t in (domain.dofmap.T_f, domain.dofmap.T_p):
        row = operator(t[a])  # the product's own CSR order (duplicates summed, sorted)
        rows.append(tuple(zip(row.data.tolist(), row.indices.tolist(), strict=True)))
    return _Entry(a, *rows)


class StateView:
    """The committed state of `domain`, full nodal vectors computed once on first use.

    Nodal accessors take one node tag (returning a float, or the node's ndf values without
    `dof`) or a sequence of tags (returning an array). DOF names are the model's (``"ux"``...).
    Where a node's DOF or an element's component lies is found once per domain and kept.
    """

    def __init__(self, domain):
        self.domain = domain
        self.time = float(domain.committed.time)
        self.step_info = dict(domain.step_info)
        self._cache: dict = {}
        self._shared: dict = {}
        self._entries = 0  # single values computed from the reduced state (see nodal)

    @functools.cached_property
    def _lookup(self) -> dict:
        """Where node DOFs and element components lie in `domain` (kept per domain; found on
        a view's first use: a view that only copies the raw state needs none)."""
        return _lookups.setdefault(self.domain, {})

    def shared(self, key, function: Callable):
        """``function(self)``, evaluated once per view under the hashable `key`: for named
        responses that need the same value (e.g. the components of a plan resultant)."""
        out = self._shared.get(key, _MISSING)
        if out is _MISSING:
            out = self._shared[key] = function(self)
        return out

    # ------------------------------------------------------------------ full vectors (nall,)
    def full(self, quantity: str) -> np.ndarray:
        """Full nodal vector (n_nodes * ndf,) of ``displacement``, ``velocity``,
        ``acceleration``, ``absolute_acceleration`` or ``reaction``."""
        out = self._cache.get(quantity)
        if out is None:
            out = self._cache[quantity] = self._compute(quantity)
        return out

    def _compute(self, quantity: str) -> np.ndarray:
        d, c = self.domain, self.domain.committed
        if quantity in ("displacement", "velocity"):
            reduced = c.q if quantity == "displacement" else c.qd
            if not d.imposed_vectors:  # the prescribed values are zero
                return d.full_vector(reduced)
            up, vp = d.prescribed_values(self.time)
            return d.full_vector(reduced, up if quantity == "displacement" else vp)
        if quantity == "acceleration":
            return d.full_vector(c.qdd)
        if quantity == "absolute_acceleration":
            ag = getattr(d, "ground_acceleration", None)
            out = self.full("acceleration").reshape(-1, d.ndf).copy()
            if ag is not None:
                out[:, : d.ndm] += np.asarray(ag, dtype=float)[None, :]
            return out.ravel()
        if quantity == "reaction":
            return d.reactions()
        raise ModelError(f"unknown nodal quantity {quantity!r} (use {', '.join(NODAL)})")

    # ------------------------------------------------------------------ nodal values
    def node_rows(self, tags: Sequence[int]) -> np.ndarray:
        index = self.domain.node_index
        try:
            return np.array([index[int(t)] for t in tags], dtype=np.int64)
        except KeyError as exc:
            raise ModelError(f"node {exc.args[0]} does not exist") from None

    def dof_columns(self, dofs: Sequence[str]) -> np.ndarray:
        model = self.domain.model
        return np.array([model._dof_index(d, "nodal response", force=True) for d in dofs],
                        dtype=np.int64)

    def nodal(self, quantity: str, tags, dof: str | None = None):
        """`quantity` at node(s) `tags`, DOF `dof` (or every DOF of the node)."""
        try:
            where = self._lookup.get((tags, dof))
        except TypeError:  # unhashable tags (a list, an array)
            where = None
        if where is None:
            where = self._locate_nodal(tags, dof)
        if type(where) is not _Entry:
            return self.full(quantity)[where]  # a new array
        if (quantity in _REDUCED and quantity not in self._cache
                and self._entries < ENTRY_LIMIT):
            self._entries += 1
            return self._entry(quantity, where)
        return float(self.full(quantity)[where.index])

    def _entry(self, quantity: str, entry: _Entry) -> float:
        """Entry `entry` of the full vector of `quantity` from the few reduced values it
        depends on, summed as the full product sums them (`fem.assembler.SparseMap`, row by
        row from 0.0, prescribed part added after), so the same number."""
        d, c = self.domain, self.domain.committed
        reduced = c.q if quantity == "displacement" else c.qd if quantity == "velocity" \
            else c.qdd
        value = 0.0
        for coef, j in entry.free:
            value += coef * reduced.item(j)
        if quantity in ("displacement", "velocity") and d.imposed_vectors and entry.prescribed:
            values = d.prescribed_values(self.time)[quantity == "velocity"]
            part = 0.0
            for coef, j in entry.prescribed:
                part += coef * values.item(j)
            value += part
        elif quantity == "absolute_acceleration" and entry.index % d.ndf < d.ndm:
            ag = getattr(d, "ground_acceleration", None)
            if ag is not None:
                value += float(ag[entry.index % d.ndf])
        return value

    def _locate_nodal(self, tags, dof):
        """Where DOF `dof` (or every DOF) of node(s) `tags` lies: an `_Entry` for one node's
        DOF, else an array of indices into the full vector, of the accessor's shape."""
        single = isinstance(tags, int | np.integer) or np.ndim(tags) == 0
        key = (np.asarray(tags).item() if single else tuple(tags), dof)
        where = self._lookup.get(key)
        if where is None:
            ndf = self.domain.ndf
            starts = self.node_rows(key[:1] if single else key[0]) * ndf
            if dof is None:
                where = starts[:, None] + np.arange(ndf)
            else:
                where = starts + self.dof_columns([dof])[0]
            if single:
                where = where[0] if dof is None else _entry_of(self.domain, int(where[0]))
            self._lookup[key] = where
        return where

    def disp(self, tags, dof: str | None = None):
        return self.nodal("displacement", tags, dof)

    def vel(self, tags, dof: str | None = None):
        return self.nodal("velocity", tags, dof)

    def accel(self, tags, dof: str | None = None, absolute: bool = False):
        return self.nodal("absolute_acceleration" if absolute else "acceleration", tags, dof)

    def reaction(self, tags, dof: str | None = None):
        return self.nodal("reaction", tags, dof)

    # ------------------------------------------------------------------ element values
    def group_response(self, group, name: str) -> np.ndarray:
        """Response `name` of every element of `group`, shape (n, ncomp), cached."""
        key = (id(group), name)
        out = self._cache.get(key)
        if out is None:
            out = self._cache[key] = np.asarray(group.get_response(name))
        return out

    def element(self, tag: int, response: str, component: str | None = None):
        """Response `response` of element `tag`: its component values, or one by name."""
        try:
            group, row, col = self._lookup[tag, response, component]
        except (KeyError, TypeError):  # first use
            group, row, col = self._locate_element(tag, response, component)
        values = self.group_response(group, response)
        return values[row].copy() if col is None else float(values[row, col])

    def _locate_element(self, tag, response: str, component: str | None):
        """(group, row, column of `component` or None) of element `tag`'s `response`."""
        try:
            group, row = element_locations(self.domain)[int(tag)]
        except KeyError:
            raise ModelError(f"element {tag} does not exist") from None
        components = group.response_components()
        if response not in components:
            raise ModelError(f"element {tag} ({group.type_name}) has no response {response!r} "
                             f"(it reports {', '.join(components)})")
        col = None
        if component is not None:
            names = components[response]
            if component not in names:
                raise ModelError(f"element {tag} response {response!r} has no component "
                                 f"{component!r} (components: {', '.join(names)})")
            col = names.index(component)
        where = self._lookup[int(tag), response, component] = group, row, col
        return where


NODAL = ("displacement", "velocity", "acceleration", "absolute_acceleration", "reaction")
