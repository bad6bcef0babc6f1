"""Angle and quaternion helpers with one convention for the whole workspace.

Quaternions are ``(x, y, z, w)`` tuples, as geometry_msgs/Quaternion orders its fields. Euler
angles are REP 103's: roll about x, pitch about y, yaw about z, composed as
R = Rz(yaw) · Ry(pitch) · Rx(roll) (fixed axes x, y, z; the same rotation as intrinsic z-y'-x'',
and URDF's ``rpy``; dissertation eq. 3.57).
"""

from __future__ import annotations

import math

Quaternion = tuple[float, float, float, float]


def wrap_angle(angle: float) -> float:
    """``angle`` wrapped to [-π, π): the heading error of dissertation eq. 3.7.

    Returns the representative of ``angle`` modulo 2π in [-π, π); a non-finite input gives NaN.
    """
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def quaternion_from_euler(roll: float, pitch: float, yaw: float) -> Quaternion:
    """The unit quaternion (x, y, z, w) of R = Rz(yaw) Ry(pitch) Rx(roll) (eq. 3.57, URDF rpy)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


def yaw_to_quaternion(yaw: float) -> Quaternion:
    """The unit quaternion (x, y, z, w) of a rotation by ``yaw`` about z."""
    return 0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0)


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """The yaw (rotation about z, in (-π, π]) of the unit quaternion (x, y, z, w)."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
