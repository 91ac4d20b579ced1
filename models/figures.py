"""Figures of the paper's validations, drawn over the closed-form oracle (matplotlib, Agg).

`figure5` runs the displacement-controlled test at the paper's five amplitudes and draws each
loop over its closed form (`fem.models.loops`; the README's Figure 5 look-alike)::

    python -m fem.models.figures docs/figure5.png

The building figures (the paper's Figures 7-10) are drawn from a results file of
`shear_building.py` (or `shear_building_ode.py`): `building_figures` writes the hysteresis (F/W
against the isolation displacement), the roof acceleration and drift histories and, for a
bidirectional run, the plan trajectories of FP elements 2 and 3 inside their N-gon of gaps with
the true circle of radius dbar::

    python -m fem.models.figures building demo.h5 docs/building
"""

from __future__ import annotations

import sys

import numpy as np
from fem.models.loops import axes_loop
from fem.models.scripts.cyclic_test import LoopRecorder, apply_weight, build, cycle_analysis

AMPLITUDES = (1.2, 25.0, 75.0, 115.0, 140.0)  # mm, the paper's Figure 5


def cyclic_loop(amplitude: float, friction: str = "single", steps_per_cycle: int = 400):
    """Run the cyclic test (two cycles, no results file); returns (u, F/W, series)."""
    period = 10.0
    model, series, _ = build(amplitude, friction, "series", period, "bouc_wen")
    loop = LoopRecorder(model)
    apply_weight(model)
    cycle_analysis(model, friction, [loop]).analyze(2 * period, period / steps_per_cycle)
    return np.array(loop.u), np.array(loop.f), series


def figure5(path, amplitudes=AMPLITUDES) -> None:
    """The five loops of the paper's Figure 5, each over its closed form."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(amplitudes), figsize=(3.2 * len(amplitudes), 3.2))
    for ax, amplitude in zip(np.atleast_1d(axes), amplitudes, strict=True):
        u, f, series = cyclic_loop(amplitude)
        axes_loop(ax, u, f, series, f"{amplitude:g} mm")
    np.atleast_1d(axes)[0].legend(fontsize=7, loc="upper left")
    fig.suptitle("Displacement-controlled test of the paper's bearing (single-valued friction)",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def building_figures(results, prefix) -> list[str]:
    """The paper's Figures 7-10 from the results file `results` of the building; writes
    ``PREFIX_hysteresis.png``, ``PREFIX_histories.png`` and, when the run moved in both
    directions, ``PREFIX_trajectories.png``; returns the paths."""
    from fem.models.bearings import paper_bearing, series_parameters
    from fem.models.isolated_building import ngon_radius

    import fem.results

    plt = _pyplot()
    with fem.results.open(results) as res:
        params = res.parameters
        h = {n: res.series(n) for n in res.responses}
    direction = params.get("direction", "x")
    axes_of = ("x", "y") if direction == "xy" else (direction,)
    written = []

    fig, axes = plt.subplots(1, len(axes_of), figsize=(4.6 * len(axes_of), 3.8), squeeze=False)
    for ax, a in zip(axes[0], axes_of, strict=True):
        ax.plot(h[f"isolator_displacement_{a}"].values, h[f"isolator_force_ratio_{a}"].values,
                color="C0", lw=0.8)
        ax.set_xlabel(f"isolator displacement {a.upper()} (mm)")
        ax.set_ylabel("total bearing shear / weight")
        ax.grid(alpha=0.3)
    fig.suptitle("Hysteresis of the isolation system (cf. the paper's Figure 7)", fontsize=10)
    fig.tight_layout()
    written.append(f"{prefix}_hysteresis.png")
    fig.savefig(written[-1], dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for ax, name, units in ((axes[0], "roof_acceleration", "g"), (axes[1], "drift", "mm")):
        for a in axes_of:
            series = h[f"{name}_{a}"]
            ax.plot(series.time, series.values, lw=0.7, label=a.upper())
        ax.set_ylabel(f"{name.replace('_', ' ')} ({units})")
        ax.grid(alpha=0.3)
        if len(axes_of) > 1:
            ax.legend(fontsize=8)
    axes[1].set_xlabel("time (s)")
    fig.suptitle("Roof absolute acceleration and drift (cf. the paper's Figures 8 and 9)",
                 fontsize=10)
    fig.tight_layout()
    written.append(f"{prefix}_histories.png")
    fig.savefig(written[-1], dpi=110)
    plt.close(fig)

    if direction == "xy":
        series = series_parameters(paper_bearing(params.get("friction", "velocity")),
                                   inner_capacity="unlimited")
        dbar = next(e.d for e in series.elements if e.surfaces == (1,))
        gaps = params.get("gaps") or 8
        theta = np.linspace(0, 2 * np.pi, 721)
        fig, axes = plt.subplots(1, 2, figsize=(9, 4.6))
        for ax, k in zip(axes, (2, 3), strict=True):
            ax.plot(h[f"fp{k}_displacement_x"].values, h[f"fp{k}_displacement_y"].values,
                    color="C0", lw=0.6, label="trajectory")
            if gaps != "circle":
                r = ngon_radius(theta, int(gaps), dbar)
                ax.plot(r * np.cos(theta), r * np.sin(theta), color="C3", lw=1.2,
                        label=f"{gaps} gaps")
            ax.plot(dbar * np.cos(theta), dbar * np.sin(theta), "k--", lw=0.8,
                    label=f"circle, dbar = {dbar:.1f} mm")
            ax.set_aspect("equal")
            ax.set_title(f"FP element {k} (surface {1 if k == 2 else 4})", fontsize=9)
            ax.set_xlabel("X (mm)")
            ax.set_ylabel("Y (mm)")
            ax.grid(alpha=0.3)
        axes[0].legend(fontsize=7, loc="lower left")
        fig.suptitle("Plan trajectories of FP elements 2 and 3 (cf. the paper's Figure 10)",
                     fontsize=10)
        fig.tight_layout()
        written.append(f"{prefix}_trajectories.png")
        fig.savefig(written[-1], dpi=110)
        plt.close(fig)
    return written


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "building":
        if len(sys.argv) != 4:
            sys.exit("usage: python -m fem.models.figures building RESULTS.h5 PREFIX")
        print("\n".join(building_figures(sys.argv[2], sys.argv[3])))
    else:
        figure5(sys.argv[1] if len(sys.argv) > 1 else "figure5.png")
