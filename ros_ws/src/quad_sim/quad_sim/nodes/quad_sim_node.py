"""quad_sim_node: the simulated AR.Drone 2.0, a drop-in for ardrone_driver (docs/architecture.md §3).

The interface (topics, QoS, frames, services, shared parameters) is
``robot_common.ardrone_interface``'s table, the one the driver is built from.

Inputs
  ``cmd_vel`` (geometry_msgs/Twist), ardrone_autonomy's semantics (``cmd_vel_units``, see
  ``robot_common.ardrone_interface``): by default every component is a fraction of
  ``euler_angle_max`` (linear.x/y), ``control_vz_max`` (linear.z), ``control_yaw`` (angular.z),
  clipped to [-1, 1] and counted when beyond; ``cmd_vel_units: si`` takes tilt [rad], m/s, rad/s.
  All six components zero → auto-hover holding position (angular.x/y ≠ 0: "zero, not hover").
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
  ``battery`` (sensor_msgs/BatteryState, 3-cell LiPo 1000 mAh), ``navdata``
  (adaptive_nav_interfaces/Navdata, ardrone_autonomy's fields and units), ``state``
  (adaptive_nav_interfaces/FlightState, latched: on every change and on every take-off / land /
  reset received, with ``last_command`` and ``commands_received``),
  services ``flattrim`` (refused in flight), ``setledanimation``, ``setflightanimation``,
  ``togglecam``, ``setcamchannel``, ``setrecord`` (their state in /diagnostics),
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
from typing import Any
import sys

from adaptive_nav_interfaces.msg import FlightState as FlightStateMsg, Navdata as NavdataMsg
from adaptive_nav_interfaces.srv import CamSelect, FlightAnim, LedAnim
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from sensor_msgs.msg import BatteryState, Imu, Range
from std_msgs.msg import Float64

from quad_sim.drone_sim import MODELS, DroneSimulator
from robot_common.counters import EventCounters
from robot_common.node_runtime import SimClock, run_node, to_time_msg
from robot_common.qos import PROFILES
from robot_common.parameters import create_endpoints, load_node_spec
from quad_sim.payload import PayloadSchedule
from quad_sim.quadrotor import PRESETS
from robot_common.robot_description import ARDRONE_SONAR_FRAME, ardrone_static_transforms, ardrone_urdf
from robot_common.tf_publishing import FramePublisher
from robot_common.angles import quaternion_from_euler
from robot_common import ardrone_interface as iface
from robot_common.ardrone_interface import FlightCommand, FlightState

QOS = PROFILES  # the workspace's named QoS profiles (robot_common.qos)
LIMIT_PARAMETERS = ('euler_angle_max', 'control_vz_max', 'control_yaw', 'altitude_max', 'altitude_min')

# the pair's table (robot_common node_specs/ardrone_pair.yaml), then node_specs/quad_sim_node.yaml
SPEC = iface.node_spec(load_node_spec('quad_sim', 'quad_sim_node'))
BATTERY_VOLTAGE_FULL = 12.6


class SimCounts(EventCounters):
    """What quad_sim_node counts, by its /diagnostics names."""

    NAMES = 'watchdog_trips dropped_messages cmd_vel_clipped commands_received'


BATTERY_VOLTAGE_EMPTY = 9.9


class QuadSimNode(Node):
    def __init__(self):
        super().__init__('quad_sim')
        iface.accept_bool_navdata_demo(self)
        values = SPEC.declare(self, on_change=self._on_set_parameters)
        shared = values
        model, preset = values['model'], values['preset']
        actuator_delay, sensor_delay = values['actuator_delay'], values['sensor_delay']
        self.rate, noise_std, seed = values['rate'], values['noise_std'], values['seed']
        schedule, hanging, rtf = values['payload_schedule'], values['hanging_payload'], values['real_time_factor']
        self.timeout, step, tick = values['cmd_vel_timeout'], values['step'], values['sim_tick']
        takeoff_altitude = values['takeoff_altitude']
        self.cmd_vel_units = values['cmd_vel_units']
        self.limits, notes = iface.limits_from_parameters(values)
        self.altitude_min, self.altitude_max, more = iface.altitude_limits(values)
        for note in notes + more:
            self.get_logger().info(note)
        self.sonar_max = shared['sonar_max_range']
        self.sonar_fov = shared['sonar_field_of_view']
        # odom -> base_link on /tf, sonar and camera frames on /tf_static, the URDF (the driver's)
        self.frames = FramePublisher(self, ardrone_static_transforms(), ardrone_urdf())
        self.base_frame = self.frames.base_frame  # also the imu frame
        self.sonar_frame = self.frames.frame(ARDRONE_SONAR_FRAME)
        if model not in MODELS:
            raise ValueError(f'parameter model must be one of {MODELS}, got {model!r}')
        if preset not in PRESETS:
            raise ValueError(f'parameter preset must be one of {sorted(PRESETS)}, got {preset!r}')

        self.sim = DroneSimulator(
            preset=preset,
            model=model,
            actuator_delay=actuator_delay,
            sensor_delay=sensor_delay,
            noise_std=noise_std,
            seed=seed,
            step=step,
            euler_angle_max=self.limits.euler_angle_max,
            control_vz_max=self.limits.control_vz_max,
            control_yaw=self.limits.control_yaw,
            takeoff_altitude=takeoff_altitude,
        )
        self.sim.schedule_payload(PayloadSchedule.from_flat(schedule).events)
        if len(hanging) != 2:
            raise ValueError(f'hanging_payload must be [kg, rope length m], got {list(hanging)}')
        if hanging[0] > 0.0:
            self.sim.attach_hanging_payload(mass=hanging[0], length=hanging[1])
        self.clock = SimClock(self, tick=tick, real_time_factor=rtf, on_tick=self._on_tick)
        self.time_offset = self.clock.time
        self.tick = tick
        self.period = 1.0 / self.rate

        # every topic and service of the pair's one table (robot_common.ardrone_interface)
        pubs = create_endpoints(self, iface.TOPICS + iface.SERVICES)  # _on_<topic>, _srv_<service>
        self.sonar_pub, self.odom_pub, self.imu_pub = pubs['sonar_height'], pubs['odom'], pubs['imu']
        self.battery_pub, self.navdata_pub, self.state_pub = pubs['battery'], pubs['navdata'], pubs['state']
        self.diag_pub = pubs['/diagnostics']
        self.create_subscription(Float64, 'payload', self._on_payload, QOS['reliable'])
        self.payload_pub = self.create_publisher(Float64, 'payload_mass', QOS['state'])
        self.reported_payload = self.sim.payload_mass
        self.payload_pub.publish(Float64(data=self.reported_payload))

        self.last_command_time = -math.inf
        self.hovering_command = True
        self.motion = None
        self.altitude = 0.0
        self.counts = SimCounts()
        self.next_publish = 0.0
        self.next_diagnostics = 0.0
        self.last_state = None
        self.last_command: FlightCommand | None = None
        self.effects: dict[str, Any] = {
            'camera_channel': 0,
            'led_animation': '-',
            'flight_animation': '-',
            'recording': False,
            'flat_trims': 0,
            'calibrations': 0,
        }
        self._animation_until: float | None = None
        self._publish_state()
        self.get_logger().info(
            f'quad_sim ready: model={model}, preset={preset}, rate={self.rate:.3f} Hz, '
            f'actuator_delay={actuator_delay} s, sensor_delay={sensor_delay} s, real_time_factor={rtf}, '
            f'/clock {"published" if self.clock.publish_clock else "not published"}'
        )

    # ------------------------------------------------------------------ inputs
    def _event(self, command: FlightCommand, action):
        before = self.sim.flight_state
        action()
        self.counts.count('commands_received')
        self.last_command = command
        self.get_logger().info(f'{command.value}: {before.label} → {self.sim.flight_state.label}')
        self._publish_state()  # command receipt, even when the state did not change

    def _on_cmd_vel(self, msg: Twist):
        try:
            motion = iface.command_from_twist(msg.linear, msg.angular, self.cmd_vel_units, self.limits)
        except ValueError as exc:
            dropped = self.counts.count('dropped_messages')
            self.get_logger().warn(f'dropped cmd_vel: {exc} ({dropped} dropped so far)', throttle_duration_sec=5.0)
            return
        if motion.clipped:
            clipped = self.counts.count('cmd_vel_clipped')
            self.get_logger().warn(
                f'cmd_vel {", ".join(motion.clipped)} beyond the limit in {self.cmd_vel_units} '
                f'units: clipped ({clipped} so far, cmd_vel_clipped in /diagnostics)',
                throttle_duration_sec=1.0,
            )
        self.motion = motion
        self._apply_motion()
        self.last_command_time = self.sim.time

    def _apply_motion(self):
        """The last cmd_vel on the onboard controller (the altitude ceiling applies to climbs)."""
        motion = self.motion
        if motion is None or motion.hover:
            self.sim.hover()
            self.hovering_command = True
            return
        forward, left, climb, yaw_rate = motion.physical(self.limits)
        if climb > 0 and self.altitude >= self.altitude_max:  # the last published altitude (cheap per tick)
            climb = 0.0
        self.sim.set_command(motion.forward, motion.left, climb, yaw_rate)
        self.hovering_command = False

    # ------------------------------------------------------------------ services (ardrone_autonomy's)
    def _flat_trim(self) -> str | None:
        if self.sim.flight_state != FlightState.LANDED:
            return f'flat trim only on the ground (the drone is {self.sim.flight_state.label})'
        self.effects['flat_trims'] += 1
        return None

    def _report(self, service: str, refused: str | None) -> bool:
        return iface.log_service_outcome(self.get_logger(), service, refused, 'done')

    def _on_takeoff(self, _msg):
        self._event(FlightCommand.TAKEOFF, self.sim.takeoff)

    def _on_land(self, _msg):
        self._event(FlightCommand.LAND, self.sim.land)

    def _on_reset(self, _msg):
        self._event(FlightCommand.RESET, self.sim.toggle_emergency)

    def _srv_flattrim(self, _req, resp):
        self._report('flattrim', self._flat_trim())
        return resp

    def _srv_flattrim_trigger(self, _req, resp):
        refused = self._flat_trim()
        resp.success, resp.message = self._report('flattrim', refused), refused or 'flat trim done'
        return resp

    def _srv_setledanimation(self, req, resp):
        refused = None
        if not 0 <= req.type <= LedAnim.Request.BLINK_STANDARD:
            refused = f'LED animation type must be 0..{LedAnim.Request.BLINK_STANDARD}, got {req.type}'
        else:
            self.effects['led_animation'] = f'{req.type} at {abs(req.freq):g} Hz for {req.duration} s'
        resp.result = self._report('setledanimation', refused)
        return resp

    def _srv_setflightanimation(self, req, resp):
        refused = None
        if not 0 <= req.type <= FlightAnim.Request.FLIP_RIGHT:
            refused = f'flight animation type must be 0..{FlightAnim.Request.FLIP_RIGHT}, got {req.type}'
        elif self.sim.flight_state not in (FlightState.HOVERING, FlightState.FLYING):
            refused = 'flight animations only while flying'
        else:  # not flown: the simulator reports the state only (LOOPING for the duration)
            duration = req.duration / 1000.0 if req.duration > 0 else 1.0
            self._animation_until = self.sim.time + duration
            self.effects['flight_animation'] = f'{req.type} for {duration:g} s'
        resp.result = self._report('setflightanimation', refused)
        return resp

    def _srv_togglecam(self, _req, resp):
        self.effects['camera_channel'] = 1 - self.effects['camera_channel']
        self._report('togglecam', None)
        return resp

    def _srv_setcamchannel(self, req, resp):
        refused = None
        if req.channel not in (CamSelect.Request.FRONT, CamSelect.Request.BOTTOM):
            refused = f'camera channel must be 0 (front) or 1 (bottom), got {req.channel}'
        else:
            self.effects['camera_channel'] = int(req.channel)
        resp.result = self._report('setcamchannel', refused)
        return resp

    def _srv_setrecord(self, req, resp):
        self.effects['recording'] = bool(req.enable)
        resp.result = self._report('setrecord', None)
        return resp

    def _srv_calibrate_magnetometer(self, _req, resp):
        if self.sim.flight_state not in (FlightState.HOVERING, FlightState.FLYING):
            resp.success, resp.message = False, 'magnetometer calibration only while flying'
        else:
            self.effects['calibrations'] += 1
            resp.success, resp.message = True, 'calibration started'
        return resp

    def _srv_emergency(self, _req, resp):
        if self.sim.flight_state == FlightState.EMERGENCY:
            resp.success, resp.message = False, 'already in emergency; publish on reset to recover'
        else:
            self._event(FlightCommand.RESET, self.sim.toggle_emergency)
            resp.success, resp.message = True, 'emergency: motors cut'
        return resp

    def reported_state(self) -> FlightState:
        """The simulator's flight state as the drone reports it (LOOPING during an animation)."""
        if self._animation_until is not None:
            if self.sim.time < self._animation_until and self.sim.flight_state in (
                FlightState.HOVERING,
                FlightState.FLYING,
            ):
                return FlightState.LOOPING
            self._animation_until = None
        return self.sim.flight_state

    def _on_payload(self, msg: Float64):
        try:
            self.sim.set_payload(msg.data)
        except ValueError as exc:
            self.counts.count('dropped_messages')
            self.get_logger().warn(f'dropped payload message: {exc}')
            return
        self.get_logger().info(f'payload now {msg.data:.3f} kg at t={self.sim.time:.3f} s')

    def _on_set_parameters(self, params):
        pending = {p.name: p.value for p in params}
        for p in params:
            if p.name == 'cmd_vel_units' and p.value not in iface.CMD_VEL_UNITS:
                return SetParametersResult(
                    successful=False, reason=f'cmd_vel_units must be one of {", ".join(iface.CMD_VEL_UNITS)}'
                )
        if any(name in LIMIT_PARAMETERS for name in pending):
            values = {name: pending.get(name, self.get_parameter(name).value) for name in LIMIT_PARAMETERS}
            try:
                limits, notes = iface.limits_from_parameters(values)
                low, high, more = iface.altitude_limits(values)
            except ValueError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
            self._pending_limits = (limits, low, high, notes + more)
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
            elif p.name == 'cmd_vel_units':
                self.cmd_vel_units = p.value
            elif p.name in LIMIT_PARAMETERS:
                self._set_limits()
            else:
                continue
            self.get_logger().info(f'{p.name} set to {p.value}')
        return SetParametersResult(successful=True)

    def _set_limits(self):
        limits, low, high, notes = self._pending_limits
        for note in notes:
            self.get_logger().info(note)
        self.limits, self.altitude_min, self.altitude_max = limits, low, high
        controller = self.sim.controller
        controller.euler_angle_max = limits.euler_angle_max
        controller.control_vz_max = limits.control_vz_max
        controller.control_yaw = limits.control_yaw
        if self.motion is not None:
            self._apply_motion()

    # ------------------------------------------------------------------ simulation tick
    def _on_tick(self, _clock_time: float):
        sim = self.sim
        if self.timeout > 0.0 and not self.hovering_command and sim.time - self.last_command_time > self.timeout:
            sim.hover()
            self.hovering_command = True
            trips = self.counts.count('watchdog_trips')
            self.get_logger().warn(f'no cmd_vel for {self.timeout} s: hovering (trip {trips})')
        if not self.hovering_command:
            self._apply_motion()  # re-evaluates the altitude ceiling as the drone climbs
        sim.advance(self.tick)
        now = sim.time
        if sim.payload_mass != self.reported_payload:  # a step from the topic or the schedule
            self.reported_payload = sim.payload_mass
            self.payload_pub.publish(Float64(data=self.reported_payload))
        if self.reported_state() != self.last_state:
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
        state = self.last_state = self.reported_state()
        msg = FlightStateMsg(
            state=int(state),
            label=state.label,
            commands_received=self.counts.commands_received,
            last_command=self.last_command.value if self.last_command is not None else '',
        )
        msg.header.stamp, msg.header.frame_id = self._stamp(), self.base_frame
        self.state_pub.publish(msg)

    def _publish_sensors(self):
        obs = self.sim.observation()
        self.altitude = float(obs.position[2])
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
        sonar.variance = self.sim.noise_std**2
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

        navdata = NavdataMsg()
        navdata.header.stamp, navdata.header.frame_id = stamp, self.base_frame
        for name, value in iface.navdata_fields(
            obs.battery_percent,
            self.reported_state(),
            obs.euler,
            altitude,
            obs.body_velocity,
            obs.velocity[2],
            obs.linear_acceleration,
            obs.rotor_speeds,
            self.sim.time,
        ).items():
            setattr(navdata, name, value)
        self.navdata_pub.publish(navdata)

    def _publish_diagnostics(self):
        sim = self.sim
        status = DiagnosticStatus(
            level=DiagnosticStatus.OK,
            name=f'{self.get_fully_qualified_name()}: simulated AR.Drone 2.0',
            hardware_id=f'simulated:{self.get_fully_qualified_name()}',
            message=self.reported_state().label,
        )
        status.values = [
            KeyValue(key=k, value=str(v))
            for k, v in (
                ('sim_time', f'{sim.time:.3f}'),
                ('model', sim.model),
                ('actuator_delay', sim.actuator_delay),
                ('sensor_delay', sim.sensor_delay),
                ('payload_kg', sim.payload_mass),
                ('navdata_rate_hz', f'{self.rate:.3f}'),
                ('watchdog_trips', self.counts.watchdog_trips),
                ('dropped_messages', self.counts.dropped_messages),
                ('cmd_vel_units', self.cmd_vel_units),
                ('cmd_vel_clipped', self.counts.cmd_vel_clipped),
                ('commands_received', self.counts.commands_received),
                ('last_command', self.last_command.value if self.last_command else '-'),
                ('control_vz_max', f'{self.limits.control_vz_max:g}'),
                *((k, v) for k, v in self.effects.items()),
            )
        ]
        array = DiagnosticArray(status=[status])
        array.header.stamp = self._stamp()
        self.diag_pub.publish(array)

    def on_shutdown(self):
        self.sim.hover()
        self.get_logger().info(f'quad_sim stopped at t={self.sim.time:.3f} s in state {self.sim.flight_state.label}')


def main(args=None):
    sys.exit(run_node(QuadSimNode, args=args, spec=SPEC))


if __name__ == '__main__':
    main()
