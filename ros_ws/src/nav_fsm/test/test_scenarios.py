"""Navigation on the scenario worlds (§6.2) with quad_sim's GroundRobotSim: the goal is reached
within the tolerances and the time limit, without a collision; both follow-wall directions occur."""

import json
import math
from pathlib import Path

import pytest
import yaml

from nav_fsm.random_worlds import free_path_exists, random_scenario
from nav_fsm.scenario import Scenario, run_scenario
from nav_fsm.scenario_cli import main as scenario_main

SCENARIOS = Path(__file__).resolve().parent.parent / 'scenarios'
ALL = sorted(p.stem for p in SCENARIOS.glob('*.yaml'))


def run(name, **kwargs):
    scenario = Scenario.load(SCENARIOS / f'{name}.yaml')
    return scenario, run_scenario(scenario, **kwargs)


def check_success(scenario, result):
    gains = scenario.gains
    assert result.reached, result.summary()
    assert result.collisions == 0
    assert result.min_clearance > 0.0
    assert result.time_to_goal < scenario.time_limit
    assert result.position_error < gains.get('position_tolerance', 0.05) + 0.01
    assert result.heading_error < gains.get('heading_tolerance', 0.05) + 0.01


@pytest.mark.parametrize('name', ALL)
def test_scenario_reaches_the_goal(name):
    check_success(*run(name, record=False))


@pytest.mark.parametrize('name', ALL)
def test_scenario_with_sensor_and_wheel_noise(name):
    """The same worlds with the sensors' configured noise and 2 % wheel-slip noise (seeded)."""
    scenario = Scenario.load(SCENARIOS / f'{name}.yaml')
    result = run_scenario(scenario, sensor_noise=True, noise_std=0.02, seed=7, record=False)
    assert result.reached and result.collisions == 0, result.summary()


def test_dissertation_simulation_case():
    """§6.2.1: (0, 0, 0) → (1, 1, π/2) at 0.1 m/s, heading PID 5 / 0.01 / 0.1; dissertation final
    (1.0077, 0.9677, 1.6051) after about 35 s. Here, with one block across the straight line, the
    robot slides round it clockwise and stops inside the 0.05 m / 0.05 rad tolerances after 24 s
    (the dissertation's world, which the text does not give, sets its 35 s)."""
    scenario, result = run('dissertation_sim')
    x, y, yaw = result.final_pose
    assert (x, y) == pytest.approx((0.955, 1.010), abs=0.02)
    assert yaw == pytest.approx(1.5235, abs=0.02)
    assert math.hypot(x - 1.0077, y - 0.9677) < 0.08  # near the dissertation's end point
    assert 15.0 < result.time_to_goal < 35.0
    assert 'follow_wall_cw' in result.modes
    assert max(result.poses[:, 0].max(), result.poses[:, 1].max()) < 1.2  # no wandering
    speeds = result.path_length / result.time_to_goal
    assert speeds < 0.1  # v = 0.1 m/s is the cruise limit


def test_office_case():
    """§6.2.2: (0, 0, 0) → (2, 0, 0) at 0.5 m/s round a box (dissertation experiment:
    (2.0197, 0.0266, −0.0096) after about 44 s)."""
    scenario, result = run('office')
    check_success(scenario, result)
    assert result.time_to_goal < 20.0
    assert result.path_length < 3.0
    assert math.hypot(result.final_pose[0] - 2.0197, result.final_pose[1] - 0.0266) < 0.08


def test_both_follow_wall_directions_and_mirror_symmetry():
    _, cw = run('wall_cw')
    _, ccw = run('wall_ccw')
    assert 'follow_wall_cw' in cw.modes and 'follow_wall_ccw' not in cw.modes
    assert 'follow_wall_ccw' in ccw.modes and 'follow_wall_cw' not in ccw.modes
    # the worlds are mirror images about y = 0, and so are the runs (deterministic simulation)
    assert ccw.final_pose[0] == pytest.approx(cw.final_pose[0], abs=1e-6)
    assert ccw.final_pose[1] == pytest.approx(-cw.final_pose[1], abs=1e-6)
    assert ccw.time_to_goal == pytest.approx(cw.time_to_goal)
    assert cw.time_in_mode['follow_wall_cw'] == pytest.approx(ccw.time_in_mode['follow_wall_ccw'])


def test_look_ahead_tracking_and_an_actuator_delay():
    scenario = Scenario.load(SCENARIOS / 'wall_ccw.yaml')
    scenario.gains = {'tracking': 'look_ahead', 'look_ahead': 0.05}
    result = run_scenario(scenario, record=False)
    assert result.reached and result.collisions == 0
    # the look-ahead point, not the axle centre, is brought to the goal (3.36)
    assert result.position_error < 0.05 + 0.05 + 1e-3
    delayed = run_scenario(Scenario.load(SCENARIOS / 'office.yaml'), actuator_delay=0.2, record=False)
    assert delayed.reached and delayed.collisions == 0


def test_randomised_worlds_success_rate():
    """Seeded random worlds of 6 convex obstacles, each with a free path at least 2(r + 0.25 m) wide
    (the clearance the wall-following distance needs). Reported and asserted: success ≥ 80 %."""
    outcomes = []
    for seed in range(12):
        scenario = random_scenario(seed)
        result = run_scenario(scenario, record=False)
        outcomes.append(result.reached and result.collisions == 0)
    rate = sum(outcomes) / len(outcomes)
    print(f'random worlds: {sum(outcomes)}/{len(outcomes)} reached without collision ({rate:.0%})')
    assert rate >= 0.8


def test_random_world_generator_guarantees_a_free_path():
    scenario = random_scenario(3)
    assert free_path_exists(scenario.world, scenario.start, scenario.goal, 0.19 + 0.25)
    assert random_scenario(3).world.to_dict() == scenario.world.to_dict()  # seeded
    # a wall with no gap: no path
    from quad_sim.world import World

    blocked = World(bounds=[0, 0, 4, 2], obstacles=[[[1.9, -0.1], [2.1, -0.1], [2.1, 2.1], [1.9, 2.1]]])
    assert not free_path_exists(blocked, (0.5, 1.0), (3.5, 1.0), 0.3)


@pytest.mark.parametrize(
    'text, error',
    [
        ('start: [0, 0, 0]\ngoal: [1, 0, 0]\ncolour: red\n', 'unknown'),
        ('start: [0, 0]\ngoal: [1, 0, 0]\n', 'start'),
        ('start: [0, 0, 0]\ngoal: [1, 0, 0]\ngains: {kp: 1}\n', 'unknown navigator parameter'),
        ('start: [0, 0, 0]\ngoal: [1, 0, 0]\ntime_limit: -3\n', 'time_limit'),
    ],
    ids=['unknown_key', 'short_start', 'unknown_gain', 'negative_time_limit'],
)
def test_scenario_file_errors(tmp_path, text, error):
    bad = tmp_path / 'bad.yaml'
    bad.write_text(text)
    with pytest.raises(ValueError, match=error):
        Scenario.load(bad)


def test_missing_scenario_file(tmp_path):
    with pytest.raises(FileNotFoundError):
        Scenario.load(tmp_path / 'missing.yaml')


def test_cli_json_and_plot(tmp_path, capsys):
    plot = tmp_path / 'office.png'
    assert scenario_main([str(SCENARIOS / 'office.yaml'), '--json', '--plot', str(plot)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert set(summary) == {
        'reached',
        'final_pose',
        'position_error',
        'heading_error',
        'time_to_goal',
        'path_length',
        'min_clearance',
        'collisions',
        'mode_switches',
        'time_in_mode',
        'reason',
    }
    assert summary['reached'] is True and summary['collisions'] == 0 and summary['reason'] == 'reached'
    assert plot.stat().st_size > 10_000 and plot.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    assert scenario_main([str(tmp_path / 'nope.yaml'), '--json']) == 2
    assert 'not found' in capsys.readouterr().err


# ---------------------------------------------------------------- issue 16, items 10 and 11
BOX_WORLD = {
    'bounds': [-1.0, -1.5, 3.5, 1.5],
    'obstacles': [[[1.0, -0.175], [1.35, -0.175], [1.35, 0.175], [1.0, 0.175]]],
}
# the goal is free (the footprint fits) but fenced in: four bars with gaps narrower than the robot
FENCE_WORLD = {
    'bounds': [-1.0, -1.5, 3.5, 1.5],
    'obstacles': [
        [[0.9, -0.6], [2.0, -0.6], [2.0, -0.5], [0.9, -0.5]],
        [[0.9, 0.5], [2.0, 0.5], [2.0, 0.6], [0.9, 0.6]],
        [[0.9, -0.4], [1.0, -0.4], [1.0, 0.4], [0.9, 0.4]],
        [[1.9, -0.4], [2.0, -0.4], [2.0, 0.4], [1.9, 0.4]],
    ],
}


def test_a_goal_inside_an_obstacle_is_refused_up_front(capsys, tmp_path):
    """Before: the navigator circled the box for the whole time limit."""
    scenario = Scenario.from_dict(dict(BOX_WORLD, start=[0, 0, 0], goal=[1.175, 0, 0]), 'goal_in_box')
    result = run_scenario(scenario)
    assert not result.reached and result.reason.startswith('goal inside an obstacle')
    assert result.path_length == 0.0 and len(result.times) == 0
    path = tmp_path / 'goal_in_box.yaml'
    path.write_text(yaml.safe_dump(dict(BOX_WORLD, start=[0, 0, 0], goal=[1.175, 0, 0])))
    assert scenario_main([str(path), '--json']) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary['reached'] is False and summary['reason'].startswith('goal inside an obstacle')


@pytest.mark.parametrize(
    'start, why',
    [([1.175, 0, 0], 'inside an obstacle'), ([0.9, 0, 0], 'overlaps'), ([-1.1, 0, 0], 'outside the bounds')],
)
def test_a_scenario_starting_in_collision_is_not_reached(start, why):
    """Before: a start inside the box reported reached: true."""
    result = run_scenario(Scenario.from_dict(dict(BOX_WORLD, start=start, goal=[2.5, 0, 0]), 'bad_start'))
    assert not result.reached and result.reason.startswith('start') and why in result.reason


def test_a_fenced_in_goal_is_diagnosed_after_a_loop_each_way():
    scenario = Scenario.from_dict(dict(FENCE_WORLD, start=[0, 0, 0], goal=[1.45, 0, 0], time_limit=300), 'fenced')
    result = run_scenario(scenario)
    assert not result.reached and result.reason.startswith('goal unreachable: 2 circuits')
    assert result.collisions == 0
    assert result.modes[-1] == 'unreachable' and result.times[-1] < 150  # not the whole time limit
    assert result.time_in_mode['follow_wall_cw'] > 20 and result.time_in_mode['follow_wall_ccw'] > 20


def test_a_reachable_goal_behind_the_box_still_reaches():
    result = run_scenario(Scenario.from_dict(dict(BOX_WORLD, start=[0, 0, 0], goal=[2.2, 0.0, 0.0]), 'box'))
    assert result.reached and result.reason == 'reached'


@pytest.mark.parametrize(
    'option',
    [
        ['--control-period', '1e6'],
        ['--control-period', '0'],
        ['--control-period', 'nan'],
        ['--sensor-delay', '-1'],
        ['--actuator-delay', '1e9'],
    ],
)
def test_cli_timing_options_are_bounded(option, capsys):
    """Before: --control-period 1e6 hung in one 10⁸-step simulator call."""
    with pytest.raises(SystemExit) as exit_:
        scenario_main([str(SCENARIOS / 'office.yaml'), *option])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert option[0] in err and 'finite number of seconds in' in err


def test_run_scenario_bounds_its_periods():
    scenario = Scenario.load(SCENARIOS / 'office.yaml')
    with pytest.raises(ValueError, match='control_period'):
        run_scenario(scenario, control_period=1e6)
    for bad, name in (
        ({'step': 0.5}, 'step'),
        ({'actuator_delay': -1.0}, 'actuator_delay'),
        ({'settle_time': 1e4}, 'settle_time'),
    ):
        with pytest.raises(ValueError, match=f'^{name} must be a finite number of seconds in'):
            run_scenario(scenario, **bad)
    with pytest.raises(TypeError):
        run_scenario(scenario, sim_stepp=0.01)


def test_run_scenario_passes_the_simulator_set_up_through():
    """The simulator options of a run are GroundRobotSim's own keywords (here its wheel slip,
    which run_scenario does not restate): a slipping robot covers the same path more slowly."""
    scenario = Scenario.load(SCENARIOS / 'office.yaml')
    plain = run_scenario(scenario, record=False)
    slipping = run_scenario(scenario, record=False, slip=0.3)
    assert plain.reached and slipping.reached
    assert slipping.time_to_goal > plain.time_to_goal * 1.05
