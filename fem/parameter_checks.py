"""The conditions an input script declares on its parameters (``CHECKS``), e.g.
``{"dt": between(1e-5, 0.1), "gaps": either(one_of("circle"), at_least(2))}``.

A core module, so that scripts in `fem.models.scripts` can declare checks without importing the
script runner (`fem.script.check_value` applies them).
"""

from __future__ import annotations

import math


class Check:
    """A declared condition on a parameter's value (``CHECKS`` of an input script): `ok(value)`
    tells whether a value meets it, `text` says what it asks (``"> 0"``, ``"in [0, 1]"``)."""

    text = ""

    def ok(self, value) -> bool:
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.text})"


class Range(Check):
    """``low <(=) value <(=) high`` (None: no bound); the value must be a number."""

    def __init__(self, low=None, high=None, *, low_open: bool = False, high_open: bool = False):
        for bound in (low, high):
            if bound is not None and (isinstance(bound, bool) or not isinstance(
                    bound, (int, float)) or not math.isfinite(bound)):
                raise TypeError(f"a Range bound must be a finite number or None, got {bound!r}")
        self.low, self.high, self.low_open, self.high_open = low, high, low_open, high_open
        if low is not None and high is not None:
            self.text = (f"in {'(' if low_open else '['}{low:g}, {high:g}"
                         f"{')' if high_open else ']'}")
        elif low is not None:
            self.text = f"{'>' if low_open else '>='} {low:g}"
        elif high is not None:
            self.text = f"{'<' if high_open else '<='} {high:g}"

    def ok(self, value) -> bool:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return False
        lo, hi = self.low, self.high
        return ((lo is None or (value > lo if self.low_open else value >= lo))
                and (hi is None or (value < hi if self.high_open else value <= hi)))


class Choice(Check):
    """One of the given values (compared with their type: 2 is not 2.0 nor True)."""

    def __init__(self, *values):
        if not values:
            raise TypeError("a Choice needs at least one value")
        self.values = values
        self.text = "one of " + ", ".join(repr(v) for v in values)

    def ok(self, value) -> bool:
        return any(type(value) is type(v) and value == v for v in self.values)


class Either(Check):
    """Any of the given checks (``either(one_of("circle"), at_least(2))``): the value passes
    if it passes one of them, each with its own type rule (see `check_value`)."""

    def __init__(self, *checks):
        if not checks or not all(isinstance(c, Check) and not isinstance(c, Either)
                                 for c in checks):
            raise TypeError("either() takes one or more checks (not nested)")
        self.checks = checks
        self.text = " or ".join(c.text for c in checks)

    def ok(self, value) -> bool:
        return any(c.ok(value) for c in self.checks)


def positive() -> Range:
    """``> 0``."""
    return Range(0, low_open=True)


def at_least(low) -> Range:
    """``>= low``."""
    return Range(low)


def greater_than(low) -> Range:
    """``> low``."""
    return Range(low, low_open=True)


def at_most(high) -> Range:
    """``<= high``."""
    return Range(None, high)


def between(low, high) -> Range:
    """``low <= value <= high``."""
    return Range(low, high)


def one_of(*values) -> Choice:
    """Any of `values`."""
    return Choice(*values)


def either(*checks) -> Either:
    """Any value that passes one of `checks`."""
    return Either(*checks)
