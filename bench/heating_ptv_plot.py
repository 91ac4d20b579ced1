"""The figure docs/heating_ptv.png (run by hand): the single-FP comparison of
`tests/opensees/test_heating_ptv.py` (400 mm/s peak, 10 cycles) - hysteresis loops and surface
temperature of the native `triple_fp` element and of OpenSees's FPBearingPTV.

    .venv/bin/python bench/heating_ptv_plot.py [path]
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from bench.opensees_building import import_opensees  # noqa: E402
from tests.opensees.test_heating_ptv import CYCLES, STEPS, T, X, native_run, opensees_run  # noqa: E402, I001


def main(argv):
    path = Path(argv[0]) if argv else ROOT / "docs" / "heating_ptv.png"
    f_os, T_os = opensees_run(import_opensees())
    f, temperature, _ = native_run()
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    a.plot(X, f_os / 50.0, lw=0.8, color="0.5", label="OpenSees FPBearingPTV")
    a.plot(X, f / 50.0, lw=0.8, ls="--", label="fem triple_fp (surface 1 only)")
    a.set_xlabel("displacement (mm)")
    a.set_ylabel("F / W")
    a.legend(fontsize=8)
    a.set_title("20 mm x sin(20 t), 10 cycles: friction falls cycle by cycle")
    b.plot(T, T_os, color="0.5", label="OpenSees FPBearingPTV")
    b.plot(T, temperature, ls="--", label="fem triple_fp")
    b.set_xlabel("time (s)")
    b.set_ylabel("surface temperature (C)")
    b.legend(fontsize=8)
    peaks = [np.max(x.reshape(CYCLES, STEPS), axis=1) / 50.0 for x in (f_os, f)]
    print("peak F/W per cycle, OpenSees:", np.round(peaks[0], 4).tolist())
    print("peak F/W per cycle, native:  ", np.round(peaks[1], 4).tolist())
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print(f"plot: {path}")


if __name__ == "__main__":
    main(sys.argv[1:])
