"""Viscous damping of a transient analysis: Rayleigh and modal.

The damping force is ``f_d = C v`` (reduced coordinates, v the velocity relative to the
ground); the integrator adds ``f_d`` to the unbalance and ``c_c C`` to the effective tangent.

* `Rayleigh`: ``C = alpha_m M + beta_k K``, with K the stiffness of chosen element groups only
  (so that isolators can be left out), either the initial stiffness or the tangent of the last
  committed state (updated after every step).
* `ModalDamping`: ``C = sum_i 2 zeta_i omega_i (M phi_i)(M phi_i)^T`` for the lowest modes
  (mass-normalized phi of the committed tangent when the analysis starts); modes not included
  get no damping. C is dense over the massive DOFs, so it is kept as a low-rank term and the
  linear solve uses the Sherman-Morrison-Woodbury identity (`LowRankSolver`).

See docs/damping.md for which one the building models use and why.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fem.errors import ModelError
from fem.modal import modal_analysis


class Rayleigh:
    """``C = alpha_m M + beta_k K_groups`` (alpha_m in 1/s, beta_k in s).

    `groups`: element type names whose stiffness enters (None = every group); `stiffness`:
    ``"initial"`` (the groups' initial stiffness) or ``"committed"`` (their tangent at the last
    committed state, updated after every step).
    """

    def __init__(self, alpha_m: float = 0.0, beta_k: float = 0.0, *,
                 groups: Sequence[str] | None = None, stiffness: str = "initial"):
        self.alpha_m, self.beta_k = float(alpha_m), float(beta_k)
        for name, value in (("alpha_m", self.alpha_m), ("beta_k", self.beta_k)):
            if not (math.isfinite(value) and value >= 0):
                raise ModelError(f"Rayleigh damping: {name} must be finite and >= 0, got "
                                 f"{value!r}")
        if stiffness not in ("initial", "committed"):
            raise ModelError(f"Rayleigh damping: stiffness must be 'initial' or 'committed', "
                             f"got {stiffness!r}")
        if isinstance(groups, str):
            groups = (groups,)
        self.groups = None if groups is None else tuple(groups)
        self.stiffness = stiffness

    @classmethod
    def from_ratios(cls, zeta: float, omega_1: float, omega_2: float, **kw) -> Rayleigh:
        """Coefficients giving damping ratio `zeta` at circular frequencies omega_1, omega_2."""
        if not (omega_1 > 0 and omega_2 > 0 and omega_1 != omega_2):
            raise ModelError("Rayleigh damping: two different positive frequencies are needed")
        a = 2 * zeta * omega_1 * omega_2 / (omega_1 + omega_2)
        b = 2 * zeta / (omega_1 + omega_2)
        return cls(a, b, **kw)

    @classmethod
    def stiffness_proportional(cls, zeta: float, period: float, **kw) -> Rayleigh:
        """``beta_k = zeta T / pi``: ratio `zeta` at period `period` (s), growing with frequency."""
        return cls(0.0, zeta * period / math.pi, **kw)

    @classmethod
    def mass_proportional(cls, zeta: float, period: float) -> Rayleigh:
        """``alpha_m = 4 pi zeta / T``: ratio `zeta` at `period`, falling with frequency."""
        return cls(4 * math.pi * zeta / period, 0.0)

    @staticmethod
    def ratio(alpha_m: float, beta_k: float, omega) -> np.ndarray:
        """Damping ratio at circular frequency omega: alpha/(2 omega) + beta omega/2."""
        omega = np.asarray(omega, dtype=float)
        return alpha_m / (2 * omega) + beta_k * omega / 2

    # ------------------------------------------------------------------ analysis protocol
    low_rank = None

    def attach(self, domain) -> None:
        if self.groups is not None:
            known = {g.type_name for g in domain.groups}
            unknown = sorted(set(self.groups) - known)
            if unknown:
                raise ModelError(f"Rayleigh damping: no element group {', '.join(unknown)} in "
                                 f"the model (groups: {', '.join(sorted(known)) or 'none'})")
        self.domain = domain
        self._mass = domain.mass_data()
        kind = "initial" if self.stiffness == "initial" else "tangent"
        self._build(kind)

    def _build(self, kind: str) -> None:
        d = self.domain
        data = self.alpha_m * self._mass
        if self.beta_k:
            data = data + self.beta_k * d.stiffness_data(kind, groups=self.groups)
        self.data = data
        self.matrix = d.matrix(data)

    def commit(self) -> None:
        """After a step: refresh K from the committed tangent (``stiffness="committed"``)."""
        if self.stiffness == "committed" and self.beta_k:
            self._build("tangent")

    def force(self, v: np.ndarray) -> np.ndarray:
        return self.matrix @ v


@dataclass
class LowRankTangent:
    """A matrix K + U diag(w) U^T: `k` CSR, `u` (n, m), `w` (m,)."""

    k: object
    u: np.ndarray
    w: np.ndarray


class ModalDamping:
    """Damping ratio `ratios` (one value, or one per mode) in the lowest `n_modes` modes.

    The modes are those of the committed tangent stiffness and the mass when the analysis
    starts (after gravity, if any); `n_modes` None takes one per massive DOF.
    """

    def __init__(self, ratios, n_modes: int | None = None):
        self.ratios = np.atleast_1d(np.asarray(ratios, dtype=float))
        if self.ratios.ndim != 1 or not np.all(np.isfinite(self.ratios)) or \
                np.any(self.ratios < 0):
            raise ModelError(f"modal damping: ratios must be finite and >= 0, got {ratios!r}")
        if n_modes is None and len(self.ratios) > 1:
            n_modes = len(self.ratios)
        if n_modes is not None and len(self.ratios) not in (1, n_modes):
            raise ModelError(f"modal damping: {len(self.ratios)} ratios for {n_modes} modes")
        self.n_modes = n_modes

    def attach(self, domain) -> None:
        self.domain = domain
        m = domain.mass_matrix()
        n = self.n_modes or int(np.count_nonzero(m.diagonal() > 0))
        result = modal_analysis(domain.model, n)
        shapes = result.shapes.reshape(n, -1)[:, domain.dofmap.free].T  # reduced, (nfree, n)
        self.omega = result.omega
        zeta = np.broadcast_to(self.ratios, (n,))
        self.u = np.asarray(m @ shapes)
        self.w = 2.0 * zeta * result.omega
        self.low_rank = (self.u, self.w)
        self.data = None

    def commit(self) -> None:
        pass

    def force(self, v: np.ndarray) -> np.ndarray:
        return self.u @ (self.w * (self.u.T @ v))


class LowRankSolver:
    """Solves (K + U diag(w) U^T) x = b with the factorization of K (Woodbury identity).

    Wraps a `fem.linsolve.LinearSolver`; a plain matrix is passed straight through.
    """

    def __init__(self, base):
        self.base = base
        self.label = getattr(base, "label", None)
        self._key = None

    @property
    def factorizations(self) -> int:
        return self.base.factorizations

    def reset(self) -> None:
        self.base.reset()
        self._key = None

    def solve(self, k, b: np.ndarray) -> np.ndarray:
        if not isinstance(k, LowRankTangent):
            return self.base.solve(k, b)
        y = self.base.solve(k.k, b)
        key = (self.base.factorizations, id(k.u), k.w.tobytes())
        if key != self._key:  # K was refactorized, or the low-rank term changed
            z = self.base.solve(k.k, k.u)
            small = np.eye(len(k.w)) + k.w[:, None] * (k.u.T @ z)
            self._z, self._small, self._key = z, small, key
        return y - self._z @ np.linalg.solve(self._small, k.w * (k.u.T @ y))
