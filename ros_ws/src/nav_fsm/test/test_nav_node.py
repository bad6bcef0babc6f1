"""nav_fsm_node drives quad_sim's unicycle_sim_node to a goal over ROS (launch-style harness)."""

import math
import signal
import time

import pytest
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from nav_fsm.nodes.nav_fsm_node import SPEC
from robot_common.robot_config import default_config_path
from robot_common.x80sv_interface import shared_topics

pytestmark = [pytest.mark.ros, pytest.mark.slow]

# the office case of §6.2.2: a box on the way from (0, 0) to (2, 0)
WORLD = {'bounds': [-1.0, -1.5, 3.5, 1.5], 'obstacles': [[[0.85, -0.10], [1.20, -0.10], [1.20, 0.35], [0.85, 0.35]]]}
GOAL = (2.0, 0.0, 0.0)
LATCHED = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: The simulated robot's and the navigator's topics, with their types.
GRAPH = shared_topics() + SPEC.topics
#: What the graph tests watch; the mode is latched (every mode since the start).
OBSERVED = ('nav_fsm/mode', 'odom', '/diagnostics', 'cmd_vel')
MODE_QOS = {'nav_fsm/mode': LATCHED}


def nav_status(array, name='/nav_fsm: navigation'):
    """The navigator's status in a /diagnostics array (other nodes publish there too), or None."""
    return next((s for s in array.status if s.name == name), None)


def navigation(array, message_start=None, level=None):
    status = nav_status(array)
    return (
        status is not None
        and (message_start is None or status.message.startswith(message_start))
        and (level is None or status.level == level)
    )


def goal_message(x, y, yaw):
    msg = PoseStamped()
    msg.header.frame_id = 'odom'
    msg.pose.position.x, msg.pose.position.y = float(x), float(y)
    msg.pose.orientation.z, msg.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    return msg


def set_parameters(probe, node_name, **values):
    """Call the node's set_parameters service; returns the list of SetParametersResult."""
    return probe.set_parameters(node_name, values)


def drive_to_goal(probe, modes, odom, timeout):
    goal_pub = probe.publisher(PoseStamped, 'goal_pose')
    probe.wait_for_subscribers(goal_pub)
    odom.wait(1, timeout=20)
    modes.wait(1, timeout=20, predicate=lambda m: m.label == 'idle')  # latched: the mode before the goal
    goal_pub.publish(goal_message(*GOAL))
    modes.wait(1, timeout=timeout, predicate=lambda m: m.label == 'at_goal')
    return goal_pub


@pytest.mark.parametrize('actuator_delay', [0.0, 0.2])
def test_navigates_the_simulated_robot_to_the_goal(nav_graph, probe, actuator_delay):
    sim, nav = nav_graph(WORLD, actuator_delay=actuator_delay)
    modes, odom, status, cmd = probe.collectors(GRAPH, *OBSERVED, qos=MODE_QOS)
    drive_to_goal(probe, modes, odom, timeout=40)

    seen = [m.label for m in modes.snapshot()]
    sequence = [m for i, m in enumerate(seen) if i == 0 or m != seen[i - 1]]
    assert sequence[0] == 'idle'
    assert 'go_to_goal' in sequence
    assert {'follow_wall_cw', 'follow_wall_ccw', 'avoid_obstacle'} & set(sequence)  # the box was avoided
    assert sequence[-2:] == ['align_heading', 'at_goal']

    # at_goal has stopped the robot; the probe may still be working through older odometry
    def settled_at_goal(m):
        pose = m.pose.pose
        yaw = 2 * math.atan2(pose.orientation.z, pose.orientation.w)
        return math.hypot(pose.position.x - GOAL[0], pose.position.y - GOAL[1]) < 0.07 and abs(yaw) < 0.07

    odom.wait(1, timeout=10, predicate=settled_at_goal)
    report = nav_status(status.wait(1, timeout=5, predicate=lambda a: navigation(a, 'at_goal'))[-1])
    values = {kv.key: kv.value for kv in report.values}
    assert report.level == DiagnosticStatus.OK and int(values['mode_switches']) >= 3
    assert int(values['range_returns']) > 0
    assert cmd.snapshot()[-1].linear.x == 0.0 and cmd.snapshot()[-1].angular.z == 0.0
    assert 'collision at' not in sim.output


def test_new_goal_pre_empts_data_timeout_stops_and_shutdown_sends_zero(nav_graph, probe):
    sim, nav = nav_graph(WORLD)
    modes, odom, status, cmd = probe.collectors(GRAPH, *OBSERVED, qos=MODE_QOS)
    # gains are parameters with descriptors: out of range is refused, a valid change is applied
    (refused,) = set_parameters(probe, 'nav_fsm', cruise_speed=-1.0)
    assert not refused.successful
    accepted = set_parameters(probe, 'nav_fsm', tracking='look_ahead', look_ahead=0.08)
    assert [r.successful for r in accepted] == [True, True]
    nav.wait_for_output('navigator parameters updated', timeout=5)
    (wrong,) = set_parameters(probe, 'nav_fsm', tracking='teleport')
    assert not wrong.successful and 'tracking' in wrong.reason

    goal_pub = probe.publisher(PoseStamped, 'goal_pose')
    probe.wait_for_subscribers(goal_pub)
    odom.wait(1, timeout=20)
    goal_pub.publish(goal_message(-0.5, 1.0, 0.0))  # far and to the left
    cmd.wait(5, timeout=10, predicate=lambda m: m.angular.z > 0.1)
    goal_pub.publish(goal_message(0.0, -1.0, 0.0))  # pre-empted: now turn right
    nav.wait_for_output('pre-empts', timeout=5)
    cmd.clear()
    cmd.wait(3, timeout=10, predicate=lambda m: m.angular.z < -0.1)

    sim.send_signal(signal.SIGINT)  # the robot goes silent
    assert sim.wait_for_exit(10) == 0
    modes.wait(1, timeout=10, predicate=lambda m: m.label == 'stopped')
    stopped = status.wait(1, timeout=5, predicate=lambda a: navigation(a, level=DiagnosticStatus.ERROR))
    assert 'no odometry' in nav_status(stopped[-1]).message
    assert cmd.wait(1, timeout=5, predicate=lambda m: m.linear.x == 0.0 and m.angular.z == 0.0)

    cmd.clear()
    nav.send_signal(signal.SIGINT)
    assert nav.wait_for_exit(10) == 0
    assert 'zero velocity sent' in nav.output
    last = cmd.wait(1, timeout=5)[-1]  # the on_shutdown hook's message
    assert (last.linear.x, last.angular.z) == (0.0, 0.0)


def test_range_data_timeout_and_goal_frame_check(launcher, probe):
    """Odometry alone (no range topics): a goal is accepted but the navigator stops with
    'no range data'; a goal in another frame than odom is rejected (no TF in this node)."""
    from sensor_msgs.msg import Range

    nav = launcher.run(
        'nav_fsm',
        'nav_fsm_node',
        ros_args=['--params-file', str(default_config_path())],
        params={'sensor_timeout': 0.5},
    )
    nav.wait_for_output('ready', timeout=20)
    modes, status, cmd = probe.collectors(GRAPH, 'nav_fsm/mode', '/diagnostics', 'cmd_vel', qos=MODE_QOS)
    goal_pub, odom_pub, range_pub = probe.publishers(GRAPH, 'goal_pose', 'odom', 'ir_1', matched=1)

    def feed(seconds, with_ranges):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            odom = Odometry()
            odom.header.frame_id = 'odom'
            odom.pose.pose.orientation.w = 1.0
            odom_pub.publish(odom)
            if with_ranges:
                range_pub.publish(Range(range=math.inf, min_range=0.1, max_range=0.8))
            time.sleep(0.05)

    wrong = goal_message(1.0, 0.0, 0.0)
    wrong.header.frame_id = 'map'
    goal_pub.publish(wrong)
    nav.wait_for_output('rejected goal', timeout=5)
    feed(0.5, with_ranges=True)
    goal_pub.publish(goal_message(1.0, 0.0, 0.0))
    feed(0.5, with_ranges=True)
    assert cmd.wait(1, timeout=5, predicate=lambda m: m.linear.x > 0.0)  # driving
    feed(1.5, with_ranges=False)  # the rangers go silent
    modes.wait(1, timeout=5, predicate=lambda m: m.label == 'stopped')
    report = status.wait(1, timeout=5, predicate=lambda a: navigation(a, level=DiagnosticStatus.ERROR))
    assert 'no range data' in nav_status(report[-1]).message
    assert {kv.key: kv.value for kv in nav_status(report[-1]).values}['goals_rejected'] == '1'
    assert cmd.snapshot()[-1].linear.x == 0.0
    feed(0.5, with_ranges=True)  # data back: resumes
    modes.wait(2, timeout=5, predicate=lambda m: m.label == 'go_to_goal')  # the second entry
    nav.wait_for_output('data back: resuming', timeout=5)


def test_a_goal_inside_an_obstacle_ends_in_unreachable_with_the_reason(nav_graph, probe):
    """Issue 16 item 11: before, the node circled the box for ever. The node has no map, so the
    navigator's loop diagnosis (a loop each way round the box without progress) must find it."""
    box = {
        'bounds': [-1.0, -1.5, 3.5, 1.5],
        'obstacles': [[[1.0, -0.175], [1.35, -0.175], [1.35, 0.175], [1.0, 0.175]]],
    }
    sim, nav = nav_graph(box)
    modes, odom, status, cmd = probe.collectors(GRAPH, *OBSERVED, qos=MODE_QOS)
    goal_pub = probe.publisher(PoseStamped, 'goal_pose')
    probe.wait_for_subscribers(goal_pub)
    odom.wait(1, timeout=20)
    modes.wait(1, timeout=20, predicate=lambda m: m.label == 'idle')
    goal_pub.publish(goal_message(1.175, 0.0, 0.0))
    # 40-80 s simulated; the deadline is on /clock, so a loaded machine only makes the wait longer
    modes.wait(1, predicate=lambda m: m.label == 'unreachable', sim_timeout=150.0)
    report = status.wait(1, timeout=10, predicate=lambda a: navigation(a, 'goal unreachable'))
    values = {kv.key: kv.value for kv in nav_status(report[-1]).values}
    assert nav_status(report[-1]).level == DiagnosticStatus.ERROR
    assert values['mode'] == 'unreachable' and values['unreachable_reason'].startswith('goal unreachable: 2 circuits')
    assert cmd.wait(1, timeout=5, predicate=lambda m: m.linear.x == 0.0 and m.angular.z == 0.0)
    assert 'mode unreachable (goal unreachable' in nav.output
