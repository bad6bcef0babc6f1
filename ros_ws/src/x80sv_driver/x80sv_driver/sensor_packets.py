"""Robot→host packets: motor (DID 123), standard (125), custom (124) sensor data (spec §5).

Raw fields only (A/D counts, cm, pulse counts); :mod:`x80sv_driver.conversions` turns them into SI.
Parsing accepts LENGTH ≥ the documented minimum and ignores extra bytes (§12, medium confidence);
encoding (the emulator's side) writes exactly the documented lengths.
"""

from __future__ import annotations

import re
import struct
from dataclasses import dataclass
from typing import Any, ClassVar, Self

from .protocol import DID, RID_HOST, Packet, ProtocolError, encode_frame

MOTOR_SENSOR_LEN = 33
STANDARD_SENSOR_LEN = 40
CUSTOM_SENSOR_LEN = 17

_HIGH = {'B': 0xFF, 'H': 0xFFFF}


class PacketLayout:
    """The DATA of one sensor packet as groups of unsigned fields in wire order.

    ``spec`` lists the groups as ``name:<count><code>`` (``code`` B = u8, H = u16; no count = a
    scalar field, a count = a tuple of that many values). ``a+b:2H`` interleaves tuples on the wire:
    a[0] b[0] a[1] b[1]; ``a+b:H`` is two scalars in a row. ValueError for another code.
    """

    def __init__(self, did: int, what: str, spec: str):
        self.did, self.what = did, what
        groups: list[tuple[tuple[str, ...], int, str]] = []
        for item in spec.split():
            match = re.fullmatch(r'(\w+(?:\+\w+)*):([1-9]\d*)?([BH])', item)
            if match is None:
                raise ValueError(f'{what} layout: {item!r} is not name:<count><B|H>')
            joined, count, code = match.groups()
            groups.append((tuple(joined.split('+')), int(count or 1), code))
        self.groups = tuple(groups)
        self.struct = struct.Struct('<' + ''.join(f'{count * len(names)}{code}' for names, count, code in groups))
        plan: list[tuple[str, int | slice]] = []  # field → its index or slice of the unpacked values
        i = 0
        for names, count, _code in groups:
            width = count * len(names)
            for k, name in enumerate(names):
                plan.append((name, i + k if count == 1 else slice(i + k, i + width, len(names))))
            i += width
        self._plan = tuple(plan)

    @property
    def size(self) -> int:
        """DATA length in bytes."""
        return self.struct.size

    def pack(self, record: object) -> bytes:
        """The packet frame of ``record`` (its fields by name); ProtocolError for a value out of range."""
        values: list[int] = []
        for names, count, code in self.groups:
            if count == 1:
                values += _check([getattr(record, name) for name in names], len(names), _HIGH[code], '/'.join(names))
            else:
                columns = [_check(getattr(record, name), count, _HIGH[code], name) for name in names]
                values += [v for row in zip(*columns) for v in row]
        return encode_frame(self.did, self.struct.pack(*values), rid=RID_HOST)

    def unpack(self, data: bytes) -> dict[str, Any]:
        """``{field: value}`` of a packet's DATA; ProtocolError when it is shorter than :attr:`size`."""
        if len(data) < self.size:
            raise ProtocolError(f'{self.what} packet LEN {len(data)} < {self.size}')
        v = self.struct.unpack_from(data)
        return {name: v[at] for name, at in self._plan}


def _check(values, count, high, name):
    values = tuple(int(v) for v in values)
    if len(values) != count:
        raise ProtocolError(f'{name}: {len(values)} values, expected {count}')
    for v in values:
        if not 0 <= v <= high:
            raise ProtocolError(f'{name}: {v} outside 0…{high}')
    return values


class _SensorPacket:
    """encode / parse through the class's :class:`PacketLayout`."""

    LAYOUT: ClassVar[PacketLayout]

    def encode(self) -> bytes:
        return self.LAYOUT.pack(self)

    @classmethod
    def parse(cls, data: bytes) -> Self:
        return cls(**cls.LAYOUT.unpack(data))


@dataclass(frozen=True)
class MotorSensorData(_SensorPacket):
    """§5.1: pots, currents (A/D), two encoders (count 0…32767, |speed| pulses/s), direction bits."""

    LAYOUT = PacketLayout(
        DID.MOTOR_SENSOR, 'motor sensor', 'potentiometer:6H current:6H encoder_position+encoder_speed:2H direction:B'
    )
    potentiometer: tuple = (0,) * 6
    current: tuple = (0,) * 6
    encoder_position: tuple = (0, 0)
    encoder_speed: tuple = (0, 0)
    direction: int = 0  # bit 0 = encoder 1 (ch 0), bit 1 = encoder 2 (ch 1)


@dataclass(frozen=True)
class StandardSensorData(_SensorPacket):
    """§5.2: sonar (cm), human, tilt, over-heat, ambient temperature, IR #1, IR code, voltages."""

    LAYOUT = PacketLayout(
        DID.STANDARD_SENSOR,
        'standard sensor',
        'sonar:6B human:4H tilt:2H overheat:2H temperature+ir_range:H ir_code:4B '
        'board_battery+motor_battery+servo_battery+reference_voltage+potentiometer_voltage:H',
    )
    sonar: tuple = (255,) * 6
    human: tuple = (2047, 2047, 2047, 2047)  # alarm 1, motion 1, alarm 2, motion 2
    tilt: tuple = (2048, 2048)
    overheat: tuple = (1500, 1500)
    temperature: int = 2000
    ir_range: int = 0
    ir_code: tuple = (0, 0, 0, 0)
    board_battery: int = 0
    motor_battery: int = 0
    servo_battery: int = 0
    reference_voltage: int = 0
    potentiometer_voltage: int = 0


@dataclass(frozen=True)
class CustomSensorData(_SensorPacket):
    """§5.3: eight custom A/D channels (IR #2…#7 on ch 2…7) and the digital inputs."""

    LAYOUT = PacketLayout(DID.CUSTOM_SENSOR, 'custom sensor', 'ad:8H digital_inputs:B')
    ad: tuple = (0,) * 8
    digital_inputs: int = 0


assert MotorSensorData.LAYOUT.size == MOTOR_SENSOR_LEN and StandardSensorData.LAYOUT.size == STANDARD_SENSOR_LEN
assert CustomSensorData.LAYOUT.size == CUSTOM_SENSOR_LEN


@dataclass(frozen=True)
class RobotSystemPacket:
    """§5.4: a robot system packet (0 ping, 1 ACK, 2 urgent, 3 skip)."""

    code: int

    def encode(self) -> bytes:
        return encode_frame(DID.SYSTEM, bytes((self.code & 0xFF,)), rid=RID_HOST)

    @classmethod
    def parse(cls, data: bytes) -> 'RobotSystemPacket':
        if len(data) < 1:
            raise ProtocolError('system packet without data')
        return cls(data[0])


ROBOT_PACKETS: dict[int, Any] = {
    DID.MOTOR_SENSOR: MotorSensorData,
    DID.STANDARD_SENSOR: StandardSensorData,
    DID.CUSTOM_SENSOR: CustomSensorData,
    DID.SYSTEM: RobotSystemPacket,
}


def parse_robot_packet(packet: Packet):
    """Typed record of a robot→host packet; :class:`ProtocolError` for unknown or short packets."""
    kind = ROBOT_PACKETS.get(packet.did)
    if kind is None:
        raise ProtocolError(f'no decoder for robot packet DID {packet.did}')
    return kind.parse(packet.data)
