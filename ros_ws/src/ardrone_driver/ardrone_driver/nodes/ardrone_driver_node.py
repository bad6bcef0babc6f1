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
from dataclasses import asdict, replace
import math
import sys
import time
import traceback

from adaptive_nav_interfaces.msg import FlightState as FlightStateMsg, Navdata as NavdataMsg
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import BatteryState, Imu, Range

from robot_common import ardrone_interface as iface
from robot_common.node_runtime import run_node
from robot_common.qos import PROFILES
from robot_common.parameters import create_endpoints, load_node_spec
from robot_common.robot_description import ARDRONE_SONAR_FRAME, ardrone_static_transforms, ardrone_urdf
from robot_common.tf_publishing import FramePublisher

from ..driver import ArdroneDriver, DriverSettings, TelemetryLimits
from ..link import ArdroneLink, LinkConfig

QOS = PROFILES  # the workspace's named QoS profiles (robot_common.qos)
POLL_PERIOD = 0.005
LEVELS = {'OK': DiagnosticStatus.OK, 'WARN': DiagnosticStatus.WARN, 'ERROR': DiagnosticStatus.ERROR}
THROTTLE = {'rejected': 1.0, 'invalid_cmd_vel': 1.0, 'cmd_vel_timeout': 2.0, 'cmd_vel_clipped': 1.0}  # s, per key
# Runtime-changeable drone limits: parameter → (CONFIG key, scale from SI to the drone's unit).
LIMITS = {
    'control_vz_max': ('control:control_vz_max', 1000.0, int),
    'euler_angle_max': ('control:euler_angle_max', 1.0, float),
    'control_yaw': ('control:control_yaw', 1.0, float),
    'altitude_max': ('control:altitude_max', 1000.0, int),
    'altitude_min': ('control:altitude_min', 1000.0, int),
}
#: Parameters that are LinkConfig fields of the same name and meaning, passed on as they are.
LINK_PARAMETERS = (
    'drone_ip',
    'at_port',
    'navdata_port',
    'navdata_demo',
    'navdata_options',
    'command_period',
    'navdata_timeout',
    'outdoor',
)
FLOAT32_MAX = 3.4e38
RECORD_DATE_FORMAT = '%Y%m%d_%H%M%S'  # the SDK's ARDRONE_FILE_DATE_FORMAT

# the pair's table (robot_common node_specs/ardrone_pair.yaml), then node_specs/ardrone_driver_node.yaml
SPEC = iface.node_spec(load_node_spec('ardrone_driver', 'ardrone_driver_node'))


def state_message(state, commands_received: int, last_command, stamp, frame_id: str) -> FlightStateMsg:
    """The ``state`` message: the FlightState enum value is the message constant (one mapping)."""
    msg = FlightStateMsg(
        state=int(state),
        label=state.label,
        commands_received=int(commands_received),
        last_command=last_command.value if last_command is not None else '',
    )
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    return msg


def navdata_message(fields: dict, stamp, frame_id: str) -> NavdataMsg:
    """An ``adaptive_nav_interfaces/msg/Navdata`` from its field values (missing fields stay 0)."""
    msg = NavdataMsg()
    for name, value in fields.items():
        if isinstance(value, float) and not (math.isfinite(value) and abs(value) < FLOAT32_MAX):
            value = math.nan  # a hostile or overflowing float: NaN = unknown, never a crash
        setattr(msg, name, value)
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    return msg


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
                f'{method.__name__}: {type(exc).__name__}: {exc} ({where.filename}:{where.lineno}); callback skipped',
                throttle_duration_sec=1.0,
            )
            return None

    return wrapper


class ArdroneDriverNode(Node):
    def __init__(self):
        super().__init__('ardrone_driver')
        self.callback_errors = 0
        iface.accept_bool_navdata_demo(self)
        p = SPEC.declare(self, on_change=self._on_parameters)
        shared = p
        cmd_vel_timeout, takeoff_timeout = p['cmd_vel_timeout'], p['takeoff_timeout']
        p['navdata_demo'] = bool(p['navdata_demo'])
        self.realtime_navdata, looprate = p['realtime_navdata'], p['looprate']
        limits, notes = iface.limits_from_parameters(p)
        altitude_min, altitude_max, more = iface.altitude_limits(p)
        for note in notes + more:
            self.get_logger().info(note)
        ids, diag_period, self.land_on_shutdown = p['config_ids'], p['diagnostics_period'], p['land_on_shutdown']
        # odom -> base_link on /tf, sonar and camera frames on /tf_static, the URDF: quad_sim_node's
        self.frames = FramePublisher(self, ardrone_static_transforms(), ardrone_urdf())
        self.base_frame = self.frames.base_frame  # body frame: imu, odom child
        self.odom_frame = self.frames.odom_frame
        self.sonar_frame = self.frames.frame(ARDRONE_SONAR_FRAME)
        self.sonar_min = 0.0
        self.sonar_max = shared['sonar_max_range']
        self.sonar_fov = shared['sonar_field_of_view']
        config_ids = tuple(i.strip() for i in ids.split(',')) if ids.strip() else ()
        self.link_config = LinkConfig(
            **{name: p[name] for name in LINK_PARAMETERS},
            **asdict(limits),  # euler_angle_max, control_vz_max, control_yaw in SI
            altitude_max=altitude_max,
            altitude_min=altitude_min,
            config_ids=config_ids,
        )
        self.link = ArdroneLink(self.link_config)  # validates (one-line ValueError)
        self.driver = ArdroneDriver(
            self.link,
            DriverSettings(
                cmd_vel_timeout=cmd_vel_timeout, takeoff_timeout=takeoff_timeout, cmd_vel_units=shared['cmd_vel_units']
            ),
            self._limits(),
        )

        # every topic and service of the pair's one table (robot_common.ardrone_interface)
        pubs = create_endpoints(self, iface.TOPICS + iface.SERVICES)  # _on_<topic>, _srv_<service>
        self.sonar_pub, self.odom_pub, self.imu_pub = pubs['sonar_height'], pubs['odom'], pubs['imu']
        self.battery_pub, self.navdata_pub, self.state_pub = pubs['battery'], pubs['navdata'], pubs['state']
        self.diag_pub = pubs['/diagnostics']

        self.last_state = None
        self.last_state_publish = 0.0
        self.published_commands = 0
        self.pending_sample = None
        self._logged_at: dict[str, float] = {}

        self.link.open()
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(POLL_PERIOD, self._poll, clock=steady)
        self.create_timer(self.link_config.command_period, self._tick, clock=steady)
        self.create_timer(diag_period, self._publish_diagnostics, clock=steady)
        if not self.realtime_navdata:
            self.create_timer(1.0 / looprate, self._publish_pending, clock=steady)
        self._publish_state(iface.FlightState.UNKNOWN)  # latched: a subscriber learns there is no drone yet
        self.get_logger().info(
            f'ardrone_driver ready: drone {p["drone_ip"]} at={p["at_port"]} navdata={p["navdata_port"]} '
            f'({"demo" if p["navdata_demo"] else "full"} navdata)'
        )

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
        self._publish_state()

    @guarded
    def _on_land(self, _msg):
        self.get_logger().info('land')
        self.driver.request_land(time.monotonic())
        self._publish_state()

    @guarded
    def _on_reset(self, _msg):
        self.get_logger().info('reset: toggling emergency')
        self.driver.request_reset(time.monotonic())
        self._publish_state()

    def _refusal(self, service: str, refused: str | None) -> bool:
        return iface.log_service_outcome(self.get_logger(), service, refused, 'sent')

    @guarded
    def _srv_flattrim(self, _req, resp):
        self._refusal('flattrim', self.driver.request_flat_trim())
        return resp

    @guarded
    def _srv_flattrim_trigger(self, _req, resp):
        refused = self.driver.request_flat_trim()
        resp.success = self._refusal('flattrim', refused)
        resp.message = refused or 'flat trim sent'
        return resp

    @guarded
    def _srv_setledanimation(self, req, resp):
        resp.result = self._refusal(
            'setledanimation', self.driver.request_led_animation(req.type, req.freq, req.duration)
        )
        return resp

    @guarded
    def _srv_setflightanimation(self, req, resp):
        resp.result = self._refusal('setflightanimation', self.driver.request_flight_animation(req.type, req.duration))
        return resp

    @guarded
    def _srv_togglecam(self, _req, resp):
        self._refusal('togglecam', self.driver.request_camera_channel(None))
        return resp

    @guarded
    def _srv_setcamchannel(self, req, resp):
        resp.result = self._refusal('setcamchannel', self.driver.request_camera_channel(req.channel))
        return resp

    @guarded
    def _srv_setrecord(self, req, resp):
        date = time.strftime(RECORD_DATE_FORMAT, time.localtime())
        resp.result = self._refusal('setrecord', self.driver.request_record(bool(req.enable), date))
        return resp

    @guarded
    def _srv_calibrate_magnetometer(self, _req, resp):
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
        limits = {}
        for param in params:
            if param.name not in LIMITS:
                continue
            value = float(param.value)
            if param.name in iface.ARDRONE_UNIT_LIMITS:
                try:
                    value, note = iface.limit_in_si(param.name, value)
                except ValueError as exc:
                    return SetParametersResult(successful=False, reason=str(exc))
                if note:
                    self.get_logger().info(note)
            limits[param.name] = value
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
                self.driver.settings = replace(self.driver.settings, cmd_vel_timeout=float(param.value))
            elif param.name == 'cmd_vel_units':
                if param.value not in iface.CMD_VEL_UNITS:
                    return SetParametersResult(
                        successful=False, reason=f'cmd_vel_units must be one of {", ".join(iface.CMD_VEL_UNITS)}'
                    )
                self.driver.settings = replace(self.driver.settings, cmd_vel_units=param.value)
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
            if self.realtime_navdata:
                self._publish(sample)
            else:
                self.pending_sample = sample

    @guarded
    def _publish_pending(self):
        sample, self.pending_sample = self.pending_sample, None
        if sample is not None:
            self._publish(sample)

    def _publish_state(self, state=None):
        """``state`` (latched): the drone's flight state with the command receipt counters."""
        state = self.last_state if state is None else state
        if state is None:
            state = iface.FlightState.UNKNOWN
        self.state_pub.publish(
            state_message(
                state,
                self.driver.commands_received,
                self.driver.last_command,
                self.get_clock().now().to_msg(),
                self.base_frame,
            )
        )

    def _publish(self, sample):
        tel = sample.telemetry
        stamp = self.get_clock().now().to_msg()
        if tel.flight_state != self.last_state:
            self.last_state = tel.flight_state
            self._publish_state()
        self.navdata_pub.publish(navdata_message(sample.navdata, stamp, self.base_frame))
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
            bat.header.stamp, bat.header.frame_id = stamp, self.base_frame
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
        status = DiagnosticStatus(
            name=f'{self.get_fully_qualified_name()}: link',
            hardware_id=self.link_config.drone_ip,
            level=LEVELS[level],
            message=message,
        )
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
    sys.exit(run_node(ArdroneDriverNode, args=args, spec=SPEC))


if __name__ == '__main__':
    main()
