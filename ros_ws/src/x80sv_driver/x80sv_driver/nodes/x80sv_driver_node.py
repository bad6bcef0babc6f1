"""ROS 2 node for the Dr Robot X80SV (docs/architecture.md §3.1): messages ↔ :class:`X80Driver`.

Subscribes ``cmd_vel`` (Twist, or TwistStamped with ``stamped:=true``); publishes ``odom``,
``joint_states``, ``ir_0`` … ``ir_6``, ``sonar_0`` … ``sonar_2``, ``battery`` and ``/diagnostics``,
and, like the simulator (``robot_common.tf_publishing``), ``/tf`` (odom → base_link with each odom),
``/tf_static`` (base_link → every range sensor) and ``robot_description``; ``frame_prefix``
prefixes every frame id, ``publish_tf:=false`` leaves odom → base_link to a localisation node.
The UDP link is polled from a steady-clock timer (non-blocking socket); message stamps follow the
node clock (``use_sim_time``). Hardware constants (``robot.*``, ``sensors.*``) are read-only
parameters with the values of ``config/x80sv.yaml``.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import replace

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import BatteryState, JointState, Range

from robot_common.node_runtime import declare, run_node
from robot_common.robot_config import load_robot_config, robot_config_from_parameters, robot_parameters
from robot_common.robot_description import x80sv_static_transforms, x80sv_urdf
from robot_common.tf_publishing import FramePublisher

from ..driver import DriverSettings, X80Driver
from ..link import RobotLink
from ..odometry import yaw_to_quaternion

LEVELS = {'OK': DiagnosticStatus.OK, 'WARN': DiagnosticStatus.WARN, 'ERROR': DiagnosticStatus.ERROR}
UNKNOWN_COVARIANCE = 1e6


def topic_for(frame_id: str) -> str:
    return frame_id[:-len('_link')] if frame_id.endswith('_link') else frame_id


class X80svDriverNode(Node):
    def __init__(self):
        super().__init__('x80sv_driver')
        def fixed(name, default, description, **limits):
            """A parameter used at connect time only: read-only, so a change cannot silently not apply."""
            return declare(self, name, default, description, read_only=True, **limits)

        robot_ip = fixed('robot_ip', '192.168.0.201', 'IP address (or host name) of the robot WiFi module')
        robot_port = fixed('robot_port', 10001, 'UDP port of the PMS5005 channel', low=1, high=65535)
        timeout = declare(self, 'cmd_vel_timeout', 0.5, 'stop the wheels when cmd_vel is older than this [s]',
                          low=0.05, high=10.0)
        self.stamped = fixed('stamped', False, 'cmd_vel is geometry_msgs/TwistStamped')
        link_timeout = fixed('link_timeout', 2.0, 'no robot data for this long = link lost [s]', low=0.2, high=30.0)
        keepalive = fixed('keepalive_period', 0.1, 'heartbeat period [s]', low=0.01, high=2.0)
        backoff0 = fixed('reconnect_backoff_initial', 0.5, 'first reconnection delay [s]', low=0.05, high=30.0)
        backoff1 = fixed('reconnect_backoff_max', 5.0, 'longest reconnection delay [s]', low=0.05, high=120.0)
        command_period = fixed('command_period', 0.1, 'repeat the active velocity command this often [s]',
                               low=0.01, high=1.0)
        poll_rate = fixed('poll_rate', 100.0, 'socket polling rate [Hz]', low=5.0, high=1000.0)
        diag_period = fixed('diagnostics_period', 1.0, 'diagnostics publishing period [s]', low=0.1, high=60.0)
        pid = fixed('velocity_pid', [15, 0, 0], 'wheel velocity PID Kp, Kd, Ki_x100 sent at connect')
        send_setup = fixed('send_setup', True,
                           'send sensor usage, control mode, PID and resume for the wheel channels at connect')
        set_positive = fixed('encoder_direction_set_is_positive', True,
                             'encoder direction bit set means positive speed (Dr Robot reading)')
        motor_scale = fixed('motor_voltage_scale', 24.0, 'V at A/D 4095 of the motor supply (Jaguar 34.498)',
                            low=1.0, high=100.0)
        ir_full_scale = fixed('ir_adc_full_scale', 4096.0,
                              'A/D full scale in the Sharp IR formula (Dr Robot Java demo: 4028)',
                              low=3000.0, high=5000.0)
        if len(pid) != 3 or any(not 0 <= int(g) <= 65535 for g in pid):
            raise ValueError(f'velocity_pid must be three gains in 0…65535, got {list(pid)}')

        # hardware constants: read-only, defaults from x80sv.yaml, overridable by a params file
        flat = {name: declare(self, name, value, 'hardware constant (config/x80sv.yaml)', read_only=True)
                for name, value in robot_parameters(load_robot_config()).items()}
        # (a params file listing other sensor frames than x80sv.yaml fails here with a clear error)
        self.config = robot_config_from_parameters(flat)
        # odom -> base_link on /tf, sensor frames on /tf_static, the URDF: the simulator's, from the same data
        self.frames = FramePublisher(self, x80sv_static_transforms(self.config), x80sv_urdf(self.config))

        settings = DriverSettings(cmd_vel_timeout=timeout, command_period=command_period,
                                  velocity_pid=tuple(int(g) for g in pid), send_setup=send_setup,
                                  set_bit_is_positive=set_positive, motor_voltage_scale=motor_scale,
                                  ir_full_scale=ir_full_scale)
        link = RobotLink(robot_ip, robot_port, link_timeout=link_timeout, keepalive_period=keepalive,
                         backoff_initial=backoff0, backoff_max=backoff1)
        self.driver = X80Driver(self.config, link, settings)

        self.odom_pub = self.create_publisher(Odometry, 'odom', 10)
        self.joint_pub = self.create_publisher(JointState, 'joint_states', 10)
        self.battery_pub = self.create_publisher(BatteryState, 'battery', 10)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.range_pubs = {s.frame_id: self.create_publisher(Range, topic_for(s.frame_id), 10)
                           for s in self.config.sensors}
        if self.stamped:
            self.create_subscription(TwistStamped, 'cmd_vel', lambda m: self._on_twist(m.twist), 10)  # type: ignore[attr-defined]
        else:
            self.create_subscription(Twist, 'cmd_vel', self._on_twist, 10)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(1.0 / poll_rate, self._poll, clock=steady)
        self.create_timer(diag_period, self._publish_diagnostics, clock=steady)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        link.open(time.monotonic())
        self.get_logger().info(
            f'x80sv_driver ready: robot {link.robot_ip}:{link.robot_port}, cmd_vel '
            f'{"TwistStamped" if self.stamped else "Twist"}, timeout {timeout} s')

    # ------------------------------------------------------------------ callbacks
    def _on_set_parameters(self, params):
        # ranges and read-only flags are enforced by the descriptors; cmd_vel_timeout applies live
        for param in params:
            if param.name == 'cmd_vel_timeout':
                self.driver.settings = replace(self.driver.settings, cmd_vel_timeout=float(param.value))
        return SetParametersResult(successful=True)

    def _on_twist(self, twist):
        if not self.driver.handle_twist(twist.linear.x, twist.angular.z, time.monotonic()):
            self.get_logger().warn('refused a non-finite cmd_vel', throttle_duration_sec=5.0)

    def _poll(self):
        update = self.driver.update(time.monotonic())
        for event in update.events:
            if event == 'down':
                self.get_logger().error(f'link to {self.driver.link.robot_ip} lost: no data for '
                                        f'{self.driver.link.link_timeout} s; reconnecting')
            else:
                self.get_logger().info('link to the robot is up')
        stamp = self.get_clock().now().to_msg()
        if update.odometry is not None:
            self._publish_odometry(update.odometry, stamp)
        for reading in update.ranges:
            self._publish_range(reading, stamp)
        if update.power is not None:
            self._publish_battery(update.power, stamp)

    def _publish_odometry(self, state, stamp):
        msg = Odometry()
        msg.header.stamp = stamp
        msg.header.frame_id = self.frames.odom_frame
        msg.child_frame_id = self.frames.base_frame
        msg.pose.pose.position.x = state.x
        msg.pose.pose.position.y = state.y
        q = yaw_to_quaternion(state.yaw)
        msg.pose.pose.orientation.x, msg.pose.pose.orientation.y = q[0], q[1]
        msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = q[2], q[3]
        msg.pose.covariance = _diagonal((1e-3, 1e-3, UNKNOWN_COVARIANCE, UNKNOWN_COVARIANCE, UNKNOWN_COVARIANCE, 1e-2))
        msg.twist.twist.linear.x = state.v
        msg.twist.twist.angular.z = state.omega
        msg.twist.covariance = _diagonal((1e-3, UNKNOWN_COVARIANCE, UNKNOWN_COVARIANCE, UNKNOWN_COVARIANCE,
                                          UNKNOWN_COVARIANCE, 1e-2))
        self.odom_pub.publish(msg)
        self.frames.publish_odometry(msg)
        joints = JointState()
        joints.header.stamp = stamp
        joints.name = ['left_wheel_joint', 'right_wheel_joint']
        joints.position = [float(a) for a in state.wheel_angles]
        joints.velocity = [float(s) for s in state.wheel_speeds]
        self.joint_pub.publish(joints)

    def _publish_range(self, reading, stamp):
        pub = self.range_pubs.get(reading.frame_id)
        if pub is None:
            return
        msg = Range()
        msg.header.stamp = stamp
        msg.header.frame_id = self.frames.frame(reading.frame_id)
        msg.radiation_type = Range.INFRARED if reading.radiation_type == 'infrared' else Range.ULTRASOUND
        msg.field_of_view = float(reading.field_of_view)
        msg.min_range = float(reading.min_range)
        msg.max_range = float(reading.max_range)
        msg.range = float(reading.range)
        pub.publish(msg)

    def _publish_battery(self, power, stamp):
        msg = BatteryState()
        msg.header.stamp = stamp
        msg.voltage = float(power.motor_voltage)
        msg.current = -float(sum(power.motor_currents))     # discharging (REP 145 sign)
        msg.temperature = float(power.ambient_temperature)
        msg.charge = msg.capacity = msg.design_capacity = math.nan
        msg.percentage = math.nan
        msg.power_supply_status = BatteryState.POWER_SUPPLY_STATUS_DISCHARGING
        msg.power_supply_health = BatteryState.POWER_SUPPLY_HEALTH_UNKNOWN
        msg.power_supply_technology = BatteryState.POWER_SUPPLY_TECHNOLOGY_UNKNOWN
        msg.present = True
        msg.location = 'motor supply'
        self.battery_pub.publish(msg)

    def _publish_diagnostics(self):
        level, message, values = self.driver.diagnostics(time.monotonic())
        status = DiagnosticStatus(level=LEVELS[level], name='x80sv_driver: link', message=message,
                                  hardware_id=f'x80sv@{self.driver.link.robot_ip}:{self.driver.link.robot_port}')
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        msg = DiagnosticArray()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.status = [status]
        self.diag_pub.publish(msg)

    def on_shutdown(self):
        """Zero velocity, suspend the wheels, stop the streams (spec §8 step 6)."""
        self.driver.shutdown()


def _diagonal(values):
    cov = [0.0] * 36
    for i, v in enumerate(values):
        cov[i * 7] = v
    return cov


def main(args=None):
    sys.exit(run_node(X80svDriverNode, args))


if __name__ == '__main__':
    main()
