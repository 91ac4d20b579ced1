"""The native element's heated friction against OpenSees's FPBearingPTV (Kumar, Whittaker &
Constantinou 2015) on a single FP: `triple_fp` with surfaces 2-4 held by a friction of 0.5
(they do not slide), surface 1 the single FP's surface (R = 1000 mm, mu_ref = 0.08, contact
radius 25 mm, 25.5 MPa at W = 50 kN, the temperature factor only), driven at 20 mm x sin(20 t)
(400 mm/s peak, always over the plate's centre) for 10 cycles, dt = 2 ms; OpenSees: a static
analysis with the displacement imposed (FPBearingPTV then takes the speed as increment / dt)."""

import numpy as np
import pytest

from fem import testing
from fem.context import StepContext

W, R, MU, RADIUS, AMPLITUDE, OMEGA, DT, CYCLES = 50.0, 1000.0, 0.08, 25.0, 20.0, 20.0, 0.002, 10
D, K = 4.44, 0.018  # mm^2/s, kN/(s C): steel
STEPS = int(round(2 * np.pi / OMEGA / DT))  # per cycle
T = DT * np.arange(1, CYCLES * STEPS + 1)
X = AMPLITUDE * np.sin(OMEGA * T)


def opensees_run(ops):
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    ops.node(1, 0.0, 0.0, 0.0)
    ops.node(2, 0.0, 0.0, 0.0)
    ops.fix(1, 1, 1, 1, 1, 1, 1)
    ops.fix(2, 0, 1, 0, 1, 1, 1)
    ops.uniaxialMaterial("Elastic", 1, 1600.0)
    ops.uniaxialMaterial("Elastic", 2, 1e6)
    # mu_ref, no pressure factor (p_ref), temperature factor with D and k, no velocity factor,
    # Reff, contact radius, k_initial, materials, local x vertical, y along X, unit 4: kN mm s C
    ops.element("FPBearingPTV", 1, 1, 2, MU, 0, 0.0255, 1, D, K, 0, 0.0, R, RADIUS, 250.0,
                1, 2, 2, 2, 0, 0, 1, 1, 0, 0, 0.0, 0, 0.0, 40, 1e-12, 4)
    ops.timeSeries("Constant", 1)
    ops.pattern("Plain", 1, 1)
    ops.load(2, 0.0, 0.0, -W, 0.0, 0.0, 0.0)
    ops.timeSeries("Path", 2, "-time", 0.0, *T, "-values", 0.0, *X)
    ops.pattern("Plain", 2, 2)
    ops.sp(2, 1, 1.0)
    ops.constraints("Transformation")
    ops.numberer("Plain")
    ops.system("FullGeneral")
    ops.test("NormDispIncr", 1e-10, 50)
    ops.algorithm("Newton")
    ops.integrator("LoadControl", DT)
    ops.analysis("Static")
    force, temperature = [], []
    for k in range(len(T)):
        assert ops.analyze(1) == 0, f"OpenSees failed at step {k}"
        ops.reactions()
        force.append(-ops.nodeReaction(1, 1))
        temperature.append(ops.eleResponse(1, "temperature")[0])
    ops.wipe()
    return np.array(force), np.array(temperature)


def native_run():
    params = dict(R_eff=(R, 53.0, 53.0, 435.0), mu_slow=(MU, 0.5, 0.5, 0.5),
                  d=(100.0, 19.0, 19.0, 64.0), kv=1600.0, uy=(0.01, 0.005, 0.005, 0.01),
                  k_rot=1e6, temperature_factor=True, contact_radius=(RADIUS,) * 4)
    g = testing.make_group("triple_fp", np.array([[[0, 0, 0], [0, 0, 125.0]]]), params, 3)
    force, temperature, flux = [], [], []
    previous = np.zeros((1, 12))
    for time, x in zip(T, X, strict=True):
        g.begin_step(StepContext(time=time, dt=DT, c_v=1 / DT))
        u = np.zeros((1, 12))
        u[0, 6], u[0, 8] = x, -W / 1600.0
        g.update(u, (u - previous) / DT)
        g.commit_state()
        previous = u
        force.append(g.qb[0, 1])
        temperature.append(g.surfaces.T[0, 0])
        flux.append(g.surfaces.q[0, 0])
    return np.array(force), np.array(temperature), np.array(flux)


def test_friction_falls_cycle_by_cycle_as_in_fpbearingptv(openseespy):
    f_os, T_os = opensees_run(openseespy)
    f, temperature, q = native_run()
    peaks = [np.max(x.reshape(CYCLES, STEPS), axis=1) for x in (f_os, f)]
    # friction falls cycle by cycle in both, by a fifth over the ten cycles
    for p in peaks:
        assert np.all(np.diff(p) < 0.0) and p[-1] < 0.82 * p[0]
    # the peak force of every cycle agrees (achieved 0.07 %)
    np.testing.assert_allclose(peaks[1], peaks[0], rtol=2e-3)
    # the temperature rise at the cycles' ends: native above OpenSees by 7.1 % after one cycle,
    # 1.9 % after ten: OpenSees's sum weighs the flux j steps back by dt / sqrt((j + 1) dt),
    # which for a constant flux gives 2 sqrt(t) - 1.46 sqrt(dt) instead of the exact 2 sqrt(t);
    # that sum over the native element's own flux reproduces OpenSees's temperatures within
    # 1.1 % (one cycle) to 0.64 % (ten; the rest: OpenSees's friction lags a step)
    ends = np.arange(1, CYCLES + 1) * STEPS - 1
    rise_os, rise = T_os[ends] - 20.0, temperature[ends] - 20.0
    assert np.all((rise / rise_os - 1.0 > 0.0) & (rise / rise_os - 1.0 < 0.08))
    assert rise[-1] / rise_os[-1] - 1.0 < 0.025
    c = np.sqrt(D / np.pi) / K
    their_sum = np.array([c * np.sum(q[e::-1] * DT / np.sqrt(T[:e + 1])) for e in ends])
    assert np.max(np.abs(their_sum / rise_os - 1.0)) < 0.012
    assert temperature[-1] == pytest.approx(110.6, abs=0.5)  # 20 C + 90.6 C in 3.1 s
