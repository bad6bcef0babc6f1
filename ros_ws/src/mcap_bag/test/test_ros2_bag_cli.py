"""``record`` / ``play`` / ``info`` accept ros2 bag's (Jazzy) command line (issue 13 §3).

One test per option: its effect on the bag (read back with the independent rosbags library) or
on the playback (messages and /clock received by the harness probe), plus the one-line errors for
bad values. Keyboard controls run the tool on a pseudo-terminal (its controlling terminal, in
the foreground), as a user's shell would.
"""

import fcntl
import os
import pty
import signal
import subprocess
import termios
import threading
import time

import pytest
from rosbags.highlevel import AnyReader

from mcap_bag import keyboard
from mcap_bag.bag_writer import BagWriter
from mcap_bag.errors import BagError
from mcap_bag.playback_clock import NEXT, TIMEOUT, PlaybackClock, play_until_ns
from mcap_bag.qos_yaml import make_profile, parse_qos_overrides
from mcap_bag.topic_filter import TopicSelection, playback_topics

from test_cli_errors import assert_one_line_error, run, small_bag  # noqa: E402
from test_record_play_nodes import stop, wait_for_bag_count, write_string_bag  # noqa: E402

RIGHT = b'\x1b[C'


# ----------------------------------------------------------------------------- ROS-free cores


def test_keys_are_parsed_like_a_terminal_sends_them():
    assert keyboard.parse_keys(b' \x1b[Cq\x1bOA\x1b[B') == (
        ['SPACE', 'CURSOR_RIGHT', 'q', 'CURSOR_UP', 'CURSOR_DOWN'],
        b'',
    )
    keys, tail = keyboard.parse_keys(b' \x1b[')  # an arrow cut by the read
    assert keys == ['SPACE'] and tail == b'\x1b['
    assert keyboard.parse_keys(tail + b'C') == (['CURSOR_RIGHT'], b'')
    assert keyboard.parse_keys(b'\x1b\x1b[D\n\x00') == (['CURSOR_LEFT'], b'')
    read_end, write_end = os.pipe()
    try:
        assert not keyboard.listening_possible(read_end)  # a pipe is never read
        assert not keyboard.KeyboardControls({}, fd=read_end).start()
    finally:
        os.close(read_end)
        os.close(write_end)


def test_playback_clock_pauses_steps_and_changes_rate():
    now = [10.0]
    clock = PlaybackClock(1_000, rate=2.0, paused=True, now=lambda: now[0])
    now[0] = 11.0
    assert clock.bag_now() == 1_000  # paused from the start
    assert clock.wait_until(5_000, 0.0) == TIMEOUT
    assert clock.play_next() and clock.wait_until(5_000, 0.0) == NEXT
    clock.jump_to(5_000)
    assert not clock.toggle_paused()  # resumed
    now[0] = 12.0
    assert clock.bag_now() == 5_000 + 2_000_000_000
    assert not clock.play_next()  # only while paused
    assert clock.set_rate(0.5) and not clock.set_rate(0.0) and not clock.set_rate(float('nan'))
    now[0] = 14.0
    assert clock.bag_now() == 5_000 + 3_000_000_000
    assert play_until_ns(100, -1.0) is None
    assert play_until_ns(100, 0.0) < 100  # ros2 bag: a duration of 0 plays nothing
    assert play_until_ns(100, 1.5) == 100 + 1_500_000_000
    assert play_until_ns(100, -1.0, 5_000) == 5_000  # --playback-until-nsec alone
    assert play_until_ns(100, 1.0, 5_000) == 100 + 1_000_000_000  # the later of the two


def test_topic_selection_follows_ros2_bag_rules():
    every = TopicSelection(all_topics=True, topics=['/a'], regex='^/a$', exclude='/b$', exclude_topics=['c'])
    assert every.matches('/z') and not every.matches('/x/b') and not every.matches('/c')
    assert not every.matches('/_hidden')
    by_type = TopicSelection(
        topic_types=['std_msgs/msg/String'], exclude_topic_types=['std_msgs/msg/Bool'], regex='^/r'
    )
    assert by_type.matches('/s', 'std_msgs/msg/String') and not by_type.matches('/s', 'x/msg/Y')
    assert by_type.matches('/r', 'x/msg/Y') and not by_type.matches('/r', 'std_msgs/msg/Bool')
    bag = {'/a': 't', '/b': 't', '/clock': 'rosgraph_msgs/msg/Clock', '/c/x': 't'}
    assert playback_topics(bag) == list(bag)
    assert playback_topics(bag, ['a'], regex='^/c/', exclude_topics=['/clock']) == ['/a', '/c/x']
    assert playback_topics(bag, exclude_regex='^/(a|b)$') == ['/clock', '/c/x']
    with pytest.raises(BagError, match='--exclude-regex'):
        playback_topics(bag, exclude_regex='(')


def test_qos_override_files_are_validated_like_ros2_bag():
    assert parse_qos_overrides(
        {'chatter': {'reliability': 'BEST_EFFORT', 'depth': 3, 'deadline': {'sec': 1, 'nsec': 5}}}
    ) == {'/chatter': {'reliability': 'best_effort', 'depth': 3, 'deadline': 1_000_000_005}}
    for bad, needle in (
        ({'/t': {'reliabilty': 'reliable'}}, 'reliabilty'),
        ({'/t': {'durability': 'sticky'}}, 'sticky'),
        ({'/t': {'depth': -1}}, 'depth'),
        ({'/t': {'lifespan': {'sec': 1}}}, 'nsec'),
        (['/t'], 'map'),
    ):
        with pytest.raises(BagError, match=needle):
            parse_qos_overrides(bad)


# ----------------------------------------------------------------------------- info


def service_bag(path):
    """One MCAP file as ros2 bag writes one with services: /chatter (3 messages) and the event
    topic of the service /add with 2 requests (each seen sent and received) and 1 response."""
    from mcap.writer import Writer

    path.mkdir()
    with open(path / 'svc_0.mcap', 'wb') as handle:
        writer = Writer(handle)
        writer.start(profile='ros2', library='test')
        string = writer.register_schema('std_msgs/msg/String', 'ros2msg', b'string data\n')
        event = writer.register_schema(
            'example_interfaces/srv/AddTwoInts_Event', 'ros2msg', b'service_msgs/ServiceEventInfo info\n'
        )
        chatter = writer.register_channel('/chatter', 'cdr', string)
        events = writer.register_channel('/add/_service_event', 'cdr', event)
        for k in range(3):
            writer.add_message(chatter, 1_000_000_000 + k, b'\x00\x01\x00\x00\x02\x00\x00\x00a\x00', 1_000_000_000 + k)

        def cdr_event(kind, sequence):  # ServiceEventInfo: type, stamp, client gid, sequence
            body = bytes([kind]) + bytes(3) + bytes(8) + bytes([7] * 16) + bytes(4)
            return b'\x00\x01\x00\x00' + body + sequence.to_bytes(8, 'little') + bytes(8)

        for k, (kind, sequence) in enumerate([(0, 1), (1, 1), (0, 2), (2, 1)]):
            writer.add_message(events, 1_000_000_010 + k, cdr_event(kind, sequence), 1_000_000_010 + k)
        writer.finish()
    return path / 'svc_0.mcap'


def test_info_verbose_topic_name_and_storage(ros_env, tmp_path):
    bag = service_bag(tmp_path / 'svc')
    plain = run(ros_env, 'info', str(bag))
    assert plain.returncode == 0, plain.stderr
    lines = plain.stdout.splitlines()
    assert lines[0] == '' and lines[1] == 'Files:             svc_0.mcap'
    assert 'Messages:          3' in lines  # service events are not counted as messages
    assert lines[-3:] == [
        'Topic information: Topic: /chatter | Type: std_msgs/msg/String | Count: 3 | Serialization Format: cdr',
        'Service:           1',
        'Service information: Service: /add | Type: example_interfaces/srv/AddTwoInts | '
        'Event Count: 4 | Serialization Format: cdr',
    ]
    verbose = run(ros_env, 'info', str(bag), '-v')
    assert verbose.returncode == 0, verbose.stderr
    assert verbose.stdout.splitlines()[-1] == (
        'Service information: Service: /add | Type: example_interfaces/srv/AddTwoInts | '
        'Request Count: 2 | Response Count: 1 | Serialization Format: cdr'
    )
    assert run(ros_env, 'info', '--verbose', str(bag)).stdout == verbose.stdout
    for flag in ('-t', '--topic-name'):
        names = run(ros_env, 'info', str(bag), flag)
        assert names.returncode == 0 and names.stdout == '/chatter\n'
    assert run(ros_env, 'info', '-s', 'mcap', str(bag)).stdout == plain.stdout
    assert run(ros_env, 'info', '--storage', 'mcap', str(bag)).stdout == plain.stdout
    result = run(ros_env, 'info', '-s', 'sqlite3', str(bag))
    assert result.returncode == 2
    assert_one_line_error(result, 'sqlite3', 'only mcap')


def test_bad_values_of_the_ros2_bag_options_are_one_line(ros_env, tmp_path, capsys):
    bag = tmp_path / 'bag'
    small_bag(bag)
    overrides = tmp_path / 'qos.yaml'
    overrides.write_text('/chatter: {reliability: sometimes}\n')
    out = str(tmp_path / 'r')
    cases = [
        (('record', '-o', out, '-s', 'sqlite3'), 'sqlite3'),
        (('record', '-o', out, '--storage', 'db3'), 'db3'),
        (('record', '-o', out, '/a', '--topics', '/b'), 'not allowed'),
        (('record', '-o', out, '--exclude-regex', '('), 'regex'),
        (('record', '-o', out, '--compression-mode', 'file'), 'compression'),
        (('record', '-o', out, '--compression-format', 'zstd'), '--compression-mode'),
        (('record', '-o', out, '-p', '0'), 'polling-interval'),
        (('record', '-o', out, '--qos-profile-overrides-path', str(overrides)), 'sometimes'),
        (('record', '-o', out, '--qos-profile-overrides-path', str(tmp_path / 'no')), 'no'),
        (('play', str(bag), '--clock', '0'), 'clock'),
        (('play', str(bag), '--clock', 'nan'), 'clock'),
        (('play', str(bag), '--playback-duration', 'inf'), 'playback-duration'),
        (('play', str(bag), '-x', '('), 'regex'),
        (('play', str(bag), '-e', '[z'), 'regex'),
        (('play', str(bag), '-s', 'sqlite3'), 'sqlite3'),
        (('play', str(bag), '--qos-profile-overrides-path', str(overrides)), 'sometimes'),
    ]
    from mcap_bag import cli

    for argv, needle in cases:  # in-process: the checks all come before rclpy starts
        capsys.readouterr()
        try:
            code = getattr(cli, f'{argv[0]}_main')(list(argv))
        except SystemExit as exc:
            code = exc.code
        result = subprocess.CompletedProcess(argv, code, '', capsys.readouterr().err)
        line = assert_one_line_error(result, needle)
        assert result.returncode == 2, (argv, result.stderr)
        assert line.startswith(f'{argv[0]}: error: '), line
    assert not (tmp_path / 'r').exists()
    assert run(ros_env, 'record', '-o', out, '-s', 'sqlite3').returncode == 2  # the executable


# ----------------------------------------------------------------------------- record

TOPICS = ('/rec/a', '/rec/b', '/rec/c', '/rec/_hidden')


def record_with(record_bag, probe, bag, options, expect, count=3):
    """Publish ``count`` strings on each of TOPICS while recording with ``options`` (a command
    line's options, conftest's ``record_bag``); returns {topic: [data]} read back with rosbags.
    ``expect`` are the topics that must be recorded."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String

    latched = QoSProfile(
        depth=count, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
    )
    publishers = {t: probe.publisher(String, t, latched) for t in TOPICS}
    for topic, publisher in publishers.items():
        for k in range(count):
            publisher.publish(String(data=f'{topic} {k}'))
    recorder = record_bag(bag, options)
    recorder.wait_for_output('ready', timeout=20)
    for topic in TOPICS:  # every topic is decided on before the recording stops
        recorder.wait_for_output(f'(subscribed to|not recording) {topic} ', timeout=20)
    wait_for_bag_count(bag, count * len(expect))
    stop(recorder)
    return rosbags_strings(bag)


def rosbags_strings(bag):
    result = {}
    with AnyReader([bag]) as reader:
        for connection, _t, raw in reader.messages():
            result.setdefault(connection.topic, []).append(reader.deserialize(raw, connection.msgtype).data)
    return result


def only_rec(recorded):
    return {t: v for t, v in recorded.items() if t.startswith('/rec/')}


def test_record_positional_topics_with_storage_mcap(record_bag, probe, tmp_path):
    bag = tmp_path / 'positional'
    recorded = record_with(record_bag, probe, bag, '-s mcap /rec/a rec/c', expect=('/rec/a', '/rec/c'))
    assert recorded == {'/rec/a': ['/rec/a 0', '/rec/a 1', '/rec/a 2'], '/rec/c': ['/rec/c 0', '/rec/c 1', '/rec/c 2']}
    assert sorted(p.name for p in bag.iterdir()) == ['metadata.yaml', 'positional_0.mcap']


@pytest.mark.parametrize(
    'options, expect',
    [
        # hidden and excluded topics are not recorded
        ("--all-topics --exclude-regex '^/rec/b$|^/(rosout|parameter_events)$'", {'/rec/a', '/rec/c'}),
        (
            '-a --storage mcap --exclude-topics /rec/a rosout /parameter_events --include-hidden-topics',
            {'/rec/b', '/rec/c', '/rec/_hidden'},
        ),
    ],
    ids=['all_topics_with_exclude_regex', 'all_with_exclude_topics_and_storage_mcap'],
)
def test_record_all_topics_but_the_excluded(record_bag, probe, tmp_path, options, expect):
    recorded = record_with(record_bag, probe, tmp_path / 'all', options, expect=tuple(sorted(expect)))
    assert set(recorded) == expect


class PtyProcess:
    """Start ``argv`` with a pseudo-terminal as its controlling terminal and stdin (the shell's
    foreground job); output is captured through the harness's Process (pipes)."""

    def __init__(self, launcher, argv, label):
        from ros_harness import Process

        master, slave = pty.openpty()
        self.master = master

        def become_terminal_job():
            os.setsid()
            fcntl.ioctl(0, termios.TIOCSCTTY, 0)

        class _Process(Process):
            def __init__(inner):  # noqa: N805 - the harness's Process, started on the pty
                inner.name = label
                inner.argv = argv
                inner.lines = []
                inner._cond = threading.Condition()
                inner.popen = subprocess.Popen(
                    argv,
                    env=launcher.env,
                    stdin=slave,
                    stdout=subprocess.PIPE,
                    stderr=subprocess.STDOUT,
                    text=True,
                    errors='replace',
                    preexec_fn=become_terminal_job,
                )
                inner._reader = threading.Thread(target=inner._drain, daemon=True)
                inner._reader.start()
                inner.allowed_exit_codes = {0}
                inner.signals_sent = []

        self.process = _Process()
        os.close(slave)
        launcher.processes.append(self.process)

    def press(self, keys: bytes):
        os.write(self.master, keys)


def test_record_start_paused_then_space_resumes(launcher, probe, tmp_path):
    from ros_harness import executable
    from std_msgs.msg import String

    bag = tmp_path / 'paused'
    terminal = PtyProcess(
        launcher, [executable('mcap_bag', 'record'), '-o', str(bag), '--start-paused', '/rec/a'], 'record'
    )
    recorder = terminal.process
    recorder.wait_for_output('Press SPACE for pausing/resuming', timeout=20)
    recorder.wait_for_output('paused; ready', timeout=20)
    publisher = probe.publisher(String, '/rec/a', 10)
    recorder.wait_for_output('subscribed to /rec/a', timeout=20)
    probe.wait_for_subscribers(publisher)
    for k in range(5):
        publisher.publish(String(data=str(k)))
    from rclpy.duration import Duration

    assert publisher.wait_for_all_acked(Duration(seconds=10))
    terminal.press(b' ')
    skipped = int(recorder.wait_for_output(r'Resuming recording\. \((\d+) messages', 10).group(1))
    for k in range(5, 10):
        publisher.publish(String(data=str(k)))
    wait_for_bag_count(bag, 10 - skipped)
    stop(recorder)
    recorded = rosbags_strings(bag)['/rec/a']
    assert skipped >= 1 and recorded == [str(k) for k in range(skipped, 10)]


# ----------------------------------------------------------------------------- play


def two_topic_bag(path):
    """/chatter 'hello k' at 0, 0.2, ... 1.0 s and /other at 0.1, 0.5, 0.9 s."""
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    writer = BagWriter(str(path))
    chatter = writer.add_topic('/chatter', 'std_msgs/msg/String', [make_profile()])
    other = writer.add_topic('/other', 'std_msgs/msg/String', [make_profile()])
    t0 = 1_700_000_000_000_000_000
    events = [(k * 0.2, chatter, f'hello {k}') for k in range(6)]
    events += [(0.1 + k * 0.4, other, f'other {k}') for k in range(3)]
    for stamp, index, text in sorted(events):
        writer.write(index, serialize_message(String(data=text)), t0 + int(stamp * 1e9))
    writer.close()
    return t0


def test_play_banner_counts_what_it_plays(ros_env, tmp_path):
    bag = tmp_path / 'two'
    two_topic_bag(bag)
    from mcap_bag.bag_reader import BagReader
    from mcap_bag.cli import _planned_count

    reader = BagReader(str(bag))
    t0 = reader.start_ns
    for topics, start, until, count in (
        (['/chatter'], t0, None, 6),
        (['/chatter', '/other'], t0 + 300_000_000, None, 6),
        (['/other'], t0, t0 + 550_000_000, 2),
        (['/chatter', '/other'], t0, t0, 1),
    ):
        assert _planned_count(reader, topics, start, until) == str(count)
    for argv, count in ((('--topics', '/chatter'), 6), (('--playback-until-nsec', '1700000000100000000'), 2)):
        result = run(ros_env, 'play', str(bag), '--wait-for-subscribers', '0', *argv)
        assert result.returncode == 0, result.stderr
        output = result.stdout + result.stderr
        assert f': {count} messages on ' in output, (argv, output)
        assert f'published {count} messages' in output, (argv, output)
    quiet = run(ros_env, 'play', str(bag), '--wait-for-subscribers', '0', '--log-level', 'warn')
    assert quiet.returncode == 0 and 'published' not in quiet.stdout + quiet.stderr


def test_play_exclude_regex(probe, tmp_path, play_bag):
    from std_msgs.msg import String

    bag = tmp_path / 'two'
    two_topic_bag(bag)
    chatter = probe.subscribe(String, 'chatter')
    player = play_bag(bag, '-x oth --rate 4 --wait-for-subscribers 10')
    assert player.wait_for_exit(30) == 0
    assert [m.data for m in chatter.wait(6, timeout=5)] == [f'hello {k}' for k in range(6)]
    assert 'published 6 messages' in player.output
    assert ': 6 messages on 1 topics' in player.output


def test_play_playback_duration(probe, tmp_path, play_bag):
    from std_msgs.msg import String

    bag = tmp_path / 'strings'
    write_string_bag(bag, [0.0, 0.2, 0.4, 0.6, 0.8, 1.0])
    chatter = probe.subscribe(String, 'chatter')
    player = play_bag(bag, '--playback-duration 0.45 --start-offset 0.1 --wait-for-subscribers 10')
    assert player.wait_for_exit(30) == 0
    assert [m.data for m in chatter.wait(2, timeout=5)] == ['hello 1', 'hello 2']
    assert 'published 2 messages' in player.output


def test_play_clock_rate(probe, tmp_path, play_bag):
    """``--clock 100`` publishes /clock at 100 Hz over the bag's second: more stamps than 40 Hz
    (the rate of a bare ``--clock``) could give; the bag's own /clock is not replayed."""
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import String

    bag = tmp_path / 'clocked'
    writer = BagWriter(str(bag))
    chatter = writer.add_topic('/chatter', 'std_msgs/msg/String', [make_profile()])
    recorded_clock = writer.add_topic('/clock', 'rosgraph_msgs/msg/Clock', [make_profile()])
    t0 = 1_700_000_000_000_000_000
    for k in range(6):
        writer.write(chatter, serialize_message(String(data=f'hello {k}')), t0 + k * 200_000_000)
    writer.write(recorded_clock, serialize_message(Clock()), t0 + 1)  # stamp 0: must not appear
    writer.close()
    clock = probe.subscribe(Clock, '/clock')
    played = probe.subscribe(String, 'chatter')
    player = play_bag(bag, '--clock 100 --topics /chatter /clock --wait-for-subscribers 10')
    assert player.wait_for_exit(30) == 0
    stamps = [c.clock.sec * 1_000_000_000 + c.clock.nanosec for c in clock.snapshot()]
    assert stamps and min(stamps) >= t0 and stamps == sorted(stamps)
    in_bag = [s for s in stamps if s <= t0 + 1_000_000_000]
    assert len(in_bag) >= 60, len(in_bag)  # 100 Hz over 1 s; 40 Hz could give at most 42
    assert len(played.wait(6, timeout=5)) == 6
    assert 'published 6 messages' in player.output


def test_play_clock_without_a_value_is_40_hz(probe, tmp_path, play_bag):
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import String

    bag = tmp_path / 'strings'
    t0 = write_string_bag(bag, [0.0, 0.5, 1.0])
    clock = probe.subscribe(Clock, '/clock')
    probe.subscribe(String, 'chatter')
    player = play_bag(bag, '--clock --wait-for-subscribers 10')
    assert player.wait_for_exit(30) == 0
    stamps = [c.clock.sec * 1_000_000_000 + c.clock.nanosec for c in clock.snapshot()]
    in_bag = [s for s in stamps if t0 <= s <= t0 + 1_000_000_000]
    assert 20 <= len(in_bag) <= 42, len(in_bag)  # 40 Hz: one stamp per 25 ms of bag time


def test_play_start_paused_space_and_right_arrow(launcher, probe, tmp_path):
    from ros_harness import executable
    from std_msgs.msg import String

    bag = tmp_path / 'steps'
    write_string_bag(bag, [0.0, 0.3, 30.0, 30.3])
    chatter = probe.subscribe(String, 'chatter')
    terminal = PtyProcess(
        launcher, [executable('mcap_bag', 'play'), str(bag), '-p', '--wait-for-subscribers', '10'], 'play'
    )
    player = terminal.process
    player.wait_for_output('Press SPACE for Pause/Resume, CURSOR_RIGHT for Play Next', 20)
    player.wait_for_output('4 messages on 1 topics, rate 1.0, paused; ready', 20)
    probe.wait_until(lambda: probe.node.count_publishers('/chatter') == 1, 20, 'the player')
    time.sleep(1.0)  # paused: nothing may arrive (unpaused, hello 0 is due at once)
    assert chatter.snapshot() == []
    terminal.press(b' ')  # resume: hello 0 and 1 play on time
    assert [m.data for m in chatter.wait(2, timeout=10)] == ['hello 0', 'hello 1']
    terminal.press(b' ')  # pause again; hello 2 is 29.7 s of bag time away
    player.wait_for_output(r'\]: paused$', 10)
    terminal.press(RIGHT)
    assert [m.data for m in chatter.wait(3, timeout=10)][2] == 'hello 2'
    terminal.press(RIGHT)
    assert [m.data for m in chatter.wait(4, timeout=10)][3] == 'hello 3'
    assert player.wait_for_exit(10) == 0  # long before the bag's 30 s
    assert 'published 4 messages' in player.output


def test_keyboard_is_not_read_without_a_terminal(probe, tmp_path, play_bag):
    """Under the harness stdin is /dev/null: -p stays paused, nothing blocks, SIGINT exits 0."""
    from std_msgs.msg import String

    bag = tmp_path / 'strings'
    write_string_bag(bag, [0.0])
    chatter = probe.subscribe(String, 'chatter')
    player = play_bag(bag, '--start-paused')
    player.wait_for_output('paused; ready', 20)
    probe.wait_until(lambda: probe.node.count_publishers('/chatter') == 1, 20, 'the player')
    time.sleep(0.5)
    assert chatter.snapshot() == [] and 'Press SPACE' not in player.output
    player.send_signal(signal.SIGINT)
    assert player.wait_for_exit(10) == 0


def test_record_topic_types_use_sim_time_and_qos_overrides(probe, tmp_path, record_bag):
    """--topic-types picks topics by type, --use-sim-time stamps with /clock, and
    --qos-profile-overrides-path sets the recorder's subscription QoS."""
    from rclpy.qos import ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import Float64, String

    overrides = tmp_path / 'qos.yaml'
    overrides.write_text('/rec/a:\n  reliability: best_effort\n  depth: 7\n')
    bag = tmp_path / 'typed'
    clock = probe.publisher(Clock, '/clock', 10)
    strings = probe.publisher(String, '/rec/a', 10)
    numbers = probe.publisher(Float64, '/rec/n', 10)
    recorder = record_bag(
        bag, '--topic-types std_msgs/msg/String --use-sim-time --qos-profile-overrides-path', str(overrides)
    )
    recorder.wait_for_output(r'subscribed to /rec/a \[std_msgs/msg/String\] \(best_effort', 20)
    recorder.wait_for_output('not recording /rec/n ', 20)
    probe.wait_for_subscriber_node('/rec/a', 'mcap_bag_recorder')
    subscription = [
        i for i in probe.node.get_subscriptions_info_by_topic('/rec/a') if i.node_name == 'mcap_bag_recorder'
    ]
    assert subscription[0].qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT
    probe.wait_for_subscribers(clock)
    probe.wait_for_subscribers(strings)
    message = Clock()
    message.clock.sec = 42
    clock.publish(message)
    recorder.wait_for_output('Sim time /clock found', 20)
    for k in range(3):
        strings.publish(String(data=str(k)))
        numbers.publish(Float64(data=float(k)))
    wait_for_bag_count(bag, 3)
    stop(recorder)
    with AnyReader([bag]) as reader:
        stamps = [(c.topic, t) for c, t, _raw in reader.messages()]
    assert stamps == [('/rec/a', 42_000_000_000)] * 3
