"""``fem run`` on an openseespy script: the script runs with ``openseespy.opensees`` replaced by
`fem.opensees`, and every analysis step goes into the run's one HDF5 results file.

A script is taken for an openseespy script when it imports ``openseespy`` (or with
``fem run --opensees``). Each ``analysis`` (a new analysis object: after ``analysis``,
``integrator``, ``wipeAnalysis`` ...) is a stage of the file, named ``static 1``,
``transient 2`` ...; the file's recorder ``nodes`` holds every node's displacement, velocity and
acceleration at every step. The progress bar follows the analysis time against the end of the
longest ``Path`` series (a transient analysis) or the steps of each ``analyze`` call (static).

Parameters (``fem run --set name=value``): as a native input script, an openseespy script
declares them in a top-level dict literal ``PARAMETERS = {"name": default, ...}`` and reads
``PARAMETERS["name"]``; under real openseespy it runs with the defaults. Under ``fem run`` the
values given with ``--set`` (checked against the defaults' types) are put into that dict right
after the assignment, before the script's next statement.
"""

from __future__ import annotations

import ast
import re
import types
from pathlib import Path

from fem.recorders import NodeRecorder

_IMPORT = re.compile(r"^\s*(from|import)\s+openseespy\b", re.MULTILINE)


def is_opensees_script(source: str) -> bool:
    """Whether `source` imports openseespy."""
    return bool(_IMPORT.search(source))


def translated(source: str) -> str:
    """`source` with ``openseespy.opensees`` imports pointing at `fem.opensees` (a script
    without one, written for openseespy's own runner, gets ``from fem.opensees import *``)."""
    if not is_opensees_script(source):
        return "from fem.opensees import *\n" + source
    return source.replace("openseespy.opensees", "fem.opensees")


class Capture:
    """Puts the steps of fem.opensees's analyses into a `fem.script.Session`."""

    def __init__(self, session):
        self.session, self.stages, self.end_time = session, 0, None

    def start_analysis(self, model, kind: str, series) -> list:
        """Called when fem.opensees builds an analysis: the recorders to give it."""
        s = self.session
        if s.writer is None:
            s.start(model, [NodeRecorder("nodes", ("displacement", "velocity",
                                                   "acceleration"))])
        elif self.stages:
            s.writer.end_stage()
            if s._progress is not None:
                s._progress.finish()
        self.stages += 1
        name = f"{kind.lower()} {self.stages}"
        s.writer.begin_stage(name, {"analysis": kind})
        s._stage = name
        ends = [float(x.times[-1]) for x in series if hasattr(x, "times")]
        self.end_time = max(ends) if kind == "Transient" and ends else None
        if s._progress is not None:
            s._progress.start(name)
        return [s]

    def progress(self, time: float, fraction: float) -> None:
        """After each analyze call (time: the analysis time; fraction: of that call)."""
        p = self.session._progress
        if p is not None:
            p.update(min(time / self.end_time, 1.0) if self.end_time else fraction)
        self.session._signals.check()


_OVERRIDES = "__fem_parameters__"  # the name the --set values have in the script's globals


def _with_parameters(tree: ast.Module, path: Path) -> dict:
    """The defaults of the script's top-level ``PARAMETERS = {...}`` (none: {}); `tree` gets
    ``PARAMETERS.update(overrides)`` right after that assignment. ValueError when it is not a
    dict literal of names."""
    for i, node in enumerate(tree.body):
        if (isinstance(node, ast.Assign) and len(node.targets) == 1
                and isinstance(node.targets[0], ast.Name) and node.targets[0].id == "PARAMETERS"):
            try:
                defaults = ast.literal_eval(node.value)
            except ValueError:
                defaults = None
            if not isinstance(defaults, dict) or not all(
                    isinstance(k, str) and k.isidentifier() for k in defaults):
                raise ValueError(f"script {path}: PARAMETERS (line {node.lineno}) must be a "
                                 "dict literal of parameter names (identifiers) to default "
                                 "values")
            update = ast.parse(f"PARAMETERS.update({_OVERRIDES})").body[0]
            tree.body.insert(i + 1, ast.copy_location(update, node))
            ast.fix_missing_locations(tree)
            return defaults
    return {}


def script_module(path: Path, source: str) -> types.ModuleType:
    """A module whose ``run(session, **parameters)`` runs the openseespy script at `path`
    under fem; ``module.PARAMETERS``: the defaults of the script's ``PARAMETERS``."""
    import fem.opensees as ops

    stem = re.sub(r"\W", "_", path.stem)
    module = types.ModuleType(f"fem_opensees_script_{stem}")
    module.__doc__ = f"openseespy script {path.name}, run under fem.opensees"
    tree = ast.parse(translated(source), str(path))
    module.PARAMETERS = _with_parameters(tree, path)
    code = compile(tree, str(path), "exec")

    def run(session, **parameters):
        ops.wipe()
        capture = ops._capture = Capture(session)
        try:
            exec(code, {"__name__": "__main__", "__file__": str(path),
                        _OVERRIDES: parameters})
            if session.writer is not None and capture.stages:
                session.writer.end_stage()
        finally:
            ops._capture = None
            if session._progress is not None:
                session._progress.finish()
        if session.writer is None:
            raise RuntimeError(f"openseespy script {path.name} ran no analysis (nothing to "
                               "record)")

    module.run = run
    return module
