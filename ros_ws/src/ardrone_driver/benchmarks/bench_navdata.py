"""Navdata decode rate and command latency through the driver.

    ./tools/with_env .venv/bin/python ros_ws/src/ardrone_driver/benchmarks/bench_navdata.py [--no-ros]

1. Decode rate (packets/s) of demo and full-mode packets: the spec's 172-byte demo vector, the
   emulator's 500-byte demo packet, the emulator's 1916-byte full packet and the real 2120-byte
   capture; baseline: pyardrone 0.6.1 on the same bytes in the same process (it cannot decode the
   real capture: 216-byte GPS block). Also the encode rate of full packets (the emulator needs 200/s).
2. Command latency: a cmd_vel published from this process → the driver node (subprocess) → UDP →
   the emulator (in this process) records the PCMD arrival on the same monotonic clock. Baseline:
   the link alone (set_motion + forced send, no ROS) and the periodic 30 ms sending without the
   immediate send (what a purely timer-driven driver would give, computed from the same period).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

from ardrone_driver import at_commands as at
from ardrone_driver import navdata as nd
from ardrone_driver.drone_protocol import DroneProtocol
from ardrone_driver.link import LinkPhase
from ardrone_driver.loopback import LoopbackEmulator, link_for, pump

ROOT = Path(__file__).resolve().parents[4]
VECTORS = Path(__file__).resolve().parent.parent / 'test' / 'vectors'


def rate(fn, data, min_time=0.5):
    n, start = 0, time.perf_counter()
    while True:
        for _ in range(200):
            fn(data)
        n += 200
        elapsed = time.perf_counter() - start
        if elapsed >= min_time:
            return n / elapsed


def packets():
    proto = DroneProtocol()
    proto.navdata_trigger(0.0)
    proto.handle_datagram(at.config('general:navdata_demo', True).encode(1), 0.0)
    demo500 = proto.build_navdata()
    proto.handle_datagram(at.config('general:navdata_demo', False).encode(2), 0.0)
    full = proto.build_navdata()
    return proto, {
        'demo 172 B (spec vector)': (VECTORS / 'navdata_demo_example.bin').read_bytes(),
        'demo 500 B (emulator)': demo500,
        'full 1916 B (emulator)': full,
        'full 2120 B (real capture)': (VECTORS / 'node_ar_drone_full_capture.bin').read_bytes(),
    }


def bench_decode():
    try:
        from pyardrone.navdata import NavData
    except ImportError:
        NavData = None
    proto, cases = packets()
    print('== navdata decode rate (packets/s, single core)')
    print(f'{"packet":30s} {"ours":>10s} {"ours demo-only":>15s} {"pyardrone":>10s} {"ratio":>7s}')
    for name, data in cases.items():
        ours = rate(nd.decode, data)
        demo_only = rate(lambda d: nd.decode(d, decode_tags=(0,)), data)
        theirs = None
        if NavData is not None:
            try:
                NavData(data)
                theirs = rate(NavData, data)
            except Exception:  # pyardrone rejects the 216-byte GPS block
                theirs = None
        ratio = f'{ours / theirs:6.2f}x' if theirs else '   n/a'
        their_text = f'{theirs:10.0f}' if theirs else f'{"rejects":>10s}'
        print(f'{name:30s} {ours:10.0f} {demo_only:15.0f} {their_text} {ratio}')
    enc = rate(lambda _d: proto.build_navdata(), None)
    print(f'emulator full-packet build rate: {enc:.0f}/s (needs 200/s: {enc / 200:.0f}x headroom)')


def percentiles(values):
    values = sorted(values)
    return (statistics.mean(values) * 1e3, values[len(values) // 2] * 1e3, values[int(len(values) * 0.95)] * 1e3)


class PcmdClock:
    """Records the monotonic arrival time of each PCMD roll value at the emulator."""

    def __init__(self, emulator):
        self.arrivals = {}
        proto = emulator.protocol
        original = proto._on_pcmd

        def hook(cmd, now, original=original):
            self.arrivals.setdefault(round(at.int_to_float(cmd.args[1]), 4), time.monotonic())
            original(cmd, now)

        proto._on_pcmd = hook


def bench_link_latency(n=200):
    with LoopbackEmulator() as emu:
        clock = PcmdClock(emu)
        link = link_for(emu)
        pump(link, 5.0, lambda: link.phase == LinkPhase.RUNNING)
        lat = []
        for k in range(1, n + 1):
            value = round(k / 1000.0, 4)
            t0 = time.monotonic()
            link.set_motion(value, 0.0, 0.0, 0.0)
            link.tick(force=True)
            end = t0 + 0.5
            while value not in clock.arrivals and time.monotonic() < end:
                link.poll()
                time.sleep(0.0002)
            if value in clock.arrivals:
                lat.append(clock.arrivals[value] - t0)
        link.close()
    return lat


def bench_loop_delay(n=10):
    """CONFIG → ACK bit seen in navdata, with the emulator's dissertation preset (0.185 s each way)."""
    from ardrone_driver.emulator import PRESETS, EmulatorConfig
    from robot_common.impairment import Impairment

    preset = PRESETS['dissertation']
    config = EmulatorConfig(
        verbose=False,
        commands=Impairment(delay=preset['command_delay']),
        navdata=Impairment(delay=preset['navdata_delay']),
    )
    with LoopbackEmulator(config) as emu:
        link = link_for(emu, navdata_demo=False)
        pump(link, 20.0, lambda: link.phase == LinkPhase.RUNNING and not link.pending_configuration)
        rtts = []
        for k in range(n):
            link.configure('control:control_yaw', 1.75 + 0.01 * k)
            t0 = time.monotonic()
            pump(link, 3.0, lambda: bool(link.drone_state & nd.DroneState.COMMAND), period=0.001)
            rtts.append(time.monotonic() - t0)
            pump(link, 3.0, lambda: not link.pending_configuration, period=0.001)
        link.close()
    return rtts


def bench_driver_latency(n=150):
    import rclpy
    from geometry_msgs.msg import Twist

    domain = str(150 + os.getpid() % 50)
    env = dict(os.environ, ROS_DOMAIN_ID=domain, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    os.environ.update(ROS_DOMAIN_ID=domain, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    with LoopbackEmulator() as emu:
        clock = PcmdClock(emu)
        ports = emu.ports
        proc = subprocess.Popen(
            [
                str(ROOT / 'run'),
                'ardrone_driver',
                'ardrone_driver_node',
                '--ros-args',
                '-p',
                'drone_ip:=127.0.0.1',
                '-p',
                f'at_port:={ports["at"]}',
                '-p',
                f'navdata_port:={ports["navdata"]}',
                '-p',
                'cmd_vel_timeout:=5.0',
            ],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        rclpy.init()
        node = rclpy.create_node('bench_cmd_vel')
        pub = node.create_publisher(Twist, 'cmd_vel', 10)
        try:
            deadline = time.monotonic() + 30
            while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
                time.sleep(0.05)
            deadline = time.monotonic() + 20
            while emu.protocol.stats.configs < 7 and time.monotonic() < deadline:
                time.sleep(0.05)
            time.sleep(0.5)
            lat = []
            for k in range(1, n + 1):
                value = round(k / 1000.0, 4)
                msg = Twist()
                msg.linear.y = -value  # roll = -linear.y
                t0 = time.monotonic()
                pub.publish(msg)
                end = t0 + 0.5
                while value not in clock.arrivals and time.monotonic() < end:
                    time.sleep(0.0002)
                if value in clock.arrivals:
                    lat.append(clock.arrivals[value] - t0)
                time.sleep(0.01)
        finally:
            node.destroy_node()
            rclpy.shutdown()
            proc.send_signal(2)
            proc.wait(15)
    return lat


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument('--no-ros', action='store_true', help='skip the latency through the driver node')
    args = ap.parse_args(argv)
    bench_decode()
    print('== command latency (cmd arrives at the emulator), ms: mean / median / p95')
    link = bench_link_latency()
    print(f'link only (no ROS), forced send:   {len(link)} samples  %.2f / %.2f / %.2f' % percentiles(link))
    print('timer-only sending at 30 ms (analytic): mean 15.00, worst 30.00 + the link time above')
    loop = bench_loop_delay()
    print(
        f'loop delay, --preset dissertation (CONFIG → ACK bit in navdata, full mode): {len(loop)} samples  '
        '%.1f / %.1f / %.1f  (preset total 370 ms + ≤ 5 ms navdata period + ≤ 30 ms command period)' % percentiles(loop)
    )
    if not args.no_ros:
        drv = bench_driver_latency()
        print(f'cmd_vel → driver node → emulator:  {len(drv)} samples  %.2f / %.2f / %.2f' % percentiles(drv))
        print(f'driver overhead vs link only (median): {percentiles(drv)[1] / max(1e-9, percentiles(link)[1]):.1f}x')
    return 0


if __name__ == '__main__':
    sys.exit(main())
