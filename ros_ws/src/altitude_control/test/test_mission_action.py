"""The altitude_mission action of altitude_controller: flown on quad_sim_node by an action client,
a waypoint that times out (failed, with the reason, logged at WARN), invalid goals, cancel,
stop_mission and altitude_setpoint aborting a goal, and ``./ros2 action send_goal``.

The flight runs on the simulator's /clock (``use_sim_time``) and waits on events with generous
wall deadlines; the controller-only tests feed it a constant altitude from the probe.
"""

from __future__ import annotations

import math
import subprocess
from pathlib import Path

import pytest
from action_msgs.msg import GoalStatus
from adaptive_nav_interfaces.action import AltitudeMission
from adaptive_nav_interfaces.msg import ControllerState
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import Range
from std_msgs.msg import Empty, Float64, String

from altitude_control.nodes.altitude_controller import SPEC
from robot_common.ardrone_interface import TOPICS as DRONE_TOPICS
from ros_harness import wait_ready

pytestmark = [pytest.mark.ros]

#: The topics of the drone (driver or simulator) and of the controller, with their types.
GRAPH = DRONE_TOPICS + SPEC.topics

Result = AltitudeMission.Result
ROS2 = str(Path(__file__).resolve().parents[4] / 'ros2')
WALL_TIMEOUT = 120.0
#: The dissertation's ±1 m/s on both ends; ardrone_autonomy's normalized cmd_vel (both defaults).
VZ_MAX = {'control_vz_max': 1.0}


class MissionClient:
    """An rclpy ActionClient for altitude_mission on the probe's node, its feedback collected."""

    def __init__(self, probe, name: str = 'altitude_mission'):
        from rclpy.action import ActionClient

        self.probe = probe
        with probe._lock:
            self.client = ActionClient(probe.node, AltitudeMission, name)
        probe.wait_until(self.client.server_is_ready, 30, f'the {name} server')
        self.feedback: list = []

    def send(self, altitudes, dwell_times=(), land_at_end: bool = False):
        goal = AltitudeMission.Goal(
            altitudes=[float(a) for a in altitudes],
            dwell_times=[float(d) for d in dwell_times],
            land_at_end=land_at_end,
        )
        future = self.client.send_goal_async(goal, feedback_callback=lambda m: self.feedback.append(m.feedback))
        self.probe.wait_until(future.done, 20, 'the goal response')
        handle = future.result()
        assert handle.accepted
        return handle

    def result(self, handle, timeout: float = WALL_TIMEOUT):
        future = handle.get_result_async()
        self.probe.wait_until(future.done, timeout, 'the altitude_mission result')
        return future.result()


@pytest.mark.slow
def test_an_action_client_flies_the_mission_on_the_simulated_drone(launcher, probe):
    sim = launcher.run('quad_sim', 'quad_sim_node', params={'actuator_delay': 0.37, 'real_time_factor': 2.0, **VZ_MAX})
    ctl = launcher.run(
        'altitude_control',
        'altitude_controller',
        params={'use_sim_time': True, 'controller': 'pv', 'mission_tolerance': 0.05, **VZ_MAX},
    )
    wait_ready(sim, ctl)
    sonar, states, lands = probe.collectors(GRAPH, 'sonar_height', 'altitude_controller/state', 'land')
    (takeoff,) = probe.publishers(GRAPH, 'takeoff')
    probe.wait_for_subscriber_node('takeoff', 'quad_sim')
    takeoff.publish(Empty())
    sonar.wait(1, WALL_TIMEOUT, lambda m: m.range > 0.9)  # take-off hovers at about 1 m
    client = MissionClient(probe)
    handle = client.send([1.5, 0.8], [1.5, 1.5], land_at_end=True)
    outcome = client.result(handle)
    result = outcome.result
    assert outcome.status == GoalStatus.STATUS_SUCCEEDED, result
    assert result.success and result.error_code == Result.NONE and result.waypoints_reached == 2
    assert lands.wait(1, 20.0)  # land_at_end
    feedback = client.feedback
    assert {f.current_waypoint for f in feedback} == {1, 2} and all(f.waypoint_count == 2 for f in feedback)
    assert [f.setpoint for f in feedback if f.current_waypoint == 2][-1] == pytest.approx(0.8)
    last = [f for f in feedback if f.current_waypoint == 2][-1]
    # reached within mission_tolerance, then held through the dwell (the delay lets it drift a little)
    assert abs(last.error) <= 0.1 and last.error == pytest.approx(last.setpoint - last.altitude)
    times = [f.mission_time.sec + f.mission_time.nanosec * 1e-9 for f in feedback]
    assert times == sorted(times) and times[-1] > 3.0  # two 1.5 s dwells plus the approaches, in sim time
    # the controller state carries the mission for plots: waypoint index / count / altitude
    during = [m for m in states.snapshot() if m.waypoint_index > 0]
    assert {m.waypoint_index for m in during} == {1, 2} and {m.waypoint_count for m in during} == {2}
    assert {m.waypoint_altitude for m in during} == {1.5, 0.8}
    assert all(m.output_units == ControllerState.UNITS_NORMALIZED and abs(m.control) <= 1.0 for m in states.snapshot())


def test_under_sim_time_a_goal_before_the_first_clock_is_rejected_then_one_after_runs(launcher, probe):
    """Accepted before the first /clock, a goal would be stamped 0 and rclpy would drop its result at
    the first /clock (STATUS_UNKNOWN to a client asking for it); so it is rejected with a reason."""
    from builtin_interfaces.msg import Time
    from rosgraph_msgs.msg import Clock

    ctl = launcher.run('altitude_control', 'altitude_controller', params={'use_sim_time': True, 'controller': 'pv'})
    ctl.wait_for_output('ready', timeout=30)
    client = MissionClient(probe)
    future = client.client.send_goal_async(AltitudeMission.Goal(altitudes=[0.5], dwell_times=[1.0]))
    probe.wait_until(future.done, 20, 'the goal response')
    assert not future.result().accepted
    ctl.wait_for_output('altitude_mission goal rejected: no time yet', timeout=10)

    diagnostics = probe.subscribe(DiagnosticArray, '/diagnostics')
    clock = probe.publisher(Clock, '/clock')
    probe.wait_for_subscribers(clock)
    clock.publish(Clock(clock=Time(sec=1_800_000_000)))  # a simulator's time starts at the wall time
    diagnostics.wait(1, WALL_TIMEOUT)  # its ROS-time diagnostics timer ran: the node has the time
    handle = client.send([0.5], [1.0])
    stop = probe.publisher(Empty, 'stop_mission')
    probe.wait_for_subscribers(stop)
    stop.publish(Empty())
    outcome = client.result(handle)
    assert outcome.status == GoalStatus.STATUS_ABORTED  # its result kept, not STATUS_UNKNOWN
    assert outcome.result.error_code == Result.ABORTED


def _controller_with_constant_altitude(launcher, probe, altitude: float, **params):
    """altitude_controller (wall clock) fed ``altitude`` at 20 Hz by the probe; returns the process."""
    ctl = launcher.run('altitude_control', 'altitude_controller', params={'controller': 'pv', **params})
    ctl.wait_for_output('ready', timeout=30)
    sonar = probe.publisher(Range, 'sonar_height')
    probe.wait_for_subscribers(sonar)
    with probe._lock:
        probe.node.create_timer(
            0.05,
            lambda: sonar.publish(Range(range=altitude, radiation_type=Range.ULTRASOUND, min_range=0.0, max_range=6.0)),
        )
    return ctl


def test_a_waypoint_that_times_out_fails_the_goal_with_the_reason_and_a_warning(launcher, probe):
    ctl = _controller_with_constant_altitude(launcher, probe, 0.5, mission_approach_timeout=1.0)
    progress = probe.subscribe(String, 'altitude_controller/mission')
    client = MissionClient(probe)
    handle = client.send([0.5, 1.5], [0.2, 1.0])  # the first is reached at once, the second never
    outcome = client.result(handle, 30.0)
    result = outcome.result
    assert outcome.status == GoalStatus.STATUS_ABORTED
    assert not result.success and result.error_code == Result.WAYPOINT_TIMEOUT
    assert result.error_msg == 'waypoint 2/2 (1.50 m) not reached within 1 s' and result.waypoints_reached == 1
    ctl.wait_for_output(r'WARN.*mission failed: waypoint 2/2 \(1\.50 m\) not reached within 1 s', timeout=10)
    assert progress.wait(1, 10.0, lambda m: m.data.startswith('failed 2/2'))

    invalid = client.result(client.send([1.0, math.nan], [1.0, 1.0]), 20.0)
    assert invalid.status == GoalStatus.STATUS_ABORTED and invalid.result.error_code == Result.INVALID_GOAL
    assert 'waypoint 1' in invalid.result.error_msg
    mismatched = client.result(client.send([1.0, 1.2], [1.0]), 20.0)
    assert mismatched.result.error_code == Result.INVALID_GOAL and 'dwell' in mismatched.result.error_msg
    assert client.result(client.send([]), 20.0).result.error_msg == 'the goal has no waypoint'


def test_cancel_stop_mission_and_a_setpoint_end_a_goal_with_their_result(launcher, probe):
    _controller_with_constant_altitude(launcher, probe, 0.5)
    client = MissionClient(probe)
    feedback_seen = lambda: bool(client.feedback)  # noqa: E731

    handle = client.send([1.5])
    probe.wait_until(feedback_seen, 20, 'feedback of the first goal')
    cancel = handle.cancel_goal_async()
    probe.wait_until(cancel.done, 20, 'the cancel response')
    outcome = client.result(handle, 20.0)
    assert outcome.status == GoalStatus.STATUS_CANCELED and outcome.result.error_code == Result.CANCELED

    for topic, message, reason in (
        ('stop_mission', Empty(), 'stopped by stop_mission'),
        ('altitude_setpoint', Float64(data=0.7), 'aborted by an altitude_setpoint'),
    ):
        client.feedback.clear()
        handle = client.send([1.5])
        probe.wait_until(feedback_seen, 20, f'feedback before {topic}')
        publisher = probe.publisher(type(message), topic)
        probe.wait_for_subscriber_node(topic, 'altitude_controller')
        publisher.publish(message)
        outcome = client.result(handle, 20.0)
        assert outcome.status == GoalStatus.STATUS_ABORTED, topic
        assert outcome.result.error_code == Result.ABORTED and outcome.result.error_msg == reason

    # a second goal pre-empts the first: the first ends ABORTED, the second runs
    client.feedback.clear()
    first = client.send([1.5])
    probe.wait_until(feedback_seen, 20, 'feedback of the pre-empted goal')
    second = client.send([0.5], [0.1])
    assert client.result(first, 20.0).result.error_msg == 'aborted by a new altitude_mission goal'
    assert client.result(second, 20.0).status == GoalStatus.STATUS_SUCCEEDED


def test_ros2_action_send_goal_reaches_the_mission_action(launcher, probe, ros_env):
    _controller_with_constant_altitude(launcher, probe, 0.5)
    MissionClient(probe)  # the server is discoverable
    goal = subprocess.run(
        [
            ROS2,
            'action',
            'send_goal',
            '/altitude_mission',
            'adaptive_nav_interfaces/action/AltitudeMission',
            '{altitudes: [0.5], dwell_times: [1.0], land_at_end: false}',
            '--feedback',
        ],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=90,
    )
    assert goal.returncode == 0, goal.stderr
    out = goal.stdout
    assert 'Goal accepted with ID:' in out and 'current_waypoint: 1' in out
    assert 'success: true' in out and 'waypoints_reached: 1' in out
    assert out.rstrip().endswith('Goal finished with status: SUCCEEDED')
