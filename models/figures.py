"""Figures of the paper's validations, drawn over the closed-form oracle (matplotlib, Agg).

`plot_loop` draws one force-displacement loop over the exact loop of the rate-independent
series model (`fem.models.oracle.series_response`) for the same displacement history; `figure5`
runs the displacement-controlled test at the paper's five amplitudes and draws them all (the
README's Figure 5 look-alike)::

    python -m fem.models.figures docs/figure5.png
"""

from __future__ import annotations

import sys

import numpy as np
from fem.models.oracle import series_response

AMPLITUDES = (1.2, 25.0, 75.0, 115.0, 140.0)  # mm, the paper's Figure 5


def _axes_loop(ax, u, f, series, title):
    u, f = np.asarray(u, float), np.asarray(f, float)
    exact = series_response(series, u)
    ax.plot(exact.path_u, exact.path_F / series.W, color="0.6", lw=3, label="closed form")
    ax.plot(u, f, color="C3", lw=1.0, label="fem (Figure 4 assembly)")
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("displacement (mm)")
    ax.set_ylabel("F / W")
    ax.grid(alpha=0.3)


def plot_loop(u, f, series, path, title: str = "") -> None:
    """One loop (`u` in mm, `f` = F/W) over the closed form, written to `path`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 4))
    _axes_loop(ax, u, f, series, title)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def cyclic_loop(amplitude: float, friction: str = "single", steps_per_cycle: int = 400):
    """Run the cyclic test (two cycles, no results file); returns (u, F/W, series)."""
    from fem.models.scripts.cyclic_test import LoopRecorder, apply_weight, build, cycle_analysis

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
        _axes_loop(ax, u, f, series, f"{amplitude:g} mm")
    np.atleast_1d(axes)[0].legend(fontsize=7, loc="upper left")
    fig.suptitle("Displacement-controlled test of the paper's bearing (single-valued friction)",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    figure5(sys.argv[1] if len(sys.argv) > 1 else "figure5.png")
