"""Energy balance of a transient analysis (relative energy formulation, Uang & Bertero 1990).

Dotting the equations of motion M a + f_d + F = P - M r a_g with dq and integrating from the
start of the analysis gives

    input = kinetic + damping + elastic + hysteretic

* input: work of the nodal loads and of the effective earthquake force -M r a_g on the relative
  displacements, plus the work of the element forces at moving prescribed DOFs (supports);
* kinetic: 1/2 v^T M v (relative velocities);
* damping: work of the viscous damping force C v (Rayleigh or modal);
* elastic: energy stored in the elements: 1/2 f_e . u_e for linear element types, and
  ``elastic_energy()`` (shape (n,)) for nonlinear types that provide it;
* hysteretic: the rest of the work of the element forces (friction, yielding, rate-dependent
  terms; for nonlinear types without ``elastic_energy()`` it includes their stored energy).

Every term is measured from the state at the start (after gravity: kinetic 0, elastic 0).
Work integrals use the trapezoidal rule over each (sub-)step, 1/2 (f_n + f_{n+1}) . dq, with
the converged forces at both ends (those of the integrator's last unbalance: no assembly after
convergence); for the average-acceleration method this is exact, so the balance error measures
convergence and bookkeeping, while HHT shows its numerical dissipation in it. The balance error
of a run is max_t |input - sum| / max_t |input|. Elastic and hysteretic energy always add up to
the work of the element forces, so the balance cannot see how that work is split: a linear
elastic model must show zero hysteretic energy.

Results files get the terms when the model records them (`record_energy`, before
``session.start``): named responses ``energy_input`` ... ``energy_hysteretic`` and
``energy_residual`` at every step (NaN in steps without energy bookkeeping, e.g. a static
stage). A `fem.transient.TransientAnalysis` keeps the balance when the model records them
(or when asked with ``energy=True``).
"""

from __future__ import annotations

import numpy as np

from fem.expressions import ENERGY_TERMS, energy

TERMS = ENERGY_TERMS[:-1]  # the balance's terms; the last, residual, is what they leave
RESPONSES = {f"energy_{t}": t for t in ENERGY_TERMS}  # response name -> term
_DESCRIPTIONS = {
    "input": "work of the loads and the effective earthquake force (relative energy)",
    "kinetic": "kinetic energy (relative velocities)", "damping": "viscous damping work",
    "elastic": "energy stored in the elements", "hysteretic": "dissipated by the elements",
    "residual": "input - (kinetic + damping + elastic + hysteretic)",
}


def record_energy(model, units: str = "force x length") -> None:
    """Declare the energy terms as named responses of `model` (``energy_input``, ...), so that
    results files store them and transient analyses of the model keep the balance. They are
    expressions (`fem.expressions.energy`): the results writer copies the terms per step and
    stores them a block at a time."""
    for name, term in RESPONSES.items():
        model.response(name, energy(term), units, _DESCRIPTIONS[term])


def records_energy(model) -> bool:
    """Whether `model` records the energy terms (`record_energy`)."""
    return any(name in model.responses for name in RESPONSES)


def stored_energy(domain) -> float:
    """Energy stored in the elements at the trial state (see the module docstring)."""
    total = 0.0
    for group, idx in zip(domain.groups, domain.group_dofs, strict=True):
        if getattr(group, "linear", False):
            total += 0.5 * float(np.einsum("ni,ni->", group.resisting_force(), domain.U[idx]))
        elif hasattr(group, "elastic_energy"):
            total += float(np.sum(group.elastic_energy()))
    return total


def _support_forces(domain) -> np.ndarray:
    """Element forces at the prescribed DOFs (reduced to them through T_p)."""
    return domain.at_prescribed(domain.full_resisting_force())


class EnergyBalance:
    """Accumulates the energy terms step by step; `history` holds one row per recorded step."""

    def __init__(self):
        self.times: list[float] = []
        self.history: list[tuple[float, ...]] = []

    def start(self, domain, forces: dict) -> None:
        """At the start state (after the integrator's start)."""
        self._moving = bool(domain.imposed)
        self._q = domain.trial.q.copy()
        self._up = domain.up.copy()
        self._f = forces
        self._fp = _support_forces(domain) if self._moving else None
        self._kinetic0 = self._kinetic(domain)
        self._elastic0 = stored_energy(domain)
        self._work = {"input": 0.0, "damping": 0.0, "internal": 0.0}
        self.current = dict.fromkeys(TERMS, 0.0)

    @staticmethod
    def _kinetic(domain) -> float:
        return 0.5 * float(domain.trial.qd @ (domain.mass_matrix() @ domain.trial.qd))

    def add(self, domain, forces: dict) -> None:
        """After a converged (sub-)step; `forces` from the integrator's ``step_forces()``."""
        dq = domain.trial.q - self._q
        f0, w = self._f, self._work
        w["input"] += 0.5 * float(dq @ (f0["external"] + forces["external"]))
        w["damping"] += 0.5 * float(dq @ (f0["damping"] + forces["damping"]))
        w["internal"] += 0.5 * float(dq @ (f0["internal"] + forces["internal"]))
        if self._moving:
            dup = domain.up - self._up
            fp = _support_forces(domain)
            support = 0.5 * float(dup @ (self._fp + fp))
            w["input"] += support
            w["internal"] += support
            self._fp = fp
        self._q, self._up, self._f = domain.trial.q.copy(), domain.up.copy(), forces
        elastic = stored_energy(domain) - self._elastic0
        self.current = {
            "input": w["input"],
            "kinetic": self._kinetic(domain) - self._kinetic0,
            "damping": w["damping"],
            "elastic": elastic,
            "hysteretic": w["internal"] - elastic,
        }

    @property
    def residual(self) -> float:
        c = self.current
        return c["input"] - (c["kinetic"] + c["damping"] + c["elastic"] + c["hysteretic"])

    def record(self, time: float) -> None:
        self.times.append(float(time))
        self.history.append(tuple(self.current[k] for k in TERMS) + (self.residual,))

    def arrays(self) -> dict[str, np.ndarray]:
        """``time``, each term, and ``residual`` as arrays over the recorded steps."""
        h = np.array(self.history).reshape(-1, len(TERMS) + 1)
        out = {"time": np.array(self.times)}
        out.update({k: h[:, i] for i, k in enumerate(TERMS)})
        out["residual"] = h[:, -1]
        return out

    @property
    def balance_error(self) -> float:
        """max_t |input - sum of the terms| / max_t |input| over the recorded steps."""
        a = self.arrays()
        if not len(a["time"]):
            return 0.0
        peak = float(np.max(np.abs(a["input"])))
        return float(np.max(np.abs(a["residual"]))) / peak if peak > 0 else 0.0
