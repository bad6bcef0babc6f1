"""The run report and the shipped Foxglove layouts, against a short recording made here: a drone
(quad_sim_node + altitude_controller under /ardrone) takes off, starts its mission, gets a
set-point and holds it, while a ground robot (unicycle_sim_node + nav_fsm_node under /x80sv) drives
to a goal in office_room; mcap_bag record -a writes the bag.

* the report (``./run bag_report report``) renders in headless Chromium (Debian's ``chromium``)
  without console errors, and every figure decodes with a non-zero size;
* its numbers (message counts, time to goal, waypoint metrics) match independent readings of
  the bag;
* every layout is valid layout JSON, and each topic, message path and Publish type it names
  exists in the recorded ``ros2msg`` schemas;
* a missing or corrupt bag gives one line and exit 1.
"""

from __future__ import annotations

import asyncio
import json
import math
import os
import re
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[4]
RUN = str(ROOT / 'run')
LAYOUTS = ROOT / 'ros_ws' / 'src' / 'mcap_bag' / 'layouts'
X80SV_PARAMS = ['--params-file', str(ROOT / 'ros_ws' / 'install' / 'share' / 'robot_common' / 'config' / 'x80sv.yaml')]
GOAL = (1.0, -0.3, 0.0)  # a straight drive clear of the obstacles: robust on a loaded machine
SETPOINT = 1.2

pytestmark = [pytest.mark.ros, pytest.mark.slow]


@pytest.fixture(scope='module')
def recorded_bag(tmp_path_factory):
    """Path of the bag of the two-robot run described in the module docstring."""
    import ros_harness
    from geometry_msgs.msg import PoseStamped
    from std_msgs.msg import Empty, Float64

    lease = ros_harness.DomainLease()
    saved = ros_harness.apply_discovery_env(os.environ, lease.domain_id)
    env = dict(os.environ, PYTHONUNBUFFERED='1', RCUTILS_COLORIZED_OUTPUT='0')
    bag = tmp_path_factory.mktemp('run') / 'two_robots'
    launch = ros_harness.Launcher(env)
    probe = ros_harness.Probe(lease.domain_id, name='report_test_probe')
    try:
        recorder = launch.run('mcap_bag', 'record', '-a', '-o', str(bag), label='recorder')
        recorder.wait_for_output('ready|Recording', timeout=30)
        procs = [
            launch.run(
                'quad_sim',
                'quad_sim_node',
                ros_args=['-r', '__ns:=/ardrone'],
                params={'actuator_delay': 0.1, 'noise_std': 0.002, 'seed': 1},
            ),
            launch.run(
                'altitude_control',
                'altitude_controller',
                ros_args=['-r', '__ns:=/ardrone'],
                params={'controller': 'pv_mrac'},
            ),
            launch.run(
                'quad_sim',
                'unicycle_sim_node',
                ros_args=['-r', '__ns:=/x80sv', *X80SV_PARAMS],
                params={'world': 'office_room', 'start': [0.0, 0.0, 0.0]},
            ),
            launch.run('nav_fsm', 'nav_fsm_node', ros_args=['-r', '__ns:=/x80sv', *X80SV_PARAMS]),
        ]
        for proc in procs:
            proc.wait_for_output('ready', timeout=60)
        # FlightState / NavMode (label) or, before the typed messages, std_msgs/String (data)
        state = probe.subscribe(*graph_type(probe, '/ardrone/state'))
        modes = probe.subscribe(*graph_type(probe, '/x80sv/nav_fsm/mode'))

        def command(msg_type, topic, node):
            pub = probe.publisher(msg_type, topic)
            probe.wait_for_subscriber_node(topic, node, 30.0)
            probe.wait_for_subscriber_node(topic, 'mcap_bag_recorder', 30.0)
            return pub

        takeoff = command(Empty, '/ardrone/takeoff', 'quad_sim')
        start = command(Empty, '/ardrone/start_mission', 'altitude_controller')
        setpoint = command(Float64, '/ardrone/altitude_setpoint', 'altitude_controller')
        goal_pub = command(PoseStamped, '/x80sv/goal_pose', 'nav_fsm')
        for topic in (
            '/ardrone/sonar_height',
            '/ardrone/altitude_controller/state',
            '/x80sv/odom',
            '/x80sv/nav_fsm/mode',
        ):
            probe.wait_for_subscriber_node(topic, 'mcap_bag_recorder', 30.0)
        goal = PoseStamped()
        goal.header.frame_id = 'odom'
        goal.pose.position.x, goal.pose.position.y = GOAL[:2]
        goal.pose.orientation.z, goal.pose.orientation.w = math.sin(GOAL[2] / 2), math.cos(GOAL[2] / 2)
        goal_pub.publish(goal)
        takeoff.publish(Empty())
        state.wait(1, timeout=30, predicate=lambda m: label(m) == 'hovering')
        start.publish(Empty())
        time.sleep(1.0)
        setpoint.publish(Float64(data=SETPOINT))
        from sensor_msgs.msg import Range

        sonar = probe.subscribe(Range, '/ardrone/sonar_height')
        sonar.wait(1, timeout=60, predicate=lambda m: abs(m.range - SETPOINT) < 0.03)
        time.sleep(3.0)  # a settled stretch for the waypoint's metrics
        modes.wait(1, timeout=120, predicate=lambda m: label(m) == 'at_goal')
        time.sleep(0.5)  # let the last messages reach the recorder
    except Exception:
        print(launch.report())
        raise
    finally:
        codes = launch.shutdown_all()
        probe.close()
        lease.release()
        ros_harness.restore_env(os.environ, saved)
    assert all(code == 0 for code in codes.values()), codes
    return bag


def graph_type(probe, topic: str, timeout: float = 30.0):
    """(message class, topic, QoS) to subscribe to ``topic`` as its publisher offers it: the type
    it advertises in the graph, reliable, with the publisher's durability (a latched mode)."""
    import importlib

    from rclpy.qos import QoSProfile, ReliabilityPolicy

    found = {}
    probe.wait_until(
        lambda: (
            bool(found.update(probe.node.get_topic_names_and_types()) or topic in found)
            and bool(probe.node.get_publishers_info_by_topic(topic))
        ),
        timeout,
        f'{topic} in the graph',
    )
    package, _, name = found[topic][0].split('/')
    durability = probe.node.get_publishers_info_by_topic(topic)[0].qos_profile.durability
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=durability)
    return getattr(importlib.import_module(f'{package}.msg'), name), topic, qos


def label(msg) -> str:
    return msg.label if hasattr(msg, 'label') else msg.data


def make_report(bag: Path, out: Path, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [RUN, 'bag_report', 'report', str(bag), '-o', str(out), *extra], capture_output=True, text=True, timeout=120
    )


# --- headless Chromium -------------------------------------------------------------------------


def chromium() -> str:
    """The chromium executable; installed with apt-get when missing and the test runs as root."""
    path = shutil.which('chromium')
    if path is None and os.geteuid() == 0 and shutil.which('apt-get'):
        for step in (['apt-get', 'update', '-qq'], ['apt-get', 'install', '-y', '-qq', 'chromium']):
            subprocess.run(
                step,
                check=False,
                capture_output=True,
                timeout=600,
                env=dict(os.environ, DEBIAN_FRONTEND='noninteractive'),
            )
        path = shutil.which('chromium')
    if path is None:
        pytest.fail('chromium is not installed (Debian: apt-get install -y chromium; .ci/run installs it)')
    return path


#: Run in the page: every <img> decoded and every <svg> laid out with a non-zero size, and no
#: resource outside the file (a src/href that is neither data: nor an in-page anchor).
FIGURES_JS = """(() => {
  const imgs = [...document.images].map(i => ({ok: i.complete && i.naturalWidth > 0 && i.naturalHeight > 0
      && i.getBoundingClientRect().width > 0, alt: i.alt}));
  const svgs = [...document.querySelectorAll('svg')].map(s => { const r = s.getBoundingClientRect();
      return {ok: r.width > 0 && r.height > 0, alt: 'svg'}; });
  const external = [...document.querySelectorAll('[src],[href]')]
      .map(e => e.getAttribute('src') || e.getAttribute('href'))
      .filter(u => !u.startsWith('data:') && !u.startsWith('#'));
  return JSON.stringify({figures: imgs.concat(svgs), external: external,
      headings: [...document.querySelectorAll('h2')].map(h => h.textContent),
      figureElements: document.querySelectorAll('figure').length});
})()"""


class Browser:
    """Headless Chromium driven over the DevTools protocol on 127.0.0.1 (a port it picks)."""

    def __init__(self, executable: str):
        self.profile = tempfile.mkdtemp(prefix='report_chromium_')
        self.proc = subprocess.Popen(
            [
                executable,
                '--headless',
                '--no-sandbox',
                '--disable-gpu',
                '--disable-quic',
                '--no-first-run',
                '--disable-background-networking',
                '--disable-component-update',
                '--disable-sync',
                '--disable-dev-shm-usage',
                f'--user-data-dir={self.profile}',
                '--remote-debugging-address=127.0.0.1',
                '--remote-debugging-port=0',
                'about:blank',
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        port_file = Path(self.profile) / 'DevToolsActivePort'
        deadline = time.monotonic() + 60
        while not (port_file.exists() and port_file.read_text().count('\n') >= 1):
            if self.proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f'chromium did not start: {self.proc.stderr.read()[-2000:]}')
            time.sleep(0.1)
        port, path = port_file.read_text().split('\n')[:2]
        self.port = int(port)

    def page_ws_url(self, timeout: float = 30.0) -> str:
        """The DevTools WebSocket of the browser's page (waits until the page target exists)."""
        import urllib.request

        deadline = time.monotonic() + timeout
        while True:
            with urllib.request.urlopen(f'http://127.0.0.1:{self.port}/json/list', timeout=10) as response:
                pages = [t['webSocketDebuggerUrl'] for t in json.loads(response.read()) if t['type'] == 'page']
            if pages:
                return pages[0]
            if time.monotonic() > deadline:
                raise RuntimeError('chromium has no page target')
            time.sleep(0.1)

    def open(self, url: str, timeout: float = 60.0) -> tuple[dict, list[str]]:
        """Load ``url``; return (result of FIGURES_JS, console / log / exception errors)."""
        return asyncio.run(self._open(url, timeout))

    async def _open(self, url: str, timeout: float):
        from tornado.websocket import websocket_connect

        ws = await websocket_connect(self.page_ws_url(), max_message_size=64 * 1024 * 1024)
        errors, replies, loaded, ids = [], {}, asyncio.Event(), iter(range(1, 1000))

        async def send(method, **params):
            n = next(ids)
            await ws.write_message(json.dumps({'id': n, 'method': method, 'params': params}))
            while n not in replies:
                await asyncio.wait_for(pump(), timeout)
            return replies.pop(n)

        async def pump():
            raw = await ws.read_message()
            if raw is None:
                raise RuntimeError('DevTools connection closed')
            msg = json.loads(raw)
            if 'id' in msg:
                replies[msg['id']] = msg
            method, params = msg.get('method'), msg.get('params', {})
            if method == 'Runtime.consoleAPICalled' and params.get('type') in ('error', 'assert'):
                errors.append('console: ' + ' '.join(str(a.get('value', a.get('description'))) for a in params['args']))
            elif method == 'Runtime.exceptionThrown':
                errors.append('exception: ' + params['exceptionDetails'].get('text', ''))
            elif method == 'Log.entryAdded' and params['entry']['level'] == 'error':
                errors.append(f'log: {params["entry"].get("text")} {params["entry"].get("url", "")}')
            elif method == 'Page.loadEventFired':
                loaded.set()

        for domain in ('Page', 'Runtime', 'Log'):
            await send(f'{domain}.enable')
        await send('Page.navigate', url=url)
        deadline = time.monotonic() + timeout
        while not loaded.is_set():
            await asyncio.wait_for(pump(), max(0.1, deadline - time.monotonic()))
        reply = await send('Runtime.evaluate', expression=FIGURES_JS, returnByValue=True)
        # Drain what arrived with the load (late console messages) for a moment.
        end = time.monotonic() + 0.5
        while time.monotonic() < end:
            try:
                await asyncio.wait_for(pump(), end - time.monotonic())
            except asyncio.TimeoutError:
                break
        ws.close()
        return json.loads(reply['result']['result']['value']), errors

    def close(self):
        self.proc.terminate()
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        shutil.rmtree(self.profile, ignore_errors=True)


@pytest.fixture
def browser():
    b = Browser(chromium())
    yield b
    b.close()


def test_report_renders_in_headless_chromium(recorded_bag, tmp_path, browser):
    done = make_report(recorded_bag, tmp_path)
    assert done.returncode == 0, done.stderr
    report = tmp_path / f'{recorded_bag.name}.html'
    assert f'report: {report}' in done.stdout
    page, errors = browser.open(report.as_uri())
    assert errors == [], page
    assert page['external'] == []
    assert page['headings'] == [
        'Drone /ardrone',
        'Ground robot /x80sv',
        'Graph: topics and rates',
        'Diagnostics: warnings and errors',
    ]
    # altitude, metrics + control/θ, flight state + battery; map, clearance + cmd, ranges
    assert page['figureElements'] == len(page['figures']) == 6
    assert [f for f in page['figures'] if not f['ok']] == []

    # The check itself sees a broken figure and a console error.
    broken = tmp_path / 'broken.html'
    broken.write_text(
        '<!DOCTYPE html><html><body><img alt="x" src="data:image/png;base64,AAAA">'
        '<script>console.error("boom")</script></body></html>'
    )
    page, errors = browser.open(broken.as_uri())
    assert [f['ok'] for f in page['figures']] == [False]
    assert any('boom' in e for e in errors)


def test_report_numbers_match_the_bag(recorded_bag):
    from mcap.reader import make_reader

    from bag_report import run_data

    counts = {}
    for mcap_file in recorded_bag.glob('*.mcap'):
        with open(mcap_file, 'rb') as f:
            reader = make_reader(f)
            for _, channel, _ in reader.iter_messages():
                counts[channel.topic] = counts.get(channel.topic, 0) + 1
    run = run_data.read_run(recorded_bag)
    assert {t: s.count for t, s in run.topics.items() if s.count} == counts
    assert run.drones == ['/ardrone'] and run.ground_robots == ['/x80sv']
    assert run_data.world_from_log(run) == 'office_room'
    duration, note = run_data.time_to_goal(run, '/x80sv')
    assert duration is not None and 3.0 < duration < 120.0, note
    t, state = run_data.state_array(run, '/ardrone')
    waypoints = run_data.waypoint_metrics(t, state)
    held = [w for w in waypoints if w.setpoint == SETPOINT]
    assert len(held) == 1 and held[0].metrics is not None
    m = held[0].metrics
    assert 0.0 < m['rise_time'] < 10.0 and math.isfinite(m['overshoot_percent'])
    assert abs(m['steady_state_error']) < 0.05  # the fixture waited until the drone was within 3 cm
    # The RMS error again, independently, from the sonar readings over the same waypoint.
    sonar = [m.range for s, m in run.series['/ardrone/sonar_height'] if held[0].start <= s <= held[0].end]
    rms = math.sqrt(sum((SETPOINT - y) ** 2 for y in sonar) / len(sonar))
    assert held[0].rms_error > 0.0 and abs(held[0].rms_error - rms) < 0.03
    assert m['control_rms'] > 0.0


def test_report_missing_and_corrupt_bag_one_line(tmp_path):
    done = make_report(tmp_path / 'nope', tmp_path / 'out')
    assert done.returncode == 1 and done.stderr.strip() == f'report: bag not found: {tmp_path / "nope"}'
    corrupt = tmp_path / 'corrupt'
    corrupt.mkdir()
    (corrupt / 'corrupt_0.mcap').write_bytes(b'\x89MCAP0\r\n' + os.urandom(200))
    done = make_report(corrupt, tmp_path / 'out')
    assert done.returncode == 1
    assert len(done.stderr.strip().splitlines()) == 1 and done.stderr.startswith(f'report: {corrupt}: cannot read bag')
    assert 'Traceback' not in done.stderr and not (tmp_path / 'out' / 'corrupt.html').exists()


# --- layouts -----------------------------------------------------------------------------------

from mcap_bag.msg_definitions import DELIMITER, PRIMITIVES  # noqa: E402 (the recorder's own)


def parse_ros2msg(root: str, text: str) -> dict[str, list[tuple[str, str, bool]]]:
    """{type 'pkg/Name': [(field, type, is_array)]} from a concatenated ros2msg definition."""

    def norm(name: str, package: str) -> str:
        parts = name.split('/')
        if len(parts) == 1:
            return 'std_msgs/Header' if name == 'Header' else f'{package}/{name}'
        return f'{parts[0]}/{parts[-1]}'

    types = {}
    blocks = [(root, text.split(DELIMITER)[0])]
    for block in text.split(DELIMITER)[1:]:
        head, _, body = block.lstrip('\n').partition('\n')
        assert head.startswith('MSG: '), head
        blocks.append((head[5:].strip(), body))
    for name, body in blocks:
        package = name.split('/')[0]
        fields = []
        for line in body.splitlines():
            line = line.split('#', 1)[0].strip()
            if not line:
                continue
            tokens = line.split()
            ftype, fname = tokens[:2]
            if '=' in fname or (len(tokens) > 2 and tokens[2].startswith('=')):
                continue  # a constant
            is_array = '[' in ftype
            base = re.sub(r'\[.*\]$', '', ftype)
            base = re.sub(r'<=\d+$', '', base)
            fields.append((fname, base if base in PRIMITIVES else norm(base, package), is_array))
        types[norm(name, package)] = fields
    return types


@pytest.fixture(scope='module')
def schemas(recorded_bag):
    """{topic: (schema name, parsed types)} from the bag's recorded ros2msg schemas."""
    from mcap.reader import make_reader

    out = {}
    for mcap_file in recorded_bag.glob('*.mcap'):
        with open(mcap_file, 'rb') as f:
            summary = make_reader(f).get_summary()
        for channel in summary.channels.values():
            schema = summary.schemas[channel.schema_id]
            assert schema.encoding == 'ros2msg'
            name = schema.name.replace('/msg/', '/')
            out[channel.topic] = (schema.name, parse_ros2msg(name, schema.data.decode()))
    return out


SEGMENT = re.compile(r'\.(?P<field>[A-Za-z_]\w*)|\[(?P<index>[^\]]*)\]|\{(?P<filter>[^}]*)\}|\.@(?P<modifier>\w+)')


def check_path(path: str, schemas: dict, leaf_primitive: bool = True) -> str | None:
    """None if the Foxglove message path resolves in the recorded schemas, else why not."""
    topic, dot, rest = path.partition('.')
    if topic not in schemas:
        return f'{path}: topic {topic} not in the bag'
    schema_name, types = schemas[topic]
    current, is_array, pos = schema_name.replace('/msg/', '/'), False, 0
    while pos < len(rest) + len(dot):
        match = SEGMENT.match(dot + rest, pos)
        if match is None:
            return f'{path}: cannot parse at {(dot + rest)[pos:]!r}'
        pos = match.end()
        if match['field']:
            if is_array or current in PRIMITIVES:
                return f'{path}: .{match["field"]} on an array or a primitive'
            fields = {f: (t, a) for f, t, a in types[current]}
            if match['field'] not in fields:
                return f'{path}: {current} has no field {match["field"]}'
            current, is_array = fields[match['field']]
        elif match['index'] is not None:
            if not is_array:
                return f'{path}: [{match["index"]}] on a non-array'
            is_array = False  # an element (or, for a slice a:b, each element)
        elif match['filter'] is not None:
            key = re.split(r'[=!<>]', match['filter'])[0].strip()
            if current in PRIMITIVES or key not in {f for f, _, _ in types[current]}:
                return f'{path}: filter on {key} of {current}'
    if leaf_primitive and (current not in PRIMITIVES or is_array):
        return f'{path}: ends at {current}{"[]" if is_array else ""}, not a plottable value'
    return None


def layout_references(config_by_id: dict) -> list[tuple[str, str, str | None]]:
    """(kind, path or topic, expected type) named by the panels: kind 'value' = a message path to a
    plottable field, 'topic' = a topic (of the given type, if any)."""
    refs = []
    for panel_id, cfg in config_by_id.items():
        kind = panel_id.split('!')[0]
        if kind in ('Plot', 'StateTransitions'):
            refs += [('value', p['value'], None) for p in cfg['paths']]
            if cfg.get('xAxisPath'):
                refs.append(('value', cfg['xAxisPath']['value'], None))
        elif kind == 'Indicator':
            refs.append(('value', cfg['path'], None))
        elif kind == 'RawMessages':
            refs.append(('topic', cfg['topicPath'], None))
        elif kind == '3D':
            refs += [('topic', t, None) for t in cfg.get('topics', {})]
            refs += [
                ('topic', layer['topic'], 'std_msgs/msg/String')
                for layer in cfg.get('layers', {}).values()
                if layer.get('layerId') == 'foxglove.Urdf' and layer.get('sourceType') == 'topic'
            ]
            if 'publish' in cfg:
                refs.append(('topic', cfg['publish']['poseTopic'], 'geometry_msgs/msg/PoseStamped'))
        elif kind == 'Publish':
            refs.append(('topic', cfg['topicName'], cfg['datatype']))
        elif kind in ('DiagnosticSummary', 'DiagnosticStatusPanel'):
            refs.append(('topic', cfg['topicToRender'], 'diagnostic_msgs/msg/DiagnosticArray'))
    return refs


PANEL_TYPES = {
    '3D',
    'Plot',
    'RawMessages',
    'StateTransitions',
    'Indicator',
    'Gauge',
    'Publish',
    'CallService',
    'Parameters',
    'DiagnosticSummary',
    'DiagnosticStatusPanel',
    'Image',
    'Teleop',
    'RosOut',
    'Table',
    'TopicGraph',
    'SourceInfo',
    'Tab',
    'map',
}


def tree_leaves(node) -> list[str]:
    if isinstance(node, str):
        return [node]
    assert set(node) >= {'direction', 'first', 'second'} and node['direction'] in ('row', 'column')
    return tree_leaves(node['first']) + tree_leaves(node['second'])


@pytest.mark.parametrize('name', ['drone_altitude_mission', 'ground_navigation', 'bag_analysis'])
def test_layout_references_only_recorded_topics_and_fields(name, schemas):
    layout = json.loads((LAYOUTS / f'{name}.json').read_text())
    assert isinstance(layout['configById'], dict) and isinstance(layout['globalVariables'], dict)
    assert isinstance(layout['playbackConfig']['speed'], (int, float)) and layout.get('version', 1) <= 1
    assert sorted(tree_leaves(layout['layout'])) == sorted(layout['configById'])
    assert {p.split('!')[0] for p in layout['configById']} <= PANEL_TYPES
    assert layout_references(layout['configById'])
    problems = layout_problems(layout, schemas, 'in the bag')
    assert problems == [], '\n'.join(problems)


def layout_problems(layout: dict, schemas: dict, source: str) -> list[str]:
    """Why each reference of the layout does not resolve in ``schemas`` (``source`` names them)."""
    problems = []
    for kind, ref, expected in layout_references(layout['configById']):
        if kind == 'value':
            problems.append(check_path(ref, schemas))
        elif ref not in schemas:
            problems.append(f'{ref}: topic not {source}')
        elif expected and schemas[ref][0] != expected:
            problems.append(f'{ref}: {schemas[ref][0]} {source}, the layout says {expected}')
    return [p for p in problems if p]


def test_path_check_rejects_wrong_paths(schemas):
    """The checker above can fail: a wrong field, index on a scalar, a missing topic."""
    assert check_path('/ardrone/sonar_height.range', schemas) is None
    assert check_path('/ardrone/cmd_vel.linear.z', schemas) is None
    assert check_path('/diagnostics.status[:]{name=="x"}.level', schemas) is None
    assert 'no field' in check_path('/ardrone/sonar_height.rnage', schemas)
    assert 'non-array' in check_path('/ardrone/sonar_height.range[0]', schemas)
    assert 'not in the bag' in check_path('/ardrone/altitude_setpoint_typo.data', schemas)
    assert 'not a plottable' in check_path('/ardrone/sonar_height.header', schemas)
    assert 'not a plottable' in check_path('/diagnostics.status', schemas)


#: The type of every topic the layouts name, as the interface contract defines it
#: (adaptive_nav_interfaces and the nodes' documented topics).
CONTRACT = {
    '/ardrone/sonar_height': 'sensor_msgs/msg/Range',
    '/ardrone/altitude_controller/state': 'adaptive_nav_interfaces/msg/ControllerState',
    '/ardrone/altitude_controller/mission': 'std_msgs/msg/String',
    '/ardrone/state': 'adaptive_nav_interfaces/msg/FlightState',
    '/ardrone/cmd_vel': 'geometry_msgs/msg/Twist',
    '/ardrone/battery': 'sensor_msgs/msg/BatteryState',
    '/ardrone/odom': 'nav_msgs/msg/Odometry',
    '/ardrone/robot_description': 'std_msgs/msg/String',
    '/ardrone/altitude_setpoint': 'std_msgs/msg/Float64',
    '/ardrone/start_mission': 'std_msgs/msg/Empty',
    '/x80sv/odom': 'nav_msgs/msg/Odometry',
    '/x80sv/world_markers': 'visualization_msgs/msg/MarkerArray',
    '/x80sv/nav_fsm/path': 'nav_msgs/msg/Path',
    '/x80sv/nav_fsm/goal': 'geometry_msgs/msg/PoseStamped',
    '/x80sv/nav_fsm/mode': 'adaptive_nav_interfaces/msg/NavMode',
    '/x80sv/goal_pose': 'geometry_msgs/msg/PoseStamped',
    '/x80sv/collision': 'std_msgs/msg/Bool',
    '/x80sv/cmd_vel': 'geometry_msgs/msg/Twist',
    '/x80sv/robot_description': 'std_msgs/msg/String',
    '/tf': 'tf2_msgs/msg/TFMessage',
    '/tf_static': 'tf2_msgs/msg/TFMessage',
    '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
    '/rosout': 'rcl_interfaces/msg/Log',
    **{f'/x80sv/ir_{k}': 'sensor_msgs/msg/Range' for k in range(7)},
    **{f'/x80sv/sonar_{k}': 'sensor_msgs/msg/Range' for k in range(3)},
}


@pytest.mark.parametrize('name', ['drone_altitude_mission', 'ground_navigation', 'bag_analysis'])
def test_layout_paths_resolve_in_the_interface_definitions(name):
    """Without a graph: every topic a layout names has a contract type, and every message path
    resolves in that type's installed definition (the typed messages' fields, not array indices)."""
    from mcap_bag.msg_definitions import cached_full_text

    schemas = {
        topic: (type_name, parse_ros2msg(type_name.replace('/msg/', '/'), cached_full_text(type_name)))
        for topic, type_name in CONTRACT.items()
    }
    layout = json.loads((LAYOUTS / f'{name}.json').read_text())
    problems = layout_problems(layout, schemas, 'in the contract')
    assert problems == [], '\n'.join(problems)
    assert '.data[' not in (LAYOUTS / f'{name}.json').read_text()  # no index into an untyped array


def test_layouts_readme_lists_the_controller_state_fields():
    """The README's field table is ControllerState's fields, in order; the report reads only fields
    that exist."""
    from mcap_bag.msg_definitions import cached_full_text

    from bag_report import run_data

    fields = [
        f
        for f, _, _ in parse_ros2msg(
            'adaptive_nav_interfaces/ControllerState', cached_full_text('adaptive_nav_interfaces/msg/ControllerState')
        )['adaptive_nav_interfaces/ControllerState']
    ]
    rows = re.findall(r'^\| `(\w+)` \| ', (LAYOUTS / 'README.md').read_text(), re.M)
    assert rows == fields
    assert set(run_data.CONTROLLER_STATE_FIELDS.values()) <= set(fields)


def test_waypoint_left_before_rising_gets_a_note_not_a_crash():
    """A set-point abandoned early (the mission aborted by a new set-point) has no 90 % crossing:
    python-control's step_info raises IndexError there; the report notes it and goes on."""
    import numpy as np

    from bag_report import run_data

    t = np.arange(0.0, 4.0, 0.1)
    state = np.full((len(t), len(run_data.STATE)), np.nan)
    state[:, run_data.STATE['setpoint']] = np.where(t < 1.0, 2.0, 1.0)
    state[:, run_data.STATE['altitude']] = np.where(t < 1.0, 1.0 + 0.2 * t, 1.2 - 0.1 * (t - 1.0))
    state[:, run_data.STATE['control']] = 0.1
    first, second = run_data.waypoint_metrics(t, state)
    assert first.metrics is None and 'no step metrics' in first.note
    assert second.setpoint == 1.0 and second.metrics is not None and second.initial == pytest.approx(1.18)
