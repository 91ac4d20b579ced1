"""The N-gon study (``fem study ngon``): the bidirectional building for each restrainer model.

The paper bounded each restrained surface by an octagon of gaps and noted an 8 % error in
displacement capacity (sec(pi/8) - 1, spec section 6). This preset runs
models/scripts/shear_building.py with ``direction="xy"`` and ``gaps`` = N for each N, or
``"circle"`` (the exact circular restrainer), and summarizes each run by the peaks that show
what the polygon does: the resultant displacement of FP elements 2 and 3 of bearing 1 and the
larger of the two over its dbar (`overshoot_ratio`: 1 at the true capacity, up to sec(pi/N)
when the slider runs into a polygon corner), and the building's peak responses.
"""

from __future__ import annotations

from pathlib import Path

from fem.models import scripts
from fem.models.bearings import paper_bearing, series_parameters
from fem.study.runner import Study
from fem.study.variants import Variant

SCRIPT = Path(scripts.__file__).parent / "shear_building.py"
DEFAULT_GAPS = (4, 8, 16, 32, 64, "circle")

# summary value -> (named response of the script, units)
COLUMNS = {
    "peak_fp2_resultant": ("fp2_displacement", "mm"),
    "peak_fp3_resultant": ("fp3_displacement", "mm"),
    "peak_isolator_displacement": ("isolator_displacement", "mm"),
    "peak_roof_acceleration": ("roof_acceleration", "g"),
    "peak_drift": ("drift", "mm"),
    "peak_base_shear_ratio": ("base_shear_ratio", ""),
}


def restrainer_gaps() -> tuple[float, float]:
    """dbar of series elements 2 and 3 (mm), the radius of the circle inscribed in their gap
    polygons (56.2 mm each for the paper's bearing, spec section 3)."""
    series = series_parameters(paper_bearing("velocity"))
    return series.elements[1].d, series.elements[2].d


def parse_gaps(text: str) -> list:
    """``"4,8,circle"`` -> [4, 8, 'circle']; every N an integer >= 2."""
    out = []
    for part in (p.strip() for p in text.split(",")):
        if part == "circle":
            out.append(part)
            continue
        try:
            n = int(part)
        except ValueError:
            n = 0
        if n < 2:
            raise ValueError(f"--gaps: {part!r} is neither a number of gaps (an integer >= 2) "
                             "nor 'circle'")
        out.append(n)
    if len(set(out)) != len(out):
        raise ValueError(f"--gaps: {text!r} lists a restrainer model twice")
    return out


def summarize(peaks: dict) -> dict:
    """The preset's summary values from a run's peaks ({response: signed peak})."""
    values = {column: _abs(peaks.get(name)) for column, (name, _) in COLUMNS.items()}
    d2, d3 = restrainer_gaps()
    fp2, fp3 = values["peak_fp2_resultant"], values["peak_fp3_resultant"]
    values["overshoot_ratio"] = (None if fp2 is None or fp3 is None
                                 else max(fp2 / d2, fp3 / d3))
    return values


def _abs(value):
    return None if value is None else abs(value)


def ngon_study(gaps=DEFAULT_GAPS, *, script=SCRIPT, **fixed) -> Study:
    """The study: one variant per restrainer model in `gaps` (named ``"4"``, ..., ``"circle"``)
    on `script` with ``direction="xy"`` and the overrides `fixed` (scale, dt, duration, ...;
    None values are left at the script's defaults)."""
    fixed = {"direction": "xy", **{k: v for k, v in fixed.items() if v is not None}}
    return Study(Path(script), [Variant(str(g), {"gaps": g}) for g in gaps], fixed,
                 preset="ngon", summarize=summarize)


def json_row(row, peaks: dict | None = None) -> dict:
    """One variant as ``fem study ngon --json`` prints it (docs: interfaces.md): the flat
    summary values, and, as ``fem study run --json``, its `parameters` and `peaks` ({named
    response: signed peak})."""
    return {"variant": row.variant, "parameters": row.parameters, "status": row.status,
            **{c: row.values.get(c) for c in (*COLUMNS, "overshoot_ratio")},
            "peaks": peaks or {}, "runtime_s": row.runtime_s, "message": row.message}
