"""The ROS-free parts of the Foxglove bridge: name filters, asset resolution, parameter values,
JSON to message conversion, the service schema text and the drop counters.

Names and meanings follow the stock foxglove_bridge: whitelists are lists of regular expressions
that must match the *whole* name; parameter names on the wire are ``<node>.<param>``, split at
the first ``.``; ``package://pkg/path`` assets resolve only to files under ``share/pkg``.
"""

from __future__ import annotations

import math
import os
import re
import threading
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Sequence

from mcap_bag.msg_definitions import DELIMITER, dependencies, msg_path, split_type
from robot_common.counters import EventCounters

#: Capability strings of the Foxglove WebSocket protocol that this bridge implements.
CAPABILITIES = ('clientPublish', 'parameters', 'parametersSubscribe', 'services', 'connectionGraph', 'assets', 'time')
DEFAULT_CAPABILITIES = ['clientPublish', 'parameters', 'parametersSubscribe', 'services', 'connectionGraph', 'assets']
#: Message encodings a client may publish with; JSON first so that a client that picks the first
#: supported encoding (Lichtblick) needs no message definition of its own.
CLIENT_ENCODINGS = ['json', 'cdr']
PARAM_SEP = '.'
#: foxglove_bridge's default ``asset_uri_allowlist``: meshes, textures, URDF and xacro files under package://.
DEFAULT_ASSET_URI_ALLOWLIST = [
    r'^package://(?:[-\w%]+/)*[-\w%.]+\.(?:dae|fbx|glb|gltf|jpeg|jpg|mtl|obj|png|stl|tif|tiff'
    r'|urdf|webp|xacro)$'
]


class NameFilter:
    """Whole-name match against any of a list of regular expressions (foxglove_bridge whitelists)."""

    def __init__(self, what: str, patterns: Sequence[str]):
        self.patterns = []
        for pattern in patterns:
            try:
                self.patterns.append(re.compile(pattern))
            except re.error as exc:
                raise ValueError(f'{what}: invalid regular expression {pattern!r} ({exc})') from None

    def __call__(self, name: str) -> bool:
        """True if ``name`` matches one pattern entirely."""
        return any(p.fullmatch(name) for p in self.patterns)


def check_capabilities(names: Iterable[str], use_sim_time: bool) -> set[str]:
    """The capability set to serve: ``names`` plus ``time`` with sim time.

    Raises ValueError naming an unknown capability string.
    """
    chosen = set()
    for name in names:
        if name not in CAPABILITIES:
            raise ValueError(f'capabilities: unknown capability {name!r} (one of {", ".join(CAPABILITIES)})')
        chosen.add(name)
    if use_sim_time:
        chosen.add('time')
    return chosen


def is_hidden(name: str) -> bool:
    """A ROS name with a segment starting with ``_`` (action internals, ``_parameter_events``…)."""
    return any(part.startswith('_') for part in name.split('/') if part)


class AssetError(Exception):
    """A ``package://`` URI that is malformed, refused or names no file."""


_PACKAGE_RE = re.compile(r'^package://([A-Za-z0-9_]+)/(.+)$')


def resolve_asset(uri: str, share_dir: Callable[[str], str], allowed: Callable[[str], bool] | None = None) -> str:
    """The file ``package://pkg/rel/path`` names under ``share_dir(pkg)``.

    Only ``package://`` URIs are served; ``..``/``.``/empty segments and backslashes are refused,
    so the path stays lexically under the share directory. Symlinks the package installed there
    are followed (a ``--symlink-install`` share directory is made of them). ``allowed`` (the
    ``asset_uri_allowlist`` filter) must accept the URI. Raises AssetError with a one-line reason.
    """
    if allowed is not None and not allowed(uri):
        raise AssetError(f'{uri!r}: refused by asset_uri_allowlist')
    match = _PACKAGE_RE.match(uri)
    if not match:
        raise AssetError(f'{uri!r}: only package://<package>/<path> URIs are served')
    package, relative = match.groups()
    parts = relative.split('/')
    if any(part in ('', '.', '..') for part in parts) or '\\' in relative or '\x00' in relative:
        raise AssetError(f'{uri!r}: refused (empty, "." or ".." path segment)')
    try:
        root = os.path.abspath(share_dir(package))
    except Exception as exc:  # PackageNotFoundError and friends
        raise AssetError(f'{uri!r}: unknown package {package!r}') from exc
    path = os.path.normpath(os.path.join(root, *parts))
    if os.path.commonpath([root, path]) != root:
        raise AssetError(f'{uri!r}: refused (outside the share directory of {package})')
    if not os.path.isfile(path):
        raise AssetError(f'{uri!r}: no such file')
    return path


def split_parameter_name(name: str) -> tuple[str, str]:
    """(fully qualified node, parameter) of a wire name ``/ns/node.param.with.dots``.

    Raises ValueError for a name without a node part.
    """
    node, sep, param = name.partition(PARAM_SEP)
    if not sep or not node.startswith('/') or not param:
        raise ValueError(f'parameter name {name!r} is not <node>.<parameter>')
    return node, param


# rcl_interfaces/msg/ParameterType codes
P_NOT_SET, P_BOOL, P_INTEGER, P_DOUBLE, P_STRING = 0, 1, 2, 3, 4
P_BYTE_ARRAY, P_BOOL_ARRAY, P_INTEGER_ARRAY, P_DOUBLE_ARRAY, P_STRING_ARRAY = 5, 6, 7, 8, 9
_VALUE_FIELD = {
    P_BOOL: 'bool_value',
    P_INTEGER: 'integer_value',
    P_DOUBLE: 'double_value',
    P_STRING: 'string_value',
    P_BYTE_ARRAY: 'byte_array_value',
    P_BOOL_ARRAY: 'bool_array_value',
    P_INTEGER_ARRAY: 'integer_array_value',
    P_DOUBLE_ARRAY: 'double_array_value',
    P_STRING_ARRAY: 'string_array_value',
}


def ros_value_to_native(value) -> Any:
    """The Python value of an ``rcl_interfaces/ParameterValue`` (None when not set)."""
    field_name = _VALUE_FIELD.get(value.type)
    if field_name is None:
        return None
    native = getattr(value, field_name)
    if value.type == P_BYTE_ARRAY:
        return bytes(b[0] if isinstance(b, bytes) else b for b in native)
    if value.type in (P_BOOL_ARRAY, P_INTEGER_ARRAY, P_DOUBLE_ARRAY, P_STRING_ARRAY):
        return [v.item() if hasattr(v, 'item') else v for v in native]
    return native


def native_to_ros_value(native, current_type: int, value_cls):
    """An ``rcl_interfaces/ParameterValue`` (``value_cls``) for ``native``, typed like the
    parameter's current type where the value allows it (a JSON ``2`` for a double becomes 2.0).

    Raises ValueError for a value that fits no parameter type (a mixed list, NaN for an integer).
    """
    value = value_cls()
    if isinstance(native, bool):
        kind = P_BOOL
    elif isinstance(native, int):
        kind = P_DOUBLE if current_type == P_DOUBLE else P_INTEGER
    elif isinstance(native, float):
        if current_type == P_INTEGER and native.is_integer():
            kind, native = P_INTEGER, int(native)
        else:
            kind = P_DOUBLE
    elif isinstance(native, str):
        kind = P_STRING
    elif isinstance(native, (bytes, bytearray)):
        kind = P_BYTE_ARRAY
    elif isinstance(native, (list, tuple)):
        items = list(native)
        if current_type in (P_BOOL_ARRAY, P_INTEGER_ARRAY, P_DOUBLE_ARRAY, P_STRING_ARRAY) and not items:
            kind = current_type
        elif items and all(isinstance(v, bool) for v in items):
            kind = P_BOOL_ARRAY
        elif items and all(isinstance(v, str) for v in items):
            kind = P_STRING_ARRAY
        elif items and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in items):
            if current_type == P_INTEGER_ARRAY and all(float(v).is_integer() for v in items):
                kind, items = P_INTEGER_ARRAY, [int(v) for v in items]
            elif all(isinstance(v, int) for v in items) and current_type != P_DOUBLE_ARRAY:
                kind = P_INTEGER_ARRAY
            else:
                kind, items = P_DOUBLE_ARRAY, [float(v) for v in items]
        else:
            raise ValueError(f'a list parameter must hold values of one type, got {native!r}'[:200])
        native = items
    else:
        raise ValueError(f'unsupported parameter value {native!r}'[:200])
    if kind == P_DOUBLE:
        native = float(native)
    value.type = kind
    setattr(value, _VALUE_FIELD[kind], native if kind != P_BYTE_ARRAY else [bytes([b]) for b in native])
    return value


_INT_TYPES = {'int8', 'uint8', 'int16', 'uint16', 'int32', 'uint32', 'int64', 'uint64', 'byte', 'char', 'octet'}
_FLOAT_TYPES = {'float', 'double', 'float32', 'float64', 'long double'}


def fill_message(msg, data: dict):
    """Set the fields of the ROS message ``msg`` from a JSON object (nested objects, lists);
    missing fields keep their defaults. Returns ``msg``.

    Raises ValueError for an unknown field, a value of the wrong kind or a non-finite number
    (a NaN set-point never reaches a controller from here).
    """
    if not isinstance(data, dict):
        raise ValueError(f'{type(msg).__name__}: expected a JSON object, got {type(data).__name__}')
    fields = msg.get_fields_and_field_types()
    for key, value in data.items():
        if key not in fields:
            raise ValueError(f'{type(msg).__name__} has no field {key!r} (fields: {", ".join(fields)})')
        setattr(msg, key, _convert(getattr(msg, key), fields[key], value, f'{type(msg).__name__}.{key}'))
    return msg


def _convert(current, type_name: str, value, where: str):
    base = re.sub(r'<=?\d+$', '', type_name)  # bounded strings
    if base.startswith('sequence<') or re.search(r'\[\d*\]$', base):
        if not isinstance(value, list):
            raise ValueError(f'{where}: expected a list')
        element = base[len('sequence<') : -1] if base.startswith('sequence<') else re.sub(r'\[\d*\]$', '', base)
        element = element.split(',')[0].strip()
        if element in _INT_TYPES or element in _FLOAT_TYPES or element in ('boolean', 'bool', 'string'):
            return [_scalar(element, v, where) for v in value]
        factory = type(current[0]) if len(current) else _message_class(element)
        return [fill_message(factory(), v) for v in value]
    if (
        base in _INT_TYPES
        or base in _FLOAT_TYPES
        or base in ('boolean', 'bool')
        or base.startswith(('string', 'wstring'))
    ):
        return _scalar(base, value, where)
    if isinstance(value, dict):
        return fill_message(current, value)
    raise ValueError(f'{where}: expected a JSON object for {type_name}')


def _scalar(kind: str, value, where: str):
    if kind in ('boolean', 'bool'):
        if not isinstance(value, bool):
            raise ValueError(f'{where}: expected true or false')
        return value
    if kind.startswith(('string', 'wstring')):
        if not isinstance(value, str):
            raise ValueError(f'{where}: expected a string')
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f'{where}: expected a number')
    if kind in _FLOAT_TYPES:
        if not math.isfinite(value):
            raise ValueError(f'{where}: not a finite number')
        return float(value)
    if isinstance(value, float) and not value.is_integer():
        raise ValueError(f'{where}: expected an integer')
    return int(value)


def _message_class(type_name: str):
    import importlib

    package, _, name = type_name.replace('/msg/', '/').partition('/')
    return getattr(importlib.import_module(f'{package}.msg'), name)


def message_class(type_name: str, kind: str = 'msg'):
    """The Python class of ``pkg/msg/Type`` (or ``pkg/srv/Type`` with ``kind='srv'``).

    Raises ValueError for an unknown type.
    """
    import importlib

    match = re.fullmatch(r'([A-Za-z][A-Za-z0-9_]*)/(?:(?:msg|srv|action)/)?([A-Za-z][A-Za-z0-9_]*)', type_name)
    if not match:
        raise ValueError(f'not a type name: {type_name!r}')
    try:
        return getattr(importlib.import_module(f'{match.group(1)}.{kind}'), match.group(2))
    except (ImportError, AttributeError):
        raise ValueError(f'unknown type {type_name!r}') from None


def message_to_json(msg) -> object:
    """A JSON-ready value of a ROS message (nested dicts and lists)."""
    if hasattr(msg, 'get_fields_and_field_types'):
        return {name: message_to_json(getattr(msg, name)) for name in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple)) or hasattr(msg, 'tolist'):
        return [message_to_json(v) for v in (msg.tolist() if hasattr(msg, 'tolist') else msg)]
    if isinstance(msg, bytes):
        return list(msg)
    if isinstance(msg, float) and not math.isfinite(msg):
        return None
    return msg


def service_definitions(type_name: str, share_dir=None) -> tuple[str, str]:
    """(request, response) ``ros2msg`` texts of ``pkg/srv/Type``: each half of the ``.srv`` file,
    then its dependencies in the recorder's concatenated form (mcap_bag.msg_definitions).

    Raises ValueError when the ``.srv`` file or a dependency is missing.
    """
    from mcap_bag.errors import BagError
    from mcap_bag.msg_definitions import ament_share_directory

    share_dir = share_dir or ament_share_directory
    package, name = split_type(type_name.replace('/srv/', '/'))
    try:
        path = os.path.join(share_dir(package), 'srv', name + '.srv')
        with open(path, encoding='utf-8') as handle:
            text = handle.read()
    except (BagError, OSError) as exc:
        raise ValueError(f'no definition for service type {type_name!r} ({exc})') from None
    request, _sep, response = text.partition('\n---')
    response = response.lstrip('-').lstrip('\n')
    try:
        return _concatenated(request, package, share_dir), _concatenated(response, package, share_dir)
    except (BagError, OSError) as exc:
        raise ValueError(f'service type {type_name!r}: {exc}') from None


def _concatenated(root: str, package: str, share_dir) -> str:
    seen: set[str] = set()

    def append(text: str, pkg: str) -> str:
        result = text
        for dep in dependencies(text, pkg):
            if dep not in seen:
                seen.add(dep)
                with open(msg_path(dep, share_dir), encoding='utf-8') as handle:
                    dep_text = handle.read()
                result += '\n' + DELIMITER + '\nMSG: ' + dep + '\n' + append(dep_text, dep.split('/')[0])
        return result

    return append(root, package)


class DropCounts(EventCounters):
    """What the bridge could not deliver, by cause: ``slow_client`` (SDK notices of a full client
    outbox, each one or more oldest messages dropped), ``oversize`` (messages larger than
    send_buffer_limit, never queued), ``rejected`` (client messages not valid for their channel)."""

    NAMES = 'slow_client oversize rejected'


@dataclass
class ClientStats:
    """One WebSocket client as the SDK's log records describe it, by its address."""

    address: str
    connected: bool = True
    channels: set[int] = field(default_factory=set)  # channel ids it subscribes to now
    outbox_full: int = 0  # notices of its outbox full (the oldest messages dropped)
    dropped: int = 0  # messages the notices counted (the SDK names a count in some notices)
    outbox_full_by_channel: dict[int, int] = field(default_factory=dict)  # notices while subscribed, per channel


_OUTBOX_FULL_RE = re.compile(r'outbox for client (\S+) full(?:, dropped (\d+) messages)?')
_REGISTERED_RE = re.compile(r'^(Registered|Unregistered) client (\S+)')
_SUBSCRIBED_RE = re.compile(r'^Client (\S+) (subscribed to|unsubscribed from) channel (\d+)')


class DropCounter:
    """Thread-safe drop counters, fed from the ROS callbacks and the SDK's log records.

    Each client has a bounded outbox in the SDK (foxglove-sdk 0.30.3: ``message_backlog_size``
    messages); when a slow client's outbox is full the SDK drops its oldest message and logs
    ``outbox for client <addr> full`` (rate-limited: one notice stands for one or more drops, so
    notices are counted, and messages where the notice gives their number). The SDK's records of
    clients registering and subscribing give, per client, the channels it held at each notice:
    the outbox is shared by the client's channels and the SDK does not say whose message it
    dropped, so per channel the count is of notices while subscribed, not of messages.
    """

    def __init__(self):
        self._lock = threading.Lock()
        self.counts = DropCounts()
        self.clients: dict[str, ClientStats] = {}
        self.oversize_by_topic: dict[str, int] = {}

    @property
    def slow_clients(self) -> dict[str, int]:
        """Outbox-full notices per client address."""
        with self._lock:
            return {a: c.outbox_full for a, c in self.clients.items() if c.outbox_full}

    def add(self, cause: str, n: int = 1, topic: str | None = None):
        with self._lock:
            self.counts.count(cause, n)
            if cause == 'oversize' and topic is not None:
                self.oversize_by_topic[topic] = self.oversize_by_topic.get(topic, 0) + n

    def snapshot(self) -> DropCounts:
        with self._lock:
            return DropCounts(**self.counts.snapshot())

    def oversize_topics(self) -> dict[str, int]:
        """Messages dropped as larger than send_buffer_limit, per topic."""
        with self._lock:
            return dict(self.oversize_by_topic)

    def client_snapshot(self) -> list[ClientStats]:
        """A copy of every client's statistics (disconnected ones until forget_disconnected)."""
        with self._lock:
            return [
                ClientStats(
                    c.address, c.connected, set(c.channels), c.outbox_full, c.dropped, dict(c.outbox_full_by_channel)
                )
                for c in self.clients.values()
            ]

    def forget_disconnected(self) -> None:
        """Drop the clients that have left (after their last statistics were published)."""
        with self._lock:
            for address in [a for a, c in self.clients.items() if not c.connected]:
                del self.clients[address]

    def _client(self, address: str) -> ClientStats:
        return self.clients.setdefault(address, ClientStats(address))

    def sdk_record(self, message: str) -> bool:
        """Account one SDK log line about clients (connect, subscribe, outbox full); True if it
        was one (the caller need not log it)."""
        match = _OUTBOX_FULL_RE.search(message)
        if match:
            with self._lock:
                self.counts.count('slow_client')
                client = self._client(match.group(1))
                client.outbox_full += 1
                client.dropped += int(match.group(2) or 0)
                for channel in client.channels:
                    client.outbox_full_by_channel[channel] = client.outbox_full_by_channel.get(channel, 0) + 1
            return True
        match = _REGISTERED_RE.match(message)
        if match:
            with self._lock:
                self._client(match.group(2)).connected = match.group(1) == 'Registered'
            return False  # still worth an info line
        match = _SUBSCRIBED_RE.match(message)
        if match:
            with self._lock:
                channels = self._client(match.group(1)).channels
                if match.group(2) == 'subscribed to':
                    channels.add(int(match.group(3)))
                else:
                    channels.discard(int(match.group(3)))
            return True
        return False
