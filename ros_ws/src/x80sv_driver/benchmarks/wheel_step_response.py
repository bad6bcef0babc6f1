"""Step figures of the emulated PMS5005 wheel loop (x80sv_driver.wheel_servo) and its cost.

    ./tools/with_env .venv/bin/python ros_ws/src/x80sv_driver/benchmarks/wheel_step_response.py

Prints, per velocity-PID gain set sent over DID 7 and per step size: 10–90 % rise time, 2 %
settling time, overshoot, time to stay within 0.1 %, final speed (``control.step_info``), next to
the baseline measured in the same process: quad_sim's ideal speed tracker (the emulator before
the wheel loop existed: the target handed straight to ``GroundRobotSim.set_wheel_speed_targets``).
Then the whole-count encoder variant's ripple, and the wall time per simulated second of the
emulator against the bare simulator.
"""

from __future__ import annotations

import math
import time

import control
import numpy as np

from quad_sim.ground_sim import GroundRobotSim
from robot_common.robot_config import load_robot_config
from x80sv_driver.servo_response import make_robot, velocity_step

CONFIG = load_robot_config()
PULSES = CONFIG.encoder_counts_per_rev / (2 * math.pi)


def ideal_tracker(target: float, duration: float = 1.5, dt: float = 0.002):
    sim = GroundRobotSim(config=CONFIG, sensor_noise=False, step=0.002)
    sim.set_wheel_speed_targets(target / PULSES, target / PULSES)
    t, y = [], []
    for _ in range(int(round(duration / dt))):
        sim.advance(dt)
        t.append(sim.time)
        y.append(sim.wheel_speeds[0] * PULSES)
    t, y = np.array(t), np.array(y)
    outside = np.nonzero(np.abs(y - target) > 0.001 * target)[0]
    within = float(t[outside[-1] + 1]) if len(outside) else 0.0
    return control.step_info(y, t, yfinal=target, SettlingTimeThreshold=0.02), within, y[-1]


def row(label, info, within, final):
    rise, settle = info['RiseTime'], info['SettlingTime']
    print(f'{label:<34} {rise:8.3f} {settle:9.3f} {info["Overshoot"]:8.2f} {within:8.3f} {final:9.2f}')


def main():
    print(f'{"case":<34} {"rise[s]":>8} {"settle[s]":>9} {"OS[%]":>8} {"0.1%[s]":>8} {"final":>9}')
    for target in (283, 378, 1000):
        base = ideal_tracker(target)
        row(f'{target} p/s ideal tracker (baseline)', *base)
        for gains in (None, (5, 0, 0), (50, 5, 0), (15, 20, 0), (15, 0, 100)):
            step = velocity_step(target, gains=gains, duration=1.5)
            name = 'default (15, 0, 0)' if gains is None else str(gains)
            info = step.info()
            row(f'{target} p/s {name}', info, step.settled_within(0.001), step.speed[-1])
            if gains is None:
                print(f'{"":<34} rise time ratio vs baseline {info["RiseTime"] / base[0]["RiseTime"]:.2f}')
    saturated = velocity_step(3000, duration=1.0)
    print(
        f'3000 p/s (above no-load): final {saturated.speed[-1]:.1f} p/s, '
        f'max PWM {saturated.pwm.max():.0f}, max following error {saturated.following_error.max():.1f} pulses'
    )

    whole = velocity_step(378, duration=1.5, robot=make_robot(interpolate_encoder=False))
    tail = whole.speed[whole.time > 1.0]
    print(
        f'whole-count encoder at 378 p/s: mean {tail.mean():.2f}, ripple p-p {tail.max() - tail.min():.2f} p/s '
        f'({100 * (tail.max() - tail.min()) / 378:.2f} %)'
    )

    duration = 20.0
    sim = GroundRobotSim(config=CONFIG, sensor_noise=False, step=0.002)
    sim.set_wheel_speed_targets(3.0, 3.0)
    t0 = time.perf_counter()
    for _ in range(int(duration / 0.01)):
        sim.advance(0.01)
    bare = (time.perf_counter() - t0) / duration
    robot = make_robot()
    velocity_step(378, duration=0.01, robot=robot)
    t0 = time.perf_counter()
    for _ in range(int(duration / 0.01)):
        robot.step(0.01)
    emulated = (time.perf_counter() - t0) / duration
    print(
        f'cost per simulated second: bare simulator {1e3 * bare:.1f} ms, emulator with wheel loops '
        f'{1e3 * emulated:.1f} ms (ratio {emulated / bare:.2f})'
    )


if __name__ == '__main__':
    main()
