"""Fixed-step simulation of the X80SV differential-drive robot in a 2-D world.

Per integration step ``h`` (default 1 ms), with inputs sampled and held over the step:

1. the held wheel-speed targets pass through the actuator :class:`TransportDelay`;
2. each wheel's speed slews towards its delayed target within the acceleration limit and stays
   within the speed limit (the PMS5005 runs one velocity loop per motor);
3. the ground speeds (wheel speed × (1 − slip + noise)) give (v, ω) by (3.1)/(3.3) and the pose
   advances along the exact arc of (3.2);
4. a move that would push the footprint circle further into a wall or obstacle is refused and
   the wheels stall (the robot stops at the contact; turning in place and backing off remain
   possible); contact sets :attr:`collided` and counts a collision on its rising edge.

Sensor outputs (:meth:`sensed_state`, :meth:`range_readings`) are taken at ``t − sensor_delay``
from a delayed copy of the state, so odometry, encoders and ranges are consistently late.
Noise is seeded: a run is fully deterministic for a given seed and call sequence; the motion
noise has its own generator, so reading the sensors more or less often never changes the path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .range_sensors import RangeSensorArray
from robot_common.robot_config import RobotConfig, load_robot_config
from robot_common.validation import require_number, require_numbers
from .transport_delay import ActuatorSensorDelays, TransportDelay
from .unicycle import (
    encoder_count,
    integrate_unicycle,
    saturate_wheel_speeds,
    twist_from_wheel_speeds,
    wheel_speeds_from_twist,
    wrap_angle,
    wrap_encoder,
)
from .world import World


@dataclass(frozen=True)
class GroundObservation:
    """What the robot's own sensors report, ``sensor_delay`` late."""

    time: float  # the time the observation refers to (t − sensor_delay)
    pose: tuple  # x, y [m], yaw [rad, wrapped to [-π, π)]
    velocity: tuple  # v [m/s], ω [rad/s]
    wheel_angles: tuple  # left, right [rad]
    wheel_speeds: tuple  # left, right [rad/s]
    encoder_counts: tuple  # left, right, unwrapped counts


_CONTACT_TOLERANCE = 1e-6  # m: a footprint this close to an edge counts as touching


class GroundRobotSim(ActuatorSensorDelays):
    """The ground robot: kinematics, limits, encoders, collisions and range sensors."""

    def __init__(
        self,
        world: World | None = None,
        config: RobotConfig | None = None,
        start=(0.0, 0.0, 0.0),
        actuator_delay: float = 0.0,
        sensor_delay: float = 0.0,
        noise_std: float = 0.0,
        seed: int = 0,
        step: float = 0.001,
        *,
        slip: float = 0.0,
        noise_period: float = 0.1,
        sensor_noise: bool = True,
        max_delay: float = 10.0,
        start_time: float = 0.0,
    ):
        """``noise_std``: standard deviation of the relative wheel ground-speed error (slip
        variation), redrawn every ``noise_period`` s; ``slip``: constant fraction of wheel speed
        lost at the ground; ``sensor_noise``: add each range sensor's configured noise."""
        self.world = world if world is not None else World()
        self.config = config if config is not None else load_robot_config()
        self.step = require_number('step', step, 0.0, low_open=True, unit='seconds')
        self.noise_std, self.noise_period = require_numbers({'noise_std': noise_std, 'noise_period': noise_period}, 0.0)
        if not (math.isfinite(slip) and 0.0 <= slip < 1.0):
            raise ValueError(f'slip must be in [0, 1), got {slip}')
        if len(start) != 3 or not all(math.isfinite(float(v)) for v in start):
            raise ValueError(f'start must be [x, y, yaw] (finite), got {start!r}')
        self.slip = float(slip)
        motion_seed, sensor_seed = np.random.SeedSequence(seed).spawn(2)
        self._motion_rng = np.random.default_rng(motion_seed)
        self.sensors = RangeSensorArray(
            self.config.sensors, self.world, rng=np.random.default_rng(sensor_seed) if sensor_noise else None
        )

        self._time = float(start_time)
        self._x, self._y, self._yaw = (float(v) for v in start)  # yaw kept unwrapped
        self._angle = [0.0, 0.0]
        self._speed = [0.0, 0.0]
        self._target = (0.0, 0.0)
        self._v = 0.0
        self._omega = 0.0
        self._ground_factor = (1.0 - self.slip, 1.0 - self.slip)
        self._next_noise = self._time

        r = self.config.wheel_radius
        self._r, self._L = r, self.config.wheel_separation
        self._max_speed = self.config.max_wheel_speed / r
        self._max_accel = self.config.max_wheel_acceleration / r
        self._radius = self.config.footprint_radius
        self._free = self.world.signed_clearance(self._x, self._y) - self._radius
        self._travel = 0.0
        self._known_clearance: float | None = self._free + self._radius  # signed clearance of the current pose
        self._collided = self._free < _CONTACT_TOLERANCE
        self.collision_count = 1 if self._collided else 0
        self.refused_commands = 0

        self._actuator = TransportDelay(actuator_delay, np.zeros(2), max_delay, 'actuator_delay')
        self._sensor = TransportDelay(sensor_delay, self._state_vector(), max_delay, 'sensor_delay')
        self._sensor.push(self._time, self._state_vector())

    # ------------------------------------------------------------------ inputs
    def set_command(self, v: float, omega: float):
        """Command (v, ω) [m/s, rad/s], clipped to the robot's limits and mapped to wheel speeds by
        (3.3); held until the next command. A non-finite command raises ``ValueError``."""
        v, omega = float(v), float(omega)
        if not (math.isfinite(v) and math.isfinite(omega)):
            self.refused_commands += 1
            raise ValueError(f'non-finite command v={v}, omega={omega}')
        v = max(-self.config.max_linear_speed, min(self.config.max_linear_speed, v))
        omega = max(-self.config.max_angular_speed, min(self.config.max_angular_speed, omega))
        left, right = wheel_speeds_from_twist(v, omega, self._r, self._L)
        self._target = saturate_wheel_speeds(left, right, self._max_speed)

    def set_wheel_speed_targets(self, left: float, right: float):
        """Command wheel speeds [rad/s] directly (saturated together to the speed limit)."""
        left, right = float(left), float(right)
        if not (math.isfinite(left) and math.isfinite(right)):
            self.refused_commands += 1
            raise ValueError(f'non-finite wheel speeds {left}, {right}')
        self._target = saturate_wheel_speeds(left, right, self._max_speed)

    @property
    def sensor_noise(self) -> bool:
        """Whether range readings carry the sensors' configured noise."""
        return self.sensors.rng is not None

    # ------------------------------------------------------------------ integration
    def advance(self, dt: float):
        """Advance simulated time by ``dt`` seconds in fixed steps (a shorter last step if needed)."""
        if not (math.isfinite(dt) and dt >= 0):
            raise ValueError(f'dt must be finite and >= 0, got {dt}')
        n = int(dt / self.step + 1e-9)
        for _ in range(n):
            self._step(self.step)
        rest = dt - n * self.step
        if rest > 1e-12:
            self._step(rest)

    def _step(self, h: float):
        t = self._time
        self._actuator.push(t, np.array(self._target))
        target = self._actuator.sample(t)
        max_dv = self._max_accel * h
        speeds = []
        for current, goal in zip(self._speed, (float(target[0]), float(target[1]))):
            goal = max(-self._max_speed, min(self._max_speed, goal))
            speeds.append(current + max(-max_dv, min(max_dv, goal - current)))
        if self.noise_std > 0.0 and t >= self._next_noise - 1e-12:
            noise = self._motion_rng.standard_normal(2) * self.noise_std
            self._ground_factor = (1.0 - self.slip + float(noise[0]), 1.0 - self.slip + float(noise[1]))
            self._next_noise = t + self.noise_period
        v, omega = twist_from_wheel_speeds(
            speeds[0] * self._ground_factor[0], speeds[1] * self._ground_factor[1], self._r, self._L
        )
        x, y, yaw = integrate_unicycle((self._x, self._y, self._yaw), v, omega, h)
        fraction = self._admit(x, y)
        if fraction == 1.0:
            self._x, self._y, self._yaw = x, y, yaw
            self._speed = speeds
            self._angle[0] += speeds[0] * h
            self._angle[1] += speeds[1] * h
            self._v, self._omega = v, omega
        else:  # stopped at the contact point; the wheels stall
            self._x += fraction * (x - self._x)
            self._y += fraction * (y - self._y)
            self._yaw += fraction * (yaw - self._yaw)
            self._angle[0] += fraction * speeds[0] * h
            self._angle[1] += fraction * speeds[1] * h
            self._speed = [0.0, 0.0]
            self._v = self._omega = 0.0
        self._time = t + h
        self._sensor.push(self._time, self._state_vector())

    def _admit(self, x: float, y: float) -> float:
        """Collision check of the footprint moving to (x, y): the fraction of the move allowed.

        Clearance is 1-Lipschitz in position, so while the distance travelled since the last
        exact check is below the free margin no contact is possible and no check is needed.
        A move that goes deeper into contact is cut at the contact point (linear estimate).
        """
        self._travel += math.hypot(x - self._x, y - self._y)
        if self._travel < self._free:
            self._known_clearance = None  # only a lower bound is known now
            return 1.0
        self._travel = 0.0
        clearance = self.world.signed_clearance(x, y)
        fraction = 1.0
        if clearance < self._radius:
            before = self._known_clearance
            if before is None:
                before = self.world.signed_clearance(self._x, self._y)
            if clearance < before - 1e-12:  # going deeper: stop where the circle touches
                fraction = min(1.0, max(0.0, (before - self._radius) / (before - clearance))) * (1.0 - 1e-9)
                clearance = before + fraction * (clearance - before)
        contact = clearance < self._radius + _CONTACT_TOLERANCE
        if contact and not self._collided:
            self.collision_count += 1
        self._collided = contact
        self._free = clearance - self._radius
        self._known_clearance = clearance
        return fraction

    def _state_vector(self) -> np.ndarray:
        return np.array(
            [
                self._x,
                self._y,
                self._yaw,
                self._v,
                self._omega,
                self._angle[0],
                self._angle[1],
                self._speed[0],
                self._speed[1],
            ]
        )

    # ------------------------------------------------------------------ true state (now)
    @property
    def time(self) -> float:
        return self._time

    @property
    def pose(self) -> tuple:
        """(x, y, yaw) now; yaw wrapped to [-π, π)."""
        return self._x, self._y, wrap_angle(self._yaw)

    @property
    def heading(self) -> float:
        """Unwrapped yaw [rad] (accumulated turning)."""
        return self._yaw

    @property
    def velocity(self) -> tuple:
        """(v, ω) over the last step [m/s, rad/s]."""
        return self._v, self._omega

    @property
    def wheel_angles(self) -> tuple:
        return tuple(self._angle)

    @property
    def wheel_speeds(self) -> tuple:
        return tuple(self._speed)

    @property
    def wheel_speed_targets(self) -> tuple:
        return tuple(self._target)

    @property
    def encoder_counts(self) -> tuple:
        """Unwrapped quadrature counts (left, right): ⌊θ·N/2π⌋."""
        n = self.config.encoder_counts_per_rev
        return encoder_count(self._angle[0], n), encoder_count(self._angle[1], n)

    @property
    def encoder_positions(self) -> tuple:
        """The hardware position registers, modulo ``encoder_wrap``."""
        return tuple(wrap_encoder(c, self.config.encoder_wrap) for c in self.encoder_counts)

    @property
    def collided(self) -> bool:
        """Whether the footprint touches a wall or obstacle now."""
        return self._collided

    @property
    def clearance(self) -> float:
        """Signed distance from the footprint circle to the nearest wall/obstacle edge."""
        return self.world.signed_clearance(self._x, self._y) - self._radius

    # ------------------------------------------------------------------ sensed state (delayed)
    def sensed_state(self) -> GroundObservation:
        s = self._sensor.sample(self._time)
        n = self.config.encoder_counts_per_rev
        return GroundObservation(
            time=self._time - self._sensor.delay,
            pose=(float(s[0]), float(s[1]), wrap_angle(float(s[2]))),
            velocity=(float(s[3]), float(s[4])),
            wheel_angles=(float(s[5]), float(s[6])),
            wheel_speeds=(float(s[7]), float(s[8])),
            encoder_counts=(encoder_count(float(s[5]), n), encoder_count(float(s[6]), n)),
        )

    def range_readings(self) -> dict:
        """frame_id → range [m] at the pose of ``t − sensor_delay`` (REP 117 special values)."""
        s = self._sensor.sample(self._time)
        return dict(zip(self.sensors.frame_ids, self.sensors.read((s[0], s[1], s[2]))))
