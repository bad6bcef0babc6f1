"""``info`` output in the layout of ``ros2 bag info`` (ROS-free)."""

from __future__ import annotations

import os
import time

from .bag_reader import BagReader


def human_size(size: int) -> str:
    value = float(size)
    for unit in ('B', 'KiB', 'MiB', 'GiB'):
        if value < 1024.0 or unit == 'GiB':
            return f'{value:.0f} {unit}' if unit == 'B' else f'{value:.1f} {unit}'
        value /= 1024.0
    return f'{size} B'


def stamp(ns: int) -> str:
    seconds, rest = divmod(ns, 1_000_000_000)
    return f'{time.strftime("%b %d %Y %H:%M:%S", time.localtime(seconds))}.{rest:09d} ({seconds}.{rest:09d})'


SERVICE_EVENT_SUFFIX = '/_service_event'
REQUEST_EVENTS = (0, 1)  # service_msgs/msg/ServiceEventInfo REQUEST_SENT, REQUEST_RECEIVED
RESPONSE_EVENTS = (2, 3)  # RESPONSE_SENT, RESPONSE_RECEIVED


def is_service_event_topic(name: str, type_name: str) -> bool:
    """Whether a topic carries service introspection events (``<service>/_service_event``)."""
    return (
        len(name) > len(SERVICE_EVENT_SUFFIX)
        and name.endswith(SERVICE_EVENT_SUFFIX)
        and '/srv/' in type_name
        and type_name.endswith('_Event')
        and len(type_name) > len('_Event')
    )


def service_event_key(data: bytes) -> tuple[int, bytes, int] | None:
    """(event_type, client_gid, sequence_number) of a serialized ``*_Event`` message (CDR).

    The event's first field is ``service_msgs/msg/ServiceEventInfo``: uint8 event_type, a
    builtin_interfaces/Time (two 4-byte fields), char[16] client_gid, int64 sequence_number
    (8-aligned). Returns None for data too short to hold it.
    """
    if len(data) < 4 + 40:
        return None
    order = '<' if data[1] & 1 else '>'
    import struct

    event_type = data[4]
    client_gid = data[4 + 12 : 4 + 28]
    (sequence,) = struct.unpack_from(order + 'q', data, 4 + 32)
    return event_type, client_gid, sequence


def _topic_lines(topics) -> list[str]:
    lines = []
    for i, topic in enumerate(topics):
        head = 'Topic information: ' if i == 0 else ' ' * 19
        lines.append(
            f'{head}Topic: {topic.name} | Type: {topic.type} | '
            f'Count: {topic.message_count} | '
            f'Serialization Format: {topic.serialization_format}'
        )
    return lines or ['Topic information: ']


def _service_of(topic) -> tuple[str, str]:
    return topic.name[: -len(SERVICE_EVENT_SUFFIX)], topic.type[: -len('_Event')]


def ordered_topics(reader: BagReader) -> list:
    return sorted(reader.topics.values(), key=lambda t: t.name)


def topic_names(reader: BagReader) -> str:
    """``ros2 bag info -t``: one topic name a line, service event topics left out."""
    return '\n'.join(t.name for t in ordered_topics(reader) if not is_service_event_topic(t.name, t.type))


def format_info(reader: BagReader, verbose: bool = False) -> str:
    """The text ``ros2 bag info`` (Jazzy) prints, as one string without the final newline.

    Service event topics are listed as services, not topics, and their messages are not counted
    in ``Messages:``. ``verbose`` (``-v``) reads the service events and prints request and
    response counts (distinct sequence numbers per client) instead of event counts; it raises
    BagError if the bag cannot be read.
    """
    topics = [t for t in ordered_topics(reader) if not is_service_event_topic(t.name, t.type)]
    services = [t for t in ordered_topics(reader) if is_service_event_topic(t.name, t.type)]
    lines = ['']
    for i, summary in enumerate(reader.files):
        note = '' if summary.complete else '  (truncated: recovered complete chunks)'
        lines.append(f'{"Files:" if i == 0 else "":<19}{os.path.basename(summary.path)}{note}')
    if not reader.files:
        lines.append('Files:             ')
    duration = reader.duration_ns
    service_messages = sum(t.message_count for t in services)
    lines += [
        f'{"Bag size:":<19}{human_size(reader.size)}',
        f'{"Storage id:":<19}mcap',
        f'{"ROS Distro:":<19}{reader.ros_distro or "unknown"}',
        f'{"Duration:":<19}{duration // 1_000_000_000}.{duration % 1_000_000_000:09d}s',
        f'{"Start:":<19}{stamp(reader.start_ns)}',
        f'{"End:":<19}{stamp(reader.end_ns)}',
        f'{"Messages:":<19}{reader.message_count - service_messages}',
    ]
    lines += _topic_lines(topics)
    lines.append(f'{"Service:":<19}{len(services)}')
    if verbose:
        counts = _request_response_counts(reader, services)
        head = 'Service information: '
        if not services:
            lines.append(head)
        for i, topic in enumerate(services):
            name, type_name = _service_of(topic)
            requests, responses = counts[topic.name]
            lines.append(
                f'{head if i == 0 else " " * len(head)}Service: {name} | '
                f'Type: {type_name} | Request Count: {requests} | '
                f'Response Count: {responses} | '
                f'Serialization Format: {topic.serialization_format}'
            )
    else:
        head = 'Service information: '
        if not services:
            lines.append(head)
        for i, topic in enumerate(services):
            name, type_name = _service_of(topic)
            lines.append(
                f'{head if i == 0 else " " * 21}Service: {name} | Type: {type_name} | '
                f'Event Count: {topic.message_count} | '
                f'Serialization Format: {topic.serialization_format}'
            )
    return '\n'.join(lines)


def _request_response_counts(reader: BagReader, services) -> dict[str, tuple[int, int]]:
    requests: dict[str, set] = {t.name: set() for t in services}
    responses: dict[str, set] = {t.name: set() for t in services}
    if services:
        for topic, _log, _pub, data in reader.messages([t.name for t in services]):
            key = service_event_key(data)
            if key is None:
                continue
            event_type, client, sequence = key
            if event_type in REQUEST_EVENTS:
                requests[topic].add((client, sequence))
            elif event_type in RESPONSE_EVENTS:
                responses[topic].add((client, sequence))
    return {name: (len(requests[name]), len(responses[name])) for name in requests}
