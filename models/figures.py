"""Figures of the paper's validations, drawn over the closed-form oracle (matplotlib, Agg).

`figure5` runs the displacement-controlled test at the paper's five amplitudes and draws each
loop over its closed form (`fem.models.loops`; the README's Figure 5 look-alike)::

    python -m fem.models.figures docs/figure5.png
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


if __name__ == "__main__":
    figure5(sys.argv[1] if len(sys.argv) > 1 else "figure5.png")
