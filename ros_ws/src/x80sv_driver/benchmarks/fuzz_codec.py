"""Mutation fuzzer of the PMS5005 codec (on demand): ``python fuzz_codec.py [--inputs N] [--seed S]``.

Each input is built from 1–4 valid frames of every kind (host commands and robot packets),
30 % of them re-framed with a correct CRC after mutating their RID, DID or DATA (so the typed
decoders see malformed commands that pass the framing), then mutated (bit flips, byte
replacement, insertion, deletion, duplication of a slice, truncation, splicing with random junk,
false STX/ETX, a rewritten LENGTH) and fed to a :class:`StreamDecoder` in random chunks. For every
packet out, the CRC is re-checked with the independent shift-register oracle, the ETX and the
LENGTH are checked, and the typed decoders run; only :class:`ProtocolError` may escape them.
Any other exception, or a packet failing a check, is a finding: it is printed with the input
(hex) and the exit code is 1. Prints inputs/s and totals.
"""

from __future__ import annotations

import argparse
import random
import sys
import time

from x80sv_driver import protocol as p
from x80sv_driver.framing import StreamDecoder
from x80sv_driver.sensor_packets import (
    CustomSensorData,
    MotorSensorData,
    RobotSystemPacket,
    StandardSensorData,
    parse_robot_packet,
)


def corpus() -> list[bytes]:
    frames = [
        p.ack(),
        p.ping(),
        p.ack(rid=0),
        p.stream_request(123),
        p.stream_request(125, 0),
        p.stream_request(124, 10),
        p.stream_request(127, 255),
        p.enable_channel(0),
        p.enable_servo(3, False),
        p.set_polarity(1, -1),
        p.set_pid('velocity', 0, 15, 0, 0),
        p.set_pid_term('position', 1, 3, 10000),
        p.set_sensor_usage(0, 2),
        p.set_control_mode(1, 2),
        p.set_bumper_protection(True),
        p.custom_io(0x5A),
        p.friction_compensation([1, 2, 3, 4, 5, 6]),
        p.lcd_frame(3, bytes(range(64))),
    ]
    for kind in ('position', 'pwm', 'velocity', 'servo'):
        frames += [
            p.motor_command(kind, 1, 3422),
            p.motor_command(kind, 0, -100, 1000),
            p.motor_command_all(kind, [-283, 283]),
            p.motor_command_all(kind, [1, 2, 3, 4, 5, 6], 500),
        ]
    frames += [
        MotorSensorData(encoder_position=(3422, 31000), encoder_speed=(0x0D5E, 50), direction=2).encode(),
        StandardSensorData(sonar=(45, 120, 255, 0, 94, 2), ir_range=1200, board_battery=3640).encode(),
        CustomSensorData(ad=(3640, 3412, 0x5E02, 900, 800, 700, 600, 500), digital_inputs=0x0D).encode(),
        RobotSystemPacket(2).encode(),
    ]
    return frames


def mutate(rng: random.Random, data: bytearray) -> bytearray:
    for _ in range(rng.choice((0, 1, 1, 2, 3, 5))):
        op = rng.randrange(8)
        n = len(data)
        at = rng.randrange(n + 1)
        if op == 0 and n:
            data[at % n] ^= 1 << rng.randrange(8)
        elif op == 1 and n:
            data[at % n] = rng.randrange(256)
        elif op == 2:
            data[at:at] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 6)))
        elif op == 3 and n:
            del data[at : at + rng.randint(1, 6)]
        elif op == 4 and n:
            j = rng.randrange(n)
            data[at:at] = data[j : j + rng.randint(1, 12)]
        elif op == 5:
            del data[at:]
        elif op == 6:
            data[at:at] = rng.choice((b'\x5e\x02', b'\x5e\x0d', b'\x5e', b'\x00' * 8))
        elif op == 7 and n > 5:
            data[5] = rng.randrange(256)  # LENGTH of the first frame
    return data


def reframed(rng: random.Random, frame: bytes) -> bytes:
    """Structure-aware: mutate RID/DID/DATA of a frame and re-frame it with a correct CRC, so the
    typed decoders see malformed commands that pass the framing."""
    rid, did, data = frame[2], frame[4], bytearray(frame[6:-3])
    choice = rng.randrange(4)
    if choice == 0:
        did = rng.choice([d.value for d in p.DID] + [rng.randrange(256)])
    elif choice == 1:
        rid = rng.choice((0, 1, 8, rng.randrange(256)))
    data = mutate(rng, data)[:255]
    return p.encode_frame(did, bytes(data), rid=rid)


def check(pk, stats) -> str | None:
    raw = pk.encode()
    body = raw[2:-3]
    if len(pk.data) > 255 or raw[-2:] != p.ETX or raw[5] != len(pk.data):
        return 'frame layout'
    if p.crc8_bitwise(body) != raw[-3]:
        return 'CRC'
    try:
        if pk.rid == p.RID_HOST:
            parse_robot_packet(pk)
        else:
            p.parse_command(pk)
        stats['typed'] += 1
    except p.ProtocolError:
        stats['refused'] += 1
    return None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--inputs', type=int, default=1_000_000)
    ap.add_argument('--seed', type=int, default=1)
    args = ap.parse_args(argv)
    rng = random.Random(args.seed)
    frames = corpus()
    stats = {'packets': 0, 'typed': 0, 'refused': 0, 'bytes': 0, 'findings': 0}
    reasons = {}
    start = time.perf_counter()
    for i in range(args.inputs):
        data = bytearray()
        for _ in range(rng.randint(1, 4)):
            if rng.random() < 0.1:
                data += bytes(rng.randrange(256) for _ in range(rng.randint(1, 20)))
            frame = rng.choice(frames)
            data += reframed(rng, frame) if rng.random() < 0.3 else frame
        data = bytes(mutate(rng, data))
        stats['bytes'] += len(data)
        decoder = StreamDecoder()
        pos = 0
        try:
            while pos < len(data):
                n = rng.choice((len(data), 1, 7, 64))
                for pk in decoder.feed(data[pos : pos + n]):
                    stats['packets'] += 1
                    problem = check(pk, stats)
                    if problem:
                        raise AssertionError(problem)
                pos += n
            if decoder.rejected_bytes + decoder.bytes_delivered + decoder.pending != decoder.bytes_in:
                raise AssertionError('byte accounting')
        except Exception as exc:  # a finding: report it and go on
            stats['findings'] += 1
            if stats['findings'] <= 10:
                print(f'FINDING input {i}: {type(exc).__name__}: {exc}\n  {data.hex(" ")}')
        for reason, count in decoder.counters.items():
            reasons[reason] = reasons.get(reason, 0) + count
    elapsed = time.perf_counter() - start
    print(
        f'fuzz_codec: {args.inputs} inputs ({stats["bytes"]} bytes) in {elapsed:.1f} s = '
        f'{args.inputs / elapsed:,.0f} inputs/s'
    )
    print(
        f'  packets delivered {stats["packets"]} (typed {stats["typed"]}, refused by typed decoders '
        f'{stats["refused"]}); rejections {reasons}'
    )
    print(f'  findings: {stats["findings"]}')
    return 1 if stats['findings'] else 0


if __name__ == '__main__':
    sys.exit(main())
