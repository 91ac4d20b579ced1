"""Figures of recorded histories (matplotlib, without pyplot: figures go to files).

Three kinds of panel, stacked in one figure: time histories (one panel per history), hysteresis
loops (a force against a deformation) and plan trajectories (Y against X, equal scales). The
histories are `fem.results.History` objects, e.g. from ``Results.series(spec)``.
"""

from __future__ import annotations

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


def time_history(ax, history) -> None:
    ax.plot(history.time, history.values, lw=1.0)
    ax.set_xlabel("time")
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


def figure(histories=(), loops=(), trajectories=(), title: str | None = None) -> Figure:
    """A figure with a panel per history, per (deformation, force) loop and per (x, y)
    trajectory, in that order."""
    panels = ([(time_history, (h,)) for h in histories]
              + [(hysteresis, pair) for pair in loops]
              + [(trajectory, pair) for pair in trajectories])
    if not panels:
        raise PlotError("nothing to plot")
    fig = Figure(figsize=(7.0, min(2.8 * len(panels) + 0.6, 40.0)), layout="constrained")
    for ax, (draw, args) in zip(fig.subplots(len(panels), 1, squeeze=False)[:, 0], panels,
                                strict=True):
        draw(ax, *args)
    if title:
        fig.suptitle(title)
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
