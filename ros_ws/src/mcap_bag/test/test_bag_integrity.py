"""ROS-free integrity tests: damaged bags, storage failures and metadata.yaml with wrong types.

The reader paths exercised here are the ones the tools use: ``BagReader(...).verify()`` is what
``info`` (and ``play`` on bags under the verify limit) runs, ``BagReader(...).messages()`` is what
the player iterates while publishing. A single-bit flip anywhere in a small bag must give either
exactly the original messages or a :class:`BagError` (the tools print it as one line, exit 1),
never an OSError, a partial read that looks complete, or a damaged bag called intact.
"""

import errno
import io
import os
import random
import struct

import pytest
import yaml

from mcap_bag import bag_writer
from mcap_bag.bag_reader import BagReader
from mcap_bag.bag_writer import BagWriter
from mcap_bag.errors import BagError, StorageError
from mcap_bag.qos_yaml import make_profile

STRING_CDR = b'\x00\x01\x00\x00\x02\x00\x00\x00%c\x00'
FLIPS = 320


def chatter_bag(bag_dir, count=3000, chunk_size=2000, compression='zstd'):
    """A bag of ``count`` std_msgs/String messages in chunks of about ``chunk_size`` bytes."""
    writer = BagWriter(str(bag_dir), chunk_size=chunk_size, compression=compression)
    index = writer.add_topic('/chatter', 'std_msgs/msg/String', [make_profile()])
    other = writer.add_topic('/other', 'std_msgs/msg/String', [make_profile()])
    for k in range(count):
        writer.write(index if k % 3 else other, STRING_CDR % (97 + k % 26), 1_000_000_000 + k * 1000)
    writer.close()
    return [os.path.join(str(bag_dir), f.path) for f in writer.files]


def all_messages(path, verify):
    reader = BagReader(str(path))
    if verify:
        reader.verify()
    return list(reader.messages(start_ns=reader.start_ns))


def footer_fields(data: bytes):
    """(summary_start, summary_offset_start, footer_start) of an MCAP file's bytes."""
    footer_start = len(data) - 8 - 29
    summary_start, offset_start, _crc = struct.unpack_from('<QQI', data, footer_start + 9)
    return summary_start, offset_start, footer_start


def chunk_index_offset_field(data: bytes) -> int:
    """File offset of the first Chunk Index record's chunk_start_offset field."""
    summary_start, _offset_start, footer_start = footer_fields(data)
    position = summary_start
    while position < footer_start:
        opcode, length = struct.unpack_from('<BQ', data, position)
        if opcode == 0x08:  # Chunk Index: message_start_time, message_end_time, chunk_start_offset
            return position + 9 + 16
        position += 9 + length
    raise AssertionError('no chunk index in the summary')


def test_damaged_chunk_index_is_an_error_not_an_oserror_or_a_partial_play(tmp_path):
    """Issue 16 item 7: a chunk offset in the index pointing outside the file raised
    OSError [Errno 22] from the player's read path, after part of the bag was published."""
    path = chatter_bag(tmp_path / 'bag')[0]
    data = bytearray(open(path, 'rb').read())
    field = chunk_index_offset_field(bytes(data))
    struct.pack_into('<Q', data, field, 2**62)  # beyond any file: lseek fails with EINVAL
    open(path, 'wb').write(bytes(data))
    for verify in (False, True):
        with pytest.raises(BagError, match='summary CRC'):
            all_messages(path, verify)


def test_damaged_chunk_data_fails_verify_before_anything_is_used(tmp_path):
    """Issue 16 item 7: damaged chunk data passed ``info`` (it never read a chunk)."""
    path = chatter_bag(tmp_path / 'bag', compression='none')[0]
    data = bytearray(open(path, 'rb').read())
    # A message payload in the middle of the data section (uncompressed: the text is visible).
    summary_start, _o, _f = footer_fields(bytes(data))
    spot = bytes(data).index(STRING_CDR % ord('q'), summary_start // 2)
    data[spot + 8] ^= 0x01
    open(path, 'wb').write(bytes(data))
    reader = BagReader(path)  # the summary is intact: opening does not read chunks
    with pytest.raises(BagError, match='corrupt MCAP data'):
        reader.verify()
    with pytest.raises(BagError, match='corrupt MCAP data'):
        list(reader.messages())


def flip_positions(data: bytes, rng: random.Random, count: int):
    """Seeded positions spread over header, chunks (data section), summary and footer."""
    summary_start, _offset_start, footer_start = footer_fields(data)
    regions = {
        'header': (0, 64),
        'data': (64, summary_start),
        'summary': (summary_start, footer_start),
        'footer': (footer_start, len(data)),
    }
    share = {'header': count // 8, 'summary': count // 4, 'footer': count // 8}
    share['data'] = count - sum(share.values())
    positions = []
    for name, (low, high) in regions.items():
        span = range(low, high)
        positions += [(name, p) for p in rng.sample(span, min(share[name], len(span)))]
    return positions


@pytest.mark.parametrize('compression', ['zstd', 'none'])
def test_every_single_bit_flip_is_the_original_or_an_error(tmp_path, compression):
    """Issue 16 defence: a corrupt-bag test over header, chunks, index and footer."""
    original_path = chatter_bag(tmp_path / 'bag', count=600, chunk_size=1500, compression=compression)[0]
    original = open(original_path, 'rb').read()
    expected = all_messages(original_path, verify=True)
    assert len(expected) == 600
    rng = random.Random(16_07 if compression == 'zstd' else 16_08)
    flipped = tmp_path / 'flipped.mcap'
    outcomes = {}
    positions = flip_positions(original, rng, FLIPS)
    assert len(positions) >= FLIPS - 5  # the footer region is 37 bytes
    for region, position in positions:
        data = bytearray(original)
        data[position] ^= 1 << rng.randrange(8)
        flipped.write_bytes(bytes(data))
        # info --verify: a damaged bag is never called intact (every byte is under a CRC).
        with pytest.raises(BagError):
            all_messages(flipped, verify=True)
        # play on a big bag (no up-front verify): exactly the original, or an error.
        try:
            played = all_messages(flipped, verify=False)
        except BagError:
            outcome = 'error'
        else:
            assert played == expected, (region, position)
            outcome = 'original'
        outcomes.setdefault(region, {}).setdefault(outcome, 0)
        outcomes[region][outcome] += 1
    print(f'{compression}: single-bit flips by region: {outcomes}')
    assert sum(sum(v.values()) for v in outcomes.values()) == len(positions)
    assert set(outcomes) == {'header', 'data', 'summary', 'footer'}


def test_metadata_yaml_with_wrongly_typed_fields_is_one_clear_error(tmp_path):
    """Issue 16 item 8: ``relative_file_paths: 5`` and ``compression_mode: 5`` raised TypeError."""
    chatter_bag(tmp_path / 'bag', count=10)
    meta_path = tmp_path / 'bag' / 'metadata.yaml'
    good = yaml.safe_load(meta_path.read_text())
    for field, value, needle in [
        ('relative_file_paths', 5, 'relative_file_paths must be a list'),
        ('relative_file_paths', [5], 'a file name'),
        ('compression_mode', 5, 'compression_mode must be a string'),
        ('topics_with_message_count', ['x'], 'topic_metadata'),
        ('custom_data', [1], 'custom_data must be a map'),
    ]:
        broken = yaml.safe_load(yaml.safe_dump(good))
        broken['rosbag2_bagfile_information'][field] = value
        meta_path.write_text(yaml.safe_dump(broken))
        with pytest.raises(BagError, match=needle):
            BagReader(str(tmp_path / 'bag'))


# ---------------------------------------------------------------- storage failures (fault injected)


class FullDisk(io.FileIO):
    """A file that takes ``budget`` bytes and then fails like a full disk (ENOSPC)."""

    budget = 0

    def write(self, data):
        if FullDisk.budget < len(data):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        FullDisk.budget -= len(data)
        return super().write(data)


@pytest.fixture
def full_disk(monkeypatch):
    """Make bag_writer's ``open`` give files that fail with ENOSPC once a budget is spent."""
    real_open = open

    def faulty_open(path, mode='r', *args, **kwargs):
        if 'w' not in mode:
            return real_open(path, mode, *args, **kwargs)
        raw = FullDisk(path, 'w')
        if 'b' in mode:
            return io.BufferedWriter(raw)
        return io.TextIOWrapper(io.BufferedWriter(raw), encoding=kwargs.get('encoding'))

    monkeypatch.setattr(bag_writer, 'open', faulty_open, raising=False)
    return FullDisk


def test_full_disk_at_start_leaves_nothing_behind(tmp_path, full_disk):
    full_disk.budget = 10
    with pytest.raises(StorageError, match='No space left on device .disk full.; nothing was recorded, removed'):
        BagWriter(str(tmp_path / 'bag'))
    assert not (tmp_path / 'bag').exists()  # a rerun with the same -o is not blocked
    full_disk.budget = 10**9
    BagWriter(str(tmp_path / 'bag')).close()


def test_full_disk_mid_recording_keeps_the_flushed_chunks_and_names_the_reason(tmp_path, full_disk):
    full_disk.budget = 60_000
    writer = BagWriter(str(tmp_path / 'bag'), chunk_size=4000)
    index = writer.add_topic('/chatter', 'std_msgs/msg/String', [make_profile()])
    flushed = 0
    with pytest.raises(StorageError) as failure:
        for k in range(100_000):
            writer.write(index, STRING_CDR % 97, 1_000_000_000 + k * 1000)
            if k % 500 == 499:
                writer.flush()  # the recorder's flush timer
                flushed = k + 1
    assert 'No space left on device (disk full); recording stopped' in str(failure.value)
    assert f'{flushed} messages kept' in str(failure.value)
    assert writer.failed
    with pytest.raises(StorageError):  # stopped for good: no silent later writes
        writer.write(index, STRING_CDR % 97, 2_000_000_000)
    writer.close()  # the recorder's shutdown: a no-op, no second error
    # info: the right reason, not "was the recorder killed?"
    with pytest.raises(BagError) as refused:
        BagReader(str(tmp_path / 'bag'))
    assert 'the recorder stopped: cannot write bag_0.mcap: No space left on device' in str(refused.value)
    assert 'killed' not in str(refused.value)
    recovered = BagReader(str(tmp_path / 'bag'), recover=True)
    assert recovered.verify() == flushed and recovered.message_count == flushed
    meta = yaml.safe_load((tmp_path / 'bag' / 'metadata.yaml').read_text())
    assert meta['rosbag2_bagfile_information']['message_count'] == flushed


def test_full_disk_in_a_new_split_file_keeps_the_complete_files(tmp_path, full_disk):
    full_disk.budget = 10**9
    writer = BagWriter(str(tmp_path / 'bag'), max_bag_duration_ns=1000 * 1000)
    index = writer.add_topic('/chatter', 'std_msgs/msg/String', [make_profile()])
    with pytest.raises(StorageError, match='2000 messages kept'):
        for k in range(3000):
            if k == 2001:
                full_disk.budget = 0  # the disk fills once the third file is open
            writer.write(index, STRING_CDR % 97, 1_000_000_000 + k * 1000)
        writer.close()  # finishing the third file fails
    # The third file kept nothing, so it is gone and the bag is complete (two full files).
    reader = BagReader(str(tmp_path / 'bag'))
    assert [os.path.basename(f.path) for f in reader.files] == ['bag_0.mcap', 'bag_1.mcap']
    assert reader.verify() == 2000
    assert 'No space left on device' in reader.stop_reason
