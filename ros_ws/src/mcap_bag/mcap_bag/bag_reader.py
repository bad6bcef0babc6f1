"""Reading rosbag2 MCAP bags: a bag directory (``metadata.yaml`` v<=9) or a single ``.mcap``.

ROS-free. Tolerates what real ``ros2 bag record -s mcap`` writes: metadata v8 or v9, QoS as a
YAML string or a list, integer or string policies, files without a summary (linear fallback
scan, like rosbag2's ``AllowFallbackScan``). Files cut short by a killed recorder (no footer) are
refused with a clear :class:`BagError` unless ``recover=True``, which yields every message of the
complete chunks before the cut. Any other damage (bad magic, bad record, CRC or decompression
failure, an I/O error) is a :class:`BagError` naming the file.

Integrity: opening a complete file checks its summary CRC (the footer's CRC over the summary
section and footer, which protects the chunk index), so a damaged index is refused before any
message is read. Every chunk's CRC (over its uncompressed records) is checked before any of its
messages is handed out. :meth:`BagReader.verify` reads every chunk twice (a linear scan that also
checks the data-section CRC, and the indexed path ``play`` uses) and compares the counts with the
summary's statistics.
"""

from __future__ import annotations

import os
import struct
import zlib
from dataclasses import dataclass, field
from typing import Any, Iterable, Iterator

import yaml
from mcap.exceptions import McapError
from mcap.reader import SeekingReader
from mcap.records import Channel, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from .bag_writer import METADATA_FILE, STOP_REASON_KEY
from .errors import BagError
from .qos_yaml import parse_profiles

MAGIC = b'\x89MCAP0\r\n'
_FOOTER_TAIL = 1 + 8 + 20 + len(MAGIC)  # opcode, length, footer body, magic
try:
    from zstandard import ZstdError
except ImportError:  # the mcap library then cannot read zstd chunks either
    ZstdError = McapError  # type: ignore[misc,assignment]
_DECODE_ERRORS = (
    McapError,
    ZstdError,
    struct.error,
    zlib.error,
    EOFError,
    ValueError,
    KeyError,
    IndexError,
    MemoryError,
    UnicodeDecodeError,
    OverflowError,
    OSError,
    TypeError,
    AttributeError,
)
VERIFY_DEFAULT_MAX_BYTES = 64 * 1024 * 1024
"""Bags up to this size are verified chunk by chunk by ``info`` and ``play`` unless told not to."""


@dataclass
class TopicSummary:
    name: str
    type: str
    serialization_format: str = 'cdr'
    offered_qos_profiles: list = field(default_factory=list)
    type_description_hash: str = ''
    schema_encoding: str = ''
    schema_text: str = ''
    message_count: int = 0


@dataclass
class FileSummary:
    path: str
    complete: bool
    indexed: bool
    size: int
    message_count: int = 0
    start_ns: int = 0
    end_ns: int = 0
    truncated_note: str = ''


def _file_has_footer(path: str, size: int) -> bool:
    """Whether the file ends in magic; BagError if it does but the footer record before it is bad."""
    if size < len(MAGIC) * 2 + _FOOTER_TAIL - len(MAGIC):
        return False
    try:
        with open(path, 'rb') as handle:
            handle.seek(size - _FOOTER_TAIL)
            tail = handle.read(_FOOTER_TAIL)
    except OSError as exc:
        raise BagError(f'cannot read {path}: {exc.strerror}') from None
    if tail[-len(MAGIC) :] != MAGIC:
        return False
    opcode, length = struct.unpack_from('<BQ', tail, 0)
    if opcode != 0x02 or length != 20:
        raise BagError(f'{path}: corrupt MCAP footer (bad footer record before the end magic)')
    return True


def _check_summary_crc(path: str, size: int) -> None:
    """Check the footer's summary CRC (summary section + footer fields); BagError on a mismatch.

    The CRC protects the chunk index, statistics and channel records the indexed reader relies
    on; a writer that left it 0 is not checked (MCAP makes it optional).
    """
    footer_start = size - _FOOTER_TAIL
    try:
        with open(path, 'rb') as handle:
            handle.seek(footer_start + 1 + 8)
            summary_start, _offset_start, crc = struct.unpack('<QQI', handle.read(20))
            if crc == 0:
                return
            begin = summary_start or footer_start
            if not len(MAGIC) <= begin <= footer_start:
                raise BagError(f'{path}: corrupt MCAP footer (summary offset {summary_start} outside the file)')
            handle.seek(begin)
            covered = handle.read(footer_start + 1 + 8 + 16 - begin)
    except OSError as exc:
        raise BagError(f'cannot read {path}: {exc.strerror}') from None
    if zlib.crc32(covered) != crc:
        raise BagError(f'{path}: corrupt MCAP summary or footer (summary CRC mismatch)')


def _check_magic(path: str):
    try:
        with open(path, 'rb') as handle:
            head = handle.read(len(MAGIC))
    except OSError as exc:
        raise BagError(f'cannot read {path}: {exc.strerror}') from None
    if head != MAGIC:
        raise BagError(f'{path} is not an MCAP file (bad magic)')


class BagReader:
    """Summary and messages of one bag. ``path`` is a bag directory or a ``.mcap`` file."""

    def __init__(self, path: str, recover: bool = False):
        self.path = os.path.abspath(path)
        self.recover = recover
        self.metadata: dict = {}
        self.ros_distro = ''
        self.topics: dict[str, TopicSummary] = {}
        self.files: list[FileSummary] = []
        self._file_paths = self._resolve(path)
        for file_path in self._file_paths:
            self.files.append(self._summarise_file(file_path))
        self._merge_yaml_topics()

    # ------------------------------------------------------------------ summary

    @property
    def message_count(self) -> int:
        return sum(f.message_count for f in self.files)

    @property
    def start_ns(self) -> int:
        return min((f.start_ns for f in self.files if f.message_count), default=0)

    @property
    def end_ns(self) -> int:
        return max((f.end_ns for f in self.files if f.message_count), default=0)

    @property
    def duration_ns(self) -> int:
        return self.end_ns - self.start_ns

    @property
    def size(self) -> int:
        return sum(f.size for f in self.files)

    # ------------------------------------------------------------------ messages

    def messages(
        self, topics: Iterable[str] | None = None, start_ns: int | None = None
    ) -> Iterator[tuple[str, int, int, bytes]]:
        """``(topic, log_time_ns, publish_time_ns, data)`` in log-time order within each file."""
        wanted = set(topics) if topics is not None else None
        for summary in self.files:
            yield from self._file_messages(summary, wanted, start_ns)

    def _file_messages(self, summary: FileSummary, wanted, start_ns):
        path = summary.path
        try:
            handle = open(path, 'rb')
        except OSError as exc:
            raise BagError(f'cannot read {path}: {exc.strerror}') from None
        with handle:
            if summary.complete and summary.indexed:
                reader = SeekingReader(handle, validate_crcs=True)
                iterator = reader.iter_messages(topics=wanted, starting_at=start_ns, log_time_order=True)
                try:
                    for _schema, channel, message in iterator:
                        yield channel.topic, message.log_time, message.publish_time, message.data
                except _DECODE_ERRORS as exc:
                    raise BagError(f'{path}: corrupt MCAP data ({_describe(exc)})') from None
                return
            for channel, message in self._scan(handle, path, summary.complete):
                if wanted is not None and channel.topic not in wanted:
                    continue
                if start_ns is not None and message.log_time < start_ns:
                    continue
                yield channel.topic, message.log_time, message.publish_time, message.data

    def _scan(self, handle, path: str, complete: bool):
        """Linear scan of a file: (channel, message) pairs; a cut tail ends it in recover mode."""
        channels: dict[int, Channel] = {}
        reader = StreamReader(handle, validate_crcs=True)
        records = reader.records
        while True:
            try:
                record = next(records)
            except StopIteration:
                return
            except _DECODE_ERRORS as exc:
                if not complete and self.recover:
                    return
                raise BagError(f'{path}: corrupt MCAP data ({_describe(exc)})') from None
            if isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Message):
                channel = channels.get(record.channel_id)
                if channel is None:
                    raise BagError(f'{path}: message on undeclared channel {record.channel_id}')
                yield channel, record
            elif isinstance(record, Footer):
                return

    # ------------------------------------------------------------------ integrity

    def verify(self) -> int:
        """Read every chunk of every file, checking CRCs and the summary's counts.

        Returns the number of messages verified; raises :class:`BagError` naming the file and
        what is wrong (CRC mismatch, undecodable record, counts that disagree with the index).
        """
        verified = 0
        for summary in self.files:
            verified += self._verify_file(summary)
        return verified

    def _verify_file(self, summary: FileSummary) -> int:
        path = summary.path
        counts: dict[str, int] = {}
        start = end = None
        try:
            handle = open(path, 'rb')
        except OSError as exc:
            raise BagError(f'cannot read {path}: {exc.strerror}') from None
        with handle:
            for channel, message in self._scan(handle, path, summary.complete):
                counts[channel.topic] = counts.get(channel.topic, 0) + 1
                start = message.log_time if start is None else min(start, message.log_time)
                end = message.log_time if end is None else max(end, message.log_time)
        total = sum(counts.values())
        if total != summary.message_count:
            raise BagError(
                f'{path}: corrupt MCAP data ({total} messages in the chunks, {summary.message_count} in the summary)'
            )
        if total and (start, end) != (summary.start_ns, summary.end_ns):
            raise BagError(
                f'{path}: corrupt MCAP data (message times {start}..{end} disagree '
                f'with the summary {summary.start_ns}..{summary.end_ns})'
            )
        if summary.complete and summary.indexed:
            indexed: dict[str, int] = {}
            for topic, *_rest in self._file_messages(summary, None, None):
                indexed[topic] = indexed.get(topic, 0) + 1
            if indexed != counts:
                raise BagError(
                    f'{path}: corrupt MCAP chunk index (the index reaches '
                    f'{sum(indexed.values())} messages, the file holds {total})'
                )
        return total

    # ------------------------------------------------------------------ opening

    def _resolve(self, path: str) -> list[str]:
        if os.path.isdir(path):
            meta_path = os.path.join(path, METADATA_FILE)
            if not os.path.isfile(meta_path):
                mcaps = sorted(f for f in os.listdir(path) if f.endswith('.mcap'))
                if not mcaps:
                    raise BagError(f'{path} is not a bag: no {METADATA_FILE} and no .mcap files')
                return [os.path.join(path, f) for f in mcaps]
            self.metadata = self._load_metadata(meta_path)
            files = []
            for rel in self.metadata.get('relative_file_paths') or []:
                candidate = os.path.join(path, os.path.basename(rel))
                if not os.path.isfile(candidate):
                    raise BagError(f'{meta_path} lists {rel}, which does not exist')
                files.append(candidate)
            if not files:
                raise BagError(f'{meta_path} lists no bag files')
            return files
        if os.path.isfile(path):
            if os.path.basename(path) == METADATA_FILE:
                return self._resolve(os.path.dirname(os.path.abspath(path)))
            return [path]
        raise BagError(f'{path}: no such bag (not a directory or file)')

    def _load_metadata(self, meta_path: str) -> dict:
        try:
            with open(meta_path, encoding='utf-8') as handle:
                document = yaml.safe_load(handle)
        except (OSError, yaml.YAMLError, UnicodeDecodeError) as exc:
            raise BagError(f'{meta_path} is not valid YAML ({_describe(exc)})') from None
        info = document.get('rosbag2_bagfile_information') if isinstance(document, dict) else None
        if not isinstance(info, dict):
            raise BagError(f'{meta_path} has no rosbag2_bagfile_information map')
        version = info.get('version')
        if not isinstance(version, int) or isinstance(version, bool) or version > 9:
            raise BagError(f'{meta_path}: unsupported bag version {version!r} (1..9 are read)')
        _check_metadata_types(meta_path, info)
        storage = info.get('storage_identifier', 'mcap')
        if storage != 'mcap':
            raise BagError(f'{meta_path}: storage {storage!r} is not supported (only mcap)')
        if (info.get('compression_mode') or '').lower() not in ('', 'none'):
            raise BagError(
                f'{meta_path}: rosbag2 {info.get("compression_mode")} compression '
                'is not supported (MCAP chunk compression is)'
            )
        self.ros_distro = str(info.get('ros_distro') or '')
        return info

    def _summarise_file(self, path: str) -> FileSummary:
        _check_magic(path)
        size = os.path.getsize(path)
        complete = _file_has_footer(path, size)
        if not complete and not self.recover:
            raise BagError(
                f'{path} is truncated (no MCAP footer: {self.truncation_cause}); '
                'use --recover to read the complete chunks it holds'
            )
        summary = None
        if complete:
            _check_summary_crc(path, size)
            try:
                with open(path, 'rb') as handle:
                    reader = SeekingReader(handle)
                    summary = reader.get_summary()
                    if summary is not None and not self.ros_distro:
                        for metadata in reader.iter_metadata():
                            self._note_metadata_record(metadata)
            except _DECODE_ERRORS as exc:
                raise BagError(f'{path}: corrupt MCAP summary ({_describe(exc)})') from None
        indexed = bool(summary and summary.chunk_indexes and summary.statistics)
        result = FileSummary(path, complete, indexed, size)
        if indexed:
            assert summary is not None and summary.statistics is not None  # indexed says so
            self._add_channels(summary.schemas, summary.channels.values())
            stats = summary.statistics
            for channel_id, count in stats.channel_message_counts.items():
                self.topics[summary.channels[channel_id].topic].message_count += count
            result.message_count = stats.message_count
            result.start_ns, result.end_ns = stats.message_start_time, stats.message_end_time
            return result
        # No usable summary: scan the file (rosbag2's fallback scan).
        schemas: dict[int, Schema] = {}
        channels: dict[int, Channel] = {}
        with open(path, 'rb') as handle:
            scan = StreamReader(handle, validate_crcs=True)
            try:
                for record in scan.records:
                    if isinstance(record, Schema):
                        schemas[record.id] = record
                    elif isinstance(record, Metadata):
                        self._note_metadata_record(record)
                    elif isinstance(record, Channel):
                        channels[record.id] = record
                        self._add_channels(schemas, [record])
                    elif isinstance(record, Message):
                        channel = channels.get(record.channel_id)
                        if channel is None:
                            raise BagError(f'{path}: message on undeclared channel {record.channel_id}')
                        self.topics[channel.topic].message_count += 1
                        if result.message_count == 0:
                            result.start_ns = result.end_ns = record.log_time
                        result.start_ns = min(result.start_ns, record.log_time)
                        result.end_ns = max(result.end_ns, record.log_time)
                        result.message_count += 1
            except _DECODE_ERRORS as exc:
                if complete:
                    raise BagError(f'{path}: corrupt MCAP data ({_describe(exc)})') from None
                result.truncated_note = _describe(exc)
        return result

    @property
    def stop_reason(self) -> str:
        """Why the recorder stopped early, as it noted in metadata.yaml ('' if it did not)."""
        custom = self.metadata.get('custom_data') or {}
        return str(custom.get(STOP_REASON_KEY) or '')

    @property
    def truncation_cause(self) -> str:
        reason = self.stop_reason
        if reason:
            return f'the recorder stopped: {reason}'
        return 'the recorder was killed, or its end is damaged'

    def _note_metadata_record(self, record):
        """ROS distro from the ``rosbag2`` metadata record when there is no metadata.yaml."""
        if record.name != 'rosbag2' or self.ros_distro:
            return
        try:
            info: Any = yaml.safe_load(record.metadata.get('serialized_metadata', '')) or {}
            info = info.get('rosbag2_bagfile_information', info)
            self.ros_distro = str(info.get('ros_distro') or record.metadata.get('ROS_DISTRO', ''))
        except (yaml.YAMLError, AttributeError):
            pass  # informational only

    def _add_channels(self, schemas: dict, channels):
        for channel in channels:
            if channel.topic in self.topics:
                continue
            schema = schemas.get(channel.schema_id)
            if schema is None:
                raise BagError(f'{channel.topic}: channel refers to missing schema {channel.schema_id}')
            if channel.message_encoding != 'cdr':
                raise BagError(f'{channel.topic}: message encoding {channel.message_encoding!r} is not cdr')
            try:
                text = schema.data.decode('utf-8')
            except UnicodeDecodeError:
                raise BagError(f'{channel.topic}: schema text is not UTF-8') from None
            self.topics[channel.topic] = TopicSummary(
                name=channel.topic,
                type=schema.name,
                serialization_format=channel.message_encoding,
                offered_qos_profiles=parse_profiles(channel.metadata.get('offered_qos_profiles')),
                type_description_hash=channel.metadata.get('topic_type_hash', ''),
                schema_encoding=schema.encoding,
                schema_text=text,
            )

    def _merge_yaml_topics(self):
        """QoS and hashes from metadata.yaml where the MCAP channel did not carry them."""
        for entry in self.metadata.get('topics_with_message_count') or []:
            meta = (entry or {}).get('topic_metadata') or {}
            topic = self.topics.get(str(meta.get('name')))
            if topic is None:
                continue
            if not topic.offered_qos_profiles:
                topic.offered_qos_profiles = parse_profiles(meta.get('offered_qos_profiles'))
            if not topic.type_description_hash:
                topic.type_description_hash = str(meta.get('type_description_hash') or '')


_STRING_FIELDS = ('storage_identifier', 'compression_format', 'compression_mode', 'ros_distro')
_LIST_FIELDS = ('relative_file_paths', 'topics_with_message_count', 'files')


def _check_metadata_types(meta_path: str, info: dict) -> None:
    """BagError naming the field if a metadata.yaml field has the wrong YAML type."""

    def wrong(name, expected, value):
        return BagError(f'{meta_path}: {name} must be {expected}, got {type(value).__name__} {value!r}'[:300])

    for name in _STRING_FIELDS:
        value = info.get(name)
        if value is not None and not isinstance(value, str):
            raise wrong(name, 'a string', value)
    for name in _LIST_FIELDS:
        value = info.get(name)
        if value is not None and not isinstance(value, list):
            raise wrong(name, 'a list', value)
    for rel in info.get('relative_file_paths') or []:
        if not isinstance(rel, str) or not rel:
            raise wrong('each of relative_file_paths', 'a file name', rel)
    custom = info.get('custom_data')
    if custom is not None and not isinstance(custom, dict):
        raise wrong('custom_data', 'a map', custom)
    for entry in info.get('topics_with_message_count') or []:
        meta = entry.get('topic_metadata') if isinstance(entry, dict) else None
        if not isinstance(meta, dict) or not isinstance(meta.get('name'), str):
            raise wrong('each of topics_with_message_count', 'a map with a topic_metadata map naming the topic', entry)


def _describe(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f'{type(exc).__name__}: {text[0]}' if text else type(exc).__name__
