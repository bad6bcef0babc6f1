"""Online loop-delay estimation: the step-response fit of (3.106) running on a live sample stream.

The observed loop is the delayed, saturated P loop of Figure 5.19 / (3.106),
u(t) = sat(K_P (r(t) - z(t))), z'(t) = K_g u(t - T_d). :class:`OnlineDelayEstimator` consumes
setpoint, altitude and (optionally) vertical-speed-command samples as they arrive, detects
setpoint steps of at least ``min_step``, collects the response to each step for
``window_length`` seconds and fits (T_d, K_g) to every window with
:func:`altitude_control.analysis.delay_fit.fit_delay` (the off-line fit of §3.2.4.2 / §5.3,
reused unchanged). The per-window estimates of the last ``max_windows`` accepted windows are
combined into the running estimate by :func:`combine_estimates` (inverse-variance weighted mean,
its standard error scaled by the Birge ratio when the windows scatter more than their own
intervals say, a Student-t 95 % interval).

What the delay means: the continuous model has no sampler, so for a loop sampled at T_s the
fitted T_d is the transport delay plus the loop's inherent sample delay (the age of the altitude
sample the controller uses, and the zero-order hold, which the fit splits between delay and
gain). :func:`fit_window` is pure (no estimator state), so a node can run it off its executor
thread and hand the result back with :meth:`OnlineDelayEstimator.incorporate`.

Bad input is dropped and counted, never raised: non-finite values (NaN, the ±inf of REP 117
ranges) and samples whose time goes backwards (:attr:`OnlineDelayEstimator.dropped`). Steps that
cannot be fitted are counted by reason (:attr:`OnlineDelayEstimator.rejected`): ``unsettled`` (the
loop had not settled at the old setpoint when the step came), ``interrupted`` (the next step came
before ``min_window_length``), ``gap`` (missing altitude samples), ``fit_failed``, ``poor_fit``
(fit below ``min_fit_percent``).
"""

from __future__ import annotations

import math
from collections import Counter, deque
from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING, Any

import numpy as np
from robot_common.keywords import keywords_from

if TYPE_CHECKING:
    from altitude_control.analysis.delay_fit import DelayFit
# scipy (stats, the fit) is imported where used, so that delay_estimator --help answers at once.

#: Smallest per-window delay standard error used when combining [s]: a noise-free window fits
#: exactly and its Jacobian-based standard error is 0 (or NaN at a bound).
DELAY_STD_FLOOR = 1e-3
GAIN_STD_FLOOR = 1e-3
REJECTION_REASONS = ('unsettled', 'interrupted', 'gap', 'fit_failed', 'poor_fit')
SAMPLE_KINDS = ('setpoint', 'altitude', 'command')


@dataclass(frozen=True)
class EstimatorConfig:
    """Settings of the observed loop and of the estimator (the node's parameters)."""

    kp: float = 1.31  # K_P of the observed P loop [1/s] (§3.2.6)
    sample_time: float = 0.065  # T_s of the observed loop [s] (AR.Drone 2.0)
    saturation: float | None = 1.0  # |u| limit [m/s] of the loop (§3.2.3.5.4); None: no limit
    window_length: float = 4.0  # response collected after a step [s]
    min_step: float = 0.1  # a setpoint change of at least this is a step [m]
    min_window_length: float = 2.0  # a window cut short by the next step must be this long [s]
    settle_tolerance: float = 0.1  # |z - r_old| over the last settle_time before a step [m]
    settle_time: float = 0.5  # [s]
    max_windows: int = 10  # the running estimate combines the last N accepted windows
    min_fit_percent: float = 90.0  # NRMSE fit [%] a window needs to be accepted
    fit_gain: bool = True  # fit K_g too (else K_g = gain0)
    gain0: float = 1.0  # plant gain K_g (initial guess, or fixed if not fitted)
    delay0: float = 0.3  # initial guess of T_d [s]
    max_gap_samples: float = 5.0  # a window with an altitude gap > this many T_s is rejected
    use_observed_kp: bool = False  # fit with K_P regressed from the commands (if any) instead of kp
    fit_step: float = 0.005  # integration step of the fitted model [s]

    def __post_init__(self):
        positive = (
            'kp',
            'sample_time',
            'window_length',
            'min_step',
            'min_window_length',
            'settle_tolerance',
            'gain0',
            'max_gap_samples',
            'fit_step',
        )
        for name in positive:
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f'{name} must be a positive number, got {v!r}')
        if self.saturation is not None and not (math.isfinite(self.saturation) and self.saturation > 0):
            raise ValueError(f'saturation must be positive or None, got {self.saturation!r}')
        if not (math.isfinite(self.settle_time) and self.settle_time >= 0):
            raise ValueError(f'settle_time must be >= 0, got {self.settle_time!r}')
        if not (math.isfinite(self.delay0) and 0 <= self.delay0 <= 5.0):
            raise ValueError(f'delay0 must be in [0, 5] s, got {self.delay0!r}')
        if not (isinstance(self.max_windows, int) and self.max_windows >= 1):
            raise ValueError(f'max_windows must be an integer >= 1, got {self.max_windows!r}')
        if not (0.0 <= self.min_fit_percent <= 100.0):
            raise ValueError(f'min_fit_percent must be in [0, 100], got {self.min_fit_percent!r}')
        if self.min_window_length > self.window_length:
            raise ValueError('min_window_length must not exceed window_length')
        if self.fit_step > self.sample_time:
            raise ValueError('fit_step must not exceed sample_time')

    @classmethod
    def from_mapping(cls, values: dict) -> 'EstimatorConfig':
        """Build from a dict that may hold other keys too (e.g. all node parameters)."""
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in values.items() if k in names})


#: The node's parameters for the EstimatorConfig fields: name → (default, description, low, high).
PARAMETERS = {
    'kp': (1.31, 'K_P of the observed P loop [1/s] (§3.2.6)', 0.01, 100.0),
    'sample_time': (0.065, 'sample time T_s of the observed loop [s]', 0.001, 1.0),
    'saturation': (1.0, 'vertical-speed saturation of the observed loop [m/s]; 0 = none', 0.0, 10.0),
    'window_length': (4.0, 'step response collected after each setpoint step [s]', 0.5, 60.0),
    'min_step': (0.1, 'a setpoint change of at least this is a step [m]', 0.001, 10.0),
    'min_window_length': (2.0, 'a window cut short by the next step must be this long [s]', 0.1, 60.0),
    'settle_tolerance': (0.1, 'the altitude must be this close to the old setpoint at a step [m]', 0.001, 10.0),
    'settle_time': (0.5, 'the settling is checked over this long before the step [s]', 0.0, 10.0),
    'max_windows': (10, 'the estimate combines the last N accepted windows', 1, 1000),
    'min_fit_percent': (90.0, 'NRMSE fit [%] a window needs to be accepted', 0.0, 100.0),
    'fit_gain': (True, 'fit the plant gain K_g too (else it is gain0)', None, None),
    'gain0': (1.0, 'plant gain K_g: initial guess, or the fixed value with fit_gain false', 0.001, 20.0),
    'delay0': (0.3, 'initial guess of the delay [s]', 0.0, 5.0),
    'max_gap_samples': (5.0, 'a window with an altitude gap of more samples than this is rejected', 1.0, 1000.0),
    'use_observed_kp': (False, 'fit with the K_P observed in cmd_vel (median u/(r - z)) instead of kp', None, None),
    'fit_step': (0.005, 'integration step of the fitted model [s]', 0.0005, 0.05),
}


def config_from_parameters(values: dict) -> EstimatorConfig:
    """EstimatorConfig from parameter values (saturation 0 = none; other keys ignored)."""
    values = dict(values)
    if 'saturation' in values:
        values['saturation'] = values['saturation'] if values['saturation'] > 0.0 else None
    return EstimatorConfig.from_mapping(values)


@dataclass
class StepWindow:
    """The response to one setpoint step, time re-based to the step (t[0] = 0 holds the last
    altitude before the step, measured while the loop was settled)."""

    index: int
    step_time: float
    setpoint_before: float
    setpoint_after: float
    t: np.ndarray
    setpoint: np.ndarray
    altitude: np.ndarray
    command_t: np.ndarray
    command: np.ndarray
    interrupted: bool = False

    @property
    def step_size(self) -> float:
        return self.setpoint_after - self.setpoint_before

    @property
    def duration(self) -> float:
        return float(self.t[-1]) if len(self.t) else 0.0


@dataclass
class WindowResult:
    """The fit of one window; ``accepted`` windows enter the running estimate."""

    index: int
    step_time: float
    step_size: float
    accepted: bool
    reason: str  # 'ok' or one of REJECTION_REASONS
    fit: DelayFit | None = None
    observed_kp: float | None = None
    kp_used: float | None = None
    n_samples: int = 0


@dataclass
class DelayEstimate:
    """The running estimate over the accepted windows."""

    delay: float
    delay_std: float
    delay_ci95: tuple
    gain: float
    gain_std: float
    gain_ci95: tuple
    windows_used: int
    birge_ratio: float
    window_delays: tuple
    observed_kp: float | None = None

    def as_dict(self) -> dict:
        return {
            'delay': self.delay,
            'delay_std': self.delay_std,
            'delay_ci95': list(self.delay_ci95),
            'gain': self.gain,
            'gain_std': self.gain_std,
            'gain_ci95': list(self.gain_ci95),
            'windows_used': self.windows_used,
            'birge_ratio': self.birge_ratio,
            'window_delays': list(self.window_delays),
            'observed_kp': self.observed_kp,
        }


def _combine_windows(values, stds, floor: float):
    """:func:`combine_estimates` of the windows' values, each standard deviation raised to ``floor``.

    A non-finite standard deviation counts as ``floor``. Returns what combine_estimates returns.
    """
    return combine_estimates(values, [max(s, floor) if math.isfinite(s) else floor for s in stds])


def combine_estimates(values, stds, level: float = 0.95):
    """Inverse-variance weighted mean of independent estimates with a confidence interval.

    Returns (mean, standard error, (low, high), Birge ratio R). The internal standard error
    1/sqrt(Σw) is scaled by R = sqrt(χ²/(n-1)) when R > 1 (the estimates scatter more than their
    own errors explain, e.g. model mismatch), and the interval uses Student's t with n-1 degrees
    of freedom (normal quantile for a single estimate, whose own interval then carries over).
    """
    x = np.asarray(values, float)
    s = np.asarray(stds, float)
    if x.ndim != 1 or x.shape != s.shape or len(x) == 0:
        raise ValueError('need equal-length, non-empty value and std arrays')
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(s)) and np.all(s > 0)):
        raise ValueError('values must be finite and stds finite and positive')
    from scipy import stats

    w = 1.0 / s**2
    mean = float(np.sum(w * x) / np.sum(w))
    se = float(1.0 / np.sqrt(np.sum(w)))
    n = len(x)
    if n > 1:
        birge = float(np.sqrt(np.sum(w * (x - mean) ** 2) / (n - 1)))
        se *= max(1.0, birge)
        q = float(stats.t.ppf(0.5 + level / 2, n - 1))
    else:
        birge = 1.0
        q = float(stats.norm.ppf(0.5 + level / 2))
    return mean, se, (mean - q * se, mean + q * se), birge


def observed_gain(window: StepWindow, saturation: float | None, min_error: float = 0.02) -> float | None:
    """K_P of the observed controller: the median of u_k / (r - z) over the unsaturated commands,
    with the error of an altitude sample near each command; None if fewer than five usable
    commands. Commands and altitudes come from unsynchronised streams, so the sample the
    controller used may be the latest one at the command's time or a neighbour: the lag (-1 … 2
    samples) at which the ratios scatter least is taken. The median ignores the odd command
    computed before the controller saw the new setpoint."""
    if len(window.command_t) == 0 or len(window.t) == 0:
        return None
    latest = np.searchsorted(window.t, window.command_t, side='right') - 1
    lim = np.inf if saturation is None else 0.95 * saturation
    best = None
    for lag in (0, 1, -1, 2):
        idx = latest - lag
        ok = (idx >= 0) & (idx < len(window.t))
        idx = np.clip(idx, 0, len(window.t) - 1)
        err = window.setpoint[idx] - window.altitude[idx]
        ok &= (np.abs(window.command) < lim) & (np.abs(err) >= min_error) & (window.command != 0.0)
        if np.count_nonzero(ok) < 5:
            continue
        ratio = window.command[ok] / err[ok]
        kp = float(np.median(ratio))
        spread = float(np.median(np.abs(ratio - kp)))
        if best is None or spread < best[0] - 1e-12:
            best = (spread, kp)
    return None if best is None else best[1]


def fit_window(window: StepWindow, config: EstimatorConfig) -> WindowResult:
    """Fit (3.106) to one window (pure: safe to run in a worker thread)."""
    from altitude_control.analysis.delay_fit import DelayFit, fit_delay

    base: dict[str, Any] = dict(
        index=window.index, step_time=window.step_time, step_size=window.step_size, n_samples=len(window.t)
    )
    if window.interrupted and window.duration < config.min_window_length:
        return WindowResult(accepted=False, reason='interrupted', **base)
    if len(window.t) < 10 or np.max(np.diff(window.t), initial=0.0) > config.max_gap_samples * config.sample_time:
        return WindowResult(accepted=False, reason='gap', **base)
    kp_obs = observed_gain(window, config.saturation)
    kp = kp_obs if (config.use_observed_kp and kp_obs is not None and kp_obs > 0) else config.kp
    try:
        fit = fit_delay(
            window.t,
            window.setpoint,
            window.altitude,
            kp=kp,
            step=config.fit_step,
            **keywords_from(config, 'fit_gain', 'saturation', 'delay0', 'gain0'),
        )
    except (ValueError, np.linalg.LinAlgError, FloatingPointError) as exc:
        return WindowResult(
            accepted=False,
            reason='fit_failed',
            observed_kp=kp_obs,
            kp_used=kp,
            **base,
            fit=DelayFit(
                math.nan,
                math.nan,
                math.nan,
                math.nan,
                (math.nan,) * 2,
                (math.nan,) * 2,
                math.nan,
                math.nan,
                len(window.t),
                kp,
                config.fit_gain,
                False,
                str(exc),
            ),
        )
    ok = fit.success and math.isfinite(fit.delay) and math.isfinite(fit.gain)
    if not ok:
        reason = 'fit_failed'
    elif fit.fit_percent < config.min_fit_percent:
        reason = 'poor_fit'
    else:
        reason = 'ok'
    return WindowResult(accepted=reason == 'ok', reason=reason, fit=fit, observed_kp=kp_obs, kp_used=kp, **base)


@dataclass
class _OpenWindow:
    """A :class:`StepWindow` being filled, time re-based to the step: rows of (t, setpoint,
    altitude) and of (t, command), each appended whole so that the columns stay aligned."""

    index: int
    step_time: float
    before: float
    after: float
    rows: list[tuple[float, float, float]] = field(default_factory=list)
    commands: list[tuple[float, float]] = field(default_factory=list)

    def close(self, interrupted: bool) -> StepWindow:
        t, setpoint, altitude = np.array(self.rows, dtype=float).reshape(-1, 3).T
        command_t, command = np.array(self.commands, dtype=float).reshape(-1, 2).T
        return StepWindow(
            index=self.index,
            step_time=self.step_time,
            setpoint_before=self.before,
            setpoint_after=self.after,
            t=t.copy(),
            setpoint=setpoint.copy(),
            altitude=altitude.copy(),
            command_t=command_t.copy(),
            command=command.copy(),
            interrupted=interrupted,
        )


class OnlineDelayEstimator:
    """Step detection, windowing and the running combination of per-window fits.

    Feed samples with :meth:`add_setpoint`, :meth:`add_altitude`, :meth:`add_command` (each
    returns the windows it completed), fit them with :func:`fit_window` (or let :meth:`update`
    do all of it synchronously) and :meth:`incorporate` the results. Times are seconds on one
    clock, non-decreasing per stream.
    """

    def __init__(self, config: EstimatorConfig | None = None):
        self.config = config or EstimatorConfig()
        self.dropped = Counter({k: 0 for k in SAMPLE_KINDS})
        self.received = Counter({k: 0 for k in SAMPLE_KINDS})  # valid samples taken
        self.rejected = Counter({k: 0 for k in REJECTION_REASONS})
        self.steps_detected = 0
        self.windows_fitted = 0
        self.results: deque[WindowResult] = deque(maxlen=self.config.max_windows)
        self.last_result: WindowResult | None = None
        self.estimate: DelayEstimate | None = None
        self.setpoint: float | None = None
        self._last_time = {k: -math.inf for k in SAMPLE_KINDS}
        self._recent: deque = deque()  # (t, z) over the last settle_time (+ one sample)
        self._open: _OpenWindow | None = None

    # ------------------------------------------------------------------ input
    def _valid(self, kind: str, t: float, value: float) -> bool:
        try:
            t, value = float(t), float(value)
        except (TypeError, ValueError):
            self.dropped[kind] += 1
            return False
        if not (math.isfinite(t) and math.isfinite(value)) or t < self._last_time[kind]:
            self.dropped[kind] += 1
            return False
        self._last_time[kind] = t
        self.received[kind] += 1
        return True

    def add_setpoint(self, t: float, r: float) -> list[StepWindow]:
        """A setpoint sample (repeats of the current value are fine); a change of at least
        ``min_step`` from the current setpoint is a step and opens a window."""
        if not self._valid('setpoint', t, r):
            return []
        t, r = float(t), float(r)
        old = self.setpoint
        self.setpoint = r
        if old is None or abs(r - old) < self.config.min_step:
            return []  # small changes are held in the window's setpoint column at the next sample
        self.steps_detected += 1
        done = []
        if self._open is not None:
            done.append(self._open.close(interrupted=True))
            self._open = None
        if not self._settled_at(old, t):
            self.rejected['unsettled'] += 1
            return done
        _, z_last = self._recent[-1]
        self._open = _OpenWindow(index=self.steps_detected, step_time=t, before=old, after=r)
        self._open.rows.append((0.0, r, z_last))
        return done

    def settling(self, setpoint: float, t: float) -> tuple[float, float]:
        """(max |z - setpoint| over the last settle_time before t, age of the latest altitude at t);
        (inf, inf) without altitude samples."""
        if not self._recent:
            return math.inf, math.inf
        recent = [z for tz, z in self._recent if tz >= t - self.config.settle_time] or [self._recent[-1][1]]
        return max(abs(z - setpoint) for z in recent), t - self._recent[-1][0]

    def _settled_at(self, old: float, t: float) -> bool:
        cfg = self.config
        error, age = self.settling(old, t)
        return error <= cfg.settle_tolerance and age <= cfg.max_gap_samples * cfg.sample_time

    def add_altitude(self, t: float, z: float) -> list[StepWindow]:
        """An altitude measurement (e.g. a sonar Range); returns the window it completes, if any."""
        if not self._valid('altitude', t, z):
            return []
        t, z = float(t), float(z)
        self._recent.append((t, z))
        while len(self._recent) > 1 and self._recent[1][0] < t - self.config.settle_time:
            self._recent.popleft()
        w = self._open
        if w is None or t < w.step_time:
            return []
        rel = t - w.step_time
        if rel <= w.rows[-1][0]:
            return []  # the same instant as the step row
        assert self.setpoint is not None  # a window opens only at a setpoint step
        w.rows.append((rel, self.setpoint, z))
        if rel >= self.config.window_length:
            self._open = None
            return [w.close(interrupted=False)]
        return []

    def add_command(self, t: float, u: float) -> None:
        """The loop's vertical-speed command (optional; gives the observed K_P)."""
        if not self._valid('command', t, u):
            return
        if self._open is not None and t >= self._open.step_time:
            self._open.commands.append((float(t) - self._open.step_time, float(u)))

    # ------------------------------------------------------------------ fitting
    def fit(self, window: StepWindow) -> WindowResult:
        return fit_window(window, self.config)

    def incorporate(self, result: WindowResult) -> DelayEstimate | None:
        """Count the result and, if accepted, update the running estimate (returned)."""
        self.windows_fitted += 1
        self.last_result = result
        if not result.accepted:
            self.rejected[result.reason] += 1
            return self.estimate
        self.results.append(result)
        self.estimate = self._combine()
        return self.estimate

    def update(
        self, t: float, setpoint: float | None, altitude: float | None, command: float | None = None
    ) -> list[WindowResult]:
        """Synchronous convenience: add one (t, r, z[, u]) sample, fit what it completed."""
        windows = []
        if setpoint is not None:
            windows += self.add_setpoint(t, setpoint)
        if command is not None:
            self.add_command(t, command)
        if altitude is not None:
            windows += self.add_altitude(t, altitude)
        out = []
        for w in windows:
            res = self.fit(w)
            self.incorporate(res)
            out.append(res)
        return out

    def _combine(self) -> DelayEstimate:
        fits = [r.fit for r in self.results if r.fit is not None]  # every kept result has its fit
        d, ds, dci, birge = _combine_windows([f.delay for f in fits], [f.delay_std for f in fits], DELAY_STD_FLOOR)
        if self.config.fit_gain:
            g, gs, gci, _ = _combine_windows([f.gain for f in fits], [f.gain_std for f in fits], GAIN_STD_FLOOR)
        else:
            g, gs, gci = self.config.gain0, 0.0, (self.config.gain0, self.config.gain0)
        kps = [r.observed_kp for r in self.results if r.observed_kp is not None]
        median_kp = float(np.median(kps)) if kps else None
        return DelayEstimate(
            delay=d,
            delay_std=ds,
            delay_ci95=dci,
            gain=g,
            gain_std=gs,
            gain_ci95=gci,
            windows_used=len(fits),
            birge_ratio=birge,
            window_delays=tuple(f.delay for f in fits),
            observed_kp=median_kp,
        )

    def reset_estimate(self):
        """Forget the windows (e.g. after a known change of the loop); counters are kept."""
        self.results.clear()
        self.estimate = None

    @property
    def collecting(self) -> bool:
        """A step response window is open."""
        return self._open is not None

    def summary(self) -> dict:
        """Counters and the estimate, flat (for diagnostics)."""
        out: dict[str, Any] = {
            'steps_detected': self.steps_detected,
            'windows_fitted': self.windows_fitted,
            'collecting': self.collecting,
        }
        out.update({f'received_{k}': v for k, v in self.received.items()})
        out.update({f'dropped_{k}': v for k, v in self.dropped.items()})
        out.update({f'rejected_{k}': v for k, v in self.rejected.items()})
        if self.estimate is not None:
            e = self.estimate
            out.update(
                delay=e.delay,
                delay_std=e.delay_std,
                delay_ci95_low=e.delay_ci95[0],
                delay_ci95_high=e.delay_ci95[1],
                delay_samples=e.delay / self.config.sample_time,
                gain=e.gain,
                gain_std=e.gain_std,
                gain_ci95_low=e.gain_ci95[0],
                gain_ci95_high=e.gain_ci95[1],
                windows_used=e.windows_used,
                birge_ratio=e.birge_ratio,
            )
            if e.observed_kp is not None:
                out['observed_kp'] = e.observed_kp
        if self.last_result is not None:
            r = self.last_result
            out['last_window'] = r.index
            out['last_window_result'] = r.reason
            if r.fit is not None and math.isfinite(r.fit.delay):
                out['last_window_delay'] = r.fit.delay
                out['last_window_fit_percent'] = r.fit.fit_percent
        return out
