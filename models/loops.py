"""A force-displacement loop drawn over the closed-form loop of the same displacement history.

The closed form is the rate-independent series model of `fem.models.oracle.series_response`;
used by the cyclic-test script's ``plot`` and by `fem.models.figures` (matplotlib, Agg).
"""

from __future__ import annotations

import numpy as np
from fem.models.oracle import series_response

LABELS = {"series": "fem (Figure 4 assembly)", "triple": "fem (triple_fp element)"}


def axes_loop(ax, u, f, series, title, bearing: str = "series"):
    """Draw loop (`u` mm, `f` = F/W) and its closed form on the matplotlib axes `ax`; the
    loop's label names the model that ran (`bearing`: "series" or "triple", as the cyclic-test
    script's parameter)."""
    u, f = np.asarray(u, float), np.asarray(f, float)
    exact = series_response(series, u)
    ax.plot(exact.path_u, exact.path_F / series.W, color="0.6", lw=3, label="closed form")
    ax.plot(u, f, color="C3", lw=1.0, label=LABELS[bearing])
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("displacement (mm)")
    ax.set_ylabel("F / W")
    ax.grid(alpha=0.3)


def plot_loop(u, f, series, path, title: str = "", bearing: str = "series") -> None:
    """One loop (`u` in mm, `f` = F/W) over the closed form, written to `path`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 4))
    axes_loop(ax, u, f, series, title, bearing)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
