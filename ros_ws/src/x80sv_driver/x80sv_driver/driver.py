"""The driver's logic without ROS: twist → wheel velocity commands, robot packets → SI readings.

:class:`X80Driver` owns a :class:`~x80sv_driver.link.RobotLink`. The node calls
:meth:`handle_twist` from its ``cmd_vel`` callback (the velocity packet leaves at once) and
:meth:`update` from a timer; ``update`` returns a :class:`DriverUpdate` with whatever new readings
arrived, and :meth:`diagnostics` summarises link state, rates and error counts.

Commands: (v, ω) are clipped to ``max_linear_speed``/``max_angular_speed``, mapped to wheel
speeds by (3.3), scaled together to ``max_wheel_speed`` (keeping the curvature), converted to
encoder pulses/s with the motor signs of the config and sent as DID 27 (NO_CONTROL on the other
channels). The active command is repeated every ``command_period`` so a lost datagram is
healed; ``cmd_vel_timeout`` without a new twist sets it to zero (a watchdog trip).
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field

from quad_sim.unicycle import saturate_wheel_speeds, wheel_speeds_from_twist
from robot_common.counters import EventCounters

from . import conversions as conv
from . import protocol as p
from .link import LinkState, RobotLink
from .odometry import OdometryState, WheelOdometry
from .sensor_layout import ir_ad_values, sonar_cm_values
from .sensor_packets import CustomSensorData, MotorSensorData, RobotSystemPacket, StandardSensorData, parse_robot_packet


@dataclass(frozen=True)
class RangeReading:
    frame_id: str
    radiation_type: str  # 'infrared' | 'ultrasound'
    range: float  # m, REP 117 special values
    min_range: float
    max_range: float
    field_of_view: float


@dataclass(frozen=True)
class PowerReading:
    motor_voltage: float  # V, DC-motor supply (the battery the robot drives from)
    board_voltage: float
    servo_voltage: float
    motor_currents: tuple  # A, left, right
    ambient_temperature: float  # °C
    driver_temperatures: tuple  # °C, over-heat sensors 1 and 2


@dataclass
class DriverUpdate:
    odometry: OdometryState | None = None
    ranges: list = field(default_factory=list)
    power: PowerReading | None = None
    events: list = field(default_factory=list)


class DriverCounters(EventCounters):
    """Twists taken and refused, velocity frames sent, watchdog trips, robot packets decoded by
    stream and CRC-valid packets that are not a packet of their DID (``undecodable_packets``)."""

    NAMES = (
        'commands invalid_commands velocity_frames watchdog_trips motor_packets standard_packets custom_packets '
        'undecodable_packets'
    )


# /diagnostics key → the counter it shows, of the stream decoder and of the link
DECODER_DIAGNOSTICS = {'crc_errors': 'bad_crc', 'etx_errors': 'bad_etx', 'length_errors': 'bad_length'}
DECODER_DIAGNOSTICS |= {'rid_errors': 'bad_rid', 'garbage_bytes': 'garbage_bytes'}
LINK_DIAGNOSTICS = {'foreign_datagrams': 'foreign_datagrams', 'link_losses': 'link_lost', 'handshakes': 'handshakes'}


@dataclass(frozen=True)
class DriverSettings:
    cmd_vel_timeout: float = 0.5
    command_period: float = 0.1
    velocity_pid: tuple = (15, 0, 0)  # Kp, Kd, Ki_x100 — SaxionLED's X80SV values (§4.4)
    send_setup: bool = True  # sensor usage / control mode / PID / resume (§8)
    set_bit_is_positive: bool = True  # encoder direction bit reading (§5.1)
    motor_voltage_scale: float = conv.MOTOR_VOLTAGE_SCALE
    ir_full_scale: float = conv.IR_FULL_SCALE


def setup_frames(config, settings: DriverSettings) -> list[bytes]:
    """§8 step 3 for both wheel channels."""
    frames = []
    for ch in (config.left_motor_channel, config.right_motor_channel):
        frames += [
            p.set_sensor_usage(ch, p.SensorUsage.ENCODER),
            p.set_control_mode(ch, p.ControlMode.VELOCITY),
            p.set_pid('velocity', ch, *settings.velocity_pid),
            p.enable_channel(ch, True),
        ]
    return frames


class X80Driver:
    def __init__(self, config, link: RobotLink, settings: DriverSettings = DriverSettings()):
        if not settings.cmd_vel_timeout > 0 or not settings.command_period > 0:
            raise ValueError('cmd_vel_timeout and command_period must be positive')
        self.config = config
        self.settings = settings
        self.link = link
        if settings.send_setup:
            link.setup_frames = setup_frames(config, settings)
        self.odometry = WheelOdometry(config, settings.set_bit_is_positive)
        self.stats = DriverCounters()
        self.undecodable_dids: Counter[int] = Counter()  # undecodable packets by DID
        self.system_packets: Counter[int] = Counter()  # robot system packets by code (§5.4)
        self.target = (0, 0)  # pulses/s on the left and right channels
        self.last_command_time: float | None = None
        self.watchdog_active = True  # no fresh command: wheels held at zero
        self._last_sent = -math.inf
        self._standard: StandardSensorData | None = None
        self._custom: CustomSensorData | None = None
        self._latest_motor: MotorSensorData | None = None
        self.power: PowerReading | None = None
        self._ir_specs = list(config.ir_sensors)
        self._sonar_specs = list(config.sonar_sensors)

    # ------------------------------------------------------------------ commands
    def wheel_pulses(self, v: float, omega: float) -> tuple:
        """(3.3) plus limits and signs → (left, right) velocity targets in encoder pulses/s."""
        c = self.config
        v = max(-c.max_linear_speed, min(c.max_linear_speed, v))
        omega = max(-c.max_angular_speed, min(c.max_angular_speed, omega))
        left, right = wheel_speeds_from_twist(v, omega, c.wheel_radius, c.wheel_separation)
        left, right = saturate_wheel_speeds(left, right, c.max_wheel_angular_speed)
        n = c.encoder_counts_per_rev
        return tuple(
            max(-32767, min(32767, int(round(sign * conv.radians_to_counts(w, n)))))
            for sign, w in ((c.left_motor_sign, left), (c.right_motor_sign, right))
        )

    def velocity_frame(self, target) -> bytes:
        values = [None] * p.CHANNELS
        values[self.config.left_motor_channel] = target[0]
        values[self.config.right_motor_channel] = target[1]
        return p.motor_command_all('velocity', values)

    def handle_twist(self, v: float, omega: float, now: float) -> bool:
        """A new ``cmd_vel``; a non-finite one is refused (counted) and leaves the target unchanged."""
        if not (math.isfinite(v) and math.isfinite(omega)):
            self.stats.count('invalid_commands')
            return False
        self.stats.count('commands')
        self.target = self.wheel_pulses(v, omega)
        self.last_command_time = now
        self.watchdog_active = False
        self._send_target(now)
        return True

    def _send_target(self, now: float):
        self.link.send(self.velocity_frame(self.target), now)
        self._last_sent = now
        self.stats.count('velocity_frames')

    def _run_watchdog(self, now: float):
        if (
            not self.watchdog_active
            and self.last_command_time is not None
            and now - self.last_command_time > self.settings.cmd_vel_timeout
        ):
            self.watchdog_active = True
            self.stats.count('watchdog_trips')
            self.target = (0, 0)
            self._send_target(now)
        elif now - self._last_sent >= self.settings.command_period and self.link.up:
            self._send_target(now)

    def farewell_frames(self) -> list[bytes]:
        """§8 step 6: zero velocity, suspend both wheels, stop the streams."""
        frames = [self.velocity_frame((0, 0))]
        frames += [
            p.enable_channel(ch, False) for ch in (self.config.left_motor_channel, self.config.right_motor_channel)
        ]
        frames += [p.stream_request(did, 0) for did in self.link.streams]
        return frames

    def shutdown(self):
        self.target = (0, 0)
        self.link.close(self.farewell_frames())

    # ------------------------------------------------------------------ readings
    def update(self, now: float) -> DriverUpdate:
        out = DriverUpdate()
        for packet in self.link.poll(now):
            try:
                record = parse_robot_packet(packet)
            except p.ProtocolError:
                # CRC-valid but not a packet of its DID (wrong length, unknown DID): counted, not used
                self.stats.count('undecodable_packets')
                self.undecodable_dids[packet.did] += 1
                continue
            if isinstance(record, MotorSensorData):
                self.stats.count('motor_packets')
                state = self.odometry.update(record, now)
                if state is not None:
                    self._latest_motor = record
                    out.odometry = state
            elif isinstance(record, StandardSensorData):
                self.stats.count('standard_packets')
                self._standard = record
                out.ranges = self._merge(out.ranges, self._standard_ranges(record))
                out.power = self.power = self._power(record)
            elif isinstance(record, CustomSensorData):
                self.stats.count('custom_packets')
                self._custom = record
                out.ranges = self._merge(out.ranges, self._custom_ranges(record))
            elif isinstance(record, RobotSystemPacket):
                self.system_packets[record.code] += 1
        for _t, event in self.link.pop_events():
            out.events.append(event)
            if event == 'down':
                self.odometry.reset_encoders()  # the robot may come back with fresh registers
        self._run_watchdog(now)
        return out

    @staticmethod
    def _merge(old: list, new: list) -> list:
        frames = {r.frame_id for r in new}
        return [r for r in old if r.frame_id not in frames] + new

    def _reading(self, spec, distance: float) -> RangeReading:
        return RangeReading(
            spec.frame_id, spec.radiation_type, distance, spec.min_range, spec.max_range, spec.field_of_view
        )

    def _ir(self, index: int, ad) -> RangeReading:
        spec = self._ir_specs[index]
        return self._reading(
            spec, conv.ir_ad_to_range(ad, spec.min_range, spec.max_range, full_scale=self.settings.ir_full_scale)
        )

    def _standard_ranges(self, std: StandardSensorData) -> list:
        out = []
        if self._ir_specs:
            out.append(self._ir(0, ir_ad_values(std, None)[0]))
        for spec, cm in zip(self._sonar_specs, sonar_cm_values(std)):
            out.append(self._reading(spec, conv.sonar_cm_to_range(cm, spec.min_range, spec.max_range)))
        return out

    def _custom_ranges(self, custom: CustomSensorData) -> list:
        values = ir_ad_values(None, custom)
        return [self._ir(i, values[i]) for i in range(1, min(len(values), len(self._ir_specs)))]

    def _power(self, std: StandardSensorData) -> PowerReading:
        currents: tuple[float, ...] = (0.0, 0.0)
        if self._latest_motor is not None:
            currents = tuple(
                conv.current_ad_to_amps(self._latest_motor.current[ch])
                for ch in (self.config.left_motor_channel, self.config.right_motor_channel)
            )
        return PowerReading(
            motor_voltage=conv.ad_to_voltage(std.motor_battery, self.settings.motor_voltage_scale),
            board_voltage=conv.ad_to_voltage(std.board_battery, conv.BOARD_VOLTAGE_SCALE),
            servo_voltage=conv.ad_to_voltage(std.servo_battery, conv.SERVO_VOLTAGE_SCALE),
            motor_currents=currents,
            ambient_temperature=conv.ambient_ad_to_celsius(std.temperature),
            driver_temperatures=tuple(conv.overheat_ad_to_celsius(a) for a in std.overheat),
        )

    # ------------------------------------------------------------------ diagnostics
    def packet_rates(self, now: float) -> dict:
        """Decoded packets per second by stream since the previous call."""
        names = ('motor', 'standard', 'custom')
        counts = {name: self.stats[f'{name}_packets'] for name in names}
        previous, then = getattr(self, '_rate_base', (None, None))
        self._rate_base = (counts, now)
        if previous is None or then is None or now <= then:
            return {name: 0.0 for name in names}
        return {name: (counts[name] - previous[name]) / (now - then) for name in names}

    def diagnostics(self, now: float | None = None) -> tuple:
        """(level 'OK'|'WARN'|'ERROR', message, {key: value}) for /diagnostics; with ``now``, the
        packet rates since the previous call are included."""
        link, dec = self.link, self.link.decoder
        values = {
            'link_state': link.state.value,
            'robot': f'{link.robot_ip}:{link.robot_port}',
            'packets_ok': dec.packets,
            **{key: dec.counters[reason] for key, reason in DECODER_DIAGNOSTICS.items()},
            'rejected_bytes': dec.rejected_bytes,
            **{key: link.stats[name] for key, name in LINK_DIAGNOSTICS.items()},
            **self.stats.snapshot(),
            'encoder_jumps_rejected': self.odometry.rejected,
            'odometry_resyncs': self.odometry.resyncs,
            'velocity_target_pulses': f'{self.target[0]},{self.target[1]}',
            'cmd_vel_timeout_s': self.settings.cmd_vel_timeout,
        }
        if self.power is not None:
            pw = self.power
            values.update(
                {
                    'motor_voltage_v': round(pw.motor_voltage, 2),
                    'board_voltage_v': round(pw.board_voltage, 2),
                    'servo_voltage_v': round(pw.servo_voltage, 2),
                    'motor_current_a': ','.join(f'{a:.2f}' for a in pw.motor_currents),
                    'ambient_temperature_c': round(pw.ambient_temperature, 1),
                    'driver_temperature_c': ','.join(f'{c:.1f}' for c in pw.driver_temperatures),
                }
            )
        if now is not None:
            values.update({f'{name}_rate_hz': round(rate, 2) for name, rate in self.packet_rates(now).items()})
        if link.state != LinkState.UP:
            return 'ERROR', f'link {link.state.value}: no data from {link.robot_ip}:{link.robot_port}', values
        if self.watchdog_active and self.stats['commands']:
            return 'OK', 'link up; cmd_vel idle, wheels held at zero by the watchdog', values
        return 'OK', 'link up', values
