"""pandas views of results (optional dependency: ``pip install 'fem[frames]'``).

`responses_frame(results)`: a run's named responses, one column each (units in
``frame.attrs["units"]``), indexed by time (s). `summary_frame(study)`: a study's summary, one
row per variant - its parameters, status, run time, peak values, and the columns `extra` gives
per variant (a suite study's record, bound, orientation, scale factor and label:
`fem.study.summary.suite_frame`).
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


def summary_frame(study, extra: dict | None = None):
    """The summary of `study` (a `fem.results.StudyResults`) as a DataFrame indexed by
    variant; `extra`: {variant: {column: value}} added to the rows."""
    pd = _pandas()
    extra = extra or {}
    rows = [{"variant": r.variant, **r.parameters, "status": r.status,
             "runtime_s": r.runtime_s, **extra.get(r.variant, {}), **r.values,
             "message": r.message} for r in study.rows]
    return pd.DataFrame(rows).set_index("variant")
