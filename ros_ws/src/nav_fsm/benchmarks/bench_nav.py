"""Benchmark of nav_fsm: the cost of one navigator update (all 10 range sensors) and how much faster
than real time a scenario runs on quad_sim's GroundRobotSim.

Baselines measured in the same process: the 1 ms budget and the 50 ms control period for the
update; for the scenario, the same simulator replaying the recorded commands without the
navigator (what the simulation alone costs).

Run: ./tools/with_env .venv/bin/python ros_ws/src/nav_fsm/benchmarks/bench_nav.py
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
from quad_sim.ground_sim import GroundRobotSim
from quad_sim.range_sensors import RangeSensorArray
from robot_common.robot_config import load_robot_config

from nav_fsm.navigator import Navigator
from nav_fsm.params import NavParams
from nav_fsm.random_worlds import random_scenario
from nav_fsm.scenario import Scenario, run_scenario

SCENARIOS = Path(__file__).resolve().parent.parent / 'scenarios'


def best_of(fn, repeat=5):
    return min(fn() for _ in range(repeat))


def bench_update(config, n=2000):
    """Mean wall time of Navigator.update over a recorded sequence of poses and readings near walls."""
    scenario = Scenario.load(SCENARIOS / 'cluttered.yaml')
    sensors = RangeSensorArray(config.sensors, scenario.world)
    result = run_scenario(scenario, config)
    poses = result.poses[np.linspace(0, len(result.poses) - 1, n).astype(int)]
    readings = [dict(zip(sensors.frame_ids, sensors.read(p))) for p in poses]
    times = result.times[np.linspace(0, len(result.times) - 1, n).astype(int)]

    def run():
        navigator = Navigator(config, NavParams())
        navigator.set_goal(scenario.goal, 0.0)
        t0 = time.perf_counter()
        for t, pose, reading in zip(times, poses, readings):
            navigator.update(t, pose, reading)
        return (time.perf_counter() - t0) / n

    return best_of(run), result


def bench_scenarios(config, names, repeat=3):
    """Best of ``repeat`` wall times per scenario (the machine is shared: the best is the least disturbed)."""
    rows = []
    for name in names:
        scenario = Scenario.load(SCENARIOS / f'{name}.yaml') if isinstance(name, str) else name
        walls = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            result = run_scenario(scenario, config, record=False)
            walls.append(time.perf_counter() - t0)
        simulated = result.time_to_goal if result.reached else scenario.time_limit
        rows.append((scenario.name, simulated, min(walls), result.reached))
    return rows


def bench_sim_only(config, scenario, commands, period=0.05, step=0.01):
    """The simulator stepped and read exactly as run_scenario does, with canned commands."""

    def run():
        sim = GroundRobotSim(scenario.world, config, start=scenario.start, step=step, sensor_noise=False)
        t0 = time.perf_counter()
        for v, omega in commands:
            sim.sensed_state()
            sim.range_readings()
            sim.set_command(v, omega)
            sim.advance(period)
            _ = sim.clearance
        return time.perf_counter() - t0

    return best_of(run, 3)


def main():
    config = load_robot_config()
    update, recorded = bench_update(config)
    print(
        f'navigator update (10 sensors, 1 s obstacle memory): {update * 1e6:8.1f} µs '
        f'= {update / 1e-3:.3f} × the 1 ms budget, {update / 0.05:.4f} × the 50 ms control period'
    )

    rows = bench_scenarios(
        config,
        ['dissertation_sim', 'office', 'wall_cw', 'corridor', 'cluttered'] + [random_scenario(s) for s in range(3)],
    )
    total_sim = sum(r[1] for r in rows)
    total_wall = sum(r[2] for r in rows)
    print(f'{"scenario":18s} {"sim s":>8s} {"wall s":>8s} {"× real time":>12s} reached')
    for name, simulated, wall, reached in rows:
        print(f'{name:18s} {simulated:8.2f} {wall:8.3f} {simulated / wall:12.1f} {reached}')
    print(f'{"all":18s} {total_sim:8.2f} {total_wall:8.3f} {total_sim / total_wall:12.1f}')

    # baseline: the simulator alone, replaying commands of the same length as the cluttered run
    scenario = Scenario.load(SCENARIOS / 'cluttered.yaml')
    steps = len(recorded.times)
    commands = [(0.2, 0.3 * math.sin(k / 20.0)) for k in range(steps)]
    sim_only = bench_sim_only(config, scenario, commands)
    cluttered = next(r for r in rows if r[0] == 'cluttered')
    print(
        f'simulator alone ({steps * 0.05:.1f} s simulated): {sim_only:.3f} s wall = '
        f'{steps * 0.05 / sim_only:.1f} × real time; the navigator adds '
        f'{max(cluttered[2] - sim_only, 0.0) / cluttered[2]:.0%} to the cluttered run'
    )


if __name__ == '__main__':
    main()
