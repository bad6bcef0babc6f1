"""The PMS5005's per-wheel closed loop, as the emulator models it: a geared DC motor driven by PWM
and the board's position/velocity PID on the quadrature-encoder count (spec §4.4, §4.5).

No sockets, no simulator: :class:`MotorModel` is the motor + gear + robot inertia seen by one
wheel, :class:`WheelServo` is the board's control law for one channel. The emulator
(:mod:`x80sv_driver.robot_emulator`) runs one servo per wheel at :data:`BOARD_PERIOD` and feeds
the motor speed to ``quad_sim.ground_sim.GroundRobotSim``.

Motor (*emulator assumptions*; the X80SV motor data sheet is not public):

* first-order speed response to the PWM duty d ∈ [−1, 1] (armature voltage = d · supply):
  ω̇ = (ω₀ · d − ω) / τ, with the no-load speed ω₀ at full duty = ``max_wheel_speed / r`` of
  ``x80sv.yaml`` (the X80 manual's "about 1 m/s" top speed) and τ = :data:`MOTOR_TIME_CONSTANT`;
  the simulator's ``max_wheel_acceleration`` acts on top as the drive's current (torque) limit;
* static friction (Karnopp stick-slip): a wheel at rest (|ω| below :data:`STICK_SPEED`) stays at
  rest while |d| < :data:`BREAKAWAY_DUTY`; kinetic friction is neglected (it would bend the
  linear PWM → speed map).

Control law (*emulator's reading*; the firmware source and its fixed-point scales are not public):
the board runs one PID per channel every :data:`BOARD_PERIOD` on the encoder count n [pulses]
and writes the PWM output u = 16383 + S·(Kp·E + Kd·Ė + Ki·∫E dt), saturated to 0…32767, with
S = :data:`PWM_PER_COUNT` PWM units per pulse and Ki = Ki_x100 / 100 (the API manual's scale;
the ROS header's "÷ 10" reading is the other option, :data:`KI_DIVISOR`).

* position mode: E = reference − n, the reference being the target count or, for a timed
  command, the linear trajectory to it (spec §4.5);
* velocity mode: E is the accumulated speed error E = ∫(v_ref − v) dt with v the encoder speed in
  pulses/s, i.e. the lag behind a reference that moves at the commanded pulses/s; Ė = v_ref − v.
  The P term therefore has integral action on the speed: with the X80SV gains (15, 0, 0) the
  wheel settles on the commanded speed with no steady error (a textbook P loop on the speed
  error with that Kp would settle at about 57 % of it — the gains users run on real X80SVs rule
  that reading out), and with zero gains the output stays neutral (no motion);
* Ė uses the encoder speed measured over :data:`SPEED_WINDOW` (count difference / window);
* anti-windup by conditional integration: while the output is saturated, neither E (velocity
  mode) nor ∫E grows further in the saturating direction; |E| is also bounded by
  :data:`MAX_FOLLOWING_ERROR`;
* PWM mode: u is the host's value, no loop; a suspended channel drives 0 % (PWM all low, §4.3)
  and its loop state is cleared.

With τ = 50 ms and S = 8 the loop with (15, 0, 0) is a second-order system of ωn ≈ 14 rad/s,
ζ ≈ 0.7 (small-signal, acceleration limit not binding); with the manual's factory gains
(50, 5, 0) ζ ≈ 1.7. Measured figures: test/test_wheel_servo.py and README.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

PWM_NEUTRAL = 16383
PWM_MAX = 32767
OUTPUT_LIMIT = PWM_NEUTRAL          # |u − neutral| ≤ 16383 (PWM 0 … 32766)
FULL_RANGE = (-OUTPUT_LIMIT, OUTPUT_LIMIT)

BOARD_PERIOD = 0.002                # s, PID update period (500 Hz; the PMS5005's rate is not published)
SPEED_WINDOW = 0.02                 # s, encoder speed = count difference over this window
PWM_PER_COUNT = 20.0                # S: PWM units per pulse of error per unit gain
KI_DIVISOR = 100.0                  # Ki = Ki_x100 / 100 (API manual, spec §4.4)
MAX_FOLLOWING_ERROR = 16384.0       # pulses, half the 15-bit register range
MOTOR_TIME_CONSTANT = 0.02          # s
BREAKAWAY_DUTY = 0.01               # |d| below this does not start a wheel at rest
STICK_SPEED = 0.02                  # rad/s, below this a wheel counts as at rest

DEFAULT_VELOCITY_PID = (15, 0, 0)   # Kp, Kd, Ki_x100: what x80sv_driver sends at connect (SaxionLED X80SV)
DEFAULT_POSITION_PID = (50, 5, 0)   # the manual's factory position gains (spec §4.4)


def duty_from_pwm(value: float) -> float:
    """PWM register value 0…32767 → duty in [−1, 1]; 16383 = stop (spec §4.5)."""
    return max(-1.0, min(1.0, (value - PWM_NEUTRAL) / (PWM_NEUTRAL + 1)))


@dataclass(frozen=True)
class MotorModel:
    """Geared DC motor of one wheel: first-order speed response to the duty, plus stiction."""

    no_load_speed: float                          # rad/s at the wheel, duty 1
    max_acceleration: float = math.inf            # rad/s², the drive's current (torque) limit
    time_constant: float = MOTOR_TIME_CONSTANT    # s
    breakaway_duty: float = BREAKAWAY_DUTY
    stick_speed: float = STICK_SPEED              # rad/s

    def __post_init__(self):
        for name in ('no_load_speed', 'time_constant', 'max_acceleration'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f'{name} must be positive, got {value}')

    def steady_speed(self, duty: float) -> float:
        return self.no_load_speed * duty

    def duty_limits(self, speed: float) -> tuple:
        """Duty range the current limit lets through at ``speed``: the armature current ∝ d·ω₀ − ω
        is bounded so that |ω̇| ≤ ``max_acceleration``."""
        band = self.max_acceleration * self.time_constant / self.no_load_speed
        centre = speed / self.no_load_speed
        return max(-1.0, centre - band), min(1.0, centre + band)

    def next_speed(self, speed: float, duty: float, h: float) -> float:
        """Wheel speed after ``h`` s at constant ``duty`` (exact solution of the first-order ODE),
        the effective duty being clipped by the current limit at the start of the step."""
        if abs(speed) < self.stick_speed and abs(duty) < self.breakaway_duty:
            return 0.0
        low, high = self.duty_limits(speed)
        target = self.steady_speed(max(low, min(high, duty)))
        return target + (speed - target) * math.exp(-h / self.time_constant)


@dataclass(frozen=True)
class Gains:
    """Host-set PID gains as on the wire: Kp, Kd, Ki_x100 (ids 1, 2, 3 of DID 7 sub 7/8)."""

    kp: float
    kd: float
    ki_x100: float

    @classmethod
    def from_terms(cls, terms: dict) -> 'Gains':
        return cls(float(terms.get(1, 0)), float(terms.get(2, 0)), float(terms.get(3, 0)))

    @property
    def ki(self) -> float:
        return self.ki_x100 / KI_DIVISOR


class WheelServo:
    """The board's loop for one channel: :meth:`velocity` / :meth:`position` / :meth:`pwm` / :meth:`idle`
    are called once per :attr:`period` with the channel's encoder count; each returns the PWM
    output (0…32767) and leaves it in :attr:`output`."""

    def __init__(self, period: float = BOARD_PERIOD, speed_window: float = SPEED_WINDOW,
                 scale: float = PWM_PER_COUNT):
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f'period must be positive, got {period}')
        self.period = float(period)
        self.scale = float(scale)
        self._window = max(1, int(round(speed_window / period)))
        self.output = float(PWM_NEUTRAL)
        self.following_error = 0.0      # E [pulses]
        self.integral = 0.0             # ∫E dt [pulse·s]
        self.saturated = False
        self._counts: deque = deque(maxlen=self._window + 1)
        self._errors: deque = deque(maxlen=self._window + 1)

    def reset(self):
        """Clear the loop state (mode change, suspend, new position target)."""
        self.following_error = 0.0
        self.integral = 0.0
        self.saturated = False
        self._errors.clear()

    def encoder_speed(self) -> float:
        """Encoder speed over the measurement window [pulses/s] (0 until two samples exist)."""
        if len(self._counts) < 2:
            return 0.0
        return (self._counts[-1] - self._counts[0]) / ((len(self._counts) - 1) * self.period)

    def _sample(self, count: float) -> int:
        previous = self._counts[-1] if self._counts else count
        self._counts.append(count)
        return count - previous

    def _error_change(self) -> float:
        """ΔE over the speed window [pulses per window] — the D term's input."""
        return self._errors[-1] - self._errors[0] if len(self._errors) >= 2 else 0.0

    def _pid(self, gains: Gains, error: float, change: float, limits, hold_error=None) -> float:
        """u = S·(Kp·E + Kd·ΔE + Ki·∫E) clipped to ``limits`` (PWM offsets from neutral, within
        ±:data:`OUTPUT_LIMIT`), with anti-windup: while clipped, ∫E does not grow in the clipped
        direction (conditional integration) and — velocity mode, ``hold_error`` = the latest
        increment of E — E grows only up to the value that just reaches the limit."""
        low, high = max(-OUTPUT_LIMIT, limits[0]), min(OUTPUT_LIMIT, limits[1])
        integral = self.integral + error * self.period
        raw = self.scale * (gains.kp * error + gains.kd * change + gains.ki * integral)
        direction = 1 if raw > high else -1 if raw < low else 0
        if direction and error * direction > 0:
            integral = self.integral
        if direction and hold_error is not None and hold_error * direction > 0 and gains.kp > 0:
            limit = high if direction > 0 else low
            before = error - hold_error
            reach = (limit / self.scale - gains.kd * (change - hold_error) - gains.ki * integral) / gains.kp
            kept = min(max(reach, before), error) if direction > 0 else max(min(reach, before), error)
            change -= error - kept
            error = self.following_error = kept
        self.integral = integral
        raw = self.scale * (gains.kp * error + gains.kd * change + gains.ki * integral)
        self.saturated = bool(direction)
        self.output = PWM_NEUTRAL + max(low, min(high, raw))
        return self.output

    def velocity(self, gains: Gains, reference_speed: float, count: float, limits=FULL_RANGE) -> float:
        """Velocity mode: ``reference_speed`` [pulses/s, motor sense], ``count`` unwrapped [pulses];
        ``limits``: the output range the drive passes now (PWM offsets, see :meth:`_pid`)."""
        moved = self._sample(count)
        increment = reference_speed * self.period - moved
        before = self.following_error
        self.following_error = max(-MAX_FOLLOWING_ERROR, min(MAX_FOLLOWING_ERROR, before + increment))
        self._errors.append(self.following_error)
        increment = self.following_error - before
        value = self._pid(gains, self.following_error, self._error_change(), limits, hold_error=increment)
        self._errors[-1] = self.following_error
        return value

    def position(self, gains: Gains, error: float, count: float, limits=FULL_RANGE) -> float:
        """Position mode: ``error`` = reference − count [pulses]."""
        self._sample(count)
        self.following_error = float(error)
        self._errors.append(self.following_error)
        return self._pid(gains, self.following_error, self._error_change(), limits)

    def pwm(self, value: float, count: float) -> float:
        """PWM mode: the host's value, open loop."""
        self._sample(count)
        self.reset()
        self.output = float(max(0, min(PWM_MAX, value)))
        return self.output

    def idle(self, count: float) -> float:
        """Suspended channel: 0 % drive, loop cleared."""
        self._sample(count)
        self.reset()
        self.output = float(PWM_NEUTRAL)
        return self.output
