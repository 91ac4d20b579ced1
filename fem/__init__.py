"""fem: finite-element analysis of structures isolated on triple friction pendulum bearings.

The scripting API: `Model` to build a model, load patterns with time series from `fem.loads`,
`StaticAnalysis`, `TransientAnalysis` (and `static_gravity` before it) and `modal_analysis`
to analyse it. Units are any consistent set; the models
in `models/` use kN, mm, s.
"""

from fem._version import __version__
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
from fem.transient import TransientAnalysis, static_gravity

__all__ = [
    "AnalysisError", "Constant", "ConvergenceError", "ElementError", "FEMError", "Linear",
    "Model", "ModelError", "Path", "Ramp", "Sine", "SingularMatrixError", "StaticAnalysis",
    "TransientAnalysis", "modal_analysis", "static_gravity", "__version__",
]
