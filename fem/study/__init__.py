"""Studies: one input script run over many parameter sets (``fem study``).

A study is a script plus a list of `Variant` (a name and its parameter overrides), made from a
grid (`grid`) or given explicitly. `run_study` runs every variant as one analysis in its own
process - a local process pool, or the workers of a Dask distributed cluster - and stores them
all in one study file (`fem.results.study`; layout in docs/results.md). Presets: `ngon` (the
restrainer polygon against the circle on the bidirectional building).
"""

# imported on first use (PEP 562): `fem.study.cli` is part of every `fem` command, and the
# runner loads h5py and the scripting API
_API = {"Study": "fem.study.runner", "StudyOutcome": "fem.study.runner",
        "run_study": "fem.study.runner", "Variant": "fem.study.variants",
        "grid": "fem.study.variants", "parse_vary": "fem.study.variants"}

__all__ = sorted(_API)


def __getattr__(name: str):
    module = _API.get(name)
    if module is None:
        raise AttributeError(f"module 'fem.study' has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(module), name)
