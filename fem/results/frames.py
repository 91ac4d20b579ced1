"""pandas views of results (optional dependency: ``pip install 'fem[frames]'``).

`responses_frame(results)`: a run's named responses, one column each (units in
``frame.attrs["units"]``), indexed by time (s). `summary_frame(study)`: a study's summary, one
row per variant - its parameters, status, run time, peak values and, for a suite study
(`fem study suite`), its record, bound, orientation, scale, scale factor and label.
"""

from __future__ import annotations

from fem.errors import FEMError


def _pandas():
    try:
        import pandas
    except ImportError:
        raise FEMError("this view needs pandas: pip install 'fem[frames]' (or pandas)") \
            from None
    return pandas


def responses_frame(results):
    """The named responses of `results` (a `fem.results.Results`) as a DataFrame."""
    pd = _pandas()
    columns = {name: results.response(name).values for name in results.responses}
    frame = pd.DataFrame(columns, index=pd.Index(results.time, name="time"))
    frame.attrs["units"] = dict(results.responses)
    return frame


def summary_frame(study):
    """The summary of `study` (a `fem.results.StudyResults`) as a DataFrame indexed by
    variant."""
    pd = _pandas()
    labels = {}
    if study.attrs.get("preset") == "suite":
        from fem.study.summary import variant_labels

        labels = {it.name: {**it.about, "label": it.label, "label_reason": it.reason}
                  for it in variant_labels(study)}
    rows = [{"variant": r.variant, **r.parameters, "status": r.status,
             "runtime_s": r.runtime_s, **labels.get(r.variant, {}), **r.values,
             "message": r.message} for r in study.rows]
    return pd.DataFrame(rows).set_index("variant")
