"""Live-view bridge throughput and added latency, against a direct rclpy subscriber in the same run.

    ./tools/with_env .venv/bin/python ros_ws/src/live_view/benchmarks/bench_bridge.py [--seconds 5]

Everything runs on a private ROS_DOMAIN_ID, localhost only; the bridge listens on 127.0.0.1 on a
free port. The Foxglove client is the npm @foxglove/ws-protocol FoxgloveClient (test/ws_client,
installed with ``npm ci`` if missing); it time-stamps every message on arrival.

1. ``sonar_height``-sized messages (sensor_msgs/Range, 52 B of CDR) and 100 kB messages
   (sensor_msgs/Image) published at a fixed rate, then as fast as the publisher can: messages/s
   and latency (publish stamp → arrival) at the direct rclpy subscriber and at the WebSocket
   client; the added latency is the difference of the medians (at saturation the latencies are
   queueing, only the rates mean something).
2. The demo graph (quad_sim_node + altitude_controller flying the mission in /ardrone,
   unicycle_sim_node + nav_fsm_node driving to a goal in /x80sv): the client subscribes to every
   channel; per topic the direct subscriber's messages (by content: the CDR after its header,
   trailing padding stripped, which a same-process copy lacks) must all reach the client: zero
   drops, and the bridge's /diagnostics must report no full outbox. Exit 1 otherwise.
"""

from __future__ import annotations

import argparse
import collections
import hashlib
import os
import random
import shutil
import subprocess
import sys
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, '..', '..', '..', '..'))
INSTALL = os.path.join(ROOT, 'ros_ws', 'install')
CLIENT_DIR = os.path.join(ROOT, 'test', 'ws_client')


def executable(package: str, name: str) -> str:
    return os.path.join(INSTALL, 'lib', package, name)


def start(argv, env, label):
    proc = subprocess.Popen(argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines: list[str] = []
    threading.Thread(target=lambda: lines.extend(proc.stdout), daemon=True).start()
    proc.lines, proc.label = lines, label
    return proc


def wait_line(proc, needle: str, timeout: float = 60.0) -> str:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for line in list(proc.lines):
            if needle in line:
                return line
        if proc.poll() is not None:
            break
        time.sleep(0.05)
    raise SystemExit(f'bench_bridge: {proc.label} did not print {needle!r}:\n' + ''.join(proc.lines[-20:]))


def stop(proc):
    if proc.poll() is None:
        proc.send_signal(2)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


class Client:
    """bench_client.js: one line per message (topic, arrival ms, stamp ms, md5)."""

    def __init__(self, port: int, topics: list[str]):
        self.proc = subprocess.Popen(
            [
                'node',
                os.path.join(HERE, 'bench_client.js'),
                os.path.join(CLIENT_DIR, 'node_modules'),
                f'ws://127.0.0.1:{port}',
                *topics,
            ],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        self.lines: list[str] = []
        self.err: list[str] = []
        threading.Thread(target=lambda: self.lines.extend(self.proc.stdout), daemon=True).start()
        threading.Thread(target=lambda: self.err.extend(self.proc.stderr), daemon=True).start()

    def wait_subscribed(self, n: int, timeout: float = 30.0):
        deadline = time.monotonic() + timeout
        while sum(1 for e in self.err if e.startswith('subscribed')) < n:
            if time.monotonic() > deadline:
                raise SystemExit('bench_bridge: the client did not subscribe: ' + ''.join(self.err[-5:]))
            time.sleep(0.05)

    def finish(self) -> list[tuple[str, float, float, str]]:
        self.proc.stdin.close()
        self.proc.wait(timeout=30)
        time.sleep(0.2)
        out = []
        for line in self.lines:
            topic, arrival, stamp, digest = line.rstrip('\n').split('\t')
            out.append((topic, float(arrival) / 1e3, float(stamp) / 1e3, digest))
        return out


def percentile(values, q):
    values = sorted(values)
    return values[min(len(values) - 1, int(q * len(values)))] if values else float('nan')


def rate(times):
    return (len(times) - 1) / (times[-1] - times[0]) if len(times) > 1 and times[-1] > times[0] else float('nan')


BENCH_QOS_DEPTH = 100


def message_for(kind: str):
    from sensor_msgs.msg import Image, Range

    if kind == 'sonar_height':
        msg = Range(radiation_type=Range.ULTRASOUND, field_of_view=0.5, min_range=0.0, max_range=6.0)
        msg.header.frame_id = 'ardrone/sonar'
        return Range, msg
    msg = Image(height=100, width=1000, encoding='mono8', step=1000, data=bytes(100_000))
    msg.header.frame_id = 'camera'
    return Image, msg


def role_direct(kind: str):
    """The baseline: a plain rclpy subscriber in its own process (like the bridge), printing
    arrival and stamp of every message when stdin closes."""
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    cls, _ = message_for(kind)
    rclpy.init()
    node = rclpy.create_node('bench_direct')
    got = []
    node.create_subscription(
        cls,
        f'/bench/{kind}',
        lambda m: got.append((time.time(), m.header.stamp.sec + m.header.stamp.nanosec * 1e-9)),
        QoSProfile(depth=BENCH_QOS_DEPTH, reliability=ReliabilityPolicy.RELIABLE),
    )
    done = threading.Event()
    threading.Thread(target=lambda: (sys.stdin.read(), done.set()), daemon=True).start()
    print('ready', flush=True)
    while not done.is_set():
        rclpy.spin_once(node, timeout_sec=0.05)
    for arrival, stamp in got:
        print(f'{arrival:.6f} {stamp:.6f}')
    sys.stdout.flush()


def synthetic(node, env, port, kind: str, seconds: float, hz: float | None):
    """Publish ``kind`` messages at ``hz`` (None = as fast as possible) for ``seconds``; returns
    figures for the direct subscriber and the client."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    topic = f'/bench/{kind}'
    qos = QoSProfile(depth=BENCH_QOS_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
    cls, msg = message_for(kind)
    pub = node.create_publisher(cls, topic, qos)
    baseline = subprocess.Popen(
        [sys.executable, __file__, '--role', 'direct', '--kind', kind],
        env=env,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    if baseline.stdout.readline().strip() != 'ready':
        raise SystemExit('bench_bridge: the direct subscriber did not start')
    client = Client(port, [topic])
    client.wait_subscribed(1)
    deadline = time.monotonic() + 20
    while pub.get_subscription_count() < 2 and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.5)
    sent = 0
    stamps = []
    first_stamp = time.time()
    t_end = time.monotonic() + seconds + 1.0
    next_t = time.monotonic()
    while time.monotonic() < t_end:
        now = time.time()
        stamps.append(now)
        msg.header.stamp.sec = int(now)
        msg.header.stamp.nanosec = int((now - int(now)) * 1e9)
        if kind == 'sonar_height':
            msg.range = 1.0 + 0.001 * (sent % 1000)
        pub.publish(msg)
        sent += 1
        if hz is not None:
            next_t += 1.0 / hz
            delay = next_t - time.monotonic()
            if delay > 0:
                time.sleep(delay)
    time.sleep(1.5)
    # the first second is left out on both sides: the subscriptions are matching then
    counted_from = first_stamp + 1.0
    arrivals = [(a, s) for t, a, s, _ in client.finish() if t == topic and s >= counted_from]
    out, _ = baseline.communicate('', timeout=60)
    direct = [
        (a, s)
        for a, s in (tuple(map(float, line.split())) for line in out.splitlines() if line.strip())
        if s >= counted_from
    ]
    sent = sum(1 for s in stamps if s >= counted_from)
    node.destroy_publisher(pub)
    return {
        'sent': sent,
        'direct': len(direct),
        'client': len(arrivals),
        'direct_rate': rate([a for a, _ in direct]),
        'client_rate': rate([a for a, _ in arrivals]),
        'direct_lat': [a - s for a, s in direct],
        'client_lat': [a - s for a, s in arrivals],
    }


def report_synthetic(label, r):
    dl, cl = r['direct_lat'], r['client_lat']
    d50, c50 = percentile(dl, 0.5) * 1e3, percentile(cl, 0.5) * 1e3
    print(
        f'  {label}: sent {r["sent"]}, direct {r["direct"]} ({r["direct_rate"]:.0f} msg/s), '
        f'bridge client {r["client"]} ({r["client_rate"]:.0f} msg/s, '
        f'{r["client_rate"] / r["direct_rate"]:.2f} x direct)'
    )
    print(
        f'    latency median/p99: direct {d50:.2f}/{percentile(dl, 0.99) * 1e3:.2f} ms, '
        f'bridge {c50:.2f}/{percentile(cl, 0.99) * 1e3:.2f} ms; added by the bridge {c50 - d50:.2f} ms (median)'
    )


def demo_graph(node, env, port, seconds: float):
    """Every topic of the demo's drone and ground-robot graphs through the bridge: per-topic rates
    and messages the direct subscriber got that the client did not."""
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped
    from rclpy.qos import QoSProfile, ReliabilityPolicy, DurabilityPolicy
    from std_msgs.msg import Empty
    from live_view.nodes.foxglove_bridge import qos_for
    from live_view.core import is_hidden, message_class

    params = os.path.join(INSTALL, 'share', 'robot_common', 'config', 'x80sv.yaml')
    world = os.path.join(INSTALL, 'share', 'quad_sim', 'worlds', 'office_room.yaml')
    procs = [
        start(
            [
                executable('quad_sim', 'quad_sim_node'),
                '--ros-args',
                '-r',
                '__ns:=/ardrone',
                '-p',
                'actuator_delay:=0.37',
            ],
            env,
            'quad_sim_node',
        ),
        start(
            [executable('altitude_control', 'altitude_controller'), '--ros-args', '-r', '__ns:=/ardrone'],
            env,
            'altitude_controller',
        ),
        start(
            [
                executable('quad_sim', 'unicycle_sim_node'),
                '--ros-args',
                '-r',
                '__ns:=/x80sv',
                '--params-file',
                params,
                '-p',
                f'world:={world}',
            ],
            env,
            'unicycle_sim_node',
        ),
        start(
            [executable('nav_fsm', 'nav_fsm_node'), '--ros-args', '-r', '__ns:=/x80sv', '--params-file', params],
            env,
            'nav_fsm_node',
        ),
    ]
    try:
        for proc in procs:
            wait_line(proc, 'ready')
        time.sleep(2.0)  # discovery
        topics = {t: types[0] for t, types in node.get_topic_names_and_types() if not is_hidden(t)}
        direct = collections.defaultdict(list)
        subs = []

        def content(data: bytes) -> str:
            # as bench_client.js: after the encapsulation header, without trailing zero bytes (the
            # alignment padding is in the copy other processes get, not in a same-process one)
            return hashlib.md5(bytes(data[4:]).rstrip(b'\x00')).hexdigest()

        for topic, type_name in topics.items():
            qos = qos_for(node.get_publishers_info_by_topic(topic), 25, 25)
            subs.append(
                node.create_subscription(
                    message_class(type_name),
                    topic,
                    lambda data, topic=topic: direct[topic].append((time.time(), content(data))),
                    qos,
                    raw=True,
                )
            )
        bridge_diag = []
        subs.append(
            node.create_subscription(
                DiagnosticArray,
                '/diagnostics',
                lambda m: bridge_diag.extend(s for s in m.status if s.name.endswith('foxglove_bridge: clients')),
                50,
            )
        )
        client = Client(port, ['*'])
        client.wait_subscribed(len(topics) - 1, timeout=60)  # all but those appearing later
        time.sleep(1.0)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
        takeoff = node.create_publisher(Empty, '/ardrone/takeoff', latched)
        mission = node.create_publisher(Empty, '/ardrone/start_mission', latched)
        goal_pub = node.create_publisher(PoseStamped, '/x80sv/goal_pose', latched)
        time.sleep(1.0)
        takeoff.publish(Empty())
        goal = PoseStamped()
        goal.header.frame_id = 'odom'
        goal.pose.position.x, goal.pose.position.y, goal.pose.orientation.w = 1.0, 1.0, 1.0
        goal_pub.publish(goal)
        t0 = time.time()
        time.sleep(4.0)
        mission.publish(Empty())
        time.sleep(max(0.0, seconds - 4.0))
        t1 = time.time()
        time.sleep(1.5)
        received = collections.defaultdict(collections.Counter)
        client_times = collections.defaultdict(list)
        for topic, arrival, _stamp, digest in client.finish():
            received[topic][digest] += 1
            client_times[topic].append(arrival)
        for sub in subs:
            node.destroy_subscription(sub)
        print(f'  {"topic":44s} {"direct msg/s":>12s} {"bridge msg/s":>12s} {"missing":>8s}')
        total_missing = total = 0
        for topic in sorted(direct):
            window = collections.Counter(d for t, d in direct[topic] if t0 + 1.0 <= t <= t1 - 1.0)
            missing = sum(max(0, n - received[topic][d]) for d, n in window.items())
            total_missing += missing
            total += sum(window.values())
            in_window = [t for t, _ in direct[topic] if t0 <= t <= t1]
            c_window = [t for t in client_times[topic] if t0 <= t <= t1]
            print(f'  {topic:44s} {len(in_window) / (t1 - t0):12.1f} {len(c_window) / (t1 - t0):12.1f} {missing:8d}')
        outbox_full = max(
            (int(v.value) for s in bridge_diag for v in s.values if v.key.startswith('slow client outbox full')),
            default=0,
        )
        oversize = max(
            (int(v.value) for s in bridge_diag for v in s.values if v.key.startswith('dropped (larger')), default=0
        )
        print(
            f'  demo graph: {len(direct)} topics, {total} messages in the window, {total_missing} missing at '
            f'the client; bridge diagnostics: outbox full {outbox_full} times, {oversize} oversize drops '
            f'-> {"keeps up, zero drops" if total_missing == 0 and outbox_full == 0 else "DROPS"}'
        )
        return total_missing == 0 and outbox_full == 0
    finally:
        for proc in procs:
            stop(proc)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seconds', type=float, default=5.0, help='length of each phase [s]')
    parser.add_argument('--role', choices=['direct'], help=argparse.SUPPRESS)
    parser.add_argument('--kind', help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.role == 'direct':
        role_direct(args.kind)
        return 0
    if shutil.which('node') is None or shutil.which('npm') is None:
        print('bench_bridge: skipped: node/npm not installed (the client is npm @foxglove/ws-protocol)')
        return 0
    if not os.path.isdir(os.path.join(CLIENT_DIR, 'node_modules', '@foxglove', 'ws-protocol')):
        subprocess.run(['npm', 'ci', '--no-audit', '--no-fund', '--loglevel=error'], cwd=CLIENT_DIR, check=True)
    env = dict(os.environ, ROS_DOMAIN_ID=str(random.randint(150, 200)), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    os.environ.update(env)
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    bridge = start(
        [executable('live_view', 'foxglove_bridge'), '--ros-args', '-p', 'port:=0', '-p', 'address:=127.0.0.1'],
        env,
        'foxglove_bridge',
    )
    rclpy.init()
    node = rclpy.create_node('bench_bridge')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    ok = True
    try:
        line = wait_line(bridge, 'ready on ws://')
        port = int(line.split('ready on ws://127.0.0.1:')[1].split()[0])
        print(
            f'bench_bridge: foxglove_bridge on port {port}, domain {env["ROS_DOMAIN_ID"]}, {args.seconds:.0f} s phases'
        )
        for kind, hz in (
            ('sonar_height', 200.0),
            ('sonar_height', 1000.0),
            ('sonar_height', None),
            ('image_100kB', 30.0),
            ('image_100kB', 200.0),
            ('image_100kB', None),
        ):
            r = synthetic(node, env, port, kind, args.seconds, hz)
            report_synthetic(f'{kind} at {hz:.0f} Hz' if hz else f'{kind} as fast as possible', r)
        ok = demo_graph(node, env, port, max(10.0, 2 * args.seconds))
    finally:
        executor.shutdown(timeout_sec=5)
        spinner.join(timeout=5)
        node.destroy_node()
        rclpy.try_shutdown()
        stop(bridge)
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
