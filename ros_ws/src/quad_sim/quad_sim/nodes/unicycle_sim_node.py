"""unicycle_sim_node: the simulated X80SV, a drop-in replacement for x80sv_driver (docs/architecture.md §3).

Subscribes ``cmd_vel`` (geometry_msgs/Twist, or TwistStamped with ``stamped:=true``; no command
for ``cmd_vel_timeout`` s → stop). Publishes

* ``odom`` (nav_msgs/Odometry, ``odom`` → ``base_link``) at ``odom_rate``, from the integrated
  pose. The odom frame coincides with the world file's frame: the robot starts at ``start``.
* ``/tf`` (``odom`` → ``base_link`` with each odom, unless ``publish_tf`` is false), ``/tf_static``
  (``base_link`` → every range sensor frame) and ``robot_description`` (URDF), all from the
  robot parameters (``robot_common.tf_publishing``); ``frame_prefix`` prefixes every frame id.
* ``ir_0`` … ``ir_6``, ``sonar_0`` … ``sonar_2`` (sensor_msgs/Range, frame ids from the robot
  parameters, REP 117 ±inf) at ``sensor_rate``; ``variance`` = noise_std² of the sensor.
* ``joint_states`` (``left_wheel_joint``, ``right_wheel_joint``: wheel angle [rad], speed [rad/s])
  at ``odom_rate``.
* ``collision`` (std_msgs/Bool): True while the footprint touches a wall or obstacle; published
  at once on every change (the event) and at ``sensor_rate`` (the flag).
* ``battery`` (sensor_msgs/BatteryState) at 1 Hz: the X80SV's 12 V, 3700 mAh pack discharging
  linearly over its 3 h nominal operation time (dissertation §4.2.2), i.e. at 1.23 A.
* ``/diagnostics`` at 1 Hz: collisions, watchdog trips, dropped commands.

Every output is ``sensor_delay`` late; commands take effect ``actuator_delay`` late (both can be
changed at run time with ``ros2 param set``; the history of 10 s is kept). The
simulation owns time (``robot_common.node_runtime.SimClock``): it runs at ``real_time_factor`` and
publishes ``/clock`` when that is not 1 or when ``use_sim_time`` is set. Robot geometry comes
from the read-only ``robot.*`` / ``sensors.*`` parameters (x80sv.yaml values as defaults).
"""

from __future__ import annotations

import math
import sys

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import BatteryState, JointState, Range
from std_msgs.msg import Bool

from quad_sim.ground_sim import GroundRobotSim
from robot_common.node_runtime import SimClock, declare, run_node, to_time_msg
from robot_common.robot_config import load_robot_config, robot_config_from_parameters, robot_parameters
from robot_common.robot_description import x80sv_static_transforms, x80sv_urdf
from robot_common.tf_publishing import FramePublisher
from quad_sim.world import World, world_file

BATTERY_VOLTAGE = 12.0        # V, X80SV pack (dissertation §4.2.2)
BATTERY_CAPACITY = 3.7        # Ah
BATTERY_ENDURANCE = 3 * 3600  # s of nominal operation per charge

RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
# best effort matches both reliable and best-effort cmd_vel publishers
COMMANDS = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)


class UnicycleSimNode(Node):
    def __init__(self):
        super().__init__('unicycle_sim')
        defaults = robot_parameters(load_robot_config())
        robot = {name: declare(self, name, value, f'robot hardware constant {name} (x80sv.yaml)', read_only=True)
                 for name, value in defaults.items()}
        self.config = robot_config_from_parameters(robot)

        world_name = declare(self, 'world', '', 'world file path or shipped world name; empty = no obstacles')
        start = declare(self, 'start', [0.0, 0.0, 0.0], 'initial pose [x, y, yaw] in the world/odom frame')
        actuator_delay = declare(self, 'actuator_delay', 0.0, 'command transport delay [s]', low=0.0, high=10.0)
        sensor_delay = declare(self, 'sensor_delay', 0.0, 'measurement transport delay [s]', low=0.0, high=10.0)
        noise_std = declare(self, 'noise_std', 0.0, 'relative wheel ground-speed noise (slip variation), std',
                            low=0.0, high=1.0)
        slip = declare(self, 'slip', 0.0, 'constant fraction of wheel speed lost at the ground', low=0.0, high=0.9)
        sensor_noise = declare(self, 'sensor_noise', True, "add each range sensor's configured noise")
        seed = declare(self, 'seed', 0, 'seed of all noise (runs are deterministic per seed)', low=0)
        rtf = declare(self, 'real_time_factor', 1.0, 'simulated seconds per wall second', low=0.01, high=100.0)
        step = declare(self, 'step', 0.001, 'integration step [s]', low=1e-5, high=0.01)
        tick = declare(self, 'sim_tick', 0.01, 'simulated time advanced per timer callback [s]', low=0.001, high=0.1)
        self.sensor_period = 1.0 / declare(self, 'sensor_rate', 10.0, 'range sensor rate [Hz]', low=0.1, high=1000.0)
        self.odom_period = 1.0 / declare(self, 'odom_rate', 50.0, 'odom / joint_states rate [Hz]', low=0.1, high=1000.0)
        self.stamped = declare(self, 'stamped', False, 'cmd_vel is geometry_msgs/TwistStamped')
        self.timeout = declare(self, 'cmd_vel_timeout', 0.5, 'stop when no cmd_vel for this long [s]; 0 = never',
                               low=0.0, high=60.0)
        # frames and description from the robot parameters (robot_common.robot_description)
        self.frames = FramePublisher(self, x80sv_static_transforms(self.config), x80sv_urdf(self.config))

        world = World.load(world_file(world_name)) if world_name else World()
        if len(start) != 3:
            raise ValueError(f'start must be [x, y, yaw], got {list(start)}')
        self.clock = SimClock(self, tick=tick, real_time_factor=rtf, on_tick=self._on_tick)
        self.time_offset = self.clock.time  # sim time 0 ↔ this absolute stamp
        self.sim = GroundRobotSim(world, self.config, start=tuple(start), actuator_delay=actuator_delay,
                                  sensor_delay=sensor_delay, noise_std=noise_std, seed=seed, step=step,
                                  slip=slip, sensor_noise=sensor_noise)
        if self.sim.collided:
            self.get_logger().warn(f'start pose {list(start)} touches an obstacle')
        self.tick = tick

        self.odom_pub = self.create_publisher(Odometry, 'odom', RELIABLE)
        self.joint_pub = self.create_publisher(JointState, 'joint_states', RELIABLE)
        self.collision_pub = self.create_publisher(Bool, 'collision', RELIABLE)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', RELIABLE)
        self.battery_pub = self.create_publisher(BatteryState, 'battery', RELIABLE)
        self.range_pubs = []
        for index, spec in enumerate(self.config.ir_sensors):
            self.range_pubs.append((spec, Range.INFRARED, self.create_publisher(Range, f'ir_{index}', RELIABLE)))
        for index, spec in enumerate(self.config.sonar_sensors):
            self.range_pubs.append((spec, Range.ULTRASOUND, self.create_publisher(Range, f'sonar_{index}', RELIABLE)))
        self.create_subscription(TwistStamped if self.stamped else Twist, 'cmd_vel', self._on_cmd_vel, COMMANDS)

        self.add_on_set_parameters_callback(self._on_parameters)
        self.last_command_time = -math.inf
        self.moving_command = False
        self.watchdog_trips = 0
        self.dropped_commands = 0
        self.next_odom = 0.0
        self.next_sensor = 0.0
        self.next_diagnostics = 0.0
        self.last_collided = None
        self.get_logger().info(
            f'unicycle_sim ready: world={world_name or "(none)"} ({len(world.obstacles)} obstacles), '
            f'start={list(start)}, {len(self.range_pubs)} range sensors, real_time_factor={rtf}, '
            f'actuator_delay={actuator_delay} s, sensor_delay={sensor_delay} s, '
            f'/clock {"published" if self.clock.publish_clock else "not published"}')

    def _on_parameters(self, parameters):
        """``actuator_delay`` and ``sensor_delay`` may change while running (delay experiments)."""
        changes = {p.name: p.value for p in parameters if p.name in ('actuator_delay', 'sensor_delay')}
        if changes:
            self.sim.set_delays(actuator=changes.get('actuator_delay'), sensor=changes.get('sensor_delay'))
            self.get_logger().info(f'delays now: actuator {self.sim.actuator_delay} s, '
                                   f'sensor {self.sim.sensor_delay} s')
        return SetParametersResult(successful=True)

    # ------------------------------------------------------------------ input
    def _on_cmd_vel(self, msg):
        twist = msg.twist if self.stamped else msg
        v, omega = twist.linear.x, twist.angular.z
        if not (math.isfinite(v) and math.isfinite(omega)):
            self.dropped_commands += 1
            self.get_logger().warn(f'dropped non-finite cmd_vel ({self.dropped_commands} so far)',
                                   throttle_duration_sec=5.0)
            return
        self.sim.set_command(v, omega)
        self.last_command_time = self.sim.time
        self.moving_command = v != 0.0 or omega != 0.0

    # ------------------------------------------------------------------ simulation tick
    def _on_tick(self, _clock_time: float):
        sim = self.sim
        if (self.timeout > 0.0 and self.moving_command
                and sim.time - self.last_command_time > self.timeout):
            sim.set_command(0.0, 0.0)
            self.moving_command = False
            self.watchdog_trips += 1
            self.get_logger().warn(f'no cmd_vel for {self.timeout} s: stopping (trip {self.watchdog_trips})')
        sim.advance(self.tick)
        now = sim.time
        if now >= self.next_odom - 1e-9:
            self.next_odom = max(self.next_odom + self.odom_period, now)
            self._publish_odometry()
        if sim.collided != self.last_collided:
            self.last_collided = sim.collided
            self.collision_pub.publish(Bool(data=sim.collided))
            if sim.collided:
                self.get_logger().warn(f'collision at {tuple(round(v, 3) for v in sim.pose)} '
                                       f'(#{sim.collision_count})')
        if now >= self.next_sensor - 1e-9:
            self.next_sensor = max(self.next_sensor + self.sensor_period, now)
            self._publish_ranges()
            self.collision_pub.publish(Bool(data=sim.collided))
        if now >= self.next_diagnostics - 1e-9:
            self.next_diagnostics = now + 1.0
            self._publish_diagnostics()
            self._publish_battery()

    def _stamp(self, sim_time: float):
        return to_time_msg(self.time_offset + sim_time)

    def _publish_odometry(self):
        seen = self.sim.sensed_state()
        stamp = self._stamp(seen.time)
        odom = Odometry()
        odom.header.stamp = stamp
        odom.header.frame_id = self.frames.odom_frame
        odom.child_frame_id = self.frames.base_frame
        x, y, yaw = seen.pose
        odom.pose.pose.position.x = x
        odom.pose.pose.position.y = y
        odom.pose.pose.orientation.z = math.sin(yaw / 2.0)
        odom.pose.pose.orientation.w = math.cos(yaw / 2.0)
        odom.twist.twist.linear.x, odom.twist.twist.angular.z = seen.velocity
        self.odom_pub.publish(odom)
        self.frames.publish_odometry(odom)
        joints = JointState()
        joints.header.stamp = stamp
        joints.name = ['left_wheel_joint', 'right_wheel_joint']
        joints.position = list(seen.wheel_angles)
        joints.velocity = list(seen.wheel_speeds)
        self.joint_pub.publish(joints)

    def _publish_ranges(self):
        readings = self.sim.range_readings()
        stamp = self._stamp(self.sim.time - self.sim.sensor_delay)
        noisy = self.sim.sensor_noise
        for spec, radiation, publisher in self.range_pubs:
            msg = Range()
            msg.header.stamp = stamp
            msg.header.frame_id = self.frames.frame(spec.frame_id)
            msg.radiation_type = radiation
            msg.field_of_view = spec.field_of_view
            msg.min_range = spec.min_range
            msg.max_range = spec.max_range
            msg.range = readings[spec.frame_id]
            msg.variance = spec.noise_std ** 2 if noisy else 0.0
            publisher.publish(msg)

    def _publish_diagnostics(self):
        status = DiagnosticStatus(
            level=DiagnosticStatus.WARN if self.sim.collided else DiagnosticStatus.OK,
            name=f'{self.get_name()}: simulated X80SV', hardware_id='unicycle_sim',
            message='in collision' if self.sim.collided else 'running')
        status.values = [KeyValue(key=k, value=str(v)) for k, v in (
            ('sim_time', f'{self.sim.time:.3f}'), ('collisions', self.sim.collision_count),
            ('watchdog_trips', self.watchdog_trips), ('dropped_commands', self.dropped_commands))]
        array = DiagnosticArray(status=[status])
        array.header.stamp = self._stamp(self.sim.time)
        self.diag_pub.publish(array)

    def _publish_battery(self):
        msg = BatteryState()
        msg.header.stamp = self._stamp(self.sim.time)
        fraction = max(0.0, 1.0 - self.sim.time / BATTERY_ENDURANCE)
        msg.voltage = BATTERY_VOLTAGE
        msg.current = -BATTERY_CAPACITY * 3600 / BATTERY_ENDURANCE if fraction > 0 else 0.0  # REP 145 sign
        msg.temperature = math.nan
        msg.design_capacity = msg.capacity = BATTERY_CAPACITY
        msg.charge = BATTERY_CAPACITY * fraction
        msg.percentage = fraction
        msg.power_supply_status = BatteryState.POWER_SUPPLY_STATUS_DISCHARGING
        msg.power_supply_health = BatteryState.POWER_SUPPLY_HEALTH_GOOD
        msg.power_supply_technology = BatteryState.POWER_SUPPLY_TECHNOLOGY_UNKNOWN
        msg.present = True
        msg.location = 'simulated'
        self.battery_pub.publish(msg)

    def on_shutdown(self):
        self.sim.set_command(0.0, 0.0)
        self.get_logger().info(f'unicycle_sim stopped at t={self.sim.time:.3f} s, pose {self.sim.pose}, '
                               f'{self.sim.collision_count} collision(s)')


def main(args=None):
    sys.exit(run_node(UnicycleSimNode, args=args))


if __name__ == '__main__':
    main()
