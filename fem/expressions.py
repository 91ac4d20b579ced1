"""Named responses as expressions over recorded channels, evaluated in bulk.

A named response declared as an expression instead of a function is evaluated by the results
writer a block of steps at a time: each step copies the raw state the expressions read into a
buffer row (reduced displacements, velocities, accelerations, ground acceleration, the few
reactions and element response components asked for), and each flush turns the block into the
response values with one matrix product (plus the few `hypot` and `abs` of the block)::

    from fem.expressions import accel, disp, hypot, reaction
    drift_x = disp(roof, "ux") - disp(base, "ux")
    model.response("drift_x", drift_x, units="mm")
    model.response("base_shear_ratio", -sum(reaction(g, "ux") for g in ground) / W)
    model.response("roof_acceleration_x", accel(roof, "ux", absolute=True) / 9806.65)
    model.response("drift", hypot(drift_x, disp(roof, "uy") - disp(base, "uy")))

Channels (model units, global axes, as `fem.responses.StateView`): `disp`, `vel`, `accel`
(relative, or ``absolute=True``), `reaction` of one node's DOF, `element` (one component of
an element response) and `energy` (a term of the step's energy balance, `fem.energy`).
Expressions combine by ``+``, ``-``, multiplication and division by numbers, `sum`, `hypot`
and `abs`; anything else is a function (``lambda s: ...``), evaluated per step as before. An
expression is also callable on a `StateView`, giving the same number per step.
"""

from __future__ import annotations

import math
import numbers
import re
from dataclasses import dataclass

import numpy as np

from fem.errors import ModelError
from fem.responses import StateView


@dataclass(frozen=True)
class Channel:
    """One recorded scalar: `quantity` (a nodal quantity, or ``"element"``) of node or element
    `tag`; `dof` the DOF name (nodal), or (response, component) of an element."""

    quantity: str
    tag: int
    dof: object

    def value(self, view) -> float:
        if self.quantity == "element":
            return view.element(self.tag, *self.dof)
        if self.quantity == "energy":
            terms = view.step_info.get("energy")
            return math.nan if terms is None else float(terms[self.dof])
        return view.nodal(self.quantity, self.tag, self.dof)

    def __str__(self) -> str:
        if self.quantity == "element":
            return f"element({self.tag}, {self.dof[0]!r}, {self.dof[1]!r})"
        if self.quantity == "energy":
            return f"energy({self.dof!r})"
        return f"{self.quantity}({self.tag}, {self.dof!r})"


class Function:
    """A nonlinear function (`hypot`, `abs`) of expressions; an atom of an `Expression`."""

    __slots__ = ("name", "args")

    def __init__(self, name: str, args: tuple):
        self.name, self.args = name, args

    def value(self, view) -> float:
        values = [a(view) for a in self.args]
        return math.hypot(*values) if self.name == "hypot" else abs(values[0])

    def block(self, args: list[np.ndarray]) -> np.ndarray:
        if self.name == "hypot":
            return np.hypot(args[0], args[1]) if len(args) == 2 else np.sqrt(
                sum(a * a for a in args))
        return np.abs(args[0])


class Expression:
    """``constant + sum(coefficient * atom)``, an atom being a `Channel` or a `Function`."""

    __slots__ = ("terms", "constant")

    def __init__(self, terms: dict, constant: float = 0.0):
        self.terms, self.constant = terms, float(constant)

    # ------------------------------------------------------------------ arithmetic
    def _combine(self, other, sign: float) -> Expression:
        if isinstance(other, numbers.Real) and not isinstance(other, bool):
            return Expression(dict(self.terms), self.constant + sign * float(other))
        if not isinstance(other, Expression):
            return NotImplemented
        terms = dict(self.terms)
        for atom, c in other.terms.items():
            terms[atom] = terms.get(atom, 0.0) + sign * c
        return Expression(terms, self.constant + sign * other.constant)

    def __add__(self, other):
        return self._combine(other, 1.0)

    __radd__ = __add__  # sum() starts from 0

    def __sub__(self, other):
        return self._combine(other, -1.0)

    def __rsub__(self, other):
        return (-self)._combine(other, 1.0)

    def __mul__(self, factor):
        if not isinstance(factor, numbers.Real) or isinstance(factor, bool):
            if isinstance(factor, Expression):
                raise ModelError("a response expression can be multiplied by a number only "
                                 "(for a product of two responses, declare a function: "
                                 "lambda s: ...)")
            return NotImplemented
        factor = float(factor)
        return Expression({a: c * factor for a, c in self.terms.items()},
                          self.constant * factor)

    __rmul__ = __mul__

    def __truediv__(self, divisor):
        if not isinstance(divisor, numbers.Real) or isinstance(divisor, bool):
            raise ModelError("a response expression can be divided by a number only (for a "
                             "ratio of two responses, declare a function: lambda s: ...)")
        if divisor == 0:
            raise ModelError("a response expression divided by zero")
        return self * (1.0 / float(divisor))

    def __neg__(self):
        return self * -1.0

    def __pos__(self):
        return self

    def __abs__(self):
        return Expression({Function("abs", (self,)): 1.0})

    # ------------------------------------------------------------------ per step
    def __call__(self, view) -> float:
        """The value at the state of `view` (a `fem.responses.StateView`)."""
        value = self.constant
        for atom, c in self.terms.items():
            value += c * atom.value(view)
        return value

    def channels(self) -> list[Channel]:
        """Every channel it reads, inner functions' arguments included (first use order)."""
        out: dict = {}
        for atom in self.terms:
            if isinstance(atom, Channel):
                out[atom] = None
            else:
                for arg in atom.args:
                    out.update(dict.fromkeys(arg.channels()))
        return list(out)

    def __repr__(self) -> str:
        parts = [f"{c:g}*{a}" if isinstance(a, Channel) else f"{c:g}*{a.name}(...)"
                 for a, c in self.terms.items()]
        return " + ".join(parts + ([f"{self.constant:g}"] if self.constant else [])) or "0"


def _dof(dof) -> str:
    if not isinstance(dof, str):
        raise ModelError(f"a response channel needs a DOF name (e.g. 'ux'), got {dof!r}")
    return dof


def _tag(tag, what: str) -> int:
    if isinstance(tag, bool) or not isinstance(tag, numbers.Integral):
        raise ModelError(f"a response channel takes one {what} tag (an integer), got {tag!r}; "
                         "add channels of several with sum(...)")
    return int(tag)


def _channel(quantity: str, tag, dof) -> Expression:
    return Expression({Channel(quantity, _tag(tag, "node"), _dof(dof)): 1.0})


def disp(node, dof) -> Expression:
    """Displacement of `node` along DOF `dof`."""
    return _channel("displacement", node, dof)


def vel(node, dof) -> Expression:
    """Velocity of `node` along DOF `dof`."""
    return _channel("velocity", node, dof)


def accel(node, dof, absolute: bool = False) -> Expression:
    """Acceleration of `node` along `dof`, relative to the ground or (`absolute`) plus the
    ground acceleration on the translations."""
    return _channel("absolute_acceleration" if absolute else "acceleration", node, dof)


def reaction(node, dof) -> Expression:
    """Support reaction of `node` along `dof` (zero where the DOF is not supported)."""
    return _channel("reaction", node, dof)


def element(tag, response: str, component: str) -> Expression:
    """Component `component` of response `response` of element `tag`."""
    if not isinstance(response, str) or not isinstance(component, str):
        raise ModelError(f"element({tag!r}, ...): response and component must be names, got "
                         f"{response!r}, {component!r}")
    return Expression({Channel("element", _tag(tag, "element"), (response, component)): 1.0})


ENERGY_TERMS = ("input", "kinetic", "damping", "elastic", "hysteretic", "residual")
"""The terms of ``step_info["energy"]`` (`fem.energy`), residual = input - the others."""


def energy(term: str) -> Expression:
    """Term `term` (`ENERGY_TERMS`) of the energy balance after the step (`fem.energy`; NaN in
    steps without energy bookkeeping, e.g. a static stage)."""
    if term not in ENERGY_TERMS:
        raise ModelError(f"energy({term!r}): the terms are {', '.join(ENERGY_TERMS)}")
    return Expression({Channel("energy", 0, term): 1.0})


def hypot(*args) -> Expression:
    """sqrt(sum of squares) of expressions (a plan resultant)."""
    if len(args) < 2 or not all(isinstance(a, Expression) for a in args):
        raise ModelError("hypot(...) takes two or more response expressions")
    return Expression({Function("hypot", tuple(args)): 1.0})


def _energy_values(step_info: dict, terms: list) -> list:
    """The energy terms `terms` of a step (its `step_info`; NaN without energy bookkeeping)."""
    energy = step_info.get("energy")
    return [math.nan] * len(terms) if energy is None else [energy[t] for t in terms]


def _capture_code(spans: list, reads: dict, out: str, tag: str) -> tuple[list[str], dict]:
    """The lines copying the segments `reads` names (key -> (size, code, objects)) into their
    `spans` ((start, stop)) of the row `out`, over the names ``d`` (the domain) and ``c``
    (its committed state); and the objects they use, named after `tag` and the segment."""
    lines, names = [], {}
    for k, ((_, code, objects), (a, b)) in enumerate(zip(reads.values(), spans,
                                                              strict=True)):
        for name, obj in objects.items():  # each segment's objects under its own names
            names[f"{tag}{name}{k}"] = obj
            code = re.sub(rf"\b{name}\b", f"{tag}{name}{k}", code)
        lines.append(f"{out}[{a}:{b}] = {code}")
    return lines, names


def _sparse(matrix: np.ndarray):
    """`matrix` (a few nonzeros a column) as CSR: a block times it is a loop over its nonzeros,
    not a BLAS product, which on a loaded machine waits for BLAS's threads (measured on the
    building's block, 1000 x 79 by 79 x 22 at load average 4: 16 ms dense, 0.15 ms sparse)."""
    from fem.scipy_sparse import sp

    return sp.csr_matrix(matrix)


class BulkResponses:
    """Expressions compiled against a domain: `capture` copies one step's raw state into a
    row of a buffer, `evaluate` turns a block of such rows into the values (rows, responses).

    The raw row holds only what some channel needs: the reduced displacements, velocities,
    accelerations (free DOFs), the ground acceleration (ndm), the prescribed displacements and
    velocities, the forces of the element groups at a supported DOF asked for and the factors
    of the load patterns on one (reactions, `_reaction_weights`), and the element components
    and energy terms asked for. Every channel is a fixed weighting of them (a nodal value a row
    of T_f and T_p), so the channels of a block are one product with the matrix
    `_channel_matrix` (raw width, channels).
    """

    def __init__(self, domain, expressions: list[Expression], names: list[str]):
        self.domain = domain
        self.expressions = list(expressions)
        view = StateView(domain)
        channels: dict[Channel, int] = {}
        for name, e in zip(names, self.expressions, strict=True):
            for ch in e.channels():
                if ch not in channels:
                    try:  # a missing node, DOF, element or component: name the response
                        ch.value(view)
                    except ModelError as exc:
                        raise ModelError(f"named response {name!r}: {exc}") from None
                    channels[ch] = len(channels)
        self.channels = list(channels)
        self._compile(view)

    # ------------------------------------------------------------------ compiling
    def _compile(self, view) -> None:
        d = self.domain
        T_f, T_p = d.dofmap.T_f.tocsr(), d.dofmap.T_p.tocsr()
        reduced = {"displacement": "q", "velocity": "qd", "acceleration": "qdd",
                   "absolute_acceleration": "qdd"}
        imposed = bool(d.imposed_vectors)
        # raw segments: key -> (size, code, objects), in the order of the row: `code` is the
        # expression of the values over the domain `d`, its committed state `c` and
        # `objects` (`_capture_code`)
        reads: dict = {}
        for ch in self.channels:
            q = ch.quantity
            if q in reduced:
                name = reduced[q]
                reads[name] = (d.nfree, f"c.{name}", {})
                if q == "absolute_acceleration":
                    reads["ag"] = (d.ndm, "d.committed_ground_acceleration() if c.ag is None "
                                   "else c.ag", {})
                if imposed and q in ("displacement", "velocity"):
                    k = int(q == "velocity")
                    reads["vp" if k else "up"] = (T_p.shape[1],
                                                  f"d.prescribed_values(c.time)[{k}]", {})
        energy_terms = [ch.dof for ch in self.channels if ch.quantity == "energy"]
        if energy_terms:  # the step's energy terms asked for (NaN without bookkeeping)
            reads["energy"] = (len(energy_terms), "values(d.step_info, terms)",
                               {"values": _energy_values, "terms": energy_terms})
        full_index = {ch: int(view._locate_nodal(ch.tag, ch.dof).index)
                      for ch in self.channels if ch.quantity not in ("element", "energy")}
        weights = self._reaction_weights(reads, full_index)
        element_column = self._element_reads(view, reads)
        self._spans, start, offset = [], 0, {}
        self._keys = list(reads)
        for key, (size, _, _) in reads.items():
            offset[key] = start
            self._spans.append((start, start + size))
            start += size
        self.width = start
        self._segments = reads
        lines, names = self.capture_code("out", "")
        names["domain"] = d
        # generated straight-line code: the per-step cost of a results file is this copy
        exec("\n    ".join(["def capture(out):", "d = domain", "c = d.committed", *lines]),
             names)  # noqa: S102 - our own text: slices and names
        self.capture = names["capture"]
        M = np.zeros((self.width, len(self.channels)))
        for j, ch in enumerate(self.channels):
            if ch.quantity == "element":
                key, k = element_column[ch]
                M[offset[key] + k, j] = 1.0
            elif ch.quantity == "energy":  # a NaN term reaches only its own channel (sparse)
                M[offset["energy"] + energy_terms.index(ch.dof), j] = 1.0
            elif ch.quantity == "reaction":
                for key, w in weights:
                    M[offset[key]: offset[key] + len(w), j] = w[:, j]
            else:
                a = full_index[ch]
                row = T_f.getrow(a)
                np.add.at(M[:, j], offset[reduced[ch.quantity]] + row.indices, row.data)
                if imposed and ch.quantity in ("displacement", "velocity"):
                    row = T_p.getrow(a)
                    key = "up" if ch.quantity == "displacement" else "vp"
                    np.add.at(M[:, j], offset[key] + row.indices, row.data)
                if ch.quantity == "absolute_acceleration" and a % d.ndf < d.ndm:
                    M[offset["ag"] + a % d.ndf, j] = 1.0
        self._channel_matrix = _sparse(M)
        self._compile_expressions()

    def capture_code(self, out: str, tag: str) -> tuple[list[str], dict]:
        """`capture` as lines of code (for a caller's generated function, `_capture_code`):
        the raw row into the row named `out`, over the names ``d`` and ``c``."""
        return _capture_code(self._spans, self._segments, out, tag)

    def reads_leading(self, other: BulkResponses) -> bool:
        """Whether this raw row is the first part of `other`'s: the same segments of nodal
        state (reduced vectors, ground acceleration, prescribed values, element forces, load
        factors: none that depends on which channels asked for it), in the same places."""
        n = len(self._keys)
        return n <= len(other._keys) and all(
            key == k and (a, b) == (a2, b2)
            and (key in ("q", "qd", "qdd", "ag", "up", "vp") or key[0] in ("force", "load"))
            for key, k, (a, b), (a2, b2) in zip(self._keys, other._keys, self._spans,
                                                other._spans, strict=False))

    def _reaction_weights(self, reads: dict, full_index: dict) -> list:
        """Reactions as weights of raw segments: the forces of the element groups that touch
        a supported DOF asked for, and the load factors of the patterns loading one.

        ``Domain.reactions``: R = T_p^T (sum of element forces - sum_p s_p(t) F_p) at the
        prescribed DOFs; so each reaction is a fixed weighting of the element forces (each
        group's, raveled as ``Domain.group_dofs``) and of the pattern factors s_p(t). Returns
        [(segment key, weights (segment size, channels))]."""
        d = self.domain
        columns = [j for j, ch in enumerate(self.channels) if ch.quantity == "reaction"]
        if not columns:
            return []
        where = {int(a): i for i, a in enumerate(d.prescribed)}
        T_pc = d.dofmap.T_p.tocsc()
        W = np.zeros((d.nall, len(self.channels)))  # full force DOF -> reaction channel
        for j in columns:
            i = where.get(full_index[self.channels[j]])
            if i is not None:  # else the DOF is not supported: zero
                col = T_pc.getcol(i)
                np.add.at(W[:, j], col.indices, col.data)
        out = []
        for g, (group, idx) in enumerate(zip(d.groups, d.group_dofs, strict=True)):
            w = W[idx.ravel()]
            if np.any(w):
                key = ("force", g)
                # committed forces: finite (a step with others does not converge)
                reads[key] = (idx.size, "group.resisting_force().ravel()", {"group": group})
                out.append((key, w))
        for p, (pattern, _, full) in enumerate(d.load_vectors):
            w = -(full @ W)
            if np.any(w):
                key = ("load", p)
                reads[key] = (1, "series(d.trial.time)", {"series": pattern.series})
                out.append((key, w[None, :]))
        return out

    def _element_reads(self, view, reads: dict) -> dict:
        """One raw segment per (element group, response) asked for: the components of its
        elements that some channel reads. Returns channel -> (segment key, position)."""
        by_read: dict = {}
        for ch in self.channels:
            if ch.quantity == "element":
                group, row, col = view._locate_element(ch.tag, *ch.dof)
                key = ("element", id(group), ch.dof[0])
                by_read.setdefault(key, (group, ch.dof[0], []))[2].append((row, col, ch))
        out = {}
        for key, (group, response, items) in by_read.items():
            ncomp = group.response_values(response).shape[1]
            # positions in the response's (n, ncomp) values raveled; a small response is
            # copied whole (a `take` of the few asked for costs more: 2.6-3.2 against 2.0-2.1
            # us a step, measured between steps of the paper's building)
            flat = np.array([r * ncomp + c for r, c, _ in items], np.int64)
            whole = group.n * ncomp <= max(64, 4 * len(items))
            read = group.response_readers.get(response)  # the type's own: no lookup a step
            objects = {"group": group} | ({"read": read} if read is not None else {
                "values": type(group).response_values, "response": response})
            code = "values(group, response)" if read is None else "read(group)"
            if not whole:
                objects["index"] = flat
            reads[key] = (group.n * ncomp if whole else len(items),
                          code + (".ravel()" if whole else ".take(index)"), objects)
            out.update({ch: (key, int(flat[k]) if whole else k)
                        for k, (_, _, ch) in enumerate(items)})
        return out

    def _compile_expressions(self) -> None:
        """Atoms: the channels, then each function (after the functions it contains); the
        responses are one matrix over the atoms plus constants."""
        col: dict = {ch: j for j, ch in enumerate(self.channels)}
        self._functions: list = []  # (function, [(atom columns, coefficients, constant)])

        def visit(expr: Expression):
            for atom in expr.terms:
                if isinstance(atom, Function) and atom not in col:
                    for arg in atom.args:
                        visit(arg)
                    self._functions.append((atom, [linear(arg) for arg in atom.args]))
                    col[atom] = len(col)

        def linear(expr: Expression):
            return (np.array([col[a] for a in expr.terms], np.int64),
                    np.array(list(expr.terms.values())), expr.constant)

        for e in self.expressions:
            visit(e)
        self._atoms = len(col)
        A = np.zeros((self._atoms, len(self.expressions)))
        for k, e in enumerate(self.expressions):
            for atom, c in e.terms.items():
                A[col[atom], k] += c
        self._response_matrix = _sparse(A)
        self._constants = np.array([e.constant for e in self.expressions])

    # ------------------------------------------------------------------ per step, per block
    # capture(out): copy the raw state (the domain's committed state) into the row
    # `out` (width,); made in `_compile`

    def evaluate(self, raw: np.ndarray) -> np.ndarray:
        """Values (rows, expressions) of the raw rows `raw` (rows, width)."""
        atoms = np.empty((len(raw), self._atoms))
        atoms[:, : len(self.channels)] = raw @ self._channel_matrix
        for j, (function, args) in enumerate(self._functions, len(self.channels)):
            values = [sum((c * atoms[:, k] for k, c in zip(cols.tolist(), coefs.tolist(),
                                                           strict=True)), constant)
                      for cols, coefs, constant in args]
            atoms[:, j] = function.block(values)
        return atoms @ self._response_matrix + self._constants
