"""The native triple FP element (`triple_fp`): consistent tangent, entry point, the exact
monotonic curve of the paper's Table 1, the start-stop sequence of spec section 1, circular
restrainers and bidirectional friction, uplift and loud failures."""

from importlib.metadata import entry_points

import numpy as np
import pytest
from fem.models.bearings import paper_bearing
from fem.models.native_bearing import triple_fp_params
from fem.models.oracle import LoadingCurve

from fem import registry
from fem.context import StepContext
from fem.errors import ElementError

W, HEIGHT = 50.0, 125.0
COORDS = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, HEIGHT]])
CURVE = LoadingCurve.from_bearing(paper_bearing("single"))


def nodal(plan, N=W, kv=None):
    """Element DOFs (n, 12): top node moved by `plan` (n, 2) and pressed down to carry N."""
    plan = np.atleast_2d(plan)
    u = np.zeros((len(plan), 12))
    u[:, 6:8] = plan
    u[:, 8] = -N / (kv or triple_fp_params(paper_bearing())["kv"])
    return u


def group_of(build, n, friction="single", **options):
    params = triple_fp_params(paper_bearing(friction), **options)
    group = build("triple_fp", np.repeat(COORDS[None], n, axis=0), params, 3)
    # a step with rates (c_v > 0, as a dynamic one): the sliding speeds are increments / dt
    group.begin_step(StepContext(time=0.01, dt=0.01, c_v=100.0))
    return group


def drive(group, plans, dt=0.01):
    """Commit the top node through `plans` (steps, n, 2) with backward-Euler velocities."""
    previous = np.zeros((group.n, 12))
    for plan in plans:
        u = nodal(plan)
        group.update(u, (u - previous) / dt)
        group.commit_state()
        previous = u
    return previous


def ramp(start, end, steps):
    start, end = np.asarray(start, float), np.asarray(end, float)
    return [start + (end - start) * s for s in np.linspace(0, 1, steps + 1)[1:]]


def test_found_through_its_entry_point():
    eps = {ep.name: ep.value for ep in entry_points(group=registry.ENTRY_POINT_GROUP)}
    assert eps["triple_fp"] == "fem.elements.triple_fp:TripleFP"
    assert registry.get("triple_fp").__module__ == "fem.elements.triple_fp"


def test_tangent_matches_finite_differences(build, check_tangents):
    """dF/du (and dF/dv = 0: `damping()` is None), velocity-dependent friction, four bearings
    in one group: sliding in regime III; pressed on restrainer 1 (regime IV) in a skew
    direction; just after a reversal (elastic) and further on (sliding back); both outer
    restrainers and bidirectional."""
    g = group_of(build, 4, "velocity")
    paths = [ramp((0, 0), (30, 0), 80),
             ramp((0, 0), (100, 40), 80),
             ramp((0, 0), (50, 0), 79) + ramp((50, 0), (49.9, 0), 1),
             ramp((0, 0), (110, 90), 80)]
    last = drive(g, np.stack(paths, axis=1))
    trial = last + nodal([(0.3, 0.02), (0.4, 0.1), (-0.02, 0.01), (0.3, -0.5)], N=0) \
        - nodal(np.zeros((4, 2)), N=0)
    trial[:, 8] *= 1.1  # the axial force changes too
    v = (trial - last) / 0.01
    g.update(trial, v)
    assert g.regime().tolist()[:2] == [3, 4]
    assert g.surfaces.touched[1, 0] and g.surfaces.touched[3].tolist() == [1, 0, 0, 1]
    check_tangents(g, trial, v, rtol=1e-5)
    # after the reversal, sliding back
    g.update(trial, v)
    g.commit_state()
    back = trial.copy()
    back[2, 6] -= 5.0
    v = (back - trial) / 0.01
    check_tangents(g, back, v, rtol=1e-5)


def test_sliding_speed_is_each_surfaces_increment_over_dt(build):
    """Velocity-dependent friction takes each surface's own speed, its increment along its
    friction direction over the step dt (materials/triple_fp_surfaces.py), not the bearing's
    velocity: the same force for any nodal velocity, and mu of spec eq. 12 at that speed; in a
    quasi-static step (no rates, c_v = 0) the speed is zero: the slow friction."""
    g = group_of(build, 1, "velocity")
    bearing = paper_bearing("velocity")
    drive(g, [p[None] for p in ramp((0, 0), (30, 0), 80)])  # regime II-III, sliding
    x = nodal([(30.4, 0.0)])
    forces = []
    for v in (np.zeros_like(x), (x - nodal([(30.0, 0.0)])) / 0.01, np.full_like(x, -7.0)):
        g.update(x, v)
        forces.append(g.resisting_force().copy())
    assert g.damping() is None
    np.testing.assert_array_equal(forces[0], forces[1])
    np.testing.assert_array_equal(forces[0], forces[2])
    sf = g.surfaces
    step = (sf.U - sf.U_c)[0, :, 0]  # along +X, the friction direction of every surface
    np.testing.assert_allclose(sf.speed[0], np.maximum(step, 0.0) / 0.01, rtol=1e-12)
    assert np.sum(sf.speed[0] > 1.0) >= 2  # 0.4 mm in 10 ms shared by the sliding surfaces

    def surface_forces(mu):
        """N c_i + N mu_i Z_i of the four surfaces (no restrainer is touched at 30 mm)."""
        N = -g.qb[0, 0]
        c = sf.U[0, :, 0] / np.array(bearing.R_eff)
        c[1] += c[0]
        c[2] += c[3]
        return N * c + N * mu * sf.Z[0, :, 0]

    mu = np.array([f.mu(s) for f, s in zip(bearing.friction, sf.speed[0], strict=True)])
    np.testing.assert_allclose(surface_forces(mu), sf.F[0, 0], rtol=1e-9)  # spec eq. 12
    g.begin_step(StepContext(time=0.01, dt=0.01, c_v=0.0))
    g.update(x, np.zeros_like(x))
    assert not np.any(sf.speed)
    slow = np.array([f.mu_slow for f in bearing.friction])
    np.testing.assert_allclose(surface_forces(slow), sf.F[0, 0], rtol=1e-9)


def test_monotonic_push_follows_table_1_and_the_start_stop_sequence(build):
    """F/W against Table 1 (regimes I-V) and the surface displacements: 2 moves, stops when 1
    starts and restarts at restrainer 1; 3 moves until 4 starts and restarts at restrainer 4;
    they add up to the total."""
    g = group_of(build, 1)
    us = np.linspace(0.0, 150.0, 1501)[1:]
    F, U, regime = [], [], []
    previous = np.zeros((1, 12))
    for u in us:
        x = nodal([(u, 0.0)])
        g.update(x, (x - previous) / 0.1)
        g.commit_state()
        previous = x
        F.append(g.qb[0, 1] / W)
        U.append(g.surfaces.U[0, :, 0].copy())
        regime.append(g.regime()[0])
    F, U, regime = np.array(F), np.array(U), np.array(regime)
    exact = CURVE.force(us) / W
    error = np.abs(F - exact)
    # Bouc-Wen (uy = 0.01 mm per surface) rounds the corners, most at u* (2.2e-4 there);
    # restrainer penetration (k_stop = 250 kN/mm) softens regimes IV-V (5.8e-4 at 150 mm)
    assert np.max(error[us > 0.5]) < 1.5e-3
    assert np.max(error[(us > 2.0) & (us < CURVE.u_dr1)]) < 1.5e-4  # 5.7e-5 achieved, at u**
    np.testing.assert_allclose(U.sum(axis=1), us, rtol=0, atol=1e-9)
    u_star, u_2star, u_dr1, u_dr4 = CURVE.u_star, CURVE.u_star2, CURVE.u_dr1, CURVE.u_dr4
    R1, R2, R3, R4 = CURVE.R_eff
    mu1, mu2, _, mu4 = CURVE.mu

    def at(u):
        return U[np.argmin(np.abs(us - u))]

    # regime II/III: surface 2 stopped at (mu1 - mu2) Reff2, surface 3 until u** at
    # (mu4 - mu3) Reff3 (closed form of Table 1), surface 1 and 4 at rest before u* / u**
    u2_stop, u3_stop = (mu1 - mu2) * R2, (mu4 - mu2) * R3
    for u in (u_star + 1, 0.5 * (u_2star + u_dr1), u_dr1 - 1):
        assert at(u)[1] == pytest.approx(u2_stop, abs=0.005)
    for u in (u_2star + 1, u_dr1 - 1, u_dr4 - 1):
        assert at(u)[2] == pytest.approx(u3_stop, abs=0.005)
    # at rest but for the Bouc-Wen elastic deformation (a few uy)
    assert abs(at(u_star - 0.2)[0]) < 0.05 and abs(at(u_2star - 1)[3]) < 0.05
    assert at(u_dr1 + 1)[0] == pytest.approx(64.0, abs=0.05)  # on restrainer 1
    # surface 2 restarts, taking Reff2/(Reff2+Reff4) of the motion in regime IV
    assert at(u_dr1 + 10)[1] == pytest.approx(u2_stop + 10 * R2 / (R2 + R4), abs=0.02)
    assert at(u_dr4 + 1)[3] == pytest.approx(64.0, abs=0.05)
    assert at(u_dr4 + 10)[2] == pytest.approx(u3_stop + 10 * R3 / (R2 + R3), abs=0.05)
    # the regime response, away from the transitions
    for u, expected in ((0.7, 1), (10, 2), (60, 3), (120, 4), (145, 5)):
        assert regime[np.argmin(np.abs(us - u))] == expected, u


def test_inner_restrainer_option(build):
    """Past the end of regime V (u2 = d2 at F_end) the inner restrainer stiffens the bearing;
    without it (the paper's series model) regime V goes on with stiffness W/(Reff2+Reff3)."""
    on, off = group_of(build, 1), group_of(build, 1, inner_restrainer=False)
    path = [np.array([[u, 0.0]]) for u in np.linspace(0, 170.0, 341)[1:]]
    drive(on, path)
    drive(off, path)
    assert CURVE.u_end < 170
    F_off = off.qb[0, 1] / W
    assert F_off == pytest.approx(CURVE.regime_force(5, 170.0) / W, rel=0.003)
    assert on.qb[0, 1] / W > F_off + 0.5
    assert on.surfaces.touched[0].tolist() == [1, 1, 1, 1]
    assert 19.0 < np.linalg.norm(on.surfaces.U[0, 1]) < 19.0 + (170.0 - 166.0) / 2


def test_circular_orbit_gives_friction_of_constant_magnitude(build):
    """A circular orbit at 40 mm (regime III in every direction, no restrainer) after a ramp:
    |F| constant, pointing behind the radius by a constant angle."""
    g = group_of(build, 1)
    radius = 40.0
    path = ramp((0, 0), (radius, 0), 80)
    angles = np.linspace(0, 6 * np.pi, 2161)[1:]
    path += [radius * np.array([np.cos(a), np.sin(a)]) for a in angles]
    force = []
    previous = np.zeros((1, 12))
    for plan in path:
        x = nodal(plan)
        g.update(x, (x - previous) / 0.01)
        g.commit_state()
        previous = x
        force.append(g.qb[0, 1:3].copy())
    force = np.array(force)[-720:]  # the third revolution (steady: the second still drifts)
    size = np.linalg.norm(force, axis=1)
    radial = np.array(path[-720:]) / radius
    tangential = radial @ np.array([[0, 1], [-1, 0]])
    assert np.ptp(size) < 3e-6 * size.mean()  # 8.5e-7 achieved
    friction = np.einsum("ij,ij->i", force, tangential)
    assert np.ptp(friction) < 3e-6 * abs(friction.mean())
    # friction opposes the motion and lies between the inner and the outer friction forces
    assert 0.01 * W < friction.mean() < 0.06 * W


def test_uplift_carries_nothing_and_recontact_restarts(build):
    g = group_of(build, 1)
    drive(g, ramp((0, 0), (30, 0), 10))
    lifted = nodal([(31.0, 0.0)], N=0)
    lifted[:, 8] = 0.5
    g.update(lifted, np.zeros_like(lifted))
    assert np.all(g.resisting_force() == 0) and np.all(g.tangent_stiffness()[:, :3, :3] == 0)
    g.commit_state()
    assert np.all(g.surfaces.Z == 0)
    x = nodal([(31.0, 0.0)])
    g.update(x, np.zeros_like(x))
    assert np.isfinite(g.resisting_force()).all()


def test_failed_local_solve_names_the_element(build):
    g = group_of(build, 2)
    g.tags = g.surfaces.tags = np.array([17, 18])
    g.surfaces.max_iter = 1
    with pytest.raises(ElementError, match=r"triple_fp: local solve .* element\(s\) 1[78]: u="):
        g.update(nodal([(100.0, 30.0), (80.0, 0.0)]), np.zeros((2, 12)))


def test_a_bearing_pushed_past_its_capacity_after_uplift_is_reported_physically(build):
    """Lifted off (N = 0), the bearing holds nothing and surface 4 takes the motion, far past
    its restrainer; pressed down again there, no equilibrium of the surfaces exists: the error
    says so in words (capacity, uplift), not as a local solve's residual."""
    g = group_of(build, 1)
    g.tags = g.surfaces.tags = np.array([105])
    drive(g, ramp((0, 0), (30, 0), 10))
    lifted = nodal([(1e5, 0.0)], N=0)
    lifted[:, 8] = 0.5
    g.update(lifted, np.zeros_like(lifted))
    g.commit_state()
    with pytest.raises(ElementError) as err:
        g.update(nodal([(1e5, 0.0)], N=330.0), np.zeros((1, 12)))
    text = str(err.value)
    assert text.startswith("triple_fp: bearing(s) pushed past their displacement capacity")
    assert "after an uplift" in text and "residual" not in text
    assert ("element 105: displacement 1e+05 against a capacity of 166 (d1 + d2 + d3 + d4) "
            "with surface 4 at 9.997e+04 past its d4 = 64, axial compression N = 330") in text
    assert err.value.tags == (105,)


@pytest.mark.parametrize("eta", [1.0, 3.0])
def test_bouc_wen_exponent_other_than_2(build, check_tangents, eta):
    """eta = 1 and 3 (the Bouc-Wen step's Newton path, not the eta = 2 closed form): the
    cyclic test's loops (sine along X, period 10 s, 400 steps per cycle) against the
    closed-form oracle (90th percentile of the force error 1.8e-3 of the peak at 25 mm,
    7.8e-4 at 140 mm, as for eta = 2: with uy = 0.01 mm the exponent only shapes the corners;
    energy per cycle -1.8e-3 and -1.1e-4), and the tangent against finite differences while
    sliding two-way."""
    from tests.models.test_cyclic_test import PEAKS, cycle_energy, loop_error

    period, steps = 10.0, 400
    t = np.arange(1, 2 * steps + 1) * period / steps
    for amplitude, bound, energy in ((25.0, 2.5e-3, 2.5e-3), (140.0, 1.2e-3, 3e-4)):
        g = group_of(build, 1, eta=eta)
        u = amplitude * np.sin(2 * np.pi * t / period)
        f = []
        previous = np.zeros((1, 12))
        for x in u:
            nodes = nodal([(x, 0.0)])
            g.update(nodes, (nodes - previous) / (period / steps))
            g.commit_state()
            previous = nodes
            f.append(g.qb[0, 1] / W)
        run = dict(u=u, f=np.array(f), t=t)
        assert loop_error(run) < bound * PEAKS[amplitude], amplitude
        fe, reference = cycle_energy(run)
        assert fe == pytest.approx(reference, rel=energy), amplitude
    g = group_of(build, 1, "velocity", eta=eta)
    last = drive(g, [p[None] for p in ramp((0, 0), (60, 20), 60) + ramp((60, 20), (58, 25), 5)])
    trial = last + nodal([(-0.3, 0.2)], N=0) - nodal(np.zeros((1, 2)), N=0)
    check_tangents(g, trial, (trial - last) / 0.01, rtol=1e-5)


HEATING = dict(temperature_factor=True, pressure_factor=True, contact_radius=(60, 30, 30, 60),
               p_ref=(0.003, 0.012, 0.012, 0.003), conductivity=0.0018)


def shear_tangent_error(g, u, v, h=1e-5):
    """max |dF/dp - central differences| / max |dF/dp| of the bearings' plan forces F with
    respect to the top node's plan and axial displacements (the rows and columns where
    friction, pressure and temperature act; the whole-element check measures against the
    axial stiffness, 1e4 times larger)."""
    g.update(u, v)
    k = g.tangent_stiffness()[:, 6:8, 6:9].copy()
    fd = np.empty_like(k)
    for j in range(3):
        step = np.zeros_like(u)
        step[:, 6 + j] = h
        g.update(u + step, v)
        plus = g.resisting_force()[:, 6:8].copy()
        g.update(u - step, v)
        fd[:, :, j] = (plus - g.resisting_force()[:, 6:8]) / (2 * h)
    g.update(u, v)
    return np.max(np.abs(k - fd) / np.max(np.abs(fd), axis=(1, 2))[:, None, None])


def test_tangent_with_heating_matches_finite_differences(build, check_tangents):
    """Friction with pressure and temperature factors (Kumar et al. 2015), the temperature
    solved with the step's friction: dF/du and dF/dN include dT/du through the heat flux (a
    conductivity 10 times steel's, so that the temperature terms are large), fast sliding
    (2-4 mm per 10 ms step) in regime III, after a reversal, bidirectional, on a restrainer."""
    g = group_of(build, 3, "velocity", **HEATING)
    paths = [ramp((0, 0), (30, 0), 15), ramp((0, 0), (40, 30), 15),
             ramp((0, 0), (60, 0), 15)]
    last = drive(g, np.stack(paths, axis=1))
    sf = g.surfaces
    assert np.all(sf.T.max(axis=1) > 34.0) and np.all(sf.q[:, 2] > 0.0)  # hot; inner slider too
    trial = last + nodal([(4.0, 0.0), (3.0, 2.0), (-4.0, 0.5)], N=0) - nodal(np.zeros((3, 2)), N=0)
    trial[:, 8] *= 1.1
    v = (trial - last) / 0.01
    assert shear_tangent_error(g, trial, v) < 5e-6  # achieved 5.3e-7
    check_tangents(g, trial, v, rtol=1e-5)
    g.update(trial, v)
    g.commit_state()
    more = trial + nodal([(3.0, 0.0), (2.0, 3.0), (-4.0, 0.0)], N=0) - nodal(np.zeros((3, 2)), N=0)
    assert shear_tangent_error(g, more, (more - trial) / 0.01) < 5e-6  # 2.2e-8


def test_heated_surfaces_temperature_is_the_conduction_of_their_own_flux(build):
    """Two cycles at 400 mm/s peak (sine, 40 mm, dt = 10 ms): every surface's temperature at the
    end of each step is the half-space integral of its own flux up to and including that step
    (`fem.materials.heating`, direct O(N^2) sum: within the fit's relative error), the flux
    being mu p v with mu at that same temperature (implicit, not lagged: the surface forces
    N c_i + N mu_i Z_i match F); the heat generated is the friction work of every step to
    round-off, and the trial thermal state reverts."""
    from fem.materials.heating import direct_surface_temperature, fit_inverse_sqrt

    options = dict(HEATING, conductivity=0.018, pressure_factor=False,
                   contact_radius=(25, 15, 15, 25))
    g = group_of(build, 1, "velocity", **options)
    sf = g.surfaces
    dt, R = 0.01, np.array(paper_bearing().R_eff)
    t = dt * np.arange(1, 127)
    x = 40.0 * np.sin(10.0 * t)
    previous, Uc = np.zeros((1, 12)), np.zeros(4)
    T, q, heat, work = [], [], [], []
    for xi in x:
        u = nodal([(xi, 0.0)])
        g.update(u, (u - previous) / dt)
        T.append(sf.T[0].copy())
        q.append(sf.q[0].copy())
        heat.append(sf.heat[0].copy())
        N, U, F = sf.p[0, 2], sf.U[0, :, 0], sf.F[0, 0]
        c = U / R
        c[1] += c[0]
        c[2] += c[3]
        friction = F - N * c  # no restrainer touched at 40 mm
        np.testing.assert_allclose(N * g.get_response("friction")[0] * sf.Z[0, :, 0], friction,
                                   rtol=1e-9, atol=1e-9 * abs(F))
        work.append(np.maximum(friction * (U - Uc), 0.0))  # negative: against the friction
        g.commit_state()
        previous, Uc = u, U.copy()
    T, q, heat = np.array(T), np.array(q), np.array(heat)
    assert T.max() > 30.0 and np.all(q[:, [0, 2, 3]].max(axis=0) > 0)
    eps = fit_inverse_sqrt(1e-4, 1e4).error
    for i in range(4):
        exact = direct_surface_temperature(q[:, i], dt, 4.44, 0.018)
        assert np.all(np.abs(T[:, i] - exact) <= eps * (exact - 20.0) + 1e-9), i
    # to the local solve's residual (1e-11 N): F - N c_i differs from f_i by that
    np.testing.assert_allclose(heat, np.cumsum(work, axis=0), rtol=1e-9, atol=1e-9)
    # trial, revert, the same trial again
    committed = (sf.T.copy(), sf.S.copy(), sf.heat.copy())
    u = nodal([(40.0 * np.sin(10.0 * 1.27), 0.0)])
    g.update(u, (u - previous) / dt)
    first = (sf.T.copy(), sf.S.copy(), sf.F.copy())
    assert not np.array_equal(first[0], committed[0])
    g.revert_to_last_commit()
    for now, then in zip((sf.T, sf.S, sf.heat), committed, strict=True):
        np.testing.assert_array_equal(now, then)
    g.update(u, (u - previous) / dt)
    for now, then in zip((sf.T, sf.S, sf.F), first, strict=True):
        np.testing.assert_array_equal(now, then)


def test_pressure_factor_of_kumar_et_al(build):
    """k_p = 0.7^((p - p_ref) / 50 MPa) with p = N / (pi r^2) (Kumar et al. 2015): at N = 50 kN
    on r = 25 mm (25.5 MPa) against p_ref = 10 MPa, k_p = 0.8956 on every surface's friction
    (quasi-static push: the slow values, no heating)."""
    g = group_of(build, 1, pressure_factor=True, contact_radius=(25.0,) * 4,
                 p_ref=(0.01,) * 4)
    g.begin_step(StepContext(time=0.01, dt=0.01, c_v=0.0))
    drive(g, [p[None] for p in ramp((0, 0), (30, 0), 60)])
    kp = 0.7 ** ((W / (np.pi * 25.0 ** 2) - 0.01) / 0.05)
    assert kp == pytest.approx(0.8956, abs=1e-4)
    slow = np.array([f.mu_slow for f in paper_bearing().friction])
    np.testing.assert_allclose(g.get_response("friction")[0], kp * slow, rtol=1e-12)
    sf = g.surfaces
    c = sf.U[0, :, 0] / np.array(paper_bearing().R_eff)
    c[1] += c[0]
    c[2] += c[3]
    np.testing.assert_allclose(W * c + W * kp * slow * sf.Z[0, :, 0], sf.F[0, 0], rtol=1e-9)


@pytest.mark.parametrize("options, message", [
    (dict(temperature_factor=True), "'contact_radius' is needed with temperature_factor"),
    (dict(pressure_factor=True, contact_radius=(25.0,) * 4), "'p_ref'"),
    (dict(temperature_factor=True, contact_radius=(25.0,) * 4, heat_time_range=(1.0, 0.1)),
     "'heat_time_range' must be"),
    (dict(temperature_factor=True, contact_radius=(25.0, -1.0, 25.0, 25.0)), "contact_radius"),
])
def test_heating_parameters_are_checked(build, options, message):
    with pytest.raises(Exception, match=message):
        group_of(build, 1, **options)


def test_a_step_outside_the_conduction_fit_is_an_error(build):
    g = group_of(build, 1, temperature_factor=True, contact_radius=(25.0,) * 4)
    with pytest.raises(ElementError, match="time step 1e-05 outside the range 0.0001 .. 10000"):
        g.begin_step(StepContext(time=1e-5, dt=1e-5, c_v=1e5))
        g.update(nodal([(0.0, 0.0)]), np.zeros((1, 12)))
