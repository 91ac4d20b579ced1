"""Figures of studies: for any study, its summary values against the varied parameters; for the
N-gon study, the summary against N and the plan trajectories of FP elements 2 and 3 of bearing
1 inside their restrainer (the paper's Figure 10), one panel per variant."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from fem.plotting import PlotError
from fem.study.ngon import restrainer_gaps

_PANELS = (("overshoot_ratio", "overshoot ratio (peak / dbar)"),
           ("peak_isolator_displacement", "isolator displacement (mm)"),
           ("peak_roof_acceleration", "roof acceleration (g)"),
           ("peak_drift", "drift (mm)"),
           ("peak_base_shear_ratio", "base shear / weight"))


def _split(rows):
    """(N, row) of the complete polygon variants sorted by N, and the circle's row (or None)."""
    done = [r for r in rows if r.status == "complete"]
    polygons = sorted(((int(r.parameters["gaps"]), r) for r in done
                       if r.parameters.get("gaps") != "circle"), key=lambda nr: nr[0])
    circle = next((r for r in done if r.parameters.get("gaps") == "circle"), None)
    return polygons, circle


def ngon_summary(rows) -> Figure:
    """Overshoot ratio and peak responses against the number of gaps N (log 2 axis); the
    circular restrainer as a dashed line, and sec(pi/N), the polygon's largest reach over
    dbar, beside the overshoot ratio."""
    polygons, circle = _split(rows)
    if not polygons and circle is None:
        raise PlotError("the study has no complete variant to plot")
    fig = Figure(figsize=(7.0, 2.3 * len(_PANELS) + 0.6), layout="constrained")
    axes = fig.subplots(len(_PANELS), 1, sharex=True, squeeze=False)[:, 0]
    n = np.array([nr[0] for nr in polygons], dtype=float)
    for ax, (column, label) in zip(axes, _PANELS, strict=True):
        y = np.array([_value(r, column) for _, r in polygons], dtype=float)
        if len(n):
            ax.plot(n, y, "o-", label="N-gon of gaps")
        if circle is not None and _value(circle, column) is not None:
            ax.axhline(_value(circle, column), color="k", ls="--", lw=1, label="circle")
        if column == "overshoot_ratio" and len(n):
            fine = np.geomspace(max(n.min(), 3.0), n.max(), 200)
            ax.plot(fine, 1.0 / np.cos(np.pi / fine), color="0.6", lw=1,
                    label="sec(pi/N): corner of the N-gon")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize="small")
    if len(n):
        axes[-1].set_xscale("log", base=2)
        axes[-1].set_xticks(n, [str(int(x)) for x in n])
    axes[-1].set_xlabel("number of gaps N")
    fig.suptitle("Restrainer polygon against the circle: bidirectional El Centro")
    return fig


def study_summary(rows, title: str = "") -> Figure:
    """The summary values of the complete variants (`rows`), one panel per value, against the
    last varied parameter (the one a grid varies fastest; the variant names when no parameter
    varies), one line per combination of the other varied parameters."""
    done = [r for r in rows if r.status == "complete"]
    columns = list(dict.fromkeys(k for r in done for k in r.values
                                 if r.values[k] is not None))
    if not columns:
        raise PlotError("the study has no complete variant with a summary value to plot")
    names = list(dict.fromkeys(k for r in done for k in r.parameters))
    varied = [p for p in names
              if len({repr(r.parameters.get(p)) for r in done}) > 1]
    x_name = varied[-1] if varied else None
    keys = [r.parameters.get(x_name) for r in done] if x_name else [r.variant for r in done]
    numeric = all(isinstance(k, (int, float)) and not isinstance(k, bool) for k in keys)
    ticks = list(dict.fromkeys(repr(k) for k in keys))
    position = [float(k) if numeric else ticks.index(repr(k)) for k in keys]
    lines: dict[str, list[int]] = {}
    for i, r in enumerate(done):
        label = ", ".join(f"{p}={r.parameters.get(p)!r}" for p in varied[:-1])
        lines.setdefault(label, []).append(i)
    cols = 1 if len(columns) < 4 else 2
    nrows = math.ceil(len(columns) / cols)
    fig = Figure(figsize=(5.0 * cols + 1.0, 2.4 * nrows + 0.8), layout="constrained")
    axes = fig.subplots(nrows, cols, sharex=True, squeeze=False).ravel()
    for ax in axes[len(columns):]:
        ax.set_visible(False)
    for ax, column in zip(axes, columns, strict=False):
        for label, members in lines.items():
            members = sorted(members, key=lambda i: position[i])
            y = [math.nan if _value(done[i], column) is None else _value(done[i], column)
                 for i in members]
            ax.plot([position[i] for i in members], y, "o-", label=label or None)
        ax.set_ylabel(column)
        ax.grid(True, alpha=0.3)
    for ax in axes[max(0, len(columns) - cols):len(columns)]:
        ax.set_xlabel(x_name or "variant")
        if not numeric:
            ax.set_xticks(range(len(ticks)), [t.strip("'") for t in ticks])
    if any(lines):
        axes[0].legend(fontsize="small")
    fig.suptitle(title or "Study summary")
    return fig


def _value(row, column):
    v = row.values.get(column)
    return None if v is None else float(v)


def boundary(gaps, radius: float, axis: float = 0.0) -> np.ndarray:
    """Points (k, 2) of the restrainer outline: the regular N-gon whose inscribed circle has
    `radius` with a gap normal at angle `axis` (rad; vertices at dbar / cos(pi/N) halfway
    between normals, spec section 6), or the circle for ``"circle"``; closed."""
    if gaps == "circle":
        t = np.linspace(0.0, 2.0 * math.pi, 361)
        return radius * np.column_stack([np.cos(t), np.sin(t)])
    n = int(gaps)
    t = axis + (np.arange(n + 1) + 0.5) * 2.0 * math.pi / n
    return radius / math.cos(math.pi / n) * np.column_stack([np.cos(t), np.sin(t)])


def ngon_trajectories(study, names=None) -> Figure:
    """Plan trajectories of FP elements 2 and 3 of bearing 1 (responses ``fp2_displacement_x``
    / ``_y`` and ``fp3_...``) of the variants `names` (default: every complete one) of the
    study file `study` (a `StudyResults`), each inside its restrainer outline."""
    names = names or [r.variant for r in study.rows if r.status == "complete"]
    if not names:
        raise PlotError("the study has no complete variant to plot")
    rows = {r.variant: r for r in study.rows}
    d2, d3 = restrainer_gaps()
    cols = min(3, len(names))
    nrows = math.ceil(len(names) / cols)
    fig = Figure(figsize=(3.2 * cols + 0.4, 3.2 * nrows + 0.6), layout="constrained")
    axes = fig.subplots(nrows, cols, squeeze=False).ravel()
    for ax in axes[len(names):]:
        ax.set_visible(False)
    for ax, name in zip(axes, names, strict=False):
        gaps = rows[name].parameters.get("gaps", name)
        with study.variant(name) as res:
            for element, d, color in ((2, d2, "C0"), (3, d3, "C1")):
                x = res.response(f"fp{element}_displacement_x").values
                y = res.response(f"fp{element}_displacement_y").values
                ax.plot(x, y, color=color, lw=0.7, label=f"FP element {element}")
                outline = boundary(gaps, d)
                ax.plot(outline[:, 0], outline[:, 1], color=color, ls="--", lw=0.8)
        ax.set_aspect("equal")
        ax.set_title("circle" if gaps == "circle" else f"N = {gaps}")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
    axes[0].legend(fontsize="x-small", loc="lower left")
    fig.suptitle("Trajectories of FP elements 2 and 3, bearing 1, inside their restrainers")
    return fig
