"""The PMS5005's per-wheel closed loop, as the emulator models it: a geared DC motor driven by PWM
and the board's position/velocity PID on the quadrature-encoder count (spec §4.4, §4.5).

No sockets, no simulator: :class:`MotorModel` is the motor + gear + robot inertia seen by one
wheel, :class:`WheelServo` is the board's control law for one channel. The emulator
(:mod:`x80sv_driver.robot_emulator`) runs one servo per wheel at :data:`BOARD_PERIOD` and feeds
the motor speed to ``quad_sim.ground_sim.GroundRobotSim``.

Motor (*emulator assumptions*; the X80SV motor data sheet is not public):

* first-order speed response to the PWM duty d ∈ [−1, 1] (armature voltage = d · supply):
  ω̇ = (ω₀ · d − ω) / τ, with the no-load speed ω₀ at full duty = ``max_wheel_speed / r`` of
  ``x80sv.yaml`` (the X80 manual's "about 1 m/s" top speed: 11.8 rad/s, 1415 pulses/s) and the
  electromechanical time constant τ = :data:`MOTOR_TIME_CONSTANT` (20 ms, assumed: short
  enough that the loop with the default gains stops a 0.3 m/s wheel within 0.25 s, as the
  driver tests expect of the robot);
* the drive's current limit: the armature current ∝ d·ω₀ − ω is bounded so that
  |ω̇| ≤ ``max_wheel_acceleration / r`` of ``x80sv.yaml`` (2 m/s² at the tyre); the effective
  duty is clipped to ω/ω₀ ± (that acceleration)·τ/ω₀, so the simulator's own acceleration limit
  never has to cut in;
* static friction (Karnopp stick-slip): a wheel at rest (|ω| below :data:`STICK_SPEED`) stays at
  rest while |d| < :data:`BREAKAWAY_DUTY`; kinetic friction is neglected (it would bend the
  linear PWM → speed map).

Control law (*emulator's reading*; the firmware source and its fixed-point scales are not public):
every :data:`BOARD_PERIOD` the board's PID of each channel writes the PWM output
u = 16383 + S·(Kp·E + Kd·ΔE + Ki·∫E dt), saturated to the PWM range and the current limit, with
ΔE the change of E over :data:`SPEED_WINDOW` [pulses], ∫E in pulse·s, Ki = Ki_x100 /
:data:`KI_DIVISOR` (the API manual's ×100 scale, the driver's ``velocity_pid`` convention; the
ROS header's "÷ 10" reading is the other option) and S in PWM units per pulse:
:data:`PWM_PER_COUNT` = 20 for the velocity loop, :data:`POSITION_PWM_PER_COUNT` = 2.5 for the
position loop. Both scales are calibrated, not known: 20 makes the X80SV velocity gains (15, 0, 0)
a well-damped loop (below); an eighth of it lets the manual's factory position gains (50, 5, 0)
settle an untimed step on the count (with S = 20 they limit-cycle under the current limit) —
the position gains X80SV users quote, (500, 5, 10000), then follow timed trajectories but
overshoot untimed steps by ~70 %, so the firmware's position scale may be smaller still.

* position mode: E = reference − n [pulses], the reference being the target count or, for a
  timed command, the linear trajectory to it (spec §4.5);
* velocity mode: E = ∫(v_ref − v) dt, the accumulated error of the encoder speed v [pulses/s]
  against the commanded pulses/s — the lag behind a reference moving at the commanded speed.
  With Kd = Ki = 0 this is the incremental ("velocity-form") law u_k = u_{k−1} + S·Kp·T·(v_ref − v),
  which settles on the commanded speed without a steady error. The X80SV gains (15, 0, 0) that
  users run (and x80sv_driver sends) rule out a textbook P law on the speed error: it would
  settle at K/(1 + K) of the command, K = S'·Kp·ω₀/16384 (57 % for S' = 1 PWM unit per
  pulse/s). Zero gains leave the output neutral: no motion;
* encoder position: the loop sees the edge-timed (interpolated) position, *emulator choice*: with
  whole counts (``EmulatedPMS5005(interpolate_encoder=False)``) the P action limit-cycles by one
  count, about 1.3 % peak-to-peak speed ripple at 378 pulses/s, which a board that timestamps
  encoder edges does not show; the reported registers are whole counts either way;
* anti-windup: while the output is clipped, ∫E does not grow in the clipped direction
  (conditional integration) and, in velocity mode, E grows only up to the value that just
  reaches the limit (the reference slips instead of storing a catch-up); |E| ≤
  :data:`MAX_FOLLOWING_ERROR`;
* PWM mode: the output is the host's value, no loop; a suspended channel drives 0 % (PWM all low,
  §4.3), which brakes the wheel to rest within the current limit; its loop state is cleared.

Small-signal (current limit not reached) the velocity loop with (Kp, Kd, 0) is
τ·s² + (1 + a·S·Kd·W)·s + a·S·Kp = 0 with a = ω₀[pulses/s]/16384 and W = :data:`SPEED_WINDOW`:
(15, 0, 0) → ωn = 36 rad/s, ζ = 0.69. Ki adds a slow pole near −Ki/Kp. Measured step figures:
README and benchmarks/wheel_step_response.py.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

PWM_NEUTRAL = 16383
PWM_MAX = 32767
OUTPUT_LIMIT = PWM_NEUTRAL  # |u − neutral| ≤ 16383 (PWM 0 … 32766)
FULL_RANGE = (-OUTPUT_LIMIT, OUTPUT_LIMIT)

BOARD_PERIOD = 0.002  # s, PID update period (500 Hz; the PMS5005's rate is not published)
SPEED_WINDOW = 0.02  # s, the D term acts on the change of E over this window
PWM_PER_COUNT = 20.0  # S: PWM units per pulse of error per unit gain (velocity loop)
POSITION_PWM_PER_COUNT = 2.5  # S of the position loop
KI_DIVISOR = 100.0  # Ki = Ki_x100 / 100 (API manual, spec §4.4)
MAX_FOLLOWING_ERROR = 16384.0  # pulses, half the 15-bit register range
MOTOR_TIME_CONSTANT = 0.02  # s
BREAKAWAY_DUTY = 0.01  # |d| below this does not start a wheel at rest
STICK_SPEED = 0.02  # rad/s, below this a wheel counts as at rest

DEFAULT_VELOCITY_PID = (15, 0, 0)  # Kp, Kd, Ki_x100: what x80sv_driver sends at connect (SaxionLED X80SV)
DEFAULT_POSITION_PID = (50, 5, 0)  # the manual's factory position gains (spec §4.4)


def duty_from_pwm(value: float) -> float:
    """PWM register value 0…32767 → duty in [−1, 1]; 16383 = stop (spec §4.5)."""
    return max(-1.0, min(1.0, (value - PWM_NEUTRAL) / (PWM_NEUTRAL + 1)))


@dataclass(frozen=True)
class MotorModel:
    """Geared DC motor of one wheel: first-order speed response to the duty, plus stiction."""

    no_load_speed: float  # rad/s at the wheel, duty 1
    max_acceleration: float = math.inf  # rad/s², the drive's current (torque) limit
    time_constant: float = MOTOR_TIME_CONSTANT  # s
    breakaway_duty: float = BREAKAWAY_DUTY
    stick_speed: float = STICK_SPEED  # rad/s

    def __post_init__(self):
        for name in ('no_load_speed', 'time_constant', 'max_acceleration'):
            value = getattr(self, name)
            if not (value > 0 and (math.isfinite(value) or name == 'max_acceleration')):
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

    def __init__(
        self,
        period: float = BOARD_PERIOD,
        speed_window: float = SPEED_WINDOW,
        velocity_scale: float = PWM_PER_COUNT,
        position_scale: float = POSITION_PWM_PER_COUNT,
    ):
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f'period must be positive, got {period}')
        self.period = float(period)
        self.velocity_scale = float(velocity_scale)  # S of velocity mode [PWM per pulse]
        self.position_scale = float(position_scale)  # S of position mode
        self._window = max(1, int(round(speed_window / period)))
        self.output = float(PWM_NEUTRAL)
        self.following_error = 0.0  # E [pulses]
        self.integral = 0.0  # ∫E dt [pulse·s]
        self.saturated = False
        self._last_count: float | None = None
        self._errors: deque = deque(maxlen=self._window + 1)

    def reset(self):
        """Clear the loop state (mode change, suspend, new position target)."""
        self.following_error = 0.0
        self.integral = 0.0
        self.saturated = False
        self._errors.clear()

    def _sample(self, count: float) -> float:
        """Pulses moved since the previous tick."""
        previous = count if self._last_count is None else self._last_count
        self._last_count = count
        return count - previous

    def _error_change(self) -> tuple:
        """(ΔE, ∂ΔE/∂E): the change of E over the speed window [pulses] — the D term's input,
        Ė·:data:`SPEED_WINDOW` once the window is full."""
        if len(self._errors) < 2:
            return 0.0, 0.0
        return self._errors[-1] - self._errors[0], 1.0

    def _pid(self, scale: float, gains: Gains, limits, hold_error=None) -> float:
        """u = S·(Kp·E + Kd·ΔE + Ki·∫E dt) clipped to ``limits`` (PWM offsets from neutral, within
        ±:data:`OUTPUT_LIMIT`), with anti-windup: while clipped, ∫E does not grow in the clipped
        direction (conditional integration) and — velocity mode, ``hold_error`` = the latest
        increment of E — E grows only up to the value that just reaches the limit."""
        low, high = max(-OUTPUT_LIMIT, limits[0]), min(OUTPUT_LIMIT, limits[1])
        error = self.following_error
        change, sensitivity = self._error_change()
        integral = self.integral + error * self.period
        raw = scale * (gains.kp * error + gains.kd * change + gains.ki * integral)
        direction = 1 if raw > high else -1 if raw < low else 0
        if direction and error * direction > 0:
            integral = self.integral
        stiffness = gains.kp + gains.kd * sensitivity  # ∂(u/S)/∂E
        if direction and hold_error is not None and hold_error * direction > 0 and stiffness > 0:
            # the E' in [E − increment, E] whose output just reaches the limit
            limit = high if direction > 0 else low
            reach = error + (limit / scale - gains.kp * error - gains.kd * change - gains.ki * integral) / stiffness
            before = error - hold_error
            kept = min(max(reach, before), error) if direction > 0 else max(min(reach, before), error)
            change += (kept - error) * sensitivity
            error = self.following_error = kept
            self._errors[-1] = kept
        self.integral = integral
        raw = scale * (gains.kp * error + gains.kd * change + gains.ki * integral)
        self.saturated = bool(direction)
        self.output = PWM_NEUTRAL + max(low, min(high, raw))
        return self.output

    def velocity(self, gains: Gains, reference_speed: float, count: float, limits=FULL_RANGE) -> float:
        """Velocity mode: ``reference_speed`` [pulses/s, motor sense], ``count`` unwrapped [pulses];
        ``limits``: the output range the drive passes now (PWM offsets, see :meth:`_pid`)."""
        moved = self._sample(count)
        before = self.following_error
        self.following_error = max(
            -MAX_FOLLOWING_ERROR, min(MAX_FOLLOWING_ERROR, before + reference_speed * self.period - moved)
        )
        self._errors.append(self.following_error)
        return self._pid(self.velocity_scale, gains, limits, hold_error=self.following_error - before)

    def position(self, gains: Gains, error: float, count: float, limits=FULL_RANGE) -> float:
        """Position mode: ``error`` = reference − count [pulses]."""
        self._sample(count)
        self.following_error = float(error)
        self._errors.append(self.following_error)
        return self._pid(self.position_scale, gains, limits)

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
