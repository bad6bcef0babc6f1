"""Bad input to record / play / info: one error line on stderr, non-zero exit, no traceback,
nothing overwritten. Runs the installed executables (no ROS graph is needed)."""

import subprocess

import pytest

from mcap_bag.bag_writer import BagWriter
from mcap_bag.qos_yaml import make_profile

pytestmark = pytest.mark.ros


def run(ros_env, *argv, timeout=30):
    from ros_harness import executable
    result = subprocess.run([executable('mcap_bag', argv[0]), *argv[1:]], env=ros_env,
                            capture_output=True, text=True, timeout=timeout)
    return result


def assert_one_line_error(result, *needles):
    assert result.returncode != 0
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, result.stderr
    assert 'error' in lines[0] and 'Traceback' not in result.stderr
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


def small_bag(path, type_name='std_msgs/msg/String', definition=None):
    kwargs = {'definition_source': (lambda _t: definition)} if definition else {}
    writer = BagWriter(str(path), **kwargs)
    index = writer.add_topic('/chatter', type_name, [make_profile()])
    for k in range(3):
        writer.write(index, b'\x00\x01\x00\x00\x02\x00\x00\x00a\x00', 1_000_000_000 + k)
    writer.close()


def test_info_and_play_reject_non_bags(ros_env, tmp_path):
    (tmp_path / 'plain').mkdir()
    (tmp_path / 'plain' / 'notes.txt').write_text('hello')
    garbage = tmp_path / 'garbage.mcap'
    garbage.write_bytes(b'\x89PNG\r\n\x1a\n' + bytes(200))
    for tool in ('info', 'play'):
        assert_one_line_error(run(ros_env, tool, str(tmp_path / 'plain')), 'not a bag')
        assert_one_line_error(run(ros_env, tool, str(tmp_path / 'nothing')), 'no such bag')
        assert_one_line_error(run(ros_env, tool, str(garbage)), 'not an MCAP file')


def test_truncated_and_corrupt_files(ros_env, tmp_path):
    bag = tmp_path / 'bag'
    small_bag(bag)
    path = bag / 'bag_0.mcap'
    data = path.read_bytes()
    path.write_bytes(data[:len(data) // 2])
    for tool in ('info', 'play'):
        assert_one_line_error(run(ros_env, tool, str(bag)), 'truncated', '--recover')
    bag2 = tmp_path / 'bag2'
    small_bag(bag2)
    (bag2 / 'metadata.yaml').write_text('rosbag2_bagfile_information: [not, a, map]\n')
    assert_one_line_error(run(ros_env, 'info', str(bag2)), 'rosbag2_bagfile_information')
    (bag2 / 'metadata.yaml').write_text(': : :\n\t- broken yaml')
    assert_one_line_error(run(ros_env, 'play', str(bag2)), 'not valid YAML')


def test_unknown_topic_type(ros_env, tmp_path):
    bag = tmp_path / 'alien'
    small_bag(bag, 'alien_msgs/msg/Ufo', definition='int32 x\n')
    info = run(ros_env, 'info', str(bag))
    assert info.returncode == 0 and 'alien_msgs/msg/Ufo' in info.stdout
    assert_one_line_error(run(ros_env, 'play', str(bag)), 'alien_msgs/msg/Ufo')
    assert_one_line_error(run(ros_env, 'play', str(bag), '--topics', '/nope'), '/nope')


def test_record_never_overwrites(ros_env, tmp_path):
    bag = tmp_path / 'existing'
    small_bag(bag)
    before = {p.name: p.read_bytes() for p in bag.iterdir()}
    assert_one_line_error(run(ros_env, 'record', '-o', str(bag)), 'already exists')
    assert {p.name: p.read_bytes() for p in bag.iterdir()} == before
    assert_one_line_error(run(ros_env, 'record', '-o', str(tmp_path / 'x'), '--regex', '('),
                          'regex')
    assert not (tmp_path / 'x').exists()
    assert_one_line_error(run(ros_env, 'play', str(bag), '--rate', '0'), 'rate')


def test_info_prints_like_ros2_bag(ros_env, tmp_path):
    bag = tmp_path / 'bag'
    small_bag(bag)
    result = run(ros_env, 'info', str(bag))
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0] == 'Files:             bag_0.mcap'
    assert 'Messages:          3' in lines
    assert 'Duration:          0.000000002s' in lines
    assert lines[-1] == ('Topic information: Topic: /chatter | Type: std_msgs/msg/String | '
                         'Count: 3 | Serialization Format: cdr')
    assert run(ros_env, 'info', str(bag / 'bag_0.mcap')).stdout.splitlines()[1:] == lines[1:]


def test_play_and_info_recover_a_killed_recording(ros_env, tmp_path):
    bag = tmp_path / 'killed'
    writer = BagWriter(str(bag))
    index = writer.add_topic('/chatter', 'std_msgs/msg/String', [make_profile()])
    for k in range(15):
        writer.write(index, b'\x00\x01\x00\x00\x02\x00\x00\x00a\x00', 1_000_000_000 + k * 1000)
        if k == 9:
            writer.flush()  # what the recorder's flush timer does; then the process dies
    assert_one_line_error(run(ros_env, 'play', str(bag)), 'truncated')
    info = run(ros_env, 'info', str(bag), '--recover')
    assert info.returncode == 0 and 'Messages:          10' in info.stdout
    played = run(ros_env, 'play', str(bag), '--recover', '--wait-for-subscribers', '0')
    assert played.returncode == 0, played.stderr
    assert 'published 10 messages' in played.stdout + played.stderr
