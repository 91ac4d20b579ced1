"""scipy.sparse (as ``sp``), imported with numpy's submodules that fem never uses deferred.

scipy's array-API layer, which scipy.sparse imports, copies the numpy namespace and so imports
every numpy submodule. numpy.f2py and numpy.testing, which fem never uses, are registered
first as lazy modules (`importlib.util.LazyLoader`), which run on their first attribute
access: a script that uses them gets the whole modules as before. (numpy.ma is not deferred:
``np.unique`` asks it whether an array is masked.) Nothing is deferred when scipy.sparse is
already imported.
"""

from __future__ import annotations

import importlib.util
import sys

import numpy as np

DEFERRED = ("f2py", "testing")


def _defer(name: str) -> None:
    full = f"numpy.{name}"
    if full in sys.modules or name in vars(np):
        return
    spec = importlib.util.find_spec(full)
    if spec is None or spec.loader is None:
        return
    spec.loader = importlib.util.LazyLoader(spec.loader)
    module = importlib.util.module_from_spec(spec)
    sys.modules[full] = module
    spec.loader.exec_module(module)
    setattr(np, name, module)  # numpy's __getattr__ would import it again


if "scipy.sparse" not in sys.modules:
    for _name in DEFERRED:
        _defer(_name)

import scipy.sparse as sp  # noqa: E402 - after the deferral

__all__ = ["sp"]
