"""Closed-form oracle for triple FP bearings, independent of the finite-element code.

Two exact, rate-independent references (spec section 2):
- `LoadingCurve`: the monotonic force-displacement curve from rest, regimes I-V of the paper's
  Table 1, written from the real bearing's parameters;
- `series_response`: the force for any displacement history from the series model (spec
  section 3), each element a play operator of the common force (spring W/Rbar, rigid-plastic
  friction mubar W, rigid stop at +-dbar).

Units: kN, mm. u is the total relative displacement of the bearing (top plate relative to bottom
plate), F the horizontal force that produces it, both positive in the same direction.
"""

from dataclasses import dataclass

import numpy as np
from fem.models.bearings import FrictionLevel, SeriesModel, TripleFPBearing


class OracleError(ValueError):
    """The oracle cannot answer: outside the bearing's capacity or Table 1's assumptions."""


@dataclass(frozen=True)
class LoadingCurve:
    """Exact monotonic loading from rest, the paper's Table 1 (spec section 2), regimes I-V.

    R_eff, mu, d: Reff1..Reff4 (mm), mu1..mu4, d1..d4 (mm) of the real bearing; W (kN).
    Transitions: u* (F = Ff1), u** (F = Ff4), u_dr1 (F = Fdr1), u_dr4 (F = Fdr4) and u_end,
    where the inner slider reaches the restrainer of surface 2 or 3 and the bearing becomes
    rigid. `force` raises OracleError beyond u_end rather than clipping. The formulas hold for
    general Reff and mu but assume the transitions come in this order (checked on construction).
    """

    W: float
    R_eff: tuple[float, float, float, float]
    mu: tuple[float, float, float, float]
    d: tuple[float, float, float, float]

    TRANSITIONS = ("u = 0", "u*", "u**", "u_dr1", "u_dr4", "u_end")

    def __post_init__(self):
        u_bp, F_bp = self.breakpoints
        for k in range(1, len(u_bp)):
            if u_bp[k] < u_bp[k - 1] or F_bp[k] < F_bp[k - 1]:
                raise OracleError(
                    f"Table 1 does not apply to this bearing: {self.TRANSITIONS[k]} "
                    f"(u = {u_bp[k]:.6g} mm, F = {F_bp[k]:.6g} kN) comes before "
                    f"{self.TRANSITIONS[k - 1]} (u = {u_bp[k - 1]:.6g} mm, "
                    f"F = {F_bp[k - 1]:.6g} kN)"
                )

    @classmethod
    def from_bearing(cls, bearing: TripleFPBearing,
                     friction: FrictionLevel = "slow") -> "LoadingCurve":
        """The curve of `bearing` with its mu_slow (default) or mu_fast coefficients."""
        mu = tuple(f.coefficient(friction) for f in bearing.friction)
        return cls(bearing.W, bearing.R_eff, mu, bearing.d)

    @property
    def Ff(self) -> tuple[float, float, float, float]:
        """Friction forces Ff_i = mu_i W (kN), surfaces 1..4."""
        return tuple(m * self.W for m in self.mu)

    @property
    def F_dr1(self) -> float:
        return self.W * self.d[0] / self.R_eff[0] + self.Ff[0]  # spec Table 1 regime III

    @property
    def F_dr4(self) -> float:
        return self.W * self.d[3] / self.R_eff[3] + self.Ff[3]  # spec Table 1 regime IV

    @property
    def F_end(self) -> float:
        """Force at which regime V ends: u2 = d2 or u3 = d3, whichever comes first.

        In regime V the slide plates bear on restrainers 1 and 4, and the inner slider slides on
        surface 2 with F = W d1/Reff1 + W u2/Reff2 + Ff2 (and likewise on 3), so u2 = d2 at
        F = W (d1/Reff1 + d2/Reff2) + Ff2.
        """
        R1, R2, R3, R4 = self.R_eff
        d1, d2, d3, d4 = self.d
        Ff1, Ff2, Ff3, Ff4 = self.Ff
        return min(self.W * (d1 / R1 + d2 / R2) + Ff2, self.W * (d4 / R4 + d3 / R3) + Ff3)

    @property
    def u_star(self) -> float:
        mu1, mu2, mu3, _ = self.mu
        return (mu1 - mu2) * self.R_eff[1] + (mu1 - mu3) * self.R_eff[2]  # Table 1 regime I

    @property
    def u_star2(self) -> float:
        """u** of Table 1 (end of regime II)."""
        R1, _, R3, _ = self.R_eff
        return self.u_star + (self.mu[3] - self.mu[0]) * (R1 + R3)  # Table 1 regime II

    @property
    def u_dr1(self) -> float:
        R1, _, _, R4 = self.R_eff
        return self.u_star2 + (self.F_dr1 - self.Ff[3]) * (R1 + R4) / self.W  # regime III

    @property
    def u_dr4(self) -> float:
        _, R2, _, R4 = self.R_eff
        return self.u_dr1 + (self.F_dr4 - self.F_dr1) * (R2 + R4) / self.W  # regime IV

    @property
    def u_end(self) -> float:
        _, R2, R3, _ = self.R_eff
        return self.u_dr4 + (self.F_end - self.F_dr4) * (R2 + R3) / self.W  # regime V

    @property
    def breakpoints(self) -> tuple[np.ndarray, np.ndarray]:
        """(u, F) at rest (F at u = 0+) and at the five transitions, shape (6,) each."""
        _, R2, R3, _ = self.R_eff
        _, Ff2, Ff3, _ = self.Ff
        u = [0.0, self.u_star, self.u_star2, self.u_dr1, self.u_dr4, self.u_end]
        F = [(Ff2 * R2 + Ff3 * R3) / (R2 + R3), self.Ff[0], self.Ff[3], self.F_dr1,
             self.F_dr4, self.F_end]
        return np.array(u), np.array(F)

    def regime_force(self, regime: int, u):
        """F(u) by the formula of Table 1 regime 1..5 (I..V), whatever the range of u."""
        R1, R2, R3, R4 = self.R_eff
        Ff1, Ff2, Ff3, Ff4 = self.Ff
        W, u = self.W, np.asarray(u, dtype=float)
        inner = Ff2 * R2 + Ff3 * R3
        if regime == 1:
            return W * u / (R2 + R3) + inner / (R2 + R3)
        if regime == 2:
            return W * u / (R1 + R3) + (Ff1 * (R1 - R2) + inner) / (R1 + R3)
        if regime == 3:
            return W * u / (R1 + R4) + (Ff1 * (R1 - R2) + Ff4 * (R4 - R3) + inner) / (R1 + R4)
        if regime == 4:
            return self.F_dr1 + W * (u - self.u_dr1) / (R2 + R4)
        if regime == 5:
            return self.F_dr4 + W * (u - self.u_dr4) / (R2 + R3)
        raise ValueError(f"regime must be 1..5, got {regime}")

    def force(self, u):
        """F (kN) on loading from rest to u (mm), odd in u; F(0) = 0.

        At u = 0 any |F| up to the regime I intercept holds the bearing at rest; 0 is returned.
        Raises OracleError for |u| > u_end: the bearing is rigid there.
        """
        u = np.asarray(u, dtype=float)
        a = np.abs(u)
        if np.any(a > self.u_end * (1 + 1e-12)):
            raise OracleError(f"|u| = {a.max():.6g} mm is beyond the end of regime V at "
                              f"u_end = {self.u_end:.6g} mm; the bearing is rigid there")
        u_bp, _ = self.breakpoints
        regime = np.searchsorted(u_bp[1:-1], a, side="left")
        branches = np.stack([self.regime_force(k, a) for k in range(1, 6)])
        return np.sign(u) * np.take_along_axis(branches, regime[None], axis=0)[0]

    def displacement(self, F):
        """u (mm) on the loading curve at force F (kN): g, the inverse of `force`, odd in F.

        g(F) = 0 for |F| up to the regime I intercept (rigid-plastic start). Raises OracleError
        for |F| > F_end.
        """
        F = np.asarray(F, dtype=float)
        a = np.abs(F)
        if np.any(a > self.F_end * (1 + 1e-12)):
            raise OracleError(f"|F| = {a.max():.6g} kN exceeds F_end = {self.F_end:.6g} kN, the "
                              "force at which the bearing becomes rigid")
        u_bp, F_bp = self.breakpoints
        keep = np.r_[True, np.diff(F_bp) > 0]  # drop empty regimes (e.g. II when mu1 = mu4)
        return np.sign(F) * np.interp(a, F_bp[keep], u_bp[keep])


@dataclass(frozen=True)
class SeriesResponse:
    """Response of the rate-independent series model to a displacement history.

    u (n,) imposed total displacement (mm); F (n,) common force (kN); u_elements (n, m) element
    displacements (mm). path_u, path_F: the exact piecewise-linear path from the first sample
    to the last, with every kink between samples inserted (stiffness changes and the vertical
    segments after reversals), so `loop_energy(path_u, path_F)` is exact.
    """

    u: np.ndarray
    F: np.ndarray
    u_elements: np.ndarray
    path_u: np.ndarray
    path_F: np.ndarray


def _raise_force(u_el, force, target, k, f, d):
    """Raise the common force from `force` until the element displacements sum to `target`.

    Element i follows its play operator u_i = min(d_i, max(u_i_prev, (F - f_i)/k_i)) (spec
    section 2), so u(F) is piecewise linear and nondecreasing, with kinks where an element starts
    (F = k_i u_i_prev + f_i) or reaches its stop (F = k_i d_i + f_i). The smallest F with
    u(F) = target is taken, so a plateau (nothing moving) is crossed only as far as needed.
    Returns F, the new u_el and the kinks (F, u) strictly between `force` and F.
    """
    def moved(F):
        return np.minimum(d, np.maximum(u_el, (np.atleast_1d(F)[:, None] - f) / k))

    kinks = np.unique(np.concatenate(([force], k * u_el + f, k * d + f)))
    kinks = kinks[(kinks >= force) & np.isfinite(kinks)]
    u_kinks = moved(kinks).sum(axis=1)
    j = np.searchsorted(u_kinks, target, side="left")
    if j == 0:
        F = force
    elif j < len(kinks):
        F = kinks[j - 1] + (target - u_kinks[j - 1]) * (kinks[j] - kinks[j - 1]) / (
            u_kinks[j] - u_kinks[j - 1])
    else:
        # Past the last kink only elements without a stop still move; with none, the target is
        # the capacity up to rounding (larger targets were refused by series_response).
        compliance = np.sum(1.0 / k[np.isinf(d)])
        F = kinks[-1] + (target - u_kinks[-1]) / compliance if compliance > 0 else kinks[-1]
    return F, moved(F)[0], kinks[1:j], u_kinks[1:j]


def series_response(model: SeriesModel, u_history,
                    friction: FrictionLevel = "slow") -> SeriesResponse:
    """Force and element displacements of the series model for a displacement history.

    Starts from rest (F = 0, every u_i = 0) and moves to each target of `u_history` (mm) in turn,
    each move being one monotone branch: u(F) = target is solved exactly on the piecewise-linear
    branch (spec section 2, last paragraph). Moves smaller than 1e-12 of the largest |u| are
    holds. `friction` picks mu_slow or mu_fast. Raises OracleError if a target exceeds the total
    capacity (every element at its stop).
    """
    u_history = np.atleast_1d(np.asarray(u_history, dtype=float))
    capacity = model.capacity
    over = np.flatnonzero(np.abs(u_history) > capacity * (1 + 1e-12))
    if over.size:
        i = over[0]
        raise OracleError(f"u_history[{i}] = {u_history[i]:.6g} mm exceeds the total capacity "
                          f"{capacity:.6g} mm of the series model: every element is at its "
                          "stop and the bearing is rigid")
    W = model.W
    k = np.array([W / e.R for e in model.elements])
    f = np.array([e.coefficient(friction) * W for e in model.elements])
    d = np.array([e.d for e in model.elements])
    # With rigid-plastic friction any reversal changes F by 2 mubar W, so a move at the level of
    # rounding must not be read as one: such moves are holds, and the direction of a move comes
    # from the targets, not from the rounded sum of u_el.
    hold = 1e-12 * (1.0 + np.max(np.abs(u_history), initial=0.0))
    u_el, force, previous = np.zeros(len(k)), 0.0, 0.0
    F_out, u_el_out, path_u, path_F = [], [], [], []
    for target in u_history:
        if abs(target - previous) > hold:
            # A falling branch is a rising one in mirrored coordinates.
            s = 1.0 if target > previous else -1.0
            force, u_el, kinks_F, kinks_u = _raise_force(s * u_el, s * force, s * target,
                                                         k, f, d)
            force, u_el = s * force, s * u_el
            if F_out:
                path_F.extend(s * kinks_F)
                path_u.extend(s * kinks_u)
            previous = target
        F_out.append(force)
        u_el_out.append(u_el)
        path_u.append(target)
        path_F.append(force)
    return SeriesResponse(u_history, np.array(F_out), np.array(u_el_out).reshape(-1, len(k)),
                          np.array(path_u), np.array(path_F))


def steady_cycle(model: SeriesModel, amplitude: float, n_points: int = 401,
                 friction: FrictionLevel = "slow") -> SeriesResponse:
    """The loop +A -> -A -> +A after a first loading 0 -> +A (not included in the result).

    Sampled at n_points equally spaced displacements (raised to the next odd number so that -A
    is a sample); the path (`path_u`, `path_F`) is exact whatever n_points.
    """
    if not amplitude > 0:
        raise OracleError(f"amplitude must be positive, got {amplitude}")
    half = max(1, n_points // 2)
    down = np.linspace(amplitude, -amplitude, half + 1)
    return series_response(model, np.concatenate((down, -down[1:])), friction)


def loop_energy(u, F) -> float:
    """Integral of F du along the path (kN mm), trapezoid rule over the samples.

    For a closed loop traversed +A -> -A -> +A it is the energy dissipated per cycle; exact for
    the piecewise-linear `SeriesResponse.path_u/path_F`. On an open path it includes the change
    of stored energy.
    """
    u, F = np.asarray(u, dtype=float), np.asarray(F, dtype=float)
    return float(np.sum(np.diff(u) * (F[1:] + F[:-1]) / 2))
