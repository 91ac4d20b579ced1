"""Time series and load patterns.

A `LoadPattern` holds nodal loads and imposed nodal displacements, all scaled by the pattern's
time series: load(t) = series(t) * reference value. In a static analysis "time" is the load
factor (pseudo-time) advanced by the integrator; in a transient analysis it is time in seconds.
Imposed displacements turn their DOFs into prescribed DOFs (like OpenSees ``sp`` constraints).
"""

from __future__ import annotations

import math

import numpy as np


class TimeSeries:
    """A scalar function of time, vectorized: ``series(t)`` for a float or an array."""

    def __call__(self, t):
        raise NotImplementedError

    def derivative(self, t):
        """d(series)/dt, used to give imposed displacements a consistent velocity."""
        h = 1e-7 * max(1.0, abs(float(np.max(np.abs(t)))))
        return (self(t + h) - self(t - h)) / (2 * h)


class Constant(TimeSeries):
    def __init__(self, factor: float = 1.0):
        self.factor = float(factor)

    def __call__(self, t):
        if isinstance(t, float):  # one time: every step of an analysis asks
            return self.factor
        return self.factor * np.ones_like(np.asarray(t, dtype=float))

    def derivative(self, t):
        return np.zeros_like(np.asarray(t, dtype=float))


class Linear(TimeSeries):
    """factor * t (the usual series of a static load-controlled analysis)."""

    def __init__(self, factor: float = 1.0):
        self.factor = float(factor)

    def __call__(self, t):
        return self.factor * np.asarray(t, dtype=float)

    def derivative(self, t):
        return self.factor * np.ones_like(np.asarray(t, dtype=float))


class Ramp(TimeSeries):
    """factor * min(t / rise, 1) for t >= 0: a load applied over `rise` and then held."""

    def __init__(self, rise: float, factor: float = 1.0):
        if not rise > 0:
            raise ValueError(f"Ramp rise time must be positive, got {rise!r}")
        self.rise, self.factor = float(rise), float(factor)

    def __call__(self, t):
        return self.factor * np.clip(np.asarray(t, dtype=float) / self.rise, 0.0, 1.0)

    def derivative(self, t):
        t = np.asarray(t, dtype=float)
        return np.where((t >= 0) & (t < self.rise), self.factor / self.rise, 0.0)


class Path(TimeSeries):
    """Piecewise-linear interpolation of (times, values); zero outside unless `hold`."""

    def __init__(self, times, values, factor: float = 1.0, hold: bool = False):
        self.times = np.asarray(times, dtype=float)
        self.values = np.asarray(values, dtype=float)
        if self.times.ndim != 1 or self.times.shape != self.values.shape or len(self.times) < 2:
            raise ValueError("Path needs 1-D times and values of the same length (at least 2)")
        if np.any(np.diff(self.times) <= 0):
            raise ValueError("Path times must be strictly increasing")
        self.factor, self.hold = float(factor), hold

    def __call__(self, t):
        if self.hold:
            left, right = self.values[0], self.values[-1]
        else:
            left = right = 0.0
        return self.factor * np.interp(t, self.times, self.values, left=left, right=right)


class Sine(TimeSeries):
    """amplitude * sin(2 pi (t - t_start) / period + phase) for t_start <= t <= t_end."""

    def __init__(self, period: float, amplitude: float = 1.0, phase: float = 0.0,
                 t_start: float = 0.0, t_end: float = math.inf):
        if not period > 0:
            raise ValueError(f"Sine period must be positive, got {period!r}")
        self.period, self.amplitude, self.phase = float(period), float(amplitude), float(phase)
        self.t_start, self.t_end = float(t_start), float(t_end)

    def _active(self, t):
        return (t >= self.t_start) & (t <= self.t_end)

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        w = 2 * math.pi / self.period
        return np.where(self._active(t), self.amplitude * np.sin(w * (t - self.t_start)
                                                                  + self.phase), 0.0)

    def derivative(self, t):
        t = np.asarray(t, dtype=float)
        w = 2 * math.pi / self.period
        return np.where(self._active(t), self.amplitude * w * np.cos(w * (t - self.t_start)
                                                                      + self.phase), 0.0)


class LoadPattern:
    """Nodal loads and imposed displacements scaled by one time series.

    Created by `Model.pattern`; `load` and `impose` take DOF names as keywords, e.g.
    ``pattern.load(5, fz=-50.0)`` or ``pattern.impose(5, ux=1.0)``.
    """

    def __init__(self, name, series: TimeSeries, model):
        self.name, self.series, self._model = name, series, model
        self.loads: dict[int, np.ndarray] = {}
        self.imposed: dict[tuple[int, int], float] = {}

    def load(self, node: int, **components: float) -> LoadPattern:
        """Add a nodal load; keywords ``fx, fy, fz, mx, my, mz`` (2D: ``fx, fy, mz``)."""
        values = self._model._component_values(f"load on node {node}", components, force=True)
        self._model._require_node(node, f"load in pattern {self.name!r}")
        vec = self.loads.setdefault(node, np.zeros(self._model.ndf))
        for comp, value in values.items():
            vec[comp] += value
        self._model._changed(loads_only=True)
        return self

    def impose(self, node: int, **components: float) -> LoadPattern:
        """Impose displacements (reference values times the series); keywords are DOF names."""
        values = self._model._component_values(f"imposed displacement on node {node}",
                                               components, force=False)
        self._model._require_node(node, f"imposed displacement in pattern {self.name!r}")
        for comp in values:
            self._model._require_free_dof(node, comp, f"imposed displacement in pattern "
                                          f"{self.name!r}", may_be=("imposed",))
        for comp, value in values.items():
            self.imposed[(node, comp)] = self.imposed.get((node, comp), 0.0) + value
        self._model._changed()
        return self
