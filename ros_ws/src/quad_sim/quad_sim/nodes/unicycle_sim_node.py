"""unicycle_sim_node: the simulated X80SV, a drop-in replacement for x80sv_driver (docs/architecture.md §3).

Topics, frames, QoS and the parameters it shares with the driver come from the pair's one table,
:mod:`robot_common.x80sv_interface` (so the QoS, frame ids, odometry covariance and ``Range``
fields are the driver's). Subscribes ``cmd_vel`` (geometry_msgs/Twist, or TwistStamped with
``stamped:=true``; best effort, so reliable and best-effort teleops both drive it; no command for
``cmd_vel_timeout`` s → stop). Publishes

* ``odom`` (nav_msgs/Odometry, ``odom`` → ``base_link``, the driver's covariances) at
  ``odom_rate``, from the integrated pose. The odom frame coincides with the world file's frame:
  the robot starts at ``start``.
* ``/tf`` (``odom`` → ``base_link`` with each odom, unless ``publish_tf`` is false), ``/tf_static``
  (``base_link`` → every range sensor frame) and ``robot_description`` (URDF), all from the
  robot parameters (``robot_common.tf_publishing``); ``frame_prefix`` prefixes every frame id.
* ``world_markers`` (visualization_msgs/MarkerArray, transient local, frame ``odom``): the world's
  bounds and obstacles, once, so rviz and Foxglove draw the map.
* ``ir_0`` … ``ir_6``, ``sonar_0`` … ``sonar_2`` (sensor_msgs/Range, frame ids from the robot
  parameters, REP 117 ±inf) at ``sensor_rate``; ``variance`` = noise_std² of the sensor.
* ``joint_states`` (``left_wheel_joint``, ``right_wheel_joint``: wheel angle [rad], speed [rad/s])
  at ``odom_rate``.
* ``collision`` (std_msgs/Bool): True while the footprint touches a wall or obstacle; published
  at once on every change (the event) and at ``sensor_rate`` (the flag).
* ``battery`` (sensor_msgs/BatteryState) at 1 Hz: the X80SV's 12 V, 3700 mAh pack discharging
  linearly over its 3 h nominal operation time (dissertation §4.2.2), i.e. at 1.23 A.
* ``/diagnostics`` every ``diagnostics_period``: collisions, watchdog trips, dropped commands.

Every output is ``sensor_delay`` late; commands take effect ``actuator_delay`` late (both can be
changed at run time with ``ros2 param set``; the history of 10 s is kept). The
simulation owns time (``robot_common.node_runtime.SimClock``): it runs at ``real_time_factor`` and
publishes ``/clock`` when that is not 1 or when ``use_sim_time`` is set. Robot geometry comes
from the read-only ``robot.*`` / ``sensors.*`` parameters (x80sv.yaml values as defaults).
"""

from __future__ import annotations

import math
import sys

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import BatteryState, JointState, Range
from std_msgs.msg import Bool
from visualization_msgs.msg import MarkerArray

from quad_sim.ground_sim import GroundRobotSim
from quad_sim.world import World, world_file
from robot_common import x80sv_interface as x80sv
from robot_common.counters import EventCounters
from robot_common.node_runtime import SimClock, run_node, to_time_msg
from robot_common.parameters import load_node_spec
from robot_common.robot_description import x80sv_static_transforms, x80sv_urdf
from robot_common.tf_publishing import FramePublisher

BATTERY_VOLTAGE = 12.0  # V, X80SV pack (dissertation §4.2.2)
BATTERY_CAPACITY = 3.7  # Ah
BATTERY_ENDURANCE = 3 * 3600  # s of nominal operation per charge
BATTERY_PERIOD = 1.0  # s between battery messages
#: Parameters that are GroundRobotSim keywords of the same name and meaning, passed on as they are.
SIM_PARAMETERS = ('actuator_delay', 'sensor_delay', 'noise_std', 'seed', 'step', 'slip', 'sensor_noise')

# node_specs/unicycle_sim_node.yaml, then the pair's table (robot_common node_specs/x80sv_pair.yaml)
SPEC = x80sv.node_spec(load_node_spec('quad_sim', 'unicycle_sim_node'))


def _qos(name: str):
    """The QoS profile of endpoint ``name``: the pair's table or the simulator's own (SPEC)."""
    return x80sv.topic_qos(name, SPEC.topics)


class SimCounts(EventCounters):
    """What unicycle_sim_node counts, by its /diagnostics names."""

    NAMES = 'watchdog_trips dropped_commands'


class UnicycleSimNode(Node):
    def __init__(self):
        super().__init__('unicycle_sim')
        values = SPEC.declare(self, on_change=self._on_parameters)
        self.config = x80sv.robot_config_of(values)
        world_name, start, tick = values['world'], values['start'], values['sim_tick']
        rtf = values['real_time_factor']
        self.sensor_period = 1.0 / values['sensor_rate']
        self.odom_period = 1.0 / values['odom_rate']
        self.diagnostics_period = values['diagnostics_period']
        self.stamped = values['stamped']
        self.timeout = values['cmd_vel_timeout']
        # frames and description from the robot parameters (robot_common.robot_description)
        self.frames = FramePublisher(self, x80sv_static_transforms(self.config), x80sv_urdf(self.config))

        world = World.load(world_file(world_name)) if world_name else World()
        if len(start) != 3:
            raise ValueError(f'start must be [x, y, yaw], got {list(start)}')
        self.clock = SimClock(self, tick=tick, real_time_factor=rtf, on_tick=self._on_tick)
        self.time_offset = self.clock.time  # sim time 0 ↔ this absolute stamp
        self.sim = GroundRobotSim(
            world,
            self.config,
            start=tuple(start),
            **{name: values[name] for name in SIM_PARAMETERS},
        )
        if self.sim.collided:
            self.get_logger().warn(f'start pose {list(start)} touches an obstacle')
        self.tick = tick

        self.odom_pub = self.create_publisher(Odometry, 'odom', _qos('odom'))
        self.joint_pub = self.create_publisher(JointState, 'joint_states', _qos('joint_states'))
        self.collision_pub = self.create_publisher(Bool, 'collision', _qos('collision'))
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', _qos('/diagnostics'))
        self.battery_pub = self.create_publisher(BatteryState, 'battery', _qos('battery'))
        self.markers_pub = self.create_publisher(MarkerArray, 'world_markers', _qos('world_markers'))
        self.range_pubs = []
        for sensor in self.config.sensors:
            topic = x80sv.range_topic(sensor.frame_id)
            self.range_pubs.append((sensor, self.create_publisher(Range, topic, _qos(topic))))
        self.create_subscription(TwistStamped if self.stamped else Twist, 'cmd_vel', self._on_cmd_vel, _qos('cmd_vel'))
        self.markers_pub.publish(x80sv.world_markers(self.frames.odom_frame, world.bounds, world.obstacles))

        self.last_command_time = -math.inf
        self.moving_command = False
        self.counts = SimCounts()
        self.next_odom = 0.0
        self.next_sensor = 0.0
        self.next_diagnostics = 0.0
        self.next_battery = 0.0
        self.last_collided = None
        self.get_logger().info(
            f'unicycle_sim ready: world={world_name or "(none)"} ({len(world.obstacles)} obstacles), '
            f'start={list(start)}, {len(self.range_pubs)} range sensors, real_time_factor={rtf}, '
            f'actuator_delay={self.sim.actuator_delay} s, sensor_delay={self.sim.sensor_delay} s, '
            f'/clock {"published" if self.clock.publish_clock else "not published"}'
        )

    def _on_parameters(self, parameters):
        """``actuator_delay``, ``sensor_delay`` (delay experiments) and ``cmd_vel_timeout`` apply at
        run time; SPEC has checked ranges and read-only flags first."""
        changes = {p.name: p.value for p in parameters if p.name in ('actuator_delay', 'sensor_delay')}
        if changes:
            self.sim.set_delays(actuator=changes.get('actuator_delay'), sensor=changes.get('sensor_delay'))
            self.get_logger().info(
                f'delays now: actuator {self.sim.actuator_delay} s, sensor {self.sim.sensor_delay} s'
            )
        for param in parameters:
            if param.name == 'cmd_vel_timeout':
                self.timeout = float(param.value)
        return None

    # ------------------------------------------------------------------ input
    def _on_cmd_vel(self, msg):
        twist = msg.twist if self.stamped else msg
        v, omega = twist.linear.x, twist.angular.z
        if not (math.isfinite(v) and math.isfinite(omega)):
            dropped = self.counts.count('dropped_commands')
            self.get_logger().warn(f'dropped non-finite cmd_vel ({dropped} so far)', throttle_duration_sec=5.0)
            return
        self.sim.set_command(v, omega)
        self.last_command_time = self.sim.time
        self.moving_command = v != 0.0 or omega != 0.0

    # ------------------------------------------------------------------ simulation tick
    def _on_tick(self, _clock_time: float):
        sim = self.sim
        if self.moving_command and sim.time - self.last_command_time > self.timeout:
            sim.set_command(0.0, 0.0)
            self.moving_command = False
            trips = self.counts.count('watchdog_trips')
            self.get_logger().warn(f'no cmd_vel for {self.timeout} s: stopping (trip {trips})')
        sim.advance(self.tick)
        now = sim.time
        if now >= self.next_odom - 1e-9:
            self.next_odom = max(self.next_odom + self.odom_period, now)
            self._publish_odometry()
        if sim.collided != self.last_collided:
            self.last_collided = sim.collided
            self.collision_pub.publish(Bool(data=sim.collided))
            if sim.collided:
                self.get_logger().warn(f'collision at {tuple(round(v, 3) for v in sim.pose)} (#{sim.collision_count})')
        if now >= self.next_sensor - 1e-9:
            self.next_sensor = max(self.next_sensor + self.sensor_period, now)
            self._publish_ranges()
            self.collision_pub.publish(Bool(data=sim.collided))
        if now >= self.next_diagnostics - 1e-9:
            self.next_diagnostics = now + self.diagnostics_period
            self._publish_diagnostics()
        if now >= self.next_battery - 1e-9:
            self.next_battery = now + BATTERY_PERIOD
            self._publish_battery()

    def _stamp(self, sim_time: float):
        return to_time_msg(self.time_offset + sim_time)

    def _publish_odometry(self):
        seen = self.sim.sensed_state()
        stamp = self._stamp(seen.time)
        odom = x80sv.odometry_message(stamp, self.frames.odom_frame, self.frames.base_frame, *seen.pose, *seen.velocity)
        self.odom_pub.publish(odom)
        self.frames.publish_odometry(odom)
        self.joint_pub.publish(x80sv.joint_state_message(stamp, seen.wheel_angles, seen.wheel_speeds))

    def _publish_ranges(self):
        readings = self.sim.range_readings()
        stamp = self._stamp(self.sim.time - self.sim.sensor_delay)
        noisy = self.sim.sensor_noise
        for sensor, publisher in self.range_pubs:
            publisher.publish(
                x80sv.range_message(
                    stamp,
                    self.frames.frame(sensor.frame_id),
                    sensor,
                    readings[sensor.frame_id],
                    variance=sensor.noise_std**2 if noisy else 0.0,
                )
            )

    def _publish_diagnostics(self):
        self.diag_pub.publish(
            x80sv.diagnostics_message(
                self._stamp(self.sim.time),
                DiagnosticStatus.WARN if self.sim.collided else DiagnosticStatus.OK,
                f'{self.get_fully_qualified_name()}: simulated X80SV',
                'in collision' if self.sim.collided else 'running',
                f'simulated:{self.get_fully_qualified_name()}',
                {
                    'sim_time': f'{self.sim.time:.3f}',
                    'collisions': self.sim.collision_count,
                    **self.counts.snapshot(),
                },
            )
        )

    def _publish_battery(self):
        fraction = max(0.0, 1.0 - self.sim.time / BATTERY_ENDURANCE)
        current = -BATTERY_CAPACITY * 3600 / BATTERY_ENDURANCE if fraction > 0 else 0.0  # REP 145 sign
        self.battery_pub.publish(
            x80sv.battery_message(
                self._stamp(self.sim.time),
                BATTERY_VOLTAGE,
                current,
                capacity=BATTERY_CAPACITY,
                charge=BATTERY_CAPACITY * fraction,
                percentage=fraction,
                health_good=True,
                location='simulated',
            )
        )

    def on_shutdown(self):
        self.sim.set_command(0.0, 0.0)
        self.get_logger().info(
            f'unicycle_sim stopped at t={self.sim.time:.3f} s, pose {self.sim.pose}, '
            f'{self.sim.collision_count} collision(s)'
        )


def main(args=None):
    sys.exit(run_node(UnicycleSimNode, args=args, spec=SPEC))


if __name__ == '__main__':
    main()
