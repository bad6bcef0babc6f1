"""Altitude controllers of the dissertation, as sampled-data controllers (one call per sample).

All controllers share the interface of :class:`AltitudeController`: an explicit sample time
``sample_time`` (default the AR.Drone's T_s = 0.065 s), ``update(measurement, setpoint,
velocity=None) → u`` executed once per sample, ``reset(...)``, an output saturation
``output_limit`` (symmetric, None = unlimited) and the internal signals of the last sample in
``signals`` (error, model output, θ1, θ2, control effort, velocity estimate, saturation flag).

Control laws (y = measured altitude, r = setpoint, v = vertical velocity):

* :class:`PController`     u = K_p (r − y)                                       (P feedback, (3.106))
* :class:`PDController`    u = K_p e + K_d ė, e = r − y, ė through the HPF       (PD, numerator zero)
* :class:`PVController`    u = K_p (r − y) − K_v v                               (PV, (2.5)–(2.7), (3.111))
  — full-state feedback u = −K x + k_1 r with K = [k_1 k_2] = [K_p K_v]: the reference enters
  only through k_1, so the closed loop has no numerator dynamics (§2.3.3.1).
* :class:`LQRController`   the same law with K from the Riccati equation (2.8)–(2.10).
* :class:`MRACController`  MIT-rule MRAC (2.11)–(2.13), (3.98)–(3.105):
  reference model y_m = G_m r (3.98), u = θ1 r − θ2 y (3.99), e = y − y_m (2.11),
  dθ1/dt = −γ [F r] e, dθ2/dt = +γ [F y] e (3.105), F = (a_1m s + a_0m)/(s² + a_1m s + a_0m).
* :class:`PDMRACController` / :class:`PVMRACController`: u = u_PD/PV + u_MRAC, the MRAC of
  (3.99) added to the fixed-gain PD/PV feedback (§5.2.1.4, §5.4; the MIT rule alone does not
  stabilise the plant). θ starts at ``theta_initial`` (0, 0) so the combination starts as the
  fixed-gain controller and adapts from there.

Velocity: when ``velocity`` is passed to ``update`` and ``use_measured_velocity`` is set, it is
used (full-state feedback, as in the design simulations of Tables 7.3–7.6); otherwise the
velocity is estimated from the measured altitude by the high-pass filter
H(s) = ω_f² s/(s² + 2ξ_f ω_f s + ω_f²) (:func:`altitude_control.filters.high_pass_filter`).
The PD's ė is the same filter applied to the error.

Discretisation: every filter is Tustin at ``sample_time``; θ is integrated by forward Euler.
Anti-windup (the only integrators are θ1, θ2): while the output is saturated, adaptation that
would drive the output further into saturation is suspended (conditional integration).
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass

from .filters import Biquad, high_pass_filter, reference_model, sensitivity_filter

DEFAULT_SAMPLE_TIME = 0.065  # s, AR.Drone 2.0 flight management system (§3.2.3.4)

CONTROLLER_TYPES = ('p', 'pd', 'pv', 'lqr', 'mrac', 'pd_mrac', 'pv_mrac')


@dataclass
class ControllerSignals:
    """Internal signals of the last sample (the node publishes them on altitude_controller/state)."""
    error: float = 0.0            # r − y
    model_output: float = math.nan  # y_m of the reference model (MRAC types), else NaN
    theta1: float = math.nan
    theta2: float = math.nan
    control: float = 0.0          # saturated output u
    unsaturated: float = 0.0      # u before saturation
    velocity: float = 0.0         # the velocity used in the feedback
    saturated: bool = False


def _finite(name, value):
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f'{name} must be finite, got {value}')
    return value


def _positive(name, value):
    value = _finite(name, value)
    if value <= 0:
        raise ValueError(f'{name} must be positive, got {value}')
    return value


class AltitudeController(abc.ABC):
    """Common part: sample time, saturation, velocity estimate, signals."""

    kind = ''

    def __init__(self, sample_time: float = DEFAULT_SAMPLE_TIME, output_limit: float | None = None,
                 filter_frequency: float = 38.0, filter_damping: float = 1.0,
                 use_measured_velocity: bool = True):
        self.sample_time = _positive('sample_time', sample_time)
        if output_limit is not None:
            output_limit = _positive('output_limit', output_limit)
        self.output_limit = output_limit
        self.filter_frequency = _positive('filter_frequency', filter_frequency)
        self.filter_damping = _positive('filter_damping', filter_damping)
        self.use_measured_velocity = bool(use_measured_velocity)
        self._velocity_filter = high_pass_filter(self.filter_frequency, self.filter_damping,
                                                 self.sample_time)
        self.signals = ControllerSignals()

    # -- interface ---------------------------------------------------------------------------
    def update(self, measurement: float, setpoint: float, velocity: float | None = None) -> float:
        """One sample of the control law; returns the saturated output."""
        y = _finite('measurement', measurement)
        r = _finite('setpoint', setpoint)
        v_hat = self._velocity_filter(y)
        if velocity is not None and self.use_measured_velocity:
            v = _finite('velocity', velocity)
        else:
            v = v_hat
        raw = self._law(y, r, v)
        u = self._saturate(raw)
        s = self.signals
        s.error, s.control, s.unsaturated, s.velocity = r - y, u, raw, v
        s.saturated = u != raw
        self._after(y, r, raw, u)
        return u

    def reset(self, measurement: float = 0.0, setpoint: float | None = None) -> None:
        """Forget the past: filters at the steady state of a plant resting at ``measurement``.

        Used at start-up and when the node switches controllers (bumpless: no derivative kick,
        the reference model starts where the plant is).
        """
        y = _finite('measurement', measurement)
        r = y if setpoint is None else _finite('setpoint', setpoint)
        self._velocity_filter.reset(y)
        self.signals = ControllerSignals(error=r - y)
        self._reset(y, r)

    @property
    def gains(self) -> list[float]:
        return []

    # -- to be provided by the control laws -----------------------------------------------------
    @abc.abstractmethod
    def _law(self, y, r, v) -> float:
        """The control law: unsaturated output from measurement y, setpoint r, velocity v."""

    def _after(self, y, r, raw, u):
        pass

    def _reset(self, y, r):
        pass

    def _saturate(self, u):
        lim = self.output_limit
        if lim is None:
            return u
        return lim if u > lim else (-lim if u < -lim else u)

    def __repr__(self):
        return f'{type(self).__name__}(gains={self.gains}, Ts={self.sample_time}, limit={self.output_limit})'


class PController(AltitudeController):
    kind = 'p'

    def __init__(self, kp: float = 1.31, **kwargs):
        super().__init__(**kwargs)
        self.kp = _finite('kp', kp)

    def _law(self, y, r, v):
        return self.kp * (r - y)

    @property
    def gains(self):
        return [self.kp]


class PVController(AltitudeController):
    """u = K_p (r − y) − K_v v: pole placement on the transfer function, no numerator dynamics."""

    kind = 'pv'

    def __init__(self, kp: float = 2.0, kv: float = 0.3, **kwargs):
        super().__init__(**kwargs)
        self.kp = _finite('kp', kp)
        self.kv = _finite('kv', kv)

    @classmethod
    def from_state_feedback(cls, gains, **kwargs):
        """K = [k1 k2] of u = −K x + k1 r, x = (z, ż)."""
        k1, k2 = (float(k) for k in gains)
        return cls(kp=k1, kv=k2, **kwargs)

    def _law(self, y, r, v):
        return self.kp * (r - y) - self.kv * v

    @property
    def gains(self):
        return [self.kp, self.kv]


class LQRController(PVController):
    """u = −K x + k1 r with K = R⁻¹Bᵀ P (2.9); K from :func:`altitude_control.design.lqr_gains`."""

    kind = 'lqr'

    def __init__(self, gains=(37.42, 28.48), **kwargs):
        k1, k2 = (float(k) for k in gains)
        super().__init__(kp=k1, kv=k2, **kwargs)


class PDController(AltitudeController):
    """u = K_p e + K_d ė with e = r − y: the closed loop gets the zero −K_p/K_d (numerator dynamics).

    ė = H(s) r − v: the setpoint's derivative through the same high-pass filter as the velocity.
    """

    kind = 'pd'

    def __init__(self, kp: float = 2.0, kd: float = 0.3, **kwargs):
        super().__init__(**kwargs)
        self.kp = _finite('kp', kp)
        self.kd = _finite('kd', kd)
        self._setpoint_filter = high_pass_filter(self.filter_frequency, self.filter_damping,
                                                 self.sample_time)

    def _law(self, y, r, v):
        return self.kp * (r - y) + self.kd * (self._setpoint_filter(r) - v)

    def _reset(self, y, r):
        self._setpoint_filter.reset(r)

    @property
    def gains(self):
        return [self.kp, self.kd]


class _MITRule:
    """Reference model, sensitivity filters and θ of the MIT-rule MRAC (3.98)–(3.105)."""

    def __init__(self, gamma, natural_frequency, damping, sample_time, theta_initial):
        self.gamma = _finite('gamma', gamma)
        if self.gamma < 0:
            raise ValueError(f'gamma must be >= 0, got {gamma}')
        self.natural_frequency = _positive('reference natural frequency', natural_frequency)
        self.damping = _positive('reference damping', damping)
        self.sample_time = sample_time
        self.theta_initial = tuple(_finite('theta_initial', t) for t in theta_initial)
        if len(self.theta_initial) != 2:
            raise ValueError('theta_initial must be (theta1, theta2)')
        self.model: Biquad = reference_model(natural_frequency, damping, sample_time)
        self.filter_r: Biquad = sensitivity_filter(natural_frequency, damping, sample_time)
        self.filter_y: Biquad = sensitivity_filter(natural_frequency, damping, sample_time)
        self.theta1, self.theta2 = self.theta_initial
        self.model_output = 0.0
        self.error = 0.0

    def reset(self, y, r):
        self.model.reset(y)  # the model starts where the plant is
        self.filter_r.reset(r)
        self.filter_y.reset(y)
        self.theta1, self.theta2 = self.theta_initial
        self.model_output, self.error = y, 0.0

    def control(self, y, r):
        """u_MRAC = θ1 r − θ2 y (3.99) with the current θ; advances the reference model."""
        self.model_output = self.model(r)
        self.error = y - self.model_output  # (2.11)
        self._phi1 = self.filter_r(r)
        self._phi2 = self.filter_y(y)
        return self.theta1 * r - self.theta2 * y

    def adapt(self, r, y, saturated_high, saturated_low):
        """Forward-Euler step of (3.105); conditional integration under saturation."""
        d1 = -self.gamma * self._phi1 * self.error
        d2 = self.gamma * self._phi2 * self.error
        du = d1 * r - d2 * y  # the change of u_MRAC this adaptation would cause
        if (saturated_high and du > 0) or (saturated_low and du < 0):
            return
        self.theta1 += self.sample_time * d1
        self.theta2 += self.sample_time * d2


class MRACController(AltitudeController):
    """MIT-rule MRAC alone, u = θ1 r − θ2 y."""

    kind = 'mrac'

    def __init__(self, gamma: float = 0.01, natural_frequency: float = 3.64, damping: float = 0.93,
                 theta_initial=(0.0, 0.0), **kwargs):
        super().__init__(**kwargs)
        self.mit = _MITRule(gamma, natural_frequency, damping, self.sample_time, theta_initial)

    def _feedback(self, y, r, v):
        return 0.0

    def _law(self, y, r, v):
        return self._feedback(y, r, v) + self.mit.control(y, r)

    def _after(self, y, r, raw, u):
        self.mit.adapt(r, y, saturated_high=raw > u, saturated_low=raw < u)
        s = self.signals
        s.model_output, s.theta1, s.theta2 = self.mit.model_output, self.mit.theta1, self.mit.theta2

    def _reset(self, y, r):
        self.mit.reset(y, r)
        s = self.signals
        s.model_output, s.theta1, s.theta2 = y, self.mit.theta1, self.mit.theta2

    @property
    def theta(self):
        return self.mit.theta1, self.mit.theta2

    @property
    def gains(self):
        return [self.mit.gamma]


class PVMRACController(MRACController):
    """u = K_p (r − y) − K_v v + θ1 r − θ2 y (§5.4, Figure 5.21)."""

    kind = 'pv_mrac'

    def __init__(self, kp: float = 40.0, kv: float = 1.0, gamma: float = 0.01,
                 natural_frequency: float = 3.64, damping: float = 0.93, **kwargs):
        super().__init__(gamma=gamma, natural_frequency=natural_frequency, damping=damping, **kwargs)
        self.kp = _finite('kp', kp)
        self.kv = _finite('kv', kv)

    def _feedback(self, y, r, v):
        return self.kp * (r - y) - self.kv * v

    @property
    def gains(self):
        return [self.kp, self.kv, self.mit.gamma]


class PDMRACController(MRACController):
    """u = K_p e + K_d ė + θ1 r − θ2 y (§5.2.1.4, Figure 5.13; HPF ω_f = 100 rad/s there)."""

    kind = 'pd_mrac'

    def __init__(self, kp: float = 2.0, kd: float = 0.3, gamma: float = 0.01,
                 natural_frequency: float = 3.64, damping: float = 0.93, **kwargs):
        super().__init__(gamma=gamma, natural_frequency=natural_frequency, damping=damping, **kwargs)
        self.kp = _finite('kp', kp)
        self.kd = _finite('kd', kd)
        self._setpoint_filter = high_pass_filter(self.filter_frequency, self.filter_damping,
                                                 self.sample_time)

    def _feedback(self, y, r, v):
        return self.kp * (r - y) + self.kd * (self._setpoint_filter(r) - v)

    def _reset(self, y, r):
        super()._reset(y, r)
        self._setpoint_filter.reset(r)

    @property
    def gains(self):
        return [self.kp, self.kd, self.mit.gamma]


CONTROLLER_CLASSES = {
    'p': PController, 'pd': PDController, 'pv': PVController, 'lqr': LQRController,
    'mrac': MRACController, 'pd_mrac': PDMRACController, 'pv_mrac': PVMRACController,
}


def make_controller(kind: str, **parameters) -> AltitudeController:
    """Controller of type ``kind`` (one of :data:`CONTROLLER_TYPES`) with the given parameters."""
    try:
        cls = CONTROLLER_CLASSES[kind]
    except KeyError:
        raise ValueError(f'unknown controller {kind!r}; expected one of {", ".join(CONTROLLER_TYPES)}') from None
    return cls(**parameters)
