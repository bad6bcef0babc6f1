"""Writing a rosbag2 bag directory: ``metadata.yaml`` (version 9) + ``<bag>_N.mcap``.

ROS-free: the caller hands over (topic, type, QoS profiles, serialized CDR bytes, times) and this
module produces the layout of docs/architecture.md §4: MCAP profile ``ros2``, one
``ros2msg`` schema per type with the full recursive definition, channels carrying
``offered_qos_profiles`` and ``topic_type_hash``, zstd-compressed chunks with message indexes and
a summary (written by the ``mcap`` library's Writer), a ``rosbag2`` metadata record, and a
``metadata.yaml`` that is written when the bag opens, refreshed on every :meth:`BagWriter.flush`
and finalised on :meth:`BagWriter.close` — so a killed recorder leaves a readable directory whose
loss is bounded by the flush interval.

Storage failures (disk full, file-size limit, I/O error) raise :class:`StorageError` once and stop
the bag: the open file is cut back to the end of the last flushed chunk (freeing what the failed
write took), metadata.yaml records what is kept and, under ``custom_data``, why it stopped, so
``info`` names the reason. A bag that kept no message is removed entirely, so a rerun with the
same ``-o`` is not blocked by a half-made directory.
"""

from __future__ import annotations

import errno
import os
import time
from dataclasses import dataclass, field
from typing import BinaryIO, Callable

import yaml
from mcap.writer import CompressionType, Writer

from . import __version__
from .errors import BagError, StorageError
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
    return {
        'rosbag2_bagfile_information': {
            'version': METADATA_VERSION,
            'storage_identifier': 'mcap',
            'duration': {'nanoseconds': end - start},
            'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': sum(t.message_count for t in topics),
            'topics_with_message_count': [
                {
                    'topic_metadata': {
                        'name': t.name,
                        'type': t.type,
                        'serialization_format': t.serialization_format,
                        'offered_qos_profiles': [normalise_profile(p) for p in t.offered_qos_profiles],
                        'type_description_hash': t.type_description_hash,
                    },
                    'message_count': t.message_count,
                }
                for t in topics
            ],
            'compression_format': '',
            'compression_mode': '',
            'relative_file_paths': [f.path for f in files],
            'files': [
                {
                    'path': f.path,
                    'starting_time': {'nanoseconds_since_epoch': f.start_ns if f.message_count else 0},
                    'duration': {'nanoseconds': (f.end_ns - f.start_ns) if f.message_count else 0},
                    'message_count': f.message_count,
                }
                for f in files
            ],
            'custom_data': None,
            'ros_distro': ros_distro,
        }
    }


STOP_REASON_KEY = 'mcap_bag_stop_reason'  # custom_data key read back by bag_reader
_FULL = {errno.ENOSPC: 'disk full', errno.EFBIG: 'file size limit reached', errno.EDQUOT: 'disk quota exceeded'}


def describe_os_error(exc: OSError) -> str:
    """``No space left on device (disk full)`` and the like: the OS text and what it means."""
    text = exc.strerror or str(exc)
    meaning = _FULL.get(exc.errno) if exc.errno is not None else None
    return f'{text} ({meaning})' if meaning else text


def dump_metadata(meta: dict) -> str:
    return yaml.safe_dump(meta, sort_keys=False, default_flow_style=False, width=1000)


class BagWriter:
    """Writes one bag directory; not thread-safe (the recorder calls it from one thread).

    ``max_bag_size`` (bytes) and ``max_bag_duration_ns`` split the bag into ``<bag>_1.mcap``, …
    (0 = no split). ``data_crc`` writes the data-section CRC (default), so that
    :meth:`BagReader.verify` detects damage in any byte, including message indexes.
    ``definition_source(type)`` returns the schema text (installed ``.msg`` files
    by default).
    """

    def __init__(
        self,
        bag_dir: str,
        *,
        max_bag_size: int = 0,
        max_bag_duration_ns: int = 0,
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        compression: str = 'zstd',
        ros_distro: str | None = None,
        definition_source: Callable[[str], str] = cached_full_text,
        data_crc: bool = True,
    ):
        bag_dir = os.path.abspath(bag_dir)
        if os.path.exists(bag_dir):
            raise BagError(f'output {bag_dir} already exists; refusing to overwrite a bag')
        parent = os.path.dirname(bag_dir)
        if not os.path.isdir(parent):
            raise BagError(f'cannot create {bag_dir}: directory {parent} does not exist')
        if max_bag_size < 0 or max_bag_duration_ns < 0:
            raise BagError('max bag size and duration must not be negative')
        try:
            self._compression = {'zstd': CompressionType.ZSTD, 'none': CompressionType.NONE, '': CompressionType.NONE}[
                compression
            ]
        except KeyError:
            raise BagError(f'unknown chunk compression {compression!r} (zstd or none)') from None
        try:
            os.mkdir(bag_dir)
        except OSError as exc:
            raise BagError(f'cannot create {bag_dir}: {exc.strerror}') from None
        self.bag_dir = bag_dir
        self.failure = ''  # why the bag stopped early ('' while healthy)
        self.custom_data: dict[str, str] = {}
        self.name = os.path.basename(bag_dir)
        self.max_bag_size = int(max_bag_size)
        self.max_bag_duration_ns = int(max_bag_duration_ns)
        self.chunk_size = int(chunk_size)
        self.ros_distro = ros_distro if ros_distro is not None else os.environ.get('ROS_DISTRO', '')
        self._definition_source = definition_source
        self._data_crc = bool(data_crc)  # DataEnd CRC over the data section: verify covers every byte
        self.topics: list[TopicInfo] = []
        self._topic_index: dict[str, int] = {}
        self._schema_text: dict[str, str] = {}
        self.files: list[FileInfo] = []
        self._writer: Writer | None = None
        self._stream: BinaryIO | None = None
        self._schemas: dict[str, int] = {}
        self._closed = False
        self._created: list[str] = []  # files this writer made, removed if nothing is kept
        self._durable: tuple | None = None  # (file index, offset, file snapshot, topic counts) at the last flush
        try:
            self._open_file()
            self._write_metadata_yaml()
        except OSError as exc:
            self._fail(exc, self._current_path())

    # ------------------------------------------------------------------ topics and messages

    def add_topic(
        self, name: str, type_name: str, offered_qos_profiles: list | None = None, type_hash: str = ''
    ) -> int:
        """Register a topic (idempotent by name); returns the index used by :meth:`write`."""
        if name in self._topic_index:
            index = self._topic_index[name]
            if self.topics[index].type != type_name:
                raise BagError(f'topic {name} recorded as {self.topics[index].type}, now offered as {type_name}')
            return index
        split_type(type_name)
        if type_name not in self._schema_text:
            self._schema_text[type_name] = self._definition_source(type_name)
        topic = TopicInfo(name, type_name, [normalise_profile(p) for p in offered_qos_profiles or []], type_hash or '')
        self.topics.append(topic)
        index = len(self.topics) - 1
        self._topic_index[name] = index
        self._register_channel(index)
        return index

    def topic_index(self, name: str) -> int | None:
        return self._topic_index.get(name)

    def write(self, topic: int, data: bytes, log_time_ns: int, publish_time_ns: int = 0):
        """Append one serialized message of topic index ``topic``.

        Raises :class:`StorageError` if the bag cannot be written (it is then stopped) or was
        stopped by an earlier failure.
        """
        if self._closed:
            raise StorageError(self.failure or f'{self.bag_dir} is closed')
        current = self.files[-1]
        try:
            if current.message_count and self._should_split(current, log_time_ns):
                self._split()
                current = self.files[-1]
            channel = current.channels[topic]
            assert self._writer is not None and self._stream is not None  # a file is open until close()
            self._writer.add_message(channel, log_time_ns, data, publish_time_ns or log_time_ns)
        except OSError as exc:
            self._fail(exc, self._current_path())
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
        try:
            assert self._writer is not None and self._stream is not None  # a file is open until close()
            self._writer.flush()
            self._mark_durable()
            self._write_metadata_yaml()
        except OSError as exc:
            self._fail(exc, self._current_path())

    def close(self):
        """Finish the MCAP file (summary, footer) and write the final metadata.yaml.

        A no-op on a bag stopped by a storage failure; raises :class:`StorageError` if
        finishing fails.
        """
        if self._closed:
            return
        try:
            self._finish_file()
            self._closed = True
            self._write_metadata_yaml()
        except OSError as exc:
            self._fail(exc, self._current_path())

    def discard(self):
        """Remove the bag before anything was recorded (the recorder could not start)."""
        if self._closed or self.message_count:
            return
        self._closed = True
        try:
            if self._stream is not None:
                self._stream.close()
        except OSError:
            pass
        self._remove_everything()

    @property
    def failed(self) -> bool:
        return bool(self.failure)

    def metadata(self) -> dict:
        meta = metadata_dict(self.topics, self.files, self.ros_distro)
        if self.custom_data:
            meta['rosbag2_bagfile_information']['custom_data'] = dict(self.custom_data)
        return meta

    # ------------------------------------------------------------------ storage failures

    def _current_path(self) -> str:
        name = self.files[-1].path if self.files else METADATA_FILE
        return os.path.join(self.bag_dir, name)

    def _mark_durable(self):
        """Remember what is on disk now: the open file's length and the counts it holds."""
        current = self.files[-1]
        assert self._writer is not None and self._stream is not None  # a file is open until close()
        self._durable = (
            len(self.files) - 1,
            self._stream.tell(),
            (current.message_count, current.start_ns, current.end_ns),
            [t.message_count for t in self.topics],
        )

    def _fail(self, exc: OSError, path: str):
        """Stop the bag after a failed write: keep what is complete, raise StorageError."""
        self._closed = True
        cause = describe_os_error(exc)
        path = exc.filename if isinstance(exc.filename, str) else path
        try:
            if self._stream is not None:
                self._stream.close()
        except OSError:
            pass  # the buffered bytes that failed are dropped with it
        kept = self._cut_back_to_durable()
        if kept == 0:
            self._remove_everything()
            self.failure = f'cannot write {path}: {cause}; nothing was recorded, removed {self.bag_dir}'
            raise StorageError(self.failure) from None
        self.failure = (
            f'cannot write {path}: {cause}; recording stopped, {kept} messages kept '
            f'in {self.bag_dir} (read them with --recover)'
        )
        self.custom_data[STOP_REASON_KEY] = f'cannot write {os.path.basename(path)}: {cause}'
        try:
            self._write_metadata_yaml()
        except OSError:
            self._overwrite_metadata_yaml_in_place()
        raise StorageError(self.failure) from None

    def _overwrite_metadata_yaml_in_place(self):
        """On a disk too full for a new file: rewrite metadata.yaml in its own blocks.

        Overwriting bytes a file already holds needs no free space, so the listing is made
        true (a dropped file unlisted, counts cut back) if the new text is not longer than the
        old one; without the stop reason if only that fits.
        """
        path = os.path.join(self.bag_dir, METADATA_FILE)
        try:
            old_size = os.path.getsize(path)
            text = dump_metadata(self.metadata()).encode('utf-8')
            if len(text) > old_size:
                reason = self.custom_data.pop(STOP_REASON_KEY, None)
                text = dump_metadata(self.metadata()).encode('utf-8')
                if reason is not None:
                    self.custom_data[STOP_REASON_KEY] = reason
            if len(text) > old_size:
                return
            with open(path, 'r+b') as handle:
                handle.write(text)
                handle.truncate()
        except OSError:
            pass  # metadata.yaml from the last flush stays

    def _cut_back_to_durable(self) -> int:
        """Truncate the open file to its last flush; returns the messages kept in the bag."""
        if self._durable is None or self._durable[0] != len(self.files) - 1:
            current_count, offset = (0, 0, 0), 0
            counts = None
        else:
            _index, offset, current_count, counts = self._durable
        current = self.files[-1] if self.files else None
        if current is not None:
            lost = current.message_count - current_count[0]
            current.message_count, current.start_ns, current.end_ns = current_count
            if counts is not None:
                for topic, count in zip(self.topics, counts):
                    topic.message_count = count
            elif lost:
                # No flush in this file yet: nothing of it is kept; count back per topic is
                # unknown, so recount from the files that are complete.
                for topic in self.topics:
                    topic.message_count = 0
                self._recount_topics_from_complete_files()
            path = os.path.join(self.bag_dir, current.path)
            if current.message_count == 0:
                self._unlink(path)
                self.files.pop()
            else:
                try:
                    os.truncate(path, offset)
                except OSError:
                    pass
        return sum(f.message_count for f in self.files)

    def _recount_topics_from_complete_files(self):
        for topic, count in zip(self.topics, self._topic_counts_at_split):
            topic.message_count = count

    def _remove_everything(self):
        for name in self._created:
            self._unlink(os.path.join(self.bag_dir, name))
        for name in (METADATA_FILE, METADATA_FILE + '.tmp'):
            self._unlink(os.path.join(self.bag_dir, name))
        try:
            os.rmdir(self.bag_dir)
        except OSError:
            pass  # not empty: someone else put a file there; leave it

    @staticmethod
    def _unlink(path: str):
        try:
            os.unlink(path)
        except OSError:
            pass

    # ------------------------------------------------------------------ internals

    def _should_split(self, current: FileInfo, log_time_ns: int) -> bool:
        if self.max_bag_duration_ns and log_time_ns - current.start_ns >= self.max_bag_duration_ns:
            return True
        assert self._writer is not None and self._stream is not None  # a file is open until close()
        return bool(self.max_bag_size) and self._stream.tell() >= self.max_bag_size

    def _open_file(self):
        path = f'{self.name}_{len(self.files)}.mcap'
        self._topic_counts_at_split = [t.message_count for t in self.topics]
        self._stream = None
        self.files.append(FileInfo(path))
        self._created.append(path)
        self._stream = open(os.path.join(self.bag_dir, path), 'wb')
        self._writer = Writer(
            self._stream, chunk_size=self.chunk_size, compression=self._compression, enable_data_crcs=self._data_crc
        )
        self._writer.start(profile='ros2', library=LIBRARY)
        self._schemas = {}
        self._writer.add_metadata('rosbag2', {'serialized_metadata': dump_metadata(self.metadata())})
        for index in range(len(self.topics)):
            self._register_channel(index)

    def _register_channel(self, index: int):
        topic = self.topics[index]
        assert self._writer is not None and self._stream is not None  # a file is open until close()
        schema = self._schemas.get(topic.type)
        if schema is None:
            schema = self._writer.register_schema(topic.type, 'ros2msg', self._schema_text[topic.type].encode('utf-8'))
            self._schemas[topic.type] = schema
        self.files[-1].channels[index] = self._writer.register_channel(
            topic.name,
            topic.serialization_format,
            schema,
            {
                'offered_qos_profiles': dump_profiles(topic.offered_qos_profiles),
                'topic_type_hash': topic.type_description_hash,
            },
        )

    def _finish_file(self):
        assert self._writer is not None and self._stream is not None  # a file is open until close()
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
        try:
            with open(tmp, 'w', encoding='utf-8') as handle:
                handle.write(dump_metadata(self.metadata()))
            os.replace(tmp, path)
        except OSError as exc:
            self._unlink(tmp)
            exc.filename = path  # name the file the user knows, not the temporary one
            raise

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
