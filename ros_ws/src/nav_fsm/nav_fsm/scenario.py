"""Scenario runs: the navigator against quad_sim's GroundRobotSim, without ROS (deterministic,
faster than real time), and the metrics of a run (docs/architecture.md §3.5).

A scenario file is a quad_sim world file plus ``start: [x, y, yaw]``, ``goal: [x, y, yaw]`` and the
optional ``gains: {}`` (NavParams overrides) and ``time_limit`` [s].

Every result carries a ``reason``: ``reached``, or why not — ``start in collision`` and ``goal
inside an obstacle`` (found up front from the world, before any step: the robot's footprint
would overlap a wall or obstacle there), ``goal unreachable: ...`` (the navigator's diagnosis
after looping round the blocking boundary) or ``time limit``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from quad_sim.ground_sim import GroundRobotSim
from robot_common.robot_config import load_robot_config
from robot_common.validation import require_number
from quad_sim.world import World, read_yaml_file

from .geometry import wrap_angle
from .automaton import Mode
from .navigator import Navigator
from .params import NavParams

SCENARIO_KEYS = ('start', 'goal', 'gains', 'time_limit')
DEFAULT_TIME_LIMIT = 120.0


@dataclass
class Scenario:
    world: World
    start: tuple
    goal: tuple
    gains: dict = field(default_factory=dict)
    time_limit: float = DEFAULT_TIME_LIMIT
    name: str = 'scenario'

    @classmethod
    def from_dict(cls, data, source: str = 'scenario') -> 'Scenario':
        world = World.from_dict(data, extra_keys=SCENARIO_KEYS, source=source)
        start = _pose(data.get('start'), 'start', source)
        goal = _pose(data.get('goal'), 'goal', source)
        gains = data.get('gains') or {}
        if not isinstance(gains, dict):
            raise ValueError(f'{source}: gains must be a mapping, got {gains!r}')
        NavParams.from_dict(gains, source=f'{source}: gains')  # validate now, not mid-run
        time_limit = data.get('time_limit', DEFAULT_TIME_LIMIT)
        if (
            isinstance(time_limit, bool)
            or not isinstance(time_limit, (int, float))
            or not (math.isfinite(time_limit) and time_limit > 0)
        ):
            raise ValueError(f'{source}: time_limit must be a positive number of seconds, got {time_limit!r}')
        return cls(world, start, goal, dict(gains), float(time_limit), Path(source).stem)

    @classmethod
    def load(cls, path) -> 'Scenario':
        data = read_yaml_file(path, 'scenario')
        if not isinstance(data, dict):
            raise ValueError(f'{path}: a scenario file must be a mapping')
        return cls.from_dict(data, source=str(path))


def _pose(value, what, source):
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise ValueError(f'{source}: {what} must be [x, y, yaw], got {value!r}')
    try:
        pose = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f'{source}: {what} must be numbers, got {value!r}') from None
    if not all(math.isfinite(v) for v in pose):
        raise ValueError(f'{source}: {what} must be finite, got {value!r}')
    return pose


@dataclass
class RunResult:
    reached: bool
    final_pose: tuple
    position_error: float
    heading_error: float
    time_to_goal: float | None
    path_length: float
    min_clearance: float
    collisions: int
    mode_switches: int
    time_in_mode: dict
    reason: str = 'reached'
    # traces for plots and tests (not in the JSON summary)
    times: np.ndarray | None = field(repr=False, default=None)
    poses: np.ndarray | None = field(repr=False, default=None)
    modes: list | None = field(repr=False, default=None)
    hits: np.ndarray | None = field(repr=False, default=None)

    def summary(self) -> dict:
        return {
            'reached': self.reached,
            'final_pose': [round(v, 6) for v in self.final_pose],
            'position_error': self.position_error,
            'heading_error': self.heading_error,
            'time_to_goal': self.time_to_goal,
            'path_length': self.path_length,
            'min_clearance': self.min_clearance,
            'collisions': self.collisions,
            'mode_switches': self.mode_switches,
            'time_in_mode': {k: round(v, 6) for k, v in sorted(self.time_in_mode.items()) if v > 0},
            'reason': self.reason,
        }


#: GroundRobotSim set-up of a scenario run where it differs from the simulator's own defaults: a
#: coarser integration step (the navigator runs at 20 Hz) and noise-free range sensors.
SCENARIO_SIM_SETUP: dict[str, Any] = {'step': 0.01, 'sensor_noise': False}


def run_scenario(
    scenario: Scenario,
    config=None,
    control_period: float = 0.05,
    *,
    record: bool = True,
    settle_time: float = 0.0,
    **sim_setup: Any,
) -> RunResult:
    """Run the navigator at ``control_period`` on the simulated robot until the goal is reached (mode
    at_goal, plus ``settle_time``) or ``time_limit`` passes. Odometry is the simulator's sensed pose.

    ``sim_setup`` are :class:`GroundRobotSim` keywords (``actuator_delay``, ``sensor_delay``,
    ``noise_std``, ``seed``, ``sensor_noise``, ``step``, ``slip``, ...) over
    :data:`SCENARIO_SIM_SETUP`. Returns the :class:`RunResult` (a refused one, with its reason, when
    the start or the goal is infeasible); raises ValueError for a period, step or delay out of range
    and TypeError for an unknown keyword.
    """
    setup = {**SCENARIO_SIM_SETUP, **sim_setup}
    require_number('control_period', control_period, 1e-3, 1.0, unit='seconds')
    require_number('step', setup['step'], 1e-4, 0.1, unit='seconds')
    require_number('settle_time', settle_time, 0.0, 600.0, unit='seconds')
    config = config if config is not None else load_robot_config()
    params = NavParams.from_dict(scenario.gains)
    sim = GroundRobotSim(scenario.world, config, start=scenario.start, **setup)  # checks the delays
    refusal = infeasibility(scenario, config.footprint_radius)
    if refusal:
        return _refused(scenario, refusal)
    navigator = Navigator(config, params)
    navigator.set_goal(scenario.goal, sim.time)
    times, poses, modes, hits = [], [], [], []
    min_clearance = sim.clearance
    time_to_goal = None
    path_length = 0.0
    previous = sim.pose
    steps = int(math.ceil(scenario.time_limit / control_period - 1e-9))
    for _ in range(steps + 1):
        observation = sim.sensed_state()
        readings = sim.range_readings()
        output = navigator.update(sim.time, observation.pose, readings)
        if record:
            times.append(sim.time)
            poses.append(sim.pose)
            modes.append(output.mode.value)
            hits.append(navigator.geometry.world_points(observation.pose, readings)[0])
        if navigator.reached and time_to_goal is None:
            time_to_goal = sim.time
        if navigator.mode == Mode.UNREACHABLE:
            break
        if time_to_goal is not None and sim.time >= time_to_goal + settle_time - 1e-9:
            break
        sim.set_command(output.v, output.omega)
        sim.advance(control_period)
        min_clearance = min(min_clearance, sim.clearance)
        pose = sim.pose
        path_length += math.hypot(pose[0] - previous[0], pose[1] - previous[1])
        previous = pose
    x, y, yaw = sim.pose
    if time_to_goal is not None:
        reason = 'reached'
    elif navigator.mode == Mode.UNREACHABLE:
        reason = navigator.unreachable_reason
    else:
        reason = 'time limit'
    return RunResult(
        reason=reason,
        reached=time_to_goal is not None,
        final_pose=(float(x), float(y), float(yaw)),
        position_error=math.hypot(x - scenario.goal[0], y - scenario.goal[1]),
        heading_error=abs(wrap_angle(yaw - scenario.goal[2])),
        time_to_goal=time_to_goal,
        path_length=path_length,
        min_clearance=float(min_clearance),
        collisions=sim.collision_count,
        mode_switches=navigator.automaton.switches - 1,  # the first entry into go_to_goal is not a switch
        time_in_mode=dict(navigator.time_in_mode),
        times=np.asarray(times) if record else None,
        poses=np.asarray(poses) if record else None,
        modes=modes if record else None,
        hits=np.concatenate(hits) if record and hits else np.zeros((0, 2)),
    )


def infeasibility(scenario: Scenario, footprint_radius: float) -> str:
    """Why the scenario cannot succeed, seen from the world alone ('' if nothing is wrong): the
    robot's circular footprint at the start or at the goal touches a wall or an obstacle, or the
    point itself lies inside an obstacle or outside the bounds."""
    world = scenario.world
    for what, pose in (('start', scenario.start), ('goal', scenario.goal)):
        x, y = pose[0], pose[1]
        label = 'start in collision' if what == 'start' else 'goal inside an obstacle'
        if world.inside_obstacle(x, y):
            return f'{label}: ({x:g}, {y:g}) is inside an obstacle'
        if not world.inside_bounds(x, y):
            return f'{what} outside the bounds: ({x:g}, {y:g})'
        if world.collides(x, y, footprint_radius):
            return (
                f'{label}: the footprint (radius {footprint_radius:g} m) at ({x:g}, {y:g}) overlaps a '
                f'wall or obstacle {world.clearance(x, y):.3f} m away'
            )
    return ''


def _refused(scenario: Scenario, reason: str) -> RunResult:
    """The result of a scenario that is not run: not reached, with the reason."""
    x, y, yaw = scenario.start
    return RunResult(
        reached=False,
        final_pose=(float(x), float(y), float(yaw)),
        position_error=math.hypot(x - scenario.goal[0], y - scenario.goal[1]),
        heading_error=abs(wrap_angle(yaw - scenario.goal[2])),
        time_to_goal=None,
        path_length=0.0,
        min_clearance=float(scenario.world.signed_clearance(x, y)),
        collisions=0,
        mode_switches=0,
        time_in_mode={},
        reason=reason,
        times=np.zeros(0),
        poses=np.zeros((0, 3)),
        modes=[],
        hits=np.zeros((0, 2)),
    )
