"""Figures of recorded histories (matplotlib, without pyplot: figures go to files).

Three kinds of panel, stacked in one figure: time histories (one panel per history), hysteresis
loops (a force against a deformation) and plan trajectories (Y against X, equal scales). The
histories are `fem.results.History` objects, e.g. from ``Results.series(spec)``.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from fem.errors import FEMError

FORMATS = (".png", ".pdf", ".svg")


class PlotError(FEMError):
    """A figure cannot be drawn as asked."""


def _label(h) -> str:
    return f"{h.label} [{h.units}]" if h.units else h.label


def _paired(x, y, what: str):
    if len(x) != len(y) or not np.allclose(x.time, y.time):
        raise PlotError(f"{what}: {x.label} and {y.label} are not recorded at the same steps "
                        f"({len(x)} and {len(y)} rows); take both from recorders with the same "
                        "'every'")
    return np.asarray(x.values, float), np.asarray(y.values, float)


DEFAULT_PANELS = 6  # at most, when `fem plot` is asked for nothing in particular
NOISE = 1e-6  # a response whose peak is below this times the largest of its units: round-off


def main_responses(peaks: dict, limit: int = DEFAULT_PANELS) -> tuple[list[str], list[str]]:
    """The responses `fem plot FILE` draws when asked for nothing: from `peaks` (name ->
    `Peak`, in declaration order), those that are not round-off (a peak above `NOISE` times
    the largest peak of the same units), without a resultant ``NAME`` whose components
    ``NAME_x``, ``NAME_y`` include only one that is not round-off (it is that one's absolute
    value), the first `limit` of them. Returns (drawn, left out)."""
    largest: dict[str, float] = {}
    for p in peaks.values():
        if p.value is not None:
            largest[p.units] = max(largest.get(p.units, 0.0), abs(p.value))

    def real(name):
        p = peaks.get(name)
        return p is not None and p.value is not None and abs(p.value) > NOISE * largest[p.units]

    kept = [n for n in peaks if real(n) and not (
        f"{n}_x" in peaks and f"{n}_y" in peaks and real(f"{n}_x") != real(f"{n}_y"))]
    return kept[:limit], kept[limit:]


def time_history(ax, history, time_label: str = "time") -> None:
    ax.plot(history.time, history.values, lw=1.0)
    ax.set_xlabel(time_label)
    ax.set_ylabel(_label(history))
    ax.grid(True, alpha=0.3)


def hysteresis(ax, deformation, force) -> None:
    x, y = _paired(deformation, force, "hysteresis")
    ax.plot(x, y, lw=1.0)
    ax.set_xlabel(_label(deformation))
    ax.set_ylabel(_label(force))
    ax.grid(True, alpha=0.3)


def trajectory(ax, x_history, y_history) -> None:
    x, y = _paired(x_history, y_history, "trajectory")
    ax.plot(x, y, lw=1.0)
    if len(x):
        ax.plot(x[:1], y[:1], "o", ms=4, label="start")
        ax.legend(loc="best", fontsize="small")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(_label(x_history))
    ax.set_ylabel(_label(y_history))
    ax.grid(True, alpha=0.3)


def figure(histories=(), loops=(), trajectories=(), title: str | None = None,
           time_units: str = "") -> Figure:
    """A figure with a panel per history, per (deformation, force) loop and per (x, y)
    trajectory, in that order; `time_units` (e.g. "s") labels the time axes."""
    label = f"time [{time_units}]" if time_units else "time"
    panels = ([(time_history, (h, label)) for h in histories]
              + [(hysteresis, pair) for pair in loops]
              + [(trajectory, pair) for pair in trajectories])
    if not panels:
        raise PlotError("nothing to plot")
    fig = Figure(figsize=(7.0, min(2.8 * len(panels) + 0.6, 40.0)), layout="constrained")
    for ax, (draw, args) in zip(fig.subplots(len(panels), 1, squeeze=False)[:, 0], panels,
                                strict=True):
        draw(ax, *args)
    if title:
        fig.suptitle("\n".join(textwrap.wrap(title, 80)), fontsize="medium")
    return fig


def save(fig: Figure, path) -> Path:
    """Save `fig` to `path`, a .png, .pdf or .svg file."""
    path = Path(path)
    if path.suffix.lower() not in FORMATS:
        raise PlotError(f"figure file {path}: use one of {', '.join(FORMATS)}")
    try:
        fig.savefig(path, dpi=150)
    except OSError as exc:
        raise PlotError(f"cannot write figure {path}: {exc}") from None
    return path
