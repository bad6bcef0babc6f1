"""altitude_controller: the dissertation's altitude controllers as a ROS 2 node (docs/architecture.md §3).

Subscribes
  ``sonar_height`` (sensor_msgs/Range; ``altitude_source:=sonar_height``, default) or ``odom``
  (nav_msgs/Odometry, pose z; ``altitude_source:=odom``), sensor-data QoS. Non-finite ranges
  (REP 117 ±inf, NaN) are dropped and counted.
  ``altitude_setpoint`` (std_msgs/Float64, m): fly to this altitude (aborts a running mission).
  ``start_mission`` / ``stop_mission`` (std_msgs/Empty): run / abort the waypoint ``mission``.
Publishes
  ``cmd_vel`` (geometry_msgs/Twist): linear.z = vertical-speed command [m/s], every ``sample_time``
  while controlling, with angular.x = ``non_hover_flag`` (ardrone_autonomy's "not hover" flag,
  so a zero command is never the all-zero auto-hover). Nothing is published before the first
  setpoint; on shutdown one all-zero Twist hands the drone back to its auto-hover.
  ``altitude_controller/state`` (std_msgs/Float64MultiArray), one per sample, layout
  :data:`STATE_FIELDS` (also in ``layout.dim[0].label``): time, setpoint, altitude, error r − y,
  reference-model output y_m, θ1, θ2, control u, u before saturation, velocity used,
  saturated (0/1), stale (0/1), then the integrator state ∫(r − y) dt (``piv``) and the L1
  estimates σ̂, ω̂ and the altitude prediction error ẑ − z (``l1``). Fields a controller does not
  have are NaN (the MRAC ones for the fixed-gain controllers, and so on).
  ``altitude_controller/mission`` (std_msgs/String): mission progress on every change.
  ``land`` (std_msgs/Empty): sent once at the end of a mission when ``land_at_end``.
  ``/diagnostics`` (diagnostic_msgs/DiagnosticArray) at 1 Hz: altitude stale (WARN), dropped
  measurements, controller, mission state.
Stale altitude (none for ``stale_timeout`` s): the command is zero vertical speed (non-hover)
until measurements return; reported in /diagnostics and the state message.
Parameters: see :mod:`altitude_control.node_defaults` (controller, gains, reference model,
filter, Ts, saturation) plus the node's own below; all but the *_source ones can be changed at
run time. A change rebuilds the controller and resets it at the current altitude (bumpless:
no derivative kick, the reference model starts at the plant; θ restart at their initial values).
Time: the ROS clock (``use_sim_time`` follows quad_sim's /clock).
The mission assumes the drone is flying; the node never takes off.
"""

from __future__ import annotations

import math
import sys

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import Range
from std_msgs.msg import Empty, Float64, Float64MultiArray, MultiArrayDimension, String

from robot_common.node_runtime import declare, run_node

from altitude_control.missions import (DISSERTATION_MISSION, LANDING, MissionRunner, flatten_mission,
                                       parse_mission)
from altitude_control.node_defaults import PARAMETERS, controller_from_parameters

RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
STATE_FIELDS = ('time', 'setpoint', 'altitude', 'error', 'model_output', 'theta1', 'theta2', 'control',
                'control_unsaturated', 'velocity', 'saturated', 'stale', 'integrator', 'sigma_hat',
                'omega_hat', 'prediction_error')
NODE_PARAMETERS = {
    'stale_timeout': (0.5, 'no altitude for this long [s] → zero vertical speed, diagnostics WARN', 0.05, 10.0),
    'non_hover_flag': (0.01, 'angular.x sent with every command so that it is never the auto-hover', 1e-5, 0.1),
    'mission_tolerance': (0.1, 'a waypoint is reached within this altitude error [m]', 0.01, 1.0),
    'mission_approach_timeout': (30.0, 'a waypoint not reached within this time [s] fails the mission', 1.0, 600.0),
    'diagnostics_period': (1.0, 'period of /diagnostics [s]', 0.1, 10.0),
}


class AltitudeControllerNode(Node):
    def __init__(self):
        super().__init__('altitude_controller')
        self.params = {}
        for name, (default, description, low, high) in {**PARAMETERS, **NODE_PARAMETERS}.items():
            self.params[name] = declare(self, name, default, description, low=low, high=high)
        self.altitude_source = declare(self, 'altitude_source', 'sonar_height',
                                       'altitude input: sonar_height (Range) or odom (Odometry pose z)',
                                       read_only=True)
        self.velocity_source = declare(self, 'velocity_source', 'hpf',
                                       'velocity feedback: hpf (estimated from the altitude) or odom '
                                       '(twist.linear.z; needs altitude_source odom)', read_only=True)
        if self.altitude_source not in ('sonar_height', 'odom'):
            raise ValueError(f'altitude_source must be sonar_height or odom, got {self.altitude_source!r}')
        if self.velocity_source not in ('hpf', 'odom') or (self.velocity_source == 'odom'
                                                             and self.altitude_source != 'odom'):
            raise ValueError('velocity_source must be hpf, or odom together with altitude_source odom')
        mission = declare(self, 'mission', flatten_mission(parse_mission(DISSERTATION_MISSION)),
                          'waypoints as a flat list [altitude0, dwell0, altitude1, dwell1, ...] (m, s)')
        self.params['mission'] = list(mission)
        self.params['land_at_end'] = declare(self, 'land_at_end', True, 'send land at the end of a mission')
        self.waypoints = parse_mission(self.params['mission'])
        self.controller = controller_from_parameters(self.params)
        self.mission = None

        self.altitude = math.nan
        self.velocity = None
        self.altitude_time = None
        self.setpoint = None
        self.stale = False
        self.stale_events = 0
        self.dropped = 0
        self.last_u = 0.0
        self.samples = 0

        self.cmd_pub = self.create_publisher(Twist, 'cmd_vel', RELIABLE)
        self.state_pub = self.create_publisher(Float64MultiArray, 'altitude_controller/state', RELIABLE)
        self.mission_pub = self.create_publisher(String, 'altitude_controller/mission', RELIABLE)
        self.land_pub = self.create_publisher(Empty, 'land', RELIABLE)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', RELIABLE)
        if self.altitude_source == 'sonar_height':
            self.create_subscription(Range, 'sonar_height', self._on_range, qos_profile_sensor_data)
        else:
            self.create_subscription(Odometry, 'odom', self._on_odom, qos_profile_sensor_data)
        self.create_subscription(Float64, 'altitude_setpoint', self._on_setpoint, RELIABLE)
        self.create_subscription(Empty, 'start_mission', self._on_start_mission, RELIABLE)
        self.create_subscription(Empty, 'stop_mission', self._on_stop_mission, RELIABLE)
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        self.timer = self.create_timer(self.params['sample_time'], self._on_sample)
        self.diag_timer = self.create_timer(self.params['diagnostics_period'], self._publish_diagnostics)
        self.get_logger().info(
            f'altitude controller ready: {self.controller.kind} gains {self.controller.gains}, '
            f'Ts {self.controller.sample_time} s, limit ±{self.controller.output_limit} m/s, '
            f'altitude from {self.altitude_source}')

    # -- inputs -------------------------------------------------------------------------------
    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _measurement(self, z, v=None):
        if not math.isfinite(z) or (v is not None and not math.isfinite(v)):
            self.dropped += 1
            self.get_logger().warn(f'dropped invalid altitude {z} ({self.dropped} so far)', throttle_duration_sec=5.0)
            return
        self.altitude, self.velocity, self.altitude_time = float(z), v, self._now()

    def _on_range(self, msg: Range):
        self._measurement(msg.range)

    def _on_odom(self, msg: Odometry):
        v = msg.twist.twist.linear.z if self.velocity_source == 'odom' else None
        self._measurement(msg.pose.pose.position.z, v)

    def _on_setpoint(self, msg: Float64):
        if not math.isfinite(msg.data) or msg.data < 0.0:
            self.dropped += 1
            self.get_logger().warn(f'dropped invalid altitude setpoint {msg.data}')
            return
        if self.mission is not None and self.mission.active:
            self.mission.abort('aborted by an altitude_setpoint')
            self._publish_mission()
        self._set_setpoint(float(msg.data))

    def _set_setpoint(self, value):
        if self.setpoint is None:  # start controlling: bumpless from the current altitude
            self._reset_controller()
        self.setpoint = value

    def _on_start_mission(self, _msg):
        self.mission = MissionRunner(self.waypoints, tolerance=self.params['mission_tolerance'],
                                     approach_timeout=self.params['mission_approach_timeout'],
                                     land_at_end=self.params['land_at_end'])
        self.mission.start(self._now())
        self._set_setpoint(self.mission.setpoint)
        self.get_logger().info(f'mission started: {len(self.waypoints)} waypoints')
        self._publish_mission()

    def _on_stop_mission(self, _msg):
        if self.mission is not None and self.mission.active:
            self.mission.abort('stopped by stop_mission')
            self._publish_mission()

    # -- parameters ---------------------------------------------------------------------------
    def _merged(self, parameters):
        merged = dict(self.params)
        for p in parameters:
            merged[p.name] = list(p.value) if p.type_ == Parameter.Type.DOUBLE_ARRAY else p.value
        return merged

    def _validate_parameters(self, parameters):
        merged = self._merged(parameters)
        try:
            controller_from_parameters(merged)
            parse_mission(merged['mission'])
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
        if names & set(PARAMETERS):
            old = self.controller.kind
            self.controller = controller_from_parameters(self.params)
            self._reset_controller()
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
            before = self.mission.state, self.mission.index
            sp = self.mission.update(now, self.altitude)
            if self.mission.state == LANDING:
                self.land_pub.publish(Empty())
                self.mission.finish_landing()
                self.setpoint = None  # the drone lands by itself: stop commanding
                self.get_logger().info('mission complete: land sent')
            elif sp is not None:
                self.setpoint = sp
            if (self.mission.state, self.mission.index) != before:
                self._publish_mission()
        if self.setpoint is None:
            return
        stale = self.altitude_time is None or now - self.altitude_time > self.params['stale_timeout']
        if stale and not self.stale:
            self.stale_events += 1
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
        self.samples += 1
        cmd = Twist()
        cmd.linear.z = float(u)
        cmd.angular.x = float(self.params['non_hover_flag'])
        self.cmd_pub.publish(cmd)
        self._publish_state(now, u)

    def _publish_state(self, now, u):
        s = self.controller.signals
        msg = Float64MultiArray()
        msg.layout.dim = [MultiArrayDimension(label=','.join(STATE_FIELDS), size=len(STATE_FIELDS),
                                              stride=len(STATE_FIELDS))]
        # the state is published only while a setpoint is set
        msg.data = [float(v) for v in (now, self.setpoint, self.altitude, s.error, s.model_output, s.theta1,  # type: ignore[arg-type]
                                       s.theta2, u, s.unsaturated if not self.stale else 0.0, s.velocity,
                                       1.0 if s.saturated and not self.stale else 0.0, 1.0 if self.stale else 0.0,
                                       s.integrator, s.sigma_hat, s.omega_hat, s.prediction_error)]
        self.state_pub.publish(msg)

    def _publish_mission(self):
        if self.mission is None:
            return
        p = self.mission.progress()
        sp = 'none' if p['setpoint'] is None else f'{p["setpoint"]:.2f}'
        self.mission_pub.publish(String(data=f'{p["state"]} {p["waypoint"]}/{p["waypoints"]} setpoint {sp}: '
                                             f'{p["message"]}'))

    def _publish_diagnostics(self):
        now = self._now()
        age = math.inf if self.altitude_time is None else now - self.altitude_time
        status = DiagnosticStatus(name='altitude_controller: altitude loop', hardware_id='altitude_controller')
        if self.setpoint is not None and self.stale:
            status.level, status.message = DiagnosticStatus.WARN, 'altitude stale: commanding zero vertical speed'
        elif self.setpoint is None:
            status.level, status.message = DiagnosticStatus.OK, 'idle (no setpoint)'
        else:
            status.level, status.message = DiagnosticStatus.OK, 'controlling'
        values = {'controller': self.controller.kind, 'gains': str(self.controller.gains),
                  'setpoint': str(self.setpoint), 'altitude': f'{self.altitude:.3f}',
                  'altitude_age': f'{age:.3f}', 'stale': str(self.stale), 'stale_events': str(self.stale_events),
                  'dropped': str(self.dropped), 'samples': str(self.samples),
                  'mission': self.mission.state if self.mission is not None else 'none'}
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(msg)

    def on_shutdown(self):
        if self.setpoint is not None:
            self.cmd_pub.publish(Twist())  # all zero: hand over to the drone's auto-hover


def main(args=None):
    sys.exit(run_node(AltitudeControllerNode, args=args))


if __name__ == '__main__':
    main()
