"""The summary of a suite study (`fem study summary`): per bound (and scale), the mean and the
maximum over the runs of every named response's peak |value|, the count of each label; the
governing bound of each response; with ``--scales``, the fraction of pairs labelled ``limit`` or
``failed`` at each scale (an empirical fragility).

A variant's label is found from the study file alone (`variant_labels`): its status, and its
stored steps against the limits the script declared (stored with the study, attribute
``suite``). The means and maxima take the complete runs only (labels ``ok`` and ``limit``): a
run that stopped, even one labelled ``limit`` because it passed a limit before it stopped, has
no peaks to take (what it holds after the limit may be anything).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

from fem.results.reader import ResultsFileError
from fem.results.study import StudyResults
from fem.study.suite import label, passed_limits

LABELS = ("ok", "limit", "failed")


@dataclass
class Labelled:
    """One variant of a suite: what it is (record, bound, orientation, scale, scale_factor),
    its row of the study summary, its label (None: not run to an end) and why."""

    name: str
    about: dict
    row: object
    label: str | None
    reason: str


def suite_record(study: StudyResults) -> dict:
    """The ``suite`` attribute of a suite study file (scaling, limits, variants)."""
    text = study.attrs.get("suite")
    if study.attrs.get("preset") != "suite" or not text:
        raise ResultsFileError(f"{study.path}: not the file of a `fem study suite` study")
    return json.loads(text)


def variant_labels(study: StudyResults) -> list[Labelled]:
    """Every variant of the suite study with its label."""
    record = suite_record(study)
    limits = record.get("limits", {})
    out = []
    for row in study.rows:
        passed = []
        if row.variant in study.names:
            with study.variant(row.variant) as res:
                passed = passed_limits(res, limits)
        name = label(row.status, passed)
        reason = "; ".join(passed) if passed else (row.message if name == "failed" else "")
        out.append(Labelled(row.variant, record["variants"].get(row.variant, {}), row, name,
                            reason))
    return out


def _responses(rows) -> list[str]:
    return list(dict.fromkeys(k[len("peak_"):] for r in rows for k in r.values
                              if k.startswith("peak_")))


def _aggregate(items: list[Labelled]) -> dict:
    out = {}
    done = [it for it in items if it.row.status == "complete"]
    for name in _responses([it.row for it in items]):
        values = [abs(v) for it in done
                  if (v := it.row.values.get(f"peak_{name}")) is not None and math.isfinite(v)]
        out[name] = {"mean": sum(values) / len(values) if values else None,
                     "max": max(values) if values else None, "runs": len(values)}
    out["labels"] = {k: sum(it.label == k for it in items) for k in LABELS}
    return out


def summarize(study: StudyResults) -> dict:
    """The layout of ``fem study summary --json`` (interfaces.md): {bound: {response: {"mean",
    "max", "runs"}, "labels": {...}}}, or with scales {bound: {scale: {...}}}."""
    items = variant_labels(study)
    record = suite_record(study)
    bounds = list(record.get("bounds", {})) or sorted({it.about.get("bound") for it in items})
    out = {}
    for bound in bounds:
        mine = [it for it in items if it.about.get("bound") == bound]
        if record.get("scales"):
            out[bound] = {f"{s:g}": _aggregate([it for it in mine if it.about.get("scale") == s])
                          for s in record["scales"]}
        else:
            out[bound] = _aggregate(mine)
    return out


def governing(summary: dict) -> dict:
    """{response: (bound, scale or None, mean)}: the bound whose mean peak is largest."""
    best = {}
    for bound, per in summary.items():
        groups = per.items() if "labels" not in per else [(None, per)]
        for scale, values in groups:
            for name, v in values.items():
                if name == "labels" or v["mean"] is None:
                    continue
                if name not in best or v["mean"] > best[name][2]:
                    best[name] = (bound, scale, v["mean"])
    return best


def fragility(summary: dict) -> dict:
    """{bound: {scale: fraction of the labelled runs that are limit or failed}} (scales
    only)."""
    out = {}
    for bound, per in summary.items():
        if "labels" in per:
            continue
        out[bound] = {}
        for scale, values in per.items():
            n = sum(values["labels"].values())
            bad = values["labels"]["limit"] + values["labels"]["failed"]
            out[bound][scale] = bad / n if n else None
    return out


def suite_frame(study):
    """The suite study's summary as a pandas DataFrame (`fem.results.frames.summary_frame`)
    with each variant's record, bound, orientation, scale, scale_factor, label and
    label_reason."""
    from fem.results.frames import summary_frame

    return summary_frame(study, {it.name: {**it.about, "label": it.label,
                                           "label_reason": it.reason}
                                 for it in variant_labels(study)})
