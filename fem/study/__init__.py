"""Studies: one input script run over many parameter sets (``fem study``).

A study is a script plus a list of `Variant` (a name and its parameter overrides), made from a
grid (`grid`) or given explicitly. `run_study` runs every variant as one analysis in its own
process - a local process pool, or the workers of a Dask distributed cluster - and stores them
all in one study file (`fem.results.study`; layout in docs/results.md). Presets: `ngon` (the
restrainer polygon against the circle on the bidirectional building).
"""

from fem.study.runner import Study, StudyOutcome, run_study
from fem.study.variants import Variant, grid, parse_vary

__all__ = ["Study", "StudyOutcome", "Variant", "grid", "parse_vary", "run_study"]
