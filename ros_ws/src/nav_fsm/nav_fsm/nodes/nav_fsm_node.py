"""nav_fsm_node: go-to-goal / avoid-obstacle / follow-wall navigation of the X80SV (docs/architecture.md §3).

Subscribes ``odom`` (nav_msgs/Odometry), ``ir_0`` … ``ir_6`` and ``sonar_0`` … ``sonar_2``
(sensor_msgs/Range, REP 117) with the sensor-data QoS, and ``goal_pose``
(geometry_msgs/PoseStamped, in the odometry frame; a new goal pre-empts the current one).
Publishes ``cmd_vel`` (geometry_msgs/Twist, or TwistStamped with ``stamped:=true``) at
``control_rate``, ``nav_fsm/mode`` (std_msgs/String, latched, on every change) and
``nav_fsm/status`` (diagnostic_msgs/DiagnosticArray, 1 Hz). Without odometry for ``odom_timeout``
or range data for ``sensor_timeout`` it stops (mode ``stopped``, status ERROR) and resumes when
data returns. A goal the navigator diagnoses as unreachable (loops round the blocking boundary
without progress) ends in mode ``unreachable``: zero velocity, status ERROR with the reason (also
the ``unreachable_reason`` value), logged at ERROR; a new goal leaves it. On shutdown it sends zero
velocity.

All mathematics is in :class:`nav_fsm.navigator.Navigator`; this node converts messages and
parameters. The navigator's gains (``nav_fsm.params.NavParams``) are parameters with descriptors
and may be changed at run time; robot geometry is the read-only ``robot.*`` / ``sensors.*``
parameters of x80sv.yaml.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import fields

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import Range
from std_msgs.msg import String

from robot_common.node_runtime import declare, run_node
from robot_common.robot_config import load_robot_config, robot_config_from_parameters, robot_parameters

from nav_fsm.automaton import FOLLOW_WALL, Mode
from nav_fsm.navigator import Navigator
from nav_fsm.params import PARAMETER_INFO, NavParams
from nav_fsm.tracking import TRACKING_METHODS

MOVING_MODES = frozenset({Mode.GO_TO_GOAL, Mode.AVOID_OBSTACLE, Mode.ALIGN_HEADING}) | FOLLOW_WALL
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def yaw_from_quaternion(q) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


class NavFsmNode(Node):
    def __init__(self):
        super().__init__('nav_fsm')
        defaults = robot_parameters(load_robot_config())
        robot = {name: declare(self, name, value, f'robot hardware constant {name} (x80sv.yaml)', read_only=True)
                 for name, value in defaults.items()}
        self.config = robot_config_from_parameters(robot)

        gains = {}
        for f in fields(NavParams):
            description, low, high = PARAMETER_INFO[f.name]
            if f.name == 'tracking':
                gains[f.name] = declare(self, f.name, f.default, description,
                                        additional_constraints=f'one of {", ".join(TRACKING_METHODS)}')
            elif isinstance(f.default, bool):
                gains[f.name] = declare(self, f.name, f.default, description)
            else:
                gains[f.name] = declare(self, f.name, float(f.default), description, low=low, high=high)  # type: ignore[arg-type]
        self.params = NavParams(**gains)
        rate = declare(self, 'control_rate', 20.0, 'navigator update rate [Hz]', low=1.0, high=200.0)
        self.odom_timeout = declare(self, 'odom_timeout', 0.5, 'stop when no odom for this long [s]',
                                    low=0.01, high=60.0)
        self.sensor_timeout = declare(self, 'sensor_timeout', 1.0,
                                      'stop when no range reading for this long [s]; a single sensor '
                                      'older than this counts as invalid', low=0.01, high=60.0)
        self.stamped = declare(self, 'stamped', False, 'publish cmd_vel as geometry_msgs/TwistStamped')
        self.odom_frame = declare(self, 'odom_frame', 'odom', 'frame of odometry and goals')
        self.base_frame = declare(self, 'base_frame', 'base_link', 'robot body frame (TwistStamped header)')

        self.navigator = Navigator(self.config, self.params)
        self.pose = None
        self.odom_time = None
        self.ranges: dict[str, tuple[float, float | None]] = {
            spec.frame_id: (math.nan, None) for spec in self.config.sensors}
        self.last_range_time = None
        self.goals_received = 0
        self.goals_rejected = 0
        self.last_mode = None
        self.stop_reason = ''
        self.last_output = None

        self.cmd_pub = self.create_publisher(TwistStamped if self.stamped else Twist, 'cmd_vel', RELIABLE)
        self.mode_pub = self.create_publisher(String, 'nav_fsm/mode', LATCHED)
        self.status_pub = self.create_publisher(DiagnosticArray, 'nav_fsm/status', RELIABLE)
        self.create_subscription(Odometry, 'odom', self._on_odom, qos_profile_sensor_data)
        for group, specs in (('ir', self.config.ir_sensors), ('sonar', self.config.sonar_sensors)):
            for index, spec in enumerate(specs):
                self.create_subscription(Range, f'{group}_{index}',
                                         lambda msg, frame=spec.frame_id: self._on_range(frame, msg),  # type: ignore[misc]
                                         qos_profile_sensor_data)
        self.create_subscription(PoseStamped, 'goal_pose', self._on_goal, RELIABLE)
        self.add_on_set_parameters_callback(self._on_parameters)
        self.create_timer(1.0 / rate, self._on_timer)
        # The data watchdog and the status run on steady time: under use_sim_time a simulator that
        # dies also stops /clock, and ROS-time timers with it.
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.1, self._watchdog, clock=steady)
        self.create_timer(1.0, self._publish_status, clock=steady)
        self._publish_mode(self.navigator.mode)
        self.get_logger().info(
            f'nav_fsm ready: tracking={self.params.tracking}, cruise_speed={self.params.cruise_speed} m/s, '
            f'{len(self.config.sensors)} range sensors, control_rate={rate} Hz')

    # ------------------------------------------------------------------ helpers
    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _publish_cmd(self, v: float, omega: float):
        twist = Twist()
        twist.linear.x, twist.angular.z = float(v), float(omega)
        if self.stamped:
            msg = TwistStamped()
            msg.header.stamp = self.get_clock().now().to_msg()
            msg.header.frame_id = self.base_frame
            msg.twist = twist
            self.cmd_pub.publish(msg)
        else:
            self.cmd_pub.publish(twist)

    def _publish_mode(self, mode: Mode):
        if mode != self.last_mode:
            self.last_mode = mode
            self.mode_pub.publish(String(data=mode.value))
            reason = self.navigator.automaton.last_transition
            text = f'mode {mode.value}' + (f' ({reason})' if reason else '')
            if mode == Mode.UNREACHABLE:     # one call site per severity (rclpy refuses a change)
                self.get_logger().error(text)
            else:
                self.get_logger().info(text)

    # ------------------------------------------------------------------ inputs
    def _on_odom(self, msg: Odometry):
        p = msg.pose.pose
        pose = (p.position.x, p.position.y, yaw_from_quaternion(p.orientation))
        if not all(math.isfinite(v) for v in pose):
            self.get_logger().warn('dropped non-finite odometry', throttle_duration_sec=5.0)
            return
        self.pose = pose
        self.odom_time = time.monotonic()

    def _on_range(self, frame: str, msg: Range):
        now = time.monotonic()
        self.ranges[frame] = (float(msg.range), now)
        self.last_range_time = now

    def _on_goal(self, msg: PoseStamped):
        frame = msg.header.frame_id
        q = msg.pose.orientation
        goal = (msg.pose.position.x, msg.pose.position.y, yaw_from_quaternion(q))
        if frame not in ('', self.odom_frame) or not all(math.isfinite(v) for v in goal):
            self.goals_rejected += 1
            self.get_logger().error(f'rejected goal {goal} in frame {frame!r}: goals must be finite and in '
                                    f'{self.odom_frame!r}')
            return
        self.goals_received += 1
        pre_empted = self.navigator.goal is not None and self.navigator.mode not in (Mode.AT_GOAL, Mode.IDLE)
        self.navigator.set_goal(goal, self._now())
        self.get_logger().info(f'goal ({goal[0]:.3f}, {goal[1]:.3f}, {goal[2]:.3f})'
                               + (' pre-empts the previous goal' if pre_empted else ''))

    def _on_parameters(self, parameters):
        updates = {p.name: p.value for p in parameters if p.name in PARAMETER_INFO}
        if not updates:
            return SetParametersResult(successful=True)
        try:
            merged = dict(self.params.to_dict(), **updates)
            params = NavParams(**merged)
        except (TypeError, ValueError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        goal, mode = self.navigator.goal, self.navigator.mode
        self.params = params
        self.navigator = Navigator(self.config, params)
        if goal is not None and mode not in (Mode.AT_GOAL, Mode.IDLE, Mode.UNREACHABLE):
            self.navigator.set_goal(goal, self._now())
        self.get_logger().info(f'navigator parameters updated: {updates}')
        return SetParametersResult(successful=True)

    # ------------------------------------------------------------------ control loop
    def _data_fault(self, now: float) -> str:
        """Why the navigator must not run (stale odometry or range data, steady time), or ''."""
        if self.odom_time is None or now - self.odom_time > self.odom_timeout:
            return 'no odometry'
        if self.last_range_time is None or now - self.last_range_time > self.sensor_timeout:
            return 'no range data'
        return ''

    def _watchdog(self):
        reason = self._data_fault(time.monotonic())
        navigator = self.navigator
        if reason and navigator.goal is not None and navigator.mode not in (Mode.STOPPED, Mode.UNREACHABLE):
            navigator.stop(self._now(), reason)
            self.stop_reason = reason
            self._publish_cmd(0.0, 0.0)
            limit = self.odom_timeout if reason == 'no odometry' else self.sensor_timeout
            self.get_logger().error(f'{reason} for {limit} s: stopping')
            self._publish_mode(navigator.mode)
            self._publish_status()

    def _on_timer(self):
        now = self._now()
        steady_now = time.monotonic()
        navigator = self.navigator
        if self._data_fault(steady_now):
            self._watchdog()
            return
        if navigator.mode == Mode.STOPPED:
            navigator.resume(now)
            self.get_logger().info('data back: resuming')
            self.stop_reason = ''
        readings = {frame: (value if stamp is not None and steady_now - stamp <= self.sensor_timeout else math.nan)
                    for frame, (value, stamp) in self.ranges.items()}
        before = navigator.mode
        output = navigator.update(now, self.pose, readings)
        self.last_output = output
        if output.mode in MOVING_MODES:
            self._publish_cmd(output.v, output.omega)
        elif before in MOVING_MODES or output.switched:
            self._publish_cmd(0.0, 0.0)       # once, on arrival or stop: leave the robot to others after
        self._publish_mode(output.mode)

    def _publish_status(self):
        navigator = self.navigator
        mode = navigator.mode
        level = DiagnosticStatus.OK
        message = mode.value
        if mode == Mode.STOPPED:
            level, message = DiagnosticStatus.ERROR, f'stopped: {self.stop_reason}'
        elif mode == Mode.UNREACHABLE:
            level, message = DiagnosticStatus.ERROR, navigator.unreachable_reason
        elif mode == Mode.AVOID_OBSTACLE:
            level = DiagnosticStatus.WARN
        status = DiagnosticStatus(level=level, name=f'{self.get_name()}: navigation', hardware_id='nav_fsm',
                                  message=message)
        values = {'mode': mode.value, 'goal': '' if navigator.goal is None else
                  ', '.join(f'{v:.3f}' for v in navigator.goal),
                  'mode_switches': navigator.automaton.switches,
                  'last_transition': navigator.automaton.last_transition,
                  'goals_received': self.goals_received, 'goals_rejected': self.goals_rejected,
                  'unreachable_reason': navigator.unreachable_reason,
                  'loops_without_progress': navigator.loops_without_progress}
        if self.pose is not None and navigator.goal is not None:
            distance = math.hypot(navigator.goal[0] - self.pose[0], navigator.goal[1] - self.pose[1])
            values['distance_to_goal'] = f'{distance:.3f}'
        if self.last_output is not None:
            values['clearance'] = f'{self.last_output.clearance:.3f}'
            values['cmd_v'] = f'{self.last_output.v:.3f}'
            values['cmd_omega'] = f'{self.last_output.omega:.3f}'
        totals = navigator.memory.totals
        values.update({'range_returns': totals.returns, 'range_no_return': totals.no_return,
                       'range_too_close': totals.too_close, 'range_invalid': totals.invalid})
        for name, seconds in sorted(navigator.time_in_mode.items()):
            values[f'time_in_{name}'] = f'{seconds:.2f}'
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self.status_pub.publish(array)

    def on_shutdown(self):
        self._publish_cmd(0.0, 0.0)
        self.get_logger().info(f'nav_fsm stopped in mode {self.navigator.mode.value}: zero velocity sent')


def main(args=None):
    sys.exit(run_node(NavFsmNode, args=args))


if __name__ == '__main__':
    main()
