"""Benchmark: range-sensor update and robot step cost of the ground simulator.

Prints the time of one update of all 10 X80SV range sensors (the navigator reads them all per
cycle) by the vectorised ray caster, against a scalar pure-Python caster measured in the same
process (the baseline), and the cost of one 1 ms integration step (real-time factor it allows).

    ./tools/with_env .venv/bin/python ros_ws/src/quad_sim/benchmarks/bench_ground_sensors.py
"""

from __future__ import annotations

import math
import time

from quad_sim.ground_sim import GroundRobotSim
from quad_sim.range_sensors import RangeSensorArray
from robot_common.robot_config import load_robot_config
from quad_sim.world import World, world_file


def scalar_ray_cast(segments, x, y, angle, max_range):
    ux, uy = math.cos(angle), math.sin(angle)
    best = math.inf
    for (ax, ay), (bx, by) in segments:
        dx, dy = bx - ax, by - ay
        denom = ux * dy - uy * dx
        if abs(denom) < 1e-12:
            continue
        wx, wy = ax - x, ay - y
        t = (wx * dy - wy * dx) / denom
        s = (wx * uy - wy * ux) / denom
        if t >= 0 and 0 <= s <= 1 and t < best:
            best = t
    return best if best <= max_range else math.inf


def scalar_read(sensors: RangeSensorArray, segments, pose):
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    rays = zip(sensors._ray_x, sensors._ray_y, sensors._ray_yaw, sensors._ray_max)
    hits = [
        scalar_ray_cast(segments, x + c * rx - s * ry, y + s * rx + c * ry, yaw + ryaw, rmax)
        for rx, ry, ryaw, rmax in rays
    ]
    bounds = list(sensors._starts) + [len(hits)]
    return [min(hits[a:b]) for a, b in zip(bounds[:-1], bounds[1:])]


def timed(fn, repeat):
    start = time.perf_counter()
    for _ in range(repeat):
        fn()
    return (time.perf_counter() - start) / repeat


def main():
    config = load_robot_config()
    print(f'{"world":<14}{"segments":>9}{"rays":>6}{"vectorised [us]":>17}{"scalar [us]":>13}{"speed-up":>10}')
    for name in ('empty_arena', 'office_room', 'corridor', 'cluttered'):
        world = World.load(world_file(name))
        sensors = RangeSensorArray(config.sensors, world)
        segments = [tuple(map(tuple, seg)) for seg in world.segments.tolist()]
        pose = (0.1, 0.05, 0.3)
        assert all(
            a == b or abs(a - b) < 1e-9
            for a, b in zip(sensors.true_distances(pose), scalar_read(sensors, segments, pose))
        )
        fast = timed(lambda sensors=sensors, pose=pose: sensors.read(pose), 2000)
        slow = timed(lambda sensors=sensors, segments=segments, pose=pose: scalar_read(sensors, segments, pose), 200)
        print(
            f'{name:<14}{len(segments):>9}{sensors.ray_count:>6}{fast * 1e6:>17.1f}{slow * 1e6:>13.1f}'
            f'{slow / fast:>9.1f}x'
        )
    sim = GroundRobotSim(World.load(world_file('cluttered')), config, noise_std=0.02)
    sim.set_command(0.3, 0.4)
    wall = timed(lambda: sim.advance(1.0), 5)
    print(
        f'GroundRobotSim: {wall / 1000 * 1e6:.1f} us per 1 ms step, real-time factor {1.0 / wall:.0f}x '
        f'(cluttered world, noise on, circling)'
    )


if __name__ == '__main__':
    main()
