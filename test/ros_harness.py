"""A launch_testing-style harness for plain pytest (docs/architecture.md §5).

It does what ``launch_testing`` does without the launch packages, which are not on PyPI:

* every test gets its own ``ROS_DOMAIN_ID`` (allocated with a file lock, so it is unique across
  tests, pytest-xdist workers and concurrent pytest runs on the machine) and localhost-only
  discovery (:func:`discovery_env`: with Fast DDS the profile ``fastdds_loopback.xml``, which sees
  every participant of a busy domain at once; ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` otherwise);
* :class:`Launcher` starts node executables as subprocesses (like ``ExecuteProcess``), drains
  their output in threads (``proc_output``) and offers a readiness gate with a deadline
  (``wait_for_output``, like ``ReadyToTest``);
* :class:`Probe` is an rclpy node in the test process on the test's domain with
  ``wait_for_topic`` / ``collect`` helpers (like ``launch_testing_ros.WaitForTopics``), parameter
  calls (``set_parameter``, ``get_parameters``, ``describe_parameters``) and deadlines in simulated
  time (``wait_sim_time``, ``Collector.wait(..., sim_timeout=)``), read from ``/clock``;
* :meth:`Probe.collectors` / :meth:`Probe.publishers` open the topics a test names, typed from the
  interface tables (``robot_common``'s pair tables, a node's ``SPEC.topics``); :func:`wait_ready`
  gates on several processes; :func:`transforms_by_stamp` pairs /tf transforms with the stamps of
  the messages they were broadcast for;
* :meth:`Launcher.launch` starts a shipped launch file with ``./launch`` (tools/yaml_launch);
* teardown sends SIGINT, then SIGTERM, then SIGKILL, 5 s apart (launch's policy), and the
  post-shutdown check asserts that every process exited 0 (``assertExitCodes``); the captured
  output of every process is printed when a test fails.

Fixtures: ``ros_domain`` (int), ``ros_env`` (dict), ``launcher``, ``probe``. The module is on the
import path of pytest (pytest.ini ``pythonpath``) and of ``tools/with_env`` (tools/demo.py,
benchmarks): ``import ros_harness``.
"""

from __future__ import annotations

import fcntl
import os
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Callable, Iterable

import pytest

ROOT = Path(__file__).resolve().parent.parent
INSTALL = ROOT / 'ros_ws' / 'install'
LAUNCH = ROOT / 'launch'
#: Fast DDS participant profile for localhost-only discovery (see the comment in the file).
LOOPBACK_PROFILE = Path(__file__).resolve().with_name('fastdds_loopback.xml')
SIGNAL_ESCALATION_S = 5.0
# A writer counts a subscriber as soon as it has discovered the reader; the reader may not have
# discovered the writer yet and would drop a sample sent in between. Give discovery this long.
MATCH_SETTLE_S = 0.3
DOMAIN_RANGE = range(1, 101)
_LOCK_DIR = Path(tempfile.gettempdir()) / 'ros_harness_domains'


class DomainLease:
    """An exclusive ROS domain id, held by an flock until released."""

    def __init__(self):
        _LOCK_DIR.mkdir(exist_ok=True)
        start = (os.getpid() * 7) % len(DOMAIN_RANGE)
        ids = list(DOMAIN_RANGE)
        for domain in ids[start:] + ids[:start]:
            handle = open(_LOCK_DIR / f'{domain}.lock', 'w')
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                handle.close()
                continue
            self.domain_id = domain
            self._handle = handle
            return
        raise RuntimeError('no free ROS_DOMAIN_ID: more than 100 harness tests running at once')

    def release(self):
        fcntl.flock(self._handle, fcntl.LOCK_UN)
        self._handle.close()


def discovery_env(domain_id: int, rmw: str | None = None) -> dict[str, str]:
    """The environment variables that put a process on ``domain_id`` with localhost-only discovery.

    Always ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``. With rmw_fastrtps_cpp (the workspace's
    middleware) :data:`LOOPBACK_PROFILE` is loaded as well: the range alone reaches only participant
    ids 0..31 and learns existing participants from their 3 s announcements, so a fresh participant
    (a ``./ros2`` call) saw a partial graph for seconds on a busy domain; the profile's initial-peer
    range (ids 0..99) and 0.5 s announcements fix that, on 127.0.0.1 only.
    Returns the variables to set; :data:`UNSET_VARIABLES` are to be removed.
    """
    rmw = rmw or os.environ.get('RMW_IMPLEMENTATION') or 'rmw_fastrtps_cpp'
    env = {'ROS_DOMAIN_ID': str(domain_id), 'RMW_IMPLEMENTATION': rmw}
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    if rmw == 'rmw_fastrtps_cpp':
        env['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(LOOPBACK_PROFILE)
    return env


#: Variables that would widen discovery beyond this host or override the profile.
UNSET_VARIABLES = (
    'ROS_STATIC_PEERS',
    'ROS_LOCALHOST_ONLY',
    'RMW_FASTRTPS_USE_QOS_FROM_XML',
    'FASTDDS_DEFAULT_PROFILES_FILE',
)


def apply_discovery_env(environ, domain_id: int) -> dict:
    """Put :func:`discovery_env` into the mapping ``environ`` (``os.environ`` or a copy); returns the
    previous values of every variable touched (for :func:`restore_env`)."""
    wanted = discovery_env(domain_id)
    saved = {key: environ.get(key) for key in (*wanted, *UNSET_VARIABLES)}
    for key in UNSET_VARIABLES:
        environ.pop(key, None)
    environ.update(wanted)
    return saved


def restore_env(environ, saved: dict) -> None:
    """Undo :func:`apply_discovery_env`."""
    for key, value in saved.items():
        if value is None:
            environ.pop(key, None)
        else:
            environ[key] = value


# Fast DDS reads its XML profiles once per process, at the first participant: this process's first
# participant (whichever test creates it) must already see the profile.
if (os.environ.get('RMW_IMPLEMENTATION') or 'rmw_fastrtps_cpp') == 'rmw_fastrtps_cpp':
    os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(LOOPBACK_PROFILE)


def executable(package: str, name: str) -> str:
    """Path of an installed executable, as ``ros2 run`` would find it."""
    path = INSTALL / 'lib' / package / name
    if not os.access(path, os.X_OK):
        raise FileNotFoundError(f'no executable {name!r} in package {package!r} ({path}); run make build')
    return str(path)


class Process:
    """A started executable with its output captured line by line."""

    def __init__(self, name: str, argv: list[str], env: dict, cwd: str | None = None):
        self.name = name
        self.argv = argv
        self.lines: list[str] = []
        self._cond = threading.Condition()
        self.popen = subprocess.Popen(
            argv,
            env=env,
            cwd=cwd,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            text=True,
            errors='replace',
            start_new_session=True,
        )
        self._reader = threading.Thread(target=self._drain, daemon=True)
        self._reader.start()
        self.allowed_exit_codes = {0}
        self.signals_sent: list[str] = []

    def _drain(self):
        for line in self.popen.stdout:
            with self._cond:
                self.lines.append(line.rstrip('\n'))
                self._cond.notify_all()
        with self._cond:
            self._cond.notify_all()

    @property
    def output(self) -> str:
        with self._cond:
            return '\n'.join(self.lines)

    @property
    def returncode(self):
        return self.popen.poll()

    def wait_for_output(self, pattern: str, timeout: float = 20.0) -> re.Match:
        """Readiness gate: wait until a line matches ``pattern`` (regex), or fail at the deadline."""
        regex = re.compile(pattern)
        deadline = time.monotonic() + timeout
        seen = 0
        with self._cond:
            while True:
                for line in self.lines[seen:]:
                    match = regex.search(line)
                    if match:
                        return match
                seen = len(self.lines)
                remaining = deadline - time.monotonic()
                if self.popen.poll() is not None and not self._reader.is_alive():
                    raise AssertionError(f'{self.name} exited with {self.popen.returncode} before printing /{pattern}/')
                if remaining <= 0:
                    raise AssertionError(f'{self.name}: no line matching /{pattern}/ within {timeout} s')
                self._cond.wait(min(remaining, 0.2))

    def wait_for_exit(self, timeout: float = 20.0) -> int:
        try:
            code = self.popen.wait(timeout)
        except subprocess.TimeoutExpired as exc:
            raise AssertionError(f'{self.name} still running after {timeout} s') from exc
        self._reader.join(2.0)
        return code

    def send_signal(self, sig: int):
        if self.popen.poll() is None:
            self.signals_sent.append(signal.Signals(sig).name)
            self.popen.send_signal(sig)

    def shutdown(self) -> int:
        """SIGINT, then SIGTERM, then SIGKILL, 5 s apart; returns the exit code."""
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            if self.popen.poll() is not None:
                break
            self.send_signal(sig)
            try:
                self.popen.wait(SIGNAL_ESCALATION_S)
            except subprocess.TimeoutExpired:
                continue
        code = self.popen.wait()
        self._reader.join(2.0)
        return code


class Launcher:
    """Starts processes for one test and shuts them all down after it."""

    def __init__(self, env: dict):
        self.env = env
        self.processes: list[Process] = []

    def run(
        self,
        package: str,
        name: str,
        *args: str,
        params: dict | None = None,
        ros_args: Iterable[str] = (),
        env: dict | None = None,
        label: str | None = None,
        cwd: str | None = None,
    ) -> Process:
        """Start ``package``'s executable ``name`` like ``ros2 run``; ``params`` become ``-p k:=v``."""
        argv = [executable(package, name), *args]
        extra = list(ros_args)
        for key, value in (params or {}).items():
            extra += ['-p', f'{key}:={format_param(value)}']
        if extra:
            argv += ['--ros-args', *extra]
        return self.spawn(argv, env=env, label=label or f'{package}/{name}', cwd=cwd)

    def launch(
        self, package: str, file_name: str, *arguments: str, env: dict | None = None, label: str | None = None
    ) -> Process:
        """Start a shipped launch file as ``./launch package file_name name:=value ...`` would
        (tools/yaml_launch: every process's lines prefixed with its name; SIGINT stops them all)."""
        return self.spawn([str(LAUNCH), package, file_name, *arguments], env=env, label=label or file_name)

    def spawn(
        self, argv: list[str], env: dict | None = None, label: str | None = None, cwd: str | None = None
    ) -> Process:
        """Start any command (for example a standalone emulator) under the test's environment."""
        merged = dict(self.env)
        merged.update(env or {})
        proc = Process(label or os.path.basename(argv[0]), argv, merged, cwd)
        self.processes.append(proc)
        return proc

    def shutdown_all(self) -> dict[str, int]:
        codes = {}
        for proc in reversed(self.processes):
            codes[f'{proc.name}#{id(proc) % 10000}'] = proc.shutdown()
        return codes

    def report(self) -> str:
        parts = []
        for proc in self.processes:
            parts.append(
                f'----- {proc.name} (exit {proc.returncode}, signals {proc.signals_sent}) '
                f'argv: {" ".join(proc.argv)}\n{proc.output}'
            )
        return '\n'.join(parts)


def wait_ready(*processes: Process, pattern: str = 'ready', timeout: float = 30.0) -> None:
    """Readiness gate of several processes: each prints a line matching ``pattern`` within
    ``timeout`` s (:meth:`Process.wait_for_output`); raises AssertionError naming the first that did not."""
    for proc in processes:
        proc.wait_for_output(pattern, timeout)


def free_port() -> int:
    """A port free for both UDP and TCP on 127.0.0.1 (for an emulator started by a launch file)."""
    import socket

    for _ in range(100):
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as udp:
            udp.bind(('127.0.0.1', 0))
            port = udp.getsockname()[1]
            with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as tcp:
                try:
                    tcp.bind(('127.0.0.1', port))
                except OSError:
                    continue
                return port
    raise RuntimeError('no free port on 127.0.0.1')


def ready_line(label: str, pattern: str = r'\bready\b') -> str:
    """The regex of ``pattern`` in the output of the launch-file process labelled ``label``
    (``./launch`` prefixes each line with ``[label]``, e.g. ``quad_sim_node-1``)."""
    return rf'^\[{re.escape(label)}\] .*{pattern}'


def format_param(value) -> str:
    """Format a Python value for ``-p name:=value`` (YAML syntax, as ros2 run expects)."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, (list, tuple)):
        return '[' + ','.join(format_param(v) for v in value) + ']'
    if isinstance(value, float):
        return repr(value)
    return str(value)


class Probe:
    """An rclpy node in the test process, on the test's own domain, spun in a background thread."""

    def __init__(self, domain_id: int, name: str = 'harness_probe', use_sim_time: bool = False):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.parameter import Parameter

        self._rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node(
            name, context=self.context, parameter_overrides=[Parameter('use_sim_time', value=use_sim_time)]
        )
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._lock = threading.Lock()
        self._clock_cond = threading.Condition()
        self._clock_sub = None
        self._sim_now: float | None = None
        self._stop = False
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self):
        while not self._stop and self.context.ok():
            try:
                self.executor.spin_once(timeout_sec=0.05)
            except Exception:  # context shut down under us
                if self._stop:
                    return
                raise

    def publisher(self, msg_type, topic: str, qos=10):
        return self.node.create_publisher(msg_type, topic, qos)

    def subscribe(self, msg_type, topic: str, qos=None, raw: bool = False) -> 'Collector':
        return Collector(self, msg_type, topic, qos, raw)

    def wait_for_topic(
        self, msg_type, topic: str, count: int = 1, timeout: float = 20.0, qos=None, predicate: Callable | None = None
    ) -> list:
        """Wait for ``count`` messages (matching ``predicate``) on ``topic``; fail at the deadline."""
        collector = self.subscribe(msg_type, topic, qos)
        try:
            return collector.wait(count, timeout, predicate)
        finally:
            collector.close()

    def wait_until(self, condition: Callable[[], bool], timeout: float, what: str):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if condition():
                return
            time.sleep(0.02)
        raise AssertionError(f'timed out after {timeout} s waiting for {what}')

    def wait_for_subscribers(self, publisher, count: int = 1, timeout: float = 20.0):
        self.wait_until(
            lambda: publisher.get_subscription_count() >= count,
            timeout,
            f'{count} subscriber(s) on {publisher.topic_name}',
        )
        time.sleep(MATCH_SETTLE_S)

    def wait_for_subscriber_node(self, topic: str, node_name: str, timeout: float = 20.0):
        """Wait until the node named ``node_name`` subscribes ``topic`` (a subscriber count can be
        satisfied by a recorder or another tool before the node that matters has matched)."""

        def subscribed():
            return any(info.node_name == node_name for info in self.node.get_subscriptions_info_by_topic(topic))

        self.wait_until(subscribed, timeout, f'{node_name} subscribing {topic}')
        time.sleep(MATCH_SETTLE_S)

    def topic_names(self) -> dict[str, list[str]]:
        return dict(self.node.get_topic_names_and_types())

    # ------------------------------------------------------------------ topics from interface tables

    def collectors(
        self, table: Iterable, *topics: str, namespace: str = '', qos: dict | None = None
    ) -> tuple['Collector', ...]:
        """One :class:`Collector` per name in ``topics``, in that order, the message type of each
        taken from ``table`` (``robot_common.parameters.TopicSpec`` entries: a pair table such as
        ``robot_common.ardrone_interface.TOPICS`` and/or a node's ``SPEC.topics``), so a test names
        only the topics it listens to. ``namespace`` is prefixed to relative names; ``qos``
        ({topic: profile}) overrides the collector's default (reliable, depth 1000) per topic.
        Raises KeyError for a topic not in the table, ValueError where the table disagrees on its type."""
        types = _topic_types(table, topics)
        qos = qos or {}
        return tuple(self.subscribe(types[t], _in_namespace(namespace, t), qos.get(t)) for t in topics)

    def publishers(self, table: Iterable, *topics: str, namespace: str = '', matched: int = 0) -> tuple:
        """One publisher (depth 10) per name in ``topics``, in that order, typed from ``table`` as in
        :meth:`collectors`; with ``matched`` > 0 each is returned once it has that many subscribers
        (:meth:`wait_for_subscribers`). Raises KeyError / ValueError as :meth:`collectors`."""
        types = _topic_types(table, topics)
        pubs = tuple(self.publisher(types[t], _in_namespace(namespace, t)) for t in topics)
        for pub in pubs if matched > 0 else ():
            self.wait_for_subscribers(pub, matched)
        return pubs

    # ------------------------------------------------------------------ parameters

    def _call(self, srv_type, service: str, request, timeout: float):
        """Call ``service`` once the server is discovered; returns the response, fails at the deadline."""
        with self._lock:
            client = self.node.create_client(srv_type, service)
        try:
            if not client.wait_for_service(timeout_sec=timeout):
                raise AssertionError(f'no service {service} within {timeout} s')
            future = client.call_async(request)
            self.wait_until(future.done, timeout, f'the reply of {service}')
            return future.result()
        finally:
            with self._lock:
                self.node.destroy_client(client)

    @staticmethod
    def _node_path(node: str) -> str:
        return node if node.startswith('/') else '/' + node

    def set_parameters(self, node: str, values: dict, timeout: float = 20.0) -> list:
        """Set ``values`` ({name: Python value}) on ``node`` (full name, leading ``/`` optional) in one
        ``set_parameters`` call; the type follows the value (float → double, int → integer, str,
        bool, lists). Returns the list of ``rcl_interfaces/msg/SetParametersResult`` in order."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter

        request = SetParameters.Request(
            parameters=[Parameter(name, value=value).to_parameter_msg() for name, value in values.items()]
        )
        return list(self._call(SetParameters, f'{self._node_path(node)}/set_parameters', request, timeout).results)

    def set_parameter(self, node: str, name: str, value, timeout: float = 20.0):
        """Set one parameter; returns its ``SetParametersResult`` (``successful``, ``reason``)."""
        return self.set_parameters(node, {name: value}, timeout)[0]

    def get_parameters(self, node: str, names: list[str], timeout: float = 20.0) -> dict:
        """{name: (ParameterType int, Python value)} read through ``node``'s ``get_parameters``."""
        from rcl_interfaces.srv import GetParameters
        from rclpy.parameter import parameter_value_to_python

        response = self._call(
            GetParameters, f'{self._node_path(node)}/get_parameters', GetParameters.Request(names=list(names)), timeout
        )
        return {n: (v.type, parameter_value_to_python(v)) for n, v in zip(names, response.values)}

    def describe_parameters(self, node: str, names: list[str], timeout: float = 20.0) -> dict:
        """{name: rcl_interfaces/msg/ParameterDescriptor} through ``node``'s ``describe_parameters``."""
        from rcl_interfaces.srv import DescribeParameters

        response = self._call(
            DescribeParameters,
            f'{self._node_path(node)}/describe_parameters',
            DescribeParameters.Request(names=list(names)),
            timeout,
        )
        return dict(zip(names, response.descriptors))

    # ------------------------------------------------------------------ simulated time

    def _ensure_clock(self) -> None:
        if self._clock_sub is not None:
            return
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock

        def on_clock(msg) -> None:
            with self._clock_cond:
                self._sim_now = msg.clock.sec + msg.clock.nanosec * 1e-9
                self._clock_cond.notify_all()

        with self._lock:
            # best effort matches a /clock publisher of either reliability
            self._clock_sub = self.node.create_subscription(
                Clock, '/clock', on_clock, QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
            )

    def sim_time(self, timeout: float = 30.0) -> float:
        """The latest ``/clock`` time [s]; waits (wall ``timeout``) for the first one."""
        self._ensure_clock()
        with self._clock_cond:
            if not self._clock_cond.wait_for(lambda: self._sim_now is not None, timeout):
                raise AssertionError(f'no /clock message within {timeout} s of wall time')
            return self._sim_now

    def wait_sim_time(self, t: float, wall_timeout: float | None = None) -> float:
        """Block until ``/clock`` reaches ``t`` [s of simulated time]; returns the clock reached.

        The wall-time guard (default: 60 s + 20 × the simulated time still to go) only catches a
        simulator that stopped publishing; a slow machine makes the wait longer, never failing it."""
        now = self.sim_time()
        guard = wall_timeout if wall_timeout is not None else 60.0 + 20.0 * max(0.0, t - now)
        with self._clock_cond:
            if not self._clock_cond.wait_for(lambda: self._sim_now >= t, guard):
                raise AssertionError(
                    f'/clock stuck at {self._sim_now:.3f} s: {t:.3f} s not reached within {guard:.0f} s of wall time'
                )
            return self._sim_now

    def sim_deadline(self, sim_timeout: float) -> 'SimDeadline':
        """A deadline ``sim_timeout`` simulated seconds from now (see :class:`SimDeadline`)."""
        return SimDeadline(self, self.sim_time() + sim_timeout, sim_timeout)

    def wait_until_sim(self, condition: Callable[[], bool], sim_timeout: float, what: str) -> None:
        """Poll ``condition`` until it holds; fail once ``sim_timeout`` s of simulated time passed."""
        deadline = self.sim_deadline(sim_timeout)
        while not condition():
            deadline.check(what)
            time.sleep(0.02)

    def close(self):
        self._stop = True
        self._thread.join(2.0)
        self.executor.shutdown()
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self.context)


def _in_namespace(namespace: str, topic: str) -> str:
    """``topic`` under ``namespace`` unless it is absolute (``/diagnostics``)."""
    if not namespace or topic.startswith('/'):
        return topic
    return f'{namespace.rstrip("/")}/{topic}'


def _topic_types(table: Iterable, topics: Iterable[str]) -> dict:
    """{topic: message class} for ``topics`` from the ``TopicSpec`` rows of ``table``; raises
    KeyError for a topic the table lacks, ValueError where two rows give it different types."""
    from robot_common.parameters import interface_class

    rows = list(table)
    types = {}
    for name in topics:
        names = {row.type for row in rows if row.name == name and row.direction in ('pub', 'sub')}
        if not names:
            raise KeyError(f'topic {name!r} is in none of the interface tables given')
        if len(names) > 1:
            raise ValueError(f'topic {name!r} has different types in the tables given: {sorted(names)}')
        types[name] = interface_class(names.pop())
    return types


def stamp_key(stamp) -> tuple[int, int]:
    """A ``builtin_interfaces/Time`` as a hashable (sec, nanosec)."""
    return (stamp.sec, stamp.nanosec)


def transforms_by_stamp(tf: 'Collector', parent: str, child: str, last_stamp, timeout: float = 10.0) -> dict:
    """{(sec, nanosec): TransformStamped} of every ``parent`` → ``child`` transform received on the
    /tf collector ``tf``, once one stamped ``last_stamp`` arrived (the odometry an odom → base_link
    broadcaster stamps its transforms with). Raises AssertionError at the deadline (wall ``timeout``)."""
    wanted = stamp_key(last_stamp)

    def edges(msg) -> list:
        return [t for t in msg.transforms if (t.header.frame_id, t.child_frame_id) == (parent, child)]

    tf.wait(1, timeout, lambda m: any(stamp_key(t.header.stamp) == wanted for t in edges(m)))
    return {stamp_key(t.header.stamp): t for msg in tf.snapshot() for t in edges(msg)}


class SimDeadline:
    """A deadline on ``/clock``: :meth:`expired` once the simulated time passed ``at``; a wall-time
    guard (60 s + 20 × the simulated span) fails only when the clock stops advancing."""

    def __init__(self, probe: Probe, at: float, span: float):
        self.probe, self.at, self.span = probe, at, span
        self.wall_guard = time.monotonic() + 60.0 + 20.0 * span

    def expired(self) -> bool:
        return self.probe.sim_time() >= self.at

    def check(self, what: str) -> None:
        """Raise AssertionError naming ``what`` if the deadline (or its wall guard) passed."""
        if self.expired():
            raise AssertionError(
                f'{what}: not within {self.span:g} s of simulated time (/clock {self.probe.sim_time():.2f} s)'
            )
        if time.monotonic() > self.wall_guard:
            raise AssertionError(
                f'{what}: /clock stuck at {self.probe.sim_time():.2f} s (deadline {self.at:.2f} s of simulated time)'
            )


class Collector:
    """Messages received on one topic, with a timestamp of receipt."""

    def __init__(self, probe: Probe, msg_type, topic: str, qos, raw: bool):
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        self.probe = probe
        self.topic = topic
        self.messages: list = []
        self.times: list[float] = []
        self._cond = threading.Condition()
        if qos is None:
            qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        with probe._lock:
            self.subscription = probe.node.create_subscription(msg_type, topic, self._on_msg, qos, raw=raw)

    def _on_msg(self, msg):
        with self._cond:
            self.messages.append(msg)
            self.times.append(time.monotonic())
            self._cond.notify_all()

    def wait(
        self, count: int = 1, timeout: float = 20.0, predicate: Callable | None = None, sim_timeout: float | None = None
    ) -> list:
        """The first ``count`` received messages matching ``predicate``, once there are that many.

        ``timeout`` is wall time; with ``sim_timeout`` the deadline is that many seconds of
        simulated time (``/clock``, see :meth:`Probe.wait_sim_time`) instead. Raises AssertionError."""
        if sim_timeout is not None:
            deadline = self.probe.sim_deadline(sim_timeout)
            while True:
                matching = [m for m in self.snapshot() if predicate is None or predicate(m)]
                if len(matching) >= count:
                    return matching
                try:
                    deadline.check(f'{self.topic}: {len(matching)} of {count} messages')
                except AssertionError as exc:
                    raise AssertionError(f'{exc} ({len(self.snapshot())} received in all)') from None
                with self._cond:
                    self._cond.wait(0.1)
        deadline = time.monotonic() + timeout
        with self._cond:
            while True:
                matching = [m for m in self.messages if predicate is None or predicate(m)]
                if len(matching) >= count:
                    return matching
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise AssertionError(
                        f'{self.topic}: {len(matching)} of {count} messages within {timeout} s '
                        f'({len(self.messages)} received in all)'
                    )
                self._cond.wait(min(remaining, 0.1))

    def snapshot(self) -> list:
        with self._cond:
            return list(self.messages)

    def clear(self):
        with self._cond:
            self.messages.clear()
            self.times.clear()

    def close(self):
        with self.probe._lock:
            self.probe.node.destroy_subscription(self.subscription)


# ----------------------------------------------------------------------------- fixtures


@pytest.fixture
def ros_domain():
    lease = DomainLease()
    try:
        yield lease.domain_id
    finally:
        lease.release()


@pytest.fixture
def ros_env(ros_domain):
    env = dict(os.environ)
    apply_discovery_env(env, ros_domain)
    env['PYTHONUNBUFFERED'] = '1'
    # Test processes share the test process's stdout pipe otherwise; keep colour codes out.
    env['RCUTILS_COLORIZED_OUTPUT'] = '0'
    return env


@pytest.fixture
def launcher(request, ros_env):
    """Start processes; afterwards shut them down and assert they all exited cleanly."""
    launch = Launcher(ros_env)
    yield launch
    codes = launch.shutdown_all()
    failed_call = getattr(request.node, 'rep_call', None)
    if failed_call is not None and failed_call.failed:
        sys.stdout.write('\n===== captured process output (test failed) =====\n' + launch.report() + '\n')
        return
    bad = {
        name: code
        for name, code, proc in zip(codes.keys(), codes.values(), reversed(launch.processes))
        if code not in proc.allowed_exit_codes
    }
    if bad:
        sys.stdout.write('\n===== captured process output =====\n' + launch.report() + '\n')
        pytest.fail(f'post-shutdown: processes did not exit cleanly: {bad}', pytrace=False)


@pytest.fixture
def probe(ros_domain, ros_env):
    # The probe lives in this process: the middleware reads these from the environment.
    saved = apply_discovery_env(os.environ, ros_domain)
    node = Probe(ros_domain)
    try:
        yield node
    finally:
        node.close()
        restore_env(os.environ, saved)


def pytest_collection_modifyitems(config, items):
    """Node tests run real-time multi-process graphs on a small machine: each gets one retry, as
    launch_testing's ``retry_on_failure`` gives (a test that is really broken still fails)."""
    for item in items:
        uses_graph = item.get_closest_marker('ros') or {'launcher', 'probe'} & set(getattr(item, 'fixturenames', ()))
        if uses_graph and not item.get_closest_marker('flaky'):
            item.add_marker(pytest.mark.flaky(reruns=1))


@pytest.hookimpl(tryfirst=True, hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    setattr(item, 'rep_' + report.when, report)


def pytest_terminal_summary(terminalreporter):
    """No silent reruns: name every graph test that needed its retry (a flake to fix, not to hide)."""
    reruns = terminalreporter.stats.get('rerun', [])
    if not reruns:
        return
    terminalreporter.section('graph tests that needed their retry (flakes to fix)', sep='-', yellow=True)
    for report in reruns:
        reason = report.longrepr.reprcrash.message.splitlines()[0] if hasattr(report.longrepr, 'reprcrash') else ''
        terminalreporter.write_line(f'RERUN {report.nodeid}: {reason[:160]}')
