"""System identification of the altitude channel (§3.2.6): vertical-speed command → altitude.

(a) ``fit_arx``: second-order ARX  y_k + a1 y_{k-1} + a2 y_{k-2} = b1 u_{k-1} + b2 u_{k-2} + e_k,
    numpy least squares, converted to a continuous transfer function like (3.112) by inverting
    the zero-order hold (matrix logarithm). Quality figures as MATLAB reports them:
    fit % = 100 (1 - ‖y - ŷ‖/‖y - ȳ‖) (one-step prediction and free simulation), MSE = mean e²,
    FPE = MSE (1 + d/N)/(1 - d/N) with d parameters.
(b) ``fit_reduced``: K_g/(τ s² + s) (3.116) per record by output-error least squares on the exact
    ZOH discretisation, started from a structured linear fit.
(c) ``summarize_flights``: mean, sample standard deviation and the Student-t 95 % interval
    m ± t_{N-1,0.975} s/√N of (2.23), (3.117)–(3.118).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import control
import numpy as np
import scipy.linalg
from scipy import signal, stats
from scipy.optimize import least_squares


def _check(u, y):
    u = np.asarray(u, float).ravel()
    y = np.asarray(y, float).ravel()
    if u.shape != y.shape or len(u) < 10:
        raise ValueError('u and y must have the same length (at least 10 samples)')
    if not (np.all(np.isfinite(u)) and np.all(np.isfinite(y))):
        raise ValueError('u and y must be finite (resample or drop invalid samples first)')
    return u, y


def _fit_percent(y, yhat):
    return float(100.0 * (1.0 - np.linalg.norm(y - yhat) / max(float(np.linalg.norm(y - y.mean())), 1e-15)))


@dataclass
class ArxModel:
    a: tuple  # (a1, a2)
    b: tuple  # (b1, b2)
    dt: float
    continuous_num: list  # like (3.112): (b1' s + b0') / (s² + a1' s + a0')
    continuous_den: list
    continuous_poles: list
    fit_percent: float  # one-step prediction (MATLAB's default focus for ARX)
    simulation_fit_percent: float
    mse: float
    fpe: float
    n_samples: int

    def discrete_tf(self) -> control.TransferFunction:
        return control.tf([0.0, self.b[0], self.b[1]], [1.0, self.a[0], self.a[1]], self.dt)


def fit_arx(u, y, dt: float) -> ArxModel:
    """Second-order ARX [na nb nk] = [2 2 1] by least squares."""
    u, y = _check(u, y)
    Phi = np.column_stack([-y[1:-1], -y[:-2], u[1:-1], u[:-2]])
    target = y[2:]
    theta, *_ = np.linalg.lstsq(Phi, target, rcond=None)
    a1, a2, b1, b2 = (float(v) for v in theta)
    e = target - Phi @ theta
    N, d = len(e), 4
    mse = float(np.mean(e**2))
    fpe = mse * (1 + d / N) / (1 - d / N)
    yhat = np.concatenate([y[:2], Phi @ theta])
    # free simulation from the first two measured samples
    zi = signal.lfiltic([0.0, b1, b2], [1.0, a1, a2], y[1::-1], u[1::-1])
    ysim = np.concatenate([y[:2], signal.lfilter([0.0, b1, b2], [1.0, a1, a2], u[2:], zi=zi)[0]])
    num, den, poles = _d2c(a1, a2, b1, b2, dt)
    return ArxModel(
        a=(a1, a2),
        b=(b1, b2),
        dt=dt,
        continuous_num=num,
        continuous_den=den,
        continuous_poles=poles,
        fit_percent=_fit_percent(y, yhat),
        simulation_fit_percent=_fit_percent(y, ysim),
        mse=mse,
        fpe=fpe,
        n_samples=N,
    )


def _d2c(a1, a2, b1, b2, dt):
    """Continuous equivalent under zero-order hold: logm of the augmented [[Ad, Bd], [0, 1]]."""
    Ad = np.array([[-a1, -a2], [1.0, 0.0]])
    Bd = np.array([[1.0], [0.0]])
    Cd = np.array([[b1, b2]])
    aug = np.block([[Ad, Bd], [np.zeros((1, 2)), np.eye(1)]])
    L = scipy.linalg.logm(aug) / dt
    if np.max(np.abs(L.imag)) > 1e-8:
        return None, None, None  # a discrete pole on the negative real axis: no ZOH equivalent
    L = L.real
    sysc = control.ss(L[:2, :2], L[:2, 2:], Cd, 0)
    tf = control.tf(sysc)
    num = np.atleast_1d(np.squeeze(tf.num[0][0]))
    den = np.atleast_1d(np.squeeze(tf.den[0][0]))
    num, den = num / den[0], den / den[0]
    return [float(v) for v in num], [float(v) for v in den], [complex(p) for p in np.roots(den)]


@dataclass
class ReducedModel:
    Kg: float
    tau: float
    fit_percent: float  # free simulation
    mse: float
    fpe: float
    n_samples: int
    success: bool


def _reduced_coeffs(Kg, tau, dt):
    a = np.exp(-dt / tau)
    b1 = Kg * (dt - tau * (1 - a))
    b2 = Kg * (tau * (1 - a) - a * dt)
    return [0.0, b1, b2], np.convolve([1.0, -1.0], [1.0, -a])


def simulate_reduced(u, Kg, tau, dt, y0=0.0, input_delay_samples: int = 0, v0=0.0):
    """Exact ZOH response of K_g/(τ s² + s) to the held input samples u, from altitude y0 and
    vertical speed v0 (the free response of the lag is y0 + v0 τ (1 − e^{−t/τ}))."""
    u = np.asarray(u, float)
    if input_delay_samples:
        u = np.concatenate([np.zeros(input_delay_samples), u[:-input_delay_samples]])
    b, a = _reduced_coeffs(Kg, tau, dt)
    free = v0 * tau * (1.0 - np.exp(-dt * np.arange(len(u)) / tau)) if v0 else 0.0
    return y0 + free + signal.lfilter(b, a, u)


def fit_reduced(u, y, dt: float, input_delay_samples: int = 0) -> ReducedModel:
    """K_g/(τ s² + s) (3.116) by output-error least squares.

    A record cut from a flight does not start at rest: the initial altitude and vertical speed
    are estimated with K_g and τ (as MATLAB's output-error estimators do with initial states);
    FPE counts all four estimated parameters."""
    u, y = _check(u, y)
    y0 = float(y[0])
    ud = u if not input_delay_samples else np.concatenate([np.zeros(input_delay_samples), u[:-input_delay_samples]])
    # structured linear start: Δy_k = a Δy_{k-1} + b1 u_{k-1} + b2 u_{k-2}
    dy = np.diff(y)
    Phi = np.column_stack([dy[1:-1], ud[2:-1], ud[1:-2]])
    th, *_ = np.linalg.lstsq(Phi, dy[2:], rcond=None)
    a = float(np.clip(th[0], 1e-3, 0.999))
    tau0 = -dt / np.log(a)
    kg0 = max(float((th[1] + th[2]) / (1 - a)), 1e-3)

    def res(p):
        return simulate_reduced(ud, p[0], p[1], dt, p[2], v0=p[3]) - y

    v0 = float((y[1] - y[0]) / dt)
    sol = least_squares(
        res,
        [kg0, max(tau0, dt / 10), y0, v0],
        bounds=([1e-6, 1e-4, -np.inf, -np.inf], [1e3, 1e2, np.inf, np.inf]),
        x_scale='jac',
    )
    e = sol.fun
    N, d = len(e), 4
    mse = float(np.mean(e**2))
    return ReducedModel(
        Kg=float(sol.x[0]),
        tau=float(sol.x[1]),
        fit_percent=_fit_percent(y, y + e),
        mse=mse,
        fpe=mse * (1 + d / N) / (1 - d / N),
        n_samples=N,
        success=bool(sol.success),
    )


def t_interval(values, confidence: float = 0.95) -> dict:
    """Mean, sample standard deviation and Student-t interval m ± t_{ν,P} s/√N (2.23)."""
    v = np.asarray(values, float)
    if len(v) < 2:
        raise ValueError('need at least two flights for a sample standard deviation')
    N = len(v)
    m, s = float(v.mean()), float(v.std(ddof=1))
    t = float(stats.t.ppf(0.5 + confidence / 2, N - 1))
    half = t * s / np.sqrt(N)
    return {
        'mean': m,
        'std': s,
        'n': N,
        'dof': N - 1,
        't': t,
        'half_width': float(half),
        'interval': (m - half, m + half),
        'confidence': confidence,
    }


def summarize_flights(models: list[ReducedModel], confidence: float = 0.95) -> dict:
    kg = [m.Kg for m in models]
    tau = [m.tau for m in models]
    out: dict[str, Any] = {
        'Kg': t_interval(kg, confidence),
        'tau': t_interval(tau, confidence),
        'mean_fit_percent': float(np.mean([m.fit_percent for m in models])),
        'mean_fpe': float(np.mean([m.fpe for m in models])),
        'mean_mse': float(np.mean([m.mse for m in models])),
    }
    kgn, taun = out['Kg']['mean'], out['tau']['mean']
    # the nominal model in the state-space form printed under (3.119)
    out['nominal_state_space'] = {
        'A': [[-1 / taun, 0.0], [1.0, 0.0]],
        'B': [[1.0], [0.0]],
        'C': [[0.0, kgn / taun]],
        'D': [[0.0]],
    }
    return out


def resample(t_u, u, t_y, y, dt: float):
    """Uniform grid at ``dt`` over the common span for the zero-order-hold models.

    The commands are held from their own (irregular) times. Sampling that signal at the grid
    points would delay every switch by dt/2 on average, which an identification reads as less
    lag (a τ too small by about dt/2); instead each u_k is the mean of the held command over
    [t_k, t_k + dt), the piecewise-constant input with the same effect over the interval. y is
    linearly interpolated at the grid points.
    """
    t_u, u, t_y, y = (np.asarray(a, float) for a in (t_u, u, t_y, y))
    if len(t_u) < 2 or len(t_y) < 2:
        raise ValueError('need at least two samples of each signal')
    t0, t1 = max(t_u[0], t_y[0]), min(t_u[-1], t_y[-1])
    if t1 - t0 < 10 * dt:
        raise ValueError('command and altitude overlap for less than 10 samples')
    grid = t0 + dt * np.arange(int(np.floor((t1 - t0) / dt)))
    # running integral of the held command, evaluated at the interval ends
    area = np.concatenate([[0.0], np.cumsum(u[:-1] * np.diff(t_u))])

    def integral(t):
        i = np.clip(np.searchsorted(t_u, t, side='right') - 1, 0, len(u) - 1)
        return area[i] + u[i] * (t - t_u[i])

    u_mean = (integral(grid + dt) - integral(grid)) / dt
    ok = np.isfinite(y)
    return grid - t0, u_mean, np.interp(grid, t_y[ok], y[ok])


#: Below this fit [%] a model explains too little of the record to be read; the tool says why.
POOR_FIT_PERCENT = 50.0


def record_diagnostics(
    u, y, dt: float = 0.065, ground: float = 0.05, active: float = 0.01, steady_speed: float = 0.02
) -> dict:
    """What a record offers an identification (u, y on the uniform grid of :func:`resample`).

    Returns the fraction of samples with a command (|u| > ``active`` m/s), the fraction on the
    ground (altitude < ``ground`` m, where (3.116) does not hold), the command's standard deviation,
    the altitude's range, and the hover offset: the largest median command over the samples of a
    quarter of the record in which the altitude holds (|ẏ| < ``steady_speed``), with the time that
    quarter starts. (3.116) integrates every non-zero command, so an altitude held with a non-zero
    command is an input disturbance (a payload, a trim) the model cannot follow."""
    u, y = np.asarray(u, float), np.asarray(y, float)
    out = {
        'active_fraction': float(np.mean(np.abs(u) > active)),
        'ground_fraction': float(np.mean(y < ground)),
        'command_std': float(np.std(u)),
        'altitude_range': float(np.ptp(y)) if y.size else 0.0,
        'hover_offset': 0.0,
        'hover_offset_from': math.nan,
    }
    if y.size >= 8:
        steady = np.abs(np.gradient(y, dt)) < steady_speed
        for part in np.array_split(np.arange(y.size), 4):
            held = part[steady[part]]
            if held.size >= 5 and abs(float(np.median(u[held]))) > abs(out['hover_offset']):
                out['hover_offset'], out['hover_offset_from'] = float(np.median(u[held])), float(part[0] * dt)
    return out


def discrete_poles(a: tuple) -> list[complex]:
    """Roots of z² + a1 z + a2 of an ARX model."""
    return [complex(p) for p in np.roots([1.0, a[0], a[1]])]


def describe_flight(
    bag: str, arx: dict, reduced: dict, samples: int, dt: float, diagnostics: dict | None = None
) -> list[str]:
    """Text lines for one identified record: both models, and, where a number cannot be read,
    why (no continuous equivalent of the ARX model; a poor fit and what in the record causes it)."""
    if arx['continuous_num'] is None:
        poles = ', '.join(
            f'{p.real:+.3f}{p.imag:+.3f}j' if abs(p.imag) > 1e-12 else f'{p.real:+.3f}'
            for p in discrete_poles(arx['a'])
        )
        arx_text = (
            f'ARX (3.112): no continuous-time equivalent (discrete poles {poles}: a pole on the negative '
            f'real axis has no zero-order-hold equivalent)'
        )
    else:
        num = ', '.join(f'{v:.4g}' for v in arx['continuous_num'])
        den = ', '.join(f'{v:.4g}' for v in arx['continuous_den'])
        arx_text = f'ARX (3.112): num [{num}] den [{den}]'
    lines = [
        f"{bag}: {arx_text}, one-step fit {arx['fit_percent']:.2f} %, simulation fit "
        f"{arx['simulation_fit_percent']:.2f} %, FPE {arx['fpe']:.4g}, MSE {arx['mse']:.4g}; "
        f"reduced (3.116) Kg {reduced['Kg']:.4f} tau {reduced['tau']:.4f} fit {reduced['fit_percent']:.2f} % "
        f"({samples} samples at {dt:g} s)"
    ]
    poor = [
        name
        for name, fit in (('ARX simulation', arx['simulation_fit_percent']), ('reduced model', reduced['fit_percent']))
        if not fit >= POOR_FIT_PERCENT
    ]
    if poor:
        why = []
        d = diagnostics or {}
        if d.get('active_fraction', 1.0) < 0.5:
            why.append(f"a command in only {100 * d['active_fraction']:.0f} % of the samples (too little excitation)")
        if d.get('ground_fraction', 0.0) > 0.05:
            why.append(
                f"{100 * d['ground_fraction']:.0f} % of the samples on the ground, "
                f"where the model does not hold (cut the record to the flight)"
            )
        if abs(d.get('hover_offset', 0.0)) > 0.05:
            why.append(
                f"the altitude holds with a command of {d['hover_offset']:+.2f} m/s from t ≈ "
                f"{d['hover_offset_from']:.0f} s: an input disturbance (a payload, a trim) that (3.116) "
                f"has no term for; identify on the record before it"
            )
        if d.get('altitude_range', 1.0) < 0.1:
            why.append(f"an altitude range of only {d['altitude_range']:.3f} m")
        if not why:
            why.append(
                'the record does not follow a second-order model from the vertical-speed command '
                '(closed-loop flight, saturation or a delay: try --input-delay-samples)'
            )
        lines.append(f"{bag}: poor fit (< {POOR_FIT_PERCENT:g} %) of the {' and the '.join(poor)}: " + '; '.join(why))
    return lines
