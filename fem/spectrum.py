"""Elastic response spectra of acceleration records: pseudo-acceleration Sa = omega^2 max|u|.

The linear oscillator ``u'' + 2 zeta omega u' + omega^2 u = -a_g(t)`` (u relative to the
ground) is integrated exactly for a record that is linear between its samples (Nigam &
Jennings 1969, "Calculation of response spectra from strong-motion earthquake records", BSSA
59(2)): over a step h the state (u, v) goes to ``e^{Ah} x + G0 a_i + G1 (a_{i+1} - a_i) / h``
with ``G0 = A^-1 (e^{Ah} - I) b`` and ``G1 = A^-1 (G0 - h b)``, b = (0, -1). Two traps are
avoided:

* the free vibration after the record's end: every oscillator runs on for `FREE_PERIODS`
  periods of zero ground motion after the last sample (a damped free vibration reaches its
  largest |u| within the first period after the end);
* a peak between samples: each step of the record is cut into substeps no longer than
  T / `STEPS_PER_PERIOD` (exact, since the input is linear over the step), and the largest
  sample is then refined over the two substeps beside it at `REFINE` points (exact
  evaluations of the same solution), so the peak is found to about 1 - cos(pi / (20 * 32)),
  1e-5, of its value.

Two components of one station: `rotd100` is the largest over all horizontal angles theta of
the peak of ``u_x cos(theta) + u_y sin(theta)``; for each instant the largest projection is the
resultant, so RotD100 = omega^2 max_t |(u_x, u_y)| exactly (no angle sampling). `srss` is
``sqrt(Sa_x^2 + Sa_y^2)``. Values are in the record's units (g for a PEER file); periods in s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fem.errors import FEMError

FREE_PERIODS = 1.0  # free vibration after the record's end, in periods of the oscillator
STEPS_PER_PERIOD = 20  # longest substep: T / this
REFINE = 32  # exact evaluations in each of the two substeps beside the largest sample
DEFAULT_PERIODS = tuple(np.round(np.concatenate([np.arange(0.05, 1.0, 0.05),
                                                 np.arange(1.0, 6.01, 0.1)]), 4))


class SpectrumError(FEMError):
    """Bad input to a response spectrum (periods, damping, records)."""


def _coefficients(omega, zeta: float, h):
    """(E, G0, G1) of the exact step over h (closed form of e^{Ah} for zeta < 1), broadcast
    over `omega` and `h`: shapes (..., 2, 2), (..., 2), (..., 2)."""
    omega, h = np.broadcast_arrays(np.asarray(omega, float), np.asarray(h, float))
    wd = omega * math.sqrt(1.0 - zeta * zeta)
    decay = np.exp(-zeta * omega * h)
    c, s = np.cos(wd * h), np.sin(wd * h)
    E = np.empty(omega.shape + (2, 2))
    E[..., 0, 0] = decay * (c + zeta * omega / wd * s)
    E[..., 0, 1] = decay * s / wd
    E[..., 1, 0] = -decay * omega * omega / wd * s
    E[..., 1, 1] = decay * (c - zeta * omega / wd * s)

    def solve_a(y0, y1):  # A^-1 y, A = [[0, 1], [-w^2, -2 zeta w]]
        return np.stack([(-2.0 * zeta * omega * y0 - y1) / (omega * omega), y0], axis=-1)

    G0 = solve_a(-E[..., 0, 1], 1.0 - E[..., 1, 1])  # A^-1 (E - I) b, b = (0, -1)
    G1 = solve_a(G0[..., 0], G0[..., 1] + h)  # A^-1 (G0 - h b)
    return E, G0, G1


def _check(periods, damping):
    periods = np.atleast_1d(np.asarray(periods, dtype=float))
    if periods.ndim != 1 or len(periods) == 0 or not np.all(np.isfinite(periods)) \
            or np.any(periods <= 0):
        raise SpectrumError(f"periods must be positive numbers (s), got {periods.tolist()}")
    damping = float(damping)
    if not (math.isfinite(damping) and 0.0 <= damping < 1.0):
        raise SpectrumError(f"damping must be in [0, 1) (fraction of critical), got {damping}")
    return periods, damping


def _responses(records, dt: float, periods, zeta: float):
    """Peaks of the oscillators of `periods` (all with the same substep) under `records`
    (k, n) at step dt: an array (k + 1, P), max|u| of each record, then (with two records)
    max|(u_x, u_y)|, refined between substeps."""
    periods = np.asarray(periods, dtype=float)
    omegas = 2.0 * math.pi / periods
    sub = max(1, math.ceil(dt * STEPS_PER_PERIOD / periods.min()))
    h = dt / sub
    k = records.shape[0]
    free = math.ceil(FREE_PERIODS * periods.max() / dt) + 1
    a = np.concatenate([records, np.zeros((k, free))], axis=1)
    if sub > 1:  # the record at the substeps: linear in between, as the exact solution takes it
        t = np.arange((a.shape[1] - 1) * sub + 1) / sub
        a = np.stack([np.interp(t, np.arange(a.shape[1]), row) for row in a])
    E, G0, G1 = _coefficients(omegas, zeta, h)  # (P, 2, 2), (P, 2), (P, 2)
    Et = np.swapaxes(E, 1, 2)
    slope = np.diff(a, axis=1) / h  # (k, m - 1)
    m = a.shape[1]
    states = np.zeros((k, len(periods), m, 2))
    x = np.zeros((k, len(periods), 2))
    for i in range(m - 1):
        x = np.einsum("kpj,pji->kpi", x, Et) + a[:, i, None, None] * G0 \
            + slope[:, i, None, None] * G1
        states[:, :, i + 1] = x
    u = states[..., 0]
    kinds = [np.abs(u[j]) for j in range(k)] + ([np.hypot(u[0], u[1])] if k == 2 else [])
    out = np.array([size.max(axis=1) for size in kinds])
    # the exact solution inside the substeps beside each largest sample
    taus = np.linspace(0.0, h, REFINE + 1)[1:-1]
    Ef, G0f, G1f = _coefficients(omegas[:, None], zeta, taus[None, :])  # (P, R, ...)
    cols = np.arange(len(periods))
    for kind, size in enumerate(kinds):
        top = np.argmax(size, axis=1)
        for start in (top - 1, top):
            start = np.clip(start, 0, m - 2)
            x0 = states[:, cols, start]  # (k, P, 2)
            xs = (np.einsum("kpj,prij->kpri", x0, Ef)
                  + a[:, start, None, None] * G0f + slope[:, start, None, None] * G1f)
            value = np.abs(xs[kind, ..., 0]) if kind < k else np.hypot(xs[0, ..., 0],
                                                                        xs[1, ..., 0])
            out[kind] = np.maximum(out[kind], value.max(axis=1))
    return out * omegas ** 2


def _groups(periods, dt):
    """Indices of `periods` grouped by their substep count (one integration per group)."""
    subs = np.maximum(1, np.ceil(dt * STEPS_PER_PERIOD / periods)).astype(int)
    return [np.flatnonzero(subs == s) for s in np.unique(subs)]


@dataclass
class Spectra:
    """Pseudo-acceleration spectra at `periods` (s) for `damping`: `psa` {name: array} (one
    per record), and with two records `rotd100` and `srss` (arrays); units of the records."""

    periods: np.ndarray
    damping: float
    psa: dict
    rotd100: np.ndarray | None = None
    srss: np.ndarray | None = None

    def to_json(self) -> dict:
        """The layout of ``fem spectrum --json`` (interfaces.md)."""
        out = {"periods_s": self.periods.tolist(), "damping": self.damping,
               "psa_g": {k: v.tolist() for k, v in self.psa.items()}}
        if self.rotd100 is not None:
            out["rotd100_g"] = self.rotd100.tolist()
            out["srss_g"] = self.srss.tolist()
        return out


def _aligned(motions):
    """The records as one array (k, n) at their common step (the shorter padded with zeros:
    a record is zero after its end)."""
    dts = {round(m.dt, 12) for m in motions}
    if len(dts) != 1:
        raise SpectrumError("the two records of a pair need the same time step, got "
                            + " and ".join(f"{m.dt:g} s ({m.source or m.name})" for m in motions))
    n = max(m.npts for m in motions)
    out = np.zeros((len(motions), n))
    for row, m in zip(out, motions, strict=True):
        row[:m.npts] = m.values
    return out, motions[0].dt


def peaks(motions, periods, damping: float = 0.05) -> np.ndarray:
    """Sa of one or two records (`GroundMotion`s, one time step) at `periods` (s): an array
    (k + 1, P) or (1, P): Sa of each record, then, for a pair, RotD100."""
    periods, damping = _check(periods, damping)
    records, dt = _aligned(list(motions))
    out = np.empty((len(records) + (len(records) == 2), len(periods)))
    for group in _groups(periods, dt):
        out[:, group] = _responses(records, dt, periods[group], damping)
    return out


def pseudo_acceleration(motion, periods, damping: float = 0.05) -> np.ndarray:
    """Sa (units of `motion`) at each of `periods` (s)."""
    return peaks([motion], periods, damping)[0]


def rotd100(motion_x, motion_y, periods, damping: float = 0.05) -> np.ndarray:
    """RotD100 Sa of the pair at each of `periods`: omega^2 max_t |(u_x, u_y)|."""
    return peaks([motion_x, motion_y], periods, damping)[2]


def spectra(motions, periods=DEFAULT_PERIODS, damping: float = 0.05, names=None) -> Spectra:
    """`Spectra` of one or two records (`GroundMotion`s); two give also RotD100 and SRSS."""
    motions = list(motions)
    if not 1 <= len(motions) <= 2:
        raise SpectrumError(f"give one or two records, got {len(motions)}")
    periods, damping = _check(periods, damping)
    names = list(names or [m.name for m in motions])
    if len(set(names)) < len(names):
        names = [f"{n} ({i + 1})" for i, n in enumerate(names)]
    values = peaks(motions, periods, damping)
    out = Spectra(periods, damping, dict(zip(names, values, strict=False)))
    if len(motions) == 2:
        out.rotd100, out.srss = values[2], np.hypot(values[0], values[1])
    return out


def parse_periods(text: str | None):
    """``"0.5,1,2"`` -> [0.5, 1.0, 2.0]; None: `fem.spectrum.DEFAULT_PERIODS`."""
    if text is None:
        return list(DEFAULT_PERIODS)
    try:
        return [float(p) for p in text.split(",") if p.strip()]
    except ValueError:
        raise SpectrumError(f"--periods expects T1,T2,... in s, got {text!r}") from None


def spectra_figure(result, title: str = ""):
    """Sa against T: each record, and RotD100 and SRSS of a pair."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 4.2), layout="constrained")
    ax = fig.subplots()
    for name, values in result.psa.items():
        ax.plot(result.periods, values, lw=1.0, label=name)
    if result.rotd100 is not None:
        ax.plot(result.periods, result.rotd100, "k-", lw=1.6, label="RotD100")
        ax.plot(result.periods, result.srss, "k--", lw=1.2, label="SRSS")
    ax.set_xlabel("period T (s)")
    ax.set_ylabel(f"pseudo-acceleration Sa (g), {100 * result.damping:g} % damping")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    ax.set_title(title, fontsize="medium")
    return fig
