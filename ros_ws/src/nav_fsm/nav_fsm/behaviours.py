"""Individual unicycle behaviours of §3.1.2.1 (move to a point, to a pose, follow a line, follow a
circle / pursue a moving point), each a control law u = (v, ω) for the unicycle (3.2).

Every behaviour has ``command(pose, t, dt) -> (v, omega)``; ``pose = (x, y, phi)``, ``t`` the time
and ``dt`` the sample time (used by the behaviours with an integrator). No speed limits are applied
unless given (the dissertation's simulations of §6.1 have none).
"""

from __future__ import annotations

import math
from typing import Callable

from .geometry import saturate, wrap_angle
from .pid import PID


class MoveToPoint:
    """Drive to (x_g, y_g): ω = K_h e' (3.5)–(3.8) with the wrapped heading error (3.7), and
    v = K_v ‖x_g − x‖ (3.9)."""

    def __init__(
        self,
        goal,
        k_v: float = 0.5,
        k_h: float = 4.0,
        max_linear_speed: float = math.inf,
        max_angular_speed: float = math.inf,
    ):
        if not (k_v > 0 and k_h > 0):
            raise ValueError(f'move to point needs K_v > 0 and K_h > 0, got K_v={k_v}, K_h={k_h}')
        self.goal = (float(goal[0]), float(goal[1]))
        self.k_v, self.k_h = float(k_v), float(k_h)
        self.max_linear_speed, self.max_angular_speed = max_linear_speed, max_angular_speed

    def command(self, pose, t: float = 0.0, dt: float = 0.0):
        dx, dy = self.goal[0] - pose[0], self.goal[1] - pose[1]
        heading_goal = math.atan2(dy, dx)  # (3.5)
        error = wrap_angle(heading_goal - pose[2])  # (3.6), (3.7)
        omega = self.k_h * error  # (3.8)
        v = self.k_v * math.hypot(dx, dy)  # (3.9)
        return saturate(v, self.max_linear_speed), saturate(omega, self.max_angular_speed)


def check_pose_gains(k_rho: float, k_alpha: float, k_beta: float):
    """The stability conditions of the closed loop (3.14): K_ρ > 0, K_β < 0, K_α − K_ρ > 0."""
    problems = []
    if not k_rho > 0:
        problems.append(f'K_rho = {k_rho} must be > 0')
    if not k_beta < 0:
        problems.append(f'K_beta = {k_beta} must be < 0')
    if not k_alpha - k_rho > 0:
        problems.append(f'K_alpha - K_rho = {k_alpha - k_rho} must be > 0')
    if problems:
        raise ValueError('move to pose gains violate the stability conditions of (3.14): ' + '; '.join(problems))


def polar_coordinates(pose, goal):
    """(ρ, α, β) of (3.11) for the goal pose (x_g, y_g, φ_g).

    The dissertation writes (3.11) with the goal frame at the origin (β = −φ − α, φ measured from
    the goal heading); here the robot heading relative to the goal heading is φ − φ_g, so
    β = −(φ − φ_g) − α. Angles are wrapped to (−π, π].
    """
    dx, dy = goal[0] - pose[0], goal[1] - pose[1]
    rho = math.hypot(dx, dy)
    alpha = wrap_angle(math.atan2(dy, dx) - pose[2])
    beta = wrap_angle(-(pose[2] - goal[2]) - alpha)
    return rho, alpha, beta


class MoveToPose:
    """Drive to the pose (x_g, y_g, φ_g) with the polar control law v = K_ρ ρ, ω = K_α α + K_β β
    (3.11)–(3.13), valid while the goal is in front, α ∈ (−π/2, π/2] (3.12).

    Goal behind the robot (α outside that interval at the start): the robot drives backwards.
    Driving backwards is driving forwards with the heading φ + π; the law is applied in that
    reversed frame and v negated, which is the "negate v and ω" of §3.1.2.1.2 written so that the
    reversed system is again (3.12) and (3.14) holds. As in the dissertation, the sign of v is fixed
    by the initial α and kept until :meth:`reset`. Within ``rho_min`` of the goal the robot stops.
    """

    def __init__(
        self,
        goal,
        k_rho: float = 3.0,
        k_alpha: float = 8.0,
        k_beta: float = -3.0,
        max_linear_speed: float = math.inf,
        max_angular_speed: float = math.inf,
        rho_min: float = 1e-6,
    ):
        check_pose_gains(k_rho, k_alpha, k_beta)
        self.rho_min = float(rho_min)
        self.goal = (float(goal[0]), float(goal[1]), float(goal[2]))
        self.k_rho, self.k_alpha, self.k_beta = float(k_rho), float(k_alpha), float(k_beta)
        self.max_linear_speed, self.max_angular_speed = max_linear_speed, max_angular_speed
        self.direction: int | None = None

    def reset(self):
        self.direction = None

    def command(self, pose, t: float = 0.0, dt: float = 0.0):
        if self.direction is None:
            _, alpha, _ = polar_coordinates(pose, self.goal)
            # the tolerance keeps a goal exactly abeam (α = π/2 up to rounding) in front, as (3.12) says
            self.direction = 1 if -math.pi / 2 < alpha <= math.pi / 2 + 1e-9 else -1
        if self.direction > 0:
            rho, alpha, beta = polar_coordinates(pose, self.goal)
        else:
            flipped_pose = (pose[0], pose[1], pose[2] + math.pi)
            flipped_goal = (self.goal[0], self.goal[1], self.goal[2] + math.pi)
            rho, alpha, beta = polar_coordinates(flipped_pose, flipped_goal)
        if rho < self.rho_min:
            # at the goal α = atan2(0, 0) is undefined: rounding noise would steer the robot
            return 0.0, 0.0
        v = self.direction * self.k_rho * rho  # (3.13)
        omega = self.k_alpha * alpha + self.k_beta * beta
        return saturate(v, self.max_linear_speed), saturate(omega, self.max_angular_speed)


class FollowLine:
    """Follow the line a x + b y + c = 0 at constant speed (3.15)–(3.19).

    d = (a, b, c)·(x, y, 1)/√(a² + b²) (3.15) is positive to the left of the line's direction
    (b, −a), whose angle is φ_g = atan2(−a, b) (3.17, with the quadrant resolved);
    ω = −K_d d + K_h (φ_g − φ) (3.19), the heading error wrapped as in (3.7).
    """

    def __init__(
        self, line, speed: float = 1.0, k_d: float = 0.5, k_h: float = 1.0, max_angular_speed: float = math.inf
    ):
        a, b, c = (float(v) for v in line)
        norm = math.hypot(a, b)
        if norm == 0:
            raise ValueError('a line needs (a, b) != (0, 0)')
        if not (k_d > 0 and k_h > 0):
            raise ValueError(f'follow line needs K_d > 0 and K_h > 0 (3.16), (3.18), got {k_d}, {k_h}')
        self.line = (a / norm, b / norm, c / norm)
        self.speed, self.k_d, self.k_h = float(speed), float(k_d), float(k_h)
        self.heading = math.atan2(-a, b)  # (3.17)
        self.max_angular_speed = max_angular_speed

    def distance(self, pose) -> float:
        a, b, c = self.line
        return a * pose[0] + b * pose[1] + c  # (3.15)

    def command(self, pose, t: float = 0.0, dt: float = 0.0):
        alpha_d = -self.k_d * self.distance(pose)  # (3.16)
        alpha_h = self.k_h * wrap_angle(self.heading - pose[2])  # (3.18)
        return self.speed, saturate(alpha_d + alpha_h, self.max_angular_speed)  # (3.19)


def circle_trajectory(radius: float = 1.0, frequency: float = 0.2, center=(0.0, 0.0), phase: float = 0.0):
    """A pursuit point moving around a circle: t -> (x, y), counter-clockwise at ``frequency`` Hz."""
    w = 2 * math.pi * frequency

    def point(t: float):
        return (center[0] + radius * math.cos(w * t + phase), center[1] + radius * math.sin(w * t + phase))

    return point


class PursuePoint:
    """Follow a moving pursuit point at the distance d_l behind it (3.20)–(3.21): the speed from the
    PI loop v = K_P e + K_I ∫e on e = ‖x_g − x‖ − d_l, the heading from (3.5) with (3.18)."""

    def __init__(
        self,
        target: Callable[[float], tuple],
        distance: float = 0.0,
        k_h: float = 5.0,
        k_p: float = 1.0,
        k_i: float = 0.5,
        max_linear_speed: float = math.inf,
        max_angular_speed: float = math.inf,
    ):
        if not k_h > 0:
            raise ValueError(f'pursuit needs K_h > 0, got {k_h}')
        if not distance >= 0:
            raise ValueError(f'the following distance must be >= 0, got {distance}')
        self.target, self.distance, self.k_h = target, float(distance), float(k_h)
        self.speed_loop = PID(k_p, k_i, 0.0)
        self.max_linear_speed, self.max_angular_speed = max_linear_speed, max_angular_speed

    def following_error(self, pose, t: float) -> float:
        gx, gy = self.target(t)
        return math.hypot(gx - pose[0], gy - pose[1]) - self.distance  # (3.20)

    def command(self, pose, t: float = 0.0, dt: float = 0.0):
        gx, gy = self.target(t)
        error = math.hypot(gx - pose[0], gy - pose[1]) - self.distance
        v = self.speed_loop(error, dt)  # (3.21)
        omega = self.k_h * wrap_angle(math.atan2(gy - pose[1], gx - pose[0]) - pose[2])
        return saturate(v, self.max_linear_speed), saturate(omega, self.max_angular_speed)


class FollowCircle(PursuePoint):
    """Follow a circle by pursuing a point that moves around it (§3.1.2.1.5, Figure 6.4)."""

    def __init__(self, radius: float = 1.0, frequency: float = 0.2, center=(0.0, 0.0), distance: float = 0.0, **kwargs):
        super().__init__(circle_trajectory(radius, frequency, center), distance, **kwargs)
        self.radius, self.frequency, self.center = float(radius), float(frequency), tuple(center)
