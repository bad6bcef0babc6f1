"""ROS 2 node for the Dr Robot X80SV (docs/architecture.md §3.1): messages ↔ :class:`X80Driver`.

Its topics, frames, QoS and the parameters it shares with the simulator come from the pair's one
table, :mod:`robot_common.x80sv_interface` (``unicycle_sim_node`` is built from the same table):
subscribes ``cmd_vel`` (Twist, or TwistStamped with ``stamped:=true``; best effort, so reliable and
best-effort teleops both drive it); publishes ``odom``, ``joint_states``, ``ir_0`` … ``ir_6``,
``sonar_0`` … ``sonar_2``, ``battery``, ``/diagnostics``, ``/tf`` (odom → base_link with each
odom), ``/tf_static`` (base_link → every range sensor) and ``robot_description``; ``frame_prefix``
prefixes every frame id, ``publish_tf:=false`` leaves odom → base_link to a localisation node.
The UDP link is polled from a steady-clock timer (non-blocking socket); message stamps follow the
node clock (``use_sim_time``). Hardware constants (``robot.*``, ``sensors.*``) are read-only
parameters with the values of ``config/x80sv.yaml``. ``--help`` lists every parameter and topic.
"""

from __future__ import annotations

import sys
import time
from dataclasses import replace

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import BatteryState, JointState, Range

from robot_common import x80sv_interface as x80sv
from robot_common.node_runtime import run_node
from robot_common.parameters import load_node_spec
from robot_common.robot_description import x80sv_static_transforms, x80sv_urdf
from robot_common.tf_publishing import FramePublisher

from ..driver import DriverSettings, X80Driver
from ..link import RobotLink

LEVELS = {'OK': DiagnosticStatus.OK, 'WARN': DiagnosticStatus.WARN, 'ERROR': DiagnosticStatus.ERROR}

# node_specs/x80sv_driver_node.yaml, then the pair's table (robot_common node_specs/x80sv_pair.yaml)
SPEC = x80sv.node_spec(load_node_spec('x80sv_driver', 'x80sv_driver_node'))


class X80svDriverNode(Node):
    def __init__(self):
        super().__init__('x80sv_driver')
        values = SPEC.declare(self, on_change=self._on_set_parameters)
        pid = values['velocity_pid']
        if len(pid) != 3:
            raise ValueError(f'velocity_pid must be three gains (Kp, Kd, Ki_x100), got {list(pid)}')
        self.stamped = values['stamped']
        # hardware constants: read-only, defaults from x80sv.yaml, overridable by a params file
        # (a params file listing other sensor frames than x80sv.yaml fails here with a clear error)
        self.config = x80sv.robot_config_of(values)
        # odom -> base_link on /tf, sensor frames on /tf_static, the URDF: the simulator's, from the same data
        self.frames = FramePublisher(self, x80sv_static_transforms(self.config), x80sv_urdf(self.config))

        settings = DriverSettings(
            cmd_vel_timeout=values['cmd_vel_timeout'],
            command_period=values['command_period'],
            velocity_pid=tuple(int(g) for g in pid),
            send_setup=values['send_setup'],
            set_bit_is_positive=values['encoder_direction_set_is_positive'],
            motor_voltage_scale=values['motor_voltage_scale'],
            ir_full_scale=values['ir_adc_full_scale'],
        )
        link = RobotLink(
            values['robot_ip'],
            values['robot_port'],
            link_timeout=values['link_timeout'],
            keepalive_period=values['keepalive_period'],
            backoff_initial=values['reconnect_backoff_initial'],
            backoff_max=values['reconnect_backoff_max'],
        )
        self.driver = X80Driver(self.config, link, settings)

        self.odom_pub = self.create_publisher(Odometry, 'odom', x80sv.topic_qos('odom'))
        self.joint_pub = self.create_publisher(JointState, 'joint_states', x80sv.topic_qos('joint_states'))
        self.battery_pub = self.create_publisher(BatteryState, 'battery', x80sv.topic_qos('battery'))
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', x80sv.topic_qos('/diagnostics'))
        self.range_pubs = {}
        for sensor in self.config.sensors:
            topic = x80sv.range_topic(sensor.frame_id)
            self.range_pubs[sensor.frame_id] = (sensor, self.create_publisher(Range, topic, x80sv.topic_qos(topic)))
        self.create_subscription(
            TwistStamped if self.stamped else Twist, 'cmd_vel', self._on_cmd_vel, x80sv.topic_qos('cmd_vel')
        )
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(1.0 / values['poll_rate'], self._poll, clock=steady)
        self.create_timer(values['diagnostics_period'], self._publish_diagnostics, clock=steady)
        link.open(time.monotonic())
        self.get_logger().info(
            f'x80sv_driver ready: robot {link.robot_ip}:{link.robot_port}, cmd_vel '
            f'{"TwistStamped" if self.stamped else "Twist"}, timeout {settings.cmd_vel_timeout} s'
        )

    # ------------------------------------------------------------------ callbacks
    def _on_set_parameters(self, params):
        """Ranges and read-only flags are checked by SPEC first; cmd_vel_timeout applies live."""
        for param in params:
            if param.name == 'cmd_vel_timeout':
                self.driver.settings = replace(self.driver.settings, cmd_vel_timeout=float(param.value))
        return None

    def _on_cmd_vel(self, msg):
        twist = msg.twist if self.stamped else msg
        if not self.driver.handle_twist(twist.linear.x, twist.angular.z, time.monotonic()):
            self.get_logger().warn('refused a non-finite cmd_vel', throttle_duration_sec=5.0)

    def _poll(self):
        update = self.driver.update(time.monotonic())
        for event in update.events:
            if event == 'down':
                self.get_logger().error(
                    f'link to {self.driver.link.robot_ip} lost: no data for '
                    f'{self.driver.link.link_timeout} s; reconnecting'
                )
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
        msg = x80sv.odometry_message(
            stamp, self.frames.odom_frame, self.frames.base_frame, state.x, state.y, state.yaw, state.v, state.omega
        )
        self.odom_pub.publish(msg)
        self.frames.publish_odometry(msg)
        self.joint_pub.publish(x80sv.joint_state_message(stamp, state.wheel_angles, state.wheel_speeds))

    def _publish_range(self, reading, stamp):
        entry = self.range_pubs.get(reading.frame_id)
        if entry is None:
            return
        sensor, pub = entry
        # variance 0: the real sensor's noise is not known (the description's noise_std is the simulator's model)
        pub.publish(x80sv.range_message(stamp, self.frames.frame(sensor.frame_id), sensor, reading.range))

    def _publish_battery(self, power, stamp):
        self.battery_pub.publish(
            x80sv.battery_message(
                stamp,
                power.motor_voltage,
                -float(sum(power.motor_currents)),  # discharging (REP 145 sign)
                temperature=power.ambient_temperature,
            )
        )

    def _publish_diagnostics(self):
        level, message, values = self.driver.diagnostics(time.monotonic())
        link = self.driver.link
        self.diag_pub.publish(
            x80sv.diagnostics_message(
                self.get_clock().now().to_msg(),
                LEVELS[level],
                f'{self.get_fully_qualified_name()}: link',
                message,
                f'x80sv@{link.robot_ip}:{link.robot_port}',
                values,
            )
        )

    def on_shutdown(self):
        """Zero velocity, suspend the wheels, stop the streams (spec §8 step 6)."""
        self.driver.shutdown()


def main(args=None):
    sys.exit(run_node(X80svDriverNode, args, spec=SPEC))


if __name__ == '__main__':
    main()
