"""CSV export of a results file: one CSV per table, numbers written so that they read back exactly.

Files written into a folder: ``stages.csv`` (index, name, first row, rows of every analysis
stage), ``steps.csv`` (row, then the per-step datasets of docs/results.md, for
every recorded step), ``responses.csv`` (time and every named response), and one
``recorders/<recorder>/<quantity>.csv`` per recorded quantity (time, then a column per item and
component named ``node<tag>_<component>`` or ``element<tag>_<component>``). Recorder and
quantity names are restricted to a safe character set (`fem.responses.SAFE_NAME`, checked when
the file is read), each recorder has its own folder, and the file names are checked to be
distinct (ignoring case, for case-insensitive file systems) before anything is written.

A study file (`fem study`) exports as ``summary.csv`` (its summary table: variant, status, one
column per parameter, runtime_s, the summary values, message) and ``variants/<name>/``, the
files above for every stored variant's run.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from fem.responses import is_safe_name
from fem.results.reader import ResultsFileError


def _write(path: Path, header: list[str], columns: list[np.ndarray]) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="", encoding="utf-8") as f:
        out = csv.writer(f)
        out.writerow(header)
        out.writerows(zip(*(np.asarray(c).tolist() for c in columns), strict=True))
    return path


def layout(results) -> dict[str, tuple[str, str] | None]:
    """Relative CSV path -> (recorder, quantity), or None for the stage, step and response
    tables; raises `ResultsFileError` if two would share a file name."""
    plan: dict[str, tuple[str, str] | None] = {"stages.csv": None, "steps.csv": None}
    if results.responses:
        plan["responses.csv"] = None
    for name, info in results.recorders.items():
        for quantity in info.quantities:
            for part in (name, quantity):
                if not is_safe_name(part):
                    raise ResultsFileError(f"{results.path}: recorder {name!r} quantity "
                                           f"{quantity!r}: not a safe file name")
            plan[f"recorders/{name}/{quantity}.csv"] = (name, quantity)
    seen: dict[str, str] = {}
    for rel in plan:
        other = seen.setdefault(rel.casefold(), rel)
        if other != rel:
            raise ResultsFileError(f"{results.path}: CSV files {other} and {rel} would be the "
                                   "same file on a case-insensitive file system")
    return plan


def export_csv(results, folder) -> list[Path]:
    """Write the CSV files of the module docstring for `results` (a `Results`, or a
    `StudyResults`) into `folder`."""
    if hasattr(results, "variant"):
        return export_study(results, folder)
    plan = layout(results)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    steps = results.steps()
    written = [_write(folder / "stages.csv", ["stage", "name", "first_row", "rows"],
                      [np.arange(len(results.stages)), [s.name for s in results.stages],
                       [s.first_row for s in results.stages], [s.rows for s in results.stages]]),
               _write(folder / "steps.csv", ["row", *steps],
                      [np.arange(results.rows), *steps.values()])]
    if results.responses:
        written.append(_write(folder / "responses.csv", ["time", *results.responses],
                              [results.time] + [results.response(n).values
                                                for n in results.responses]))
    for rel, source in plan.items():
        if source is None:
            continue
        name, quantity = source
        info = results.recorders[name]
        time = results.recorder_time(name)
        tags, comps = info.quantities[quantity]
        data = results.get(name, quantity)
        header = ["time"] + [f"{info.kind}{int(t)}_{c}" for t in tags for c in comps]
        columns = data.reshape(len(time), len(tags) * len(comps)).T
        written.append(_write(folder / rel, header, [time, *columns]))
    return written


def export_study(study, folder) -> list[Path]:
    """A study file: ``summary.csv`` and ``variants/<name>/`` per stored variant (module
    docstring); variant names are checked to be safe, distinct folder names first."""
    seen: dict[str, str] = {}
    for name in study.names:
        if not is_safe_name(name):
            raise ResultsFileError(f"{study.path}: variant {name!r}: not a safe folder name")
        other = seen.setdefault(name.casefold(), name)
        if other != name:
            raise ResultsFileError(f"{study.path}: variants {other} and {name} would be the "
                                   "same folder on a case-insensitive file system")
    folder = Path(folder)
    rows = study.rows
    params = list(dict.fromkeys(k for r in rows for k in r.parameters))
    values = list(dict.fromkeys(k for r in rows for k in r.values))

    def cell(v):
        return v if isinstance(v, (int, float, str)) and not isinstance(v, bool) \
            else json.dumps(v)

    written = [_write(folder / "summary.csv",
                      ["variant", "status", *params, "runtime_s", *values, "message"],
                      [[r.variant for r in rows], [r.status for r in rows],
                       *([cell(r.parameters.get(p, "")) for r in rows] for p in params),
                       [r.runtime_s for r in rows],
                       *([math.nan if r.values.get(v) is None else r.values[v] for r in rows]
                         for v in values),
                       [r.message for r in rows]])]
    for name in study.names:
        with study.variant(name) as res:
            written += export_csv(res, folder / "variants" / name)
    return written
