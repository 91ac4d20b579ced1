"""The step context: what an element needs to know about the step its trial state belongs to.

The domain builds one immutable `StepContext` whenever the trial time is set and hands it to
every element group (`ElementGroup.begin_step`) before the next ``update``. Elements with
internal state (viscous or rate-dependent internal variables, the native triple FP element)
read the step size and the integrator's dv/du coefficient from it, never from a global.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class StepContext:
    """The step from the committed state to the trial state.

    time : trial time (s, or the pseudo-time of a static analysis).
    dt : step size, trial time minus committed time (s); 0 when the domain is evaluated at the
        committed time (start of an analysis, after a revert).
    c_v : the integrator's dv/du coefficient, d(trial velocity) / d(trial displacement)
        within the step (1/s): gamma / (beta dt) for Newmark, 0 for static integrators that
        keep the velocity fixed. An element whose force depends on its own internal rate
        uses it for a consistent tangent: dF/du_total = dF/du + c_v dF/dv.
    """

    time: float = 0.0
    dt: float = 0.0
    c_v: float = 0.0
