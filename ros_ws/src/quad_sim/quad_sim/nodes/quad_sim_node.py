"""quad_sim_node: the simulated AR.Drone 2.0, a drop-in for ardrone_driver (docs/architecture.md §3).

Inputs
  ``cmd_vel`` (geometry_msgs/Twist): linear.x / linear.y fractions of ``euler_angle_max``
  (forward / left, REP 103), linear.z vertical speed [m/s] (limited to ``control_vz_max``),
  angular.z yaw rate [rad/s] (counter-clockwise, limited to ``control_yaw``); all six
  components zero → auto-hover holding position (set angular.x/y ≠ 0 for "zero, not hover").
  No cmd_vel for ``cmd_vel_timeout`` s → hover, like the drone's com watchdog.
  ``takeoff``, ``land``, ``reset`` (std_msgs/Empty; reset toggles the emergency state).
  ``payload`` (std_msgs/Float64): total rigidly attached payload mass [kg], applied as a step
  when received (0 removes it). NaN / negative values are dropped and counted.

Outputs (published at ``rate`` in simulated time, default 1/0.065 s = the drone's T_s)
  ``sonar_height`` (sensor_msgs/Range, ULTRASOUND, frame ``sonar_link``: the downward sonar at
  the body origin; range = altitude, 0 … ``sonar_max_range``, +inf above it, REP 117).
  ``odom`` (nav_msgs/Odometry, ``odom`` → ``base_link``): pose z = altitude, orientation from the
  Euler angles, twist in the child (body) frame; the same pose and stamp on ``/tf`` (unless
  ``publish_tf`` is false).
  ``/tf_static`` (``base_link`` → ``sonar_link``, ``front_camera_optical_frame``,
  ``bottom_camera_optical_frame``) and ``robot_description`` (URDF), as the driver
  (``robot_common.robot_description``); ``frame_prefix`` prefixes every frame id.
  ``imu`` (sensor_msgs/Imu, frame ``base_link``): orientation, body rates, specific force (+g on z
  at rest).
  ``battery`` (sensor_msgs/BatteryState, 3-cell LiPo 1000 mAh), ``state`` (std_msgs/String:
  landed, taking_off, hovering, flying, landing, emergency; also on every change),
  ``/diagnostics`` at 1 Hz.
  Stamps are the (simulated) publication time, as the real driver stamps navdata on receipt:
  the sensor delay is not visible in the stamps.

Time: the simulator owns time (``robot_common.node_runtime.SimClock``); at ``real_time_factor`` ≠ 1
or with ``use_sim_time`` it publishes ``/clock``. ``actuator_delay`` / ``sensor_delay`` can be
changed at run time (``ros2 param set``). ``payload_schedule`` is a flat list
[t0, kg0, t1, kg1, ...] of (simulated seconds since start, total payload kg) — flat because ROS
parameters cannot nest lists; write the numbers as floats. ``hanging_payload`` [kg, m] hangs a
mass on a rope under the vehicle (a coupled pendulum, nonlinear model only).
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
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import BatteryState, Imu, Range
from std_msgs.msg import Empty, Float64, String

from quad_sim.drone_sim import MODELS, DroneSimulator
from robot_common.node_runtime import SimClock, declare, run_node, to_time_msg
from quad_sim.payload import PayloadSchedule
from quad_sim.quadrotor import PRESETS
from robot_common.robot_description import ARDRONE_SONAR_FRAME, ardrone_static_transforms, ardrone_urdf
from robot_common.tf_publishing import FramePublisher
from robot_common.angles import quaternion_from_euler

RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
COMMANDS = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
EVENTS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
ARDRONE_SAMPLE_TIME = 0.065
BATTERY_VOLTAGE_FULL = 12.6
BATTERY_VOLTAGE_EMPTY = 9.9


class QuadSimNode(Node):
    def __init__(self):
        super().__init__('quad_sim')
        model = declare(self, 'model', 'nonlinear', f'plant model, one of {", ".join(MODELS)}', read_only=True,
                        additional_constraints=f'one of {MODELS}')
        preset = declare(self, 'preset', 'ardrone2', f'quadrotor parameter set, one of {sorted(PRESETS)}',
                         read_only=True)
        actuator_delay = declare(self, 'actuator_delay', 0.0, 'command transport delay [s] (changeable at run time)',
                                 low=0.0, high=10.0)
        sensor_delay = declare(self, 'sensor_delay', 0.0, 'measurement transport delay [s] (changeable at run time)',
                               low=0.0, high=10.0)
        self.rate = declare(self, 'rate', 1.0 / ARDRONE_SAMPLE_TIME, 'sensor publication rate [Hz] in simulated time',
                            low=0.1, high=1000.0, read_only=True)
        noise_std = declare(self, 'noise_std', 0.0, 'sonar altitude noise standard deviation [m]', low=0.0, high=1.0,
                            read_only=True)
        seed = declare(self, 'seed', 0, 'seed of the noise (runs are deterministic per seed)', low=0, read_only=True)
        schedule = declare(self, 'payload_schedule', Parameter.Type.DOUBLE_ARRAY,
                           'flat list [t0, kg0, t1, kg1, ...]: total payload kg at simulated time t s', read_only=True)
        hanging = declare(self, 'hanging_payload', Parameter.Type.DOUBLE_ARRAY,
                          '[kg, rope length m]: a mass hanging on a rope from take-off on (Case 2 of 5.6.2, '
                          'nonlinear model only); unset = none', read_only=True)
        rtf = declare(self, 'real_time_factor', 1.0, 'simulated seconds per wall second', low=0.01, high=100.0,
                      read_only=True)
        self.timeout = declare(self, 'cmd_vel_timeout', 0.5, 'hover when no cmd_vel for this long [s]; 0 = never',
                               low=0.0, high=60.0)
        step = declare(self, 'step', 0.001, 'RK4 integration step [s]', low=1e-5, high=0.01, read_only=True)
        tick = declare(self, 'sim_tick', 0.01, 'simulated time advanced per timer callback [s]', low=0.001, high=0.1,
                       read_only=True)
        euler_angle_max = declare(self, 'euler_angle_max', 0.21,
                                  'maximum tilt angle [rad] (SDK control:euler_angle_max)', low=0.0, high=0.52,
                                  read_only=True)
        control_vz_max = declare(self, 'control_vz_max', 1.0, 'maximum vertical speed [m/s]', low=0.2, high=2.0,
                                 read_only=True)
        control_yaw = declare(self, 'control_yaw', 1.75, 'maximum yaw rate [rad/s]', low=0.7, high=6.11,
                              read_only=True)
        takeoff_altitude = declare(self, 'takeoff_altitude', 1.0, 'altitude reached by take-off [m]', low=0.2,
                                   high=5.0, read_only=True)
        self.sonar_max = declare(self, 'sonar_max_range', 6.0, 'sonar maximum range [m]', low=0.5, high=20.0,
                                 read_only=True)
        self.sonar_fov = declare(self, 'sonar_field_of_view', 0.7, 'sonar cone [rad]', low=0.01, high=3.0,
                                 read_only=True)
        # odom -> base_link on /tf, sonar and camera frames on /tf_static, the URDF (the driver's)
        self.frames = FramePublisher(self, ardrone_static_transforms(), ardrone_urdf())
        self.base_frame = self.frames.base_frame  # also the imu frame
        self.sonar_frame = self.frames.frame(ARDRONE_SONAR_FRAME)
        if model not in MODELS:
            raise ValueError(f'parameter model must be one of {MODELS}, got {model!r}')
        if preset not in PRESETS:
            raise ValueError(f'parameter preset must be one of {sorted(PRESETS)}, got {preset!r}')

        self.sim = DroneSimulator(preset=preset, model=model, actuator_delay=actuator_delay,
                                  sensor_delay=sensor_delay, noise_std=noise_std, seed=seed, step=step,
                                  euler_angle_max=euler_angle_max, control_vz_max=control_vz_max,
                                  control_yaw=control_yaw, takeoff_altitude=takeoff_altitude)
        self.sim.schedule_payload(PayloadSchedule.from_flat(schedule or []).events)
        if hanging:
            if len(hanging) != 2:
                raise ValueError(f'hanging_payload must be [kg, rope length m], got {list(hanging)}')
            self.sim.attach_hanging_payload(mass=hanging[0], length=hanging[1])
        self.clock = SimClock(self, tick=tick, real_time_factor=rtf, on_tick=self._on_tick)
        self.time_offset = self.clock.time
        self.tick = tick
        self.period = 1.0 / self.rate

        self.sonar_pub = self.create_publisher(Range, 'sonar_height', RELIABLE)
        self.odom_pub = self.create_publisher(Odometry, 'odom', RELIABLE)
        self.imu_pub = self.create_publisher(Imu, 'imu', RELIABLE)
        self.battery_pub = self.create_publisher(BatteryState, 'battery', RELIABLE)
        self.state_pub = self.create_publisher(String, 'state', RELIABLE)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', RELIABLE)
        self.create_subscription(Twist, 'cmd_vel', self._on_cmd_vel, COMMANDS)
        self.create_subscription(Empty, 'takeoff', lambda _m: self._event('takeoff', self.sim.takeoff), EVENTS)
        self.create_subscription(Empty, 'land', lambda _m: self._event('land', self.sim.land), EVENTS)
        self.create_subscription(Empty, 'reset', lambda _m: self._event('reset', self.sim.toggle_emergency), EVENTS)
        self.create_subscription(Float64, 'payload', self._on_payload, EVENTS)
        self.add_on_set_parameters_callback(self._on_set_parameters)

        self.last_command_time = -math.inf
        self.hovering_command = True
        self.watchdog_trips = 0
        self.dropped = 0
        self.next_publish = 0.0
        self.next_diagnostics = 0.0
        self.last_state = None
        self.get_logger().info(
            f'quad_sim ready: model={model}, preset={preset}, rate={self.rate:.3f} Hz, '
            f'actuator_delay={actuator_delay} s, sensor_delay={sensor_delay} s, real_time_factor={rtf}, '
            f'/clock {"published" if self.clock.publish_clock else "not published"}')

    # ------------------------------------------------------------------ inputs
    def _event(self, name, action):
        before = self.sim.flight_state
        action()
        self.get_logger().info(f'{name}: {before} → {self.sim.flight_state}')
        self._publish_state()

    def _on_cmd_vel(self, msg: Twist):
        values = (msg.linear.x, msg.linear.y, msg.linear.z, msg.angular.x, msg.angular.y, msg.angular.z)
        if not all(math.isfinite(v) for v in values):
            self.dropped += 1
            self.get_logger().warn(f'dropped non-finite cmd_vel ({self.dropped} dropped so far)',
                                   throttle_duration_sec=5.0)
            return
        if all(v == 0.0 for v in values):
            self.sim.hover()
            self.hovering_command = True
        else:
            self.sim.set_command(msg.linear.x, msg.linear.y, msg.linear.z, msg.angular.z)
            self.hovering_command = False
        self.last_command_time = self.sim.time

    def _on_payload(self, msg: Float64):
        try:
            self.sim.set_payload(msg.data)
        except ValueError as exc:
            self.dropped += 1
            self.get_logger().warn(f'dropped payload message: {exc}')
            return
        self.get_logger().info(f'payload now {msg.data:.3f} kg at t={self.sim.time:.3f} s')

    def _on_set_parameters(self, params):
        for p in params:
            if p.name in ('actuator_delay', 'sensor_delay'):
                value = p.value
                if not isinstance(value, float) or not (0.0 <= value <= self.sim._actuator.max_delay):
                    return SetParametersResult(successful=False, reason=f'{p.name} must be a float in [0, 10] s')
        for p in params:
            if p.name == 'actuator_delay':
                self.sim.set_delays(actuator=p.value)
            elif p.name == 'sensor_delay':
                self.sim.set_delays(sensor=p.value)
            elif p.name == 'cmd_vel_timeout':
                self.timeout = p.value
            else:
                continue
            self.get_logger().info(f'{p.name} set to {p.value}')
        return SetParametersResult(successful=True)

    # ------------------------------------------------------------------ simulation tick
    def _on_tick(self, _clock_time: float):
        sim = self.sim
        if (self.timeout > 0.0 and not self.hovering_command
                and sim.time - self.last_command_time > self.timeout):
            sim.hover()
            self.hovering_command = True
            self.watchdog_trips += 1
            self.get_logger().warn(f'no cmd_vel for {self.timeout} s: hovering (trip {self.watchdog_trips})')
        sim.advance(self.tick)
        now = sim.time
        if sim.flight_state != self.last_state:
            self._publish_state()
        if now >= self.next_publish - 1e-9:
            self.next_publish = max(self.next_publish + self.period, now)
            self._publish_sensors()
        if now >= self.next_diagnostics - 1e-9:
            self.next_diagnostics = now + 1.0
            self._publish_diagnostics()

    def _stamp(self):
        return to_time_msg(self.time_offset + self.sim.time)

    def _publish_state(self):
        self.last_state = self.sim.flight_state
        self.state_pub.publish(String(data=self.sim.flight_state))

    def _publish_sensors(self):
        obs = self.sim.observation()
        stamp = self._stamp()
        sonar = Range()
        sonar.header.stamp = stamp
        sonar.header.frame_id = self.sonar_frame
        sonar.radiation_type = Range.ULTRASOUND
        sonar.field_of_view = self.sonar_fov
        sonar.min_range = 0.0
        sonar.max_range = self.sonar_max
        altitude = max(0.0, obs.sonar_altitude)
        sonar.range = altitude if altitude <= self.sonar_max else math.inf
        sonar.variance = self.sim.noise_std ** 2
        self.sonar_pub.publish(sonar)

        q = quaternion_from_euler(*obs.euler)
        odom = Odometry()
        odom.header.stamp = stamp
        odom.header.frame_id = self.frames.odom_frame
        odom.child_frame_id = self.base_frame
        pose = odom.pose.pose
        pose.position.x, pose.position.y, pose.position.z = obs.position
        pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = q
        tw = odom.twist.twist
        tw.linear.x, tw.linear.y, tw.linear.z = obs.body_velocity
        tw.angular.x, tw.angular.y, tw.angular.z = obs.angular_velocity
        self.odom_pub.publish(odom)
        self.frames.publish_odometry(odom)

        imu = Imu()
        imu.header.stamp = stamp
        imu.header.frame_id = self.base_frame
        imu.orientation.x, imu.orientation.y, imu.orientation.z, imu.orientation.w = q
        imu.angular_velocity.x, imu.angular_velocity.y, imu.angular_velocity.z = obs.angular_velocity
        a = imu.linear_acceleration
        a.x, a.y, a.z = obs.linear_acceleration
        self.imu_pub.publish(imu)

        battery = BatteryState()
        battery.header.stamp = stamp
        battery.header.frame_id = self.base_frame
        fraction = obs.battery_percent / 100.0
        battery.percentage = fraction
        battery.voltage = BATTERY_VOLTAGE_EMPTY + (BATTERY_VOLTAGE_FULL - BATTERY_VOLTAGE_EMPTY) * fraction
        battery.design_capacity = 1.0
        battery.capacity = math.nan
        battery.charge = math.nan
        battery.current = math.nan
        battery.temperature = math.nan
        battery.present = True
        battery.power_supply_status = BatteryState.POWER_SUPPLY_STATUS_DISCHARGING
        battery.power_supply_technology = BatteryState.POWER_SUPPLY_TECHNOLOGY_LIPO
        self.battery_pub.publish(battery)

    def _publish_diagnostics(self):
        sim = self.sim
        status = DiagnosticStatus(level=DiagnosticStatus.OK, name=f'{self.get_name()}: simulated AR.Drone 2.0',
                                  hardware_id='quad_sim', message=sim.flight_state)
        status.values = [KeyValue(key=k, value=str(v)) for k, v in (
            ('sim_time', f'{sim.time:.3f}'), ('model', sim.model), ('actuator_delay', sim.actuator_delay),
            ('sensor_delay', sim.sensor_delay), ('payload_kg', sim.payload_mass),
            ('navdata_rate_hz', f'{self.rate:.3f}'), ('watchdog_trips', self.watchdog_trips),
            ('dropped_messages', self.dropped))]
        array = DiagnosticArray(status=[status])
        array.header.stamp = self._stamp()
        self.diag_pub.publish(array)

    def on_shutdown(self):
        self.sim.hover()
        self.get_logger().info(f'quad_sim stopped at t={self.sim.time:.3f} s in state {self.sim.flight_state}')


def main(args=None):
    sys.exit(run_node(QuadSimNode, args=args))


if __name__ == '__main__':
    main()
