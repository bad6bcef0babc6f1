"""Codec and command-path figures: ``python bench_codec.py [--packets N] [--samples N] [--no-ros]``.

0. A crafted 64 KB datagram (a false candidate frame with a matching ETX every ~6 bytes, issue 16
   item 3): time to frame it, against the previous framer (a table CRC per candidate) in the
   same process.
1. Decoding throughput (packets/s) of :class:`StreamDecoder` on the robot's stream (motor,
   standard, custom packets, one per datagram as the emulator sends them, and the same bytes in
   arbitrary 100-byte chunks), framing only and framing + typed decoding; baseline in the same
   process: the same framing with the shift-register CRC of spec §2.3 instead of the table.
2. End-to-end command latency, cmd_vel in → velocity packet (DID 27) out on the robot's UDP
   socket: (a) the core path ``X80Driver.handle_twist`` → loopback UDP; (b) through ROS: a Twist
   published by this process → ``x80sv_driver_node`` (subprocess) → UDP. Baseline: a bare
   loopback UDP send → receive in the same process.
"""

from __future__ import annotations

import argparse
import os
import select
import socket
import statistics
import subprocess
import sys
import time
from pathlib import Path

from robot_common.robot_config import load_robot_config
from x80sv_driver import protocol as p
from x80sv_driver.driver import X80Driver
from x80sv_driver.framing import StreamDecoder
from x80sv_driver.link import RobotLink
from x80sv_driver.sensor_packets import CustomSensorData, MotorSensorData, StandardSensorData, parse_robot_packet

ROOT = Path(__file__).resolve().parents[4]


def robot_stream(n: int) -> list[bytes]:
    out = []
    for i in range(n // 3):
        out.append(
            MotorSensorData(
                encoder_position=(i % 32768, (3 * i) % 32768), encoder_speed=(283, 283), direction=1
            ).encode()
        )
        out.append(
            StandardSensorData(
                sonar=(45, 120, 255, 0, 0, 0), ir_range=1200 + i % 100, board_battery=3640, motor_battery=3412
            ).encode()
        )
        out.append(CustomSensorData(ad=(3640, 3412, 1200, 900, 800, 700, 600, 500), digital_inputs=0xFF).encode())
    return out


class BitwiseCrcDecoder(StreamDecoder):
    """Baseline: identical framing, CRC by the shift-register loop of §2.3."""

    def feed(self, data):
        out = []
        buf = self._buf
        buf += data
        pos = 0
        while True:
            start = buf.find(p.STX, pos)
            if start < 0 or len(buf) - start < 6:
                pos = max(pos, len(buf) - 1) if start < 0 else start
                break
            total = buf[start + 5] + 9
            if len(buf) - start < total:
                pos = start
                break
            frame = bytes(buf[start : start + total])
            if frame[-2:] == p.ETX and p.crc8_bitwise(frame[2:-3]) == frame[-3]:
                out.append(p.Packet(frame[2], frame[4], frame[6:-3], frame[3]))
                pos = start + total
            else:
                pos = start + 1
        del buf[:pos]
        return out


def throughput(decoder_cls, chunks, typed: bool, repeat: int = 5) -> float:
    """Best of ``repeat`` runs (the machine is shared: the best run is the least disturbed)."""
    best = 0.0
    for _ in range(repeat):
        dec = decoder_cls()
        t0 = time.perf_counter()
        count = 0
        for chunk in chunks:
            for pk in dec.feed(chunk):
                if typed:
                    parse_robot_packet(pk)
                count += 1
        best = max(best, count / (time.perf_counter() - t0))
    return best


def bench_decoding(n: int):
    frames = robot_stream(n)
    stream = b''.join(frames)
    chunked = [stream[i : i + 100] for i in range(0, len(stream), 100)]
    base = throughput(BitwiseCrcDecoder, frames, typed=False)
    print(f'decoding, {len(frames)} robot packets ({len(stream)} bytes), best of 5:')
    results = {}
    for label, chunks in (('one packet per datagram', frames), ('100-byte chunks', chunked)):
        framing = throughput(StreamDecoder, chunks, typed=False)
        typed = throughput(StreamDecoder, chunks, typed=True)
        results[label] = (framing, typed)
        print(f'  {label:24s} framing {framing:12,.0f} packets/s   framing+typed {typed:12,.0f} packets/s')
    framing, typed = results['one packet per datagram']
    print(
        f'  baseline (bit-wise CRC, one per datagram) {base:12,.0f} packets/s   '
        f'table CRC speed-up x{framing / base:.2f}'
    )
    # the robot sends 3 packets at 20 Hz = 60 packets/s
    print(f'  headroom of framing+typed over the robot stream (60 packets/s): x{typed / 60:,.0f}')


def crafted_datagram(size: int = 65507, length: int = 255) -> bytes:
    """The most candidate frames with a matching ETX (wrong CRC) that fit in ``size`` bytes."""
    buf, fixed = bytearray(size), bytearray(size)
    for i in range(size - length - 9):
        need = (
            (i, 0x5E),
            (i + 1, 0x02),
            (i + 2, 0x01),
            (i + 5, length),
            (i + 7 + length, 0x5E),
            (i + 8 + length, 0x0D),
        )
        if all(not fixed[k] or buf[k] == v for k, v in need):
            for k, v in need:
                buf[k], fixed[k] = v, 1
    return bytes(buf)


def per_candidate_crc_feed(data: bytes) -> int:
    """Baseline: the previous framer's loop, one table CRC over each candidate's bytes."""
    buf, table, pos, end, found = bytearray(data), p.CRC_TABLE, 0, len(data), 0
    while True:
        start = buf.find(p.STX, pos)
        if start < 0 or end - start < 6:
            return found
        pos = start
        length = buf[pos + 5]
        crc_at = pos + 6 + length
        if end - pos < length + 9 or buf[crc_at + 1 : crc_at + 3] != p.ETX:
            pos += 1
            continue
        crc = 0
        for i in range(pos + 2, crc_at):
            crc = table[crc ^ buf[i]]
        if crc != buf[crc_at]:
            pos += 1
            continue
        found += 1
        pos += length + 9


def bench_crafted():
    data = crafted_datagram()

    def best(fn):
        times = []
        for _ in range(3):
            t0 = time.perf_counter()
            fn()
            times.append(time.perf_counter() - t0)
        return min(times)

    decoder = StreamDecoder(accept_rids={p.RID_PMS5005})
    new = best(lambda: StreamDecoder(accept_rids={p.RID_PMS5005}).feed(data))
    decoder.feed(data)
    old = best(lambda: per_candidate_crc_feed(data))
    print(f'crafted {len(data)}-byte datagram ({decoder.counters["bad_crc"]} false candidates with a matching ETX):')
    print(
        f'  framer {new * 1e3:7.1f} ms   baseline (CRC per candidate) {old * 1e3:7.1f} ms   x{old / new:.1f} faster; '
        f'CRC steps {decoder.crc_steps} for {len(data)} bytes'
    )


def percentile(values, q):
    values = sorted(values)
    return values[min(len(values) - 1, int(q * len(values)))]


def report(label, samples_s):
    us = [s * 1e6 for s in samples_s]
    print(f'  {label:44s} median {statistics.median(us):8.1f} us   p99 {percentile(us, 0.99):8.1f} us   (n={len(us)})')


def wait_velocity(sock, expected: bytes, timeout=1.0):
    deadline = time.perf_counter() + timeout
    while True:
        remaining = deadline - time.perf_counter()
        if remaining <= 0:
            return None
        ready, _, _ = select.select([sock], [], [], remaining)
        if not ready:
            return None
        data, _ = sock.recvfrom(65536)
        if expected in data:
            return time.perf_counter()


def bench_latency_core(samples: int):
    robot = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    robot.bind(('127.0.0.1', 0))
    port = robot.getsockname()[1]
    host = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    frame = p.ack()
    raw = []
    for _ in range(samples):
        t0 = time.perf_counter()
        host.sendto(frame, ('127.0.0.1', port))
        robot.recvfrom(65536)
        raw.append(time.perf_counter() - t0)
    link = RobotLink('127.0.0.1', port)
    driver = X80Driver(load_robot_config(), link)
    link.open()
    while select.select([robot], [], [], 0.05)[0]:
        robot.recvfrom(65536)
    core = []
    for i in range(samples):
        v = 0.01 + 0.3 * (i % 30) / 30
        expected = driver.velocity_frame(driver.wheel_pulses(v, 0.0))
        t0 = time.perf_counter()
        driver.handle_twist(v, 0.0, time.monotonic())
        t1 = wait_velocity(robot, expected)
        if t1 is not None:
            core.append(t1 - t0)
    print('command latency:')
    report('baseline: bare loopback UDP send -> receive', raw)
    report('core: handle_twist -> DID 27 on robot socket', core)
    print(f'  core overhead over bare UDP: x{statistics.median(core) / statistics.median(raw):.2f}')
    robot.close()
    host.close()
    link.close()
    return statistics.median(raw)


def bench_latency_ros(samples: int, raw_median: float):
    import rclpy
    from geometry_msgs.msg import Twist

    env = dict(
        os.environ,
        ROS_DOMAIN_ID=str(150 + os.getpid() % 70),
        ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
        PYTHONUNBUFFERED='1',
    )
    os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')})
    robot = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    robot.bind(('127.0.0.1', 0))
    port = robot.getsockname()[1]
    exe = ROOT / 'ros_ws' / 'install' / 'lib' / 'x80sv_driver' / 'x80sv_driver_node'
    proc = subprocess.Popen(
        [
            str(ROOT / 'tools' / 'with_env'),
            str(exe),
            '--ros-args',
            '-p',
            'robot_ip:=127.0.0.1',
            '-p',
            f'robot_port:={port}',
            '-p',
            'send_setup:=false',
        ],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    rclpy.init()
    node = rclpy.create_node('bench_cmd_vel')
    pub = node.create_publisher(Twist, 'cmd_vel', 10)
    config = load_robot_config()
    shaper = X80Driver(config, RobotLink('127.0.0.1', port))
    try:
        deadline = time.monotonic() + 30
        while pub.get_subscription_count() == 0:
            if time.monotonic() > deadline or proc.poll() is not None:
                raise RuntimeError('x80sv_driver_node did not subscribe to cmd_vel')
            rclpy.spin_once(node, timeout_sec=0.1)
        time.sleep(0.5)
        latencies = []
        for i in range(samples):
            v = 0.01 + 0.3 * (i % 30) / 30
            expected = shaper.velocity_frame(shaper.wheel_pulses(v, 0.0))
            msg = Twist()
            msg.linear.x = v
            t0 = time.perf_counter()
            pub.publish(msg)
            t1 = wait_velocity(robot, expected)
            if t1 is not None:
                latencies.append(t1 - t0)
            time.sleep(0.005)
        report('ROS: publish Twist -> node -> DID 27 on UDP', latencies)
        print(
            f'  lost or late (> 1 s): {samples - len(latencies)};  vs bare UDP '
            f'x{statistics.median(latencies) / raw_median:.0f}'
        )
    finally:
        proc.send_signal(2)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
        node.destroy_node()
        rclpy.shutdown()
        robot.close()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--packets', type=int, default=30000)
    ap.add_argument('--samples', type=int, default=500)
    ap.add_argument('--no-ros', action='store_true', help='skip the latency through the ROS node')
    args = ap.parse_args(argv)
    bench_crafted()
    bench_decoding(args.packets)
    raw = bench_latency_core(args.samples)
    if not args.no_ros:
        bench_latency_ros(min(args.samples, 300), raw)
    return 0


if __name__ == '__main__':
    sys.exit(main())
