"""The controller's output units and its own saturation (ROS-free), and AltitudeMission goals."""

import math

import pytest

from altitude_control import output_units as ou
from altitude_control.missions import ABORTED, FAILED, TIMEOUT, MissionRunner, Waypoint, mission_from_goal


def test_normalized_is_a_fraction_of_control_vz_max_and_si_is_m_per_s():
    assert ou.command_value(0.35, 'normalized', 0.7) == pytest.approx(0.5)
    assert ou.command_value(0.35, 'si', 0.7) == pytest.approx(0.35)
    # with control_vz_max = 1 m/s the two modes send the same number (the demos' setting)
    assert ou.command_value(-0.8, 'normalized', 1.0) == ou.command_value(-0.8, 'si', 1.0)
    with pytest.raises(ValueError, match='output_units must be one of normalized, si'):
        ou.command_value(0.1, 'mm/s', 0.7)


def test_the_saturation_never_exceeds_the_drones_limit():
    assert ou.saturation_limit(1.0, 0.7) == 0.7  # the dissertation's ±1 m/s on a 0.7 m/s drone
    assert ou.saturation_limit(0.5, 0.7) == 0.5
    for bad in ((0.0, 0.7), (1.0, math.nan), (-1.0, 1.0)):
        with pytest.raises(ValueError):
            ou.saturation_limit(*bad)
    # a saturated command is exactly ±1 in normalized units: the drone has nothing to clip
    limit = ou.saturation_limit(1.0, 0.7)
    assert ou.command_value(limit, 'normalized', 0.7) == pytest.approx(1.0)


def test_goals_become_waypoints_or_a_reason():
    assert mission_from_goal([1.0, 2.0], [5.0, 0.0]) == (Waypoint(1.0, 5.0), Waypoint(2.0, 0.0))
    assert mission_from_goal([1.5], []) == (Waypoint(1.5, 0.0),)
    for altitudes, dwells, reason in (
        ([], [], 'no waypoint'),
        ([1.0, 2.0], [1.0], 'dwell times'),
        ([math.inf], [], 'waypoint 0'),
        ([0.0], [], 'outside'),
        ([1.0], [-1.0], 'must be >= 0'),
    ):
        with pytest.raises(ValueError, match=reason):
            mission_from_goal(altitudes, dwells)


def test_the_runner_says_why_a_mission_failed_and_counts_reached_waypoints():
    runner = MissionRunner([(1.0, 0.5), (2.0, 0.5)], tolerance=0.1, approach_timeout=2.0)
    runner.start(0.0)
    runner.update(0.1, 1.0)  # reached: dwell
    runner.update(0.7, 1.0)  # dwell over: approach 2 m
    assert runner.reached == 1 and runner.index == 1
    runner.update(3.0, 1.0)  # not reached within 2 s
    assert runner.state == FAILED and runner.failure == TIMEOUT and runner.finished
    other = MissionRunner([(1.0, 0.5)])
    other.start(0.0)
    other.abort('stopped by stop_mission')
    assert other.failure == ABORTED and other.message == 'stopped by stop_mission'
