"""Differential-drive (3.1) and unicycle (3.2) kinematics, the wheel-speed mapping (3.3),
wheel speed/acceleration limits and encoder quantisation.

Poses are ``(x, y, yaw)`` in the world frame (REP 103: x forward, y left, yaw counter-clockwise);
wheel speeds are in rad/s, positive forward.
"""

from __future__ import annotations

import math
from robot_common.angles import wrap_angle  # noqa: F401 (re-exported)


def wheel_speeds_from_twist(v: float, omega: float, wheel_radius: float, wheel_separation: float):
    """(3.3): ω_r = (2v + ωL)/(2R), ω_l = (2v − ωL)/(2R). Returns ``(left, right)`` [rad/s]."""
    right = (2.0 * v + omega * wheel_separation) / (2.0 * wheel_radius)
    left = (2.0 * v - omega * wheel_separation) / (2.0 * wheel_radius)
    return left, right


def twist_from_wheel_speeds(left: float, right: float, wheel_radius: float, wheel_separation: float):
    """Inverse of (3.3), read off (3.1): v = R(ω_r + ω_l)/2, ω = R(ω_r − ω_l)/L."""
    v = wheel_radius * (right + left) / 2.0
    omega = wheel_radius * (right - left) / wheel_separation
    return v, omega


def integrate_unicycle(pose, v: float, omega: float, dt: float):
    """Exact solution of (3.2) for constant ``v``, ``omega`` over ``dt``: a circular arc.

    x' = x + (v/ω)(sin(φ+ωdt) − sin φ), y' = y − (v/ω)(cos(φ+ωdt) − cos φ), φ' = φ + ωdt;
    for |ω dt| → 0 the chord form with sinc keeps full precision. The returned yaw is not wrapped.
    """
    x, y, yaw = pose
    dyaw = omega * dt
    if abs(dyaw) < 1e-6:
        # chord of length v·dt·sinc(dyaw/2) at the mid-heading (series to 2nd order)
        chord = v * dt * (1.0 - dyaw * dyaw / 24.0)
    else:
        chord = 2.0 * v / omega * math.sin(dyaw / 2.0)
    heading = yaw + dyaw / 2.0
    return x + chord * math.cos(heading), y + chord * math.sin(heading), yaw + dyaw


def integrate_differential_drive(
    pose, left: float, right: float, wheel_radius: float, wheel_separation: float, dt: float
):
    """(3.1) for constant wheel speeds over ``dt`` (exact arc, via the mapping (3.3))."""
    v, omega = twist_from_wheel_speeds(left, right, wheel_radius, wheel_separation)
    return integrate_unicycle(pose, v, omega, dt)


def saturate_wheel_speeds(left: float, right: float, max_speed: float):
    """Scale both wheel speeds by the same factor so that neither exceeds ``max_speed``.

    A common scale keeps the commanded curvature ω/v, so an over-fast turn is slowed rather than
    bent into another path.
    """
    peak = max(abs(left), abs(right))
    if peak <= max_speed:
        return left, right
    scale = max_speed / peak
    return left * scale, right * scale


def slew_limit(current: float, target: float, max_rate: float, dt: float) -> float:
    """Move ``current`` towards ``target`` by at most ``max_rate·dt`` (acceleration limit)."""
    step = max_rate * dt
    delta = target - current
    if delta > step:
        return current + step
    if delta < -step:
        return current - step
    return target


def encoder_count(angle: float, counts_per_rev: int) -> int:
    """Quadrature count of a wheel turned by ``angle`` [rad] from a count edge: ⌊θ·N/2π⌋."""
    return math.floor(angle * counts_per_rev / (2.0 * math.pi) + 1e-9)


def wrap_encoder(count: int, wrap: int) -> int:
    """The hardware position register, which counts modulo ``wrap`` (X80SV: 15 bits, 32768)."""
    return count % wrap
