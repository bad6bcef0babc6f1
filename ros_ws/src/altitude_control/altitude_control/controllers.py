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

* :class:`PIVController`   u = K_p e + K_i ∫e dt − K_v v (integral action, conditional anti-windup).
* :class:`L1Controller`    L1 adaptive (Hovakimyan & Cao): state predictor, projection-based fast
  adaptation of ω̂ (input gain) and σ̂ (matched disturbance), low-pass-filtered control law,
  augmenting a PV baseline.

Default gains are the node's (:data:`altitude_control.node_defaults.PARAMETERS`).

Velocity: when ``velocity`` is passed to ``update`` and ``use_measured_velocity`` is set, it is
used (full-state feedback, as in the design simulations of Tables 7.3–7.6); otherwise the
velocity is estimated from the measured altitude by the high-pass filter
H(s) = ω_f² s/(s² + 2ξ_f ω_f s + ω_f²) (:func:`altitude_control.filters.high_pass_filter`).
The PD's ė is the same filter applied to the error.

Discretisation: every filter is Tustin at ``sample_time``; θ is integrated by forward Euler.
Anti-windup (θ1, θ2; the PIV integrator and the L1 filter likewise): while the output is saturated, adaptation that
would drive the output further into saturation is suspended (conditional integration).
"""

from __future__ import annotations

import abc
import collections
import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .filters import Biquad, high_pass_filter, reference_model, sensitivity_filter
from .node_defaults import CONTROLLER_TYPES as CONTROLLER_TYPES  # re-exported: the one list
from .node_defaults import DEFAULTS

DEFAULT_SAMPLE_TIME = 0.065  # s, AR.Drone 2.0 flight management system (§3.2.3.4)
#: nominal vertical-speed loop of the reduced model (3.116)–(3.118): the L1 design model
NOMINAL_KG = 0.9451
NOMINAL_TAU = 0.1304


@dataclass
class ControllerSignals:
    """Internal signals of the last sample (the node publishes them on altitude_controller/state)."""

    error: float = 0.0  # r − y
    model_output: float = math.nan  # y_m of the reference model (MRAC types), else NaN
    theta1: float = math.nan
    theta2: float = math.nan
    control: float = 0.0  # saturated output u
    unsaturated: float = 0.0  # u before saturation
    velocity: float = 0.0  # the velocity used in the feedback
    saturated: bool = False
    integrator: float = math.nan  # PIV: ∫(r − y) dt [m s]
    sigma_hat: float = math.nan  # L1: matched-disturbance estimate σ̂ [input units]
    omega_hat: float = math.nan  # L1: input-gain estimate ω̂
    prediction_error: float = math.nan  # L1: altitude prediction error ẑ − z [m]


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


def _node_default(name: str) -> float:
    """The node's default of parameter ``name`` (:data:`altitude_control.node_defaults.PARAMETERS`),
    the single source of every controller's default gains."""
    return DEFAULTS[name]  # every gain default is a float (PARAMETERS is typed Any)


def _or_default(value, name: str) -> float:
    return _node_default(name) if value is None else value


class AltitudeController(abc.ABC):
    """Common part: sample time, saturation, velocity estimate, signals."""

    kind = ''

    def __init__(
        self,
        sample_time: float = DEFAULT_SAMPLE_TIME,
        output_limit: float | None = None,
        filter_frequency: float = 38.0,
        filter_damping: float = 1.0,
        use_measured_velocity: bool = True,
    ):
        self.sample_time = _positive('sample_time', sample_time)
        if output_limit is not None:
            output_limit = _positive('output_limit', output_limit)
        self.output_limit = output_limit
        self.filter_frequency = _positive('filter_frequency', filter_frequency)
        self.filter_damping = _positive('filter_damping', filter_damping)
        self.use_measured_velocity = bool(use_measured_velocity)
        self._velocity_filter = high_pass_filter(self.filter_frequency, self.filter_damping, self.sample_time)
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

    def _after(self, y, r, raw, u):  # noqa: B027 (optional hook, empty on purpose)
        pass

    def _reset(self, y, r):  # noqa: B027 (optional hook, empty on purpose)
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

    def __init__(self, kp: float | None = None, **kwargs):
        super().__init__(**kwargs)
        self.kp = _finite('kp', _or_default(kp, 'p.kp'))

    def _law(self, y, r, v):
        return self.kp * (r - y)

    @property
    def gains(self):
        return [self.kp]


class PVController(AltitudeController):
    """u = K_p (r − y) − K_v v: pole placement on the transfer function, no numerator dynamics."""

    kind = 'pv'

    def __init__(self, kp: float | None = None, kv: float | None = None, **kwargs):
        super().__init__(**kwargs)
        self.kp = _finite('kp', _or_default(kp, f'{self.kind}.kp'))  # pv.kp, pv_mrac.kp
        self.kv = _finite('kv', _or_default(kv, f'{self.kind}.kv'))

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

    def __init__(self, kp: float | None = None, kd: float | None = None, **kwargs):
        super().__init__(**kwargs)
        self.kp = _finite('kp', _or_default(kp, f'{self.kind}.kp'))  # pd.kp, pd_mrac.kp
        self.kd = _finite('kd', _or_default(kd, f'{self.kind}.kd'))
        self._setpoint_filter = high_pass_filter(self.filter_frequency, self.filter_damping, self.sample_time)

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
    """MIT-rule MRAC alone, u = θ1 r − θ2 y.

    PV-MRAC and PD-MRAC add it to a fixed-gain law: they derive from this class and from that
    law's class, whose ``_law`` is their ``_feedback``, whose gains (``<kind>.kp`` …) and reset
    they inherit.
    """

    kind = 'mrac'
    #: θ(0) when the constructor gets none; None: the node's mrac.theta1_initial, mrac.theta2_initial
    default_theta_initial: tuple[float, float] | None = None

    def __init__(
        self,
        gamma: float | None = None,
        natural_frequency: float | None = None,
        damping: float | None = None,
        theta_initial=None,
        **kwargs,
    ):
        super().__init__(**kwargs)
        if theta_initial is None:
            theta_initial = self.default_theta_initial or (
                _node_default('mrac.theta1_initial'),
                _node_default('mrac.theta2_initial'),
            )
        self.mit = _MITRule(
            _or_default(gamma, f'{self.kind}.gamma'),  # mrac.gamma, pv_mrac.gamma, pd_mrac.gamma
            _or_default(natural_frequency, 'reference_model.natural_frequency'),
            _or_default(damping, 'reference_model.damping'),
            self.sample_time,
            theta_initial,
        )

    def _feedback(self, y, r, v):
        return 0.0

    def _law(self, y, r, v):
        return self._feedback(y, r, v) + self.mit.control(y, r)

    def _after(self, y, r, raw, u):
        self.mit.adapt(r, y, saturated_high=raw > u, saturated_low=raw < u)
        s = self.signals
        s.model_output, s.theta1, s.theta2 = self.mit.model_output, self.mit.theta1, self.mit.theta2

    def _reset(self, y, r):
        super()._reset(y, r)  # the fixed-gain law's filters (PD-MRAC)
        self.mit.reset(y, r)
        s = self.signals
        s.model_output, s.theta1, s.theta2 = y, self.mit.theta1, self.mit.theta2

    @property
    def theta(self):
        return self.mit.theta1, self.mit.theta2

    @property
    def gains(self):
        return super().gains + [self.mit.gamma]


class PVMRACController(MRACController, PVController):
    """u = K_p (r − y) − K_v v + θ1 r − θ2 y (§5.4, Figure 5.21)."""

    kind = 'pv_mrac'
    default_theta_initial = (0.0, 0.0)
    _feedback = PVController._law


class PDMRACController(MRACController, PDController):
    """u = K_p e + K_d ė + θ1 r − θ2 y (§5.2.1.4, Figure 5.13; HPF ω_f = 100 rad/s there)."""

    kind = 'pd_mrac'
    default_theta_initial = (0.0, 0.0)
    _feedback = PDController._law


class PIVController(AltitudeController):
    """u = K_p e + K_i ∫e dt − K_v v, e = r − y: PV with integral action on the altitude error.

    The integral removes the steady-state error of a constant input disturbance (a payload makes
    the vertical-speed loop sink at −τ g Δm/(m K_g), which PV only balances by a standing error
    e = d/(K_g K_p)). Anti-windup by conditional integration: while the output is saturated the
    integrator does not move in the direction that drives it further into saturation, and
    |K_i ∫e| never exceeds the output limit. Forward Euler at ``sample_time``.
    """

    kind = 'piv'

    def __init__(self, kp: float | None = None, ki: float | None = None, kv: float | None = None, **kwargs):
        super().__init__(**kwargs)
        self.kp = _finite('kp', _or_default(kp, 'piv.kp'))
        self.ki = _finite('ki', _or_default(ki, 'piv.ki'))
        self.kv = _finite('kv', _or_default(kv, 'piv.kv'))
        if self.ki < 0:
            raise ValueError(f'ki must be >= 0, got {self.ki}')
        self.integral = 0.0

    def _law(self, y, r, v):
        return self.kp * (r - y) + self.ki * self.integral - self.kv * v

    def _after(self, y, r, raw, u):
        e = r - y
        if not ((raw > u and e > 0) or (raw < u and e < 0)):  # conditional integration
            self.integral += self.sample_time * e
            lim = self.output_limit
            if lim is not None and self.ki > 0:
                bound = lim / self.ki
                self.integral = min(max(self.integral, -bound), bound)
        self.signals.integrator = self.integral

    def _reset(self, y, r):
        # starts as the PV law: no bump when switching from PV (or any law holding u ≈ PV's)
        self.integral = 0.0
        self.signals.integrator = 0.0

    @property
    def gains(self):
        return [self.kp, self.ki, self.kv]


def projection(theta: float, direction: float, low: float, high: float, boundary: float = 0.1) -> float:
    """Scalar projection operator Proj(θ, y) onto [low, high] (Pomet & Praly; Hovakimyan & Cao, App. B).

    Inside the inner interval (shrunk by the fraction ``boundary`` of its half-width) the
    direction y passes unchanged; in the boundary layer an outward y is scaled down linearly to
    zero at the bound, an inward one passes. Returns the projected rate dθ/dt.
    """
    centre, half = 0.5 * (low + high), 0.5 * (high - low)
    inner = half * (1.0 - boundary)
    excess = abs(theta - centre) - inner
    if excess <= 0.0:
        return direction
    outward = direction * (theta - centre) > 0.0
    if not outward:
        return direction
    return direction * max(0.0, 1.0 - excess / (half - inner))


class L1Controller(AltitudeController):
    """L1 adaptive altitude controller (Hovakimyan & Cao, L1 Adaptive Control Theory, SIAM 2010,
    §2.2: unknown input gain ω and matched uncertainty σ) augmenting the PV baseline.

    Design model (reduced (3.116), state x = (z, ż)): ẋ = A x + b (ω u + σ), b = (0, 1/τ), the
    input gain ω ≈ K_g unknown in [ω_min, ω_max], σ the matched disturbance (a payload:
    σ = −τ g Δm/m in these coordinates) bounded by σ_max. The PV baseline u_b = K_p (r − z) − K_v ż
    with the nominal gain ω_0 = K_g0 gives the desired dynamics A_m = A − b ω_0 [K_p K_v]. The three
    parts of the architecture:

    * state predictor  x̂' = A_m x̂ + b (ω_0 [K_p K_v] x + ω̂ u(t − T_p) + σ̂), so that the prediction
      error x̃ = x̂ − x obeys x̃' = A_m x̃ + b (ω̃ u(t − T_p) + σ̃) when the loop delay is T_p. The
      predictor is driven by the command delayed by the known loop delay T_p
      (``predictor_delay``, the AR.Drone's 0.37 s, rounded to whole samples): without it the
      delay's effect during every large manoeuvre reads as a disturbance, σ̂ winds up during the
      saturated climb and the drone sags by ~0.2 m after arriving. T_p = 0 is the textbook
      predictor;
    * adaptation       ω̂' = Γ Proj(ω̂, −x̃ᵀ P b u(t − T_p)),  σ̂' = Γ Proj(σ̂, −x̃ᵀ P b), P = Pᵀ > 0 from
      A_mᵀ P + P A_m = −I, projection onto [ω_min, ω_max] and [−σ_max, σ_max];
    * control law      u = u_b + u_a with u_a = −k D(s) η̂, D(s) = 1/s, η̂ = ω̂ u_a + (ω̂ − ω_0) u_b + σ̂
      (the part of ω̂ u + σ̂ that the nominal loop does not expect): for a constant ω̂ the
      low-pass filter C(s) = ω̂ k/(s + ω̂ k) of bandwidth ``bandwidth`` = ω_0 k [rad/s] on
      −(σ̂ + (ω̂ − ω_0) u_b)/ω̂.

    Discretised at ``sample_time``: the predictor and the σ̂ law, linear in (x̂, σ̂) for a held
    measurement, command and ω̂, by their exact zero-order-hold equivalent (so the adaptation rate
    is not capped by forward Euler's stability bound at T_s: with Γ = 50 Euler's σ̂ loop would be
    unstable at 0.065 s), then σ̂ projected onto its bounds; ω̂ by forward Euler with Proj; the
    filter exactly for the held ω̂. Under saturation the predictor is driven by the command actually
    sent and the filter does not move in the direction of the saturation (anti-windup). On reset
    (ω̂, σ̂, u_a) = (ω_0, 0, 0), x̂ = (y, 0) and no command in flight: the output starts as the PV
    baseline's. Non-finite inputs never reach the estimates (the base class rejects them).
    """

    kind = 'l1'

    def __init__(
        self,
        kp: float | None = None,
        kv: float | None = None,
        bandwidth: float | None = None,
        adaptation_gain: float | None = None,
        omega_bounds=None,
        sigma_max: float | None = None,
        predictor_delay: float | None = None,
        nominal_gain: float = NOMINAL_KG,
        nominal_tau: float = NOMINAL_TAU,
        **kwargs,
    ):
        super().__init__(**kwargs)
        self.kp = _positive('kp', _or_default(kp, 'l1.kp'))
        delay = _finite('predictor_delay', _or_default(predictor_delay, 'l1.predictor_delay'))
        if delay < 0:
            raise ValueError(f'predictor_delay must be >= 0, got {delay}')
        self.delay_samples = int(round(delay / self.sample_time))
        self.predictor_delay = self.delay_samples * self.sample_time
        self.kv = _finite('kv', _or_default(kv, 'l1.kv'))
        self.bandwidth = _positive('bandwidth', _or_default(bandwidth, 'l1.bandwidth'))
        self.adaptation_gain = _positive('adaptation_gain', _or_default(adaptation_gain, 'l1.adaptation_gain'))
        if omega_bounds is None:
            omega_bounds = (_node_default('l1.omega_min'), _node_default('l1.omega_max'))
        lo, hi = (_positive('omega bound', w) for w in omega_bounds)
        self.nominal_gain = _positive('nominal_gain', nominal_gain)
        self.nominal_tau = _positive('nominal_tau', nominal_tau)
        if not lo < self.nominal_gain < hi:
            raise ValueError(f'omega bounds [{lo}, {hi}] must enclose the nominal gain {self.nominal_gain}')
        self.omega_bounds = (lo, hi)
        self.sigma_max = _positive('sigma_max', _or_default(sigma_max, 'l1.sigma_max'))
        self.am, self.b = self.design_matrices()
        self.k = self.bandwidth / self.nominal_gain
        P = scipy.linalg.solve_continuous_lyapunov(self.am.T, -np.eye(2))
        self.pb = P @ self.b  # x̃ᵀ P b = x̃ · pb
        # z = (x̂, σ̂):  z' = F z + G q,  q = (z, ż, u) held over the sample
        F = np.zeros((3, 3))
        F[:2, :2], F[:2, 2], F[2, :2] = self.am, self.b, -self.adaptation_gain * self.pb
        M = np.zeros((6, 6))
        M[:3, :3], M[:3, 3:] = F * self.sample_time, np.eye(3) * self.sample_time
        E = scipy.linalg.expm(M)
        self._fd, self._phi = E[:3, :3], E[:3, 3:]  # e^{F T_s}, ∫_0^{T_s} e^{F t} dt
        self.x_hat = np.zeros(2)
        self.omega_hat, self.sigma_hat, self.u_a = self.nominal_gain, 0.0, 0.0
        self._u_history = collections.deque([0.0] * (self.delay_samples + 1), maxlen=self.delay_samples + 1)

    def design_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """(A_m, b) of the predictor: A_m = A − b ω_0 [K_p K_v] on the reduced model (3.116)."""
        b = np.array([0.0, 1.0 / self.nominal_tau])
        a = np.array([[0.0, 1.0], [0.0, -1.0 / self.nominal_tau]])
        return a - np.outer(b, self.nominal_gain * np.array([self.kp, self.kv])), b

    def _law(self, y, r, v):
        x_err = self.x_hat - np.array([y, v])
        s = float(x_err @ self.pb)
        lo, hi = self.omega_bounds
        w = self.omega_hat + self.sample_time * self.adaptation_gain * projection(
            self.omega_hat, -s * self._u_history[0], lo, hi
        )
        self.omega_hat = min(max(w, lo), hi)
        self.signals.prediction_error = float(x_err[0])
        self._y, self._v = y, v
        u_b = self.kp * (r - y) - self.kv * v
        # C(s) exactly for the held ω̂: pole −k ω̂, DC value −(σ̂ + (ω̂ − ω_0) u_b)/ω̂
        a = math.exp(-self.k * self.omega_hat * self.sample_time)
        target = -(self.sigma_hat + (self.omega_hat - self.nominal_gain) * u_b) / self.omega_hat
        self._u_a_next = a * self.u_a + (1.0 - a) * target
        return u_b + self.u_a

    def _after(self, y, r, raw, u):
        step = self._u_a_next - self.u_a
        if not ((raw > u and step > 0) or (raw < u and step < 0)):
            self.u_a = self._u_a_next
        self._u_history.append(u)  # [0] is now the command of T_p ago (u itself if T_p = 0)
        g, w0 = self.adaptation_gain, self.nominal_gain
        drive = np.array([self.b[0], self.b[1], 0.0]) * (
            w0 * (self.kp * self._y + self.kv * self._v) + self.omega_hat * self._u_history[0]
        )
        drive[2] = g * (self.pb[0] * self._y + self.pb[1] * self._v)
        z = self._fd @ np.array([self.x_hat[0], self.x_hat[1], self.sigma_hat]) + self._phi @ drive
        self.x_hat = z[:2]
        self.sigma_hat = min(max(float(z[2]), -self.sigma_max), self.sigma_max)
        s = self.signals
        s.sigma_hat, s.omega_hat = self.sigma_hat, self.omega_hat

    def _reset(self, y, r):
        self.x_hat = np.array([y, 0.0])
        self.omega_hat, self.sigma_hat, self.u_a = self.nominal_gain, 0.0, 0.0
        self._u_history.extend([0.0] * (self._u_history.maxlen or 0))  # at rest: no command in flight
        s = self.signals
        s.sigma_hat, s.omega_hat, s.prediction_error = 0.0, self.omega_hat, 0.0

    @property
    def gains(self):
        return [self.kp, self.kv, self.bandwidth, self.adaptation_gain]


CONTROLLER_CLASSES = {
    'p': PController,
    'pd': PDController,
    'pv': PVController,
    'lqr': LQRController,
    'mrac': MRACController,
    'pd_mrac': PDMRACController,
    'pv_mrac': PVMRACController,
    'piv': PIVController,
    'l1': L1Controller,
}
