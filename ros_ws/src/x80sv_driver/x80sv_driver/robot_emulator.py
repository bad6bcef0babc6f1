"""The PMS5005 behind the WiFi module, as a state machine over the quad_sim ground robot (spec §8).

No sockets here: :meth:`EmulatedPMS5005.receive` takes host bytes and returns reply frames,
:meth:`step` advances the physics (``quad_sim.ground_sim.GroundRobotSim``) and
:meth:`stream_packets` returns the sensor frames due at the robot's streaming rate.

Behaviour (spec §4, §5, §7; *emulator choices* in italics):

* channel state {enabled, mode, sensor usage, PID, polarity, target}; motion commands enable
  their channel (§4.3). ``strict_modes``: a motion command whose kind differs from the channel's
  control mode is ignored and counted (the manual's boot default is PWM mode); *default off*:
  the command switches the mode, as Dr Robot's own X80 node evidently relies on.
* each wheel channel runs the board's closed loop of :mod:`x80sv_driver.wheel_servo` every
  ``BOARD_PERIOD`` (2 ms) on its encoder count: velocity mode = velocity PID on the encoder speed
  (pulses/s) with the host-set velocity gains, position mode = position PID with the position
  gains, PWM mode = open loop; the PWM output drives a first-order DC-motor model (current
  limit = the robot's acceleration limit) whose speed is the wheel-speed target of the
  simulator, one simulator step at a time; the motor state is read back from the simulator, so
  wall contact stalls the motor.
* velocity targets are encoder pulses/s in the motor's sense; the left/right channel and sign come
  from the robot config; *timed commands ramp the velocity reference linearly to the target over
  the time given*; position targets are absolute register counts, *a timed one moves the
  reference linearly to it in the time given*; polarity −1 inverts velocity and PWM commands;
  a suspended channel drives 0 % (PWM all low, §4.3) and brakes to rest; suspend, a mode change
  and the watchdog drop the target to the mode's stop value (position mode: hold the count).
* encoders are the sim's counts in the motor's sense modulo ``encoder_wrap``, |speed| and
  direction bits (§5.1).
* boot PID gains: velocity = what x80sv_driver sends at connect (15, 0, 0), position = the
  manual's factory (50, 5, 0) (spec §4.4); the host's DID 7 gains replace them per channel.
* streams 123/124/125 run continuously from boot (§4.2); LEN 0 → continuous, 0 → stop,
  n → n packets, 255 → continuous; 127 applies to all three.
* a host ``FF [00]`` ping is answered with ``FF [01]``; a host ACK is not answered (§8.6).
* ``command_timeout`` (*off by default*; none is documented, §7): stop the wheels after that
  long without host traffic.
* protocol errors (decoder rejections, malformed commands) are counted by reason.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field

from . import conversions as conv
from . import protocol as p
from .framing import StreamDecoder
from .sensor_layout import IR_CUSTOM_CHANNELS, split_ir_ad
from .sensor_packets import CustomSensorData, MotorSensorData, RobotSystemPacket, StandardSensorData
from .wheel_servo import (
    BOARD_PERIOD,
    DEFAULT_POSITION_PID,
    DEFAULT_VELOCITY_PID,
    PWM_NEUTRAL,
    Gains,
    MotorModel,
    WheelServo,
    duty_from_pwm,
)

CONTINUOUS = None


def _terms(gains) -> dict:
    return {1: gains[0], 2: gains[1], 3: gains[2]}


@dataclass
class Channel:
    enabled: bool = False
    mode: p.ControlMode = p.ControlMode.PWM
    usage: p.SensorUsage = p.SensorUsage.SINGLE_POT
    polarity: int = 1
    pid: dict = field(
        default_factory=lambda: {'position': _terms(DEFAULT_POSITION_PID), 'velocity': _terms(DEFAULT_VELOCITY_PID)}
    )
    target: int = PWM_NEUTRAL  # pulses/s (velocity), count (position) or PWM value (boot: PWM stop)
    ramp_from: float = 0.0  # timed velocity: linear ramp from here …
    ramp_start: float = 0.0
    ramp_time: float = 0.0  # … over this many seconds (0: step)
    position_deadline: float | None = None
    position_start: float = 0.0  # time the position command arrived …
    position_start_count: int = 0  # … and the unwrapped count (motor sense) then
    position_travel: int = 0  # signed pulses from there to the target (shortest way)

    def gains(self, loop: str) -> Gains:
        return Gains.from_terms(self.pid[loop])

    def stop_value(self) -> int:
        """The target that stops this channel in its mode."""
        return PWM_NEUTRAL if self.mode == p.ControlMode.PWM else 0


@dataclass
class Stream:
    remaining: int | None = CONTINUOUS  # None = continuous, 0 = stopped


@dataclass
class SupplyState:
    """Fixed readings of the supply monitors and thermometers (spec vector N)."""

    board_volts: float = 8.0
    motor_volts: float = 20.0
    servo_volts: float = 7.9
    reference_ad: int = 2730
    pot_supply_ad: int = 2730
    ambient_celsius: float = 21.4
    driver_celsius: float = 55.0


class EmulatedPMS5005:
    """Robot-side protocol state machine driving a :class:`quad_sim.ground_sim.GroundRobotSim`."""

    def __init__(
        self,
        sim,
        strict_modes: bool = False,
        command_timeout: float | None = None,
        set_bit_is_positive: bool = True,
        supplies: SupplyState | None = None,
        interpolate_encoder: bool = True,
    ):
        """``interpolate_encoder``: the wheel loops see the edge-timed (sub-count) encoder position;
        False: whole counts (see :mod:`x80sv_driver.wheel_servo`)."""
        self.sim = sim
        self.config = sim.config
        self.strict_modes = strict_modes
        self.command_timeout = command_timeout
        self.set_bit_is_positive = set_bit_is_positive
        self.interpolate_encoder = interpolate_encoder
        self.supplies = supplies or SupplyState()
        self.channels = [Channel() for _ in range(p.CHANNELS)]
        self.servos = [0] * p.CHANNELS
        self.servo_enabled = [False] * p.CHANNELS
        self.digital_outputs = 0
        self.streams: dict[int, Stream] = {
            did: Stream() for did in (p.DID.MOTOR_SENSOR, p.DID.STANDARD_SENSOR, p.DID.CUSTOM_SENSOR)
        }
        self.decoder = StreamDecoder(accept_rids={p.RID_PMS5005})
        self.errors: Counter = Counter()
        self.commands: Counter = Counter()
        self.last_host_time: float | None = None
        self.watchdog_stops = 0
        self.events: list[str] = []  # human-readable state changes, for the emulator's log
        self.last_error = ''  # text of the latest malformed command
        self._now = sim.time
        self._counts_per_rev = self.config.encoder_counts_per_rev
        self._wrap = self.config.encoder_wrap
        self._wheel_channels = (self.config.left_motor_channel, self.config.right_motor_channel)
        self._wheel_signs = (self.config.left_motor_sign, self.config.right_motor_sign)
        self._max_pulses = self.config.max_wheel_angular_speed * self._counts_per_rev / (2 * math.pi)
        self.motor = MotorModel(
            no_load_speed=self.config.max_wheel_angular_speed,
            max_acceleration=self.config.max_wheel_angular_acceleration,
        )
        self.wheel_loops = [WheelServo(BOARD_PERIOD) for _ in self._wheel_channels]
        self._gains: list[tuple | None] = [None, None]  # cached (velocity, position) Gains per wheel
        self._next_tick = self._now

    # ------------------------------------------------------------------ host → robot
    @property
    def protocol_errors(self) -> dict:
        """Every rejection so far: decoder reasons (garbage, bad CRC, ...) and malformed commands."""
        out = {k: v for k, v in self.decoder.counters.items() if v}
        out.update(self.errors)
        return out

    def receive(self, data: bytes) -> list[bytes]:
        """Bytes of one host datagram, at the emulator's own time; returns the immediate replies."""
        now = self._now
        self.last_host_time = now
        replies = []
        for packet in self.decoder.feed(data):
            try:
                cmd = p.parse_command(packet)
            except p.ProtocolError as exc:
                self.errors[f'malformed_did_{packet.did}'] += 1
                self.last_error = str(exc)
                continue
            self.commands[type(cmd).__name__] += 1
            replies += self._execute(cmd, now)
        return replies

    def _execute(self, cmd, now: float) -> list[bytes]:
        if isinstance(cmd, p.SystemCommand):
            if cmd.code == p.SystemCode.PING:
                return [RobotSystemPacket(p.SystemCode.ACK).encode()]
            return []
        if isinstance(cmd, p.StreamRequest):
            dids = list(self.streams) if cmd.did == p.DID.ALL_SENSOR else [cmd.did]
            count = CONTINUOUS if cmd.count in (None, 255) else cmd.count
            for did in dids:
                if self.streams[did].remaining != count:
                    state = {None: 'continuous', 0: 'stopped'}.get(count, f'{count} packets')
                    self.events.append(f'stream {p.DID(did).name.lower()}: {state}')
                self.streams[did].remaining = count
            return []
        if isinstance(cmd, p.EnableCommand):
            if cmd.is_servo:
                self.servo_enabled[cmd.channel - p.SERVO_ENABLE_OFFSET] = cmd.enable
            else:
                ch = self.channels[cmd.channel]
                if ch.enabled != cmd.enable:
                    self.events.append(f'motor channel {cmd.channel} {"resumed" if cmd.enable else "suspended"}')
                ch.enabled = cmd.enable
                if not cmd.enable:
                    self._hold(cmd.channel)
            return []
        if isinstance(cmd, p.PolarityCommand):
            self.channels[cmd.channel].polarity = cmd.polarity
        elif isinstance(cmd, p.PidCommand):
            self.channels[cmd.channel].pid[cmd.loop].update(dict(cmd.gains))
            self._gains = [None, None]
        elif isinstance(cmd, p.SensorUsageCommand):
            if cmd.usage == p.SensorUsage.ENCODER and cmd.channel not in (0, 1):
                self.errors['encoder_usage_on_channel_without_encoder'] += 1
            else:
                self.channels[cmd.channel].usage = cmd.usage
        elif isinstance(cmd, p.ControlModeCommand):
            if self.channels[cmd.channel].mode != cmd.mode:
                self.channels[cmd.channel].mode = cmd.mode
                self._hold(cmd.channel)
        elif isinstance(cmd, p.MotionCommand):
            self._motion(cmd.kind, cmd.channel, cmd.value, cmd.time_ms, now)
        elif isinstance(cmd, p.MotionCommandAll):
            before = self._wheels_commanded()
            for channel, value in enumerate(cmd.values):
                if value is not None:
                    self._motion(cmd.kind, channel, value, cmd.time_ms, now)
            if before and not self._wheels_commanded():
                self.events.append(f'wheels commanded to stop ({cmd.kind} 0)')
        elif isinstance(cmd, p.CustomIOCommand):
            self.digital_outputs = cmd.bits
        # bumper protection, friction compensation and LCD frames have no effect on an X80SV
        return []

    def _motion(self, kind: str, channel: int, value: int, time_ms, now: float):
        if kind == 'servo':
            self.servos[channel] = value
            return
        ch = self.channels[channel]
        mode = {'pwm': p.ControlMode.PWM, 'position': p.ControlMode.POSITION, 'velocity': p.ControlMode.VELOCITY}[kind]
        if ch.mode != mode:
            if self.strict_modes:
                self.errors[f'{kind}_command_in_{ch.mode.name.lower()}_mode'] += 1
                return
            ch.mode = mode
            self._hold(channel)
        if mode != p.ControlMode.PWM and ch.usage != p.SensorUsage.ENCODER and self.strict_modes:
            self.errors[f'{kind}_command_without_encoder'] += 1
            return
        ch.enabled = True
        if mode == p.ControlMode.VELOCITY:
            ch.ramp_from = self._current_velocity_target(ch, now)
            ch.ramp_start = now
            ch.ramp_time = (time_ms or 0) / 1000.0
        elif mode == p.ControlMode.POSITION:
            ch.position_deadline = now + time_ms / 1000.0 if time_ms else None
            ch.position_start = now
            if channel in self._wheel_channels:
                index = self._wheel_channels.index(channel)
                register = self.encoder_registers()[index]
                ch.position_start_count = self._motor_counts()[index]
                ch.position_travel = conv.encoder_delta(value, register, self._wrap)
        ch.target = value

    def _wheels_commanded(self) -> bool:
        """Whether a wheel channel has a target other than its mode's stop value."""
        return any(self.channels[c].target != self.channels[c].stop_value() for c in self._wheel_channels)

    def _hold(self, channel: int):
        """Drop the channel's target (suspend, mode change, watchdog) and clear its loop."""
        ch = self.channels[channel]
        ch.target, ch.ramp_time = ch.stop_value(), 0.0
        if ch.mode == p.ControlMode.POSITION and channel in self._wheel_channels:
            index = self._wheel_channels.index(channel)  # hold where the wheel is
            ch.target = self.encoder_registers()[index]
            ch.position_start_count, ch.position_travel, ch.position_deadline = self._motor_counts()[index], 0, None
        if channel in self._wheel_channels:
            self.wheel_loops[self._wheel_channels.index(channel)].reset()

    # ------------------------------------------------------------------ physics
    def _current_velocity_target(self, ch: Channel, now: float) -> float:
        if ch.mode != p.ControlMode.VELOCITY or not ch.enabled:
            return 0.0
        if ch.ramp_time <= 0.0 or now >= ch.ramp_start + ch.ramp_time:
            return float(ch.target)
        frac = (now - ch.ramp_start) / ch.ramp_time
        return ch.ramp_from + frac * (ch.target - ch.ramp_from)

    def _position_reference(self, ch: Channel, now: float) -> float:
        """Unwrapped count (motor sense) the position loop aims at now: the target, or for a timed
        command the point of the linear trajectory to it (§4.5)."""
        if ch.position_deadline is None or now >= ch.position_deadline:
            frac = 1.0
        else:
            frac = (now - ch.position_start) / (ch.position_deadline - ch.position_start)
        return ch.position_start_count + frac * ch.position_travel

    def _motor_pulses_per_second(self, channel: int, now: float) -> float:
        """Speed the channel's setpoint asks for, in the motor's sense [pulses/s]: the (ramped)
        velocity reference, the slope of a timed position trajectory (0 once it ends or untimed),
        or the steady speed of the PWM duty. The wheel follows it through the loop and motor."""
        ch = self.channels[channel]
        if not ch.enabled:
            return 0.0
        if ch.mode == p.ControlMode.VELOCITY:
            return ch.polarity * self._current_velocity_target(ch, now)
        if ch.mode == p.ControlMode.PWM:
            return ch.polarity * duty_from_pwm(ch.target) * self._max_pulses
        if ch.position_deadline is not None and now < ch.position_deadline:
            return ch.position_travel / (ch.position_deadline - ch.position_start)
        return 0.0

    def _motor_counts(self) -> tuple:
        """Unwrapped encoder counts of the left and right wheels in the motor's sense."""
        return tuple(sign * count for sign, count in zip(self._wheel_signs, self.sim.encoder_counts))

    def _watchdog(self, now: float):
        stale = (
            self.command_timeout is not None
            and self.last_host_time is not None
            and now - self.last_host_time > self.command_timeout
        )
        if stale and any(
            self.channels[c].enabled
            and self.channels[c].target != self.channels[c].stop_value()
            and self.channels[c].mode != p.ControlMode.POSITION
            for c in self._wheel_channels
        ):
            self.watchdog_stops += 1
            for c in self._wheel_channels:
                self._hold(c)

    def _encoder_positions(self) -> tuple:
        """Encoder positions the loop sees [pulses, motor sense, unwrapped]: edge-timed, i.e.
        interpolated between counts (*emulator choice*, see :mod:`x80sv_driver.wheel_servo`)."""
        if not self.interpolate_encoder:
            return self._motor_counts()
        scale = self._counts_per_rev / (2 * math.pi)
        return tuple(sign * angle * scale for sign, angle in zip(self._wheel_signs, self.sim.wheel_angles))

    def _board_tick(self, now: float):
        """One PID period of the board: every wheel channel's loop computes its PWM output."""
        counts = self._encoder_positions()
        speeds = self.sim.wheel_speeds
        for index, (channel, loop) in enumerate(zip(self._wheel_channels, self.wheel_loops)):
            ch = self.channels[channel]
            low, high = self.motor.duty_limits(self._wheel_signs[index] * speeds[index])
            limits = (low * (PWM_NEUTRAL + 1), high * (PWM_NEUTRAL + 1))
            gains = self._gains[index]
            if gains is None:
                gains = self._gains[index] = (ch.gains('velocity'), ch.gains('position'))
            if not ch.enabled:
                loop.idle(counts[index])
            elif ch.mode == p.ControlMode.VELOCITY:
                reference = ch.polarity * self._current_velocity_target(ch, now)
                loop.velocity(gains[0], reference, counts[index], limits)
            elif ch.mode == p.ControlMode.POSITION:
                error = self._position_reference(ch, now) - counts[index]
                loop.position(gains[1], error, counts[index], limits)
            else:
                loop.pwm(PWM_NEUTRAL + ch.polarity * (ch.target - PWM_NEUTRAL), counts[index])

    def _drive_motors(self, h: float):
        """The motors under the held PWM outputs for ``h`` s → the simulator's wheel-speed targets."""
        speeds = self.sim.wheel_speeds
        target = [
            sign * self.motor.next_speed(sign * speed, duty_from_pwm(loop.output), h)
            for sign, speed, loop in zip(self._wheel_signs, speeds, self.wheel_loops)
        ]
        self.sim.set_wheel_speed_targets(target[0], target[1])

    def step(self, dt: float):
        """Advance the board and the physics by ``dt`` s: a board tick every ``BOARD_PERIOD``, the
        motors and the simulator one simulator step at a time (a shorter last step if needed)."""
        remaining = dt
        while remaining > 1e-12:
            if self._now >= self._next_tick - 1e-9:
                self._watchdog(self._now)
                self._board_tick(self._now)
                self._next_tick = max(self._next_tick + BOARD_PERIOD, self._now + 0.5 * BOARD_PERIOD)
            h = min(self.sim.step, remaining, max(self._next_tick - self._now, 1e-9))
            self._drive_motors(h)
            self.sim.advance(h)
            self._now += h
            remaining -= h

    def pwm_outputs(self) -> tuple:
        """PWM outputs (0…32767) the board currently applies to the left and right motors."""
        return tuple(loop.output for loop in self.wheel_loops)

    @property
    def now(self) -> float:
        return self._now

    # ------------------------------------------------------------------ robot → host
    def encoder_registers(self) -> tuple:
        """Position registers of the left and right encoders (motor sense, modulo the wrap)."""
        counts = self.sim.encoder_counts
        return tuple((sign * count) % self._wrap for sign, count in zip(self._wheel_signs, counts))

    def motor_packet(self) -> bytes:
        registers = [0, 0]
        speeds = [0, 0]
        n = self._counts_per_rev
        for index, (channel, sign) in enumerate(zip(self._wheel_channels, self._wheel_signs)):
            if channel in (0, 1):
                registers[channel] = self.encoder_registers()[index]
                speeds[channel] = sign * conv.radians_to_counts(self.sim.wheel_speeds[index], n)
        currents = [0] * 6
        for index, channel in enumerate(self._wheel_channels):
            # emulator approximation: 0.1 A idle plus 0.25 A per rad/s of wheel speed
            currents[channel] = conv.amps_to_current_ad(0.1 + 0.25 * abs(self.sim.wheel_speeds[index]))
        return MotorSensorData(
            potentiometer=(2048,) * 6,
            current=tuple(currents),
            encoder_position=tuple(registers),
            encoder_speed=tuple(min(0xFFFF, int(round(abs(s)))) for s in speeds),
            direction=conv.direction_bits(speeds, self.set_bit_is_positive),
        ).encode()

    def _ranges(self):
        readings = self.sim.range_readings()
        ir = [readings[s.frame_id] for s in self.config.ir_sensors]
        sonar = [readings[s.frame_id] for s in self.config.sonar_sensors]
        return ir, sonar

    def sensor_frames(self, ir=None, sonar=None) -> tuple:
        """(standard packet, custom packet) from the current range readings."""
        if ir is None or sonar is None:
            ir, sonar = self._ranges()
        std_ir, custom_ir = split_ir_ad([conv.ir_range_to_ad(d) for d in ir])
        sonar_cm = [conv.sonar_range_to_cm(d) for d in sonar][:6]
        sonar_cm += [0] * (6 - len(sonar_cm))  # channels without a sonar read 0
        s = self.supplies
        standard = StandardSensorData(
            sonar=tuple(sonar_cm),
            human=(2047, 2047, 2047, 2047),
            tilt=(2048, 2048),
            overheat=(conv.celsius_to_overheat_ad(s.driver_celsius),) * 2,
            temperature=conv.celsius_to_ambient_ad(s.ambient_celsius),
            ir_range=std_ir,
            ir_code=(0, 0, 0, 0),
            board_battery=conv.voltage_to_ad(s.board_volts, conv.BOARD_VOLTAGE_SCALE),
            motor_battery=conv.voltage_to_ad(s.motor_volts, conv.MOTOR_VOLTAGE_SCALE),
            servo_battery=conv.voltage_to_ad(s.servo_volts, conv.SERVO_VOLTAGE_SCALE),
            reference_voltage=s.reference_ad,
            potentiometer_voltage=s.pot_supply_ad,
        )
        ad = [3640, 3412] + [0] * 6  # AD1/AD2 battery monitors (vector O)
        for channel in IR_CUSTOM_CHANNELS:
            ad[channel] = custom_ir.get(channel, 0)
        custom = CustomSensorData(ad=tuple(ad), digital_inputs=0xFF)
        return standard.encode(), custom.encode()

    def stream_packets(self) -> list[bytes]:
        """The frames of one streaming period, for every stream still running."""
        due = [did for did, stream in self.streams.items() if stream.remaining != 0]
        frames = []
        if p.DID.MOTOR_SENSOR in due:
            frames.append(self.motor_packet())
        if p.DID.STANDARD_SENSOR in due or p.DID.CUSTOM_SENSOR in due:
            standard, custom = self.sensor_frames()
            if p.DID.STANDARD_SENSOR in due:
                frames.append(standard)
            if p.DID.CUSTOM_SENSOR in due:
                frames.append(custom)
        for did in due:
            stream = self.streams[did]
            if stream.remaining is not None:
                stream.remaining -= 1
        return frames
