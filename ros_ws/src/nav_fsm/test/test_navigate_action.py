"""nav_fsm_node's navigate_to_pose action, nav_fsm/goal, nav_fsm/path and its TF goal frames, on the
simulated X80SV (quad_sim unicycle_sim_node) and from ``./ros2 action``."""

from __future__ import annotations

import math
import re
import subprocess
from pathlib import Path

import pytest
import yaml
from action_msgs.msg import GoalStatus
from adaptive_nav_interfaces.action import NavigateToPose
from adaptive_nav_interfaces.msg import NavMode
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, TransformStamped
from nav_msgs.msg import Odometry, Path as PathMsg
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from tf2_msgs.msg import TFMessage

from robot_common.robot_config import default_config_path

pytestmark = [pytest.mark.ros, pytest.mark.slow]

ROOT = Path(__file__).resolve().parents[4]
LATCHED = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
Result = NavigateToPose.Result
# one box, well away from the goals used here (their straight lines are free)
WORLD = {'bounds': [-2.0, -2.0, 4.0, 2.0], 'obstacles': [[[2.5, -1.9], [3.0, -1.9], [3.0, -1.4], [2.5, -1.4]]]}


def pose_stamped(x: float, y: float, yaw: float = 0.0, frame: str = 'odom') -> PoseStamped:
    msg = PoseStamped()
    msg.header.frame_id = frame
    msg.pose.position.x, msg.pose.position.y = float(x), float(y)
    msg.pose.orientation.z, msg.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    return msg


class GoalClient:
    """An rclpy ActionClient on the probe's node, with its feedback collected."""

    def __init__(self, probe):
        from rclpy.action import ActionClient

        self.probe = probe
        with probe._lock:
            self.client = ActionClient(probe.node, NavigateToPose, 'navigate_to_pose')
        probe.wait_until(self.client.server_is_ready, 30, 'the navigate_to_pose server')
        self.feedback: list = []

    def send(self, goal_pose: PoseStamped, behavior_tree: str = ''):
        future = self.client.send_goal_async(
            NavigateToPose.Goal(pose=goal_pose, behavior_tree=behavior_tree),
            feedback_callback=lambda m: self.feedback.append(m.feedback),
        )
        self.probe.wait_until(future.done, 20, 'the goal response')
        handle = future.result()
        assert handle.accepted
        return handle

    def result(self, handle, timeout: float):
        future = handle.get_result_async()
        self.probe.wait_until(future.done, timeout, 'the navigate_to_pose result')
        return future.result()


def test_mode_enum_maps_one_to_one_onto_the_navmode_constants():
    from nav_fsm.automaton import Mode
    from nav_fsm.nodes.nav_fsm_node import NAV_MODE_CODES

    constants = {
        name: value
        for name, value in vars(NavMode).items()
        if name.isupper() and isinstance(value, int) and not name.startswith('_')
    }
    assert set(constants) == {mode.name for mode in Mode}
    assert {NAV_MODE_CODES[mode] for mode in Mode} == set(constants.values())
    assert len(set(constants.values())) == len(constants)
    assert all(NAV_MODE_CODES[mode] == constants[mode.name] for mode in Mode)


def test_shipped_yaml_matches_the_parameter_declarations():
    from nav_fsm.nodes.nav_fsm_node import SPEC

    shipped_file = ROOT / 'ros_ws/src/nav_fsm/config/nav_fsm.yaml'
    shipped = yaml.safe_load(shipped_file.read_text())['nav_fsm']['ros__parameters']
    assert set(shipped) <= set(SPEC.names)
    for name, value in shipped.items():
        assert SPEC[name].default == value, name


def test_action_drives_to_the_goal_with_feedback_and_publishes_goal_and_path(nav_graph, probe):
    nav_graph(WORLD, nav_params={'path_max_poses': 10})
    odom = probe.subscribe(Odometry, 'odom')
    modes = probe.subscribe(NavMode, 'nav_fsm/mode', qos=LATCHED)
    goals = probe.subscribe(PoseStamped, 'nav_fsm/goal', qos=LATCHED)
    paths = probe.subscribe(PathMsg, 'nav_fsm/path', qos=LATCHED)
    odom.wait(1, timeout=30)
    client = GoalClient(probe)
    handle = client.send(pose_stamped(1.2, 0.6, math.pi / 2))
    # EXECUTING while driven (the goal is driven by the node's timer, not by an execute callback)
    probe.wait_until(
        lambda: client.feedback and handle.status == GoalStatus.STATUS_EXECUTING, 30, 'feedback of an executing goal'
    )
    answer = client.result(handle, timeout=90)
    assert answer.status == GoalStatus.STATUS_SUCCEEDED
    assert answer.result.success and answer.result.error_code == Result.NONE and answer.result.error_msg == ''

    feedback = client.feedback
    assert len(feedback) >= 3
    span = feedback[-1].navigation_time.sec + feedback[-1].navigation_time.nanosec * 1e-9
    print(
        f'navigate_to_pose: {len(feedback)} feedback messages over {span:.1f} s simulated '
        f'({len(feedback) / span:.1f} Hz)'
    )
    distances = [f.distance_remaining for f in feedback]
    assert distances[0] > 1.0 and distances[-1] < 0.3 and distances[-1] < distances[0]
    times = [f.navigation_time.sec + f.navigation_time.nanosec * 1e-9 for f in feedback]
    assert times == sorted(times) and times[-1] > 2.0  # simulated seconds on the way
    assert {f.mode.label for f in feedback} <= {
        'go_to_goal',
        'align_heading',
        'avoid_obstacle',
        'follow_wall_cw',
        'follow_wall_ccw',
    }
    assert all(f.current_pose.header.frame_id == 'odom' for f in feedback)
    assert feedback[-1].current_pose.pose.position.y > 0.3
    assert modes.wait(1, timeout=10, predicate=lambda m: m.mode == NavMode.AT_GOAL and m.label == 'at_goal')

    goal = goals.wait(1, timeout=10)[-1]
    assert goal.header.frame_id == 'odom' and (goal.pose.position.x, goal.pose.position.y) == (1.2, 0.6)
    # bounded: the oldest poses were dropped; decimated: a kept pose moved 5 cm or turned 0.2 rad
    path = paths.wait(
        1,
        timeout=10,
        predicate=lambda p: (
            len(p.poses) == 10
            and math.hypot(p.poses[-1].pose.position.x - 1.2, p.poses[-1].pose.position.y - 0.6) < 0.1
        ),
    )[-1]
    assert path.header.frame_id == 'odom' and all(p.header.frame_id == 'odom' for p in path.poses)
    assert all(len(p.poses) <= 10 for p in paths.snapshot())

    def yaw(p):
        return 2 * math.atan2(p.pose.orientation.z, p.pose.orientation.w)

    for a, b in zip(path.poses, path.poses[1:]):
        step = math.hypot(b.pose.position.x - a.pose.position.x, b.pose.position.y - a.pose.position.y)
        assert step >= 0.05 - 1e-9 or abs(math.remainder(yaw(b) - yaw(a), math.tau)) >= 0.2 - 1e-9


def test_a_goal_is_pre_empted_then_cancelled_and_the_robot_stops_within_the_cmd_vel_timeout(nav_graph, probe):
    # real time: the stop is timed against the simulator's cmd_vel_timeout (0.5 s simulated); generous
    # data timeouts, so that a stall of the loaded machine does not end the goal (NO_VALID_CONTROL)
    nav_graph(WORLD, real_time_factor=1.0, nav_params={'odom_timeout': 2.0, 'sensor_timeout': 2.0})
    odom = probe.subscribe(Odometry, 'odom')
    modes = probe.subscribe(NavMode, 'nav_fsm/mode', qos=LATCHED)
    odom.wait(1, timeout=30)
    client = GoalClient(probe)
    first = client.send(pose_stamped(-1.5, -1.0))
    second = client.send(pose_stamped(3.2, 0.5))
    pre_empted = client.result(first, timeout=20)
    assert pre_empted.status == GoalStatus.STATUS_ABORTED
    assert pre_empted.result.error_code == Result.PREEMPTED and 'pre-empted' in pre_empted.result.error_msg

    outcome = second.get_result_async()

    def driving() -> bool:
        return sum(m.twist.twist.linear.x > 0.1 for m in odom.snapshot()) >= 5

    probe.wait_until(lambda: outcome.done() or driving(), 40, 'the robot driving to the second goal')
    assert not outcome.done(), f'the second goal ended before the cancel: {outcome.result()}'
    cancel_from = odom.snapshot()[-1].header.stamp
    cancel = second.cancel_goal_async()
    probe.wait_until(cancel.done, 20, 'the cancel response')
    assert len(cancel.result().goals_canceling) == 1
    answer = client.result(second, timeout=20)
    assert answer.status == GoalStatus.STATUS_CANCELED and not answer.result.success
    assert modes.wait(1, timeout=10, predicate=lambda m: m.label == 'idle' and 'cancelled' in m.reason)

    def stamp(msg):
        return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9

    t0 = cancel_from.sec + cancel_from.nanosec * 1e-9
    stopped = odom.wait(
        1,
        timeout=10,
        predicate=lambda m: (
            stamp(m) > t0 and abs(m.twist.twist.linear.x) < 1e-3 and abs(m.twist.twist.angular.z) < 1e-3
        ),
    )[0]
    assert stamp(stopped) - t0 < 0.5, f'stopped {stamp(stopped) - t0:.3f} s after the cancel'
    print(f'cancel: odometry twist zero {stamp(stopped) - t0:.3f} s (simulated) after the cancel request')
    later = [m for m in odom.snapshot() if stamp(m) > stamp(stopped)]
    assert all(abs(m.twist.twist.linear.x) < 1e-3 for m in later)  # and stays stopped

    # a goal on the goal_pose topic pre-empts a running action goal too
    third = client.send(pose_stamped(1.0, -1.0))
    topic = probe.publisher(PoseStamped, 'goal_pose')
    probe.wait_for_subscribers(topic)
    topic.publish(pose_stamped(0.5, 0.5))
    replaced = client.result(third, timeout=20)
    assert replaced.status == GoalStatus.STATUS_ABORTED and replaced.result.error_code == Result.PREEMPTED
    assert 'goal_pose' in replaced.result.error_msg


def test_under_sim_time_goals_wait_for_the_first_clock_and_data_for_its_timeout(launcher, probe):
    """use_sim_time and no /clock yet: a goal is rejected with a reason (accepted, it would be
    stamped 0 and its result dropped at the first /clock). With time and no odometry ever, an
    accepted goal is stopped only once it has waited odom_timeout for its first odometry."""
    from builtin_interfaces.msg import Time
    from rosgraph_msgs.msg import Clock

    nav = launcher.run(
        'nav_fsm',
        'nav_fsm_node',
        ros_args=['--params-file', str(default_config_path())],
        params={'use_sim_time': True, 'odom_timeout': 1.5},
    )
    nav.wait_for_output('ready', timeout=30)
    diagnostics = probe.subscribe(DiagnosticArray, '/diagnostics')
    client = GoalClient(probe)
    future = client.client.send_goal_async(NavigateToPose.Goal(pose=pose_stamped(1.0, 0.0)))
    probe.wait_until(future.done, 20, 'the goal response')
    assert not future.result().accepted
    nav.wait_for_output('navigate_to_pose goal rejected: no time yet', timeout=10)

    def status(array: DiagnosticArray) -> dict:
        return next(
            ({kv.key: kv.value for kv in s.values} for s in array.status if s.name == '/nav_fsm: navigation'), {}
        )

    diagnostics.wait(1, timeout=20, predicate=lambda a: status(a).get('goals_rejected') == '1')
    assert status(diagnostics.snapshot()[-1]).get('clock_started') == 'false'

    clock = probe.publisher(Clock, '/clock')
    probe.wait_for_subscribers(clock)
    clock.publish(Clock(clock=Time(sec=1_800_000_000)))  # a simulator's time starts at the wall time
    diagnostics.wait(1, timeout=20, predicate=lambda a: status(a).get('clock_started') == 'true')
    sent = client.send(pose_stamped(1.0, 0.0))
    waited = probe.node.get_clock().now()
    answer = client.result(sent, timeout=20)
    waited = (probe.node.get_clock().now() - waited).nanoseconds * 1e-9
    assert answer.status == GoalStatus.STATUS_ABORTED  # its result kept, not STATUS_UNKNOWN
    assert answer.result.error_code == Result.NO_VALID_CONTROL and 'no odometry' in answer.result.error_msg
    assert waited >= 1.5 - 0.1, f'stopped {waited:.2f} s after the goal, before odom_timeout'


def test_goal_frames_unknown_is_tf_error_known_is_transformed(launcher, probe):
    """nav_fsm_node alone (no odometry): goal frames are resolved on acceptance; the goal that is
    accepted then ends with NO_VALID_CONTROL, since no odometry arrives."""
    nav = launcher.run(
        'nav_fsm',
        'nav_fsm_node',
        ros_args=['--params-file', str(default_config_path())],
        params={'frame_prefix': 'x80sv/'},
    )
    nav.wait_for_output('ready', timeout=30)
    goals = probe.subscribe(PoseStamped, 'nav_fsm/goal', qos=LATCHED)
    diagnostics = probe.subscribe(DiagnosticArray, '/diagnostics')
    client = GoalClient(probe)

    unknown = client.result(client.send(pose_stamped(1.0, 0.0, frame='map')), timeout=20)
    assert unknown.status == GoalStatus.STATUS_ABORTED and unknown.result.error_code == Result.TF_ERROR
    assert "'map'" in unknown.result.error_msg and 'x80sv/odom' in unknown.result.error_msg
    bad_tree = client.result(client.send(pose_stamped(1.0, 0.0, frame='x80sv/odom'), behavior_tree='x.xml'), timeout=20)
    assert bad_tree.result.error_code == Result.INVALID_GOAL

    # map -> x80sv/odom: odom's origin at (2, 1) in map, turned by +90°
    static = probe.publisher(
        TFMessage,
        '/tf_static',
        QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL),
    )
    edge = TransformStamped()
    edge.header.frame_id, edge.child_frame_id = 'map', 'x80sv/odom'
    edge.transform.translation.x, edge.transform.translation.y = 2.0, 1.0
    edge.transform.rotation.z, edge.transform.rotation.w = math.sin(math.pi / 4), math.cos(math.pi / 4)
    static.publish(TFMessage(transforms=[edge]))
    diagnostics.wait(
        1,
        timeout=20,
        predicate=lambda a: any(
            s.name == '/nav_fsm: navigation' and {kv.key: kv.value for kv in s.values}.get('tf_frames') == '2'
            for s in a.status
        ),
    )  # the node has received the transform
    answer = client.result(client.send(pose_stamped(2.0, 3.0, math.pi, frame='map')), timeout=20)
    assert answer.status == GoalStatus.STATUS_ABORTED
    assert answer.result.error_code == Result.NO_VALID_CONTROL and 'no odometry' in answer.result.error_msg
    goal = goals.wait(1, timeout=10)[-1]
    # map (2, 3) is 2 m along map's y from odom's origin = 2 m along odom's x; heading π - π/2
    assert goal.header.frame_id == 'x80sv/odom'
    assert abs(goal.pose.position.x - 2.0) < 1e-9 and abs(goal.pose.position.y) < 1e-9
    assert abs(2 * math.atan2(goal.pose.orientation.z, goal.pose.orientation.w) - math.pi / 2) < 1e-9
    assert "cannot transform the goal from 'map'" in nav.output


def test_ros2_action_list_and_send_goal_with_feedback(nav_graph, probe, ros_env):
    nav_graph(WORLD)
    probe.wait_for_topic(Odometry, 'odom', timeout=30)
    ros2 = str(ROOT / 'ros2')
    listed = None
    for _ in range(4):  # a fresh participant per call: bounded wait for discovery
        listed = subprocess.run(
            [ros2, 'action', 'list', '-t', '--spin-time', '4'], env=ros_env, capture_output=True, text=True, timeout=60
        )
        if '/navigate_to_pose' in listed.stdout:
            break
    assert '/navigate_to_pose [adaptive_nav_interfaces/action/NavigateToPose]' in listed.stdout.splitlines()
    goal = (
        '{pose: {header: {frame_id: odom}, pose: {position: {x: 0.8, y: -0.5}, '
        'orientation: {z: -0.3826834, w: 0.9238795}}}}'
    )
    sent = subprocess.run(
        [
            ros2,
            'action',
            'send_goal',
            'navigate_to_pose',
            'adaptive_nav_interfaces/action/NavigateToPose',
            goal,
            '--feedback',
        ],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert sent.returncode == 0, sent.stdout + sent.stderr
    out = sent.stdout
    assert re.search(r'Goal accepted with ID: [0-9a-f]{32}\n', out)
    assert out.count('Feedback:') >= 2 and 'distance_remaining:' in out and 'label: go_to_goal' in out
    assert 'success: true' in out and out.rstrip().endswith('Goal finished with status: SUCCEEDED')


def test_two_namespaced_navigators_report_distinct_diagnostics(launcher, probe):
    """Issue 12 §6: the status name carries the node's fully qualified name, hardware_id the robot."""
    for name in ('robot_a', 'robot_b'):
        launcher.run(
            'nav_fsm',
            'nav_fsm_node',
            ros_args=['--params-file', str(default_config_path()), '-r', f'__ns:=/{name}'],
            params={'frame_prefix': f'{name}/'},
        ).wait_for_output('ready', timeout=30)
    diagnostics = probe.subscribe(DiagnosticArray, '/diagnostics')
    wanted = {'/robot_a/nav_fsm: navigation': 'robot_a/base_link', '/robot_b/nav_fsm: navigation': 'robot_b/base_link'}

    def seen():
        return {s.name: s.hardware_id for a in diagnostics.snapshot() for s in a.status}

    probe.wait_until(lambda: set(wanted) <= set(seen()), 20, 'both navigators on /diagnostics')
    assert {k: v for k, v in seen().items() if k in wanted} == wanted
    assert not any(name == 'nav_fsm: navigation' or name == '/nav_fsm: navigation' for name in seen())
