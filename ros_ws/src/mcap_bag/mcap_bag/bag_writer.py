"""Writing a rosbag2 bag directory: ``metadata.yaml`` (version 9) + ``<bag>_N.mcap``.

ROS-free: the caller hands over (topic, type, QoS profiles, serialized CDR bytes, times) and this
module produces the layout of docs/architecture.md §4: MCAP profile ``ros2``, one
``ros2msg`` schema per type with the full recursive definition, channels carrying
``offered_qos_profiles`` and ``topic_type_hash``, zstd-compressed chunks with message indexes and
a summary (written by the ``mcap`` library's Writer), a ``rosbag2`` metadata record, and a
``metadata.yaml`` that is written when the bag opens, refreshed on every :meth:`BagWriter.flush`
and finalised on :meth:`BagWriter.close` — so a killed recorder leaves a readable directory whose
loss is bounded by the flush interval.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from typing import Callable

import yaml
from mcap.writer import CompressionType, Writer

from . import __version__
from .errors import BagError
from .msg_definitions import cached_full_text, split_type
from .qos_yaml import dump_profiles, normalise_profile

METADATA_VERSION = 9
METADATA_FILE = 'metadata.yaml'
DEFAULT_CHUNK_SIZE = 1024 * 1024
LIBRARY = f'mcap_bag {__version__}'


def default_bag_name(now: float | None = None) -> str:
    """``rosbag2_YYYY_MM_DD-HH_MM_SS`` in local time, as ``ros2 bag record`` names its output."""
    return time.strftime('rosbag2_%Y_%m_%d-%H_%M_%S', time.localtime(now))


@dataclass
class TopicInfo:
    name: str
    type: str
    offered_qos_profiles: list
    type_description_hash: str = ''
    serialization_format: str = 'cdr'
    message_count: int = 0


@dataclass
class FileInfo:
    path: str
    start_ns: int = 0
    end_ns: int = 0
    message_count: int = 0
    channels: dict = field(default_factory=dict)  # topic index -> channel id in this file


def metadata_dict(topics: list[TopicInfo], files: list[FileInfo], ros_distro: str) -> dict:
    """The ``rosbag2_bagfile_information`` map (§3.5) for the given topics and files."""
    counted = [f for f in files if f.message_count]
    start = min((f.start_ns for f in counted), default=0)
    end = max((f.end_ns for f in counted), default=0)
    return {'rosbag2_bagfile_information': {
        'version': METADATA_VERSION,
        'storage_identifier': 'mcap',
        'duration': {'nanoseconds': end - start},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': sum(t.message_count for t in topics),
        'topics_with_message_count': [{
            'topic_metadata': {
                'name': t.name, 'type': t.type,
                'serialization_format': t.serialization_format,
                'offered_qos_profiles': [normalise_profile(p) for p in t.offered_qos_profiles],
                'type_description_hash': t.type_description_hash,
            },
            'message_count': t.message_count,
        } for t in topics],
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [f.path for f in files],
        'files': [{
            'path': f.path,
            'starting_time': {'nanoseconds_since_epoch': f.start_ns if f.message_count else 0},
            'duration': {'nanoseconds': (f.end_ns - f.start_ns) if f.message_count else 0},
            'message_count': f.message_count,
        } for f in files],
        'custom_data': None,
        'ros_distro': ros_distro,
    }}


def dump_metadata(meta: dict) -> str:
    return yaml.safe_dump(meta, sort_keys=False, default_flow_style=False, width=1000)


class BagWriter:
    """Writes one bag directory; not thread-safe (the recorder calls it from one thread).

    ``max_bag_size`` (bytes) and ``max_bag_duration_ns`` split the bag into ``<bag>_1.mcap``, …
    (0 = no split). ``definition_source(type)`` returns the schema text (installed ``.msg`` files
    by default).
    """

    def __init__(self, bag_dir: str, *, max_bag_size: int = 0, max_bag_duration_ns: int = 0,
                 chunk_size: int = DEFAULT_CHUNK_SIZE, compression: str = 'zstd',
                 ros_distro: str | None = None,
                 definition_source: Callable[[str], str] = cached_full_text):
        bag_dir = os.path.abspath(bag_dir)
        if os.path.exists(bag_dir):
            raise BagError(f'output {bag_dir} already exists; refusing to overwrite a bag')
        parent = os.path.dirname(bag_dir)
        if not os.path.isdir(parent):
            raise BagError(f'cannot create {bag_dir}: directory {parent} does not exist')
        if max_bag_size < 0 or max_bag_duration_ns < 0:
            raise BagError('max bag size and duration must not be negative')
        try:
            self._compression = {'zstd': CompressionType.ZSTD, 'none': CompressionType.NONE,
                                 '': CompressionType.NONE}[compression]
        except KeyError:
            raise BagError(f'unknown chunk compression {compression!r} (zstd or none)') from None
        try:
            os.mkdir(bag_dir)
        except OSError as exc:
            raise BagError(f'cannot create {bag_dir}: {exc.strerror}') from None
        self.bag_dir = bag_dir
        self.name = os.path.basename(bag_dir)
        self.max_bag_size = int(max_bag_size)
        self.max_bag_duration_ns = int(max_bag_duration_ns)
        self.chunk_size = int(chunk_size)
        self.ros_distro = ros_distro if ros_distro is not None else os.environ.get('ROS_DISTRO', '')
        self._definition_source = definition_source
        self.topics: list[TopicInfo] = []
        self._topic_index: dict[str, int] = {}
        self._schema_text: dict[str, str] = {}
        self.files: list[FileInfo] = []
        self._writer: Writer | None = None
        self._stream = None
        self._schemas: dict[str, int] = {}
        self._closed = False
        self._open_file()
        self._write_metadata_yaml()

    # ------------------------------------------------------------------ topics and messages

    def add_topic(self, name: str, type_name: str, offered_qos_profiles: list | None = None,
                  type_hash: str = '') -> int:
        """Register a topic (idempotent by name); returns the index used by :meth:`write`."""
        if name in self._topic_index:
            index = self._topic_index[name]
            if self.topics[index].type != type_name:
                raise BagError(f'topic {name} recorded as {self.topics[index].type}, '
                               f'now offered as {type_name}')
            return index
        split_type(type_name)
        if type_name not in self._schema_text:
            self._schema_text[type_name] = self._definition_source(type_name)
        topic = TopicInfo(name, type_name, [normalise_profile(p) for p in offered_qos_profiles or []],
                          type_hash or '')
        self.topics.append(topic)
        index = len(self.topics) - 1
        self._topic_index[name] = index
        self._register_channel(index)
        return index

    def topic_index(self, name: str) -> int | None:
        return self._topic_index.get(name)

    def write(self, topic: int, data: bytes, log_time_ns: int, publish_time_ns: int = 0):
        """Append one serialized message of topic index ``topic``."""
        current = self.files[-1]
        if current.message_count and self._should_split(current, log_time_ns):
            self._split()
            current = self.files[-1]
        channel = current.channels[topic]
        self._writer.add_message(channel, log_time_ns, data, publish_time_ns or log_time_ns)
        if current.message_count == 0:
            current.start_ns = current.end_ns = log_time_ns
        elif log_time_ns > current.end_ns:
            current.end_ns = log_time_ns
        elif log_time_ns < current.start_ns:
            current.start_ns = log_time_ns
        current.message_count += 1
        self.topics[topic].message_count += 1

    def write_many(self, topic: int, batch):
        """Append ``(data, log_time_ns, publish_time_ns)`` tuples of one topic."""
        for data, log_time_ns, publish_time_ns in batch:
            self.write(topic, data, log_time_ns, publish_time_ns)

    @property
    def message_count(self) -> int:
        return sum(t.message_count for t in self.topics)

    # ------------------------------------------------------------------ durability

    def flush(self):
        """Close the open chunk, push it to the OS and refresh metadata.yaml.

        After this returns, everything written so far survives the process being killed.
        """
        if self._closed:
            return
        self._writer.flush()
        self._write_metadata_yaml()

    def close(self):
        """Finish the MCAP file (summary, footer) and write the final metadata.yaml."""
        if self._closed:
            return
        self._closed = True
        self._finish_file()
        self._write_metadata_yaml()

    def metadata(self) -> dict:
        return metadata_dict(self.topics, self.files, self.ros_distro)

    # ------------------------------------------------------------------ internals

    def _should_split(self, current: FileInfo, log_time_ns: int) -> bool:
        if self.max_bag_duration_ns and log_time_ns - current.start_ns >= self.max_bag_duration_ns:
            return True
        return bool(self.max_bag_size) and self._stream.tell() >= self.max_bag_size

    def _open_file(self):
        path = f'{self.name}_{len(self.files)}.mcap'
        self._stream = open(os.path.join(self.bag_dir, path), 'wb')
        self._writer = Writer(self._stream, chunk_size=self.chunk_size,
                              compression=self._compression)
        self._writer.start(profile='ros2', library=LIBRARY)
        self._schemas = {}
        self.files.append(FileInfo(path))
        self._writer.add_metadata('rosbag2', {'serialized_metadata': dump_metadata(self.metadata())})
        for index in range(len(self.topics)):
            self._register_channel(index)

    def _register_channel(self, index: int):
        topic = self.topics[index]
        schema = self._schemas.get(topic.type)
        if schema is None:
            schema = self._writer.register_schema(
                topic.type, 'ros2msg', self._schema_text[topic.type].encode('utf-8'))
            self._schemas[topic.type] = schema
        self.files[-1].channels[index] = self._writer.register_channel(
            topic.name, topic.serialization_format, schema,
            {'offered_qos_profiles': dump_profiles(topic.offered_qos_profiles),
             'topic_type_hash': topic.type_description_hash})

    def _finish_file(self):
        self._writer.flush()
        self._writer.add_metadata('rosbag2', {'serialized_metadata': dump_metadata(self.metadata())})
        self._writer.finish()
        self._stream.close()

    def _split(self):
        self._finish_file()
        self._open_file()
        self._write_metadata_yaml()

    def _write_metadata_yaml(self):
        path = os.path.join(self.bag_dir, METADATA_FILE)
        tmp = path + '.tmp'
        with open(tmp, 'w', encoding='utf-8') as handle:
            handle.write(dump_metadata(self.metadata()))
        os.replace(tmp, path)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
