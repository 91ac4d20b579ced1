"""Figures of a suite study (`fem study plot` of a `fem study suite` file): the scaled spectra
(each pair, their mean, the target, the period range), the peak responses per bound, and, with
``--scales``, the fraction of pairs labelled limit or failed against the scale."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from fem.plotting import PlotError
from fem.study.summary import fragility, suite_record, summarize, variant_labels

PREFERRED = ("isolator_displacement", "roof_acceleration", "drift", "base_shear_ratio")
PLOT_PERIODS = np.round(np.arange(0.1, 5.001, 0.05), 4)


def suite_figure(study) -> Figure:
    """The suite study `study` (a `StudyResults`) as one figure."""
    from fem import spectrum
    from fem.groundmotion import read_at2
    from fem.study.suite import Target

    record = suite_record(study)
    items = variant_labels(study)
    summary = summarize(study)
    responses = [n for n in PREFERRED if any(f"peak_{n}" in it.row.values for it in items)]
    if not responses:
        responses = list(dict.fromkeys(k[5:] for it in items for k in it.row.values))[:4]
    scales = record.get("scales")
    panels = 1 + len(responses) + (1 if scales else 0)
    fig = Figure(figsize=(7.5, 3.0 * panels), layout="constrained")
    axes = fig.subplots(panels, 1, squeeze=False)[:, 0]

    ax = axes[0]
    combine = record.get("combine", "rotd100")
    scaled = []
    for name, entry in record["entries"].items():
        motions = [read_at2(entry["x"])] + ([read_at2(entry["y"])] if entry["y"] else [])
        values = spectrum.peaks(motions, PLOT_PERIODS, record.get("damping", 0.05))
        s = values[0] if len(values) == 1 else (values[2] if combine == "rotd100"
                                                else np.hypot(values[0], values[1]))
        scaled.append(record["factors"][name] * s)
        ax.plot(PLOT_PERIODS, scaled[-1], lw=0.8, alpha=0.7, label=name)
    ax.plot(PLOT_PERIODS, np.mean(scaled, axis=0), "k-", lw=2.0, label="suite mean")
    if record.get("target"):
        t = record["target"]
        target = Target(t["text"], tuple(t["periods_s"]), tuple(t["sa_g"]), tuple(t["code"]))
        inside = PLOT_PERIODS if target.code else PLOT_PERIODS[
            (PLOT_PERIODS >= t["periods_s"][0]) & (PLOT_PERIODS <= t["periods_s"][-1])]
        ax.plot(inside, target(inside), "r--", lw=1.8, label="target")
    lo, hi = record["period_range"][:2]
    if lo is not None and hi > lo:
        ax.axvspan(lo, hi, color="0.85", zorder=0, label=f"range {lo:g}-{hi:g} s")
    ax.set_xlabel("period T (s)")
    ax.set_ylabel(f"scaled {combine} Sa (g)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="x-small", ncol=2)

    bounds = list(record.get("bounds", {}))
    colors = {"ok": "tab:green", "limit": "tab:orange", "failed": "tab:red"}
    for ax, name in zip(axes[1:1 + len(responses)], responses, strict=False):
        for i, bound in enumerate(bounds):
            mine = [it for it in items if it.about.get("bound") == bound
                    and it.row.values.get(f"peak_{name}") is not None]
            y = [abs(it.row.values[f"peak_{name}"]) for it in mine]
            x = i + np.linspace(-0.2, 0.2, len(y)) if len(y) > 1 else [i] * len(y)
            ax.scatter(x, y, c=[colors.get(it.label, "0.5") for it in mine], s=18)
            if y:
                ax.hlines(np.mean(y), i - 0.3, i + 0.3, colors="k", lw=2)
        ax.set_xticks(range(len(bounds)), [f"{b} ({record['bounds'][b]:g})" for b in bounds])
        ax.set_ylabel(f"peak |{name}|")
        ax.grid(True, axis="y", alpha=0.3)
    if responses:
        axes[1].set_title("each run (green ok, orange limit, red failed) and the mean (bar)",
                          fontsize="small")
    if scales:
        ax = axes[-1]
        for bound, per in fragility(summary).items():
            xs = [float(s) for s in per]
            ax.plot(xs, [np.nan if f is None else f for f in per.values()], "o-", label=bound)
        ax.set_xlabel("scale (times each pair's factor)")
        ax.set_ylabel("fraction limit or failed")
        ax.set_ylim(-0.05, 1.05)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
    if not items:
        raise PlotError("the suite study has no variant to plot")
    fig.suptitle(f"Suite study: {len(record['entries'])} pairs, {len(items)} runs")
    return fig
