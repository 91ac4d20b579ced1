"""CSV export of a results file: one CSV per table, numbers written so that they read back exactly.

Files written into a folder: ``stages.csv`` (index, name, first row, rows of every analysis
stage), ``steps.csv`` (row, then the per-step datasets of docs/results.md, for
every recorded step), ``responses.csv`` (time and every named response), and one
``<recorder>_<quantity>.csv`` per recorded quantity (time, then a column per item and
component named ``node<tag>_<component>`` or ``element<tag>_<component>``).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np


def _write(path: Path, header: list[str], columns: list[np.ndarray]) -> Path:
    with path.open("w", newline="", encoding="utf-8") as f:
        out = csv.writer(f)
        out.writerow(header)
        out.writerows(zip(*(np.asarray(c).tolist() for c in columns), strict=True))
    return path


def export_csv(results, folder) -> list[Path]:
    """Write the CSV files of the module docstring for `results` into `folder`."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    steps = results.steps()
    stages = folder / "stages.csv"
    with stages.open("w", newline="", encoding="utf-8") as f:
        out = csv.writer(f)
        out.writerow(["stage", "name", "first_row", "rows"])
        out.writerows([i, s.name, s.first_row, s.rows] for i, s in enumerate(results.stages))
    written = [stages, _write(folder / "steps.csv",
                      ["row", *steps], [np.arange(results.rows), *steps.values()])]
    if results.responses:
        written.append(_write(folder / "responses.csv", ["time", *results.responses],
                              [results.time] + [results.response(n).values
                                                for n in results.responses]))
    for name, info in results.recorders.items():
        time = results.recorder_time(name)
        for quantity, (tags, comps) in info.quantities.items():
            data = results.get(name, quantity)
            header = ["time"] + [f"{info.kind}{int(t)}_{c}" for t in tags for c in comps]
            written.append(_write(folder / f"{name}_{quantity}.csv", header,
                                  [time, *data.reshape(len(time), -1).T]))
    return written
