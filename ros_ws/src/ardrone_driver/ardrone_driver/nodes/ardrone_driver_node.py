"""``ardrone_driver_node``: the AR.Drone 2.0 as ROS topics, ardrone_autonomy-compatible (docs/architecture.md §3).

Thin adapter over :class:`ardrone_driver.link.ArdroneLink`: cmd_vel/takeoff/land/reset become AT
commands (mapping in :mod:`ardrone_driver.conversions`), navdata becomes sonar_height, odom, imu,
battery, state and /diagnostics. The sockets are non-blocking and polled from steady-clock timers
(protocol timing is wall time even when the node runs on sim time; stamps use the node clock).
"""

from __future__ import annotations

import math
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import BatteryState, Imu, Range
from std_msgs.msg import Empty, String
from std_srvs.srv import Trigger

from quad_sim.node_runtime import declare, run_node

from ..conversions import quaternion_from_euler, telemetry, twist_to_pcmd
from ..link import ArdroneLink, LinkConfig
from ..navdata import DroneState, state_names

RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
COMMANDS = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
EVENTS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
POLL_PERIOD = 0.005
MIN_FORCED_GAP = 0.005
# Runtime-changeable drone limits: parameter → (CONFIG key, scale to the drone's unit).
LIMITS = {
    'control_vz_max': ('control:control_vz_max', 1000.0, int),
    'euler_angle_max': ('control:euler_angle_max', 1.0, float),
    'control_yaw': ('control:control_yaw', 1.0, float),
    'altitude_max': ('control:altitude_max', 1000.0, int),
    'altitude_min': ('control:altitude_min', 1000.0, int),
}


class ArdroneDriverNode(Node):
    def __init__(self):
        super().__init__('ardrone_driver')
        p = {}
        p['drone_ip'] = declare(self, 'drone_ip', '192.168.1.1', 'IPv4 address of the drone', read_only=True)
        p['at_port'] = declare(self, 'at_port', 5556, 'drone UDP port for AT commands', low=1, high=65535,
                               read_only=True)
        p['navdata_port'] = declare(self, 'navdata_port', 5554, 'drone UDP port for navdata', low=1, high=65535,
                                    read_only=True)
        p['navdata_demo'] = declare(self, 'navdata_demo', True,
                                    'true: demo navdata at 15 Hz; false: full navdata at 200 Hz', read_only=True)
        p['navdata_options'] = declare(self, 'navdata_options', 0,
                                       'full-mode option mask (bit n = tag n); 0 = keep the drone default',
                                       low=0, high=2**28 - 1, read_only=True)
        p['command_period'] = declare(self, 'command_period', 0.03, 'AT command period [s]', low=0.005, high=1.0,
                                      read_only=True)
        p['navdata_timeout'] = declare(self, 'navdata_timeout', 0.5,
                                       'no navdata for this long = link lost: hover, re-trigger [s]',
                                       low=0.05, high=10.0, read_only=True)
        self.cmd_vel_timeout = declare(self, 'cmd_vel_timeout', 0.5, 'hover when cmd_vel is older than this [s]',
                                       low=0.05, high=10.0)
        p['control_vz_max'] = declare(self, 'control_vz_max', 0.7,
                                      'maximum vertical speed [m/s]; cmd_vel.linear.z is scaled by it',
                                      low=0.2, high=2.0)
        p['euler_angle_max'] = declare(self, 'euler_angle_max', 0.21, 'maximum tilt [rad] (linear.x/y = 1)',
                                       low=0.01, high=0.52)
        p['control_yaw'] = declare(self, 'control_yaw', 1.75, 'maximum yaw rate [rad/s]', low=0.7, high=6.11)
        p['altitude_max'] = declare(self, 'altitude_max', 3.0, 'altitude ceiling [m]', low=0.5, high=100.0)
        p['altitude_min'] = declare(self, 'altitude_min', 0.05, 'minimum altitude [m]', low=0.05, high=10.0)
        p['outdoor'] = declare(self, 'outdoor', False, 'outdoor flight (hull and limits)', read_only=True)
        ids = declare(self, 'config_ids', '',
                      'session,profile,application ids (8 hex digits each) sent before each CONFIG; empty = none',
                      read_only=True)
        diag_period = declare(self, 'diagnostics_period', 1.0, '/diagnostics publication period [s]',
                              low=0.05, high=60.0, read_only=True)
        self.land_on_shutdown = declare(self, 'land_on_shutdown', True, 'send land at shutdown when flying')
        self.base_frame = declare(self, 'frame_id', 'ardrone_base_link', 'body frame (imu, odom child)',
                                  read_only=True)
        self.odom_frame = declare(self, 'odom_frame', 'odom', 'odometry frame', read_only=True)
        self.sonar_frame = declare(self, 'sonar_frame', 'ardrone_base_sonar', 'sonar frame', read_only=True)
        self.sonar_min = declare(self, 'sonar_min_range', 0.0, 'sonar minimum range [m]', low=0.0, high=1.0,
                                 read_only=True)
        self.sonar_max = declare(self, 'sonar_max_range', 6.0, 'sonar maximum range [m]', low=0.5, high=20.0,
                                 read_only=True)
        self.sonar_fov = declare(self, 'sonar_field_of_view', 0.7, 'sonar cone [rad]', low=0.01, high=3.0,
                                 read_only=True)
        config_ids = tuple(i.strip() for i in ids.split(',')) if ids else ()
        if config_ids and len(config_ids) != 3:
            raise ValueError('config_ids must be "session,profile,application"')
        self.link_config = LinkConfig(
            drone_ip=p['drone_ip'], at_port=p['at_port'], navdata_port=p['navdata_port'],
            navdata_demo=p['navdata_demo'], navdata_options=p['navdata_options'],
            command_period=p['command_period'], navdata_timeout=p['navdata_timeout'],
            control_vz_max=p['control_vz_max'], euler_angle_max=p['euler_angle_max'],
            control_yaw=p['control_yaw'], altitude_max=p['altitude_max'], altitude_min=p['altitude_min'],
            outdoor=p['outdoor'], config_ids=config_ids)
        self.link = ArdroneLink(self.link_config)

        self.sonar_pub = self.create_publisher(Range, 'sonar_height', RELIABLE)
        self.odom_pub = self.create_publisher(Odometry, 'odom', RELIABLE)
        self.imu_pub = self.create_publisher(Imu, 'imu', RELIABLE)
        self.battery_pub = self.create_publisher(BatteryState, 'battery', RELIABLE)
        self.state_pub = self.create_publisher(String, 'state', RELIABLE)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', RELIABLE)
        self.create_subscription(Twist, 'cmd_vel', self._on_cmd_vel, COMMANDS)
        self.create_subscription(Empty, 'takeoff', self._on_takeoff, EVENTS)
        self.create_subscription(Empty, 'land', self._on_land, EVENTS)
        self.create_subscription(Empty, 'reset', self._on_reset, EVENTS)
        self.create_service(Trigger, 'flattrim', self._srv_flattrim)
        self.create_service(Trigger, 'calibrate_magnetometer', self._srv_calibrate)
        self.create_service(Trigger, 'emergency', self._srv_emergency)
        self.add_on_set_parameters_callback(self._on_parameters)

        self.last_cmd_vel: float | None = None
        self.cmd_vel_timeouts = 0
        self.invalid_cmd_vel = 0
        self.last_state = None
        self.last_state_publish = 0.0
        self.odom_xy = [0.0, 0.0]
        self.odom_last_time: float | None = None
        self._diag_count = 0
        self._diag_time = time.monotonic()
        self._was_up = False

        self.link.open()
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(POLL_PERIOD, self._poll, clock=steady)
        self.create_timer(self.link_config.command_period, self._tick, clock=steady)
        self.create_timer(diag_period, self._publish_diagnostics, clock=steady)
        self.get_logger().info(
            f'ardrone_driver ready: drone {p["drone_ip"]} at={p["at_port"]} navdata={p["navdata_port"]} '
            f'({"demo" if p["navdata_demo"] else "full"} navdata)')

    # --- inputs --------------------------------------------------------------------------------

    def _on_cmd_vel(self, msg: Twist):
        self.last_cmd_vel = time.monotonic()
        try:
            cmd = twist_to_pcmd(msg.linear, msg.angular, self.link_config.control_vz_max,
                                self.link_config.control_yaw)
        except ValueError as exc:
            self.invalid_cmd_vel += 1
            self.get_logger().warn(f'{exc}; hovering', throttle_duration_sec=1.0)
            self.link.hover()
            return
        if cmd.hover:
            self.link.hover()
        else:
            self.link.set_motion(cmd.roll, cmd.pitch, cmd.gaz, cmd.yaw)
        self._send_now()

    def _send_now(self):
        last = self.link._last_send
        now = time.monotonic()
        if last is None or now - last >= MIN_FORCED_GAP:
            self.link.tick(now, force=True)

    def _on_takeoff(self, _msg):
        if not self.link.link_up:
            self.get_logger().warn('takeoff ignored: no navdata from the drone')
            return
        if self.link.emergency:
            self.get_logger().warn('takeoff ignored: drone in emergency (send reset first)')
            return
        self.get_logger().info('takeoff')
        self.link.takeoff()
        self._send_now()

    def _on_land(self, _msg):
        self.get_logger().info('land')
        self.link.land()
        self._send_now()

    def _on_reset(self, _msg):
        self.get_logger().info('reset: toggling emergency')
        self.link.toggle_emergency()
        self._send_now()

    def _srv_flattrim(self, _req, resp):
        if self.link.flying or not self.link.link_up:
            resp.success, resp.message = False, 'flat trim only on the ground with a live link'
        else:
            self.link.flat_trim()
            resp.success, resp.message = True, 'flat trim sent'
        return resp

    def _srv_calibrate(self, _req, resp):
        if not self.link.flying:
            resp.success, resp.message = False, 'magnetometer calibration only while flying'
        else:
            self.link.calibrate_magnetometer()
            resp.success, resp.message = True, 'calibration started'
        return resp

    def _srv_emergency(self, _req, resp):
        if self.link.emergency:
            resp.success, resp.message = False, 'already in emergency; publish on reset to recover'
        else:
            self.link.toggle_emergency()
            resp.success, resp.message = True, 'emergency: motors cut'
        return resp

    def _on_parameters(self, params):
        limits = {p.name: float(p.value) for p in params if p.name in LIMITS}
        low = limits.get('altitude_min', self.link_config.altitude_min)
        high = limits.get('altitude_max', self.link_config.altitude_max)
        if low >= high:
            return SetParametersResult(successful=False, reason='altitude_min must be below altitude_max')
        for name, value in limits.items():
            setattr(self.link_config, name, value)  # also used by a later re-bring-up
            key, scale, kind = LIMITS[name]
            self.link.configure(key, round(value * scale, 4) if kind is float else int(round(value * scale)))
        for param in params:
            if param.name == 'cmd_vel_timeout':
                self.cmd_vel_timeout = float(param.value)
            elif param.name == 'land_on_shutdown':
                self.land_on_shutdown = bool(param.value)
        return SetParametersResult(successful=True)

    # --- periodic ------------------------------------------------------------------------------

    def _tick(self):
        now = time.monotonic()
        if (self.last_cmd_vel is not None and self.link.progressive
                and now - self.last_cmd_vel > self.cmd_vel_timeout):
            self.cmd_vel_timeouts += 1
            self.get_logger().warn(f'cmd_vel older than {self.cmd_vel_timeout:.2f} s: hovering',
                                   throttle_duration_sec=2.0)
            self.link.hover()
        self.link.tick(now)
        if self._was_up and not self.link.link_up:
            self.get_logger().error('navdata lost: hovering and re-triggering the drone')
        elif not self._was_up and self.link.link_up:
            self.get_logger().info('navdata link up')
        self._was_up = self.link.link_up

    def _poll(self):
        for packet in self.link.poll():
            self._diag_count += 1
            self._publish(packet)

    def _publish(self, packet):
        tel = telemetry(packet)
        stamp = self.get_clock().now().to_msg()
        now = time.monotonic()
        if tel.flight_state != self.last_state or now - self.last_state_publish > 1.0:
            if tel.flight_state != self.last_state:
                self.get_logger().info(f'drone state: {tel.flight_state}')
            self.last_state = tel.flight_state
            self.last_state_publish = now
            self.state_pub.publish(String(data=tel.flight_state))
        if tel.sonar_altitude is not None:
            rng = Range()
            rng.header.stamp, rng.header.frame_id = stamp, self.sonar_frame
            rng.radiation_type = Range.ULTRASOUND
            rng.field_of_view = float(self.sonar_fov)
            rng.min_range, rng.max_range = float(self.sonar_min), float(self.sonar_max)
            rng.range = float(min(self.sonar_max, max(self.sonar_min, tel.sonar_altitude)))
            self.sonar_pub.publish(rng)
        if tel.roll is not None:
            q = quaternion_from_euler(tel.roll, tel.pitch, tel.yaw)
            self._publish_imu(stamp, q, tel)
            self._publish_odom(stamp, q, tel, now)
        if tel.battery_percent is not None:
            bat = BatteryState()
            bat.header.stamp = stamp
            bat.percentage = float(tel.battery_percent) / 100.0
            bat.voltage = float(tel.battery_voltage) if tel.battery_voltage is not None else math.nan
            bat.current = bat.charge = bat.capacity = bat.design_capacity = math.nan
            bat.power_supply_status = BatteryState.POWER_SUPPLY_STATUS_DISCHARGING
            bat.power_supply_technology = BatteryState.POWER_SUPPLY_TECHNOLOGY_LIPO
            bat.present = True
            self.battery_pub.publish(bat)

    def _publish_imu(self, stamp, q, tel):
        imu = Imu()
        imu.header.stamp, imu.header.frame_id = stamp, self.base_frame
        imu.orientation.x, imu.orientation.y, imu.orientation.z, imu.orientation.w = q
        if tel.angular_velocity is not None:
            imu.angular_velocity.x, imu.angular_velocity.y, imu.angular_velocity.z = tel.angular_velocity
        else:
            imu.angular_velocity_covariance[0] = -1.0  # not in demo navdata
        if tel.linear_acceleration is not None:
            a = imu.linear_acceleration
            a.x, a.y, a.z = tel.linear_acceleration
        else:
            imu.linear_acceleration_covariance[0] = -1.0
        self.imu_pub.publish(imu)

    def _publish_odom(self, stamp, q, tel, now):
        vx, vy, vz = tel.body_velocity
        if self.odom_last_time is not None:
            dt = min(0.5, now - self.odom_last_time)
            c, s = math.cos(tel.yaw), math.sin(tel.yaw)
            self.odom_xy[0] += (c * vx - s * vy) * dt
            self.odom_xy[1] += (s * vx + c * vy) * dt
        self.odom_last_time = now
        odom = Odometry()
        odom.header.stamp, odom.header.frame_id = stamp, self.odom_frame
        odom.child_frame_id = self.base_frame
        odom.pose.pose.position.x, odom.pose.pose.position.y = self.odom_xy
        odom.pose.pose.position.z = float(tel.altitude)
        o = odom.pose.pose.orientation
        o.x, o.y, o.z, o.w = q
        odom.twist.twist.linear.x, odom.twist.twist.linear.y, odom.twist.twist.linear.z = vx, vy, vz
        if tel.angular_velocity is not None:
            w = odom.twist.twist.angular
            w.x, w.y, w.z = tel.angular_velocity
        self.odom_pub.publish(odom)

    def _publish_diagnostics(self):
        now = time.monotonic()
        rate = self._diag_count / max(1e-6, now - self._diag_time)
        self._diag_count, self._diag_time = 0, now
        link, stats = self.link, self.link.stats
        status = DiagnosticStatus(name='ardrone_driver: link', hardware_id=self.link_config.drone_ip)
        state = link.last_navdata.state if link.last_navdata is not None else 0
        if not link.link_up:
            status.level, status.message = DiagnosticStatus.ERROR, 'navdata lost'
        elif link.phase != 'running':
            status.level, status.message = DiagnosticStatus.WARN, f'bring-up: {link.phase}'
        elif state & (DroneState.COM_WATCHDOG | DroneState.VBAT_LOW | DroneState.EMERGENCY):
            status.level = DiagnosticStatus.WARN
            status.message = 'drone reports ' + ', '.join(
                n for n in state_names(state) if n in ('COM_WATCHDOG', 'VBAT_LOW', 'EMERGENCY'))
        else:
            status.level, status.message = DiagnosticStatus.OK, 'navdata streaming'
        values = {
            'link': 'up' if link.link_up else 'lost', 'phase': link.phase,
            'navdata_rate_hz': f'{rate:.1f}', 'navdata_age_s': f'{link.navdata_age(now):.3f}',
            'flight_state': self.last_state or 'unknown',
            'link_losses': stats.link_losses, 'retriggers': stats.retriggers,
            'checksum_errors': stats.checksum_errors, 'decode_errors': stats.decode_errors,
            'stale_dropped': stats.stale_dropped, 'foreign_dropped': stats.foreign_dropped,
            'watchdog_reports': stats.watchdog_reports, 'comwdg_sent': stats.comwdg_sent,
            'config_retries': stats.config_retries, 'bootstrap_restarts': stats.bootstrap_restarts,
            'cmd_vel_timeouts': self.cmd_vel_timeouts, 'invalid_cmd_vel': self.invalid_cmd_vel,
            'drone_state': ' '.join(state_names(state)),
        }
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(msg)

    # --- shutdown ------------------------------------------------------------------------------

    def on_shutdown(self):
        """Land if flying (parameter ``land_on_shutdown``), then close the sockets."""
        try:
            if self.land_on_shutdown and self.link.flying and self.link.link_up:
                self.get_logger().info('shutdown: landing')
                self.link.land()
                self.link.hover()
                for _ in range(5):
                    self.link.tick(force=True)
                    time.sleep(self.link_config.command_period)
        finally:
            self.link.close()


def main(args=None):
    sys.exit(run_node(ArdroneDriverNode, args=args))


if __name__ == '__main__':
    main()
