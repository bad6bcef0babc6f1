"""What a recorded run holds, read from a rosbag2 (MCAP) bag without ROS: the topics and their
rates, the robots (found by their topics), and per robot the series and metrics of the report.

A drone is a namespace with ``sonar_height`` (sensor_msgs/Range); a ground robot is a namespace
with ``odom`` (nav_msgs/Odometry) and no ``sonar_height``. Times are log (receive) times in
seconds from the first message of the bag.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

#: Topics (relative to a robot's namespace) whose messages the report decodes.
DRONE_TOPICS = ('sonar_height', 'altitude_controller/state', 'altitude_controller/mission', 'cmd_vel', 'state',
                'battery', 'takeoff', 'land', 'payload')
GROUND_TOPICS = ('odom', 'nav_fsm/mode', 'nav_fsm/status', 'goal_pose', 'cmd_vel', 'collision', 'battery')
GROUND_RANGE = re.compile(r'(ir|sonar)_\d+$')
#: Index of each field of ``altitude_controller/state`` (std_msgs/Float64MultiArray ``data``), as
#: ``altitude_control.nodes.altitude_controller.STATE_FIELDS``.
STATE = {'time': 0, 'setpoint': 1, 'altitude': 2, 'error': 3, 'model_output': 4, 'theta1': 5, 'theta2': 6,
         'control': 7, 'control_unsaturated': 8, 'velocity': 9, 'saturated': 10, 'stale': 11}
#: diagnostic_msgs/DiagnosticStatus levels; rcl_interfaces/Log levels from WARN on.
DIAG_LEVELS = {0: 'OK', 1: 'WARN', 2: 'ERROR', 3: 'STALE'}
LOG_LEVELS = {30: 'WARN', 40: 'ERROR', 50: 'FATAL'}
WORLD_IN_LOG = re.compile(r'unicycle_sim ready: world=(\S+) \(')


class BagError(Exception):
    """The bag is missing or cannot be read (one line, for the command line)."""


@dataclass
class TopicStats:
    topic: str
    msgtype: str
    count: int = 0
    first: float = math.nan
    last: float = math.nan

    @property
    def rate(self) -> float:
        """Mean message rate [Hz] between the first and the last message (NaN below 2 messages)."""
        span = self.last - self.first
        return (self.count - 1) / span if self.count > 1 and span > 0 else math.nan


@dataclass
class Run:
    path: str
    start_ns: int = 0
    duration: float = 0.0
    topics: dict[str, TopicStats] = field(default_factory=dict)
    series: dict[str, list] = field(default_factory=dict)   # topic -> [(t [s], message)]
    drones: list[str] = field(default_factory=list)          # namespaces ('' = root)
    ground_robots: list[str] = field(default_factory=list)
    undecodable: dict[str, int] = field(default_factory=dict)

    def get(self, namespace: str, name: str) -> list:
        return self.series.get(join(namespace, name), [])


def join(namespace: str, name: str) -> str:
    return f'{namespace}/{name}' if namespace else f'/{name}'


def _namespaces(topics: dict[str, TopicStats], leaf: str, msgtype: str) -> list[str]:
    return sorted(t[:-len(leaf) - 1] for t, s in topics.items()
                  if (t == f'/{leaf}' or t.endswith(f'/{leaf}')) and s.msgtype == msgtype)


def read_run(path: str | Path) -> Run:
    """Read a bag directory (or a single .mcap file) for the report.

    Raises BagError (one line) for a missing bag or one the reader cannot open or read through."""
    p = Path(path)
    if not p.exists():
        raise BagError(f'bag not found: {p}')
    try:
        return _read(p)
    except BagError:
        raise
    except Exception as exc:  # rosbags raises its own error types for a corrupt or truncated bag
        first_line = str(exc).splitlines()[0] if str(exc) else ""
        raise BagError(f'{p}: cannot read bag: {type(exc).__name__}: {first_line}') from exc


def _read(p: Path) -> Run:
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    run = Run(path=str(p))
    with AnyReader([p], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for c in reader.connections:
            run.topics.setdefault(c.topic, TopicStats(c.topic, c.msgtype))
        run.drones = _namespaces(run.topics, 'sonar_height', 'sensor_msgs/msg/Range')
        run.ground_robots = [ns for ns in _namespaces(run.topics, 'odom', 'nav_msgs/msg/Odometry')
                             if ns not in run.drones]
        wanted = {'/diagnostics', '/rosout'}
        for ns in run.drones:
            wanted.update(join(ns, name) for name in DRONE_TOPICS)
        for ns in run.ground_robots:
            wanted.update(join(ns, name) for name in GROUND_TOPICS)
            wanted.update(t for t in run.topics
                          if t.startswith(join(ns, '')) and GROUND_RANGE.match(t.rsplit('/', 1)[-1]))
        start = reader.start_time if reader.message_count else 0
        run.start_ns = start
        for connection, stamp, raw in reader.messages():
            t = (stamp - start) * 1e-9
            stats = run.topics[connection.topic]
            stats.count += 1
            stats.first = t if math.isnan(stats.first) else stats.first
            stats.last = t
            if connection.topic in wanted:
                try:
                    msg = reader.deserialize(raw, connection.msgtype)
                except Exception:  # a message that does not decode is counted, not fatal
                    run.undecodable[connection.topic] = run.undecodable.get(connection.topic, 0) + 1
                    continue
                run.series.setdefault(connection.topic, []).append((t, msg))
        run.duration = max((s.last for s in run.topics.values() if s.count), default=0.0)
    return run


# --- drone -------------------------------------------------------------------------------------

def state_array(run: Run, ns: str) -> tuple[np.ndarray, np.ndarray]:
    """(log times, rows of ``altitude_controller/state``), rows padded with NaN to 12 fields."""
    rows = run.get(ns, 'altitude_controller/state')
    if not rows:
        return np.empty(0), np.empty((0, len(STATE)))
    width = max(len(STATE), max(len(m.data) for _, m in rows))
    data = np.full((len(rows), width), np.nan)
    for k, (_, m) in enumerate(rows):
        data[k, :len(m.data)] = m.data
    return np.array([t for t, _ in rows]), data


@dataclass
class Waypoint:
    index: int
    setpoint: float
    start: float
    end: float
    metrics: dict | None     # altitude_control.metrics.step_metrics, or None (no step to measure)
    rms_error: float
    initial: float = math.nan  # altitude at the set-point change [m]
    note: str = ''


def waypoint_metrics(t: np.ndarray, state: np.ndarray) -> list[Waypoint]:
    """One entry per set-point held by the controller (a waypoint): the step response from the
    altitude at its start (overshoot, rise, settling, steady-state error, control RMS of
    ``altitude_control.metrics.step_metrics``, times from the set-point change) and the RMS
    altitude error over the waypoint. Samples with a non-finite altitude are left out."""
    from altitude_control.metrics import step_metrics
    if len(t) == 0:
        return []
    r = state[:, STATE['setpoint']]
    change = np.flatnonzero(np.diff(r) != 0) + 1
    bounds = [0, *change.tolist(), len(t)]
    out = []
    for k in range(len(bounds) - 1):
        i, j = bounds[k], bounds[k + 1]
        seg_t, y, u = t[i:j], state[i:j, STATE['altitude']], state[i:j, STATE['control']]
        ok = np.isfinite(y) & np.isfinite(u)
        seg_t, y, u = seg_t[ok], y[ok], u[ok]
        _, first = np.unique(seg_t, return_index=True)
        seg_t, y, u = seg_t[first], y[first], u[first]
        setpoint = float(r[i])
        wp = Waypoint(k + 1, setpoint, float(t[i]), float(t[j - 1]), None,
                      float(np.sqrt(np.mean((setpoint - y) ** 2))) if len(y) else math.nan)
        if not math.isfinite(setpoint):
            wp.note = 'no set-point'
        elif len(y) < 2:
            wp.note = 'fewer than 2 finite samples'
        else:
            y0 = float(state[i - 1, STATE['altitude']]) if i > 0 and math.isfinite(state[i - 1, STATE['altitude']]) \
                else float(y[0])
            wp.initial = y0
            try:
                wp.metrics = step_metrics(seg_t, y, setpoint, u, initial_value=y0)
            except ValueError as exc:
                wp.note = str(exc)
            except IndexError:  # python-control's step_info when the response never reaches 90 % of the step
                wp.note = 'left before the response reached 90 % of the step: no step metrics'
        out.append(wp)
    return out


# --- ground robot ------------------------------------------------------------------------------

def world_from_log(run: Run) -> str | None:
    """The world file the unicycle simulator loaded, from its start line in /rosout (None if absent)."""
    for _, m in run.series.get('/rosout', []):
        match = WORLD_IN_LOG.search(m.msg)
        if match and match.group(1) != '(none)':
            return match.group(1)
    return None


def load_world(name: str | None):
    """quad_sim World from a path or shipped world name; a recorded path that does not exist on
    this machine is looked up by its file name among the shipped worlds. Returns (World | None, note)."""
    from quad_sim.world import World, world_file
    if not name:
        return None, 'no world recorded (pass --world): the map shows the path only'
    for candidate in (name, Path(name).stem):
        try:
            return World.load(world_file(candidate)), f'world: {Path(name).name}'
        except (FileNotFoundError, ValueError, OSError):
            continue
    return None, f'world {name} not found: the map shows the path only'


def mode_at(times: np.ndarray, modes: list[tuple[float, str]]) -> list[str]:
    """The navigation mode in force at each time (the first recorded mode before it starts)."""
    if not modes:
        return ['path'] * len(times)
    mt = np.array([t for t, _ in modes])
    idx = np.clip(np.searchsorted(mt, times, side='right') - 1, 0, len(modes) - 1)
    return [modes[i][1] for i in idx]


def time_to_goal(run: Run, ns: str) -> tuple[float | None, str]:
    """Seconds from the first goal to the first ``at_goal`` mode after it, and a one-line note."""
    goals = run.get(ns, 'goal_pose')
    modes = [(t, m.data) for t, m in run.get(ns, 'nav_fsm/mode')]
    if not goals:
        return None, 'no goal recorded'
    t_goal = goals[0][0]
    reached = [t for t, mode in modes if mode == 'at_goal' and t >= t_goal]
    if not reached:
        last = modes[-1][1] if modes else 'no mode recorded'
        return None, f'goal not reached (last mode: {last})'
    return reached[0] - t_goal, f'goal reached {reached[0] - t_goal:.2f} s after it was sent'


def status_values(run: Run, ns: str, key: str) -> tuple[np.ndarray, np.ndarray]:
    """A numeric key of the navigator's status (``nav_fsm/status`` values) over time."""
    ts, vs = [], []
    for t, arr in run.get(ns, 'nav_fsm/status'):
        for status in arr.status:
            for kv in status.values:
                if kv.key == key:
                    try:
                        ts.append(t)
                        vs.append(float(kv.value))
                    except ValueError:
                        ts.pop()
    return np.array(ts), np.array(vs)


# --- graph-wide --------------------------------------------------------------------------------

@dataclass
class Finding:
    source: str
    level: str
    message: str
    count: int
    first: float
    last: float


def diagnostics_findings(run: Run) -> list[Finding]:
    """Every WARN / ERROR / STALE status of /diagnostics, grouped by (name, level, message)."""
    groups: dict[tuple, Finding] = {}
    for t, arr in run.series.get('/diagnostics', []):
        for status in arr.status:
            level = int.from_bytes(status.level, 'little') if isinstance(status.level, bytes) else int(status.level)
            if level == 0:
                continue
            key = (status.name, level, status.message)
            f = groups.setdefault(key, Finding(status.name, DIAG_LEVELS.get(level, str(level)), status.message,
                                               0, t, t))
            f.count += 1
            f.last = t
    return sorted(groups.values(), key=lambda f: (f.first, f.source))


def log_findings(run: Run) -> list[Finding]:
    """Every /rosout line from WARN on, grouped by (node, level, text)."""
    groups: dict[tuple, Finding] = {}
    for t, m in run.series.get('/rosout', []):
        level = int.from_bytes(m.level, 'little') if isinstance(m.level, bytes) else int(m.level)
        if level < 30:
            continue
        key = (m.name, level, m.msg)
        f = groups.setdefault(key, Finding(m.name, LOG_LEVELS.get(level, str(level)), m.msg, 0, t, t))
        f.count += 1
        f.last = t
    return sorted(groups.values(), key=lambda f: (f.first, f.source))


def diagnostics_counts(run: Run) -> dict[str, int]:
    """Number of statuses per level name in /diagnostics."""
    counts = {name: 0 for name in DIAG_LEVELS.values()}
    for _, arr in run.series.get('/diagnostics', []):
        for status in arr.status:
            level = int.from_bytes(status.level, 'little') if isinstance(status.level, bytes) else int(status.level)
            counts[DIAG_LEVELS.get(level, str(level))] = counts.get(DIAG_LEVELS.get(level, str(level)), 0) + 1
    return counts
