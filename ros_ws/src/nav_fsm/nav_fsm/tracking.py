"""Tracking the planning input u_m = (u1, u2) with the unicycle (§3.1.2.2.6, Figure 3.14).

* :class:`HeadingPidTracker` — φ_g = atan2(u2, u1) (3.33), ω = PID(φ_g − φ) (3.34), v = ‖u_m‖
  (3.35);
* :class:`LookAheadTracker` — the point x_n = x + k(cos φ, sin φ) (3.36) is driven exactly,
  ẋ_n = u_m: [v, kω]ᵀ = R(−φ) u_m from (3.37)–(3.38).

Both return (v, ω) limited by :func:`limit_twist` to the robot's linear, angular and wheel speeds.
"""

from __future__ import annotations

import math

import numpy as np

from .geometry import saturate, wrap_angle
from .pid import PID

HEADING_PID = 'heading_pid'
LOOK_AHEAD = 'look_ahead'
TRACKING_METHODS = (HEADING_PID, LOOK_AHEAD)


def limit_twist(
    v: float,
    omega: float,
    max_linear_speed: float,
    max_angular_speed: float,
    max_wheel_speed: float = math.inf,
    wheel_separation: float = 0.0,
):
    """Clip ω and v to their limits, then lower |v| until neither tyre exceeds ``max_wheel_speed``
    (|v| + |ω|L/2 ≤ v_wheel, from (3.3)): the turn is kept, the forward speed gives way."""
    omega = saturate(omega, max_angular_speed)
    turn = abs(omega) * wheel_separation / 2.0
    if turn > max_wheel_speed:
        omega = math.copysign(2.0 * max_wheel_speed / wheel_separation, omega) if wheel_separation > 0 else omega
        turn = max_wheel_speed
    v = saturate(v, min(max_linear_speed, max_wheel_speed - turn))
    return v, omega


class HeadingPidTracker:
    """(3.33)–(3.35). With ``slow_when_turning`` (default) v = ‖u_m‖·max(cos e, 0): a unicycle
    heading away from u_m first turns, instead of driving at full speed the wrong way (the
    dissertation's v = ‖u_m‖ is the case of a small heading error)."""

    method = HEADING_PID

    def __init__(
        self,
        kp: float = 5.0,
        ki: float = 0.01,
        kd: float = 0.1,
        integral_limit: float = 1.0,
        slow_when_turning: bool = True,
    ):
        self.pid = PID(kp, ki, kd, integral_limit)
        self.slow_when_turning = slow_when_turning

    def reset(self):
        self.pid.reset()

    def control_point(self, pose):
        """The point the planner moves: the centre (x, y)."""
        return (float(pose[0]), float(pose[1]))

    def track(self, u, pose, dt: float):
        speed = math.hypot(u[0], u[1])  # (3.35)
        if speed < 1e-12:
            return 0.0, 0.0
        error = wrap_angle(math.atan2(u[1], u[0]) - pose[2])  # (3.33), wrapped as (3.7)
        omega = self.pid(error, dt)  # (3.34)
        v = speed * max(math.cos(error), 0.0) if self.slow_when_turning else speed
        return v, omega


class LookAheadTracker:
    """(3.36)–(3.38): v = u1 cos φ + u2 sin φ, ω = (−u1 sin φ + u2 cos φ)/k."""

    method = LOOK_AHEAD

    def __init__(self, look_ahead: float = 0.1):
        if not look_ahead > 0:
            raise ValueError(f'the look-ahead distance k must be > 0, got {look_ahead}')
        self.k = float(look_ahead)

    def reset(self):
        pass

    def control_point(self, pose):
        """x_n = x + k cos φ, y_n = y + k sin φ (3.36)."""
        return (pose[0] + self.k * math.cos(pose[2]), pose[1] + self.k * math.sin(pose[2]))

    def track(self, u, pose, dt: float):
        c, s = math.cos(pose[2]), math.sin(pose[2])
        v = c * u[0] + s * u[1]
        omega = (-s * u[0] + c * u[1]) / self.k
        return v, omega


def make_tracker(method: str, **gains):
    if method == HEADING_PID:
        return HeadingPidTracker(
            gains.get('kp', 5.0),
            gains.get('ki', 0.01),
            gains.get('kd', 0.1),
            gains.get('integral_limit', 1.0),
            gains.get('slow_when_turning', True),
        )
    if method == LOOK_AHEAD:
        return LookAheadTracker(gains.get('look_ahead', 0.1))
    raise ValueError(f'tracking method must be one of {TRACKING_METHODS}, got {method!r}')


def approach_speed_limit(pose, v: float, points, body_radius: float, stop_clearance: float, gain: float) -> float:
    """A safety layer under the behaviours (not in the dissertation): limit the speed at which the
    footprint closes on any obstacle point to ``gain``·(clearance − ``stop_clearance``), so that no
    blend of vectors or tracking transient can drive the robot into an obstacle it has seen.
    Turning on the spot is never limited (the footprint is a circle about the axle centre)."""
    if v == 0.0 or len(points) == 0:
        return v
    heading = (math.cos(pose[2]), math.sin(pose[2]))
    if v < 0:
        heading = (-heading[0], -heading[1])
    ex, ey = points[:, 0] - pose[0], points[:, 1] - pose[1]
    distance = np.maximum(np.hypot(ex, ey), 1e-9)
    closing = (ex * heading[0] + ey * heading[1]) / distance  # cos of bearing to the point
    approaching = closing > 1e-6
    if not np.any(approaching):
        return v
    margin = np.maximum(distance[approaching] - body_radius - stop_clearance, 0.0)
    limit = float((gain * margin / closing[approaching]).min())
    return math.copysign(min(abs(v), limit), v)
