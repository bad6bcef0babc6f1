"""nav_fsm_node: go-to-goal / avoid-obstacle / follow-wall navigation of the X80SV (docs/architecture.md §3).

Subscribes ``odom`` (nav_msgs/Odometry), ``ir_0`` … ``ir_6`` and ``sonar_0`` … ``sonar_2``
(sensor_msgs/Range, REP 117) with the sensor-data QoS, ``goal_pose`` (geometry_msgs/PoseStamped)
and ``/tf`` + ``/tf_static`` (to transform goals given in another frame than odom). Offers the
action ``navigate_to_pose`` (adaptive_nav_interfaces/action/NavigateToPose, Nav2's field names).
Publishes ``cmd_vel`` (geometry_msgs/Twist, or TwistStamped with ``stamped:=true``) at
``control_rate``, ``nav_fsm/mode`` (adaptive_nav_interfaces/NavMode, transient local, on every
change), ``nav_fsm/goal`` (PoseStamped, transient local: the active goal in the odometry frame),
``nav_fsm/path`` (nav_msgs/Path, transient local: the driven path, decimated and bounded) and
its status on ``/diagnostics`` (1 Hz, named ``<fully qualified node name>: navigation``).

Goals: a new goal (topic or action) pre-empts the current one; a pre-empted action goal is
aborted with ``PREEMPTED``. A goal in a frame other than the odometry frame is transformed with
the latest transform in the TF buffer, or refused (topic: logged and counted; action: aborted with
``TF_ERROR`` and the reason). An action goal ends succeeded at ``at_goal``, aborted with
``FAILED_TO_MAKE_PROGRESS`` when the navigator diagnoses it unreachable, with
``NO_VALID_CONTROL`` when odometry or range data time out, and canceled on request (zero velocity
at once, mode ``idle``). Without odometry for ``odom_timeout`` or range data for
``sensor_timeout`` the node stops (mode ``stopped``, status ERROR); a topic goal resumes when data
returns. On shutdown it sends zero velocity.

The action's goal is driven by the control timer, never by a waiting execute callback: the node is
spun by a single-threaded executor, where a coroutine awaiting completion would be resumed on every
spin and busy-loop the process. The goal handle is moved to EXECUTING on acceptance and its
execute callback is only scheduled once the outcome is known; it sets the terminal state and
returns the result at once.

All mathematics is in :class:`nav_fsm.navigator.Navigator`; this node converts messages and
parameters (one :data:`SPEC`): the navigator's gains (``nav_fsm.params.NavParams``) may be changed
at run time; robot geometry is the read-only ``robot.*`` / ``sensors.*`` parameters of x80sv.yaml.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, fields
from typing import Any

from adaptive_nav_interfaces.action import NavigateToPose
from adaptive_nav_interfaces.msg import NavMode
from builtin_interfaces.msg import Duration
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
from nav_msgs.msg import Odometry, Path
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.clock import Clock, ClockType
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from sensor_msgs.msg import Range

from robot_common.angles import yaw_from_quaternion, yaw_to_quaternion
from robot_common.node_runtime import clock_started, run_node
from robot_common.parameters import ParamSpec, load_node_spec
from robot_common.qos import profile
from robot_common.robot_config import load_robot_config, robot_config_from_parameters, robot_parameters
from robot_common.tf_buffer import TransformBuffer, TransformError, frame_problem, listen
from robot_common.tf_publishing import check_frame_prefix

from nav_fsm.automaton import FOLLOW_WALL, Mode
from nav_fsm.navigator import Navigator
from nav_fsm.params import PARAMETER_INFO, NavParams
from nav_fsm.tracking import TRACKING_METHODS

MOVING_MODES = frozenset({Mode.GO_TO_GOAL, Mode.AVOID_OBSTACLE, Mode.ALIGN_HEADING}) | FOLLOW_WALL
Result = NavigateToPose.Result

#: Mode → NavMode constant, by name (a test asserts the mapping is complete both ways).
NAV_MODE_CODES: dict[Mode, int] = {mode: getattr(NavMode, mode.name) for mode in Mode}


def _gain_spec(name: str, default: Any) -> ParamSpec:
    description, low, high = PARAMETER_INFO[name]
    if name == 'tracking':
        return ParamSpec(name, default, description, choices=tuple(TRACKING_METHODS))
    if isinstance(default, bool):
        return ParamSpec(name, default, description)
    return ParamSpec(name, float(default), description, low=low, high=high)


ROBOT_PARAMETERS = tuple(
    ParamSpec(name, value, f'robot hardware constant {name} (x80sv.yaml)', read_only=True)
    for name, value in robot_parameters(load_robot_config()).items()
)
GAIN_PARAMETERS = tuple(_gain_spec(f.name, f.default) for f in fields(NavParams))
PATH_TURN = 0.2  # rad: a turn on the spot this large also adds a path pose

#: The node's own parameters and its endpoints (``node_specs/nav_fsm_node.yaml``) after the
#: hardware constants and the navigator's gains.
SPEC = load_node_spec('nav_fsm', 'nav_fsm_node').extended(before=ROBOT_PARAMETERS + GAIN_PARAMETERS)


def _duration(seconds: float) -> Duration:
    seconds = max(seconds, 0.0)
    whole = int(seconds)
    return Duration(sec=whole, nanosec=min(int(round((seconds - whole) * 1e9)), 999_999_999))


@dataclass
class ActionGoal:
    """The navigate_to_pose goal being driven, and what its feedback needs."""

    handle: Any
    start_time: float
    recoveries: int = 0
    last_feedback: float = -math.inf


class NavFsmNode(Node):
    def __init__(self):
        super().__init__('nav_fsm')
        values = SPEC.declare(self, on_change=self._on_parameters)
        self.config = robot_config_from_parameters({spec.name: values[spec.name] for spec in ROBOT_PARAMETERS})
        self.params = NavParams(**{spec.name: values[spec.name] for spec in GAIN_PARAMETERS})
        rate = values['control_rate']
        self.odom_timeout = values['odom_timeout']
        self.sensor_timeout = values['sensor_timeout']
        self.stamped = values['stamped']
        prefix = check_frame_prefix(values['frame_prefix'])
        for name in ('odom_frame', 'base_frame'):
            problem = frame_problem(values[name])
            if problem:
                raise ValueError(f'{name}: {problem}')
        self.odom_frame = prefix + values['odom_frame']
        self.base_frame = prefix + values['base_frame']
        self.feedback_period = 1.0 / values['feedback_rate']
        self.path_resolution = values['path_resolution']
        self.path_max_poses = values['path_max_poses']

        self.navigator = Navigator(self.config, self.params)
        self.pose = None
        self.odom_time = None
        self.ranges: dict[str, tuple[float, float | None]] = {
            spec.frame_id: (math.nan, None) for spec in self.config.sensors
        }
        self.last_range_time = None
        self.goals_received = 0
        self.goals_rejected = 0
        self.goal_steady_start = time.monotonic()  # data never received is waited for from here
        self.last_goal_error = ''
        self.last_mode = None
        self.stop_reason = ''
        self.last_output = None
        self.action_goal: ActionGoal | None = None
        self.action_results = {'succeeded': 0, 'aborted': 0, 'canceled': 0}
        self._pending_results: dict[bytes, tuple[str, Any]] = {}  # goal id -> (outcome, result) to execute
        self.path = Path()
        self.path.header.frame_id = self.odom_frame
        self.path_changed = False
        self.path_published = -math.inf

        self.tf = TransformBuffer(values['tf_cache_time'])
        self._tf_subscriptions = listen(self, self.tf)
        self.cmd_pub = self.create_publisher(TwistStamped if self.stamped else Twist, 'cmd_vel', profile('reliable'))
        self.mode_pub = self.create_publisher(NavMode, 'nav_fsm/mode', profile('state'))
        self.goal_pub = self.create_publisher(PoseStamped, 'nav_fsm/goal', profile('state'))
        self.path_pub = self.create_publisher(Path, 'nav_fsm/path', profile('state'))
        self.status_pub = self.create_publisher(DiagnosticArray, '/diagnostics', profile('reliable'))
        self.create_subscription(Odometry, 'odom', self._on_odom, profile('sensor'))
        for group, specs in (('ir', self.config.ir_sensors), ('sonar', self.config.sonar_sensors)):
            for index, spec in enumerate(specs):
                self.create_subscription(
                    Range,
                    f'{group}_{index}',
                    lambda msg, frame=spec.frame_id: self._on_range(frame, msg),  # type: ignore[misc]
                    profile('sensor'),
                )
        self.create_subscription(PoseStamped, 'goal_pose', self._on_goal, profile('reliable'))
        self.action_server = ActionServer(
            self,
            NavigateToPose,
            'navigate_to_pose',
            execute_callback=self._finished_result,
            goal_callback=self._on_goal_request,
            handle_accepted_callback=self._on_action_goal,
            cancel_callback=self._on_cancel,
        )
        self.create_timer(1.0 / rate, self._on_timer)
        # The data watchdog and the status run on steady time: under use_sim_time a simulator that
        # dies also stops /clock, and ROS-time timers with it.
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.1, self._watchdog, clock=steady)
        self.create_timer(1.0, self._publish_status, clock=steady)
        self._publish_mode(self.navigator.mode)
        self.get_logger().info(
            f'nav_fsm ready: tracking={self.params.tracking}, cruise_speed={self.params.cruise_speed} m/s, '
            f'{len(self.config.sensors)} range sensors, control_rate={rate} Hz, frame {self.odom_frame}'
        )

    # ------------------------------------------------------------------ helpers
    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _publish_cmd(self, v: float, omega: float) -> None:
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

    def _publish_mode(self, mode: Mode) -> None:
        if mode == self.last_mode:
            return
        previous, self.last_mode = self.last_mode, mode
        if self.action_goal is not None and mode in FOLLOW_WALL and previous not in FOLLOW_WALL:
            self.action_goal.recoveries += 1
        reason = self.navigator.automaton.last_transition
        msg = NavMode(mode=NAV_MODE_CODES[mode], label=mode.value, reason=reason)
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = self.base_frame
        self.mode_pub.publish(msg)
        text = f'mode {mode.value}' + (f' ({reason})' if reason else '')
        if mode == Mode.UNREACHABLE:  # one call site per severity (rclpy refuses a change)
            self.get_logger().error(text)
        else:
            self.get_logger().info(text)

    def _mode_message(self) -> NavMode:
        mode = self.navigator.mode
        return NavMode(mode=NAV_MODE_CODES[mode], label=mode.value, reason=self.navigator.automaton.last_transition)

    # ------------------------------------------------------------------ inputs
    def _on_odom(self, msg: Odometry) -> None:
        p = msg.pose.pose
        q = p.orientation
        pose = (p.position.x, p.position.y, yaw_from_quaternion(q.x, q.y, q.z, q.w))
        if not all(math.isfinite(v) for v in pose):
            self.get_logger().warn('dropped non-finite odometry', throttle_duration_sec=5.0)
            return
        self.pose = pose
        self.odom_time = time.monotonic()
        self._extend_path(pose, msg.header.stamp)

    def _on_range(self, frame: str, msg: Range) -> None:
        now = time.monotonic()
        self.ranges[frame] = (float(msg.range), now)
        self.last_range_time = now

    def goal_in_odom(self, msg: PoseStamped) -> tuple[float, float, float]:
        """The goal (x, y, yaw) in the odometry frame; raises TransformError or ValueError with a reason."""
        frame = msg.header.frame_id
        p, q = msg.pose.position, msg.pose.orientation
        numbers = (p.x, p.y, p.z, q.x, q.y, q.z, q.w)
        if not all(math.isfinite(v) for v in numbers):
            raise ValueError(
                f'goal is not finite: position ({p.x}, {p.y}, {p.z}), orientation ({q.x}, {q.y}, {q.z}, {q.w})'
            )
        norm = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
        if norm < 1e-6:
            raise ValueError('goal orientation is a zero quaternion')
        orientation = (q.x / norm, q.y / norm, q.z / norm, q.w / norm)
        if frame in ('', self.odom_frame):
            return p.x, p.y, yaw_from_quaternion(*orientation)
        try:
            transform = self.tf.lookup(self.odom_frame, frame)
        except TransformError as exc:
            raise TransformError(f'cannot transform the goal from {frame!r} into {self.odom_frame!r}: {exc}') from None
        position, rotation = transform.apply_pose((p.x, p.y, p.z), orientation)
        return position[0], position[1], yaw_from_quaternion(*rotation)

    def _on_goal(self, msg: PoseStamped) -> None:
        try:
            goal = self.goal_in_odom(msg)
        except (TransformError, ValueError) as exc:
            self.goals_rejected += 1
            self.last_goal_error = str(exc)
            self.get_logger().error(f'rejected goal on goal_pose: {exc}')
            return
        self._start_goal(goal, msg.header.frame_id, 'goal_pose')

    def _start_goal(self, goal: tuple[float, float, float], frame: str, source: str) -> None:
        """Drive to ``goal`` (odometry frame), pre-empting a running goal."""
        self.goals_received += 1
        self.goal_steady_start = time.monotonic()
        if self.action_goal is not None:
            self._finish('abort', Result.PREEMPTED, f'pre-empted by a new goal on {source}')
        pre_empted = self.navigator.goal is not None and self.navigator.mode not in (Mode.AT_GOAL, Mode.IDLE)
        self.navigator.set_goal(goal, self._now())
        target = PoseStamped()
        target.header.stamp = self.get_clock().now().to_msg()
        target.header.frame_id = self.odom_frame
        target.pose.position.x, target.pose.position.y = goal[0], goal[1]
        target.pose.orientation.z, target.pose.orientation.w = yaw_to_quaternion(goal[2])[2:]
        self.goal_pub.publish(target)
        via = '' if frame in ('', self.odom_frame) else f' (from frame {frame!r})'
        self.get_logger().info(
            f'goal ({goal[0]:.3f}, {goal[1]:.3f}, {goal[2]:.3f}) from {source}{via}'
            + (' pre-empts the previous goal' if pre_empted else '')
        )

    # ------------------------------------------------------------------ the action
    def _on_goal_request(self, _goal) -> GoalResponse:
        if clock_started(self):
            return GoalResponse.ACCEPT
        self.goals_rejected += 1
        self.last_goal_error = 'no time yet: use_sim_time and no /clock received'
        self.get_logger().warning(f'navigate_to_pose goal rejected: {self.last_goal_error}')
        return GoalResponse.REJECT

    def _on_action_goal(self, handle) -> None:
        # EXECUTING now; the execute callback is scheduled by _finish (see the module docstring)
        handle._update_state(_rclpy.GoalEvent.EXECUTE)
        request = handle.request
        code, reason, goal = Result.NONE, '', None
        if request.behavior_tree:
            code, reason = Result.INVALID_GOAL, 'behavior_tree is not supported by nav_fsm_node: leave it empty'
        else:
            try:
                goal = self.goal_in_odom(request.pose)
            except TransformError as exc:
                code, reason = Result.TF_ERROR, str(exc)
            except ValueError as exc:
                code, reason = Result.INVALID_GOAL, str(exc)
        if goal is None:
            self.goals_rejected += 1
            self.last_goal_error = reason
            self.get_logger().error(f'navigate_to_pose goal aborted: {reason}')
            self._complete(handle, 'abort', code, reason)
            return
        self._start_goal(goal, request.pose.header.frame_id, 'navigate_to_pose')
        self.action_goal = ActionGoal(handle, self._now())

    def _on_cancel(self, handle) -> CancelResponse:
        run = self.action_goal
        if run is None or run.handle is not handle:
            return CancelResponse.REJECT
        # stop at once; the goal handle is completed (CANCELED) by the next timer tick
        self.navigator.cancel(self._now(), 'navigate_to_pose goal cancelled')
        self._publish_cmd(0.0, 0.0)
        self._publish_mode(self.navigator.mode)
        self.get_logger().info('navigate_to_pose goal cancelled: zero velocity sent')
        return CancelResponse.ACCEPT

    def _settle_action(self) -> None:
        """Complete the action goal once its outcome is known (called from both timers)."""
        run = self.action_goal
        if run is None:
            return
        mode = self.navigator.mode
        if run.handle.is_cancel_requested:
            self._finish('canceled', Result.NONE, 'cancelled')
        elif mode == Mode.AT_GOAL:
            self._finish('succeed', Result.NONE, '')
        elif mode == Mode.UNREACHABLE:
            self._finish('abort', Result.FAILED_TO_MAKE_PROGRESS, self.navigator.unreachable_reason)
        elif mode == Mode.STOPPED:
            self.navigator.drop_goal()
            self._finish('abort', Result.NO_VALID_CONTROL, f'stopped: {self.stop_reason}')
        else:
            now = self._now()
            if now - run.last_feedback >= self.feedback_period:
                run.last_feedback = now
                run.handle.publish_feedback(self._feedback(run, now))

    def _feedback(self, run: ActionGoal, now: float) -> NavigateToPose.Feedback:
        feedback = NavigateToPose.Feedback()
        feedback.navigation_time = _duration(now - run.start_time)
        feedback.number_of_recoveries = run.recoveries
        feedback.mode = self._mode_message()
        if self.pose is not None:
            x, y, yaw = self.pose
            feedback.current_pose.header.stamp = self.get_clock().now().to_msg()
            feedback.current_pose.header.frame_id = self.odom_frame
            feedback.current_pose.pose.position.x, feedback.current_pose.pose.position.y = x, y
            feedback.current_pose.pose.orientation.z, feedback.current_pose.pose.orientation.w = yaw_to_quaternion(yaw)[
                2:
            ]
            if self.navigator.goal is not None:
                distance = math.hypot(self.navigator.goal[0] - x, self.navigator.goal[1] - y)
                feedback.distance_remaining = distance
                if self.params.cruise_speed > 0:  # at cruise speed on a straight line: a lower bound
                    feedback.estimated_time_remaining = _duration(distance / self.params.cruise_speed)
        return feedback

    def _finish(self, outcome: str, code: int, reason: str) -> None:
        run, self.action_goal = self.action_goal, None
        if run is not None:
            text = f'navigate_to_pose goal {outcome}: {reason or "at the goal"}'
            if outcome == 'abort':  # one call site per severity (rclpy refuses a change)
                self.get_logger().warning(text)
            else:
                self.get_logger().info(text)
            self._complete(run.handle, outcome, code, reason)

    def _complete(self, handle, outcome: str, code: int, reason: str) -> None:
        result = Result(error_code=code, error_msg=reason, success=outcome == 'succeed')
        self._pending_results[bytes(handle.goal_id.uuid)] = (outcome, result)
        self.action_results[{'succeed': 'succeeded', 'abort': 'aborted', 'canceled': 'canceled'}[outcome]] += 1
        self.action_server.notify_execute(handle, None)

    def _finished_result(self, handle) -> NavigateToPose.Result:
        """The execute callback: runs once the outcome is known, sets the terminal state."""
        outcome, result = self._pending_results.pop(bytes(handle.goal_id.uuid))
        getattr(handle, outcome)()
        return result

    # ------------------------------------------------------------------ parameters
    def _on_parameters(self, parameters) -> str | None:
        updates = {p.name: p.value for p in parameters if p.name in PARAMETER_INFO}
        try:
            params = NavParams(**dict(self.params.to_dict(), **updates)) if updates else self.params
        except (TypeError, ValueError) as exc:
            return str(exc)
        for p in parameters:
            if p.name == 'odom_timeout':
                self.odom_timeout = p.value
            elif p.name == 'sensor_timeout':
                self.sensor_timeout = p.value
            elif p.name == 'path_resolution':
                self.path_resolution = p.value
            elif p.name == 'path_max_poses':
                self.path_max_poses = p.value
        if not updates:
            return None
        goal, mode = self.navigator.goal, self.navigator.mode
        self.params = params
        self.navigator = Navigator(self.config, params)
        if goal is not None and mode not in (Mode.AT_GOAL, Mode.IDLE, Mode.UNREACHABLE):
            self.navigator.set_goal(goal, self._now())
        self.get_logger().info(f'navigator parameters updated: {updates}')
        return None

    # ------------------------------------------------------------------ path
    def _extend_path(self, pose: tuple[float, float, float], stamp) -> None:
        poses = self.path.poses
        if poses:
            last = poses[-1].pose
            moved = math.hypot(pose[0] - last.position.x, pose[1] - last.position.y)
            lq = last.orientation
            turned = abs(math.remainder(pose[2] - yaw_from_quaternion(lq.x, lq.y, lq.z, lq.w), math.tau))
            if moved < self.path_resolution and turned < PATH_TURN:
                return
        entry = PoseStamped()
        entry.header.stamp = stamp
        entry.header.frame_id = self.odom_frame
        entry.pose.position.x, entry.pose.position.y = pose[0], pose[1]
        entry.pose.orientation.z, entry.pose.orientation.w = yaw_to_quaternion(pose[2])[2:]
        poses.append(entry)
        if len(poses) > self.path_max_poses:
            del poses[: len(poses) - self.path_max_poses]
        self.path.header.stamp = stamp
        self.path_changed = True

    def _publish_path(self) -> None:
        now = time.monotonic()
        if self.path_changed and now - self.path_published >= 0.5:
            self.path_pub.publish(self.path)
            self.path_changed = False
            self.path_published = now

    # ------------------------------------------------------------------ control loop
    def _data_fault(self, now: float) -> str:
        """Why the navigator must not run (stale odometry or range data, steady time), or ''."""
        if self.odom_time is None or now - self.odom_time > self.odom_timeout:
            return 'no odometry'
        if self.last_range_time is None or now - self.last_range_time > self.sensor_timeout:
            return 'no range data'
        return ''

    def _fault_lasted(self, reason: str, now: float) -> bool:
        """Whether a data fault has lasted its timeout: stale data has (that is the fault); data
        never received has once the goal has waited that long for it (a goal sent to a node that
        has just started is not stopped before its first odometry could arrive)."""
        odometry = reason == 'no odometry'
        if (self.odom_time if odometry else self.last_range_time) is not None:
            return True
        return now - self.goal_steady_start > (self.odom_timeout if odometry else self.sensor_timeout)

    def _watchdog(self) -> None:
        now = time.monotonic()
        reason = self._data_fault(now)
        navigator = self.navigator
        if (
            reason
            and self._fault_lasted(reason, now)
            and navigator.goal is not None
            and navigator.mode not in (Mode.STOPPED, Mode.UNREACHABLE)
        ):
            navigator.stop(self._now(), reason)
            self.stop_reason = reason
            self._publish_cmd(0.0, 0.0)
            limit = self.odom_timeout if reason == 'no odometry' else self.sensor_timeout
            self.get_logger().error(f'{reason} for {limit} s: stopping')
            self._publish_mode(navigator.mode)
            self._publish_status()
        self._settle_action()
        self._publish_path()

    def _on_timer(self) -> None:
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
        readings = {
            frame: (value if stamp is not None and steady_now - stamp <= self.sensor_timeout else math.nan)
            for frame, (value, stamp) in self.ranges.items()
        }
        before = navigator.mode
        output = navigator.update(now, self.pose, readings)
        self.last_output = output
        if output.mode in MOVING_MODES:
            self._publish_cmd(output.v, output.omega)
        elif before in MOVING_MODES or output.switched:
            self._publish_cmd(0.0, 0.0)  # once, on arrival or stop: leave the robot to others after
        self._publish_mode(output.mode)
        self._settle_action()

    def _publish_status(self) -> None:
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
        status = DiagnosticStatus(
            level=level,
            name=f'{self.get_fully_qualified_name()}: navigation',
            hardware_id=self.base_frame,
            message=message,
        )
        values = {
            'mode': mode.value,
            'goal': '' if navigator.goal is None else ', '.join(f'{v:.3f}' for v in navigator.goal),
            'goal_frame': self.odom_frame,
            'action_goal_active': str(self.action_goal is not None).lower(),
            'mode_switches': navigator.automaton.switches,
            'last_transition': navigator.automaton.last_transition,
            'goals_received': self.goals_received,
            'goals_rejected': self.goals_rejected,
            'clock_started': str(clock_started(self)).lower(),
            'last_goal_error': self.last_goal_error,
            'unreachable_reason': navigator.unreachable_reason,
            'loops_without_progress': navigator.loops_without_progress,
            'path_poses': len(self.path.poses),
            'tf_frames': len(self.tf.frames),
            'tf_rejected': self.tf.rejected,
        }
        values.update({f'action_{k}': v for k, v in self.action_results.items()})
        if self.pose is not None and navigator.goal is not None:
            distance = math.hypot(navigator.goal[0] - self.pose[0], navigator.goal[1] - self.pose[1])
            values['distance_to_goal'] = f'{distance:.3f}'
        if self.last_output is not None:
            values['clearance'] = f'{self.last_output.clearance:.3f}'
            values['cmd_v'] = f'{self.last_output.v:.3f}'
            values['cmd_omega'] = f'{self.last_output.omega:.3f}'
        totals = navigator.memory.totals
        values.update(
            {
                'range_returns': totals.returns,
                'range_no_return': totals.no_return,
                'range_too_close': totals.too_close,
                'range_invalid': totals.invalid,
            }
        )
        for name, seconds in sorted(navigator.time_in_mode.items()):
            values[f'time_in_{name}'] = f'{seconds:.2f}'
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self.status_pub.publish(array)

    def on_shutdown(self) -> None:
        self._publish_cmd(0.0, 0.0)
        self.get_logger().info(f'nav_fsm stopped in mode {self.navigator.mode.value}: zero velocity sent')


def main(args=None):
    sys.exit(run_node(NavFsmNode, args=args, spec=SPEC))


if __name__ == '__main__':
    main()
