"""What identifies a fem results file (root attributes `format`, `format_version`), its run
statuses, and the HDF5 file format it is written in; and the `format` of a study file."""

FORMAT = "fem-results"
FORMAT_VERSION = 1
STUDY_FORMAT = "fem-study"  # fem.results.study
STATUSES = ("running", "complete", "failed", "interrupted")
LIBVER = ("v110", "v110")  # SWMR needs at least the 1.10 format; readable by HDF5 >= 1.10
