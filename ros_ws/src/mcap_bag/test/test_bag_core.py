"""ROS-free tests of the bag core: writer, reader, schema text, QoS YAML, demo content.

Bags written by :class:`mcap_bag.bag_writer.BagWriter` from CDR bytes produced by rosbags' own
serializer must be read back by the independent ``rosbags`` library (AnyReader on the directory
and on the .mcap file), message for message.
"""

import os
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.base import Nodetype

from mcap_bag import demo_content, msg_definitions, qos_yaml
from mcap_bag.bag_reader import BagReader
from mcap_bag.bag_writer import BagWriter, default_bag_name
from mcap_bag.errors import BagError

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
QOS = [qos_yaml.make_profile(reliability='reliable', durability='volatile', deadline_ns=qos_yaml.INFINITE_NS)]


def build(typename, fields):
    """A rosbags message object of ``typename`` from a nested dict of field values."""
    kwargs = {}
    for name, (kind, sub) in TYPESTORE.fielddefs[typename][1]:
        value = fields[name]
        if kind == Nodetype.NAME:
            kwargs[name] = build(sub, value)
        elif kind in (Nodetype.ARRAY, Nodetype.SEQUENCE):
            element = sub[0]
            if element[0] == Nodetype.NAME:
                kwargs[name] = [build(element[1], v) for v in value]
            elif element[1][0] == 'string':
                kwargs[name] = list(value)
            else:
                kwargs[name] = np.array(value, dtype=element[1][0])
        else:
            kwargs[name] = value
    return TYPESTORE.types[typename](**kwargs)


def cdr(typename, k):
    return bytes(TYPESTORE.serialize_cdr(build(typename, demo_content.content(typename, k)), typename))


def write_demo_bag(bag_dir, count=20, **kwargs):
    writer = BagWriter(str(bag_dir), ros_distro='jazzy', **kwargs)
    ids = {
        topic: writer.add_topic('/' + topic, typename, QOS, msg_definitions.type_hash(typename))
        for topic, typename in demo_content.TOPICS
    }
    t0 = 1_700_000_000_000_000_000
    for k in range(count):
        for i, (topic, typename) in enumerate(demo_content.TOPICS):
            log = t0 + k * 50_000_000 + i * 1000
            writer.write(ids[topic], cdr(typename, k), log, log - 500)
    writer.close()
    return t0


def check_with_rosbags(path, count):
    seen = {}
    with AnyReader([Path(path)]) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        assert types == {'/' + t: ty for t, ty in demo_content.TOPICS}
        for connection, _timestamp, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            k = demo_content.counter_of(connection.msgtype, msg)
            assert demo_content.mismatches(msg, demo_content.content(connection.msgtype, k)) == []
            seen.setdefault(connection.topic, []).append(k)
    assert seen == {'/' + t: list(range(count)) for t, _ in demo_content.TOPICS}


def test_rosbags_reads_directory_and_file(tmp_path):
    bag = tmp_path / 'demo'
    write_demo_bag(bag, count=20)
    assert sorted(os.listdir(bag)) == ['demo_0.mcap', 'metadata.yaml']
    check_with_rosbags(bag, 20)
    check_with_rosbags(bag / 'demo_0.mcap', 20)


def test_metadata_yaml_is_rosbag2_v9(tmp_path):
    bag = tmp_path / 'demo'
    t0 = write_demo_bag(bag, count=5)
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    assert info['message_count'] == 5 * len(demo_content.TOPICS)
    assert info['starting_time']['nanoseconds_since_epoch'] == t0
    assert info['duration']['nanoseconds'] == 4 * 50_000_000 + (len(demo_content.TOPICS) - 1) * 1000
    assert info['relative_file_paths'] == ['demo_0.mcap']
    assert info['files'][0]['message_count'] == 35
    assert info['compression_format'] == '' and info['compression_mode'] == ''
    assert info['ros_distro'] == 'jazzy' and 'custom_data' in info
    entry = info['topics_with_message_count'][1]
    assert entry['message_count'] == 5
    meta = entry['topic_metadata']
    assert meta['name'] == '/range' and meta['type'] == 'sensor_msgs/msg/Range'
    assert meta['serialization_format'] == 'cdr'
    assert meta['type_description_hash'].startswith('RIHS01_') and len(meta['type_description_hash']) == 71
    assert meta['offered_qos_profiles'][0]['reliability'] == 'reliable'
    assert meta['offered_qos_profiles'][0]['deadline'] == {'sec': 9223372036, 'nsec': 854775807}


def test_mcap_records_follow_rosbag2(tmp_path):
    bag = tmp_path / 'demo'
    write_demo_bag(bag, count=3)
    with open(bag / 'demo_0.mcap', 'rb') as handle:
        reader = make_reader(handle)
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
        assert summary.chunk_indexes and all(c.compression == 'zstd' for c in summary.chunk_indexes)
        assert all(c.message_index_offsets for c in summary.chunk_indexes)
        assert summary.statistics.message_count == 21
        schemas = {s.name: s for s in summary.schemas.values()}
        assert len(schemas) == len(demo_content.TOPICS)
        range_schema = schemas['sensor_msgs/msg/Range']
        assert range_schema.encoding == 'ros2msg'
        assert b'float32 variance' in range_schema.data
        assert b'\n' + b'=' * 80 + b'\nMSG: std_msgs/Header\n' in range_schema.data
        for channel in summary.channels.values():
            assert channel.message_encoding == 'cdr'
            assert yaml.safe_load(channel.metadata['offered_qos_profiles'])[0]['history'] == 'unknown'
            assert channel.metadata['topic_type_hash'].startswith('RIHS01_')
        names = {m.name for m in reader.iter_metadata()}
        assert names == {'rosbag2'}
        for _schema, _channel, message in reader.iter_messages():
            assert message.data[:4] == b'\x00\x01\x00\x00'


def test_schema_text_order_matches_rosbag2():
    text = msg_definitions.full_text('nav_msgs/msg/Odometry')
    headers = [line for line in text.splitlines() if line.startswith('MSG: ')]
    assert headers == [
        'MSG: geometry_msgs/PoseWithCovariance',
        'MSG: geometry_msgs/Pose',
        'MSG: geometry_msgs/Point',
        'MSG: geometry_msgs/Quaternion',
        'MSG: geometry_msgs/TwistWithCovariance',
        'MSG: geometry_msgs/Twist',
        'MSG: geometry_msgs/Vector3',
        'MSG: std_msgs/Header',
        'MSG: builtin_interfaces/Time',
    ]
    with open(msg_definitions.msg_path('nav_msgs/msg/Odometry')) as handle:
        assert text.startswith(handle.read())
    with pytest.raises(BagError, match='unknown message'):
        msg_definitions.full_text('nosuch_msgs/msg/Thing')
    with pytest.raises(BagError, match='unknown message type'):
        msg_definitions.full_text('std_msgs/msg/NoSuchType')


def test_own_reader_summary_and_order(tmp_path):
    bag = tmp_path / 'demo'
    t0 = write_demo_bag(bag, count=10)
    reader = BagReader(str(bag))
    assert reader.message_count == 70 and reader.start_ns == t0
    assert reader.topics['/imu'].type == 'sensor_msgs/msg/Imu'
    assert reader.topics['/imu'].message_count == 10
    assert reader.topics['/imu'].offered_qos_profiles == QOS
    times = [m[1] for m in reader.messages()]
    assert times == sorted(times) and len(times) == 70
    only = list(reader.messages(topics=['/chatter'], start_ns=t0 + 5 * 50_000_000))
    assert [m[3] for m in only] == [cdr('std_msgs/msg/String', k) for k in range(5, 10)]


def test_split_by_duration_and_size(tmp_path):
    bag = tmp_path / 'split'
    write_demo_bag(bag, count=20, max_bag_duration_ns=200_000_000)
    files = sorted(f for f in os.listdir(bag) if f.endswith('.mcap'))
    assert files == [f'split_{i}.mcap' for i in range(5)]
    check_with_rosbags(bag, 20)
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert [f['message_count'] for f in info['files']] == [28] * 5
    bag2 = tmp_path / 'bysize'
    write_demo_bag(bag2, count=60, max_bag_size=20_000, chunk_size=2048)
    sizes = [os.path.getsize(bag2 / f'bysize_{i}.mcap') for i in range(len(os.listdir(bag2)) - 1)]
    assert 2 <= len(sizes) <= 15
    assert all(size >= 20_000 for size in sizes[:-1])
    check_with_rosbags(bag2, 60)


def test_never_overwrites(tmp_path):
    bag = tmp_path / 'demo'
    write_demo_bag(bag, count=2)
    before = (bag / 'demo_0.mcap').read_bytes()
    with pytest.raises(BagError, match='already exists'):
        BagWriter(str(bag))
    assert (bag / 'demo_0.mcap').read_bytes() == before


def test_truncated_file_needs_recover_and_keeps_flushed_chunks(tmp_path):
    bag = tmp_path / 'cut'
    writer = BagWriter(str(bag))
    chatter = writer.add_topic('/chatter', 'std_msgs/msg/String', QOS)
    sizes = []
    for k in range(30):
        writer.write(chatter, cdr('std_msgs/msg/String', k), 1000 + k)
        if k in (9, 19):
            writer.flush()  # what the recorder's timer does
            sizes.append(os.path.getsize(bag / 'cut_0.mcap'))
    # The process dies here: no close(). Chunks of k < 20 are on disk; the rest is lost.
    path = bag / 'cut_0.mcap'
    with pytest.raises(BagError, match='truncated'):
        BagReader(str(bag))
    reader = BagReader(str(bag), recover=True)
    assert reader.message_count == 20
    assert [m[3] for m in reader.messages()] == [cdr('std_msgs/msg/String', k) for k in range(20)]
    # a cut in the middle of the last chunk loses that chunk only
    data = path.read_bytes()
    assert len(data) == sizes[1]
    path.write_bytes(data[: sizes[0] + 20])
    assert BagReader(str(path), recover=True).message_count == 10
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['message_count'] == 20  # refreshed at the last flush


def test_corrupt_and_foreign_inputs(tmp_path):
    (tmp_path / 'empty_dir').mkdir()
    with pytest.raises(BagError, match='not a bag'):
        BagReader(str(tmp_path / 'empty_dir'))
    with pytest.raises(BagError, match='no such bag'):
        BagReader(str(tmp_path / 'missing'))
    text = tmp_path / 'notes.mcap'
    text.write_text('hello world, not an mcap file at all')
    with pytest.raises(BagError, match='bad magic'):
        BagReader(str(text))
    bag = tmp_path / 'demo'
    write_demo_bag(bag, count=10)
    path = bag / 'demo_0.mcap'
    data = bytearray(path.read_bytes())
    with open(path, 'rb') as handle:
        chunk = make_reader(handle).get_summary().chunk_indexes[0]
    middle = chunk.chunk_start_offset + chunk.chunk_length // 2
    data[middle : middle + 64] = bytes(64)
    path.write_bytes(bytes(data))
    with pytest.raises(BagError, match='corrupt'):
        list(BagReader(str(bag)).messages())
    (bag / 'metadata.yaml').write_text('rosbag2_bagfile_information: {version: 12}\n')
    with pytest.raises(BagError, match='version'):
        BagReader(str(bag))


def test_reads_v8_metadata_with_qos_string_and_unindexed_file(tmp_path):
    """What older ros2 bag / rosbags writers produce: v8, QoS as a YAML string of integers."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    bag = tmp_path / 'v8'
    typename = 'sensor_msgs/msg/Range'
    with Writer(bag, version=8, storage_plugin=StoragePlugin.MCAP) as writer:
        connection = writer.add_connection('/range', typename, typestore=TYPESTORE, offered_qos_profiles=[])
        for k in range(4):
            writer.write(connection, 10 + k, cdr(typename, k))
    meta_path = bag / 'metadata.yaml'
    meta = yaml.safe_load(meta_path.read_text())
    qos_v8 = (
        '- history: 3\n  depth: 0\n  reliability: 1\n  durability: 2\n'
        '  deadline:\n    sec: 2147483647\n    nsec: 4294967295\n  liveliness: 1\n'
    )
    meta['rosbag2_bagfile_information']['topics_with_message_count'][0]['topic_metadata']['offered_qos_profiles'] = (
        qos_v8
    )
    meta_path.write_text(yaml.safe_dump(meta))
    reader = BagReader(str(bag))
    assert reader.message_count == 4
    profile = reader.topics['/range'].offered_qos_profiles[0]
    assert (profile['history'], profile['reliability'], profile['durability']) == ('unknown', 'reliable', 'volatile')
    assert [m[3] for m in reader.messages()] == [cdr(typename, k) for k in range(4)]


def test_qos_yaml_round_trip_and_adaptation():
    profiles = [
        qos_yaml.make_profile(reliability='best_effort', durability='transient_local'),
        qos_yaml.make_profile(reliability='reliable', durability='transient_local'),
    ]
    text = qos_yaml.dump_profiles(profiles)
    assert qos_yaml.parse_profiles(text) == profiles
    assert qos_yaml.adapt_to_offers(profiles) == ('best_effort', 'transient_local')
    assert qos_yaml.adapt_to_offers(profiles[1:]) == ('reliable', 'transient_local')
    assert qos_yaml.parse_profiles([{'reliability': 2, 'durability': 1}])[0]['reliability'] == 'best_effort'
    with pytest.raises(BagError):
        qos_yaml.parse_profiles('- reliability: sometimes\n')
    assert qos_yaml.duration_from_ns(2**63 - 1) == {'sec': 9223372036, 'nsec': 854775807}


def test_default_bag_name():
    name = default_bag_name(0)
    assert name.startswith('rosbag2_19') and len(name) == len('rosbag2_YYYY_MM_DD-HH_MM_SS')


def test_topic_selection_and_remaps():
    from mcap_bag.topic_filter import TopicSelection, parse_remaps

    everything = TopicSelection()
    assert everything.matches('/odom') and not everything.matches('/_hidden/x')
    listed = TopicSelection(topics=['odom', '/imu'])
    assert listed.matches('/odom') and listed.matches('/imu') and not listed.matches('/range')
    regex = TopicSelection(regex='^/x80sv/', exclude='scan$')
    assert regex.matches('/x80sv/odom') and not regex.matches('/x80sv/scan')
    assert not regex.matches('/ardrone/navdata')
    assert TopicSelection(topics=['/odom'], regex='imu').matches('/imu/data')
    assert parse_remaps(['chatter:=/talk']) == {'/chatter': '/talk'}
    with pytest.raises(BagError):
        parse_remaps(['chatter=talk'])
    with pytest.raises(BagError):
        TopicSelection(regex='(')


def test_unchunked_file_without_summary_is_scanned(tmp_path):
    """A file with neither chunks nor a summary section (rosbag2 reads it by fallback scan)."""
    from mcap.writer import IndexType, Writer

    path = tmp_path / 'plain.mcap'
    typename = 'geometry_msgs/msg/Twist'
    with open(path, 'wb') as handle:
        writer = Writer(
            handle,
            use_chunking=False,
            use_statistics=False,
            repeat_channels=False,
            repeat_schemas=False,
            use_summary_offsets=False,
            index_types=IndexType.NONE,
        )
        writer.start(profile='ros2', library='test')
        schema = writer.register_schema(typename, 'ros2msg', msg_definitions.full_text(typename).encode())
        channel = writer.register_channel(
            '/cmd_vel', 'cdr', schema, {'offered_qos_profiles': qos_yaml.dump_profiles(QOS)}
        )
        for k in range(5):
            writer.add_message(channel, 100 + k, cdr(typename, k), 100 + k)
        writer.finish()
    with open(path, 'rb') as handle:
        assert make_reader(handle).get_summary() is None
    reader = BagReader(str(path))
    assert not reader.files[0].indexed and reader.message_count == 5
    assert (reader.start_ns, reader.end_ns) == (100, 104)
    assert reader.topics['/cmd_vel'].offered_qos_profiles == QOS
    assert [m[3] for m in reader.messages()] == [cdr(typename, k) for k in range(5)]
    check = AnyReader([path])
    with check:
        assert sum(1 for _ in check.messages()) == 5
