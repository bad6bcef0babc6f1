"""Byte-level test vectors of docs/protocols/x80sv_pms5005.md §9 and round-trips of every packet type."""

import math
import random
import re

import pytest

from x80sv_driver import protocol as p
from x80sv_driver.conversions import (
    BOARD_VOLTAGE_SCALE,
    MOTOR_VOLTAGE_SCALE,
    ad_to_voltage,
    ambient_ad_to_celsius,
    ir_ad_to_range,
    sonar_cm_to_range,
)
from x80sv_driver.framing import StreamDecoder
from x80sv_driver.sensor_packets import (
    CustomSensorData,
    MotorSensorData,
    PacketLayout,
    RobotSystemPacket,
    StandardSensorData,
    parse_robot_packet,
)


def h(text: str) -> bytes:
    return bytes.fromhex(text)


VECTORS = {
    'A': (p.ack(), '5E 02 01 00 FF 01 01 85 5E 0D'),
    'B': (p.ack(rid=p.RID_HOST), '5E 02 00 00 FF 01 01 48 5E 0D'),
    'C': (
        p.motor_command_all('velocity', [-100, 100]),
        '5E 02 01 00 1B 0C 9C FF 64 00 00 80 00 80 00 80 00 80 63 5E 0D',
    ),
    'C2': (
        p.motor_command_all('velocity', [-283, 283, None, None, None, None]),
        '5E 02 01 00 1B 0C E5 FE 1B 01 00 80 00 80 00 80 00 80 82 5E 0D',
    ),
    'D': (
        p.motor_command_all('velocity', [-100, 100], time_ms=1000),
        '5E 02 01 00 1B 0E 9C FF 64 00 00 80 00 80 00 80 00 80 E8 03 F7 5E 0D',
    ),
    'E': (p.motor_command_all('pwm', [16384, 16384]), '5E 02 01 00 06 0C 00 40 00 40 00 80 00 80 00 80 00 80 58 5E 0D'),
    'F': (p.stream_request(p.DID.MOTOR_SENSOR), '5E 02 01 00 7B 00 1A 5E 0D'),
    'G': (p.stream_request(p.DID.STANDARD_SENSOR, 0), '5E 02 01 00 7D 01 00 F6 5E 0D'),
    'G2': (p.stream_request(p.DID.CUSTOM_SENSOR, 10), '5E 02 01 00 7C 01 0A 23 5E 0D'),
    'H': (p.enable_channel(0, True), '5E 02 01 00 1E 02 01 00 91 5E 0D'),
    'H2': (p.enable_channel(1, False), '5E 02 01 00 1E 02 00 01 0B 5E 0D'),
    'I': (p.set_control_mode(0, p.ControlMode.VELOCITY), '5E 02 01 00 07 03 0E 00 02 AC 5E 0D'),
    'I2': (p.set_sensor_usage(0, p.SensorUsage.ENCODER), '5E 02 01 00 07 03 0D 00 02 48 5E 0D'),
    'J': (p.set_pid('velocity', 0, 15, 0, 0), '5E 02 01 00 07 0B 08 00 01 0F 00 02 00 00 03 00 00 27 5E 0D'),
    'K': (p.motor_command('velocity', 0, 100, time_ms=1000), '5E 02 01 00 1A 06 00 64 00 1C E8 03 A6 5E 0D'),
    'L': (p.motor_command_all('servo', [3650, 3300]), '5E 02 01 00 1D 0C 42 0E E4 0C 00 80 00 80 00 80 00 80 5C 5E 0D'),
    'M': (
        MotorSensorData(
            potentiometer=(2048,) * 6,
            current=(100, 110, 0, 0, 0, 0),
            encoder_position=(1000, 31000),
            encoder_speed=(50, 50),
            direction=0x02,
        ).encode(),
        '5E 02 00 00 7B 21 00 08 00 08 00 08 00 08 00 08 00 08 64 00 6E 00 00 00 00 00 00 00 00 00 '
        'E8 03 32 00 18 79 32 00 02 0A 5E 0D',
    ),
    'N': (
        StandardSensorData(
            sonar=(45, 120, 255, 0, 0, 0),
            human=(2047, 2050, 2047, 2049),
            tilt=(2048, 2048),
            overheat=(1500, 1510),
            temperature=2000,
            ir_range=1200,
            ir_code=(0, 0, 0, 0),
            board_battery=3640,
            motor_battery=3412,
            servo_battery=3600,
            reference_voltage=2730,
            potentiometer_voltage=2730,
        ).encode(),
        '5E 02 00 00 7D 28 2D 78 FF 00 00 00 FF 07 02 08 FF 07 01 08 00 08 00 08 DC 05 E6 05 D0 07 B0 04 '
        '00 00 00 00 38 0E 54 0D 10 0E AA 0A AA 0A 50 5E 0D',
    ),
    'O': (
        CustomSensorData(ad=(3640, 3412, 1200, 900, 800, 700, 600, 500), digital_inputs=0xFF).encode(),
        '5E 02 00 00 7C 11 38 0E 54 0D B0 04 84 03 20 03 BC 02 58 02 F4 01 FF 44 5E 0D',
    ),
}


@pytest.mark.parametrize('name', sorted(VECTORS))
def test_builder_matches_spec_vector(name):
    built, expected = VECTORS[name]
    assert built == h(expected)


@pytest.mark.parametrize('name', sorted(VECTORS))
def test_decoder_accepts_spec_vector(name):
    raw = h(VECTORS[name][1])
    packets = StreamDecoder().feed(raw)
    assert len(packets) == 1 and packets[0].encode() == raw


def test_crc_check_values():
    assert p.crc8(b'123456789') == 0xA1  # CRC-8/MAXIM check value (not SaxionLED's 0xCC)
    assert p.crc8(h('00 00 FF 01 01')) == 72  # BU's robot-ACK constant [S17]
    rng = random.Random(7)
    for _ in range(500):
        buf = bytes(rng.randrange(256) for _ in range(rng.randrange(40)))
        assert p.crc8(buf) == p.crc8_bitwise(buf)


def test_vector_n_decodes_to_spec_values():
    std = StandardSensorData.parse(p.Packet(0, p.DID.STANDARD_SENSOR, h(VECTORS['N'][1])[6:-3]).data)
    assert sonar_cm_to_range(std.sonar[0]) == pytest.approx(0.45)
    assert sonar_cm_to_range(std.sonar[2]) == math.inf
    assert ad_to_voltage(std.board_battery, BOARD_VOLTAGE_SCALE) == pytest.approx(8.00, abs=0.005)
    assert ad_to_voltage(std.motor_battery, MOTOR_VOLTAGE_SCALE) == pytest.approx(20.0, abs=0.01)
    assert ir_ad_to_range(std.ir_range) == pytest.approx(0.305, abs=0.001)
    assert ambient_ad_to_celsius(std.temperature) == pytest.approx(21.4, abs=0.05)


def test_vector_m_fields():
    motor = parse_robot_packet(StreamDecoder().feed(h(VECTORS['M'][1]))[0])
    assert motor.encoder_position == (1000, 31000) and motor.encoder_speed == (50, 50)
    assert motor.direction == 0x02 and motor.current[:2] == (100, 110)


def _all_commands():
    yield p.SystemCommand(p.SystemCode.ACK)
    yield p.SystemCommand(p.SystemCode.PING)
    for did in p.STREAM_DIDS:
        for count in (None, 0, 1, 255):
            yield p.StreamRequest(did, count)
    for ch in range(12):
        yield p.EnableCommand(ch, ch % 2 == 0)
    yield p.PolarityCommand(1, -1)
    yield p.PolarityCommand(0, 1)
    for loop in ('position', 'velocity'):
        yield p.PidCommand(loop, 1, ((1, 500), (2, 5), (3, 10000)))
        yield p.PidCommand(loop, 0, ((3, 25599),))
    for usage in p.SensorUsage:
        yield p.SensorUsageCommand(1, usage)
    for mode in p.ControlMode:
        yield p.ControlModeCommand(0, mode)
    yield p.BumperProtectionCommand(True)
    for kind in ('position', 'pwm', 'velocity', 'servo'):
        yield p.MotionCommand(kind, 5, -32767, None)
        yield p.MotionCommand(kind, 2, 32767, 65535)
        yield p.MotionCommandAll(kind, (1, -2, None, 4, None, 32767), None)
        yield p.MotionCommandAll(kind, (None,) * 6, 1)
    yield p.CustomIOCommand(0xA5)
    yield p.FrictionCommand((1, 2, 3, -4, -5, -32768))
    yield p.LcdCommand(15, bytes(range(64)))


@pytest.mark.parametrize('cmd', list(_all_commands()), ids=repr)
def test_every_host_command_round_trips(cmd):
    raw = p.encode_command(cmd)
    packets = StreamDecoder(accept_rids={p.RID_PMS5005}).feed(raw)
    assert len(packets) == 1
    assert p.parse_command(packets[0]) == cmd
    assert packets[0].encode() == raw


def test_robot_packets_round_trip():
    rng = random.Random(3)
    for _ in range(50):
        records = [
            MotorSensorData(
                tuple(rng.randrange(4096) for _ in range(6)),
                tuple(rng.randrange(4096) for _ in range(6)),
                (rng.randrange(32768), rng.randrange(32768)),
                (rng.randrange(3000), rng.randrange(3000)),
                rng.randrange(4),
            ),
            StandardSensorData(
                sonar=tuple(rng.randrange(256) for _ in range(6)),
                ir_range=rng.randrange(4096),
                board_battery=rng.randrange(4096),
                ir_code=(1, 2, 3, 255),
            ),
            CustomSensorData(tuple(rng.randrange(4096) for _ in range(8)), rng.randrange(256)),
            RobotSystemPacket(rng.randrange(4)),
        ]
        stream = b''.join(r.encode() for r in records)
        decoded = [parse_robot_packet(pk) for pk in StreamDecoder(accept_rids={0}).feed(stream)]
        assert decoded == records


def test_longer_robot_packets_are_accepted():
    extra = MotorSensorData(encoder_position=(5, 6)).encode()[6:-3] + b'\x01\x02\x03'
    pk = StreamDecoder().feed(p.encode_frame(p.DID.MOTOR_SENSOR, extra, rid=0))[0]
    assert parse_robot_packet(pk).encoder_position == (5, 6)


def test_sensor_layouts_interleave_the_encoders_and_name_bad_fields():
    data = MotorSensorData(encoder_position=(0x0102, 0x0304), encoder_speed=(0x0A0B, 0x0C0D)).encode()[6:-3]
    assert data[24:32] == bytes.fromhex('02010b0a04030d0c')  # position 1, speed 1, position 2, speed 2
    assert MotorSensorData.LAYOUT.size == 33 and StandardSensorData.LAYOUT.size == 40
    assert CustomSensorData.LAYOUT.size == 17
    with pytest.raises(p.ProtocolError, match='encoder_speed: 70000 outside 0…65535'):
        MotorSensorData(encoder_speed=(70000, 0)).encode()
    with pytest.raises(p.ProtocolError, match='direction: 256 outside 0…255'):  # was masked to 0
        MotorSensorData(direction=256).encode()
    with pytest.raises(p.ProtocolError, match='sonar: 5 values, expected 6'):
        StandardSensorData(sonar=(1, 2, 3, 4, 5)).encode()
    with pytest.raises(p.ProtocolError, match='custom sensor packet LEN 16 < 17'):
        CustomSensorData.parse(bytes(16))
    for bad in ('ad:8h', 'ad:0H', 'ad', 'a+:H'):
        with pytest.raises(ValueError, match=re.escape(f"{bad!r} is not name:<count><B|H>")):
            PacketLayout(p.DID.CUSTOM_SENSOR, 'custom', bad)


@pytest.mark.parametrize(
    'raw',
    [
        p.encode_frame(p.DID.MOTOR_VELOCITY_ALL, b'\x00' * 11),  # wrong LEN
        p.encode_frame(p.DID.MOTOR_VELOCITY, bytes((0, 0x64, 0, 0x06, 0xE8, 3))),  # IUS flag 0x06
        p.encode_frame(p.DID.MOTOR_VELOCITY, bytes((7, 0x64, 0))),  # channel 7
        p.encode_frame(p.DID.PARAMETER_SET, bytes((0x0E, 0, 3))),  # control mode 3
        p.encode_frame(p.DID.PARAMETER_SET, bytes((0x42, 0, 3))),  # unknown sub
        p.encode_frame(p.DID.PARAMETER_SET, bytes((0x08, 0, 4, 1, 0))),  # PID term 4
        p.encode_frame(p.DID.ENABLE, bytes((2, 0))),  # flag 2
        p.encode_frame(p.DID.ENABLE, bytes((1,))),  # AvatarX80H 1-byte form
        p.encode_frame(0x50, b'\x00'),  # constellation (no layout)
    ],
)
def test_malformed_commands_raise_protocol_error(raw):
    packet = StreamDecoder().feed(raw)[0]
    with pytest.raises(p.ProtocolError):
        p.parse_command(packet)


@pytest.mark.parametrize(
    'build',
    [
        lambda: p.motor_command('velocity', 6, 0),
        lambda: p.motor_command('velocity', 0, -32768),
        lambda: p.motor_command('velocity', 0, 40000),
        lambda: p.motor_command_all('velocity', [0] * 7),
        lambda: p.motor_command('warp', 0, 0),
        lambda: p.stream_request(p.DID.MOTOR_SENSOR, 256),
        lambda: p.stream_request(p.DID.SYSTEM),
        lambda: p.set_polarity(0, 0),
        lambda: p.set_pid('torque', 0, 1, 1, 1),
        lambda: p.encode_frame(1, bytes(256)),
    ],
)
def test_builders_reject_out_of_range_values(build):
    with pytest.raises(p.ProtocolError):
        build()
