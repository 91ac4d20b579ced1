"""Recorders: which nodal and element responses to keep from every committed step.

A recorder is any object with ``record(domain)``; analysis drivers call it after every committed
step (see `fem.analysis`). `NodeRecorder` and `ElementRecorder` name a set of nodes or elements
and the quantities to sample, every step or every `every`-th step (the `every`-th, 2 `every`-th,
... committed step of each analysis stage). Used on their own they keep their samples in memory
(`data`, `time`); given to a `fem.results.ResultsWriter` they are streamed into an HDF5 file
instead (one dataset per quantity, shape (rows, items, components); docs/results.md).

Nodal quantities, in model units and global axes, per DOF (``ux``, ``uy``, ...):
``displacement``, ``velocity``, ``acceleration`` (relative to the ground),
``absolute_acceleration`` (relative + ground acceleration on the translations) and
``reaction`` (support reactions, zero at unsupported DOFs). Element responses are whatever the
element type reports (`ElementGroup.response_components`), e.g. forces, deformations and
internal state such as a sliding or gap status.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fem.errors import ModelError
from fem.responses import NODAL, StateView, check_name, element_locations


@dataclass(frozen=True)
class Layout:
    """What one recorded quantity holds per row: `tags` (items,), `components`, `dtype`."""

    tags: np.ndarray
    components: tuple[str, ...]
    dtype: np.dtype

    @property
    def shape(self) -> tuple[int, int]:
        return len(self.tags), len(self.components)


def storage_dtype(values: np.ndarray) -> np.dtype:
    """float64 for real values, int8 for flags (bool), int64 for other integers."""
    kind = np.asarray(values).dtype.kind
    return np.dtype({"b": np.int8, "i": np.int64, "u": np.int64}.get(kind, np.float64))


class Recorder:
    """Base class: a named set of quantities sampled every `every`-th committed step."""

    kind = "?"

    def __init__(self, name: str, every: int = 1):
        self.name = check_name(name, "recorder")
        if isinstance(every, bool) or not isinstance(every, (int, np.integer)) or every < 1:
            raise ModelError(f"recorder {name!r}: every must be a positive integer, got "
                             f"{every!r}")
        self.every = int(every)
        self._calls = 0
        self.skipped_last = False
        self._bound = None
        self.time: list[float] = []
        self._samples: dict[str, list[np.ndarray]] = {}

    # ------------------------------------------------------------------ subclass interface
    def _bind(self, domain) -> dict[str, Layout]:
        raise NotImplementedError

    def _sample(self, view: StateView) -> dict[str, np.ndarray]:
        raise NotImplementedError

    # ------------------------------------------------------------------ used by writers
    def layouts(self, domain) -> dict[str, Layout]:
        """The quantities recorded and their layout, checked against `domain`."""
        if self._bound is None or self._bound[0] is not domain:
            layouts = self._bind(domain)
            if self._bound is not None and not _same(self._bound[1], layouts):
                raise ModelError(f"recorder {self.name!r}: the model changed what it records "
                                 "(nodes, elements or components) after recording started")
            self._bound = (domain, layouts)
        return self._bound[1]

    def restart(self) -> None:
        """Count steps from zero again (at the start of an analysis stage)."""
        self._calls = 0
        self.skipped_last = False

    def due(self) -> bool:
        """Count one committed step; True when this one is to be recorded."""
        self._calls += 1
        self.skipped_last = self._calls % self.every != 0
        return not self.skipped_last

    def sample(self, view: StateView) -> dict[str, np.ndarray]:
        """Each quantity's values at the state of `view`, shape (items, components)."""
        layouts = self.layouts(view.domain)
        return {q: np.asarray(v, dtype=layouts[q].dtype)
                for q, v in self._sample(view).items()}

    # ------------------------------------------------------------------ in memory
    def record(self, domain) -> None:
        """Sample into memory (when used directly as an analysis recorder)."""
        if self.due():
            view = StateView(domain)
            for q, v in self.sample(view).items():
                self._samples.setdefault(q, []).append(v)
            self.time.append(view.time)

    @property
    def data(self) -> dict[str, np.ndarray]:
        """Samples kept in memory: quantity -> array (rows, items, components)."""
        return {q: np.stack(v) for q, v in self._samples.items()}


def _same(a: dict[str, Layout], b: dict[str, Layout]) -> bool:
    return a.keys() == b.keys() and all(
        np.array_equal(a[q].tags, b[q].tags) and a[q].components == b[q].components
        for q in a)


class NodeRecorder(Recorder):
    """Nodal `quantities` (see the module docstring) at `nodes` (default: every node) for
    DOFs `dofs` (names; default: every DOF of the model)."""

    kind = "node"

    def __init__(self, name: str, quantities=("displacement",), nodes=None, dofs=None,
                 every: int = 1):
        super().__init__(name, every)
        quantities = (quantities,) if isinstance(quantities, str) else tuple(quantities)
        bad = [q for q in quantities if q not in NODAL]
        if bad or not quantities:
            raise ModelError(f"node recorder {name!r}: unknown quantity {bad[0] if bad else ''!r}"
                             f" (use {', '.join(NODAL)})")
        self.quantities = quantities
        self.nodes = None if nodes is None else [int(n) for n in np.atleast_1d(nodes)]
        self.dofs = None if dofs is None else ((dofs,) if isinstance(dofs, str) else tuple(dofs))

    def _bind(self, domain):
        model = domain.model
        tags = domain.node_tags if self.nodes is None else np.array(self.nodes, np.int64)
        missing = [int(t) for t in tags if int(t) not in domain.node_index]
        if missing:
            raise ModelError(f"node recorder {self.name!r}: node {missing[0]} does not exist")
        dofs = model.dof_names if self.dofs is None else self.dofs
        for d in dofs:
            if d not in model.dof_names:
                raise ModelError(f"node recorder {self.name!r}: unknown DOF {d!r} (this model "
                                 f"has {', '.join(model.dof_names)})")
        rows = np.array([domain.node_index[int(t)] for t in tags], dtype=np.int64)
        cols = np.array([model.dof_names.index(d) for d in dofs], dtype=np.int64)
        self._where = rows[:, None] * domain.ndf + cols[None, :]  # into the full vectors
        layout = Layout(np.asarray(tags, np.int64).copy(), tuple(dofs), np.dtype(np.float64))
        return {q: layout for q in self.quantities}

    def _sample(self, view):
        return {q: view.full(q)[self._where] for q in self.quantities}


class ElementRecorder(Recorder):
    """Element `responses` (default: every response the type reports) of `elements` (tags;
    default: every element of `type_name`). One recorder covers one element type."""

    kind = "element"

    def __init__(self, name: str, elements=None, type_name: str | None = None, responses=None,
                 every: int = 1):
        super().__init__(name, every)
        self.elements = None if elements is None else [int(e) for e in np.atleast_1d(elements)]
        self.type_name = type_name
        self.responses = (None if responses is None
                          else ((responses,) if isinstance(responses, str) else tuple(responses)))

    def _group(self, domain):
        what = f"element recorder {self.name!r}"
        if self.elements is not None:
            where = element_locations(domain)
            missing = [e for e in self.elements if e not in where]
            if missing:
                raise ModelError(f"{what}: element {missing[0]} does not exist")
            types = sorted({where[e][0].type_name for e in self.elements})
            if len(types) > 1 or (self.type_name and types != [self.type_name]):
                raise ModelError(f"{what}: elements {self.elements} are of type(s) "
                                 f"{', '.join(types)}; one recorder records one element type"
                                 + (f" ({self.type_name!r} asked)" if self.type_name else ""))
            return where[self.elements[0]][0]
        if self.type_name is None:
            types = sorted(domain.group_by_type)
            if len(types) != 1:
                raise ModelError(f"{what}: the model has element types {', '.join(types) or 'none'}"
                                 "; give type_name or elements")
            return domain.group_by_type[types[0]]
        if self.type_name not in domain.group_by_type:
            raise ModelError(f"{what}: the model has no element of type {self.type_name!r} "
                             f"(it has {', '.join(sorted(domain.group_by_type)) or 'none'})")
        return domain.group_by_type[self.type_name]

    def _bind(self, domain):
        group = self._group(domain)
        self.bound_type = group.type_name
        tags = group.tags if self.elements is None else np.array(self.elements, np.int64)
        where = element_locations(domain)
        self._rows = np.array([where[int(t)][1] for t in tags], dtype=np.int64)
        available = group.response_components()
        names = tuple(available) if self.responses is None else self.responses
        layouts = {}
        for r in names:
            if r not in available:
                raise ModelError(f"element recorder {self.name!r}: element type "
                                 f"{group.type_name!r} has no response {r!r} (it reports "
                                 f"{', '.join(available)})")
            values = np.asarray(group.get_response(r))
            if values.shape != (group.n, len(available[r])):
                raise ModelError(f"element type {group.type_name!r}: response {r!r} has shape "
                                 f"{values.shape}, expected {(group.n, len(available[r]))}")
            layouts[r] = Layout(np.asarray(tags, np.int64).copy(), tuple(available[r]),
                                storage_dtype(values))
        return layouts

    def _sample(self, view):
        group = view.domain.group_by_type[self.bound_type]
        return {r: view.group_response(group, r)[self._rows] for r in self.layouts(view.domain)}


def element_recorders(model, every: int = 1) -> list[ElementRecorder]:
    """One `ElementRecorder` of every response per element type of `model`, named after it."""
    types = sorted({rec.type_name for rec in model.elements.values()})
    return [ElementRecorder(t, type_name=t, every=every) for t in types]
