"""PMS5005 frame format, CRC and every host→robot command (docs/protocols/x80sv_pms5005.md §2–§4).

A frame is ``5E 02 | RID | reserved | DID | LEN | DATA[LEN] | CRC | 5E 0D`` (§2.1); the CRC is
CRC-8/MAXIM over RID … DATA (§2.3). All integers are little-endian. This module builds every
command the spec lists and parses received commands back into typed records (what the emulator
executes), so that ``parse_command(build(x))`` round-trips.
"""

from __future__ import annotations

import struct
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from enum import IntEnum
from typing import Any

STX = b'\x5e\x02'
ETX = b'\x5e\x0d'
HEADER_SIZE = 6  # STX0 STX1 RID reserved DID LEN
OVERHEAD = 9  # header + CRC + ETX0 ETX1
MAX_DATA = 255

RID_HOST = 0x00  # robot → host
RID_PMS5005 = 0x01  # host → motion/sensing board
RID_PMB5010 = 0x08  # host → multimedia board

NO_CONTROL = -32768  # "leave this channel alone" in all-channel commands (§4)
TIME_FLAG = 0x1C  # constant between value and time in timed single-channel commands (§4.5)
CHANNELS = 6  # DC motor channels and servo channels
SERVO_ENABLE_OFFSET = 6  # DID 30 channel 6…11 = servo 0…5 (§4.3)


class DID(IntEnum):
    MOTOR_POSITION = 3
    MOTOR_POSITION_ALL = 4
    MOTOR_PWM = 5
    MOTOR_PWM_ALL = 6
    PARAMETER_SET = 7
    CUSTOM_IO = 22
    LCD = 23
    MOTOR_VELOCITY = 26
    MOTOR_VELOCITY_ALL = 27
    SERVO = 28
    SERVO_ALL = 29
    ENABLE = 30
    FRICTION_COMPENSATION = 31
    MOTOR_SENSOR = 123
    CUSTOM_SENSOR = 124
    STANDARD_SENSOR = 125
    ALL_SENSOR = 127
    SYSTEM = 255


class SystemCode(IntEnum):
    """DATA byte of a DID 255 system packet (§4.1, §5.4)."""

    PING = 0
    ACK = 1
    URGENT_DATA = 2
    SKIP_PACKET = 3


class ParameterSub(IntEnum):
    """DATA[0] of a DID 7 parameter-set packet (§4.4)."""

    POLARITY = 0x06
    POSITION_PID = 0x07
    VELOCITY_PID = 0x08
    SENSOR_USAGE = 0x0D
    CONTROL_MODE = 0x0E
    BUMPER_PROTECTION = 0x13


class SensorUsage(IntEnum):
    SINGLE_POT = 0
    DUAL_POT = 1
    ENCODER = 2


class ControlMode(IntEnum):
    PWM = 0
    POSITION = 1
    VELOCITY = 2


class PidTerm(IntEnum):
    KP = 1
    KD = 2
    KI = 3


STREAM_DIDS = (DID.MOTOR_SENSOR, DID.CUSTOM_SENSOR, DID.STANDARD_SENSOR, DID.ALL_SENSOR)
SINGLE_MOTION: dict[int, str] = {
    DID.MOTOR_POSITION: 'position',
    DID.MOTOR_PWM: 'pwm',
    DID.MOTOR_VELOCITY: 'velocity',
    DID.SERVO: 'servo',
}
ALL_MOTION: dict[int, str] = {
    DID.MOTOR_POSITION_ALL: 'position',
    DID.MOTOR_PWM_ALL: 'pwm',
    DID.MOTOR_VELOCITY_ALL: 'velocity',
    DID.SERVO_ALL: 'servo',
}
_SINGLE_DID = {kind: did for did, kind in SINGLE_MOTION.items()}
_ALL_DID = {kind: did for did, kind in ALL_MOTION.items()}


class ProtocolError(ValueError):
    """A frame or command that violates the spec (wrong length, value out of range, ...)."""


def _crc_table() -> bytes:
    table = bytearray(256)
    for value in range(256):
        crc = value
        for _ in range(8):
            crc = (crc >> 1) ^ 0x8C if crc & 1 else crc >> 1
        table[value] = crc
    return bytes(table)


CRC_TABLE = _crc_table()


def crc8(data: bytes) -> int:
    """CRC-8/MAXIM (reflected poly 0x31 → 0x8C, init 0, no final XOR), §2.3."""
    crc = 0
    table = CRC_TABLE
    for byte in data:
        crc = table[crc ^ byte]
    return crc


def crc8_bitwise(data: bytes) -> int:
    """The shift-register form of §2.3, kept as an independent oracle for the table form."""
    reg = 0
    for b in data:
        for _ in range(8):
            feedback = (b ^ reg) & 1
            reg >>= 1
            if feedback:
                reg ^= 0x8C
            b >>= 1
    return reg


@dataclass(frozen=True)
class Packet:
    """One verified frame: destination RID, DID and the DATA bytes."""

    rid: int
    did: int
    data: bytes
    reserved: int = 0

    def encode(self) -> bytes:
        return encode_frame(self.did, self.data, rid=self.rid, reserved=self.reserved)


def encode_frame(did: int, data: bytes = b'', rid: int = RID_PMS5005, reserved: int = 0) -> bytes:
    """Frame ``data`` (§2.1): LEN counts DATA only; CRC over RID … last DATA byte."""
    if len(data) > MAX_DATA:
        raise ProtocolError(f'DATA is {len(data)} bytes, at most {MAX_DATA} fit in a frame')
    for name, value in (('rid', rid), ('reserved', reserved), ('did', did)):
        if not 0 <= value <= 0xFF:
            raise ProtocolError(f'{name} {value} is not a byte')
    body = bytes((rid, reserved, did, len(data))) + bytes(data)
    return STX + body + bytes((crc8(body),)) + ETX


# ----------------------------------------------------------------------------- value checks


def _s16(value: int, name: str, allow_no_control: bool = False) -> int:
    value = int(value)
    low = -32768 if allow_no_control else -32767
    if not low <= value <= 32767:
        raise ProtocolError(f'{name} {value} outside {low}…32767')
    return value


def _u16(value: int, name: str) -> int:
    value = int(value)
    if not 0 <= value <= 0xFFFF:
        raise ProtocolError(f'{name} {value} outside 0…65535')
    return value


def _channel(channel: int, count: int = CHANNELS) -> int:
    channel = int(channel)
    if not 0 <= channel < count:
        raise ProtocolError(f'channel {channel} outside 0…{count - 1}')
    return channel


# ----------------------------------------------------------------------------- command builders


def system_packet(code: int, rid: int = RID_PMS5005) -> bytes:
    """DID 255 with one data byte: host ACK/PING (rid 1) or robot system packet (rid 0), §4.1/§5.4."""
    return encode_frame(DID.SYSTEM, bytes((int(code) & 0xFF,)), rid=rid)


def ack(rid: int = RID_PMS5005) -> bytes:
    """``FF [01]``: the handshake and heartbeat the host sends (vector A; vector B with rid 0)."""
    return system_packet(SystemCode.ACK, rid)


def ping(rid: int = RID_PMS5005) -> bytes:
    """``FF [00]``: the AvatarX80H ping; the robot answers with ``FF [01]`` (§4.1, §8)."""
    return system_packet(SystemCode.PING, rid)


def stream_request(did: int, count: int | None = None) -> bytes:
    """Sensor-stream request (§4.2). ``None`` → LEN 0 (continuous), 0 → stop, 1…255 → that many."""
    if did not in STREAM_DIDS:
        raise ProtocolError(f'DID {did} is not a sensor stream')
    if count is None:
        return encode_frame(did)
    if not 0 <= int(count) <= 255:
        raise ProtocolError(f'packet count {count} outside 0…255')
    return encode_frame(did, bytes((int(count),)))


def enable_channel(channel: int, enable: bool = True) -> bytes:
    """DID 30 ``[flag, channel]``: resume (1) or suspend (0) DC motor 0…5 (§4.3)."""
    return encode_frame(DID.ENABLE, bytes((1 if enable else 0, _channel(channel))))


def enable_servo(servo: int, enable: bool = True) -> bytes:
    """DID 30 with channel 6 + servo (§4.3)."""
    return encode_frame(DID.ENABLE, bytes((1 if enable else 0, SERVO_ENABLE_OFFSET + _channel(servo))))


def set_polarity(channel: int, polarity: int) -> bytes:
    if polarity not in (1, -1):
        raise ProtocolError(f'polarity must be +1 or -1, got {polarity}')
    return encode_frame(
        DID.PARAMETER_SET, bytes((ParameterSub.POLARITY, _channel(channel), 0x01 if polarity > 0 else 0xFF))
    )


def set_pid(loop: str, channel: int, kp: int, kd: int, ki: int) -> bytes:
    """Position or velocity PID, 3-pair form (LEN 11, vector J). ``ki`` is the firmware's Ki_x100."""
    sub = _pid_sub(loop)
    return encode_frame(
        DID.PARAMETER_SET,
        struct.pack(
            '<BBBHBHBH',
            sub,
            _channel(channel),
            PidTerm.KP,
            _u16(kp, 'Kp'),
            PidTerm.KD,
            _u16(kd, 'Kd'),
            PidTerm.KI,
            _u16(ki, 'Ki'),
        ),
    )


def set_pid_term(loop: str, channel: int, term: int, value: int) -> bytes:
    """One PID term per packet (LEN 5), the DrRobotSDK form (§4.4)."""
    if term not in tuple(PidTerm):
        raise ProtocolError(f'PID term id {term} is not 1 (Kp), 2 (Kd) or 3 (Ki)')
    return encode_frame(
        DID.PARAMETER_SET, struct.pack('<BBBH', _pid_sub(loop), _channel(channel), term, _u16(value, 'gain'))
    )


def _pid_sub(loop: str) -> int:
    if loop == 'position':
        return ParameterSub.POSITION_PID
    if loop == 'velocity':
        return ParameterSub.VELOCITY_PID
    raise ProtocolError(f'PID loop must be "position" or "velocity", got {loop!r}')


def set_sensor_usage(channel: int, usage: int) -> bytes:
    usage = SensorUsage(usage)
    return encode_frame(DID.PARAMETER_SET, bytes((ParameterSub.SENSOR_USAGE, _channel(channel), usage)))


def set_control_mode(channel: int, mode: int) -> bytes:
    mode = ControlMode(mode)
    return encode_frame(DID.PARAMETER_SET, bytes((ParameterSub.CONTROL_MODE, _channel(channel), mode)))


def set_bumper_protection(enable: bool) -> bytes:
    return encode_frame(DID.PARAMETER_SET, bytes((ParameterSub.BUMPER_PROTECTION, 1 if enable else 0)))


def motor_command(kind: str, channel: int, value: int, time_ms: int | None = None) -> bytes:
    """Single-channel position/pwm/velocity/servo command, untimed (LEN 3) or timed (LEN 6), §4.5."""
    if kind not in _SINGLE_DID:
        raise ProtocolError(f'unknown motion kind {kind!r}')
    data = struct.pack('<Bh', _channel(channel), _s16(value, f'{kind} value'))
    if time_ms is not None:
        data += struct.pack('<BH', TIME_FLAG, _u16(time_ms, 'time_ms'))
    return encode_frame(_SINGLE_DID[kind], data)


def motor_command_all(kind: str, values: Sequence[int | None], time_ms: int | None = None) -> bytes:
    """All-channel command (LEN 12, or 14 timed); ``None`` entries become NO_CONTROL (§4.5)."""
    if kind not in _ALL_DID:
        raise ProtocolError(f'unknown motion kind {kind!r}')
    values = list(values)
    if len(values) > CHANNELS:
        raise ProtocolError(f'{len(values)} values for {CHANNELS} channels')
    values += [None] * (CHANNELS - len(values))
    raw = [NO_CONTROL if v is None else _s16(v, f'{kind} value ch{i}') for i, v in enumerate(values)]
    data = struct.pack('<6h', *raw)
    if time_ms is not None:
        data += struct.pack('<H', _u16(time_ms, 'time_ms'))
    return encode_frame(_ALL_DID[kind], data)


def custom_io(bits: int) -> bytes:
    if not 0 <= int(bits) <= 0xFF:
        raise ProtocolError(f'digital output bits {bits} are not a byte')
    return encode_frame(DID.CUSTOM_IO, bytes((int(bits),)))


def friction_compensation(values: Iterable[int]) -> bytes:
    """Friction-compensation frame: one value per channel; ProtocolError otherwise."""
    values = list(values)
    if len(values) != CHANNELS:
        raise ProtocolError(f'friction compensation needs {CHANNELS} values, got {len(values)}')
    return encode_frame(
        DID.FRICTION_COMPENSATION, struct.pack('<6h', *(_s16(v, 'friction', allow_no_control=True) for v in values))
    )


def lcd_frame(frame: int, columns: bytes) -> bytes:
    if not 0 <= int(frame) <= 15:
        raise ProtocolError(f'LCD frame {frame} outside 0…15')
    if len(columns) != 64:
        raise ProtocolError(f'LCD frame needs 64 column bytes, got {len(columns)}')
    return encode_frame(DID.LCD, bytes((int(frame),)) + bytes(columns))


# ----------------------------------------------------------------------------- parsed commands


@dataclass(frozen=True)
class SystemCommand:
    code: int


@dataclass(frozen=True)
class StreamRequest:
    did: int
    count: int | None  # None = continuous (LEN 0); 0 = stop


@dataclass(frozen=True)
class EnableCommand:
    channel: int  # 0…5 DC motor, 6…11 servo 0…5
    enable: bool

    @property
    def is_servo(self) -> bool:
        return self.channel >= SERVO_ENABLE_OFFSET


@dataclass(frozen=True)
class PolarityCommand:
    channel: int
    polarity: int


@dataclass(frozen=True)
class PidCommand:
    loop: str  # 'position' | 'velocity'
    channel: int
    gains: tuple  # ((term id, value), ...) in wire order; 1 or 3 pairs


@dataclass(frozen=True)
class SensorUsageCommand:
    channel: int
    usage: SensorUsage


@dataclass(frozen=True)
class ControlModeCommand:
    channel: int
    mode: ControlMode


@dataclass(frozen=True)
class BumperProtectionCommand:
    enable: bool


@dataclass(frozen=True)
class MotionCommand:
    kind: str  # 'position' | 'pwm' | 'velocity' | 'servo'
    channel: int
    value: int
    time_ms: int | None


@dataclass(frozen=True)
class MotionCommandAll:
    kind: str
    values: tuple  # six ints, None = NO_CONTROL
    time_ms: int | None


@dataclass(frozen=True)
class CustomIOCommand:
    bits: int


@dataclass(frozen=True)
class FrictionCommand:
    values: tuple


@dataclass(frozen=True)
class LcdCommand:
    frame: int
    columns: bytes


# DID 7 sub-commands that set one enumerated value of a channel: name, values, parsed record
_CHANNEL_SETTINGS: dict[int, tuple[str, type[IntEnum], Any]] = {
    ParameterSub.SENSOR_USAGE: ('sensor usage', SensorUsage, SensorUsageCommand),
    ParameterSub.CONTROL_MODE: ('control mode', ControlMode, ControlModeCommand),
}


def _need(data: bytes, lengths, what: str):
    if len(data) not in lengths:
        raise ProtocolError(f'{what}: LEN {len(data)}, expected {" or ".join(map(str, lengths))}')


def parse_command(packet: Packet):
    """Typed record of a host→robot command; :class:`ProtocolError` for anything malformed."""
    did, data = packet.did, packet.data
    if did == DID.SYSTEM:
        _need(data, (1,), 'system packet')
        return SystemCommand(data[0])
    if did in STREAM_DIDS:
        _need(data, (0, 1), 'stream request')
        return StreamRequest(did, data[0] if data else None)
    if did == DID.ENABLE:
        _need(data, (2,), 'enable/disable')
        if data[0] not in (0, 1) or data[1] >= 2 * CHANNELS:
            raise ProtocolError(f'enable/disable: flag {data[0]} channel {data[1]}')
        return EnableCommand(data[1], bool(data[0]))
    if did == DID.PARAMETER_SET:
        return _parse_parameter(data)
    if did in SINGLE_MOTION:
        _need(data, (3, 6), f'{SINGLE_MOTION[did]} command')
        channel, value = struct.unpack_from('<Bh', data)
        _channel(channel)
        if value == NO_CONTROL:
            raise ProtocolError('NO_CONTROL is not a single-channel value')
        time_ms = None
        if len(data) == 6:
            flag, time_ms = struct.unpack_from('<BH', data, 3)
            if flag != TIME_FLAG:
                raise ProtocolError(f'timed command flag 0x{flag:02X}, expected 0x{TIME_FLAG:02X}')
        return MotionCommand(SINGLE_MOTION[did], channel, value, time_ms)
    if did in ALL_MOTION:
        _need(data, (12, 14), f'{ALL_MOTION[did]} all-channel command')
        raw = struct.unpack_from('<6h', data)
        values = tuple(None if v == NO_CONTROL else v for v in raw)
        time_ms = struct.unpack_from('<H', data, 12)[0] if len(data) == 14 else None
        return MotionCommandAll(ALL_MOTION[did], values, time_ms)
    if did == DID.CUSTOM_IO:
        _need(data, (1,), 'custom digital output')
        return CustomIOCommand(data[0])
    if did == DID.FRICTION_COMPENSATION:
        _need(data, (12,), 'friction compensation')
        return FrictionCommand(struct.unpack('<6h', data))
    if did == DID.LCD:
        _need(data, (65,), 'LCD frame')
        if data[0] > 15:
            raise ProtocolError(f'LCD frame number {data[0]}')
        return LcdCommand(data[0], bytes(data[1:]))
    raise ProtocolError(f'unknown DID {did}')


def _parse_parameter(data: bytes):
    if not data:
        raise ProtocolError('parameter set without sub-command')
    sub = data[0]
    if sub == ParameterSub.BUMPER_PROTECTION:
        _need(data, (2,), 'bumper protection')
        if data[1] not in (0, 1):
            raise ProtocolError(f'bumper protection flag {data[1]}')
        return BumperProtectionCommand(bool(data[1]))
    if len(data) < 2:
        raise ProtocolError(f'parameter sub 0x{sub:02X} without channel')
    channel = _channel(data[1])
    if sub == ParameterSub.POLARITY:
        _need(data, (3,), 'polarity')
        if data[2] not in (0x01, 0xFF):
            raise ProtocolError(f'polarity byte 0x{data[2]:02X}')
        return PolarityCommand(channel, 1 if data[2] == 0x01 else -1)
    if sub in (ParameterSub.POSITION_PID, ParameterSub.VELOCITY_PID):
        _need(data, (5, 11), 'PID')
        pairs = []
        for offset in range(2, len(data), 3):
            term, value = struct.unpack_from('<BH', data, offset)
            if term not in tuple(PidTerm):
                raise ProtocolError(f'PID term id {term}')
            pairs.append((term, value))
        loop = 'position' if sub == ParameterSub.POSITION_PID else 'velocity'
        return PidCommand(loop, channel, tuple(pairs))
    if sub in _CHANNEL_SETTINGS:
        what, values, record = _CHANNEL_SETTINGS[sub]
        _need(data, (3,), what)
        try:
            return record(channel, values(data[2]))
        except ValueError as exc:
            raise ProtocolError(f'{what} {data[2]}') from exc
    raise ProtocolError(f'unknown parameter sub-command 0x{sub:02X}')


def encode_command(cmd: object) -> bytes:
    """Inverse of :func:`parse_command` (the round-trip oracle of the tests)."""
    if isinstance(cmd, SystemCommand):
        return system_packet(cmd.code)
    if isinstance(cmd, StreamRequest):
        return stream_request(cmd.did, cmd.count)
    if isinstance(cmd, EnableCommand):
        if cmd.is_servo:
            return enable_servo(cmd.channel - SERVO_ENABLE_OFFSET, cmd.enable)
        return enable_channel(cmd.channel, cmd.enable)
    if isinstance(cmd, PolarityCommand):
        return set_polarity(cmd.channel, cmd.polarity)
    if isinstance(cmd, PidCommand):
        if len(cmd.gains) == 1:
            return set_pid_term(cmd.loop, cmd.channel, *cmd.gains[0])
        data = bytes((_pid_sub(cmd.loop), cmd.channel)) + b''.join(
            struct.pack('<BH', term, value) for term, value in cmd.gains
        )
        return encode_frame(DID.PARAMETER_SET, data)
    if isinstance(cmd, SensorUsageCommand):
        return set_sensor_usage(cmd.channel, cmd.usage)
    if isinstance(cmd, ControlModeCommand):
        return set_control_mode(cmd.channel, cmd.mode)
    if isinstance(cmd, BumperProtectionCommand):
        return set_bumper_protection(cmd.enable)
    if isinstance(cmd, MotionCommand):
        return motor_command(cmd.kind, cmd.channel, cmd.value, cmd.time_ms)
    if isinstance(cmd, MotionCommandAll):
        return motor_command_all(cmd.kind, cmd.values, cmd.time_ms)
    if isinstance(cmd, CustomIOCommand):
        return custom_io(cmd.bits)
    if isinstance(cmd, FrictionCommand):
        return friction_compensation(cmd.values)
    if isinstance(cmd, LcdCommand):
        return lcd_frame(cmd.frame, cmd.columns)
    raise TypeError(f'not a command record: {cmd!r}')
