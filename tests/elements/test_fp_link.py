"""FP link: energy, stiffness, friction law, uplift, coupled circular friction, tangents.

Element-level tests drive a vertical link (node i fixed) by prescribing node j's displacements
and velocities; the references are closed forms (4 mu W D, W/R, spec eq. 12, mu W on a circle)
and finite differences. The last tests run the link through the framework.
"""

import math

import numpy as np
import pytest
from fem.elements.fp_link import FPLink
from fem.integrators.load_control import LoadControl
from fem.materials.bouc_wen import BoucWen
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from fem import Constant, Model, Sine, StaticAnalysis, registry
from fem.errors import AnalysisError, ElementError, ModelError

W, R, KV = 50.0, 382.0, 8000.0
FP2 = dict(R=R, mu_slow=0.02, mu_fast=0.04, rate=0.112, kv=KV, uy=0.01, k_rot=3e6,
           shear_location=12.5, k_eff=0.202)


def vertical(ndm, n=1, height=25.0):
    top = [0.0, 0.0, height] if ndm == 3 else [0.0, height]
    return np.repeat(np.array([[[0.0] * ndm, top]]), n, axis=0)


def top_motion(ndm, x, y=0.0, axial=-W / KV):
    """Element DOF vectors (n, nedof) with node j at (x, y) horizontally, `axial` vertically."""
    x = np.atleast_1d(np.asarray(x, float))
    u = np.zeros((len(x), 12 if ndm == 3 else 6))
    if ndm == 3:
        u[:, 6], u[:, 7], u[:, 8] = x, y, axial
    else:
        u[:, 3], u[:, 4] = x, axial
    return u


def horizontal_force(group):
    """Resisting force at node j along global X (and Y in 3D), (n, 1 or 2)."""
    f = group.resisting_force()
    return f[:, 6:8] if group.ndm == 3 else f[:, 3:4]


def drive(group, xs, vxs, ys=None, vys=None):
    """Step through a path of node-j positions and velocities, committing each step."""
    out = []
    for k in range(len(xs)):
        y = 0.0 if ys is None else ys[k]
        vy = 0.0 if vys is None else vys[k]
        group.update(top_motion(group.ndm, xs[k], y), top_motion(group.ndm, vxs[k], vy, 0.0))
        out.append(horizontal_force(group).copy())
        group.commit_state()
    return np.array(out)


def loop_area(u, f):
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(u)))


# ------------------------------------------------------------------ slow cyclic behaviour
@pytest.mark.parametrize("case", ["3d_x", "3d_diagonal", "2d", "3d_plastic", "2d_plastic"])
def test_slow_cycle_energy_and_post_sliding_stiffness(build, case):
    ndm = 2 if case.startswith("2d") else 3
    params = dict(FP2)
    if case.endswith("plastic"):
        params.update(hysteresis="plastic", k_elastic=0.02 * W / 0.01)  # spec section 5
    group = build("fp_link", vertical(ndm), params, ndm)
    D, period = 100.0, 1e5  # slow: a |v| <= 7e-4, mu within 0.07 % of mu_slow
    t = np.linspace(0.0, 1.25 * period, 501)
    s, ds = D * np.sin(2 * np.pi * t / period), D * 2 * np.pi / period * np.cos(
        2 * np.pi * t / period)
    c = 1 / math.sqrt(2) if case == "3d_diagonal" else 1.0
    ys, vys = (c * s, c * ds) if case == "3d_diagonal" else (None, None)
    force = drive(group, c * s, c * ds, ys, vys)
    # the force component along the path
    f_path = c * (force[:, 0, 0] + force[:, 0, 1]) if case == "3d_diagonal" else force[:, 0, 0]
    cycle = slice(100, 501)  # t = T/4 .. 5T/4: +D -> -D -> +D
    energy = loop_area(s[cycle], f_path[cycle])
    assert abs(energy / (4 * 0.02 * W * D) - 1) < 0.01  # the claim
    assert abs(energy / (4 * 0.02 * W * D) - 1) < 1e-3  # regression: achieved 3.6e-4 - 4.0e-4
    # post-sliding stiffness on the reloading branch, -0.6 D .. +0.9 D
    rising = (ds > 0) & (t > 0.5 * period) & (s > -0.6 * D) & (s < 0.9 * D)
    slope = np.polyfit(s[rising], f_path[rising], 1)[0]
    assert abs(slope / (W / R) - 1) < 0.005  # the claim
    assert abs(slope / (W / R) - 1) < 4e-5  # regression: achieved 1.3e-5


def test_friction_at_given_sliding_speeds_matches_eq12(build):
    speeds = np.array([0.5, 5.0, 10.0, 30.0, 100.0, 500.0])
    n = len(speeds)
    group = build("fp_link", vertical(3, n), FP2, 3)
    u_end = 20.0
    for frac in np.linspace(0, 1, 201)[1:]:
        group.update(top_motion(3, frac * u_end * np.ones(n)), top_motion(3, speeds, 0, 0))
        group.commit_state()
    friction = horizontal_force(group)[:, 0] / W - u_end / R
    hand = [0.04 - (0.04 - 0.02) * math.exp(-0.112 * v) for v in speeds]
    assert np.allclose(friction, hand, rtol=1e-9)
    assert np.allclose(group.get_response("Z")[:, 0], 1.0, atol=1e-12)
    assert np.all(group.get_response("sliding") == 1.0)


@pytest.mark.parametrize("ndm,hysteresis", [(2, "bouc_wen"), (3, "bouc_wen"), (3, "plastic")])
def test_no_negative_damping_at_a_reversal(build, ndm, hysteresis):
    """Slide +X fast, then reverse: while the friction still points +X the link sticks, the
    coefficient is mu_slow (the sliding speed along the friction is zero) and dF/dv has no
    negative eigenvalue; once the friction points the new way, it is eq. 12 at |v| again."""
    params = dict(FP2, hysteresis=hysteresis, k_elastic=100.0)
    group = build("fp_link", vertical(ndm), params, ndm)
    v = 50.0
    drive(group, np.linspace(0.0, 10.0, 41)[1:], np.full(40, v))
    group.update(top_motion(ndm, 10.0 - 1e-4), top_motion(ndm, -v, 0.0, 0.0))
    c = group.damping()
    assert np.min(np.linalg.eigvalsh(0.5 * (c + c.transpose(0, 2, 1)))) >= -1e-12
    assert np.max(np.abs(c)) == 0.0
    xs = 10.0 - np.linspace(0.0, 5.0, 41)[1:]
    force = drive(group, xs, np.full(40, -v))
    mu = (W * xs[-1] / R - force[-1, 0, 0]) / W
    assert mu == pytest.approx(0.04 - 0.02 * math.exp(-0.112 * v), rel=1e-6)
    c = group.damping()
    assert np.min(np.linalg.eigvalsh(0.5 * (c + c.transpose(0, 2, 1)))) >= -1e-12
    assert np.max(np.abs(c)) > 0.0


# ------------------------------------------------------------------ uplift and recontact
@pytest.mark.parametrize("hysteresis", ["bouc_wen", "plastic"])
def test_uplift_gives_zero_forces_and_recontact_carries_load(build, hysteresis):
    params = dict(FP2, hysteresis=hysteresis, k_elastic=100.0)
    group = build("fp_link", vertical(3), params, 3)
    drive(group, [5.0, 10.0], [50.0, 50.0])
    group.update(top_motion(3, 11.0, 0.0, axial=+0.2), top_motion(3, 50.0, 0, 0))  # uplift
    f, k = group.resisting_force(), group.tangent_stiffness()
    trans = [0, 1, 2, 6, 7, 8]
    assert not f[0, trans].any()
    assert not k[0][np.ix_(trans, trans)].any()
    assert not group.damping()[0].any()
    assert group.get_response("axial_force")[0, 0] == 0.0
    assert group.get_response("sliding")[0, 0] == 0.0
    group.commit_state()
    group.update(top_motion(3, 12.0, 0.0, axial=+0.1), top_motion(3, 50.0, 0, 0))  # still up
    group.commit_state()
    # recontact where it landed: axial load back, friction starts from zero (sticking)
    group.update(top_motion(3, 12.0), top_motion(3, 0.0, 0, 0))
    assert np.isclose(group.get_response("axial_force")[0, 0], W, rtol=1e-12)
    assert np.isclose(group.resisting_force()[0, 8], -W, rtol=1e-12)  # balances the load
    assert np.allclose(horizontal_force(group)[0], [W * 12.0 / R, 0.0], rtol=1e-12)
    group.commit_state()
    group.update(top_motion(3, 14.0), top_motion(3, 50.0, 0, 0))  # slides again
    mu = 0.04 - 0.02 * math.exp(-0.112 * 50.0)
    # one implicit Bouc-Wen step of du = 2 from Z = 0 (eta = 2): Z^2 du + Z uy = du
    du, uy = 2.0, 0.01
    z = (-uy + math.sqrt(uy**2 + 4 * du**2)) / (2 * du) if hysteresis == "bouc_wen" else 1.0
    assert np.isclose(horizontal_force(group)[0, 0], W * (14.0 / R + mu * z), rtol=1e-12)


# ------------------------------------------------------------------ coupled friction circle
def test_circular_orbit_friction_is_mu_w_all_around_and_opposes_velocity(build):
    r, period, nstep = 50.0, 2.0, 720
    theta = np.linspace(0, 2 * np.pi, nstep + 1)[1:]
    w = 2 * np.pi / period
    x, y = r * (np.cos(theta) - 1.0), r * np.sin(theta)  # a circle through the origin
    vx, vy = -r * w * np.sin(theta), r * w * np.cos(theta)
    group = build("fp_link", vertical(3), FP2, 3)
    force = drive(group, x, vx, y, vy)[:, 0]
    friction = force - (W / R) * np.column_stack([x, y])  # remove the pendulum force
    mu = 0.04 - 0.02 * math.exp(-0.112 * r * w)  # constant speed r w
    after = theta > np.pi / 2
    size = np.linalg.norm(friction, axis=1)[after]
    assert np.allclose(size, mu * W, rtol=1e-5)  # all around: no overshoot on the diagonals
    velocity = np.column_stack([vx, vy])[after]
    cos = np.sum(friction[after] * velocity, axis=1) / (size * r * w)
    lag = np.arccos(np.clip(cos, -1, 1))
    # along the velocity up to a steady lag: asin(uy / r) (Z trails by its yield displacement,
    # as the slip point of an elastic-plastic slider) plus dtheta / 2 (the chord of a step)
    assert np.allclose(lag, math.asin(0.01 / r) + 0.5 * (theta[1] - theta[0]), atol=1e-6)
    # an uncoupled model (one uniaxial Bouc-Wen per direction) overshoots on the diagonals
    uncoupled = BoucWen([0.01, 0.01])
    z = []
    for xx, yy in zip(x, y, strict=True):
        z.append(uncoupled.set_trial([[xx], [yy]])[0][:, 0])
        uncoupled.commit_state()
    assert np.linalg.norm(z, axis=1)[after].max() > 1.38


# ------------------------------------------------------------------ consistent tangents
def random_links(rng, ndm, n):
    coords = rng.uniform(-100, 100, (n, 2, ndm))
    coords[: n // 4, 1] = coords[: n // 4, 0]  # zero length: vertical axis
    coords[n // 4: n // 2, 1] = coords[n // 4: n // 2, 0]
    coords[n // 4: n // 2, 1, ndm - 1] += 40.0  # vertical links
    params = []
    for e in range(n):
        length = np.linalg.norm(coords[e, 1] - coords[e, 0])
        p = dict(R=rng.uniform(100, 500), mu_slow=rng.uniform(0.01, 0.05),
                 mu_fast=rng.uniform(0.05, 0.13), rate=rng.uniform(0.02, 0.2),
                 kv=rng.uniform(500, 8000), uy=rng.uniform(0.005, 0.05),
                 k_rot=rng.uniform(1e3, 1e5), shear_location=rng.uniform(0, 1) * length,
                 eta=(2.0, 3.0, 1.5)[e % 3])
        if e % 4 == 1:
            p.update(hysteresis="plastic", k_elastic=rng.uniform(50, 300))
        if ndm == 3 and e % 2:
            p.update(vecxz=tuple(rng.standard_normal(3)))
        params.append(p)
    return coords, params


def compress(group, u, rng, low=1e-3, high=1e-2):
    """Adjust node j along each element's axis so that the axial deformation is in (-high,-low)."""
    axis_row = group.b[:, 0, :]
    target = -rng.uniform(low, high, group.n)
    ub0 = np.einsum("ni,ni->n", axis_row, u)
    half = group.nedof // 2
    axis = axis_row[:, half: half + group.ndm]
    u = u.copy()
    u[:, half: half + group.ndm] += (target - ub0)[:, None] * axis
    return u


@pytest.mark.parametrize("ndm", [3, 2])
def test_global_tangents_match_finite_differences(build, check_tangents, rng, ndm):
    coords, params = random_links(rng, ndm, 48)
    group = build("fp_link", coords, params, ndm)
    nedof = group.nedof
    # a committed history: Z (and the plastic slip) along the committed shear deformation
    u_c = compress(group, 0.01 * rng.standard_normal((group.n, nedof)), rng)
    group.update(u_c, rng.standard_normal((group.n, nedof)))
    group.commit_state()
    # generic trial states, with the shears moved about uy from the committed ones
    u = compress(group, u_c + 0.003 * rng.standard_normal((group.n, nedof)), rng)
    v = 20.0 * rng.standard_normal((group.n, nedof))
    check_tangents(group, u, v, rtol=2e-6, h=1e-8)
    # right after a reversal: back along the committed deformation, by a fraction of uy
    u_rev = compress(group, 0.998 * u_c, rng)
    check_tangents(group, u_rev, -v, rtol=2e-6, h=1e-9)
    du = group.ub[group.bw][:, group.shear] - group.bouc_wen.u_c
    assert np.all(np.sum(group.bouc_wen.z_c * du, axis=1) < 0)  # against Z: a reversal
    assert group.get_response("axial_force").min() > 0.0


def test_tangent_at_first_contact(build, check_tangents, rng):
    coords, params = random_links(rng, 3, 24)
    group = build("fp_link", coords, params, 3)
    u_up = 0.01 * rng.standard_normal((group.n, 12))
    u_up = compress(group, u_up, rng, low=-0.02, high=-0.01)  # elongated: uplift
    group.update(u_up, np.zeros_like(u_up))
    assert not group.get_response("axial_force").any()
    group.commit_state()
    u = compress(group, u_up + 0.002 * rng.standard_normal(u_up.shape), rng, 1e-6, 2e-6)
    v = 10.0 * rng.standard_normal(u.shape)
    check_tangents(group, u, v, rtol=2e-6, h=1e-9)


def test_tangent_includes_axial_and_velocity_coupling(build):
    """The terms OpenSees's bearings leave out are there and have the closed-form values."""
    group = build("fp_link", vertical(3), FP2, 3)
    drive(group, [10.0], [40.0])
    v = 40.0
    group.update(top_motion(3, 12.0), top_motion(3, v, 0.0, 0.0))
    k, c = group.tangent_stiffness()[0], group.damping()[0]
    z = group.get_response("Z")[0, 0]
    mu = 0.04 - 0.02 * math.exp(-0.112 * v)
    dmu = 0.112 * 0.02 * math.exp(-0.112 * v)
    # d(fx_j)/d(uz_j) = -kv (u/R + mu Z);  d(fx_j)/d(vx_j) = W Z dmu/dv
    assert np.isclose(k[6, 8], -KV * (12.0 / R + mu * z), rtol=1e-12)
    assert np.isclose(c[6, 6], W * z * dmu, rtol=1e-12)


# ------------------------------------------------------------------ errors
def test_failed_local_iteration_names_the_element():
    class CappedFPLink(FPLink):
        local_max_iter = 1
        type_name = "fp_link"  # built directly, not by the registry, which would set it

    params = [CappedFPLink.check_params(p, 3, 6) for p in (dict(FP2), dict(FP2, eta=3.0))]
    group = CappedFPLink([7, 19], params, 3, 6)
    group.set_domain(vertical(3, 2))
    with pytest.raises(ElementError) as info:
        group.update(top_motion(3, np.array([1.0, 1.0])), np.zeros((2, 12)))
    assert info.value.tags == (19,) and info.value.element_type == "fp_link"
    assert "19" in str(info.value) and "du=" in str(info.value)


def test_non_finite_trial_is_an_element_error(build):
    group = build("fp_link", vertical(2, 2), FP2, 2, tags=[3, 4])
    u = top_motion(2, np.array([1.0, np.nan]))
    with pytest.raises(ElementError, match=r"non-finite .*\[4\]"):
        group.update(u, np.zeros_like(u))


@pytest.mark.parametrize("params,ndm,message", [
    (dict(FP2, hysteresis="plastic"), 3, "'k_elastic' is required"),
    (dict(FP2, hysteresis="elastic"), 3, "'hysteresis' must be one of bouc_wen, plastic"),
    (dict(FP2, gamma=0.1, beta=0.5), 3, "gamma >= |beta|"),
    (dict(FP2, shear_location=30.0), 3, "'shear_location' (30.0) exceeds"),
    (dict(FP2, vecxz=(0.0, 0.0, 2.0)), 3, "parallel to the element axis"),
    (dict(FP2, vecxz=(1.0, 0.0, 0.0)), 2, "3D models only"),
    (dict(FP2, R=-1.0), 3, "'R' must be positive"),
    (dict(FP2, eta=0.5), 3, "'eta' must be >= 1"),
    ({k: v for k, v in FP2.items() if k != "kv"}, 3, "'kv' is required"),
    # the wording of models/bearings.py (SurfaceFriction)
    (dict(FP2, mu_slow=0.06, mu_fast=0.02), 3,
     "mu_slow must not exceed mu_fast, got mu_slow = 0.06 > mu_fast = 0.02"),
    (dict(FP2, mu_slow=1.0, mu_fast=1.2), 3, "'mu_slow' must be in [0, 1), got 1.0"),
    (dict(FP2, mu_fast=1.5), 2, "'mu_fast' must be in [0, 1), got 1.5"),
])
def test_bad_parameters_name_element_and_parameter(params, ndm, message):
    m = Model(ndm)
    m.node(1, *([0.0] * ndm))
    m.node(2, *([0.0] * (ndm - 1) + [25.0]))
    with pytest.raises(ModelError) as info:
        m.element("fp_link", 5, (1, 2), **params)
    assert "element 5 (fp_link)" in str(info.value) and message in str(info.value)


def test_fp_link_needs_rotational_dofs():
    m = Model(3, ndf=3)
    m.node(1, 0.0, 0.0, 0.0)
    m.node(2, 0.0, 0.0, 25.0)
    with pytest.raises(ModelError, match="6 DOFs per node"):
        m.element("fp_link", 1, (1, 2), **FP2)


# ------------------------------------------------------------------ property-based
def build_3d(params):
    cls = registry.get("fp_link")
    group = cls([1], [cls.check_params(dict(params), 3, 6)], 3, 6)
    group.set_domain(vertical(3))
    return group


moves = st.lists(st.tuples(st.floats(-50, 50), st.floats(-50, 50), st.booleans()),
                 min_size=1, max_size=30)


@settings(max_examples=40, deadline=None)
@given(path=moves, plastic=st.booleans())
def test_z_never_leaves_the_unit_circle(path, plastic):
    params = dict(FP2, hysteresis="plastic", k_elastic=100.0) if plastic else FP2
    group = build_3d(params)
    x = y = 0.0
    for dx, dy, up in path:
        x, y = x + dx * 0.01, y + dy * 0.01
        group.update(top_motion(3, x, y, 0.1 if up else -W / KV),
                     top_motion(3, dx, dy, 0.0))
        assert np.linalg.norm(group.get_response("Z")[0]) <= 1.0 + 1e-12
        group.commit_state()


# ------------------------------------------------------------------ through the framework
def single_link_model():
    """Node 1 fixed, node 2 under W and a 100 mm, 0.5 Hz sinusoid along X."""
    m = Model(3)
    m.node(1, 0.0, 0.0, 0.0)
    m.node(2, 0.0, 0.0, 25.0)
    m.fix(1)
    m.element("fp_link", 1, (1, 2), **FP2)
    m.pattern("gravity", Constant()).load(2, fz=-W)
    m.pattern("cycle", Sine(2.0)).impose(2, ux=100.0)
    return m


class LinkRecorder:
    def __init__(self, group):
        self.group, self.t, self.u, self.f = group, [], [], []

    def record(self, domain):
        self.t.append(domain.committed.time)
        self.u.append(domain.node_values("disp", 2, "ux"))
        self.f.append(self.group.resisting_force()[0, 6])


def test_done_when_peak_force_and_energy_of_a_0_5_hz_cycle():
    """R = 382 mm, W = 50 kN, mu 0.02-0.04, a = 0.112 s/mm, 100 mm at 0.5 Hz (static analysis,
    pseudo-time = time in seconds; the imposed DOF gets the series' velocity)."""
    m = single_link_model()
    dt, D, w = 0.005, 100.0, np.pi
    analysis = StaticAnalysis(m, LoadControl(dt))
    rec = LinkRecorder(analysis.domain.group_by_type["fp_link"])
    analysis.recorders.append(rec)
    analysis.analyze(int(round(2.5 / dt)))
    t, u, f = np.array(rec.t), np.array(rec.u), np.array(rec.f)
    # at the displacement peak (t = 2.5 s) the sliding velocity vanishes: F/W = D/R + fmin
    peak = np.argmin(np.abs(t - 2.5))
    assert abs(u[peak] - D) < 1e-3
    hand = D / R + 0.02
    assert abs(f[peak] / W / hand - 1) < 0.01  # the claim
    assert abs(f[peak] / W / hand - 1) < 2e-5  # regression: achieved 6.8e-6
    # one cycle, t = 0.5 .. 2.5 s, against the ideal rigid-plastic value
    cycle = (t > 0.5 - 1e-9) & (t < 2.5 + 1e-9)
    energy = loop_area(u[cycle], f[cycle])

    def mu(v):
        return 0.04 - 0.02 * np.exp(-0.112 * abs(v))

    ideal = W * quad(lambda s: mu(D * w * np.cos(w * s)) * abs(D * w * np.cos(w * s)),
                     0.5, 2.5, limit=200, points=[1.0, 2.0])[0]
    assert abs(energy / ideal - 1) < 0.02  # the claim
    assert abs(energy / ideal - 1) < 4e-4  # regression: achieved 1.5e-4
    # the largest F/W of the loop comes just before the peak, where friction is still fast;
    # the ideal rigid-plastic loop, sampled finely, gives the same
    ts = np.linspace(0.5, 2.5, 200001)
    ideal_max = np.max(D * np.sin(w * ts) / R + mu(D * w * np.cos(w * ts)) * np.sign(
        np.cos(w * ts)))
    assert abs(f[cycle].max() / W / ideal_max - 1) < 0.01  # the claim
    assert abs(f[cycle].max() / W / ideal_max - 1) < 2e-5  # regression: achieved 8.0e-6
    assert max(analysis.iterations) <= 3


def test_k_eff_lets_gravity_start_from_rest():
    """Horizontal DOFs held only by the link: the exact tangent is zero in shear at rest."""
    def gravity_model(k_eff):
        m = Model(3)
        m.node(1, 0.0, 0.0, 0.0)
        m.node(2, 0.0, 0.0, 25.0)
        m.fix(1)
        m.element("fp_link", 1, (1, 2), **dict(FP2, k_eff=k_eff))
        m.pattern("gravity", Constant()).load(2, fz=-W)
        return m

    with pytest.raises(AnalysisError, match="singular|mechanism"):
        StaticAnalysis(gravity_model(0.0), LoadControl(1.0)).analyze(1)
    m = gravity_model(0.202)
    StaticAnalysis(m, LoadControl(1.0)).analyze(1)
    assert np.isclose(m.node_disp(2, "uz"), -W / KV, rtol=1e-12)
    assert np.isclose(m.domain().group_by_type["fp_link"].get_response("axial_force")[0, 0], W)


# ------------------------------------------------------------------ state and matrices
def test_mixed_group_trial_state_is_pure_and_revert_restores(build, rng):
    params = [dict(FP2), dict(FP2, hysteresis="plastic", k_elastic=100.0), dict(FP2, eta=3.0)]
    group = build("fp_link", vertical(3, 3), params, 3)
    a = compress(group, 0.5 * rng.standard_normal((3, 12)), rng)
    b = compress(group, 0.5 * rng.standard_normal((3, 12)), rng)
    va, vb = 30 * rng.standard_normal((3, 12)), 30 * rng.standard_normal((3, 12))
    group.update(a, va)
    group.commit_state()
    group.update(b, vb)
    first = group.resisting_force().copy()
    group.update(a, va)
    group.update(b, vb)
    assert np.array_equal(group.resisting_force(), first)
    group.revert_to_last_commit()
    group.update(b, vb)
    assert np.array_equal(group.resisting_force(), first)
    group.revert_to_start()
    group.update(b, vb)
    fresh = build("fp_link", vertical(3, 3), params, 3)
    fresh.update(b, vb)
    assert np.array_equal(group.resisting_force(), fresh.resisting_force())


def test_initial_stiffness_and_lumped_mass(build):
    group = build("fp_link", vertical(3), dict(FP2, mass=5e-7), 3)
    k0 = group.initial_stiffness()[0]
    # node j: vertical kv, horizontal k_eff, torsion (rz) k_rot; bending about X adds the
    # shear stiffness through the lever arm L - s = 12.5 from the shear location
    assert np.allclose(np.diag(k0)[[6, 7, 8, 11]], [0.202, 0.202, KV, 3e6], rtol=1e-12)
    assert np.isclose(k0[9, 9], 3e6 + 0.202 * 12.5**2, rtol=1e-12)
    m = group.mass()[0]
    assert np.allclose(np.diag(m), [2.5e-7] * 3 + [0.0] * 3 + [2.5e-7] * 3 + [0.0] * 3)
    assert np.count_nonzero(m) == 6
    assert build("fp_link", vertical(3), FP2, 3).mass() is None


def test_elastic_energy_is_the_work_of_a_sticking_link(build):
    """Plastic model below yield: everything is recoverable, so the stored energy equals the
    work done on the link along the path (axial compression first, then shear and rotation)."""
    params = dict(FP2, hysteresis="plastic", k_elastic=100.0)
    group = build("fp_link", vertical(3), params, 3)
    path = np.zeros((401, 12))
    s = np.linspace(0.0, 1.0, 201)
    path[:201, 8] = -W / KV * s  # compress to N = W
    path[200:, 8] = -W / KV
    path[200:, 6] = 0.004 * s  # shear below the yield displacement mu N / k_elastic = 0.01
    path[200:, 11] = 1e-4 * s  # twist
    work = 0.0
    f_prev = np.zeros(12)
    for k in range(1, len(path)):
        group.update(path[k][None], np.zeros((1, 12)))
        f = group.resisting_force()[0]
        work += 0.5 * (f + f_prev) @ (path[k] - path[k - 1])
        f_prev = f
    assert group.get_response("sliding")[0, 0] == 0.0
    assert group.elastic_energy()[0] == pytest.approx(work, rel=1e-4)
