"""fem: finite-element analysis of structures isolated on triple friction pendulum bearings.

The scripting API: `Model` to build a model, load patterns with time series from `fem.loads`,
`StaticAnalysis` and `modal_analysis` to analyse it. Units are any consistent set; the models
in `models/` use kN, mm, s.
"""

from importlib.metadata import PackageNotFoundError, version

from fem.analysis import StaticAnalysis
from fem.errors import (
    AnalysisError,
    ConvergenceError,
    ElementError,
    FEMError,
    ModelError,
    SingularMatrixError,
)
from fem.loads import Constant, Linear, Path, Ramp, Sine
from fem.modal import modal_analysis
from fem.model import Model

try:
    __version__ = version("fem")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

__all__ = [
    "AnalysisError", "Constant", "ConvergenceError", "ElementError", "FEMError", "Linear",
    "Model", "ModelError", "Path", "Ramp", "Sine", "SingularMatrixError", "StaticAnalysis",
    "modal_analysis", "__version__",
]
