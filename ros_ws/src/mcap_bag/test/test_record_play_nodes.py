"""Node tests (launch harness): record the demo graph, check with rosbags, replay, re-record,
SIGKILL the recorder, and play options (remap, rate, start offset, /clock, loop)."""

import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
import yaml
from rosbags.highlevel import AnyReader

from mcap_bag import demo_content
from mcap_bag.bag_reader import BagReader

pytestmark = [pytest.mark.ros, pytest.mark.slow]
DEMO_TOPICS = {'/' + t: ty for t, ty in demo_content.TOPICS}
NOT_GRAPH = '^/(rosout|parameter_events)$'


def wait_for_bag_count(bag, count, timeout=30.0):
    """Wait until the recorder's periodically refreshed metadata.yaml counts ``count`` messages."""
    deadline = time.monotonic() + timeout
    seen = None
    while time.monotonic() < deadline:
        try:
            info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
            seen = info['message_count']
        except (OSError, TypeError, KeyError, yaml.YAMLError):
            pass
        if seen == count:
            return
        time.sleep(0.1)
    raise AssertionError(f'{bag}: {seen} of {count} messages recorded within {timeout} s')


def stop(process):
    process.send_signal(signal.SIGINT)
    assert process.wait_for_exit(15) == 0


def record_demo(launcher, bag, count):
    recorder = launcher.run('mcap_bag', 'record', '-o', str(bag), '--exclude', NOT_GRAPH, label='record')
    recorder.wait_for_output('ready', timeout=20)
    demo = launcher.run(
        'mcap_bag', 'demo_publisher', label='demo', params={'count': count, 'rate': 50.0, 'wait_for_subscribers': 1}
    )
    demo.wait_for_output('ready', timeout=20)
    wait_for_bag_count(bag, count * len(DEMO_TOPICS))
    stop(recorder)
    return demo


def rosbags_messages(path):
    """{topic: [(k, decoded message)]} read by the independent rosbags library."""
    result = {}
    with AnyReader([Path(path)]) as reader:
        assert {c.topic: c.msgtype for c in reader.connections} == DEMO_TOPICS
        for connection, _t, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            k = demo_content.counter_of(connection.msgtype, msg)
            result.setdefault(connection.topic, []).append((k, msg))
    return result


def payloads(bag):
    """{topic: [bytes]} in recorded order."""
    result = {}
    for topic, _log, _pub, data in BagReader(str(bag)).messages():
        result.setdefault(topic, []).append(data)
    return result


def test_recorded_demo_graph_decodes_with_rosbags(launcher, tmp_path):
    bag = tmp_path / 'graph'
    count = 15
    demo = record_demo(launcher, bag, count)
    assert demo.wait_for_exit(20) == 0
    assert sorted(os.listdir(bag)) == ['graph_0.mcap', 'metadata.yaml']
    for path in (bag, bag / 'graph_0.mcap'):
        messages = rosbags_messages(path)
        for topic, typename in DEMO_TOPICS.items():
            assert [k for k, _ in messages[topic]] == list(range(count)), topic
            for k, msg in messages[topic]:
                assert demo_content.mismatches(msg, demo_content.content(typename, k)) == []
    reader = BagReader(str(bag))
    for _topic, log_ns, publish_ns, _data in reader.messages():
        assert 0 <= log_ns - publish_ns < 1e9  # log time = receive time, after the send time
    assert abs(reader.end_ns * 1e-9 - time.time()) < 60
    odom = reader.topics['/odom']
    assert odom.offered_qos_profiles[0]['reliability'] == 'reliable'
    assert odom.type_description_hash.startswith('RIHS01_')
    assert 'float32 variance' in reader.topics['/range'].schema_text


def test_record_play_record_is_identical(launcher, tmp_path, play_bag):
    first, second = tmp_path / 'first', tmp_path / 'second'
    demo = record_demo(launcher, first, 10)
    assert demo.wait_for_exit(20) == 0  # its publishers must be gone before the replay
    recorder = launcher.run('mcap_bag', 'record', '-o', str(second), '--exclude', NOT_GRAPH, label='record2')
    recorder.wait_for_output('ready', timeout=20)
    player = play_bag(first, '--rate 4 --wait-for-subscribers 10')
    wait_for_bag_count(second, 10 * len(DEMO_TOPICS))
    stop(recorder)
    assert player.wait_for_exit(20) == 0
    original, replayed = payloads(first), payloads(second)
    assert set(original) == set(DEMO_TOPICS)
    assert {t: len(v) for t, v in replayed.items()} == {t: 10 for t in DEMO_TOPICS}
    assert replayed == original
    assert BagReader(str(second)).topics['/imu'].type == 'sensor_msgs/msg/Imu'


def test_sigkilled_recorder_keeps_everything_older_than_the_loss_window(launcher, probe, tmp_path):
    from std_msgs.msg import String

    bag = tmp_path / 'killed'
    recorder = launcher.run(
        'mcap_bag', 'record', '-o', str(bag), '--exclude', NOT_GRAPH, '--flush-interval', '0.5', label='record'
    )
    recorder.allowed_exit_codes = {-signal.SIGKILL}
    recorder.wait_for_output('ready', timeout=20)
    seen = probe.subscribe(String, 'chatter')
    demo = launcher.run(
        'mcap_bag', 'demo_publisher', label='demo', params={'count': 0, 'rate': 50.0, 'wait_for_subscribers': 1}
    )
    seen.wait(100, timeout=30)
    recorder.send_signal(signal.SIGKILL)
    killed_at = time.monotonic()
    assert recorder.wait_for_exit(10) == -signal.SIGKILL
    demo.wait_for_output('ready', timeout=1)
    old_enough = [int(m.data.split()[-1]) for m, t in zip(seen.snapshot(), list(seen.times)) if t < killed_at - 1.0]
    assert len(old_enough) >= 40
    reader = BagReader(str(bag), recover=True)
    recorded = {}
    for topic, _log, _pub, data in reader.messages():
        recorded.setdefault(topic, []).append(data)
    from rclpy.serialization import deserialize_message

    chatter = [int(deserialize_message(d, String).data.split()[-1]) for d in recorded['/chatter']]
    assert chatter == list(range(len(chatter)))  # no gaps, nothing out of order
    assert set(old_enough) <= set(chatter)
    assert len(recorded['/odom']) >= len(old_enough)
    assert (bag / 'metadata.yaml').is_file()  # written at start, refreshed on every flush
    from ros_harness import executable

    info = subprocess.run(
        [executable('mcap_bag', 'info'), str(bag), '--recover'],
        env=launcher.env,
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert info.returncode == 0, info.stderr
    assert 'truncated: recovered complete chunks' in info.stdout
    assert f'Topic: /chatter | Type: std_msgs/msg/String | Count: {len(chatter)} |' in info.stdout


def write_string_bag(path, stamps_s, topic='/chatter', profile=None):
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    from mcap_bag.bag_writer import BagWriter
    from mcap_bag.qos_yaml import make_profile

    writer = BagWriter(str(path))
    index = writer.add_topic(topic, 'std_msgs/msg/String', [profile or make_profile()])
    t0 = 1_700_000_000_000_000_000
    for k, stamp in enumerate(stamps_s):
        writer.write(index, serialize_message(String(data=f'hello {k}')), t0 + int(stamp * 1e9))
    writer.close()
    return t0


def test_play_remap_rate_offset_clock(probe, tmp_path, play_bag):
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import String

    bag = tmp_path / 'strings'
    t0 = write_string_bag(bag, [0.0, 0.2, 0.4, 0.6, 0.8, 1.0])
    talk = probe.subscribe(String, 'talk')
    clock = probe.subscribe(Clock, '/clock')
    player = play_bag(bag, '--remap /chatter:=/talk --rate 2 --start-offset 0.3 --clock --wait-for-subscribers 10')
    assert player.wait_for_exit(30) == 0
    messages = talk.wait(4, timeout=5)
    assert [m.data for m in messages] == [f'hello {k}' for k in (2, 3, 4, 5)]
    span = talk.times[-1] - talk.times[0]
    assert 0.25 <= span <= 2.0  # 0.6 s of bag at rate 2: nominally 0.3 s
    stamps = [c.clock.sec * 1e9 + c.clock.nanosec for c in clock.wait(3, timeout=5)]
    assert stamps == sorted(stamps)
    assert t0 + 0.25e9 <= stamps[0] and stamps[-1] <= t0 + 1.1e9


def test_play_loop_repeats_until_stopped(probe, tmp_path, play_bag):
    from std_msgs.msg import String

    bag = tmp_path / 'loop'
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    from mcap_bag.qos_yaml import make_profile

    write_string_bag(bag, [0.0, 0.05, 0.1], profile=make_profile(durability='transient_local'))
    chatter = probe.subscribe(String, 'chatter')
    player = play_bag(bag / 'loop_0.mcap', '--loop --rate 2 --wait-for-subscribers 10')
    messages = chatter.wait(9, timeout=20)
    assert [m.data for m in messages[:9]] == ['hello 0', 'hello 1', 'hello 2'] * 3
    offered = probe.node.get_publishers_info_by_topic('/chatter')[0].qos_profile
    assert offered.durability == DurabilityPolicy.TRANSIENT_LOCAL  # the recorded QoS
    assert offered.reliability == ReliabilityPolicy.RELIABLE
    assert player.returncode is None  # still looping; teardown's SIGINT must give exit 0


def test_recorder_adapts_qos_filters_topics_and_finalises_on_sigterm(probe, tmp_path, record_bag):
    """A transient_local message published before the recorder starts is still recorded, a
    best-effort publisher is matched, --regex/--exclude select topics, --ros-args are honoured,
    and SIGTERM leaves a complete bag that rosbags reads."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64, String

    latched = probe.publisher(
        String,
        'latched',
        QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL),
    )
    latched.publish(String(data='before the recorder'))
    lossy = probe.publisher(Float64, 'lossy', QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
    skipped = probe.publisher(String, 'skipped_topic', 10)
    bag = tmp_path / 'qos'
    recorder = record_bag(
        bag,
        "--regex '^/(latched|lossy|skipped)' --exclude skipped --max-bag-duration 0.1",
        ros_args=['-r', '__node:=custom_recorder'],
    )
    recorder.wait_for_output(r'\[custom_recorder\].*ready', timeout=20)
    recorder.wait_for_output('subscribed to /lossy', timeout=10)
    recorder.wait_for_output('subscribed to /latched', timeout=10)
    probe.wait_for_subscribers(lossy)
    for k in range(5):
        lossy.publish(Float64(data=float(k)))
        skipped.publish(String(data='no'))
        time.sleep(0.05)
    wait_for_bag_count(bag, 6, timeout=10)
    recorder.send_signal(signal.SIGTERM)
    assert recorder.wait_for_exit(15) == 0
    files = sorted(p.name for p in bag.glob('*.mcap'))
    assert len(files) >= 2 and files[0] == 'qos_0.mcap'  # split every 0.1 s of messages
    with AnyReader([bag]) as reader:
        by_topic = {}
        for connection, _t, raw in reader.messages():
            by_topic.setdefault(connection.topic, []).append(reader.deserialize(raw, connection.msgtype).data)
    assert by_topic == {'/latched': ['before the recorder'], '/lossy': [0.0, 1.0, 2.0, 3.0, 4.0]}
    topics = BagReader(str(bag)).topics
    assert topics['/latched'].offered_qos_profiles[0]['durability'] == 'transient_local'
    assert topics['/lossy'].offered_qos_profiles[0]['reliability'] == 'best_effort'
    assert 'subscribed to /lossy [std_msgs/msg/Float64] (best_effort, volatile)' in recorder.output
