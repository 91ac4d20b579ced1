"""Triple friction pendulum bearings: real properties and their series-model parameters.

A triple FP bearing (Fenz & Constantinou 2008, Earthquake Spectra 24(4):1011-1028) has four
concave sliding surfaces, numbered 1 (bottom concave plate) to 4 (top concave plate); 2 and 3
are the inner recesses of the slide plates around the inner slider (spec section 1). The paper
models it as single FP elements in series (spec section 3, the paper's Figure 2 and Table 2);
`series_parameters` converts the real properties into those elements.

Units: kN, mm, s. Friction rates in s/mm. Displacements and forces are horizontal, positive in
the direction of loading; capacities are magnitudes (an element's stop is at +-d).
"""

import math
import warnings
from dataclasses import dataclass
from typing import Literal

import numpy as np

FrictionLevel = Literal["slow", "fast"]


class BearingError(ValueError):
    """Invalid bearing or series-model parameters; the message names the parameter."""


class NotAdaptiveWarning(UserWarning):
    """The bearing is outside the fully adaptive configuration of spec section 1."""


class ImplausibleGeometryWarning(UserWarning):
    """A surface's displacement capacity exceeds its effective radius: no real bearing."""


def _check(ok: bool, message: str) -> None:
    if not ok:
        raise BearingError(message)


@dataclass(frozen=True)
class SurfaceFriction:
    """Velocity-dependent friction of one sliding interface (spec eq. 12).

    mu(v) = mu_fast - (mu_fast - mu_slow) exp(-rate |v|), v in mm/s, `rate` (the paper's a)
    in s/mm. Single-valued friction is mu_slow = mu_fast, rate = 0 (`SurfaceFriction.single`).
    """

    mu_slow: float
    mu_fast: float
    rate: float

    def __post_init__(self):
        for name in ("mu_slow", "mu_fast", "rate"):
            object.__setattr__(self, name, _number(name, getattr(self, name)))
        for name in ("mu_slow", "mu_fast"):
            mu = getattr(self, name)
            _check(0.0 <= mu < 1.0, f"{name} must be in [0, 1), got {mu}")
        _check(
            self.mu_slow <= self.mu_fast,
            f"mu_slow must not exceed mu_fast, got mu_slow = {self.mu_slow} > "
            f"mu_fast = {self.mu_fast}",
        )
        _check(0.0 <= self.rate < math.inf, f"rate must be finite and >= 0, got {self.rate}")

    @classmethod
    def single(cls, mu: float) -> "SurfaceFriction":
        """Single-valued (velocity-independent) friction coefficient mu."""
        return cls(mu, mu, 0.0)

    @property
    def is_single_valued(self) -> bool:
        return self.mu_slow == self.mu_fast

    def coefficient(self, level: FrictionLevel = "slow") -> float:
        """mu_slow or mu_fast: the rate-independent friction used by closed forms."""
        return _coefficient(self, level)

    def mu(self, v):
        """Friction coefficient at sliding velocity v (mm/s, scalar or array), spec eq. 12."""
        return self.mu_fast - (self.mu_fast - self.mu_slow) * np.exp(-self.rate * np.abs(v))


def _coefficient(friction, level: FrictionLevel) -> float:
    if level not in ("slow", "fast"):
        raise BearingError(f"friction level must be 'slow' or 'fast', got {level!r}")
    return friction.mu_slow if level == "slow" else friction.mu_fast


def _number(name: str, x) -> float:
    """`x` as a float; text (even "0.05") and bools are refused, as `fp_link` refuses them."""
    if isinstance(x, (str, bytes, bool, np.bool_)):
        raise BearingError(f"{name} must be a number, got {x!r}")
    try:
        return float(x)
    except (TypeError, ValueError):
        raise BearingError(f"{name} must be a number, got {x!r}") from None


def _positive(name: str, x) -> float:
    value = _number(name, x)
    _check(0.0 < value < math.inf, f"{name} must be positive and finite, got {x!r}")
    return value


def _four_positive(name: str, values) -> tuple[float, float, float, float]:
    values = tuple(values)
    _check(len(values) == 4, f"{name} must have 4 values (surfaces 1..4), got {len(values)}")
    return tuple(_positive(f"{name}[{i}] (surface {i + 1})", x) for i, x in enumerate(values))


@dataclass(frozen=True)
class TripleFPBearing:
    """A triple FP bearing from its real properties (spec section 1).

    R_eff: effective radii Reff1..Reff4 = R_i - h_i (mm); friction: SurfaceFriction of surfaces
    1..4; d: displacement capacities d1..d4 (mm), the relative displacement on each surface at
    which its restrainer is touched; W: vertical load (kN), required because friction and
    pendulum stiffness scale with it and no default suits every bearing.

    Construction raises `BearingError` for impossible values and warns `NotAdaptiveWarning` when
    the fully adaptive assumptions (a)-(d) of spec section 1 fail (`failed_assumptions`). The
    less adaptive case mu1 = mu4 is accepted without a warning.
    """

    R_eff: tuple[float, float, float, float]
    friction: tuple[SurfaceFriction, SurfaceFriction, SurfaceFriction, SurfaceFriction]
    d: tuple[float, float, float, float]
    W: float

    def __post_init__(self):
        object.__setattr__(self, "R_eff", _four_positive("R_eff", self.R_eff))
        object.__setattr__(self, "d", _four_positive("d", self.d))
        friction = tuple(self.friction)
        _check(len(friction) == 4, f"friction must have 4 values (surfaces 1..4), got "
               f"{len(friction)}")
        for i, f in enumerate(friction):
            _check(isinstance(f, SurfaceFriction), f"friction[{i}] (surface {i + 1}) must be a "
                   f"SurfaceFriction, got {type(f).__name__}")
        object.__setattr__(self, "friction", friction)
        object.__setattr__(self, "W", _positive("W", self.W))
        beyond = [f"d{i + 1} = {d:g} mm > Reff{i + 1} = {r:g} mm"
                  for i, (d, r) in enumerate(zip(self.d, self.R_eff, strict=True)) if d > r]
        if beyond:  # the slider would turn past 57 degrees on its surface
            warnings.warn(f"implausible triple FP bearing geometry: displacement capacity beyond "
                          f"the effective radius ({'; '.join(beyond)})",
                          ImplausibleGeometryWarning, stacklevel=3)
        failed = self.failed_assumptions()
        if failed:
            warnings.warn(
                "triple FP bearing is outside the fully adaptive configuration (Fenz & "
                "Constantinou 2008, 'Input parameters to the series model', conditions (a)-(d)): "
                + "; ".join(failed)
                + ". The series model (the paper's Figure 2 and Table 2) was derived for that "
                "configuration and may not represent this bearing.",
                NotAdaptiveWarning,
                stacklevel=3,
            )

    @property
    def capacity(self) -> float:
        """Total displacement capacity d1 + d2 + d3 + d4 (mm), top relative to bottom."""
        return sum(self.d)

    def failed_assumptions(self) -> list[str]:
        """The assumptions (a)-(d) of spec section 1 that this bearing violates (empty if none).

        (b)-(d) are checked with mu_slow and, for velocity-dependent friction, with mu_fast too;
        (b) is read as mu2 = mu3 < mu1 <= mu4 so that the less adaptive mu1 = mu4 passes.
        """
        R1, R2, R3, R4 = self.R_eff
        d1, d2, d3, d4 = self.d
        failed = []
        if not (math.isclose(R2, R3) and math.isclose(R1, R4) and R2 < R1):
            failed.append(f"(a) Reff2 = Reff3 < Reff1 = Reff4 fails with R_eff = {self.R_eff}")
        levels = ["slow"] if all(f.is_single_valued for f in self.friction) else ["slow", "fast"]
        for level in levels:
            mu1, mu2, mu3, mu4 = (f.coefficient(level) for f in self.friction)
            at = f" (mu_{level})"
            if not (math.isclose(mu2, mu3) and mu2 < mu1 <= mu4):
                failed.append(f"(b) mu2 = mu3 < mu1 <= mu4 fails with mu = "
                              f"{(mu1, mu2, mu3, mu4)}{at}")
            if not d2 > (mu1 - mu2) * R2:
                failed.append(f"(c) d2 > (mu1 - mu2) Reff2 = {(mu1 - mu2) * R2:.4g} mm fails "
                              f"with d2 = {d2:.4g} mm{at}")
            if not d3 > (mu4 - mu3) * R3:
                failed.append(f"(c) d3 > (mu4 - mu3) Reff3 = {(mu4 - mu3) * R3:.4g} mm fails "
                              f"with d3 = {d3:.4g} mm{at}")
            if not d1 > (mu4 - mu1) * R1:
                failed.append(f"(d) Ff4 < Fdr1, i.e. d1 > (mu4 - mu1) Reff1 = "
                              f"{(mu4 - mu1) * R1:.4g} mm, fails with d1 = {d1:.4g} mm{at}")
        return failed


def paper_bearing(friction: Literal["single", "fast", "velocity"] = "single",
                  W: float = 50.0, friction_factor: float = 1.0) -> TripleFPBearing:
    """The tested bearing of Fenz & Constantinou (2008), Table 3 (spec section 4).

    Reff1 = Reff4 = 435 mm, Reff2 = Reff3 = 53 mm; d1 = d4 = 64 mm, d2 = d3 = 19 mm.
    friction="single": mu1 = 0.02, mu2 = mu3 = 0.01, mu4 = 0.06 (the slow values);
    friction="fast": constant at the fast values, 0.04, 0.02, 0.02, 0.13 (what a surface sliding
    faster than ~30 mm/s has; the constant-friction case that El Centro x 2.15 does not drive
    past the bearing's capacity, unlike the slow values);
    friction="velocity": 0.02-0.04, 0.01-0.02 (2 and 3), 0.06-0.13, a = 0.10 s/mm everywhere.
    `friction_factor` multiplies every coefficient, slow and fast (a property modification
    factor: the upper- and lower-bound bearings of a design study, ASCE 7 section 17.2.8.4).
    """
    f = float(friction_factor)
    if not (math.isfinite(f) and f > 0):
        raise BearingError(f"friction_factor must be a positive number, got {friction_factor!r}")
    slow_fast = {i: (f * slow, f * fast) for i, (slow, fast) in
                 {1: (0.02, 0.04), 2: (0.01, 0.02), 3: (0.01, 0.02), 4: (0.06, 0.13)}.items()}
    if friction in ("single", "fast"):
        surfaces = tuple(SurfaceFriction.single(slow if friction == "single" else fast)
                         for slow, fast in slow_fast.values())
    elif friction == "velocity":
        surfaces = tuple(SurfaceFriction(slow, fast, 0.10) for slow, fast in slow_fast.values())
    else:
        raise BearingError(f"friction must be 'single', 'fast' or 'velocity', got {friction!r}")
    return TripleFPBearing(R_eff=(435.0, 53.0, 53.0, 435.0), friction=surfaces,
                           d=(64.0, 19.0, 19.0, 64.0), W=W)


@dataclass(frozen=True)
class SeriesElement:
    """One single FP element of the series model (spec section 3, the paper's Table 2).

    A linear spring W/R, in parallel with rigid-plastic friction mu(v) W (spec eq. 12 with
    mu_slow, mu_fast, rate in s/mm) and a rigid stop at +-d (mm; math.inf for unlimited).
    `surfaces` names what it represents: (2, 3) the inner slider on surfaces 2 and 3 together,
    (1,) surface 1, (4,) surface 4, (1, 4) surfaces 1 and 4 together (two-element model).
    """

    mu_slow: float
    mu_fast: float
    rate: float
    R: float
    d: float
    surfaces: tuple[int, ...]

    def __post_init__(self):
        SurfaceFriction(self.mu_slow, self.mu_fast, self.rate)
        _check(0.0 < self.R < math.inf, f"R (Rbar) must be positive and finite, got {self.R}")
        _check(self.d > 0.0, f"d (dbar) must be positive or math.inf, got {self.d}")

    def coefficient(self, level: FrictionLevel = "slow") -> float:
        """mu_slow or mu_fast: the rate-independent friction used by closed forms."""
        return _coefficient(self, level)

    def stop_force(self, W: float, level: FrictionLevel = "slow") -> float:
        """Force at which the element reaches its stop (spec eq. 1); inf if unlimited."""
        return W * self.d / self.R + self.coefficient(level) * W  # spec eq. 1


@dataclass(frozen=True)
class SeriesModel:
    """Series elements carrying a common force, displacements adding; W in kN."""

    W: float
    elements: tuple[SeriesElement, ...]

    @property
    def capacity(self) -> float:
        """Total displacement (mm) at which every element is at its stop; inf if unlimited."""
        return sum(e.d for e in self.elements)


def series_parameters(
    bearing: TripleFPBearing,
    inner_capacity: Literal["limited", "unlimited"] = "limited",
    combine_outer: bool = True,
) -> SeriesModel:
    """Series-model parameters from the real bearing (spec section 3 table).

    Three elements in the general case: el. 1 = surfaces 2+3 (mubar1 = mu2 = mu3,
    Rbar1 = Reff2 + Reff3, abar1 = (a2 + a3)/4), el. 2 = surface 1 (mu1, Rbar2 = Reff1 - Reff2,
    dbar2 = d1 Rbar2/Reff1, abar2 = a1 Reff1/Rbar2), el. 3 = surface 4 (mu4, Rbar3 = Reff4 -
    Reff3, dbar3 = d4 Rbar3/Reff4, abar3 = a4 Reff4/Rbar3). dbar1 = (d1+d2+d3+d4) - (dbar2+dbar3)
    with inner_capacity="limited" (the series model's total capacity equals the bearing's),
    math.inf with "unlimited" (the paper's Table 3 choice). If mu2 != mu3 (not adaptive; the
    bearing warned) mubar1 is the Reff-weighted mean, the intercept of Table 1 regime I.

    With combine_outer, when surfaces 1 and 4 have the same friction law, reach their restrainers
    at the same force (d1/Reff1 = d4/Reff4, so Fdr1 = Fdr4) and slide with equal friction
    (a1 Reff1 = a4 Reff4, since their velocities are in the ratio Reff1 : Reff4), elements 2 and 3
    always move together and merge into one (spec section 3, last paragraph): mu1,
    Rbar = Reff1 + Reff4 - Reff2 - Reff3, dbar = dbar2 + dbar3 = d1 Rbar/Reff1 (so that eq. 1
    gives Fdr1), abar = a1 Reff1/Rbar. If mu1 = mu4 but d1/Reff1 != d4/Reff4, one outer surface
    reaches its restrainer first (regime IV), which needs the two elements kept apart.
    """
    R1, R2, R3, R4 = bearing.R_eff
    d1, d2, d3, d4 = bearing.d
    f1, f2, f3, f4 = bearing.friction
    _check(R1 > R2 and R4 > R3, f"the series model needs Reff1 > Reff2 and Reff4 > Reff3 "
           f"(Rbar2, Rbar3 of the paper's Table 2), got R_eff = {bearing.R_eff}")
    _check(inner_capacity in ("limited", "unlimited"),
           f"inner_capacity must be 'limited' or 'unlimited', got {inner_capacity!r}")
    d_outer = (d1 * (R1 - R2) / R1, d4 * (R4 - R3) / R4)
    d_inner = sum(bearing.d) - sum(d_outer) if inner_capacity == "limited" else math.inf

    def weighted(name):
        return (getattr(f2, name) * R2 + getattr(f3, name) * R3) / (R2 + R3)

    inner = SeriesElement(weighted("mu_slow"), weighted("mu_fast"), (f2.rate + f3.rate) / 4,
                          R2 + R3, d_inner, (2, 3))
    if (combine_outer and f1.mu_slow == f4.mu_slow and f1.mu_fast == f4.mu_fast
            and math.isclose(d1 / R1, d4 / R4) and math.isclose(f1.rate * R1, f4.rate * R4)):
        R_outer = R1 + R4 - R2 - R3
        outer = SeriesElement(f1.mu_slow, f1.mu_fast, f1.rate * R1 / R_outer, R_outer,
                              sum(d_outer), (1, 4))
        return SeriesModel(bearing.W, (inner, outer))
    el2 = SeriesElement(f1.mu_slow, f1.mu_fast, f1.rate * R1 / (R1 - R2), R1 - R2, d_outer[0],
                        (1,))
    el3 = SeriesElement(f4.mu_slow, f4.mu_fast, f4.rate * R4 / (R4 - R3), R4 - R3, d_outer[1],
                        (4,))
    return SeriesModel(bearing.W, (inner, el2, el3))
