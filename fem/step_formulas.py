"""The formulas of a Newmark/HHT Newton step, written once for both Newton paths.

Compiled functions (`fem.jit.inner`) that the Python hooks call on the domain's arrays - the
integrator (`fem.integrators.newmark`: predictor, corrector, unbalance, the constant part of the
effective tangent), the convergence tests (`fem.convergence`: the norms) and the line search
(`fem.algorithms.LineSearch`: its decisions) - and that the compiled step
(`fem.compiled_newton`) links in, so the two paths cannot drift apart. Each object keeps its
place in the OpenSees separation (the integrator owns the state update, the test its norm, the
algorithm its search); only the arithmetic lives here.

Newmark in displacement form (Newmark 1959; HHT-alpha, Hilber, Hughes & Taylor 1977): an
increment dq of q_{n+1} changes v_{n+1} by c_c dq and a_{n+1} by c_m dq, c_c = gamma/(beta dt),
c_m = 1/(beta dt^2); the unbalance is (1 + alpha)(P - f_d - F) - alpha (P_n - G_n) - M a, the
effective tangent c_m M + (1 + alpha)(K + c_c (C + C_T)).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from fem.jit import inner


# ---------------------------------------------------------------------- the integrator
@inner
def newmark_predict(q_n, v_n, a_n, dt, q, v, a):
    """The predictor of constant acceleration: q = q_n + dt v_n + dt^2/2 a_n, v = v_n + dt a_n,
    a = a_n (so a_{n+1} = a_n and v_{n+1} = v_n + dt a_n for any beta, gamma)."""
    h = 0.5 * dt * dt
    for i in range(len(q)):
        q[i] = q_n[i] + dt * v_n[i] + h * a_n[i]
        v[i] = v_n[i] + dt * a_n[i]
        a[i] = a_n[i]


@inner
def newmark_correct(q, v, a, dq, eta, c_c, c_m, q_out, v_out, a_out):
    """The corrector of an increment eta dq: q_out = q + eta dq, v_out = v + c_c eta dq,
    a_out = a + c_m eta dq (the outputs may be the inputs)."""
    for i in range(len(q)):
        d = eta * dq[i]
        q_out[i] = q[i] + d
        v_out[i] = v[i] + c_c * d
        a_out[i] = a[i] + c_m * d


@inner
def hht_unbalance(p, f_d, f, p_n, g_n, inertia, alpha, out):
    """out = (1 + alpha)(P - f_d - F) - alpha (P_n - G_n) - M a, `inertia` = M a."""
    for i in range(len(p)):
        out[i] = ((1.0 + alpha) * (p[i] - f_d[i] - f[i]) - alpha * (p_n[i] - g_n[i])
                  - inertia[i])


def effective_constant(mass, k_linear, damping, c_m: float, scale: float, c_c: float):
    """The part of the effective tangent that stays while c_m, scale and c_c do:
    c_m M + scale (K_lin + c_c C), with `damping` C None for none. On the matrices' data
    vectors (one pattern) or on dense matrices alike; called once per step size."""
    out = c_m * mass + scale * k_linear
    if damping is not None:
        out += (scale * c_c) * damping
    return out


# ---------------------------------------------------------------------- convergence norms
NORM_DISP_INCR, NORM_UNBALANCE, ENERGY_INCR = range(3)


@inner
def dot(x, y):
    s = 0.0
    for i in range(len(x)):
        s += x[i] * y[i]
    return s


@inner
def convergence_norm(kind, dq, r_before, r_after):
    """The norm `kind` of an iteration: NORM_DISP_INCR |dq|, NORM_UNBALANCE |r_after|,
    ENERGY_INCR |dq . r_before| / 2 (2-norms)."""
    if kind == NORM_DISP_INCR:
        return math.sqrt(dot(dq, dq))
    if kind == NORM_UNBALANCE:
        return math.sqrt(dot(r_after, r_after))
    return 0.5 * abs(dot(dq, r_before))


# ---------------------------------------------------------------------- the line search
# The search on s(eta) = dq . R(q + eta dq) after the full step (`fem.algorithms.LineSearch`):
# `search_start`, then while `search_trial` gives a factor: move there, evaluate s,
# `search_took`. Its state: the accepted factor eta and s(eta), the bracket [lo, hi] with
# s at its ends, s(0) and s(1).
Search = namedtuple("Search", "eta s lo s_lo hi s_hi s0 s1")
GO_ON, ACCEPTED, NOT_FINITE = range(3)  # verdicts of `search_took`


@inner
def search_start(s0, s1, tolerance):
    """(whether to search, the state at the full step): no search when s(0) = 0, s(1) is not
    finite or |s(1)| <= tolerance |s(0)|."""
    search = not (s0 == 0.0 or not np.isfinite(s1) or abs(s1) <= tolerance * abs(s0))
    return search, Search(1.0, s1, 0.0, s0, 1.0, s1, s0, s1)


@inner
def search_trial(state, min_eta, max_eta):
    """The next factor to try, NaN to stop: regula falsi when s changes sign over [lo, hi],
    else the secant through s(0) and s(1) beyond the full step while it decreases; clipped to
    [min_eta, max_eta]; NaN too when it is the factor already taken."""
    if np.sign(state.s_lo) != np.sign(state.s_hi):
        trial = state.hi - state.s_hi * (state.hi - state.lo) / (state.s_hi - state.s_lo)
    elif abs(state.s1) < abs(state.s0):
        trial = state.s0 / (state.s0 - state.s1)
    else:
        return np.nan
    trial = min(max(trial, min_eta), max_eta)
    return np.nan if trial == state.eta else trial


@inner
def search_took(state, trial, s, tolerance):
    """(verdict, state) after s(trial) = s. NOT_FINITE: s is not (move back to state.eta and
    stop); ACCEPTED: |s| <= tolerance |s(0)|, or the extrapolation did not change the sign of
    s; GO_ON. The bracket: Illinois variant of regula falsi (the end kept twice has its s
    halved); after the extrapolation [1, trial] brackets the root."""
    if not np.isfinite(s):
        return NOT_FINITE, state
    lo, s_lo, hi, s_hi, s0, s1 = state.lo, state.s_lo, state.hi, state.s_hi, state.s0, state.s1
    if abs(s) <= tolerance * abs(s0):
        return ACCEPTED, Search(trial, s, lo, s_lo, hi, s_hi, s0, s1)
    if np.sign(s_lo) == np.sign(s_hi):  # extrapolated once; do not repeat
        if np.sign(s) == np.sign(s0):
            return ACCEPTED, Search(trial, s, lo, s_lo, hi, s_hi, s0, s1)
        return GO_ON, Search(trial, s, 1.0, s1, trial, s, s0, s1)
    if np.sign(s) == np.sign(s_hi):
        return GO_ON, Search(trial, s, lo, 0.5 * s_lo, trial, s, s0, s1)
    return GO_ON, Search(trial, s, trial, s, hi, 0.5 * s_hi, s0, s1)
