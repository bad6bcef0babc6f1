"""rosbag2 (MCAP) input and output for the analysis tools.

Topics are matched by suffix so namespaced recordings work (``/ardrone/sonar_height``):
``altitude_setpoint`` (std_msgs/Float64), ``sonar_height`` (sensor_msgs/Range, the altitude),
``cmd_vel`` (geometry_msgs/Twist, linear.z = vertical-speed command). Timestamps are the
receive (log) times in seconds from the first message of the bag.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

SUFFIXES = {'setpoint': 'altitude_setpoint', 'altitude': 'sonar_height', 'command': 'cmd_vel'}


@dataclass
class AltitudeRecord:
    path: str
    series: dict = field(default_factory=dict)  # name -> (t [s], values)
    topics: dict = field(default_factory=dict)  # name -> full topic name
    dropped: dict = field(default_factory=dict)  # name -> count of invalid samples (NaN/±inf range)

    def has(self, name: str) -> bool:
        return name in self.series and len(self.series[name][0]) > 0

    def require(self, *names):
        missing = [n for n in names if not self.has(n)]
        if missing:
            raise ValueError(
                f'{self.path}: no messages on topic(s) ending in ' + ', '.join(SUFFIXES[n] for n in missing)
            )


def _match(topic: str, suffix: str) -> bool:
    return topic == suffix or topic.endswith('/' + suffix)


def namespace_of(topic: str, suffix: str) -> str:
    """The namespace of ``topic`` (``/pv`` for ``/pv/sonar_height``; ``/`` at the root)."""
    head = topic[: -len(suffix)].rstrip('/')
    return head if head.startswith('/') else '/' + head


def _normalise_namespace(namespace: str) -> str:
    return '/' + namespace.strip('/') if namespace.strip('/') else '/'


def choose_namespace(topics, namespace: str | None = None, needed=('altitude', 'command')) -> str:
    """The namespace whose topics to read from a bag holding ``topics`` (names).

    With ``namespace`` None the bag must hold the ``needed`` series under one namespace only.
    Raises ValueError naming the namespaces present when there are several (or when the requested
    one is not among them).
    """
    holding: dict[str, set] = {}
    for topic in topics:
        for name in SUFFIXES:
            if _match(topic, SUFFIXES[name]):
                holding.setdefault(namespace_of(topic, SUFFIXES[name]), set()).add(name)
    complete = sorted(ns for ns, names in holding.items() if set(needed) <= names) or sorted(holding)
    if namespace is not None:
        ns = _normalise_namespace(namespace)
        if ns not in holding:
            raise ValueError(
                f'no {"/".join(SUFFIXES[n] for n in needed)} topics under namespace {ns}; '
                f'the bag has them under {", ".join(complete) or "no namespace"}'
            )
        return ns
    if len(complete) > 1:
        raise ValueError(
            f'the bag holds {len(complete)} drones (namespaces {", ".join(complete)}); choose one with --namespace'
        )
    return complete[0] if complete else '/'


def read_altitude_bag(path, namespace: str | None = None) -> AltitudeRecord:
    """Read setpoint, altitude and vertical-speed command series from a rosbag2 directory.

    ``namespace``: read the topics under it (``/pv``); None: the bag must hold one drone only.
    Raises FileNotFoundError for a missing bag and ValueError for an unreadable one, for one
    without the topics, or for several drones without ``namespace``."""
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f'bag not found: {p}')
    try:
        return _read(p, namespace)
    except (ValueError, FileNotFoundError):
        raise
    except Exception as exc:  # rosbags reader errors (AnyReaderError, corrupt MCAP, ...)
        raise ValueError(f'{p}: cannot read bag: {exc}') from exc


def _read(p: Path, namespace: str | None = None) -> AltitudeRecord:
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    rec = AltitudeRecord(path=str(p))
    raw: dict[str, tuple[list, list]] = {k: ([], []) for k in SUFFIXES}
    with AnyReader([p], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        conns = {}
        topics = [c.topic for c in reader.connections]
        if not any(_match(t, suffix) for t in topics for suffix in SUFFIXES.values()):
            raise ValueError(f'{p}: none of the topics {sorted(SUFFIXES.values())} in the bag')
        ns = choose_namespace(topics, namespace)
        for c in reader.connections:
            for name, suffix in SUFFIXES.items():
                if c.topic == (f'{ns}/{suffix}' if ns != '/' else f'/{suffix}') and name not in conns:
                    conns[name] = c
                    rec.topics[name] = c.topic
        if not conns:
            raise ValueError(f'{p}: none of the topics {sorted(SUFFIXES.values())} in the bag')
        by_id = {c.id: n for n, c in conns.items()}
        for conn, stamp, data in reader.messages(connections=list(conns.values())):
            name = by_id[conn.id]
            msg: Any = reader.deserialize(data, conn.msgtype)
            if name == 'setpoint':
                v = float(msg.data)
            elif name == 'altitude':
                v = float(msg.range)
            else:
                tw = msg.twist if hasattr(msg, 'twist') else msg  # TwistStamped or Twist
                v = float(tw.linear.z)
            raw[name][0].append(stamp * 1e-9)
            raw[name][1].append(v)
    t0 = min((ts[0] for ts, _ in raw.values() if ts), default=0.0)
    for name, (ts, vs) in raw.items():
        t = np.asarray(ts) - t0
        values = np.asarray(vs)
        ok = np.isfinite(values)
        rec.dropped[name] = int(np.sum(~ok))
        order = np.argsort(t[ok], kind='stable')
        rec.series[name] = (t[ok][order], values[ok][order])
    return rec


def write_altitude_bag(path, t, setpoint=None, altitude=None, command=None, namespace: str | list = ''):
    """Write a rosbag2 MCAP bag with the given series (all on the time stamps ``t`` [s]), under
    ``namespace`` or, given a list, the same series under each namespace (several drones)."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_JAZZY)
    Float64 = ts.types['std_msgs/msg/Float64']
    Range = ts.types['sensor_msgs/msg/Range']
    Twist = ts.types['geometry_msgs/msg/Twist']
    Vector3 = ts.types['geometry_msgs/msg/Vector3']
    Header = ts.types['std_msgs/msg/Header']
    Time = ts.types['builtin_interfaces/msg/Time']
    namespaces = [namespace] if isinstance(namespace, str) else list(namespace)
    t = np.asarray(t, float)
    with Writer(Path(path), version=9, storage_plugin=StoragePlugin.MCAP) as w:
        streams = []
        for ns in namespaces:
            prefix = ns.rstrip('/') + '/' if ns else '/'
            if setpoint is not None:
                c = w.add_connection(prefix + 'altitude_setpoint', Float64.__msgtype__, typestore=ts)
                streams.append((c, Float64.__msgtype__, [Float64(data=float(v)) for v in setpoint]))
            if altitude is not None:
                msgs = []
                for tk, v in zip(t, altitude):
                    sec = int(tk)
                    hdr = Header(stamp=Time(sec=sec, nanosec=int((tk - sec) * 1e9)), frame_id='sonar_link')
                    msgs.append(
                        Range(
                            header=hdr,
                            radiation_type=0,
                            field_of_view=0.7,
                            min_range=0.0,
                            max_range=6.0,
                            range=float(v),
                            variance=0.0,
                        )
                    )
                c = w.add_connection(prefix + 'sonar_height', Range.__msgtype__, typestore=ts)
                streams.append((c, Range.__msgtype__, msgs))
            if command is not None:
                z = Vector3(x=0.0, y=0.0, z=0.0)
                msgs = [Twist(linear=Vector3(x=0.0, y=0.0, z=float(v)), angular=z) for v in command]
                c = w.add_connection(prefix + 'cmd_vel', Twist.__msgtype__, typestore=ts)
                streams.append((c, Twist.__msgtype__, msgs))
        events = []
        for c, mt, msgs in streams:
            for k, m in enumerate(msgs):
                events.append((int(round((1.0 + t[k]) * 1e9)), c, mt, m))
        events.sort(key=lambda e: e[0])
        for stamp, c, mt, m in events:
            w.write(c, stamp, ts.serialize_cdr(m, mt))
    return Path(path)
