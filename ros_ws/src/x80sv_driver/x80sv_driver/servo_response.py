"""Step responses of the emulated PMS5005 wheel loop, driven over the wire protocol.

Used by test/test_wheel_servo.py and benchmarks/wheel_step_response.py: a fresh
:class:`~x80sv_driver.robot_emulator.EmulatedPMS5005` on an obstacle-free
``quad_sim.ground_sim.GroundRobotSim`` receives (optionally) velocity PID gains as DID 7 frames and
then a velocity step as DID 27; the left wheel's speed is recorded in encoder pulses/s (motor
sense) and summarised with ``control.step_info``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np

from quad_sim.ground_sim import GroundRobotSim
from robot_common.robot_config import load_robot_config

from . import protocol as p
from .robot_emulator import EmulatedPMS5005


@dataclass
class StepResponse:
    time: np.ndarray  # s since the step
    speed: np.ndarray  # left wheel, pulses/s (motor sense)
    pwm: np.ndarray  # left PWM output, 0…32767
    following_error: np.ndarray  # left loop's E [pulses]
    target: float  # pulses/s
    robot: EmulatedPMS5005

    def info(self, settling: float = 0.02) -> dict:
        """``control.step_info`` of the speed (RiseTime 10–90 %, SettlingTime, Overshoot [%], …);
        RiseTime and SettlingTime are nan when the response never gets there."""
        if np.max(self.speed) < 0.9 * self.target:
            return {
                'RiseTime': math.nan,
                'SettlingTime': math.nan,
                'Overshoot': 0.0,
                'Peak': float(np.max(self.speed)),
                'SteadyStateValue': float(self.speed[-1]),
            }
        return control.step_info(self.speed, self.time, yfinal=self.target, SettlingTimeThreshold=settling)

    def settled_within(self, band: float) -> float:
        """Time after which |speed − target| stays within ``band`` × target (inf if it never does)."""
        outside = np.nonzero(np.abs(self.speed - self.target) > band * abs(self.target))[0]
        if len(outside) == 0:
            return 0.0
        if outside[-1] == len(self.speed) - 1:
            return math.inf
        return float(self.time[outside[-1] + 1])


def make_robot(config=None, sim_step: float = 0.002, **emulator_kwargs) -> EmulatedPMS5005:
    config = config or load_robot_config()
    return EmulatedPMS5005(GroundRobotSim(config=config, sensor_noise=False, step=sim_step), **emulator_kwargs)


def record(robot: EmulatedPMS5005, duration: float, target: float, dt: float = 0.002) -> StepResponse:
    """Step ``robot`` for ``duration`` s, sampling the left wheel every ``dt``."""
    scale = robot.config.encoder_counts_per_rev / (2 * math.pi) * robot.config.left_motor_sign
    n = int(round(duration / dt))
    t0 = robot.now
    time, speed, pwm, error = (np.empty(n) for _ in range(4))
    for k in range(n):
        robot.step(dt)
        time[k] = robot.now - t0
        speed[k] = robot.sim.wheel_speeds[0] * scale
        pwm[k] = robot.pwm_outputs()[0]
        error[k] = robot.wheel_loops[0].following_error
    return StepResponse(time, speed, pwm, error, float(target), robot)


def velocity_step(target: int = 378, gains=None, duration: float = 1.5, robot=None, dt: float = 0.002) -> StepResponse:
    """Velocity step of ``target`` pulses/s on the left channel (the right one mirrored), after
    sending ``gains`` = (Kp, Kd, Ki_x100) as the velocity PID of both wheel channels."""
    robot = robot or make_robot()
    left, right = robot.config.left_motor_channel, robot.config.right_motor_channel
    if gains is not None:
        for channel in (left, right):
            robot.receive(p.set_pid('velocity', channel, *gains))
    values: list[int | None] = [None] * p.CHANNELS
    values[left], values[right] = target, -target
    robot.receive(p.motor_command_all('velocity', values))
    return record(robot, duration, target, dt)
