"""``ardrone_driver_node``: the AR.Drone 2.0 as ROS topics, ardrone_autonomy-compatible (docs/architecture.md §3).

Thin adapter over :class:`ardrone_driver.driver.ArdroneDriver` (protocol → link → driver → node):
cmd_vel/takeoff/land/reset go to the driver, its validated samples become sonar_height, odom, imu,
battery and state, its diagnostics /diagnostics, its events log lines. With each odom it
broadcasts odom → base_link on /tf, and it publishes /tf_static (sonar, cameras) and
robot_description, exactly as quad_sim_node (``robot_common.tf_publishing``). The sockets are
non-blocking and polled from steady-clock timers (protocol timing is wall time even when the node
runs on sim time; stamps use the node clock). An exception in a callback is logged and counted
(``callback_errors`` in /diagnostics) and never ends the node: the drone must not lose its driver
over one bad packet.
"""

from __future__ import annotations

import functools
import math
import sys
import time
import traceback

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

from robot_common.node_runtime import declare, run_node
from robot_common.robot_description import ARDRONE_SONAR_FRAME, ardrone_static_transforms, ardrone_urdf
from robot_common.tf_publishing import FramePublisher

from ..driver import ArdroneDriver, DriverSettings, TelemetryLimits
from ..link import ArdroneLink, LinkConfig

RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
COMMANDS = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
EVENTS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
POLL_PERIOD = 0.005
LEVELS = {'OK': DiagnosticStatus.OK, 'WARN': DiagnosticStatus.WARN, 'ERROR': DiagnosticStatus.ERROR}
THROTTLE = {'rejected': 1.0, 'invalid_cmd_vel': 1.0, 'cmd_vel_timeout': 2.0}  # s, per event key
# Runtime-changeable drone limits: parameter → (CONFIG key, scale to the drone's unit).
LIMITS = {
    'control_vz_max': ('control:control_vz_max', 1000.0, int),
    'euler_angle_max': ('control:euler_angle_max', 1.0, float),
    'control_yaw': ('control:control_yaw', 1.0, float),
    'altitude_max': ('control:altitude_max', 1000.0, int),
    'altitude_min': ('control:altitude_min', 1000.0, int),
}


def guarded(method):
    """Run a callback so that an exception is logged and counted instead of ending the node."""
    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        try:
            return method(self, *args, **kwargs)
        except Exception as exc:  # noqa: BLE001 - the driver must outlive any single callback
            self.callback_errors += 1
            where = traceback.extract_tb(exc.__traceback__)[-1]
            self.get_logger().error(
                f'{method.__name__}: {type(exc).__name__}: {exc} ({where.filename}:{where.lineno}); '
                'callback skipped', throttle_duration_sec=1.0)
            return None
    return wrapper


class ArdroneDriverNode(Node):
    def __init__(self):
        super().__init__('ardrone_driver')
        self.callback_errors = 0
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
        cmd_vel_timeout = declare(self, 'cmd_vel_timeout', 0.5, 'hover when cmd_vel is older than this [s]',
                                  low=0.05, high=10.0)
        takeoff_timeout = declare(self, 'takeoff_timeout', 5.0,
                                  'a take-off the drone does not report airborne within this is withdrawn [s]',
                                  low=0.5, high=60.0, read_only=True)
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
        # odom -> base_link on /tf, sonar and camera frames on /tf_static, the URDF: quad_sim_node's
        self.frames = FramePublisher(self, ardrone_static_transforms(), ardrone_urdf())
        self.base_frame = self.frames.base_frame  # body frame: imu, odom child
        self.odom_frame = self.frames.odom_frame
        self.sonar_frame = self.frames.frame(ARDRONE_SONAR_FRAME)
        self.sonar_min = declare(self, 'sonar_min_range', 0.0, 'sonar minimum range [m]', low=0.0, high=1.0,
                                 read_only=True)
        self.sonar_max = declare(self, 'sonar_max_range', 6.0, 'sonar maximum range [m]', low=0.5, high=20.0,
                                 read_only=True)
        self.sonar_fov = declare(self, 'sonar_field_of_view', 0.7, 'sonar cone [rad]', low=0.01, high=3.0,
                                 read_only=True)
        config_ids = tuple(i.strip() for i in ids.split(',')) if ids.strip() else ()
        self.link_config = LinkConfig(
            drone_ip=p['drone_ip'], at_port=p['at_port'], navdata_port=p['navdata_port'],
            navdata_demo=p['navdata_demo'], navdata_options=p['navdata_options'],
            command_period=p['command_period'], navdata_timeout=p['navdata_timeout'],
            control_vz_max=p['control_vz_max'], euler_angle_max=p['euler_angle_max'],
            control_yaw=p['control_yaw'], altitude_max=p['altitude_max'], altitude_min=p['altitude_min'],
            outdoor=p['outdoor'], config_ids=config_ids)
        self.link = ArdroneLink(self.link_config)  # validates (one-line ValueError)
        self.driver = ArdroneDriver(
            self.link, DriverSettings(cmd_vel_timeout=cmd_vel_timeout, takeoff_timeout=takeoff_timeout),
            self._limits())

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

        self.last_state = None
        self.last_state_publish = 0.0
        self._logged_at: dict[str, float] = {}

        self.link.open()
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(POLL_PERIOD, self._poll, clock=steady)
        self.create_timer(self.link_config.command_period, self._tick, clock=steady)
        self.create_timer(diag_period, self._publish_diagnostics, clock=steady)
        self.get_logger().info(
            f'ardrone_driver ready: drone {p["drone_ip"]} at={p["at_port"]} navdata={p["navdata_port"]} '
            f'({"demo" if p["navdata_demo"] else "full"} navdata)')

    def _limits(self) -> TelemetryLimits:
        return TelemetryLimits(max_altitude=max(float(self.sonar_max), self.link_config.altitude_max + 1.0))

    # --- inputs --------------------------------------------------------------------------------

    @guarded
    def _on_cmd_vel(self, msg: Twist):
        self.driver.handle_cmd_vel(msg.linear, msg.angular, time.monotonic())
        self._log(self.driver.pop_events())

    @guarded
    def _on_takeoff(self, _msg):
        refused = self.driver.request_takeoff(time.monotonic())
        if refused:
            self.get_logger().warn(f'takeoff ignored: {refused}')
        else:
            self.get_logger().info('takeoff')

    @guarded
    def _on_land(self, _msg):
        self.get_logger().info('land')
        self.driver.request_land(time.monotonic())

    @guarded
    def _on_reset(self, _msg):
        self.get_logger().info('reset: toggling emergency')
        self.driver.request_reset(time.monotonic())

    @guarded
    def _srv_flattrim(self, _req, resp):
        if self.link.flying or not self.link.link_up:
            resp.success, resp.message = False, 'flat trim only on the ground with a live link'
        else:
            self.link.flat_trim()
            resp.success, resp.message = True, 'flat trim sent'
        return resp

    @guarded
    def _srv_calibrate(self, _req, resp):
        if not self.link.flying:
            resp.success, resp.message = False, 'magnetometer calibration only while flying'
        else:
            self.link.calibrate_magnetometer()
            resp.success, resp.message = True, 'calibration started'
        return resp

    @guarded
    def _srv_emergency(self, _req, resp):
        if self.link.emergency:
            resp.success, resp.message = False, 'already in emergency; publish on reset to recover'
        else:
            self.driver.request_reset(time.monotonic())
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
        self.driver.limits = self._limits()
        for param in params:
            if param.name == 'cmd_vel_timeout':
                self.driver.settings = DriverSettings(cmd_vel_timeout=float(param.value),
                                                      takeoff_timeout=self.driver.settings.takeoff_timeout)
            elif param.name == 'land_on_shutdown':
                self.land_on_shutdown = bool(param.value)
        return SetParametersResult(successful=True)

    # --- periodic ------------------------------------------------------------------------------

    def _log(self, events):
        """Log the driver's events; repetitive kinds at most once per ``THROTTLE[key]`` seconds."""
        logger = self.get_logger()
        now = time.monotonic()
        for event in events:
            throttle = THROTTLE.get(event.key)
            if throttle is not None:
                if now - self._logged_at.get(event.key, -math.inf) < throttle:
                    continue
                self._logged_at[event.key] = now
            # rclpy keys its severity check on the call site: one call per level.
            if event.level == 'error':
                logger.error(event.text)
            elif event.level == 'warn':
                logger.warn(event.text)
            else:
                logger.info(event.text)

    @guarded
    def _tick(self):
        self._log(self.driver.tick(time.monotonic()))

    @guarded
    def _poll(self):
        update = self.driver.update(time.monotonic())
        self._log(update.events)
        for sample in update.samples:
            self._publish(sample)

    def _publish(self, sample):
        tel = sample.telemetry
        stamp = self.get_clock().now().to_msg()
        now = time.monotonic()
        if tel.flight_state != self.last_state or now - self.last_state_publish > 1.0:
            self.last_state = tel.flight_state
            self.last_state_publish = now
            self.state_pub.publish(String(data=str(tel.flight_state)))
        if tel.sonar_altitude is not None:
            rng = Range()
            rng.header.stamp, rng.header.frame_id = stamp, self.sonar_frame
            rng.radiation_type = Range.ULTRASOUND
            rng.field_of_view = float(self.sonar_fov)
            rng.min_range, rng.max_range = float(self.sonar_min), float(self.sonar_max)
            rng.range = float(min(self.sonar_max, max(self.sonar_min, tel.sonar_altitude)))
            self.sonar_pub.publish(rng)
        if sample.orientation is not None:
            self._publish_imu(stamp, sample.orientation, tel)
        if sample.odometry_xy is not None:
            self._publish_odom(stamp, sample.orientation, sample.odometry_xy, tel)
        if tel.battery_percent is not None:
            bat = BatteryState()
            bat.header.stamp = stamp
            bat.percentage = float(tel.battery_percent) / 100.0
            bat.voltage = float(tel.battery_voltage) if tel.battery_voltage is not None else math.nan
            bat.current = bat.charge = bat.capacity = bat.design_capacity = math.nan  # unknown (REP)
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

    def _publish_odom(self, stamp, q, xy, tel):
        vx, vy, vz = tel.body_velocity
        odom = Odometry()
        odom.header.stamp, odom.header.frame_id = stamp, self.odom_frame
        odom.child_frame_id = self.base_frame
        odom.pose.pose.position.x, odom.pose.pose.position.y = xy
        odom.pose.pose.position.z = float(tel.altitude)
        o = odom.pose.pose.orientation
        o.x, o.y, o.z, o.w = q
        odom.twist.twist.linear.x, odom.twist.twist.linear.y, odom.twist.twist.linear.z = vx, vy, vz
        if tel.angular_velocity is not None:
            w = odom.twist.twist.angular
            w.x, w.y, w.z = tel.angular_velocity
        self.odom_pub.publish(odom)
        self.frames.publish_odometry(odom)

    @guarded
    def _publish_diagnostics(self):
        level, message, values = self.driver.diagnostics(time.monotonic())
        values['callback_errors'] = self.callback_errors
        status = DiagnosticStatus(name='ardrone_driver: link', hardware_id=self.link_config.drone_ip,
                                  level=LEVELS[level], message=message)
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(msg)

    # --- shutdown ------------------------------------------------------------------------------

    def on_shutdown(self):
        """Land if flying (parameter ``land_on_shutdown``), then close the sockets."""
        try:
            if self.land_on_shutdown and self.driver.landing_needed():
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
