"""Live view acceptance: quad_sim_node + altitude_controller in /ardrone and live_view's
foxglove_bridge, driven by an independent Foxglove WebSocket client (npm @foxglove/ws-protocol's
FoxgloveClient over ``ws``, subprotocol ``foxglove.sdk.v1``, in test/ws_client).

The client subscribes to /ardrone/sonar_height and the test decodes the forwarded CDR bytes with
the rosbags library from nothing but the advertised ``ros2msg`` schema; it takes off and sends a
set-point through client publish (JSON and CDR) and sees the drone climb; it switches the
controller through the parameters capability; it calls a ROS service, reads the connection graph,
follows sim time and fetches a package:// asset (and is refused one outside the share dir).
"""

from __future__ import annotations

import base64
import json
import queue
import shutil
import subprocess
import threading
import time
from pathlib import Path

import pytest
from ros_harness import MATCH_SETTLE_S
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64

pytestmark = [pytest.mark.ros, pytest.mark.slow]

CLIENT_DIR = Path(__file__).resolve().parent / 'ws_client'
#: foxglove_bridge's default asset_uri_allowlist (live_view.core.DEFAULT_ASSET_URI_ALLOWLIST)
ASSETS = [r'^package://(?:[-\w%]+/)*[-\w%.]+\.(?:dae|fbx|glb|gltf|jpeg|jpg|mtl|obj|png|stl|tif|tiff|urdf|webp|xacro)$']
REAL_TIME_FACTOR = 2.0


def ensure_client() -> str:
    """The node executable, with the client's npm packages installed (``npm ci``)."""
    node, npm = shutil.which('node'), shutil.which('npm')
    if node is None or npm is None:
        pytest.skip('node/npm not installed: the independent Foxglove client (npm @foxglove/ws-protocol) cannot run')
    if not (CLIENT_DIR / 'node_modules' / '@foxglove' / 'ws-protocol').is_dir():
        subprocess.run(
            [npm, 'ci', '--no-audit', '--no-fund', '--loglevel=error'], cwd=CLIENT_DIR, check=True, timeout=300
        )
    return node


class WsClient:
    """The Node client as a subprocess: JSON commands in, JSON events out (see client.js)."""

    def __init__(self, node: str, url: str):
        self.proc = subprocess.Popen(
            [node, str(CLIENT_DIR / 'client.js'), url],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            bufsize=1,
        )
        self.events: queue.Queue = queue.Queue()
        self.seen: list[dict] = []
        self.stderr: list[str] = []
        threading.Thread(target=self._read, daemon=True).start()
        threading.Thread(target=lambda: self.stderr.extend(self.proc.stderr), daemon=True).start()

    def _read(self):
        for line in self.proc.stdout:
            self.events.put(json.loads(line))

    def send(self, **cmd):
        self.proc.stdin.write(json.dumps(cmd) + '\n')
        self.proc.stdin.flush()

    def wait(self, predicate, timeout: float, what: str) -> dict:
        """The first event (seen before or arriving within ``timeout``) that ``predicate`` accepts."""
        for event in self.seen:
            if predicate(event):
                return event
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise AssertionError(f'no {what} within {timeout} s; client stderr: {"".join(self.stderr)[-2000:]}')
            try:
                event = self.events.get(timeout=left)
            except queue.Empty:
                continue
            if event['event'] != 'message':  # data messages are many: keep only control events
                self.seen.append(event)
            if predicate(event):
                return event

    def close(self):
        try:
            self.send(cmd='close')
            self.proc.stdin.close()
            self.proc.wait(timeout=5)
        except Exception:
            self.proc.kill()
            self.proc.wait()


def decoder(channel: dict):
    """A function bytes → message built from the channel's advertised schema alone (rosbags)."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg(channel['schema'], channel['schemaName']))
    return lambda data: store.deserialize_cdr(data, channel['schemaName'])


def test_foxglove_client_sees_decodes_commands_and_tunes_the_drone(launcher, probe, tmp_path):
    node = ensure_client()
    sim = launcher.run(
        'quad_sim',
        'quad_sim_node',
        ros_args=['-r', '__ns:=/ardrone'],
        params={'real_time_factor': REAL_TIME_FACTOR, 'noise_std': 0.002, 'seed': 1},
    )
    ctl = launcher.run(
        'altitude_control',
        'altitude_controller',
        ros_args=['-r', '__ns:=/ardrone'],
        params={'use_sim_time': True, 'controller': 'pv'},
    )
    allowlist = tmp_path / 'assets.yaml'  # regular expressions do not survive -p: a parameter file
    allowlist.write_text(
        json.dumps(
            {
                'foxglove_bridge': {
                    'ros__parameters': {'asset_uri_allowlist': [*ASSETS, r'^package://live_view/package\.xml$']}
                }
            }
        )
    )
    bridge = launcher.run(
        'live_view',
        'foxglove_bridge',
        ros_args=['--params-file', str(allowlist)],
        params={'port': 0, 'address': '127.0.0.1', 'use_sim_time': True, 'graph_poll_period': 0.5},
    )
    sim.wait_for_output('ready', timeout=30)
    ctl.wait_for_output('ready', timeout=30)
    port = int(bridge.wait_for_output(r'ready on ws://127\.0\.0\.1:(\d+)', timeout=30).group(1))
    client = WsClient(node, f'ws://127.0.0.1:{port}')
    try:
        info = client.wait(lambda e: e['event'] == 'serverInfo', 20, 'serverInfo')['info']
        assert {'clientPublish', 'parameters', 'services', 'connectionGraph', 'assets', 'time'} <= set(
            info['capabilities']
        )
        assert info['supportedEncodings'][0] == 'json' and 'cdr' in info['supportedEncodings']

        channels = {}

        def bridge_publishes(topic):
            """Wait until the bridge's publisher for a client channel is in the graph."""
            probe.wait_until(
                lambda: any(i.node_name == 'foxglove_bridge' for i in probe.node.get_publishers_info_by_topic(topic)),
                10,
                f'the bridge publishing {topic}',
            )
            time.sleep(MATCH_SETTLE_S)  # the subscriber's side of the match (see ros_harness)

        def advertised(topic):
            def check(event):
                if event['event'] == 'advertise':
                    channels.update({c['topic']: c for c in event['channels']})
                return topic in channels

            client.wait(check, 30, f'advertise of {topic}')
            return channels[topic]

        sonar = advertised('/ardrone/sonar_height')
        assert (sonar['encoding'], sonar['schemaEncoding'], sonar['schemaName']) == (
            'cdr',
            'ros2msg',
            'sensor_msgs/msg/Range',
        )
        assert '\n' + '=' * 80 + '\nMSG: std_msgs/Header\n' in sonar['schema']
        state_channel = advertised('/ardrone/state')
        decode_range, decode_state = decoder(sonar), decoder(state_channel)
        client.send(cmd='subscribe', topic='/ardrone/sonar_height')
        client.send(cmd='subscribe', topic='/ardrone/state')

        heights, states = [], []

        def data(predicate):
            def check(event):
                if event['event'] != 'message':
                    return False
                raw = base64.b64decode(event['base64'])
                assert raw[:4] == b'\x00\x01\x00\x00'  # little-endian CDR, forwarded as it was
                if event['topic'] == '/ardrone/sonar_height':
                    heights.append(decode_range(raw).range)
                elif event['topic'] == '/ardrone/state':
                    state = decode_state(raw)  # FlightState (label); std_msgs/String (data) before it
                    states.append(state.label if hasattr(state, 'label') else state.data)
                return predicate()

            return check

        client.wait(data(lambda: len(heights) >= 3), 20, 'three sonar_height messages')
        assert all(h < 0.1 for h in heights)  # on the ground

        # client publish, JSON: take off
        client.send(cmd='advertise', topic='/ardrone/takeoff', encoding='json', schemaName='std_msgs/msg/Empty')
        takeoff = client.wait(
            lambda e: e['event'] == 'advertised' and e['topic'] == '/ardrone/takeoff', 10, 'client channel'
        )['channelId']
        bridge_publishes('/ardrone/takeoff')
        client.send(cmd='send', channelId=takeoff, json={})
        client.wait(data(lambda: 'hovering' in states), 60, 'hovering after the client took off')

        # parameters capability: choose PV-MRAC from Foxglove
        name = '/ardrone/altitude_controller.controller'
        client.send(cmd='getParameters', names=[], id='all')
        listed = client.wait(lambda e: e['event'] == 'parameterValues' and e.get('id') == 'all', 20, 'parameter list')
        values = {p['name']: p['value'] for p in listed['parameters']}
        assert values[name] == 'pv' and any(n.startswith('/ardrone/quad_sim.') for n in values), sorted(
            {n.split('.')[0] for n in values}
        )
        assert isinstance(values['/ardrone/altitude_controller.sample_time'], float)
        client.send(cmd='setParameters', parameters=[{'name': name, 'value': 'pv_mrac'}], id='set')
        answer = client.wait(lambda e: e['event'] == 'parameterValues' and e.get('id') == 'set', 20, 'set answer')
        assert {p['name']: p['value'] for p in answer['parameters']} == {name: 'pv_mrac'}
        ctl.wait_for_output('controller pv → pv_mrac', timeout=10)

        # client publish, CDR: a set-point of 1.8 m; the drone climbs from its ~1 m hover
        start = max(heights[-5:])
        client.send(
            cmd='advertise',
            topic='/ardrone/altitude_setpoint',
            encoding='cdr',
            schemaName='std_msgs/msg/Float64',
            schemaEncoding='ros2msg',
            schema='float64 data\n',
        )
        setpoint = client.wait(
            lambda e: e['event'] == 'advertised' and e['topic'] == '/ardrone/altitude_setpoint', 10, 'client channel'
        )['channelId']
        bridge_publishes('/ardrone/altitude_setpoint')
        client.send(
            cmd='send', channelId=setpoint, base64=base64.b64encode(serialize_message(Float64(data=1.8))).decode()
        )
        client.wait(data(lambda: heights[-1] > 1.7), 60, 'the climb to the 1.8 m set-point')
        assert start < 1.3

        # a NaN set-point in JSON is rejected by the bridge, never published
        client.send(
            cmd='advertise', topic='/ardrone/altitude_setpoint', encoding='json', schemaName='std_msgs/msg/Float64'
        )
        json_setpoint = client.wait(
            lambda e: (
                e['event'] == 'advertised' and e['channelId'] != setpoint and e['topic'] == '/ardrone/altitude_setpoint'
            ),
            10,
            'json channel',
        )['channelId']
        client.send(cmd='send', channelId=json_setpoint, json={'data': 'high'})
        bridge.wait_for_output(
            r'client message for /ardrone/altitude_setpoint rejected: .*expected a number', timeout=10
        )

        # services capability: read the controller back through its get_parameters service
        client.wait(
            lambda e: (
                e['event'] == 'advertiseServices'
                and any(s['name'] == '/ardrone/altitude_controller/get_parameters' for s in e['services'])
            ),
            20,
            'services',
        )
        client.send(
            cmd='callService',
            service='/ardrone/altitude_controller/get_parameters',
            callId=7,
            json={'names': ['controller']},
        )
        response = client.wait(
            lambda e: e['event'] in ('serviceCallResponse', 'serviceCallFailure') and e.get('callId') == 7,
            20,
            'service response',
        )
        assert response['event'] == 'serviceCallResponse', response
        assert json.loads(response['text'])['values'][0]['string_value'] == 'pv_mrac'

        # connection graph
        client.send(cmd='subscribeConnectionGraph')
        graph = client.wait(
            lambda e: (
                e['event'] == 'connectionGraphUpdate'
                and any(t['name'] == '/ardrone/sonar_height' for t in e['graph'].get('publishedTopics', []))
            ),
            20,
            'graph',
        )
        publishers = {t['name']: t['publisherIds'] for t in graph['graph']['publishedTopics']}
        assert publishers['/ardrone/sonar_height'] == ['/ardrone/quad_sim']

        # time: /clock (sim time, running at REAL_TIME_FACTOR) as server time
        first = client.wait(lambda e: e['event'] == 'time', 10, 'server time')
        later = client.wait(
            lambda e: e['event'] == 'time' and int(e['timestamp']) > int(first['timestamp']) + 10**9,
            10,
            'server time one sim second later',
        )
        assert int(later['timestamp']) > int(first['timestamp'])

        # assets: a file under share/live_view, and a refusal of traversal
        client.send(cmd='fetchAsset', uri='package://live_view/package.xml', requestId=1)
        ok = client.wait(lambda e: e['event'] == 'fetchAssetResponse' and e['requestId'] == 1, 10, 'asset')
        assert ok['status'] == 0 and b'<name>live_view</name>' in base64.b64decode(ok['base64'])
        client.send(cmd='fetchAsset', uri='package://live_view/../quad_sim/package.xml', requestId=2)
        refused = client.wait(lambda e: e['event'] == 'fetchAssetResponse' and e['requestId'] == 2, 10, 'refusal')
        assert refused['status'] == 1
        # a file of the package that the allowlist does not name (the stock default: meshes, URDF, …)
        client.send(cmd='fetchAsset', uri='package://live_view/launch/live_view.launch.yaml', requestId=3)
        listed = client.wait(lambda e: e['event'] == 'fetchAssetResponse' and e['requestId'] == 3, 10, 'refusal')
        assert listed['status'] == 1
        bridge.wait_for_output(r'live_view\.launch\.yaml.*refused by asset_uri_allowlist', timeout=10)
    finally:
        client.close()


@pytest.mark.parametrize(
    'params,code,needle',
    [
        ({'capabilities': ['clientPublish', 'bogus']}, 2, "unknown capability 'bogus'"),
        ({'topic_whitelist': ['/ardrone/(']}, 2, 'topic_whitelist: invalid regular expression'),
    ],
)
def test_bad_configuration_is_one_line_at_start_up(launcher, params, code, needle):
    proc = launcher.run('live_view', 'foxglove_bridge', params={'port': 0, **params})
    proc.allowed_exit_codes = {code}
    assert proc.wait_for_exit(timeout=30) == code
    errors = [line for line in proc.output.splitlines() if 'error' in line.lower()]
    assert len(errors) == 1 and needle in errors[0], proc.output
    assert 'ready' not in proc.output and 'Traceback' not in proc.output


def test_a_port_in_use_is_one_line(launcher):
    first = launcher.run('live_view', 'foxglove_bridge', params={'port': 0})
    port = int(first.wait_for_output(r'ready on ws://127\.0\.0\.1:(\d+)', timeout=30).group(1))
    second = launcher.run(
        'live_view', 'foxglove_bridge', ros_args=['-r', '__node:=foxglove_bridge_2'], params={'port': port}
    )
    second.allowed_exit_codes = {1}
    assert second.wait_for_exit(timeout=30) == 1
    assert f'cannot serve ws://127.0.0.1:{port}' in second.output and 'Traceback' not in second.output


class RawWsClient:
    """A minimal Foxglove WebSocket client on a plain socket (RFC 6455 framing, subprotocol
    ``foxglove.sdk.v1``): it reads only when told to, so it can be a client that stops reading.
    ``rcvbuf`` shrinks its socket's receive buffer, so that the bridge's side fills quickly."""

    def __init__(self, port: int, rcvbuf: int | None = None, timeout: float = 20.0):
        import os
        import socket

        self.sock = socket.socket()
        if rcvbuf:
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
        self.sock.settimeout(timeout)
        self.sock.connect(('127.0.0.1', port))
        self.address = '%s:%d' % self.sock.getsockname()
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall(
            (
                f'GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n'
                f'Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n'
                f'Sec-WebSocket-Protocol: foxglove.sdk.v1\r\n\r\n'
            ).encode()
        )
        self.buffer = b''
        while b'\r\n\r\n' not in self.buffer:
            self.buffer += self._recv()
        head, self.buffer = self.buffer.split(b'\r\n\r\n', 1)
        assert b' 101 ' in head.split(b'\r\n')[0], head
        self.channels: dict[str, int] = {}

    def _recv(self) -> bytes:
        data = self.sock.recv(1 << 16)
        if not data:
            raise ConnectionError('the bridge closed the connection')
        return data

    def frame(self) -> tuple[int, bytes]:
        """(opcode, payload) of the next frame from the server (unmasked, unfragmented)."""
        import struct

        while True:
            if len(self.buffer) >= 2:
                n, offset = self.buffer[1] & 0x7F, 2
                if n == 126 and len(self.buffer) >= 4:
                    n, offset = struct.unpack('>H', self.buffer[2:4])[0], 4
                elif n == 127 and len(self.buffer) >= 10:
                    n, offset = struct.unpack('>Q', self.buffer[2:10])[0], 10
                if n < 126 or offset > 2:
                    if len(self.buffer) >= offset + n:
                        opcode, payload = self.buffer[0] & 0x0F, self.buffer[offset : offset + n]
                        self.buffer = self.buffer[offset + n :]
                        return opcode, payload
            self.buffer += self._recv()

    def send_json(self, message: dict) -> None:
        import os
        import struct

        payload, mask = json.dumps(message).encode(), os.urandom(4)
        n = len(payload)
        head = bytes([0x81]) + (bytes([0x80 | n]) if n < 126 else bytes([0x80 | 126]) + struct.pack('>H', n))
        self.sock.sendall(head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(payload)))

    def subscribe(self, topic: str, subscription_id: int) -> None:
        """Read until ``topic`` is advertised, then subscribe to it."""
        while topic not in self.channels:
            opcode, payload = self.frame()
            if opcode == 1:
                message = json.loads(payload)
                if message.get('op') == 'advertise':
                    self.channels.update({c['topic']: c['id'] for c in message['channels']})
        self.send_json(
            {'op': 'subscribe', 'subscriptions': [{'id': subscription_id, 'channelId': self.channels[topic]}]}
        )

    def close(self) -> None:
        self.sock.close()


def level_of(status) -> int:
    """A DiagnosticStatus level as an int (rclpy gives the byte field as bytes)."""
    return int.from_bytes(status.level, 'little') if isinstance(status.level, bytes) else int(status.level)


def test_a_client_that_stops_reading_loses_its_oldest_messages_and_blocks_nobody(launcher, probe):
    """A client that stops reading (tiny receive buffer) fills its outbox: the bridge's
    /diagnostics turn WARN for that client, with its drops counted against it and the topic it
    subscribes, while a reading client keeps receiving to the last message and counts none."""
    import struct

    from diagnostic_msgs.msg import DiagnosticArray
    from std_msgs.msg import String

    topic, count, size = '/viz_test/big', 300, 100_000
    publisher = probe.publisher(String, topic)
    bridge = launcher.run(
        'live_view',
        'foxglove_bridge',
        params={'port': 0, 'address': '127.0.0.1', 'graph_poll_period': 0.2, 'message_backlog_size': 64},
    )
    port = int(bridge.wait_for_output(r'ready on ws://127\.0\.0\.1:(\d+)', timeout=30).group(1))
    diagnostics = probe.subscribe(DiagnosticArray, '/diagnostics')
    slow, healthy = RawWsClient(port, rcvbuf=4096), RawWsClient(port)
    received: list[int] = []
    done = threading.Event()

    def read_healthy():
        try:
            while not done.is_set():
                opcode, payload = healthy.frame()
                if opcode == 2 and payload[0] == 0x01:  # MessageData: u32 subscription, u64 time, CDR
                    cdr = payload[13:]
                    (length,) = struct.unpack('<I', cdr[4:8])
                    received.append(int(cdr[8 : 8 + length - 1].split(b' ', 1)[0]))
                    if received[-1] == count - 1:
                        done.set()
        except (OSError, ConnectionError):
            pass

    try:
        slow.subscribe(topic, 1)
        healthy.subscribe(topic, 1)
        probe.wait_for_subscriber_node(topic, 'foxglove_bridge', 20.0)
        reader = threading.Thread(target=read_healthy, daemon=True)
        reader.start()
        filler = 'x' * size
        for k in range(count):  # the slow client never reads again
            publisher.publish(String(data=f'{k} {filler}'))
            time.sleep(0.02)  # paces the publisher (about 5 MB/s); nothing is asserted on time
        assert done.wait(60), f'the reading client got {len(received)} messages, last {received[-1:]}'

        def client_status(array, address):
            for status in array.status:
                if status.name.endswith(f'foxglove_bridge: client {address}'):
                    return status, {kv.key: kv.value for kv in status.values}
            return None, {}

        def slow_warned(array):
            status, _values = client_status(array, slow.address)
            return status is not None and level_of(status) == 1

        warned = diagnostics.wait(1, timeout=30, predicate=slow_warned)[-1]
        _, values = client_status(warned, slow.address)
        slow_values = values
        assert int(values['outbox full (oldest dropped)']) >= 1
        assert int(values[f'outbox full while subscribed to {topic}']) >= 1
        assert values['subscribed topics'] == topic and values['connected'] == 'True'
        # the reading client: in order to the last message, nothing dropped from its outbox
        last = diagnostics.wait(1, timeout=10, predicate=lambda a: client_status(a, healthy.address)[0] is not None)[-1]
        status, values = client_status(last, healthy.address)
        assert level_of(status) == 0 and values['outbox full (oldest dropped)'] == '0', values
        assert received == sorted(set(received)) and received[-1] == count - 1
        print(
            f'\nslow client: outbox full {slow_values["outbox full (oldest dropped)"]} events; reading client: '
            f'{len(received)} of {count} messages of {size} bytes, none dropped from its outbox'
        )
        summary = next(s for s in warned.status if s.name.endswith('foxglove_bridge: clients'))
        assert int({kv.key: kv.value for kv in summary.values}['slow client outbox full (oldest dropped)']) >= 1
    finally:
        done.set()
        slow.close()
        healthy.close()


def test_a_topic_seen_first_through_a_subscriber_is_resubscribed_for_its_best_effort_publisher(launcher, probe):
    """The launch file's race, made certain: the bridge meets /late/sonar_height when only a
    reliable subscriber exists, so its first subscription is reliable; when the best-effort
    publisher (a simulator's sensor QoS) appears, the bridge re-subscribes and the client gets data."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import Range

    topic = '/late/sonar_height'
    probe.subscribe(Range, topic)  # reliable: the topic is in the graph, with no publisher
    bridge = launcher.run(
        'live_view', 'foxglove_bridge', params={'port': 0, 'address': '127.0.0.1', 'graph_poll_period': 0.2}
    )
    port = int(bridge.wait_for_output(r'ready on ws://127\.0\.0\.1:(\d+)', timeout=30).group(1))
    diagnostics = probe.subscribe(DiagnosticArray, '/diagnostics')
    client = RawWsClient(port, timeout=30.0)
    try:
        client.subscribe(topic, 7)

        def bridge_subscribed(array) -> bool:
            return any(
                {kv.key: kv.value for kv in status.values}.get('subscribed topics') == '1' for status in array.status
            )

        diagnostics.wait(1, timeout=30, predicate=bridge_subscribed)  # reliable, before any publisher
        publisher = probe.publisher(Range, topic, qos_profile_sensor_data)
        with probe._lock:
            probe.node.create_timer(0.05, lambda: publisher.publish(Range(range=1.25)))
        deadline = time.monotonic() + 30.0
        while True:
            assert time.monotonic() < deadline, 'no sample from the best-effort publisher within 30 s'
            opcode, payload = client.frame()
            if opcode == 2 and payload[0] == 0x01 and int.from_bytes(payload[1:5], 'little') == 7:
                break
    finally:
        client.close()
    bridge.wait_for_output(f'{topic}: re-subscribed best_effort', timeout=10)


def test_the_live_view_launch_file_serves_the_simulated_drone(launcher, tmp_path):
    """``./launch live_view live_view.launch.yaml drone:=true use_sim_time:=true``: one command
    starts the bridge and the simulated drone on sim time; a client receives /ardrone/sonar_height
    and the server time; Ctrl-C stops everything cleanly."""
    import re
    import signal

    root = Path(__file__).resolve().parents[1]
    proc = launcher.spawn(
        [str(root / 'launch'), 'live_view', 'live_view.launch.yaml', 'drone:=true', 'port:=0', 'use_sim_time:=true'],
        label='live_view.launch',
        env={'ROS_LOG_DIR': str(tmp_path / 'log')},
        cwd=str(tmp_path),
    )
    port = int(proc.wait_for_output(r'ready on ws://127\.0\.0\.1:(\d+)', timeout=60).group(1))
    proc.wait_for_output(r'altitude_controller.*ready', timeout=60)
    proc.wait_for_output(r'quad_sim.*ready', timeout=60)
    client = RawWsClient(port, timeout=60.0)  # the first sample waits for discovery on a loaded machine
    try:
        client.subscribe('/ardrone/sonar_height', 5)
        seen: set[str] = set()
        deadline = time.monotonic() + 90.0  # bounded: a missing sample fails here, it never hangs the suite
        while seen != {'message', 'time'}:  # a sonar sample, and the simulator's /clock as server time
            assert time.monotonic() < deadline, f'within 90 s the bridge sent only {sorted(seen) or "nothing"}'
            opcode, payload = client.frame()
            if opcode == 2 and payload[0] == 0x01:
                assert int.from_bytes(payload[1:5], 'little') == 5 and payload[13:17] == b'\x00\x01\x00\x00'
                seen.add('message')
            elif opcode == 2 and payload[0] == 0x02:
                seen.add('time')
    finally:
        client.close()
    proc.send_signal(signal.SIGINT)
    assert proc.wait_for_exit(timeout=40) == 0, proc.output
    started = re.findall(r'^\[INFO\] \[([\w.-]+)\]: process started', proc.output, re.M)
    finished = re.findall(r'^\[INFO\] \[([\w.-]+)\]: process has finished cleanly', proc.output, re.M)
    assert len(started) == 3 and sorted(started) == sorted(finished), proc.output
