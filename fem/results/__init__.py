"""HDF5 results files: `ResultsWriter` streams an analysis into one, `open` reads one back.

The layout is documented in docs/results.md and readable with plain h5py::

    import fem.results
    with fem.results.open("portal_pushover.h5") as res:
        print(res.status, res.rows)
        drift = res.response("roof_drift")        # History: .time, .values, .units
        ux = res.node(3, "displacement", "ux")    # from whichever recorder holds it
        print(res.peaks())                        # {name: Peak(value, time, units)}
"""

from fem.results.reader import (
    History,
    Peak,
    RecorderInfo,
    Results,
    ResultsFileError,
    Stage,
    open,
    peak,
)
from fem.results.writer import FORMAT, FORMAT_VERSION, STATUSES, ResultsWriter

__all__ = [
    "FORMAT", "FORMAT_VERSION", "STATUSES", "History", "Peak", "RecorderInfo", "Results",
    "ResultsFileError", "ResultsWriter", "Stage", "open", "peak",
]
