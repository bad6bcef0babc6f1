"""The navigator core: goal handling, arrival and final turn, stop/resume, parameters."""

import math

import numpy as np
import pytest
from robot_common.robot_config import load_robot_config

from nav_fsm.automaton import Mode
from nav_fsm.navigator import Navigator
from nav_fsm.params import NavParams

CONFIG = load_robot_config()
NO_RETURN = {s.frame_id: math.inf for s in CONFIG.sensors}


def test_idle_without_a_goal_and_a_new_goal_pre_empts():
    navigator = Navigator(CONFIG)
    out = navigator.update(0.0, (0, 0, 0), NO_RETURN)
    assert out.mode == Mode.IDLE and (out.v, out.omega) == (0.0, 0.0)
    navigator.set_goal((2.0, 0.0, 0.0), 0.0)
    out = navigator.update(0.05, (0, 0, 0), NO_RETURN)
    assert out.mode == Mode.GO_TO_GOAL and out.v > 0 and out.omega == pytest.approx(0.0, abs=1e-9)
    navigator.set_goal((0.0, 2.0, 0.0), 0.1)  # pre-empts: now turn left
    out = navigator.update(0.15, (0, 0, 0), NO_RETURN)
    assert out.mode == Mode.GO_TO_GOAL and out.omega > 0
    navigator.cancel(0.2)
    assert navigator.update(0.25, (0, 0, 0), NO_RETURN).mode == Mode.IDLE
    with pytest.raises(ValueError):
        navigator.set_goal((math.nan, 0.0, 0.0), 0.3)


def test_speed_limits_come_from_the_robot_configuration():
    navigator = Navigator(CONFIG, NavParams(cruise_speed=3.0, heading_kp=50.0))
    navigator.set_goal((50.0, 50.0, 0.0), 0.0)
    out = navigator.update(0.0, (0, 0, 0), NO_RETURN)
    assert abs(out.omega) == pytest.approx(CONFIG.max_angular_speed)
    navigator.set_goal((50.0, 0.0, 0.0), 0.1)
    out = navigator.update(0.1, (0, 0, 0), NO_RETURN)
    assert out.v == pytest.approx(CONFIG.max_linear_speed)
    slower = Navigator(CONFIG, NavParams(cruise_speed=3.0, max_linear_speed=0.2))
    slower.set_goal((50.0, 0.0, 0.0), 0.0)
    assert slower.update(0.0, (0, 0, 0), NO_RETURN).v == pytest.approx(0.2)


def test_final_turn_to_the_goal_heading_then_at_goal():
    navigator = Navigator(CONFIG, NavParams(min_dwell=0.0))
    navigator.set_goal((1.0, 0.0, math.pi / 2), 0.0)
    out = navigator.update(0.0, (0.98, 0.0, 0.0), NO_RETURN)  # within 0.05 m, heading 90° off
    assert out.mode == Mode.ALIGN_HEADING and out.v == 0.0 and out.omega > 0
    out = navigator.update(0.1, (0.98, 0.0, math.pi / 2 - 0.01), NO_RETURN)
    assert out.mode == Mode.AT_GOAL and (out.v, out.omega) == (0.0, 0.0)
    assert navigator.reached


def test_stop_and_resume():
    navigator = Navigator(CONFIG)
    navigator.set_goal((2.0, 0.0, 0.0), 0.0)
    navigator.stop(0.1, 'odometry timeout')
    out = navigator.update(0.2, (0, 0, 0), NO_RETURN)
    assert out.mode == Mode.STOPPED and (out.v, out.omega) == (0.0, 0.0)
    navigator.resume(0.3)
    assert navigator.update(0.35, (0, 0, 0), NO_RETURN).mode == Mode.GO_TO_GOAL


def test_an_obstacle_ahead_starts_follow_wall():
    navigator = Navigator(CONFIG, NavParams(min_dwell=0.0))
    navigator.set_goal((3.0, 0.3, 0.0), 0.0)
    readings = dict(NO_RETURN, ir_1_link=0.15, ir_2_link=0.15, sonar_1_link=0.15)
    out = navigator.update(0.0, (0.0, 0.0, 0.0), readings)
    assert out.mode == Mode.FOLLOW_WALL_CW  # goal to the left of the obstacle: (3.29)
    assert out.clearance == pytest.approx(0.15 + 0.1863 - 0.19, abs=0.01)
    assert np.dot(out.u, [0.0, 1.0]) > 0.9 * np.linalg.norm(out.u)


def test_parameters_are_validated():
    with pytest.raises(ValueError, match='unknown'):
        NavParams.from_dict({'cruise_sped': 0.2})
    with pytest.raises(ValueError, match='outside'):
        NavParams.from_dict({'cruise_speed': -1.0})
    with pytest.raises(ValueError, match='tracking'):
        NavParams.from_dict({'tracking': 'magic'})
    with pytest.raises(ValueError, match='wall_distance'):
        NavParams.from_dict({'wall_distance': 0.05, 'unsafe_distance': 0.08})
    with pytest.raises(ValueError):
        NavParams.from_dict({'slow_when_turning': 1})
    assert NavParams.from_dict({'cruise_speed': 1}).cruise_speed == 1.0


def test_the_shipped_parameter_file_matches_the_defaults():
    import yaml
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / 'config' / 'nav_fsm.yaml'
    values = yaml.safe_load(path.read_text())['nav_fsm']['ros__parameters']
    node_only = {'control_rate': 20.0, 'odom_timeout': 0.5, 'sensor_timeout': 1.0}
    defaults = NavParams().to_dict()
    for name, value in values.items():
        assert name in defaults or name in node_only, name
        assert value == defaults.get(name, node_only.get(name)), name
