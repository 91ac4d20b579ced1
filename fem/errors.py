"""Exceptions raised by `fem`.

Every error names what is wrong and where (node, element, parameter, file, step, time) so that
the one line the command line prints is enough to act on.
"""


class FEMError(Exception):
    """Base class of every error this package raises on purpose."""


class ModelError(FEMError, ValueError):
    """A model could not be built as asked: bad tag, unknown node, bad parameter, ..."""


class ElementError(FEMError):
    """An element could not compute its state (for example a local iteration did not converge).

    Carries the element type, the tags concerned and a description of their trial state.
    """

    def __init__(self, message, *, element_type=None, tags=()):
        super().__init__(message)
        self.element_type = element_type
        self.tags = tuple(int(t) for t in tags)


class SingularMatrixError(FEMError):
    """The system matrix is singular: a mechanism or an unrestrained DOF.

    `node` and `dof` (0-based component index) name a DOF that takes part in the mechanism.
    """

    def __init__(self, message, *, node=None, dof=None):
        super().__init__(message)
        self.node = node
        self.dof = dof


class ConvergenceError(FEMError):
    """A solution algorithm did not converge within its iteration limit.

    `dof` names the DOF with the largest unbalance after the last iteration (``"node 3 DOF
    ux"``); `switching` lists the elements whose discrete state kept switching over the
    iterations, as (element type, tag, flag name, number of switches).
    """

    def __init__(self, message, *, iterations=None, norms=(), dof=None, switching=()):
        super().__init__(message)
        self.iterations = iterations
        self.norms = tuple(norms)
        self.dof = dof
        self.switching = tuple(switching)


class AnalysisError(FEMError):
    """An analysis stopped before its end; `time` and `step` say where."""

    def __init__(self, message, *, time=None, step=None):
        super().__init__(message)
        self.time = time
        self.step = step
