"""Wheel odometry from the PMS5005 motor packet (spec §5.1, §6.4) with the robot config's geometry.

Encoder registers are in the motor's sense; ``left_motor_sign``/``right_motor_sign`` of the
config turn them into forward-positive wheel angles. The pose integrates the arc of (3.1)/(3.2)
for each pair of encoder increments (``quad_sim.unicycle.integrate_differential_drive``), the twist
comes from the signed encoder speeds. Counts are unwrapped sample to sample, so lost packets
only lengthen one increment; a reset (link re-established, robot possibly rebooted) re-anchors
the encoders without moving the pose. Implausible packets are rejected (see :class:`WheelOdometry`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from quad_sim.unicycle import integrate_differential_drive, twist_from_wheel_speeds, wrap_angle

from .conversions import counts_to_radians, encoder_delta, signed_encoder_speed
from robot_common.angles import yaw_to_quaternion  # noqa: F401 (re-exported)


@dataclass(frozen=True)
class OdometryState:
    x: float
    y: float
    yaw: float  # wrapped to [-π, π)
    v: float  # m/s
    omega: float  # rad/s
    wheel_angles: tuple  # left, right [rad], forward positive
    wheel_speeds: tuple  # left, right [rad/s]


JUMP_GRACE = 0.2  # s of full-speed travel allowed on top of the elapsed time
SPEED_MARGIN = 1.5  # reported |encoder speed| may exceed the wheels' maximum by this factor
QUANTISATION = 2  # counts: encoder edges and register sampling


class WheelOdometry:
    """Pose and twist from motor packets, with a plausibility gate on every packet.

    A CRC-8 lets about 0.3 % of corrupted datagrams through, and one such packet with a
    16,000-count jump would otherwise move the pose by metres for ever. So a packet is used only
    if each wheel's increment since the last accepted packet is within what the wheel can turn in
    the elapsed time, ``max_wheel_speed / wheel_radius`` (x80sv.yaml) × (elapsed + ``JUMP_GRACE``)
    — the grace covers datagrams bunched by the network — and its reported speeds are within
    ``SPEED_MARGIN`` × that maximum. A rejected packet is counted (``rejected``) and not
    integrated. Resynchronisation: the next packet plausible from the last accepted one continues
    as if the bad one never came (a one-off corruption); one plausible from the rejected packet
    instead means the registers really moved (a board reset the link did not notice): the
    encoders are re-anchored there without moving the pose (``resyncs``).
    """

    def __init__(self, config, set_bit_is_positive: bool = True, start=(0.0, 0.0, 0.0)):
        self.config = config
        self.set_bit_is_positive = set_bit_is_positive
        self.channels = (config.left_motor_channel, config.right_motor_channel)
        for ch in self.channels:
            if ch not in (0, 1):
                raise ValueError(f'wheel motor channel {ch} has no encoder (only channels 0 and 1 do)')
        self.signs = (config.left_motor_sign, config.right_motor_sign)
        self.wrap = config.encoder_wrap
        n = config.encoder_counts_per_rev
        self.max_counts_per_second = config.max_wheel_angular_speed * n / (2 * math.pi)
        self.pose = tuple(float(v) for v in start)
        self.wheel_angles = [0.0, 0.0]  # accumulated since start, across re-anchoring
        self._anchor: tuple[tuple, float] | None = None  # (registers, time) of the last accepted packet
        self._suspect: tuple[tuple, float] | None = None  # (registers, time) of the last rejected one
        self.samples = 0
        self.resets = 0
        self.rejected = 0
        self.resyncs = 0

    def reset_encoders(self):
        self._anchor = None
        self._suspect = None
        self.resets += 1

    def _increments(self, registers, since) -> tuple:
        return tuple(sign * encoder_delta(r, old, self.wrap) for sign, r, old in zip(self.signs, registers, since))

    def plausible(self, increments, elapsed: float) -> bool:
        """Whether wheel increments [counts] fit in ``elapsed`` s at the wheels' top speed."""
        limit = self.max_counts_per_second * (max(elapsed, 0.0) + JUMP_GRACE) + QUANTISATION
        return all(abs(d) <= limit for d in increments)

    def update(self, motor, now: float) -> OdometryState | None:
        """Fold one :class:`~x80sv_driver.sensor_packets.MotorSensorData` received at ``now`` [s]
        into the pose; returns the new state, or None when the packet is rejected as implausible."""
        n = self.config.encoder_counts_per_rev
        registers = tuple(int(motor.encoder_position[ch]) % self.wrap for ch in self.channels)
        counts_per_second = [
            sign * signed_encoder_speed(motor.encoder_speed[ch], motor.direction, ch, self.set_bit_is_positive)
            for ch, sign in zip(self.channels, self.signs)
        ]
        if any(abs(c) > SPEED_MARGIN * self.max_counts_per_second + QUANTISATION for c in counts_per_second):
            self.rejected += 1
            return None
        if self._anchor is not None:
            increments = self._increments(registers, self._anchor[0])
            if not self.plausible(increments, now - self._anchor[1]):
                suspect = self._suspect
                if suspect is None or not self.plausible(self._increments(registers, suspect[0]), now - suspect[1]):
                    self.rejected += 1
                    self._suspect = (registers, now)
                    return None
                self.resyncs += 1  # the registers did move: re-anchor at the suspect
                increments = self._increments(registers, suspect[0])
            d_left, d_right = (counts_to_radians(d, n) for d in increments)
            self.wheel_angles[0] += d_left
            self.wheel_angles[1] += d_right
            self.pose = integrate_differential_drive(
                self.pose, d_left, d_right, self.config.wheel_radius, self.config.wheel_separation, 1.0
            )
        self._anchor = (registers, now)
        self._suspect = None
        self.samples += 1
        speeds = tuple(counts_to_radians(c, n) for c in counts_per_second)
        v, omega = twist_from_wheel_speeds(speeds[0], speeds[1], self.config.wheel_radius, self.config.wheel_separation)
        x, y, yaw = self.pose
        return OdometryState(x, y, wrap_angle(yaw), v, omega, tuple(self.wheel_angles), speeds)
