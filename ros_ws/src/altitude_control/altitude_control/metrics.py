"""Transient-response metrics of a step response (dissertation §3.2.3.4, Tables 7.3–7.15).

Conventions (they reproduce the dissertation's Simulink/``stepinfo`` numbers, see the tests):

* The response is judged on the **sampled** output: the AR.Drone logs navdata every
  ``Ts = 0.065 s`` and the dissertation's tables were computed from the response logged at
  that rate over a 5 s run, i.e. the samples ``t = 0, 0.065, …, 4.94 s``
  (:data:`DISSERTATION_WINDOW`). Pass ``sample_time`` to resample a finely simulated response
  onto that grid (linear interpolation); without it the samples given are used as they are.
* ``overshoot_percent`` = 100·(max y − r)/|r| on the samples (0 when the peak stays below r),
  ``peak_time`` = time of the largest sample (the last sample for a monotone response),
  ``rise_time`` = 10 %→90 % of r, ``settling_time`` = the last time the response leaves the
  ±2 % band around r, linearly interpolated between the two samples around that crossing
  (MATLAB ``stepinfo`` interpolates the same way), NaN if it never settles inside the window;
  ``steady_state_error`` = y(end) − r (the dissertation's sign: negative when y stays below r).
  Overshoot, peak and rise time are python-control's ``step_info`` applied to the samples with
  ``yfinal = r``; the settling time is interpolated here because ``step_info`` rounds it up to
  the next sample.
* ``control_rms`` = sqrt(1/T ∫ u² dt) over the window, by the trapezoidal rule on the grid the
  control signal is given on (the "continuous RMS" block of §5.2.1.2); pass the finely
  simulated control signal for the continuous value.
"""

from __future__ import annotations

import math

import control
import numpy as np

DISSERTATION_SAMPLE_TIME = 0.065
#: Last logged sample of the dissertation's 5 s runs (76 · 0.065 s).
DISSERTATION_WINDOW = 4.94
SETTLING_BAND = 0.02


def sample_grid(t0: float, t_end: float, sample_time: float) -> np.ndarray:
    """Sample instants ``t0 + k·Ts`` up to ``t_end`` (k integer, so 43·0.065 is exactly 2.795)."""
    n = int(math.floor((t_end - t0) / sample_time + 1e-9))
    return t0 + np.arange(n + 1) * sample_time


def _interpolated_settling_time(t, y, setpoint, band):
    excess = np.abs(y - setpoint) - band * abs(setpoint)
    outside = np.nonzero(excess >= 0.0)[0]
    if outside.size == 0:
        return float(t[0])
    i = outside[-1]
    if i == len(t) - 1:
        return math.nan
    e0, e1 = excess[i], excess[i + 1]
    return float(t[i] + (t[i + 1] - t[i]) * e0 / (e0 - e1))


def _interpolated_crossing(t, y, level, sign):
    above = np.nonzero(sign * (y - level) >= 0.0)[0]
    if above.size == 0:
        return math.nan
    i = above[0]
    if i == 0:
        return float(t[0])
    y0, y1 = y[i - 1], y[i]
    return float(t[i - 1] + (t[i] - t[i - 1]) * (level - y0) / (y1 - y0))


def step_metrics(
    t, y, setpoint, u=None, *, sample_time=None, u_time=None, initial_value=None, band=SETTLING_BAND
) -> dict:
    """Transient metrics of the step from ``initial_value`` (default y[0]) to ``setpoint``.

    Returns a dict with ``overshoot_percent``, ``peak_time``, ``rise_time``, ``settling_time``,
    ``steady_state_error``, ``control_rms`` (NaN without ``u``) and ``peak_value``.
    Times are measured from t[0]. ``u`` may be on its own time grid ``u_time``.
    """
    t = np.asarray(t, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    if t.shape != y.shape or t.size < 2:
        raise ValueError('t and y must be 1-D arrays of the same length (at least 2 samples)')
    if not np.all(np.diff(t) > 0):
        raise ValueError('t must be strictly increasing')
    t_given = t
    if sample_time is not None:
        ts = sample_grid(t[0], t[-1], sample_time)
        y = np.interp(ts, t, y)
        t = ts
    y0 = float(y[0]) if initial_value is None else float(initial_value)
    step = float(setpoint) - y0
    if step == 0.0:
        raise ValueError('setpoint equals the initial value: no step to measure')
    # step_info works on the response relative to its start; shift so it sees a step 0 → step.
    rel = y - y0
    tau = t - t[0]
    finite = bool(np.all(np.isfinite(rel)))
    if finite:
        info = control.step_info(rel, tau, yfinal=step)
        overshoot = float(info['Overshoot'])
        sign = math.copysign(1.0, step)
        peak_index = int(np.argmax(sign * rel))
        peak_time = float(tau[peak_index])
        peak_value = float(y[peak_index])
        rise_time = _interpolated_crossing(tau, rel, 0.9 * step, sign) - _interpolated_crossing(
            tau, rel, 0.1 * step, sign
        )
        settling_time = _interpolated_settling_time(tau, rel, step, band)
        ess = float(y[-1] - setpoint)
    else:
        overshoot = peak_time = peak_value = rise_time = settling_time = ess = math.nan
    control_rms = math.nan
    if u is not None:
        u = np.asarray(u, dtype=float).ravel()
        tu = t_given if u_time is None else np.asarray(u_time, dtype=float).ravel()
        if tu.shape != u.shape:
            raise ValueError('u and its time vector must have the same length')
        duration = tu[-1] - tu[0]
        control_rms = float(math.sqrt(np.trapezoid(u * u, tu) / duration)) if duration > 0 else math.nan
    return {
        'overshoot_percent': overshoot,
        'peak_time': peak_time,
        'peak_value': peak_value,
        'rise_time': float(rise_time),
        'settling_time': float(settling_time),
        'steady_state_error': ess,
        'control_rms': control_rms,
    }
