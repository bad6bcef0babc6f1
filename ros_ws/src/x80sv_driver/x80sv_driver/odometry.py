"""Wheel odometry from the PMS5005 motor packet (spec §5.1, §6.4) with the robot config's geometry.

Encoder registers are in the motor's sense; ``left_motor_sign``/``right_motor_sign`` of the
config turn them into forward-positive wheel angles. The pose integrates the arc of (3.1)/(3.2)
for each pair of encoder increments (``quad_sim.unicycle.integrate_differential_drive``), the twist
comes from the signed encoder speeds. Counts are unwrapped sample to sample, so lost packets
only lengthen one increment; a reset (link re-established, robot possibly rebooted) re-anchors
the encoders without moving the pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from quad_sim.unicycle import integrate_differential_drive, twist_from_wheel_speeds, wrap_angle

from .conversions import EncoderUnwrapper, counts_to_radians, signed_encoder_speed


@dataclass(frozen=True)
class OdometryState:
    x: float
    y: float
    yaw: float                 # wrapped to [-π, π)
    v: float                   # m/s
    omega: float               # rad/s
    wheel_angles: tuple        # left, right [rad], forward positive
    wheel_speeds: tuple        # left, right [rad/s]


class WheelOdometry:
    def __init__(self, config, set_bit_is_positive: bool = True, start=(0.0, 0.0, 0.0)):
        self.config = config
        self.set_bit_is_positive = set_bit_is_positive
        self.channels = (config.left_motor_channel, config.right_motor_channel)
        for ch in self.channels:
            if ch not in (0, 1):
                raise ValueError(f'wheel motor channel {ch} has no encoder (only channels 0 and 1 do)')
        self.signs = (config.left_motor_sign, config.right_motor_sign)
        self.unwrap = (EncoderUnwrapper(config.encoder_wrap), EncoderUnwrapper(config.encoder_wrap))
        self.pose = tuple(float(v) for v in start)
        self.wheel_angles = [0.0, 0.0]       # accumulated since start, across re-anchoring
        self._last_counts = None
        self.samples = 0
        self.resets = 0

    def reset_encoders(self):
        for u in self.unwrap:
            u.reset()
        self._last_counts = None
        self.resets += 1

    def update(self, motor) -> OdometryState:
        """Fold one :class:`~x80sv_driver.sensor_packets.MotorSensorData` into the pose."""
        n = self.config.encoder_counts_per_rev
        counts = [sign * self.unwrap[i].update(motor.encoder_position[ch])
                  for i, (ch, sign) in enumerate(zip(self.channels, self.signs))]
        if self._last_counts is not None:
            d_left, d_right = (counts_to_radians(c - last, n) for c, last in zip(counts, self._last_counts))
            self.wheel_angles[0] += d_left
            self.wheel_angles[1] += d_right
            self.pose = integrate_differential_drive(self.pose, d_left, d_right, self.config.wheel_radius,
                                                     self.config.wheel_separation, 1.0)
        self._last_counts = counts
        self.samples += 1
        speeds = tuple(sign * counts_to_radians(signed_encoder_speed(motor.encoder_speed[ch], motor.direction, ch,
                                                                     self.set_bit_is_positive), n)
                       for ch, sign in zip(self.channels, self.signs))
        v, omega = twist_from_wheel_speeds(speeds[0], speeds[1], self.config.wheel_radius,
                                           self.config.wheel_separation)
        x, y, yaw = self.pose
        return OdometryState(x, y, wrap_angle(yaw), v, omega, tuple(self.wheel_angles), speeds)


def yaw_to_quaternion(yaw: float) -> tuple:
    """(x, y, z, w) of a rotation about z."""
    return 0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0)
