"""Robot→host packets: motor (DID 123), standard (125), custom (124) sensor data (spec §5).

Raw fields only (A/D counts, cm, pulse counts); :mod:`x80sv_driver.conversions` turns them into SI.
Parsing accepts LENGTH ≥ the documented minimum and ignores extra bytes (§12, medium confidence);
encoding (the emulator's side) writes exactly the documented lengths.
"""

from __future__ import annotations

import struct
from typing import Any
from dataclasses import dataclass

from .protocol import DID, RID_HOST, Packet, ProtocolError, encode_frame

MOTOR_SENSOR_LEN = 33
STANDARD_SENSOR_LEN = 40
CUSTOM_SENSOR_LEN = 17

_MOTOR = struct.Struct('<6H6H4HB')
_STANDARD = struct.Struct('<6B4H2H2HHH4B3HHH')
_CUSTOM = struct.Struct('<8HB')
assert _MOTOR.size == MOTOR_SENSOR_LEN and _STANDARD.size == STANDARD_SENSOR_LEN
assert _CUSTOM.size == CUSTOM_SENSOR_LEN


def _check(values, count, high, name):
    values = tuple(int(v) for v in values)
    if len(values) != count:
        raise ProtocolError(f'{name}: {len(values)} values, expected {count}')
    for v in values:
        if not 0 <= v <= high:
            raise ProtocolError(f'{name}: {v} outside 0…{high}')
    return values


@dataclass(frozen=True)
class MotorSensorData:
    """§5.1: pots, currents (A/D), two encoders (count 0…32767, |speed| pulses/s), direction bits."""

    potentiometer: tuple = (0,) * 6
    current: tuple = (0,) * 6
    encoder_position: tuple = (0, 0)
    encoder_speed: tuple = (0, 0)
    direction: int = 0  # bit 0 = encoder 1 (ch 0), bit 1 = encoder 2 (ch 1)

    def encode(self) -> bytes:
        data = _MOTOR.pack(
            *_check(self.potentiometer, 6, 0xFFFF, 'potentiometer'),
            *_check(self.current, 6, 0xFFFF, 'current'),
            *(
                v
                for pair in zip(
                    _check(self.encoder_position, 2, 0xFFFF, 'encoder'),
                    _check(self.encoder_speed, 2, 0xFFFF, 'encoder speed'),
                )
                for v in pair
            ),
            int(self.direction) & 0xFF,
        )
        return encode_frame(DID.MOTOR_SENSOR, data, rid=RID_HOST)

    @classmethod
    def parse(cls, data: bytes) -> 'MotorSensorData':
        if len(data) < MOTOR_SENSOR_LEN:
            raise ProtocolError(f'motor sensor packet LEN {len(data)} < {MOTOR_SENSOR_LEN}')
        v = _MOTOR.unpack_from(data)
        return cls(
            potentiometer=v[0:6],
            current=v[6:12],
            encoder_position=(v[12], v[14]),
            encoder_speed=(v[13], v[15]),
            direction=v[16],
        )


@dataclass(frozen=True)
class StandardSensorData:
    """§5.2: sonar (cm), human, tilt, over-heat, ambient temperature, IR #1, IR code, voltages."""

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

    def encode(self) -> bytes:
        data = _STANDARD.pack(
            *_check(self.sonar, 6, 0xFF, 'sonar'),
            *_check(self.human, 4, 0xFFFF, 'human'),
            *_check(self.tilt, 2, 0xFFFF, 'tilt'),
            *_check(self.overheat, 2, 0xFFFF, 'overheat'),
            *_check((self.temperature, self.ir_range), 2, 0xFFFF, 'temperature/IR'),
            *_check(self.ir_code, 4, 0xFF, 'IR code'),
            *_check(
                (
                    self.board_battery,
                    self.motor_battery,
                    self.servo_battery,
                    self.reference_voltage,
                    self.potentiometer_voltage,
                ),
                5,
                0xFFFF,
                'voltages',
            ),
        )
        return encode_frame(DID.STANDARD_SENSOR, data, rid=RID_HOST)

    @classmethod
    def parse(cls, data: bytes) -> 'StandardSensorData':
        if len(data) < STANDARD_SENSOR_LEN:
            raise ProtocolError(f'standard sensor packet LEN {len(data)} < {STANDARD_SENSOR_LEN}')
        v = _STANDARD.unpack_from(data)
        return cls(
            sonar=v[0:6],
            human=v[6:10],
            tilt=v[10:12],
            overheat=v[12:14],
            temperature=v[14],
            ir_range=v[15],
            ir_code=v[16:20],
            board_battery=v[20],
            motor_battery=v[21],
            servo_battery=v[22],
            reference_voltage=v[23],
            potentiometer_voltage=v[24],
        )


@dataclass(frozen=True)
class CustomSensorData:
    """§5.3: eight custom A/D channels (IR #2…#7 on ch 2…7) and the digital inputs."""

    ad: tuple = (0,) * 8
    digital_inputs: int = 0

    def encode(self) -> bytes:
        data = _CUSTOM.pack(*_check(self.ad, 8, 0xFFFF, 'custom A/D'), int(self.digital_inputs) & 0xFF)
        return encode_frame(DID.CUSTOM_SENSOR, data, rid=RID_HOST)

    @classmethod
    def parse(cls, data: bytes) -> 'CustomSensorData':
        if len(data) < CUSTOM_SENSOR_LEN:
            raise ProtocolError(f'custom sensor packet LEN {len(data)} < {CUSTOM_SENSOR_LEN}')
        v = _CUSTOM.unpack_from(data)
        return cls(ad=v[0:8], digital_inputs=v[8])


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
