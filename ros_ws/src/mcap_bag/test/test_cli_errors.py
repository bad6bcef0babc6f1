"""Bad input to record / play / info: one error line on stderr, non-zero exit, no traceback,
nothing overwritten. Runs the installed executables (no ROS graph is needed)."""

import os
import resource
import subprocess
from pathlib import Path

import pytest

from mcap_bag.bag_writer import BagWriter
from mcap_bag.qos_yaml import make_profile

pytestmark = pytest.mark.ros


def run(ros_env, *argv, timeout=30):
    from ros_harness import executable

    result = subprocess.run(
        [executable('mcap_bag', argv[0]), *argv[1:]], env=ros_env, capture_output=True, text=True, timeout=timeout
    )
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
    path.write_bytes(data[: len(data) // 2])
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
    assert_one_line_error(run(ros_env, 'record', '-o', str(tmp_path / 'x'), '--regex', '('), 'regex')
    assert not (tmp_path / 'x').exists()
    assert_one_line_error(run(ros_env, 'play', str(bag), '--rate', '0'), 'rate')


def test_info_prints_like_ros2_bag(ros_env, tmp_path):
    bag = tmp_path / 'bag'
    small_bag(bag)
    result = run(ros_env, 'info', str(bag))
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[:2] == ['', 'Files:             bag_0.mcap']  # Jazzy starts with a newline
    assert 'Messages:          3' in lines
    assert 'Duration:          0.000000002s' in lines
    assert lines[-3:] == [
        'Topic information: Topic: /chatter | Type: std_msgs/msg/String | Count: 3 | Serialization Format: cdr',
        'Service:           0',
        'Service information: ',
    ]
    assert run(ros_env, 'info', str(bag / 'bag_0.mcap')).stdout.splitlines()[2:] == lines[2:]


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


# ---------------------------------------------------------------- issue 16 items 7-9, issue 11 §7


def test_usage_errors_are_one_line_and_exit_2(ros_env, tmp_path):
    bag = tmp_path / 'bag'
    small_bag(bag)
    cases = [
        ('play', str(bag), '--delay', 'nan'),
        ('play', str(bag), '--rate', 'inf'),
        ('play', str(bag), '--wait-for-subscribers', '-1'),
        ('play', str(bag), '--queue-depth', '0'),
        ('play', str(bag), '--topics', '/nope'),
        ('play', str(bag), '--no-such-option'),
        ('record', '-o', str(tmp_path / 'r'), '--max-bag-duration', 'nan'),
        ('record', '-o', str(tmp_path / 'r'), '--max-bag-size', '-1'),
        ('record', '-o', str(tmp_path / 'r'), '--flush-interval', '0'),
        ('record', '-o', str(tmp_path / 'r'), '--regex', '('),
        ('record', '-o', str(tmp_path / 'r'), '--ros-args', '--params-file', str(bag)),
        ('info',),
        ('play', str(bag), '--ros-args', '--params-file', str(tmp_path / 'none.yaml')),
    ]
    for argv in cases:
        result = run(ros_env, *argv)
        line = assert_one_line_error(result)
        assert result.returncode == 2, (argv, result.stderr)
        assert line.startswith(f'{argv[0]}: error: '), line
    assert not (tmp_path / 'r').exists()
    assert run(ros_env, 'info', '--help').returncode == 0


def test_info_into_a_closed_pipe_is_quiet(ros_env, tmp_path):
    """``mcap_bag info BAG | head -1``: the reader leaves early; no BrokenPipe traceback."""
    from ros_harness import executable

    bag = tmp_path / 'bag'
    small_bag(bag)
    read_end, write_end = os.pipe()
    os.close(read_end)  # the reader is gone before info writes a byte
    try:
        result = subprocess.run(
            [executable('mcap_bag', 'info'), str(bag)],
            env=ros_env,
            stdout=write_end,
            stderr=subprocess.PIPE,
            text=True,
            timeout=30,
        )
    finally:
        os.close(write_end)
    assert result.returncode == 0 and result.stderr == '', result.stderr


def damaged(path, flip):
    data = bytearray(path.read_bytes())
    flip(data)
    path.write_bytes(bytes(data))


def test_damaged_bags_are_one_line_errors_from_info_and_play(ros_env, tmp_path):
    import struct

    from test_bag_integrity import STRING_CDR, chatter_bag, chunk_index_offset_field

    # The chunk index points outside the file (was: OSError traceback, 59 of 3000 published,
    # exit 0; info said nothing).
    bag = tmp_path / 'index'
    path = Path(chatter_bag(bag)[0])
    damaged(path, lambda d: struct.pack_into('<Q', d, chunk_index_offset_field(bytes(d)), 2**62))
    for argv in (
        ('info', str(bag)),
        ('info', str(bag), '--verify'),
        ('play', str(bag), '--wait-for-subscribers', '0', '--no-verify'),
    ):
        result = run(ros_env, *argv)
        assert result.returncode == 1
        assert assert_one_line_error(result, 'summary CRC').startswith(f'{argv[0]}: error:')
    # A payload byte of an uncompressed chunk (was: info called the bag intact).
    bag = tmp_path / 'data'
    path = Path(chatter_bag(bag, compression='none')[0])
    damaged(path, lambda d: d.__setitem__(bytes(d).index(STRING_CDR % ord('q'), len(d) // 2) + 8, ord('Q')))
    for argv in (('info', str(bag)), ('play', str(bag), '--wait-for-subscribers', '0')):
        result = run(ros_env, *argv)
        assert result.returncode == 1
        assert_one_line_error(result, 'corrupt MCAP data', 'crc')
        assert 'published' not in result.stdout + result.stderr  # verified before publishing
    # Playing without the up-front check: the damaged chunk is refused when it is reached.
    result = run(ros_env, 'play', str(bag), '--wait-for-subscribers', '0', '--no-verify')
    assert result.returncode == 1
    errors = [line for line in result.stderr.splitlines() if 'error' in line]
    assert len(errors) == 1 and errors[0].startswith('play: error:') and 'crc' in errors[0]
    assert 'Traceback' not in result.stderr
    assert 'published 3000 messages' not in result.stdout + result.stderr


def test_wrongly_typed_metadata_is_one_line(ros_env, tmp_path):
    bag = tmp_path / 'bag'
    small_bag(bag)
    meta = (bag / 'metadata.yaml').read_text()
    for field, bad in (('relative_file_paths', '5'), ('compression_mode', '5')):
        lines = [f'  {field}: {bad}' if line.startswith(f'  {field}:') else line for line in meta.splitlines()]
        if field == 'relative_file_paths':  # drop the list items that followed the key
            lines = [line for line in lines if line != '  - bag_0.mcap']
        (bag / 'metadata.yaml').write_text('\n'.join(lines) + '\n')
        for tool in ('info', 'play'):
            result = run(ros_env, tool, str(bag))
            assert result.returncode == 1
            assert_one_line_error(result, field)


def error_lines(output):
    """Error lines of the recorder, leaving out Fast DDS's complaint that, under the file size
    limit, it cannot size its shared-memory segment (it falls back to UDP)."""
    return [line for line in output.splitlines() if 'error' in line.lower() and 'RTPS_' not in line]


def record_under_file_size_limit(ros_env, output, limit_bytes, *extra):
    from ros_harness import executable

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))

    env = dict(ros_env, RCUTILS_COLORIZED_OUTPUT='0')
    return subprocess.Popen(
        [executable('mcap_bag', 'record'), '-o', str(output), *extra],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        preexec_fn=limit,
    )


def test_record_onto_a_full_disk(ros_env, tmp_path):
    """Issue 16 item 8, with the disk simulated by RLIMIT_FSIZE (writes fail with EFBIG)."""
    # Full from the start: one line, and no half-made directory to block the rerun.
    output = tmp_path / 'bag'
    proc = record_under_file_size_limit(ros_env, output, 200)
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 1, out
    errors = error_lines(out)
    assert errors == [
        f'record: error: cannot write {output}/metadata.yaml: File too large '
        f'(file size limit reached); nothing was recorded, removed {output}'
    ], out
    assert not output.exists() and 'Traceback' not in out
    # Full after a while: the recorder stops by itself, keeps the flushed chunks, says why.
    proc = record_under_file_size_limit(
        ros_env,
        output,
        256 * 1024,
        '--compression',
        'none',
        '--flush-interval',
        '0.1',
        '--exclude',
        '^/(rosout|parameter_events)$',
    )
    demo = subprocess.Popen(
        [
            __import__('ros_harness').executable('mcap_bag', 'demo_publisher'),
            '--ros-args',
            '-p',
            'count:=3000',
            '-p',
            'rate:=50.0',
        ],
        env=ros_env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        out, _ = proc.communicate(timeout=90)
    finally:
        demo.terminate()
        demo.wait(20)
    assert proc.returncode == 1, out
    errors = error_lines(out)
    assert len(errors) == 1 and 'Traceback' not in out, out
    assert errors[0].startswith(
        f'record: error: cannot write {output}/bag_0.mcap: File too large (file size limit reached); recording stopped,'
    ), errors[0]
    info = run(ros_env, 'info', str(output))
    line = assert_one_line_error(info, 'the recorder stopped: cannot write bag_0.mcap: File too large')
    assert 'killed' not in line
    recovered = run(ros_env, 'info', str(output), '--recover')
    assert recovered.returncode == 0, recovered.stderr
    kept = int(errors[0].split('recording stopped, ')[1].split()[0])
    assert kept > 0 and f'Messages:          {kept}' in recovered.stdout
