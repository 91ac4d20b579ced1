"""Nonlinear (friction) response: analytic stick-slip, energy balance, rate-dependent friction."""

import math

import numpy as np
import pytest
from fem.integrators.hht import HHT
from fem.integrators.imposed_displacement import ImposedDisplacementControl
from scipy.optimize import brentq

from fem import Model, Sine
from fem.damping import Rayleigh
from fem.transient import TransientAnalysis
from tests.sdof import line_model

MASS, FY, ACC, W = 1.0, 1.0, 2.0, 2 * math.pi  # friction = 1/2 of the peak ground force


def block(k=1.0e8, **spring):
    """A mass on a friction interface with the ground (node 1), sliding along X."""
    m = line_model(MASS)
    m.element("test_friction_spring", 1, (1, 2), k=k, fy=FY, **spring)
    return m


def stick_slip_exact(t_out, mu_g=FY / MASS, acc=ACC, w=W):
    """Rigid-plastic block on a ground accelerating as acc sin(w t), from rest.

    Relative motion: stick (u'' = 0) while |a_g| <= mu g; slip with u'' = -a_g - s mu g,
    s = sign(u'), until the relative velocity returns to zero. Closed form in each phase;
    phase ends from root finding. Returns u at `t_out`.
    """
    events = []  # (t_start, u_start, s) of slip phases; between them the block sticks
    t, u = 0.0, 0.0
    t_end = float(t_out[-1])
    while t < t_end:
        if abs(acc * math.sin(w * t)) > mu_g:  # stopped, but friction cannot hold it
            ts = t
        else:  # sticks until |a_g| rises to mu g: sin(w t) = +-mu g/acc
            base = math.asin(mu_g / acc) / w
            ts = min(base + j * math.pi / w for j in range(int(t_end * w) + 3)
                     if base + j * math.pi / w >= t)
        s = -math.copysign(1.0, math.sin(w * ts))
        events.append((ts, u, s))

        def v(tt, ts=ts, s=s):
            return acc / w * (math.cos(w * tt) - math.cos(w * ts)) - s * mu_g * (tt - ts)

        grid = ts + np.linspace(1e-9, 2 * math.pi / w, 2001)
        vals = np.array([v(x) for x in grid])
        change = np.flatnonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))
        te = brentq(v, grid[change[0]], grid[change[0] + 1], xtol=1e-14)
        u = _slip_u(te, ts, u, s, mu_g, acc, w)
        events.append((te, u, 0.0))
        t = te
    out = np.empty(len(t_out))
    for i, tt in enumerate(t_out):
        ts, us, s = [e for e in events if e[0] <= tt][-1] if tt >= events[0][0] else (0, 0, 0)
        out[i] = us if s == 0 else _slip_u(tt, ts, us, s, mu_g, acc, w)
    return out


def _slip_u(t, ts, us, s, mu_g, acc, w):
    return (us + acc / w**2 * (math.sin(w * t) - math.sin(w * ts))
            - acc / w * math.cos(w * ts) * (t - ts) - 0.5 * s * mu_g * (t - ts) ** 2)


class Rec:
    def __init__(self):
        self.t, self.u, self.f = [], [], []

    def record(self, d):
        self.t.append(d.committed.time)
        self.u.append(d.node_values("disp", 2, "ux"))
        self.f.append(d.groups[0].get_response("force")[0, 0])


def test_rigid_plastic_block_matches_analytic_stick_slip():
    model = block()
    model.uniform_excitation("x", Sine(2 * math.pi / W, amplitude=ACC))
    rec = Rec()
    TransientAnalysis(model, recorders=[rec]).analyze(3.0, 0.0005)
    t, u = np.array(rec.t), np.array(rec.u)
    exact = stick_slip_exact(t)
    assert np.max(np.abs(exact)) > 0.05  # it really slides
    # the interface's elastic compliance (k = 1e8) and the reversals inside a step: the error
    # falls as dt^2 (2.1 % at dt = 1 ms, 0.52 % at 0.5 ms)
    assert np.max(np.abs(u - exact)) <= 1e-2 * np.max(np.abs(exact))
    assert np.max(np.abs(rec.f)) == pytest.approx(FY, rel=1e-9)  # never above friction


@pytest.mark.parametrize("integrator, bound", [(None, 1e-8), (HHT(-0.1), 1e-4)])
def test_energy_balance_of_a_frictional_model(integrator, bound):
    """Rate-dependent friction + Rayleigh damping under a ground motion: the balance closes,
    and the hysteretic energy equals the element's own sum of f dup."""
    model = block(k=2.0e3, fy_fast=1.6, rate=5.0)
    model.uniform_excitation("x", Sine(0.8, amplitude=2.5))
    kw = {} if integrator is None else {"integrator": integrator}
    a = TransientAnalysis(model, damping=Rayleigh(alpha_m=0.3), energy=True, **kw)
    a.analyze(4.0, 0.002)
    e = a.energy.current
    assert a.energy.balance_error < bound
    dissipated = model.domain().groups[0].get_response("dissipated")[0, 0]
    assert e["hysteretic"] == pytest.approx(dissipated, rel=1e-2)
    assert e["damping"] > 0.02 * e["input"] and e["hysteretic"] > 0.5 * e["input"]
    np.testing.assert_allclose(e["elastic"], model.domain().groups[0].elastic_energy()[0],
                               rtol=1e-12)


def test_velocity_dependent_friction_converges_quadratically():
    """The element's dF/dv is in the effective tangent: few iterations per step."""
    model = block(k=2.0e3, fy_fast=1.6, rate=5.0)
    model.uniform_excitation("x", Sine(0.8, amplitude=2.5))
    a = TransientAnalysis(model)
    a.analyze(4.0, 0.002)
    assert max(a.iterations) <= 6
    assert sum(a.substeps) == len(a.substeps)  # no step needed bisection


def series_test_model(rate_velocity):
    """Fixed node 1 - friction spring - free node 2 - stiff spring - node 3 (imposed)."""
    m = Model(ndm=2, ndf=2)
    for tag in (1, 2, 3):
        m.node(tag, float(tag), 0.0)
        m.fix(tag, "uy")
    m.fix(1, "ux")
    m.element("test_friction_spring", 1, (1, 2), k=500.0, fy=1.0, fy_fast=2.0, rate=0.5)
    m.element("truss", 2, (2, 3), E=300.0, A=1.0)
    m.pattern("cyclic", series=Sine(4.0, amplitude=10.0)).impose(3, ux=1.0)
    return m, ImposedDisplacementControl(0.01, velocity=rate_velocity)


@pytest.mark.parametrize("velocity", ["backward_euler", "none"])
def test_displacement_control_gives_free_nodes_a_rate(velocity):
    """At the zero crossing of the imposed sine the slip rate is the peak rate
    U w = 15.7 /s (the force is momentarily stationary), so the friction there is
    fy(v) = 1 + (2 - 1)(1 - exp(-0.5 x 15.7)) = 1.9996 - with backward-Euler velocities; with
    none the intermediate node has no velocity and friction stays at its slow value 1."""
    model, integ = series_test_model(velocity)
    rec = []

    class R:
        def record(self, d):
            rec.append((d.committed.time, d.groups[0].get_response("force")[0, 0]))
    TransientAnalysis(model, integrator=integ, recorders=[R()]).analyze(4.0, 0.01)
    t, f = np.array(rec).T
    at_crossing = f[np.argmin(np.abs(t - 2.0))]  # imposed displacement crosses zero downward
    v = 10.0 * 2 * math.pi / 4.0
    expected = 1.0 + (1.0 - math.exp(-0.5 * v)) if velocity == "backward_euler" else 1.0
    assert abs(at_crossing) == pytest.approx(expected, rel=5e-3)
