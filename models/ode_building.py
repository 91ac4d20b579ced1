"""Independent check of the isolated building: its equations of motion integrated directly with
scipy's stiff solvers, without the finite-element code (spec section 7, the paper's "direct
integration", here in plan X-Y). Units kN, mm, s.

Formulation (tiny internal masses, as the paper did): the building moving as rigid roof and
rigid basemat in plan (no torsion: the building is symmetric), carried by four identical
bearings that move together, so one bearing with its quarter of the building is integrated and
the totals are four times its forces. The bearing is the three-element series model of spec
section 3, stacked as in the Figure 4 assembly: ground - element 2 (surface 1) - node a -
element 1 (surfaces 2+3) - node c - element 3 (surface 4) - basemat, with the link masses of
Table 4 at nodes a and c (5e-7 kN s^2/mm each, half of each link beside them). Each element
(spec eq. 16, plan vectors)::

    F_i = (W / Rbar_i) e_i + mu_i(|de_i|) W Z_i + restrainer_i(e_i)
    uy dZ_i/dt = A de_i - Z_i [gamma (|Z_ix de_ix| + |Z_iy de_iy|) + beta Z_i . de_i]

mu of spec eq. 12 at the sliding speed s_i = max(de_i . Z_i / |Z_i|, 0) (= |de_i| while the
element slides, 0 while its friction is still reversing), the coupled Bouc-Wen law (spec eq. 17
in the biaxial form of Park, Wen and Ang 1986, as 3D-BASIS), A = 1, gamma = 0.9, beta = 0.1,
uy = 0.01 mm. With |de_i| in place of s_i (spec eq. 12 read literally) the friction grows with
speed during a reversal while still pointing the old way, a negative damping on the tiny
internal masses: LSODA then took about 25 times the CPU time, and the peaks of the first 8 s of
El Centro moved by 0.1 % (displacement 0.006 %, acceleration 0.1 %, drift 0.1 %).
Restrainers of elements 2 and 3: ``gaps=N`` uniaxial gaps of stiffness kr at
normals axis + 360 k / N degrees, kr max(e . n_k - dbar, 0) n_k summed (an N-gon; N = 2 is one
pair along `axis`), or ``"circle"``, kr max(|e| - dbar, 0) e / |e|. Equations of motion
(relative to the ground, ag the ground acceleration)::

    m_a (a_a + ag) = F_1 - F_2          m_c (a_c + ag) = F_3 - F_1
    m_b (a_b + ag) = k d + c dd - F_3   m_r (a_r + ag) = -(k d + c dd),   d = u_r - u_b

with the story stiffness k = (2 pi / Ts)^2 m_r (Ts = 0.20 s) and c = beta_k k, beta_k = zeta Ts /
pi (zeta = 0.25 %: the finite-element model's stiffness-proportional column damping). State:
u_b, u_a, u_c, u_r, their velocities and Z_1, Z_2, Z_3 (22 values). The bearing axial forces
follow from moment equilibrium of the building about the ground (inertia forces and the weights'
P-delta; the bearings' own moments are left out).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from fem.models.bearings import paper_bearing, series_parameters
from fem.models.buildings import BAY, STORY_HEIGHT, TOTAL_WEIGHT, G
from scipy.integrate import solve_ivp

from fem.errors import ModelError

INTERNAL_MASS = 5.0e-7  # kN s^2/mm at each node between links (spec section 5, Table 4)
KR = 250.0  # kN/mm, restrainer stiffness after contact (spec section 5)
BEARING_HEIGHT = 125.0  # mm
UY, A_BW, GAMMA, BETA = 0.01, 1.0, 0.9, 0.1


def sliding_speed(de, Z):
    """s = max(de . Z / |Z|, 0): the deformation rate along the friction direction (de, Z of
    shape (2, ...)); |de| while sliding, 0 while the friction is still reversing."""
    z = np.hypot(Z[0], Z[1])
    return np.maximum((de[0] * Z[0] + de[1] * Z[1]) / np.where(z > 0, z, 1.0), 0.0) * (z > 0)


@dataclass(frozen=True)
class Element:
    """One series element: k = W / Rbar (kN/mm), friction mu(v) (spec eq. 12), capacity."""

    k: float
    mu_slow: float
    mu_fast: float
    rate: float
    dbar: float  # mm; math.inf: no restrainer


@dataclass
class BuildingODE:
    """The equations of motion of the building on one bearing share (see the module text)."""

    friction: str = "velocity"
    gaps: object = 2
    axis: float = 0.0  # degrees, first restrainer normal from X
    period: float = 0.20
    zeta: float = 0.0025

    def __post_init__(self):
        self.W = TOTAL_WEIGHT / 4
        series = series_parameters(paper_bearing(self.friction, W=self.W),
                                   inner_capacity="unlimited")
        by_surface = {e.surfaces: e for e in series.elements}
        self.elements = [Element(self.W / by_surface[s].R, by_surface[s].mu_slow,
                                 by_surface[s].mu_fast, by_surface[s].rate, by_surface[s].d)
                         for s in ((1,), (2, 3), (4,))]  # elements 2, 1, 3 bottom to top
        self.dbar = self.elements[0].dbar
        self.m_b = self.W / 3 / G
        self.m_r = self.W * 2 / 3 / G
        self.k_story = (2 * math.pi / self.period) ** 2 * self.m_r
        self.c_story = self.zeta * self.period / math.pi * self.k_story
        self.masses = np.array([self.m_b, INTERNAL_MASS, INTERNAL_MASS, self.m_r])
        if self.gaps == "circle":
            self.normals = None
        elif isinstance(self.gaps, int) and not isinstance(self.gaps, bool) and \
                self.gaps >= 2 and self.gaps % 2 == 0:
            angles = np.radians(self.axis + 360.0 * np.arange(self.gaps) / self.gaps)
            self.normals = np.stack([np.cos(angles), np.sin(angles)])  # (2, N)
        else:
            raise ModelError(f"building ODE: gaps must be an even number >= 2 or 'circle', "
                             f"got {self.gaps!r}")
        self.excite()

    def excite(self, ax=None, ay=None) -> None:
        """Ground accelerations (mm/s^2) as functions of t; None for none."""
        def none(t):
            return np.zeros(np.shape(t))

        fx, fy = ax or none, ay or none
        self.ground = lambda t: np.array([fx(t), fy(t)], dtype=float)

    # ------------------------------------------------------------------ constitutive
    def _restrainer(self, e, dbar):
        """Restrainer force (2, k) of deformation e (2, k)."""
        if not math.isfinite(dbar):
            return np.zeros_like(e)
        if self.normals is None:
            r = np.hypot(e[0], e[1])
            scale = KR * np.maximum(r - dbar, 0.0) / np.where(r > 0, r, 1.0)
            return scale * e
        pen = np.maximum(self.normals.T @ e - dbar, 0.0)  # (N, k)
        return KR * (self.normals @ pen)

    def element_forces(self, y):
        """Element forces F (3, 2, k), deformations e, rates de and Z (same shapes), bottom to
        top (elements 2, 1, 3) for states y (22, k)."""
        u = y[0:8].reshape(4, 2, -1)  # basemat, a, c, roof
        v = y[8:16].reshape(4, 2, -1)
        Z = y[16:22].reshape(3, 2, -1)
        zero = np.zeros_like(u[0])
        e = np.stack([u[1] - zero, u[2] - u[1], u[0] - u[2]])
        de = np.stack([v[1], v[2] - v[1], v[0] - v[2]])
        F = np.empty_like(e)
        for i, el in enumerate(self.elements):
            speed = sliding_speed(de[i], Z[i])
            mu = el.mu_fast - (el.mu_fast - el.mu_slow) * np.exp(-el.rate * speed)  # eq. 12
            F[i] = el.k * e[i] + mu * self.W * Z[i] + self._restrainer(e[i], el.dbar)  # eq. 16
        return F, e, de, Z

    def rhs(self, t, y):
        """dy/dt for y of shape (22,) or (22, k) (vectorized over columns; t a scalar or one
        time per column)."""
        flat = y.ndim == 1
        y = y.reshape(22, -1)
        F, e, de, Z = self.element_forces(y)
        u = y[0:8].reshape(4, 2, -1)
        v = y[8:16].reshape(4, 2, -1)
        story = self.k_story * (u[3] - u[0]) + self.c_story * (v[3] - v[0])
        ag = self.ground(t).reshape(2, -1)
        acc = np.stack([story - F[2], F[1] - F[0], F[2] - F[1], -story])
        acc = acc / self.masses[:, None, None] - ag[None]
        s = GAMMA * (np.abs(Z[:, 0] * de[:, 0]) + np.abs(Z[:, 1] * de[:, 1])) \
            + BETA * (Z[:, 0] * de[:, 0] + Z[:, 1] * de[:, 1])
        dZ = (A_BW * de - Z * s[:, None]) / UY  # spec eq. 17, coupled
        out = np.concatenate([y[8:16], acc.reshape(8, -1), dZ.reshape(6, -1)])
        return out[:, 0] if flat else out

    def jacobian(self, t, y):
        """d(rhs)/dy (22, 22) at one state y (22,): the analytic tangent of the equations."""
        y = np.asarray(y, float).reshape(22, 1)
        _, e, de, Z = self.element_forces(y)
        e, de, Z = e[..., 0], de[..., 0], Z[..., 0]
        B = self._incidence
        Kd, Cd, Zd = np.zeros((6, 6)), np.zeros((6, 6)), np.zeros((6, 6))
        Gd, Hd = np.zeros((6, 6)), np.zeros((6, 6))
        eye = np.eye(2)
        for i, el in enumerate(self.elements):
            b = slice(2 * i, 2 * i + 2)
            z_norm = math.hypot(*Z[i])
            speed = float(sliding_speed(de[i], Z[i]))
            decay = math.exp(-el.rate * speed)
            mu = el.mu_fast - (el.mu_fast - el.mu_slow) * decay
            Kd[b, b] = el.k * eye + self._restrainer_tangent(e[i], el.dbar)
            Zd[b, b] = mu * self.W * eye
            if speed > 0:  # s = de . n, n = Z / |Z|
                dmu = (el.mu_fast - el.mu_slow) * el.rate * decay
                n = Z[i] / z_norm
                Cd[b, b] = self.W * dmu * np.outer(Z[i], n)
                Zd[b, b] += self.W * dmu * np.outer(Z[i], (de[i] - n * speed) / z_norm)
            sg = GAMMA * np.sign(Z[i] * de[i])
            s_rate = GAMMA * np.abs(Z[i] * de[i]).sum() + BETA * Z[i] @ de[i]
            Gd[b, b] = (A_BW * eye - np.outer(Z[i], (sg + BETA) * Z[i])) / UY
            Hd[b, b] = -(s_rate * eye + np.outer(Z[i], (sg + BETA) * de[i])) / UY
        minv = np.repeat(1.0 / self.masses, 2)[:, None]
        story = np.zeros((8, 8))
        for c in range(2):  # forces on basemat (node 0) and roof (node 3) from the column
            story[c, [c, 6 + c]] = [-1.0, 1.0]
            story[6 + c, [c, 6 + c]] = [1.0, -1.0]
        J = np.zeros((22, 22))
        J[0:8, 8:16] = np.eye(8)
        J[8:16, 0:8] = minv * (-B.T @ Kd @ B + self.k_story * story)
        J[8:16, 8:16] = minv * (-B.T @ Cd @ B + self.c_story * story)
        J[8:16, 16:22] = minv * (-B.T @ Zd)
        J[16:22, 8:16] = Gd @ B
        J[16:22, 16:22] = Hd
        return J

    @property
    def _incidence(self) -> np.ndarray:
        """B (6, 8): element deformations e (elements 2, 1, 3; x, y) from node displacements
        (basemat, a, c, roof; x, y)."""
        B = np.zeros((6, 8))
        for i, (top, bottom) in enumerate(((1, None), (2, 1), (0, 2))):
            for c in range(2):
                B[2 * i + c, 2 * top + c] = 1.0
                if bottom is not None:
                    B[2 * i + c, 2 * bottom + c] = -1.0
        return B

    def _restrainer_tangent(self, e, dbar) -> np.ndarray:
        if not math.isfinite(dbar):
            return np.zeros((2, 2))
        if self.normals is None:
            r = math.hypot(*e)
            if r <= dbar:
                return np.zeros((2, 2))
            n = e / r
            return KR * ((1 - dbar / r) * (np.eye(2) - np.outer(n, n)) + np.outer(n, n))
        active = self.normals[:, self.normals.T @ e > dbar]
        return KR * active @ active.T

    # ------------------------------------------------------------------ responses
    def responses(self, t, y) -> dict[str, np.ndarray]:
        """The named responses of `shear_building.py` at times t (n,) for states y (22, n)."""
        F, e, _, _ = self.element_forces(y)
        ydot = self.rhs(t, y)
        ag = self.ground(t)
        u = y[0:8].reshape(4, 2, -1)
        a_abs = ydot[8:16].reshape(4, 2, -1) + ag[None]
        out = {}

        def pair(name, xy):
            out[name + "_x"], out[name + "_y"] = xy[0], xy[1]
            out[name] = np.hypot(xy[0], xy[1])

        pair("isolator_displacement", u[0])
        pair("isolator_force_ratio", F[0] / self.W)
        out["base_shear_ratio"] = out.pop("isolator_force_ratio")
        pair("roof_acceleration", a_abs[3] / G)
        pair("drift", u[3] - u[0])
        pair("fp2_displacement", e[0])
        pair("fp3_displacement", e[2])
        # overturning: sum_i (x_i - x_c) N_i = sum_j (-z_j m_j a_j + W_j u_j), four shares
        heights = (BEARING_HEIGHT, BEARING_HEIGHT + STORY_HEIGHT)
        moment = sum(4 * (-z * m * a_abs[j] + m * G * u[j])
                     for j, z, m in ((0, heights[0], self.m_b), (3, heights[1], self.m_r)))
        dn = moment / (2 * BAY)  # (2, n): extra compression at x > x_c and at y > y_c
        signs = ((-1, -1), (1, -1), (1, 1), (-1, 1))  # PLAN corners 1-4 about the centre
        for i, (sx, sy) in enumerate(signs, 1):
            out[f"bearing_axial_force_{i}"] = self.W + sx * dn[0] + sy * dn[1]
        return out

    # ------------------------------------------------------------------ integration
    def integrate(self, duration: float, dt_out: float, *, rtol: float = 1e-6,
                  atol: float = 1e-7, method: str = "LSODA", progress=None):
        """Integrate from rest over `duration` s; returns (t, y) sampled every `dt_out`.

        `atol` is in the state's units (mm, mm/s, Z), scaled per block: displacements atol,
        velocities 100 atol, Z atol."""
        n = int(round(duration / dt_out))
        t_eval = dt_out * np.arange(1, n + 1)
        scale = np.concatenate([np.full(8, 1.0), np.full(8, 100.0), np.full(6, 1.0)])
        fun = self.rhs
        if progress is not None:
            marks = {"next": 0.0}

            def fun(t, y):
                if t >= marks["next"]:
                    progress(min(t / duration, 1.0))
                    marks["next"] = t + duration / 200
                return self.rhs(t, y)
        sol = solve_ivp(fun, (0.0, t_eval[-1]), np.zeros(22), method=method, t_eval=t_eval,
                        rtol=rtol, atol=atol * scale, jac=self.jacobian)
        if not sol.success:
            raise ModelError(f"building ODE: the {method} solver failed at t = "
                             f"{sol.t[-1] if sol.t.size else 0.0:g} s: {sol.message}")
        return sol.t, sol.y
