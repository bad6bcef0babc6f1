"""Recorder throughput: 1 kB messages from a separate publisher process, drops counted, next to
the raw rclpy ping-pong rate measured in the same run.

    ./tools/with_env .venv/bin/python ros_ws/src/mcap_bag/benchmarks/bench_recorder.py \
        [--count 60000] [--rate 12000] [--size 1024]

Phases (each a separate process, on a private ROS_DOMAIN_ID, localhost only):
1. baseline: ping-pong between two rclpy processes (1 kB, reliable): round trips per second, and
   the one-way message rate of a plain rclpy subscriber callback (the rclpy executor's ceiling);
2. recorder: the installed ``record`` executable records ``/bench`` while a publisher process
   sends ``count`` pre-serialized 1 kB messages at ``rate`` msg/s (bursts every 5 ms), then
   as fast as it can. Reported: the recorder's sustained rate (messages / span of log times),
   published vs recorded (drops), and the ratios to the baselines.
"""

from __future__ import annotations

import argparse
import os
import random
import signal
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, '..', '..', '..', '..'))


_LETTERS = bytes(b'abcdefghijklmnopqrstuvwxyz0123456789' * 8)[:256]


def _payloads(size: int, distinct: int = 2048) -> list[bytes]:
    """CDR of std_msgs/String messages of ``size`` bytes in all (header + length + text + NUL),
    ``distinct`` different seeded random texts, so that zstd chunks (1 MiB) do real work."""
    rng = random.Random(size)
    table = bytes.maketrans(bytes(range(256)), _LETTERS)
    prefix = b'\x00\x01\x00\x00' + (size - 8).to_bytes(4, 'little')
    return [prefix + rng.randbytes(size - 9).translate(table) + b'\x00' for _ in range(distinct)]


def _node(name):
    import rclpy

    rclpy.init()
    return rclpy, rclpy.create_node(name)


def _reliable(depth):
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE)


def role_publisher(count: int, rate: float, size: int):
    from std_msgs.msg import String

    rclpy, node = _node('bench_publisher')
    pub = node.create_publisher(String, '/bench', _reliable(10000))
    deadline = time.monotonic() + 20
    while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(0.5)
    payloads = _payloads(size)
    burst_period = 0.005
    per_burst = max(1, int(rate * burst_period)) if rate > 0 else count
    start = time.monotonic()
    sent = 0
    while sent < count:
        for _ in range(min(per_burst, count - sent)):
            pub.publish(payloads[sent % len(payloads)])
            sent += 1
        if rate > 0:
            wait = start + sent / rate - time.monotonic()
            if wait > 0:
                time.sleep(wait)
    elapsed = time.monotonic() - start
    from rclpy.duration import Duration

    pub.wait_for_all_acked(Duration(seconds=10.0))
    print(f'PUBLISHED {sent} {elapsed:.6f}', flush=True)
    node.destroy_node()
    rclpy.shutdown()


def role_pong():
    from std_msgs.msg import String

    rclpy, node = _node('bench_pong')
    pub = node.create_publisher(String, '/pong', _reliable(100))
    node.create_subscription(String, '/ping', lambda m: pub.publish(m), _reliable(100), raw=True)
    print('READY', flush=True)
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass
    finally:
        rclpy.try_shutdown()


def role_ping(seconds: float, size: int):
    from rclpy.executors import SingleThreadedExecutor
    from std_msgs.msg import String

    rclpy, node = _node('bench_ping')
    pub = node.create_publisher(String, '/ping', _reliable(100))
    got = []
    node.create_subscription(String, '/pong', lambda m: got.append(1), _reliable(100), raw=True)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    data = _payloads(size, 1)[0]
    deadline = time.monotonic() + 20
    while (pub.get_subscription_count() < 1 or node.count_publishers('/pong') < 1) and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.01)
    time.sleep(0.5)
    trips = 0
    start = time.monotonic()
    while time.monotonic() - start < seconds:
        pub.publish(data)
        while not got:
            executor.spin_once(timeout_sec=1.0)
        got.clear()
        trips += 1
    elapsed = time.monotonic() - start
    print(f'PINGPONG {trips} {elapsed:.6f}', flush=True)
    rclpy.shutdown()


def role_plain_subscriber(expected: int):
    """A plain rclpy subscription callback per message (the executor's per-message ceiling)."""
    from rclpy.executors import SingleThreadedExecutor
    from std_msgs.msg import String

    rclpy, node = _node('bench_plain_subscriber')
    stamps = []
    node.create_subscription(String, '/bench', lambda m: stamps.append(time.monotonic()), _reliable(10000), raw=True)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    print('READY', flush=True)
    deadline = time.monotonic() + 60.0
    idle_since = None  # stop 3 s after the last message once messages have started coming
    while len(stamps) < expected and time.monotonic() < deadline:
        before = len(stamps)
        executor.spin_once(timeout_sec=0.1)
        if len(stamps) != before:
            idle_since = time.monotonic()
        elif idle_since is not None and time.monotonic() - idle_since > 3.0:
            break
    span = stamps[-1] - stamps[0] if len(stamps) > 1 else float('nan')
    print(f'PLAIN {len(stamps)} {span:.6f}', flush=True)
    rclpy.shutdown()


# ---------------------------------------------------------------------------- driver


def _spawn(env, *argv):
    return subprocess.Popen(
        [sys.executable, __file__, *argv], env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )


def _result(proc, tag, timeout=120):
    out, _ = proc.communicate(timeout=timeout)
    for line in out.splitlines():
        if line.startswith(tag):
            return line.split()[1:]
    raise RuntimeError(f'{tag} process failed:\n{out}')


def _wait_line(proc, tag):
    for line in proc.stdout:
        if line.startswith(tag):
            return
    raise RuntimeError(f'process exited before {tag}')


def _metadata_count(bag):
    import yaml

    try:
        with open(os.path.join(bag, 'metadata.yaml')) as handle:
            return yaml.safe_load(handle)['rosbag2_bagfile_information']['message_count']
    except (OSError, TypeError, KeyError):
        return -1


def run_recorder(env, count, rate, size, workdir, label):
    bag = os.path.join(workdir, f'bench_{label}')
    record = os.path.join(ROOT, 'ros_ws', 'install', 'lib', 'mcap_bag', 'record')
    recorder = subprocess.Popen(
        [record, '-o', bag, '--topics', '/bench'], env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )
    _wait_line(recorder, '[INFO]')  # "recording to ... ready"
    publisher = _spawn(env, '--role', 'publisher', '--count', str(count), '--rate', str(rate), '--size', str(size))
    sent, pub_elapsed = _result(publisher, 'PUBLISHED')
    sent, pub_elapsed = int(sent), float(pub_elapsed)
    last, stable_since = -2, time.monotonic()
    while time.monotonic() - stable_since < 1.5:  # wait until the flushed count stops growing
        now = _metadata_count(bag)
        if now != last:
            last, stable_since = now, time.monotonic()
        time.sleep(0.2)
    recorder.send_signal(signal.SIGINT)
    recorder.communicate(timeout=30)
    from mcap_bag.bag_reader import BagReader

    reader = BagReader(bag)
    recorded = reader.topics['/bench'].message_count if '/bench' in reader.topics else 0
    span = reader.duration_ns * 1e-9
    return {
        'sent': sent,
        'offered_rate': sent / pub_elapsed,
        'recorded': recorded,
        'drops': sent - recorded,
        'rate': recorded / span if span > 0 else float('nan'),
        'exit': recorder.returncode,
        'size': reader.size,
    }


def writer_only_rate(workdir, count, size):
    """The core's ceiling: BagWriter.write of ``count`` payloads, flushed every 0.5 s worth."""
    from mcap_bag.bag_writer import BagWriter
    from mcap_bag.qos_yaml import make_profile

    writer = BagWriter(os.path.join(workdir, 'core'))
    index = writer.add_topic('/bench', 'std_msgs/msg/String', [make_profile()])
    payloads = _payloads(size)
    start = time.perf_counter()
    now = time.time_ns()
    for k in range(count):
        writer.write(index, payloads[k % len(payloads)], now + k, now + k)
        if k % 5000 == 4999:
            writer.flush()
    writer.close()
    return count / (time.perf_counter() - start)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--role', default='driver')
    parser.add_argument('--count', type=int, default=60000)
    parser.add_argument('--rate', type=float, default=12000.0, help='offered msg/s (0: max)')
    parser.add_argument('--size', type=int, default=1024)
    parser.add_argument('--seconds', type=float, default=3.0, help='ping-pong duration')
    args = parser.parse_args()
    if args.role == 'publisher':
        return role_publisher(args.count, args.rate, args.size)
    if args.role == 'pong':
        return role_pong()
    if args.role == 'ping':
        return role_ping(args.seconds, args.size)
    if args.role == 'plain':
        return role_plain_subscriber(args.count)

    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(random.randint(150, 200))
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['PYTHONPATH'] = os.pathsep.join([os.path.join(ROOT, 'ros_ws', 'src', 'mcap_bag'), env.get('PYTHONPATH', '')])
    print(
        f'machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}; '
        f'{args.size} B messages, domain {env["ROS_DOMAIN_ID"]}'
    )

    with tempfile.TemporaryDirectory() as workdir:
        core_rate = writer_only_rate(workdir, args.count, args.size)
    print(f'BagWriter.write alone (no ROS):   {core_rate:10.0f} messages/s (zstd chunks, in-process)')

    pong = _spawn(env, '--role', 'pong')
    _wait_line(pong, 'READY')
    trips, elapsed = _result(
        _spawn(env, '--role', 'ping', '--seconds', str(args.seconds), '--size', str(args.size)), 'PINGPONG'
    )
    pong.send_signal(signal.SIGINT)
    pong.communicate(timeout=10)
    pingpong = int(trips) / float(elapsed)
    print(
        f'baseline rclpy ping-pong:         {pingpong:10.0f} round trips/s '
        f'({2 * pingpong:.0f} messages/s through two rclpy executors)'
    )

    plain = _spawn(env, '--role', 'plain', '--count', str(args.count))
    _wait_line(plain, 'READY')
    publisher = _spawn(env, '--role', 'publisher', '--count', str(args.count), '--rate', '0', '--size', str(args.size))
    _result(publisher, 'PUBLISHED')
    got, span = _result(plain, 'PLAIN')
    plain_rate = int(got) / float(span)
    print(
        f'baseline rclpy plain subscriber:  {plain_rate:10.0f} messages/s '
        f'({int(got)} of {args.count} received, callback per message)'
    )

    with tempfile.TemporaryDirectory() as workdir:
        for label, rate in (('paced', args.rate), ('max', 0.0)):
            r = run_recorder(env, args.count, rate, args.size, workdir, label)
            offered = f'{args.rate:.0f} msg/s offered' if rate else 'publisher flat out'
            print(
                f'recorder ({offered:>22}): {r["rate"]:10.0f} messages/s sustained, '
                f'{r["recorded"]} of {r["sent"]} recorded, drops {r["drops"]}, '
                f'publisher managed {r["offered_rate"]:.0f} msg/s, exit {r["exit"]}, '
                f'bag {r["size"] / 1e6:.1f} MB'
            )
            print(
                f'    ratio to ping-pong round trips: {r["rate"] / pingpong:.2f}, '
                f'to plain subscriber: {r["rate"] / plain_rate:.2f}'
            )


if __name__ == '__main__':
    main()
