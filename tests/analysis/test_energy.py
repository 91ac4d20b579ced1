"""Energy bookkeeping (issue 9 items 7 and 8): the terms against closed forms, in the results
file as named responses, and at no assembly of its own.

A linear spring cannot dissipate: after a static preload its hysteretic energy must stay zero
and its elastic energy is 1/2 k (u^2 - u0^2) - the balance residual alone cannot see a wrong
start state, since elastic and hysteretic energy always add up to the work of the element
forces.
"""

import h5py
import numpy as np
import pytest

from fem import Linear, Sine
from fem.damping import Rayleigh
from fem.domain import Domain
from fem.energy import RESPONSES, record_energy
from fem.errors import ModelError
from fem.script import run_script
from fem.transient import TransientAnalysis, static_gravity
from tests.sdof import line_model

K, M, P = 40.0, 0.1, 6.0  # preload P: u0 = 0.15, stored 1/2 P u0 = 0.45


def preloaded_spring():
    m = line_model(M)
    m.element("truss", 1, (1, 2), E=K, A=1.0)
    m.pattern("preload", series=Linear()).load(2, fx=P)
    static_gravity(m, 2, patterns=["preload"])
    m.uniform_excitation("x", Sine(0.5, amplitude=40.0))
    return m


class Trace:
    def __init__(self):
        self.u, self.v, self.energy = [], [], []

    def record(self, d):
        self.u.append(d.node_values("disp", 2, "ux"))
        self.v.append(d.node_values("vel", 2, "ux"))
        self.energy.append(d.step_info["energy"])


def test_a_preloaded_linear_spring_stores_and_dissipates_nothing_new():
    m = preloaded_spring()
    trace = Trace()
    a = TransientAnalysis(m, damping=Rayleigh(alpha_m=0.5), recorders=[trace], energy=True)
    a.analyze(1.0, 0.002)
    u, v = np.array(trace.u), np.array(trace.v)
    e = {k: np.array([row[k] for row in trace.energy]) for k in trace.energy[0]}
    u0 = P / K
    scale = np.max(np.abs(e["input"]))
    assert np.ptp(u) > u0  # the motion is of the size of the preload's
    np.testing.assert_allclose(e["elastic"], 0.5 * K * (u**2 - u0**2), rtol=0,
                               atol=1e-9 * scale)
    np.testing.assert_allclose(e["kinetic"], 0.5 * M * v**2, rtol=0, atol=1e-9 * scale)
    assert np.max(np.abs(e["hysteretic"])) < 1e-9 * scale  # nothing dissipates in a spring
    assert np.max(np.abs(e["residual"])) < 1e-9 * scale
    assert e["damping"][-1] > 0.03 * scale  # the damping work is really there


def test_energy_costs_no_assembly(monkeypatch):
    """The converged forces of the last iteration are reused: the same number of element
    force assemblies with and without energy bookkeeping."""
    calls = []
    original = Domain.resisting_force

    def counting(self, groups=None):
        calls.append(1)
        return original(self, groups)

    monkeypatch.setattr(Domain, "resisting_force", counting)
    counts = {}
    for energy in (False, True):
        m = line_model(1.0)
        m.element("test_friction_spring", 1, (1, 2), k=2.0e3, fy=1.0, fy_fast=1.6, rate=5.0)
        m.uniform_excitation("x", Sine(0.8, amplitude=2.5))
        calls.clear()
        a = TransientAnalysis(m, damping=Rayleigh(alpha_m=0.3), energy=energy)
        a.analyze(0.5, 0.005)
        counts[energy] = len(calls)
    assert a.energy.balance_error < 1e-8
    assert counts[True] == counts[False]


SCRIPT = '''
"""A preloaded spring shaken at its base, with its energy recorded."""
from fem import Linear, Model, Sine
from fem.damping import Rayleigh
from fem.energy import record_energy
from fem.recorders import NodeRecorder
from fem.transient import TransientAnalysis, static_gravity

def run(session):
    m = Model(ndm=2, ndf=2)
    m.node(1, 0.0, 0.0)
    m.node(2, 1.0, 0.0, mass=0.1)
    m.fix(1)
    m.fix(2, "uy")
    m.element("truss", 1, (1, 2), E=40.0, A=1.0)
    m.pattern("preload", series=Linear()).load(2, fx=6.0)
    record_energy(m, units="kN mm")
    recorders = session.start(m, [NodeRecorder("tip", ("displacement", "velocity"), nodes=[2])])
    with session.stage("preload") as progress:
        static_gravity(m, 2, patterns=["preload"], recorders=recorders, progress=progress)
    m.uniform_excitation("x", Sine(0.5, amplitude=40.0))
    a = TransientAnalysis(m, damping=Rayleigh(alpha_m=0.5), recorders=recorders)
    with session.stage("shake", a) as progress:
        a.analyze(1.0, 0.002, progress=progress)
'''


def test_energy_terms_land_in_the_results_file(tmp_path):
    script = tmp_path / "shake.py"
    script.write_text(SCRIPT)
    result = run_script(script, tmp_path / "shake.h5")
    assert result.status == "complete", result.message
    with h5py.File(result.path, "r") as f:
        r = f["responses"]
        assert set(RESPONSES) <= set(r)
        assert r["energy_elastic"].attrs["units"] == "kN mm"
        e = {name: r[name][()] for name in RESPONSES}
        stage = f["stage"][()]
        tip = f["recorders/tip"]
        u, v = tip["displacement"][:, 0, 0], tip["velocity"][:, 0, 0]
    static, shake = stage == 0, stage == 1
    assert static.sum() == 2 and shake.sum() == 500
    assert all(np.all(np.isnan(values[static])) for values in e.values())  # no bookkeeping
    u0 = 6.0 / 40.0
    np.testing.assert_allclose(e["energy_elastic"][shake], 20.0 * (u[shake] ** 2 - u0**2),
                               atol=1e-9 * np.max(np.abs(e["energy_input"][shake])))
    np.testing.assert_allclose(e["energy_kinetic"][shake], 0.05 * v[shake] ** 2,
                               atol=1e-9 * np.max(np.abs(e["energy_input"][shake])))
    assert np.max(np.abs(e["energy_residual"][shake])) < 1e-9 * np.max(e["energy_input"][shake])


def test_recording_the_energy_turns_the_bookkeeping_on():
    m = preloaded_spring()
    assert TransientAnalysis(m).energy is None  # off by default
    m2 = preloaded_spring()
    record_energy(m2)
    assert TransientAnalysis(m2).energy is not None
    with pytest.raises(ModelError, match="records the energy terms"):
        TransientAnalysis(m2, energy=False)
