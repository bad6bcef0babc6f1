"""robot_common.node_runtime: parameter descriptors, the simulator-owned clock, and run_node's
errors, exit codes and undeclared-parameter warnings."""

import math
import subprocess
import time

import pytest
import rclpy
from rclpy.exceptions import InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter

from robot_common.node_runtime import (
    ParamsFileError,
    SimClock,
    declare,
    from_time_msg,
    read_parameter_sources,
    run_node,
    to_time_msg,
    undeclared_overrides,
)


@pytest.fixture
def node(ros_domain):
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain)
    created = []

    def make(name='runtime_test', overrides=()):
        n = rclpy.create_node(name, context=context, parameter_overrides=list(overrides))
        created.append(n)
        return n

    yield make
    for n in created:
        n.destroy_node()
    rclpy.try_shutdown(context=context)


def test_declare_range_and_read_only(node):
    n = node(overrides=[Parameter('gain', value=20.0)])
    with pytest.raises(InvalidParameterValueException):
        declare(n, 'gain', 1.0, 'a gain', low=0.0, high=10.0)
    n2 = node('runtime_test2')
    assert declare(n2, 'count', 3, 'a count', low=1, high=5) == 3
    assert declare(n2, 'radius', 0.085, 'wheel radius', read_only=True) == 0.085
    result = n2.set_parameters([Parameter('radius', value=0.1)])[0]
    assert not result.successful and 'read-only' in result.reason
    result = n2.set_parameters([Parameter('count', value=9)])[0]
    assert not result.successful
    descriptor = n2.describe_parameter('count')
    assert descriptor.description == 'a count'
    assert descriptor.integer_range[0].to_value == 5


def test_time_msg_round_trip():
    for t in (0.0, 1.5, 1797213532.605344, 12.999999999):
        msg = to_time_msg(t)
        assert 0 <= msg.nanosec < 1_000_000_000
        assert math.isclose(from_time_msg(msg), t, abs_tol=1e-9)


def test_sim_clock_runs_faster_than_real_time(node):
    n = node()
    ticks = []
    clock = SimClock(n, tick=0.01, real_time_factor=4.0, on_tick=ticks.append, start_time=100.0)
    assert clock.publish_clock  # a simulator that is not real-time must publish /clock
    executor = rclpy.executors.SingleThreadedExecutor(context=n.context)
    executor.add_node(n)
    wall = time.monotonic()
    while time.monotonic() - wall < 0.5:
        executor.spin_once(timeout_sec=0.01)
    elapsed = time.monotonic() - wall  # a loaded machine may overrun the 0.5 s
    executor.shutdown()
    simulated = clock.time - 100.0
    # Never ahead of wall time x 4 (one tick of rounding), and not far behind it.
    assert simulated <= 4.0 * elapsed + 0.011
    assert simulated >= 0.7 * 4.0 * 0.5
    assert ticks == pytest.approx([100.0 + 0.01 * (i + 1) for i in range(len(ticks))])


def test_sim_clock_rejects_bad_arguments(node):
    n = node()
    with pytest.raises(ValueError):
        SimClock(n, tick=0.0, real_time_factor=1.0, on_tick=lambda t: None)
    with pytest.raises(ValueError):
        SimClock(n, tick=0.01, real_time_factor=float('nan'), on_tick=lambda t: None)


# ------------------------------------------------------------ run_node: errors and exit codes


def write(path, text):
    path.write_text(text)
    return str(path)


def test_params_files_are_checked_before_rclpy_sees_them(tmp_path):
    """Issue 16 item 10 / issue 11 §7: rclpy.init raised (and rcl logged a second line)."""
    cases = [
        (str(tmp_path / 'missing.yaml'), 'no such file'),
        (str(tmp_path), 'not a file'),
        (write(tmp_path / 'tabs.yaml', 'a:\n\t- b: [\n'), 'not valid YAML'),
        (write(tmp_path / 'text.yaml', 'just some text\n'), 'expected a map'),
        (write(tmp_path / 'flat.yaml', 'node:\n  ros__parameters: 5\n'), 'must be a map'),
        (write(tmp_path / 'noparams.yaml', 'node: {}\n'), 'no ros__parameters'),
        (write(tmp_path / 'mixed.yaml', 'node:\n  ros__parameters:\n    a: [1, x]\n'), 'one type'),
        (write(tmp_path / 'null.yaml', 'node:\n  ros__parameters:\n    a:\n'), 'has no value'),
    ]
    for path, needle in cases:
        with pytest.raises(ParamsFileError, match=needle):
            read_parameter_sources(['prog', '--ros-args', '--params-file', path])
    good = write(
        tmp_path / 'good.yaml',
        '/**:\n  ros__parameters:\n    robot: {r: 0.1}\nns:\n  node:\n    ros__parameters:\n      gains: [1.0, 2.0]\n',
    )
    sources = read_parameter_sources(
        ['prog', '--ros-args', '--params-file', good, '-p', 'gain:=1', '-p', 'other:x:=2', '--', 'ours']
    )
    assert sources.files == [(good, {'/**': {'robot.r': 0.1}, 'ns/node': {'gains': [1.0, 2.0]}})]
    assert sources.cli == {'gain': '', 'x': 'other'}


def run_in_process(factory, argv, capsys):
    code = run_node(factory, args=argv)
    return code, capsys.readouterr().err


@pytest.fixture
def isolated(ros_domain, monkeypatch):
    monkeypatch.setenv('ROS_DOMAIN_ID', str(ros_domain))
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')


def test_run_node_exit_codes_and_error_lines(isolated, tmp_path, capsys):
    """Configuration errors: one line, exit 2; unexpected exceptions keep their traceback."""

    def bad_parameter():
        node = Node('runtime_bad_parameter')
        declare(node, 'gain', 20.0, 'a gain', low=0.0, high=10.0)  # default out of range
        return node

    def bad_file():
        raise ValueError('world file /x/w.yaml: unknown key(s) [\'walls\']')

    def bug():
        return {}['missing']

    code, err = run_in_process(bad_parameter, ['/opt/bin/my_node'], capsys)
    assert code == 2 and err.startswith('my_node: error: ') and len(err.splitlines()) == 1, err
    code, err = run_in_process(bad_file, ['my_node'], capsys)
    assert code == 2 and err == "my_node: error: world file /x/w.yaml: unknown key(s) ['walls']\n"
    code, err = run_in_process(bug, ['my_node'], capsys)
    assert code == 1 and 'Traceback (most recent call last)' in err and "KeyError: 'missing'" in err
    code, err = run_in_process(bug, ['my_node', '--ros-args', '--params-file', str(tmp_path / 'none.yaml')], capsys)
    assert code == 2 and err == f'my_node: error: --params-file {tmp_path}/none.yaml: no such file\n'


def test_an_exception_in_a_callback_keeps_its_traceback(isolated, capsys):
    """Issue 11 §6: every exception in a callback used to become one '[node] error:' line."""

    def node_with_a_bug():
        node = Node('runtime_callback_bug')
        node.create_timer(0.01, lambda: [][1])
        return node

    code, err = run_in_process(node_with_a_bug, ['my_node'], capsys)
    assert code == 1 and 'IndexError' in err and 'Traceback' in err and '[runtime' not in err


@pytest.mark.parametrize('error', [ValueError('gain must be positive'), OSError(5, 'I/O error')])
def test_a_configuration_kind_of_error_in_a_callback_is_still_a_bug_with_its_traceback(isolated, capsys, error):
    """ValueError and OSError are one line only while the node is constructed (bad parameters, a
    port in use); raised later, from a callback, they are bugs and keep the whole traceback."""

    def fail():
        raise error

    def node_with_a_bug():
        node = Node('runtime_callback_value_error')
        node.create_timer(0.01, fail)
        return node

    code, err = run_in_process(node_with_a_bug, ['my_node'], capsys)
    assert code == 1 and 'Traceback (most recent call last)' in err and 'in fail' in err, err
    assert f'{type(error).__name__}: ' in err and 'my_node: error:' not in err


def test_undeclared_overrides_are_named_with_the_close_match(isolated, tmp_path):
    context = rclpy.Context()
    params = write(
        tmp_path / 'p.yaml',
        'sim_node:\n  ros__parameters:\n    cmd_vel_timout: 0.5\n'
        '    rate: 5.0\n/**:\n  ros__parameters:\n    robot: {wheel_radius: 0.1}\n'
        'other_node:\n  ros__parameters:\n    whatever: 1\n',
    )
    argv = ['prog', '--ros-args', '--params-file', params, '-p', 'rat:=2.0', '-p', 'zzz:=1', '-p', 'other_node:qqq:=1']
    rclpy.init(args=argv, context=context)
    try:
        node = rclpy.create_node('sim_node', context=context)
        declare(node, 'cmd_vel_timeout', 0.5, 'watchdog')
        declare(node, 'rate', 10.0, 'rate')
        warnings = undeclared_overrides(node, read_parameter_sources(argv))
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
    assert warnings == [
        f"parameter 'cmd_vel_timout' from --params-file {params} [sim_node] is not a parameter "
        "of this node; ignored (did you mean 'cmd_vel_timeout'?)",
        "parameter 'rat' from -p is not a parameter of this node; ignored (did you mean 'rate'?)",
        "parameter 'zzz' from -p is not a parameter of this node; ignored",
    ]


@pytest.mark.ros
def test_a_real_node_refuses_bad_params_files_and_warns_on_misspelt_keys(launcher, ros_env, tmp_path):
    from ros_harness import executable

    node = executable('quad_sim', 'unicycle_sim_node')
    for path in (str(tmp_path / 'missing.yaml'), write(tmp_path / 'bad.yaml', 'x: [\n')):
        result = subprocess.run(
            [node, '--ros-args', '--params-file', path], env=ros_env, capture_output=True, text=True, timeout=60
        )
        assert result.returncode == 2, result.stderr
        assert result.stderr.startswith('unicycle_sim_node: error: --params-file ')
        assert len(result.stderr.splitlines()) == 1 and 'Traceback' not in result.stderr
    params = write(tmp_path / 'typo.yaml', 'unicycle_sim:\n  ros__parameters:\n    cmd_vel_timout: 0.5\n')
    sim = launcher.run('quad_sim', 'unicycle_sim_node', ros_args=['--params-file', params])
    sim.wait_for_output("'cmd_vel_timout'.*did you mean 'cmd_vel_timeout'", timeout=30)
    assert [line for line in sim.output.splitlines() if 'cmd_vel_timout' in line][0].startswith('[WARN]')
