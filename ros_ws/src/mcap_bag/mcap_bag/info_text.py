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
    return (f'{time.strftime("%b %d %Y %H:%M:%S", time.localtime(seconds))}.{rest:09d} '
            f'({seconds}.{rest:09d})')


def format_info(reader: BagReader) -> str:
    label = 'Files:'
    lines = []
    for i, summary in enumerate(reader.files):
        note = '' if summary.complete else '  (truncated: recovered complete chunks)'
        lines.append(f'{label if i == 0 else "":<19}{os.path.basename(summary.path)}{note}')
    duration = reader.duration_ns
    lines += [
        f'{"Bag size:":<19}{human_size(reader.size)}',
        f'{"Storage id:":<19}mcap',
        f'{"ROS Distro:":<19}{reader.ros_distro or "unknown"}',
        f'{"Duration:":<19}{duration // 1_000_000_000}.{duration % 1_000_000_000:09d}s',
        f'{"Start:":<19}{stamp(reader.start_ns)}',
        f'{"End:":<19}{stamp(reader.end_ns)}',
        f'{"Messages:":<19}{reader.message_count}',
    ]
    topics = sorted(reader.topics.values(), key=lambda t: t.name)
    if not topics:
        lines.append('Topic information: ')
    for i, topic in enumerate(topics):
        head = 'Topic information: ' if i == 0 else ' ' * 19
        lines.append(f'{head}Topic: {topic.name} | Type: {topic.type} | '
                     f'Count: {topic.message_count} | '
                     f'Serialization Format: {topic.serialization_format}')
    return '\n'.join(lines)
