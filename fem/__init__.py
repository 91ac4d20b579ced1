"""fem: finite-element analysis of structures isolated on triple friction pendulum bearings.

The scripting API: `Model` to build a model, load patterns with time series from `fem.loads`,
`StaticAnalysis`, `TransientAnalysis` (and `static_gravity` before it) and `modal_analysis`
to analyse it. Units are any consistent set; the models
in `models/` use kN, mm, s.
"""

from fem._version import __version__

# The API names are imported on first use (PEP 562), so that ``import fem`` (and ``fem
# --version``, ``fem --help``, ``fem info``) loads neither numba nor the compiled step.
_API = {
    "StaticAnalysis": "fem.analysis", "AnalysisError": "fem.errors",
    "ConvergenceError": "fem.errors", "ElementError": "fem.errors", "FEMError": "fem.errors",
    "ModelError": "fem.errors", "SingularMatrixError": "fem.errors", "Constant": "fem.loads",
    "Linear": "fem.loads", "Path": "fem.loads", "Ramp": "fem.loads", "Sine": "fem.loads",
    "modal_analysis": "fem.modal", "Model": "fem.model", "TransientAnalysis": "fem.transient",
    "static_gravity": "fem.transient",
}

__all__ = [*sorted(_API), "__version__"]


def __getattr__(name: str):
    module = _API.get(name)
    if module is None:
        raise AttributeError(f"module 'fem' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted({*globals(), *_API})
