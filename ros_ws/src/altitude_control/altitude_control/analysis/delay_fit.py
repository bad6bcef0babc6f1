"""Delay (and gain) estimation by fitting the delayed, saturated P loop (3.106) to a recorded
step response (§3.2.4.2, §5.3, Tables 7.8–7.10).

Model (Figure 5.19): u(t) = sat(K_P (r(t) - z(t))), z'(t) = K_g u(t - T_d), saturation ±1 m/s.
The continuous-time loop is integrated with a fixed fine step (trapezoidal); the delay is continuous
(fractional delays by linear interpolation of the command history), so the simulated response
is a smooth function of (T_d, K_g) and a Gauss–Newton fit (scipy.optimize.least_squares) gives
the estimate and, from the Jacobian at the optimum, standard errors and 95 % intervals.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats
from scipy.optimize import least_squares


def simulate_p_loop(
    t,
    setpoint,
    kp: float,
    delay: float,
    gain: float = 1.0,
    saturation: float | None = 1.0,
    z0: float | None = None,
    step: float = 0.002,
) -> np.ndarray:
    """Altitude of the P loop (3.106) on the sample times ``t`` for the setpoint samples given
    (held between samples). ``z0``: initial altitude (default: 0)."""
    t = np.asarray(t, dtype=float)
    r = np.asarray(setpoint, dtype=float)
    if t.ndim != 1 or t.shape != r.shape or len(t) < 2 or np.any(np.diff(t) <= 0):
        raise ValueError('t and setpoint must be equal-length 1-D arrays with increasing t')
    if not (delay >= 0 and np.isfinite(delay)):
        raise ValueError(f'delay must be non-negative, got {delay}')
    # align the fine grid with the (nominal) sample period so held setpoint steps fall on it
    period = float(np.median(np.diff(t)))
    step = period / max(1, int(np.ceil(period / step - 1e-9)))
    n = int(np.ceil((t[-1] - t[0]) / step - 1e-9)) + 1
    tf = t[0] + np.arange(n) * step
    rf = r[np.clip(np.searchsorted(t, tf, side='right') - 1, 0, len(r) - 1)]
    d = delay / step
    d0 = int(np.floor(d + 1e-9))
    frac = max(d - d0, 0.0)
    lim = np.inf if saturation is None else float(saturation)
    z = np.empty(n)
    u_right = np.zeros(n)  # u on [t_k, t_k+1) starts at sat(K_P (r_k - z_k))
    u_left = np.zeros(n)  # left limit at t_k: sat(K_P (r_{k-1} - z_k)) (setpoint steps jump)
    zk = 0.0 if z0 is None else float(z0)

    def sat(v):
        return v if -lim <= v <= lim else (lim if v > 0 else -lim)

    def cell(j):
        """∫ u over [t_j, t_j+1] by the trapezoidal rule (u = 0 before t_0)."""
        return 0.5 * step * (u_right[j] + u_left[j + 1]) if j >= 0 else 0.0

    # z(t_k+1) = z(t_k) + K_g ∫ u(t - T_d) dt; the delayed interval covers the last `frac` of
    # history cell k-d0-1 and the first 1-frac of cell k-d0, so jumps stay where they belong:
    # second order accurate, also across setpoint steps. Delays below one step: forward Euler.
    for k in range(n):
        z[k] = zk
        u_right[k] = sat(kp * (rf[k] - zk))
        u_left[k] = sat(kp * (rf[k - 1] - zk)) if k > 0 else 0.0
        if d0 >= 1:
            j = k - d0
            zk = zk + gain * ((1.0 - frac) * cell(j) + frac * cell(j - 1))
        else:
            zk = zk + step * gain * ((1.0 - frac) * u_right[k] + frac * (u_right[k - 1] if k else 0.0))
    return np.interp(t, tf, z)


def p_loop_step_exact(t, loop_gain: float, delay: float) -> np.ndarray:
    """Exact unit-step response of the unsaturated loop (3.106), K e^{-sT}/(s + K e^{-sT}).

    Expanding Z(s) = Σ_{n≥1} (-1)^{n+1} K^n e^{-nsT}/s^{n+1} (method of steps) gives the finite sum
    z(t) = Σ_{n=1}^{⌊t/T⌋} (-1)^{n+1} (K (t - nT))^n / n!, an independent check of the simulation.
    """
    from scipy.special import gammaln

    t = np.asarray(t, dtype=float)
    if not delay > 0:
        raise ValueError('delay must be positive')
    z = np.zeros_like(t)
    for n in range(1, int(np.floor(t.max() / delay)) + 1):
        x = np.clip(loop_gain * (t - n * delay), 0.0, None)
        with np.errstate(divide='ignore'):
            term = np.where(x > 0, np.exp(n * np.log(np.where(x > 0, x, 1.0)) - gammaln(n + 1)), 0.0)
        z += (-1) ** (n + 1) * term
    return z


@dataclass
class DelayFit:
    delay: float
    gain: float
    delay_std: float
    gain_std: float
    delay_ci95: tuple
    gain_ci95: tuple
    rmse: float
    fit_percent: float
    n_samples: int
    kp: float
    fit_gain: bool
    success: bool
    message: str


def fit_delay(
    t,
    setpoint,
    altitude,
    kp: float,
    fit_gain: bool = True,
    saturation: float | None = 1.0,
    delay0: float = 0.3,
    gain0: float = 1.0,
    step: float = 0.002,
) -> DelayFit:
    """Least-squares (T_d[, K_g]) of the loop (3.106) to the recorded altitude."""
    t = np.asarray(t, float)
    y = np.asarray(altitude, float)
    r = np.asarray(setpoint, float)
    ok = np.isfinite(t) & np.isfinite(y) & np.isfinite(r)
    t, y, r = t[ok], y[ok], r[ok]
    if len(t) < 10:
        raise ValueError('need at least 10 finite samples to fit a delay')
    z0 = float(y[0])

    # parameters: delay, [gain,] initial altitude (a noisy first sample must not bias the delay)
    def residual(p):
        d = p[0]
        g = p[1] if fit_gain else gain0
        return simulate_p_loop(t, r, kp, d, g, saturation, p[-1], step) - y

    x0 = ([delay0, gain0] if fit_gain else [delay0]) + [z0]
    span = max(float(np.ptp(y)), 1.0)
    lb = ([0.0, 1e-3] if fit_gain else [0.0]) + [z0 - span]
    ub = ([5.0, 20.0] if fit_gain else [5.0]) + [z0 + span]
    # coarse scan of the delay first: the cost is not convex far from the optimum
    scan = np.linspace(0.0, 1.5, 31)
    costs = [np.sum(residual([d] + x0[1:]) ** 2) for d in scan]
    x0[0] = float(scan[int(np.argmin(costs))])
    sol = least_squares(residual, x0, bounds=(lb, ub), diff_step=1e-3, x_scale='jac')
    res = sol.fun
    N, p = len(res), len(sol.x)
    s2 = float(res @ res) / max(N - p, 1)
    J = sol.jac
    try:
        cov = s2 * np.linalg.inv(J.T @ J)
        std = np.sqrt(np.maximum(np.diag(cov), 0.0))
    except np.linalg.LinAlgError:
        std = np.full(p, np.nan)
    tq = stats.t.ppf(0.975, max(N - p, 1))
    d, sd = float(sol.x[0]), float(std[0])
    g = float(sol.x[1]) if fit_gain else gain0
    sg = float(std[1]) if fit_gain else 0.0
    fit = 100.0 * (1.0 - np.linalg.norm(res) / max(float(np.linalg.norm(y - y.mean())), 1e-12))
    return DelayFit(
        delay=d,
        gain=g,
        delay_std=sd,
        gain_std=sg,
        delay_ci95=(d - tq * sd, d + tq * sd),
        gain_ci95=(g - tq * sg, g + tq * sg),
        rmse=float(np.sqrt(np.mean(res**2))),
        fit_percent=float(fit),
        n_samples=N,
        kp=kp,
        fit_gain=fit_gain,
        success=bool(sol.success),
        message=str(sol.message),
    )


def step_segment(t, setpoint, altitude, min_step: float = 0.05):
    """The longest constant-setpoint segment after a setpoint step: (t, r, z) re-based to the step."""
    t, r, z = (np.asarray(a, float) for a in (t, setpoint, altitude))
    jumps = np.nonzero(np.abs(np.diff(r)) >= min_step)[0] + 1
    if len(jumps) == 0:
        return t, r, z
    edges = list(jumps) + [len(r)]
    lengths = [int(edges[i + 1] - edges[i]) for i in range(len(jumps))]
    i = int(np.argmax(lengths))
    a, b = edges[i], edges[i + 1]
    a0 = max(a - 1, 0)
    rr = r[a0:b].copy()  # starts with the old setpoint; the step is held from t[a]
    return t[a0:b] - t[a0], rr, z[a0:b]


def _overshoot_and_peak(kp, delay, gain, saturation, duration, step):
    """M_o [%] and t_p [s] of the unit step of (3.106); t_p refined by a parabola through the
    three samples around the peak (so it is a smooth function of the parameters)."""
    t = np.arange(0.0, duration + 1e-12, step)
    z = simulate_p_loop(t, np.ones_like(t), kp, delay, gain, saturation, 0.0, step)
    k = int(np.argmax(z))
    if k == 0 or k == len(z) - 1 or z[k] <= 1.0:
        return 0.0, float(t[k])
    y0, y1, y2 = z[k - 1], z[k], z[k + 1]
    den = y0 - 2 * y1 + y2
    off = 0.5 * (y0 - y2) / den if den != 0 else 0.0
    peak = y1 - 0.25 * (y0 - y2) * off
    return float(100.0 * (peak - 1.0)), float(t[k] + off * step)


@dataclass
class TransientMatch:
    kp: float
    overshoot_percent: float
    peak_time: float
    delay_from_overshoot: float  # §7.3.1: gain fixed, T_d matching M_o alone
    peak_time_at_that_delay: float
    joint_delay: float | None  # T_d and loop gain matching M_o and t_p together
    joint_gain: float | None
    joint_overshoot: float | None
    joint_peak_time: float | None
    joint_success: bool


def match_transient(
    overshoot_percent: float,
    peak_time: float,
    kp: float = 1.31,
    gain: float = 1.0,
    saturation: float | None = 1.0,
    step: float = 0.002,
    duration: float = 10.0,
) -> TransientMatch:
    """The experimental method of §3.2.4.2 / §7.3.1 by simulation of (3.106): the delay whose
    simulated overshoot equals the measured one (Table 7.9), and the (T_d, K_g) pair that matches
    both M_o and t_p (a simulation check of the joint Lambert estimate)."""
    from scipy.optimize import brentq

    if not (0 < overshoot_percent < 100 and peak_time > 0):
        raise ValueError('need 0 < overshoot < 100 % and a positive peak time')

    def mo(d, g=gain):
        return _overshoot_and_peak(kp, d, g, saturation, duration, step)[0]

    lo, hi = 0.05, 2.0
    grid = np.linspace(lo, hi, 40)
    vals = np.array([mo(d) - overshoot_percent for d in grid])
    idx = np.nonzero((vals[:-1] < 0) & (vals[1:] >= 0))[0]
    if len(idx) == 0:
        raise ValueError('no delay in [0.05, 2] s gives this overshoot with the given gain')
    i = idx[0]
    d_mo = float(brentq(lambda d: mo(d) - overshoot_percent, grid[i], grid[i + 1], xtol=1e-6))
    tp_at = _overshoot_and_peak(kp, d_mo, gain, saturation, duration, step)[1]

    def res(p):
        m, tp = _overshoot_and_peak(kp, p[0], p[1], saturation, duration, step)
        return [(m - overshoot_percent) / max(overshoot_percent, 1e-3), (tp - peak_time) / peak_time]

    sol = least_squares(res, [d_mo, gain], bounds=([0.0, 0.05], [3.0, 10.0]), diff_step=1e-3)
    m, tp = _overshoot_and_peak(kp, sol.x[0], sol.x[1], saturation, duration, step)
    ok = bool(abs(m - overshoot_percent) < 0.01 * overshoot_percent and abs(tp - peak_time) < 0.01 * peak_time)
    return TransientMatch(
        kp=kp,
        overshoot_percent=overshoot_percent,
        peak_time=peak_time,
        delay_from_overshoot=d_mo,
        peak_time_at_that_delay=tp_at,
        joint_delay=float(sol.x[0]) if ok else None,
        joint_gain=float(sol.x[1]) if ok else None,
        joint_overshoot=m,
        joint_peak_time=tp,
        joint_success=ok,
    )
