"""Sampled-data closed loop: a controller of :mod:`altitude_control.controllers` against a
quad_sim altitude plant, with an optional actuator transport delay and input saturation.

The controller runs every ``controller.sample_time`` (zero-order hold of its output); the
continuous plant is propagated exactly between ``substeps`` fine steps (ZOH equivalent from
:func:`quad_sim.altitude_plants.zoh_discretise`); the delay is
:class:`quad_sim.transport_delay.TransportDelay` on the plant input, as the Simulink transport
delay block of Figures 5.11, 5.19–5.21 (the dissertation models the whole loop delay as an
actuator delay, §3.2.3.5.5). The controller sees the altitude y = C x and, for full-state
feedback, the vertical speed ẏ = C (A x + B u_applied).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control
import numpy as np
from quad_sim.altitude_plants import zoh_discretise
from quad_sim.transport_delay import TransportDelay

from .metrics import DISSERTATION_WINDOW, step_metrics


@dataclass
class ClosedLoopResult:
    t: np.ndarray  # fine time grid [s]
    y: np.ndarray  # altitude [m]
    v: np.ndarray  # vertical speed [m/s]
    u: np.ndarray  # controller output (held) [plant input units]
    u_applied: np.ndarray  # plant input after delay and saturation
    r: np.ndarray  # setpoint
    sample_t: np.ndarray  # controller sample instants
    theta: np.ndarray = field(default_factory=lambda: np.empty((0, 2)))  # θ1, θ2 per sample (MRAC)
    model_output: np.ndarray = field(default_factory=lambda: np.empty(0))
    sample_time: float = 0.065

    def metrics(
        self, setpoint: float | None = None, window: float | None = None, sample_time: float | None = None
    ) -> dict:
        """Step metrics (see :mod:`altitude_control.metrics`) over [0, window]."""
        setpoint = float(self.r[-1]) if setpoint is None else setpoint
        n = len(self.t) if window is None else int(np.searchsorted(self.t, window + 1e-9))
        ts = self.sample_time if sample_time is None else sample_time
        return step_metrics(
            self.t[:n], self.y[:n], setpoint, self.u[:n], sample_time=ts, initial_value=float(self.y[0])
        )

    def is_stable(self, setpoint: float | None = None, tail: float = 2.0, tolerance: float = 0.02) -> bool:
        """Settled: over the last ``tail`` seconds the altitude stays within ±tolerance·|r| of r."""
        r = float(self.r[-1]) if setpoint is None else setpoint
        mask = self.t >= self.t[-1] - tail
        return bool(np.all(np.isfinite(self.y)) and np.max(np.abs(self.y[mask] - r)) <= tolerance * max(abs(r), 1e-9))

    def oscillation_amplitude(self, tail: float = 5.0) -> float:
        """Peak-to-peak altitude over the last ``tail`` seconds."""
        mask = self.t >= self.t[-1] - tail
        return float(np.ptp(self.y[mask]))


def simulate(
    controller,
    plant,
    duration: float = DISSERTATION_WINDOW,
    setpoint=1.0,
    delay: float = 0.0,
    saturation: float | None = None,
    substeps: int = 13,
    initial_altitude: float = 0.0,
    velocity_feedback: bool = True,
) -> ClosedLoopResult:
    """Run ``controller`` against ``plant`` (continuous SISO LTI) for ``duration`` seconds.

    ``setpoint``: a number or a callable t → r. ``delay``: actuator transport delay Td [s].
    ``saturation``: symmetric limit of the plant input (in addition to the controller's own
    ``output_limit``). ``velocity_feedback``: pass the plant's ẏ to the controller (used when the
    controller has ``use_measured_velocity``), else the controller estimates it (HPF).
    """
    sys = control.ss(plant)
    if sys.isdtime(strict=True):
        raise ValueError('plant must be continuous-time (use the continuous form of the model)')
    if not (duration > 0 and math.isfinite(duration)):
        raise ValueError('duration must be positive')
    if substeps < 1:
        raise ValueError('substeps must be >= 1')
    Ts = controller.sample_time
    h = Ts / substeps
    Ad, Bd, C, D = zoh_discretise(sys, h)
    A, B = np.asarray(sys.A, float), np.asarray(sys.B, float)
    Bd, Bv = Bd[:, 0], B[:, 0]
    c = C[0]
    cA, cB = c @ A, float(c @ Bv)
    r_of_t = setpoint if callable(setpoint) else (lambda _t, _r=float(setpoint): _r)

    if sys.nstates > 2:
        raise ValueError('plants of at most second order are supported')
    # scalar state update (much faster than numpy for n <= 2); a first-order plant is padded
    n_x = sys.nstates

    def pad(m, shape):
        return np.pad(m, [(0, shape[0] - m.shape[0]), (0, shape[1] - m.shape[1])])

    (a00, a01), (a10, a11) = pad(Ad, (2, 2))
    b0, b1 = pad(Bd[:, None], (2, 1))[:, 0]
    c0, c1 = pad(c[None, :], (1, 2))[0]
    ca0, ca1 = pad(cA[None, :], (1, 2))[0]
    x0_init = np.linalg.pinv(C)[:, 0] * initial_altitude
    x0, x1 = (float(x0_init[0]), float(x0_init[1]) if n_x > 1 else 0.0)
    line = TransportDelay(delay, initial_value=0.0, max_delay=max(10.0, delay))
    controller.reset(c0 * x0 + c1 * x1, r_of_t(0.0))

    n_samples = int(math.ceil(duration / Ts - 1e-9))
    n = n_samples * substeps + 1
    t = np.arange(n) * h
    y = np.empty(n)
    v = np.empty(n)
    u_held = np.empty(n)
    u_app = np.empty(n)
    r_arr = np.empty(n)
    sample_t = np.arange(n_samples) * Ts
    theta = np.full((n_samples, 2), np.nan)
    model_out = np.full(n_samples, np.nan)
    lim = saturation
    ua = 0.0
    i = 0
    push, sample = line.push, line.sample
    for k in range(n_samples):
        tk = k * Ts
        yk = c0 * x0 + c1 * x1
        vk = ca0 * x0 + ca1 * x1 + cB * ua
        rk = r_of_t(tk)
        u = controller.update(yk, rk, vk if velocity_feedback else None)
        s = controller.signals
        theta[k] = (s.theta1, s.theta2)
        model_out[k] = s.model_output
        for _ in range(substeps):
            ti = i * h
            push(ti, u)
            ua = sample(ti)
            if lim is not None:
                ua = min(max(ua, -lim), lim)
            y[i] = c0 * x0 + c1 * x1
            v[i] = ca0 * x0 + ca1 * x1 + cB * ua
            u_held[i] = u
            u_app[i] = ua
            x0, x1 = a00 * x0 + a01 * x1 + b0 * ua, a10 * x0 + a11 * x1 + b1 * ua
            i += 1
        r_arr[k * substeps : i] = rk
        if not (abs(x0) < 1e6 and abs(x1) < 1e9):  # diverged (or NaN): stop integrating
            x0 = x1 = math.nan
    y[i] = c0 * x0 + c1 * x1
    v[i] = ca0 * x0 + ca1 * x1 + cB * ua
    u_held[i], u_app[i], r_arr[i] = u_held[i - 1], ua, r_arr[i - 1]
    return ClosedLoopResult(
        t=t,
        y=y,
        v=v,
        u=u_held,
        u_applied=u_app,
        r=r_arr,
        sample_t=sample_t,
        theta=theta,
        model_output=model_out,
        sample_time=Ts,
    )
