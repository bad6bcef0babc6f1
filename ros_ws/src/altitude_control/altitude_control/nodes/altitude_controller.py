"""altitude_controller: the dissertation's altitude controllers as a ROS 2 node (docs/architecture.md §3).

Subscribes
  ``sonar_height`` (sensor_msgs/Range; ``altitude_source:=sonar_height``, default) or ``odom``
  (nav_msgs/Odometry, pose z; ``altitude_source:=odom``), sensor-data QoS. Non-finite ranges
  (REP 117 ±inf, NaN) are dropped and counted.
  ``altitude_setpoint`` (std_msgs/Float64, m): fly to this altitude (aborts a running mission).
  ``start_mission`` / ``stop_mission`` (std_msgs/Empty): run / abort the waypoint ``mission``.
Publishes
  ``cmd_vel`` (geometry_msgs/Twist): linear.z = the vertical-speed command in ``output_units``
  (:mod:`altitude_control.output_units`: ``normalized`` = fraction of ``control_vz_max``, as
  ardrone_autonomy; ``si`` = m/s), every ``sample_time`` while controlling, with angular.x =
  ``non_hover_flag`` (ardrone_autonomy's "not hover" flag, so a zero command is never the
  all-zero auto-hover). The controller saturates at min(output_limit, control_vz_max) itself, so
  the drone never clips its command. Nothing is published before the first setpoint; on shutdown
  one all-zero Twist hands the drone back to its auto-hover.
  ``altitude_controller/state`` (adaptive_nav_interfaces/msg/ControllerState), one per sample,
  stamped with the sample time: setpoint, altitude, error r − y, reference-model output y_m, θ1,
  θ2, control before and after saturation (in ``output_units``), velocity used, saturated, stale,
  the PIV integrator, the L1 estimates, and the running mission's waypoint index / count /
  altitude. Fields a controller does not have are NaN.
  ``altitude_controller/mission`` (std_msgs/String): mission progress on every change.
Action
  ``altitude_mission`` (adaptive_nav_interfaces/action/AltitudeMission): fly the goal's
  waypoints; feedback every sample (waypoint, setpoint, altitude, error, mission time); result
  reached, or failed with a code and reason (invalid goal, waypoint timeout — also logged at
  WARN —, aborted by stop_mission / altitude_setpoint / start_mission / a new goal, cancelled).
  The goal completes from the control timer: the execute callback only awaits a future, so the
  single-threaded executor is never blocked.
  ``land`` (std_msgs/Empty): sent once at the end of a mission when ``land_at_end``.
  ``/diagnostics`` (diagnostic_msgs/DiagnosticArray) at 1 Hz: altitude stale (WARN), dropped
  measurements, controller, mission state.
Stale altitude (none for ``stale_timeout`` s): the command is zero vertical speed (non-hover)
until measurements return; reported in /diagnostics and the state message.
Parameters: :data:`SPEC` (``altitude_controller --help``): the control laws' of
:mod:`altitude_control.node_defaults` (controller, gains, reference model, filter, Ts,
saturation) plus the node's own; all but the read-only ones can be changed at run time. A
change rebuilds the controller and resets it at the current altitude (bumpless: no derivative
kick, the reference model starts at the plant; θ restart at their initial values).
Time: the ROS clock (``use_sim_time`` follows quad_sim's /clock).
The mission assumes the drone is flying; the node never takes off.
"""

from __future__ import annotations

import math
import sys

from adaptive_nav_interfaces.action import AltitudeMission
from adaptive_nav_interfaces.msg import ControllerState
from builtin_interfaces.msg import Duration
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import SetParametersResult
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.task import Future
from sensor_msgs.msg import Range
from std_msgs.msg import Empty, Float64, String

from robot_common import qos
from robot_common.counters import EventCounters
from robot_common.node_runtime import clock_started, run_node
from robot_common.parameters import ParamSpec, load_node_spec

from altitude_control import output_units
from altitude_control.missions import FAILED, LANDING, TIMEOUT, MissionRunner, mission_from_goal, parse_mission
from altitude_control.node_defaults import CONTROLLER_TYPES, LQR_DESIGN_MODELS, PARAMETERS, controller_from_parameters

RELIABLE = qos.RELIABLE
Result = AltitudeMission.Result
#: The column layout of ``altitude_controller/state`` before it became ControllerState (a
#: std_msgs/Float64MultiArray; labels in ``layout.dim[0].label``), for readers of older bags.
STATE_FIELDS = (
    'time',
    'setpoint',
    'altitude',
    'error',
    'model_output',
    'theta1',
    'theta2',
    'control',
    'control_unsaturated',
    'velocity',
    'saturated',
    'stale',
    'integrator',
    'sigma_hat',
    'omega_hat',
    'prediction_error',
)


class LoopCounts(EventCounters):
    """The altitude loop's event counts (in /diagnostics: stale_events, dropped, samples)."""

    NAMES = 'stale_events dropped samples'


CHOICES = {'controller': CONTROLLER_TYPES, 'lqr.design_model': LQR_DESIGN_MODELS}
#: The control laws' parameters (:data:`altitude_control.node_defaults.PARAMETERS`, one table).
CONTROLLER_PARAMETERS = tuple(
    ParamSpec(name, default, description, low=low, high=high, choices=CHOICES.get(name, ()))
    for name, (default, description, low, high) in PARAMETERS.items()
)
#: The node's own parameters and its endpoints: ``node_specs/altitude_controller.yaml``.
SPEC = load_node_spec('altitude_control', 'altitude_controller').extended(before=CONTROLLER_PARAMETERS)
MAX_MISSION_ALTITUDE = 10.0  # m


class AltitudeControllerNode(Node):
    def __init__(self):
        super().__init__('altitude_controller')
        values = SPEC.declare(self, on_change=self._validate_parameters)
        self.params = {
            name: values[name]
            for name in list(PARAMETERS)
            + [
                'stale_timeout',
                'non_hover_flag',
                'mission_tolerance',
                'mission_approach_timeout',
                'diagnostics_period',
                'control_vz_max',
                'output_units',
                'mission',
                'land_at_end',
            ]
        }
        self.altitude_source = values['altitude_source']
        self.velocity_source = values['velocity_source']
        self.frame_id = values['frame_id']
        if self.velocity_source == 'odom' and self.altitude_source != 'odom':
            raise ValueError('velocity_source odom needs altitude_source odom')
        self.waypoints = parse_mission(self.params['mission'])
        self.controller = controller_from_parameters(self._controller_parameters(self.params))
        self.mission: MissionRunner | None = None
        self.goal_handle = None  # the action goal the running mission belongs to
        self.goal_future: Future | None = None
        self.mission_start = 0.0

        self.altitude = math.nan
        self.velocity = None
        self.altitude_time = None
        self.setpoint = None
        self.stale = False
        self.counts = LoopCounts()
        self.last_u = 0.0

        self.cmd_pub = self.create_publisher(Twist, 'cmd_vel', RELIABLE)
        self.state_pub = self.create_publisher(ControllerState, 'altitude_controller/state', RELIABLE)
        self.mission_pub = self.create_publisher(String, 'altitude_controller/mission', RELIABLE)
        self.land_pub = self.create_publisher(Empty, 'land', RELIABLE)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', RELIABLE)
        if self.altitude_source == 'sonar_height':
            self.create_subscription(Range, 'sonar_height', self._on_range, qos.SENSOR)
        else:
            self.create_subscription(Odometry, 'odom', self._on_odom, qos.SENSOR)
        self.create_subscription(Float64, 'altitude_setpoint', self._on_setpoint, RELIABLE)
        self.create_subscription(Empty, 'start_mission', self._on_start_mission, RELIABLE)
        self.create_subscription(Empty, 'stop_mission', self._on_stop_mission, RELIABLE)
        self.action_server = ActionServer(
            self,
            AltitudeMission,
            'altitude_mission',
            self._execute_goal,
            goal_callback=self._on_goal_request,
            cancel_callback=lambda _handle: CancelResponse.ACCEPT,
        )
        self.add_post_set_parameters_callback(self._apply_parameters)
        self.timer = self.create_timer(self.params['sample_time'], self._on_sample)
        self.diag_timer = self.create_timer(self.params['diagnostics_period'], self._publish_diagnostics)
        self._log_limit()
        self.get_logger().info(
            f'altitude controller ready: {self.controller.kind} gains {self.controller.gains}, '
            f'Ts {self.controller.sample_time} s, limit ±{self.controller.output_limit:g} m/s, '
            f'cmd_vel in {self.params["output_units"]}, altitude from {self.altitude_source}'
        )

    @staticmethod
    def _controller_parameters(params: dict) -> dict:
        """The controller's parameters with the saturation bounded by the drone's control_vz_max."""
        return dict(
            params, output_limit=output_units.saturation_limit(params['output_limit'], params['control_vz_max'])
        )

    def _log_limit(self):
        if self.params['output_limit'] > self.params['control_vz_max']:
            self.get_logger().info(
                f'output_limit {self.params["output_limit"]:g} m/s is above the drone\'s control_vz_max '
                f'{self.params["control_vz_max"]:g} m/s: the controller saturates at '
                f'±{self.params["control_vz_max"]:g} m/s (reported in altitude_controller/state.saturated)'
            )

    # -- inputs -------------------------------------------------------------------------------
    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _measurement(self, z, v=None):
        if not math.isfinite(z) or (v is not None and not math.isfinite(v)):
            dropped = self.counts.count('dropped')
            self.get_logger().warn(f'dropped invalid altitude {z} ({dropped} so far)', throttle_duration_sec=5.0)
            return
        self.altitude, self.velocity, self.altitude_time = float(z), v, self._now()

    def _on_range(self, msg: Range):
        self._measurement(msg.range)

    def _on_odom(self, msg: Odometry):
        v = msg.twist.twist.linear.z if self.velocity_source == 'odom' else None
        self._measurement(msg.pose.pose.position.z, v)

    def _on_setpoint(self, msg: Float64):
        if not math.isfinite(msg.data) or msg.data < 0.0:
            self.counts.count('dropped')
            self.get_logger().warn(f'dropped invalid altitude setpoint {msg.data}')
            return
        self._abort_mission('aborted by an altitude_setpoint')
        self._set_setpoint(float(msg.data))

    def _set_setpoint(self, value):
        if self.setpoint is None:  # start controlling: bumpless from the current altitude
            self._reset_controller()
        self.setpoint = value

    def _on_start_mission(self, _msg):
        self._abort_mission('aborted by start_mission')
        self._start_mission(self.waypoints, self.params['land_at_end'])

    def _start_mission(self, waypoints, land_at_end: bool):
        self.mission = MissionRunner(
            waypoints,
            tolerance=self.params['mission_tolerance'],
            approach_timeout=self.params['mission_approach_timeout'],
            land_at_end=land_at_end,
        )
        self.mission_start = self._now()
        self.mission.start(self.mission_start)
        self._set_setpoint(self.mission.setpoint)
        self.get_logger().info(f'mission started: {len(waypoints)} waypoints')
        self._publish_mission()

    def _on_stop_mission(self, _msg):
        self._abort_mission('stopped by stop_mission')

    def _abort_mission(self, reason: str, code: int = Result.ABORTED):
        """Stop a running mission (the setpoint stays); its action goal, if any, ends with ``code``."""
        if self.mission is not None and self.mission.active:
            self.mission.abort(reason)
            self.get_logger().info(f'mission {reason}')
            self._publish_mission()
            self._finish_goal(code, reason)

    # -- the mission action -------------------------------------------------------------------
    def _on_goal_request(self, _goal) -> GoalResponse:
        if clock_started(self):
            return GoalResponse.ACCEPT
        self.get_logger().warning('altitude_mission goal rejected: no time yet (use_sim_time and no /clock received)')
        return GoalResponse.REJECT

    async def _execute_goal(self, goal_handle):
        """Start the goal's mission and await its end; the control timer completes the future."""
        goal = goal_handle.request
        future = Future()
        try:
            waypoints = mission_from_goal(goal.altitudes, goal.dwell_times, MAX_MISSION_ALTITUDE)
        except ValueError as exc:
            self.get_logger().warn(f'altitude_mission goal refused: {exc}')
            goal_handle.abort()
            return Result(success=False, error_code=Result.INVALID_GOAL, error_msg=str(exc))
        self._abort_mission('aborted by a new altitude_mission goal')
        self._start_mission(waypoints, bool(goal.land_at_end))
        self.goal_handle, self.goal_future = goal_handle, future
        return await future

    def _finish_goal(self, code: int, reason: str = ''):
        """End the running action goal (if any) with ``code`` (Result.NONE = reached)."""
        handle, future = self.goal_handle, self.goal_future
        if handle is None or future is None:
            return
        self.goal_handle = self.goal_future = None
        reached = self.mission.reached if self.mission is not None else 0
        result = Result(success=code == Result.NONE, error_code=code, error_msg=reason, waypoints_reached=reached)
        if code == Result.NONE:
            handle.succeed()
        elif code == Result.CANCELED:
            handle.canceled()
        else:
            handle.abort()
        future.set_result(result)

    def _mission_step(self, now: float):
        """Advance the running mission one sample: setpoint, land, goal feedback and result."""
        mission = self.mission
        assert mission is not None  # called only while a mission runs
        if self.goal_handle is not None and self.goal_handle.is_cancel_requested:
            self._abort_mission('cancelled by the action client', Result.CANCELED)
            return
        before = mission.state, mission.index
        sp = mission.update(now, self.altitude)
        if mission.state == LANDING:
            self.land_pub.publish(Empty())
            mission.finish_landing()
            self.setpoint = None  # the drone lands by itself: stop commanding
            self.get_logger().info('mission complete: land sent')
        elif sp is not None:
            self.setpoint = sp
        if (mission.state, mission.index) != before:
            self._publish_mission()
            if mission.state == FAILED and mission.failure == TIMEOUT:
                stale = self.altitude_time is None or now - self.altitude_time > self.params['stale_timeout']
                self.get_logger().warn(f'mission failed: {mission.message}' + (' (altitude stale)' if stale else ''))
                self._finish_goal(Result.ALTITUDE_STALE if stale else Result.WAYPOINT_TIMEOUT, mission.message)
            elif mission.finished and mission.state != FAILED:
                self._finish_goal(Result.NONE, mission.message)
        if self.goal_handle is not None and mission.active:
            wp = mission.waypoints[mission.index]
            error = wp.altitude - self.altitude if math.isfinite(self.altitude) else math.nan
            elapsed = max(0.0, now - self.mission_start)
            self.goal_handle.publish_feedback(
                AltitudeMission.Feedback(
                    current_waypoint=mission.index + 1,
                    waypoint_count=len(mission.waypoints),
                    setpoint=wp.altitude,
                    altitude=self.altitude,
                    error=error,
                    mission_time=Duration(sec=int(elapsed), nanosec=int((elapsed % 1.0) * 1e9)),
                )
            )

    # -- parameters ---------------------------------------------------------------------------
    def _merged(self, parameters):
        merged = dict(self.params)
        for p in parameters:
            merged[p.name] = list(p.value) if p.type_ == Parameter.Type.DOUBLE_ARRAY else p.value
        return merged

    def _validate_parameters(self, parameters):
        merged = self._merged(parameters)
        try:
            controller_from_parameters(self._controller_parameters(merged))
            parse_mission(merged['mission'])
            output_units.check_units(merged['output_units'])
        except (ValueError, TypeError, KeyError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        if any(p.name == 'mission' for p in parameters) and self.mission is not None and self.mission.active:
            return SetParametersResult(successful=False, reason='the mission cannot change while it runs')
        return SetParametersResult(successful=True)

    def _apply_parameters(self, parameters):
        names = {p.name for p in parameters}
        self.params = self._merged(parameters)
        if 'mission' in names:
            self.waypoints = parse_mission(self.params['mission'])
        if names & (set(PARAMETERS) | {'control_vz_max'}):
            old = self.controller.kind
            self.controller = controller_from_parameters(self._controller_parameters(self.params))
            self._reset_controller()
            self._log_limit()
            self.get_logger().info(f'controller {old} → {self.controller.kind}, gains {self.controller.gains}')
        if 'sample_time' in names:
            self.timer.cancel()
            self.destroy_timer(self.timer)
            self.timer = self.create_timer(self.params['sample_time'], self._on_sample)
        if 'diagnostics_period' in names:
            self.diag_timer.cancel()
            self.destroy_timer(self.diag_timer)
            self.diag_timer = self.create_timer(self.params['diagnostics_period'], self._publish_diagnostics)

    def _reset_controller(self):
        y = self.altitude if math.isfinite(self.altitude) else 0.0
        self.controller.reset(y, self.setpoint if self.setpoint is not None else y)

    # -- the control loop ---------------------------------------------------------------------
    def _on_sample(self):
        now = self._now()
        if self.mission is not None and self.mission.active:
            self._mission_step(now)
        if self.setpoint is None:
            return
        stale = self.altitude_time is None or now - self.altitude_time > self.params['stale_timeout']
        if stale and not self.stale:
            self.counts.count('stale_events')
            self.get_logger().warn(f'altitude stale for > {self.params["stale_timeout"]} s: zero vertical speed')
        if not stale and self.stale:
            self._reset_controller()  # measurements are back: restart from the current altitude
            self.get_logger().info('altitude measurements back: controlling again')
        self.stale = stale
        if stale:
            u = 0.0
        else:
            u = self.controller.update(self.altitude, self.setpoint, self.velocity)
        self.last_u = u
        self.counts.count('samples')
        cmd = Twist()
        cmd.linear.z = output_units.command_value(u, self.params['output_units'], self.params['control_vz_max'])
        cmd.angular.x = float(self.params['non_hover_flag'])
        self.cmd_pub.publish(cmd)
        self._publish_state(u)

    def _publish_state(self, u: float):
        s = self.controller.signals
        assert self.setpoint is not None  # the state is published only while a setpoint is set
        units, vz_max = self.params['output_units'], self.params['control_vz_max']
        msg = ControllerState(
            controller_name=self.controller.kind,
            setpoint=float(self.setpoint),
            altitude=float(self.altitude),
            error=float(s.error),
            reference_model_output=float(s.model_output),
            theta1=float(s.theta1),
            theta2=float(s.theta2),
            control=output_units.command_value(u, units, vz_max),
            control_unsaturated=output_units.command_value(s.unsaturated if not self.stale else 0.0, units, vz_max),
            output_units=output_units.UNIT_LABELS[units],
            velocity=float(s.velocity),
            saturated=bool(s.saturated and not self.stale),
            stale=bool(self.stale),
            integrator=float(s.integrator),
            sigma_hat=float(s.sigma_hat),
            omega_hat=float(s.omega_hat),
            prediction_error=float(s.prediction_error),
            waypoint_altitude=math.nan,
        )
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = self.frame_id
        if self.mission is not None and self.mission.active:
            msg.waypoint_index = self.mission.index + 1
            msg.waypoint_count = len(self.mission.waypoints)
            msg.waypoint_altitude = self.mission.waypoints[self.mission.index].altitude
        self.state_pub.publish(msg)

    def _publish_mission(self):
        if self.mission is None:
            return
        p = self.mission.progress()
        sp = 'none' if p['setpoint'] is None else f'{p["setpoint"]:.2f}'
        self.mission_pub.publish(
            String(data=f'{p["state"]} {p["waypoint"]}/{p["waypoints"]} setpoint {sp}: {p["message"]}')
        )

    def _publish_diagnostics(self):
        now = self._now()
        age = math.inf if self.altitude_time is None else now - self.altitude_time
        status = DiagnosticStatus(
            name=f'{self.get_fully_qualified_name()}: altitude loop', hardware_id='altitude_controller'
        )
        if self.setpoint is not None and self.stale:
            status.level, status.message = DiagnosticStatus.WARN, 'altitude stale: commanding zero vertical speed'
        elif self.setpoint is None:
            status.level, status.message = DiagnosticStatus.OK, 'idle (no setpoint)'
        else:
            status.level, status.message = DiagnosticStatus.OK, 'controlling'
        values = {
            'controller': self.controller.kind,
            'gains': str(self.controller.gains),
            'setpoint': str(self.setpoint),
            'altitude': f'{self.altitude:.3f}',
            'altitude_age': f'{age:.3f}',
            'stale': str(self.stale),
            **{name: str(n) for name, n in self.counts.snapshot().items()},
            'output_units': self.params['output_units'],
            'saturation': f'{self.controller.output_limit:g} m/s',
            'mission': self.mission.state if self.mission is not None else 'none',
        }
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(msg)

    def on_shutdown(self):
        self._abort_mission('the controller shut down')
        if self.setpoint is not None:
            self.cmd_pub.publish(Twist())  # all zero: hand over to the drone's auto-hover


def main(args=None):
    sys.exit(run_node(AltitudeControllerNode, args=args, spec=SPEC))


if __name__ == '__main__':
    main()
