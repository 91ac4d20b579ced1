"""HDF5 results files: `ResultsWriter` streams an analysis into one, `open` reads one back.

The layout is documented in docs/results.md and readable with plain h5py::

    import fem.results
    with fem.results.open("portal_pushover.h5") as res:
        print(res.status, res.rows)
        drift = res.response("roof_drift")        # History: .time, .values, .units
        ux = res.node(3, "displacement", "ux")    # from whichever recorder holds it
        print(res.peaks())                        # {name: Peak(value, time, units)}
"""

from fem.results.format import FORMAT, FORMAT_VERSION, STATUSES
from fem.results.reader import (
    History,
    Peak,
    RecorderInfo,
    Results,
    ResultsFileError,
    Stage,
    peak,
)
from fem.results.study import StudyResults, is_study_file
from fem.results.writer import ResultsWriter


def open(path):  # shadows the builtin on purpose: fem.results.open, like h5py.File
    """Open the results file `path` for reading: a `Results`, or a `StudyResults` for the file
    of a study (`fem study`), which holds one run per variant."""
    return StudyResults(path) if is_study_file(path) else Results(path)


__all__ = [
    "FORMAT", "FORMAT_VERSION", "STATUSES", "History", "Peak", "RecorderInfo", "Results",
    "ResultsFileError", "ResultsWriter", "Stage", "StudyResults", "open", "peak",
]
