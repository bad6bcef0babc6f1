"""`./ros2` (tools/ros2_lite): ros2cli's everyday verbs on the PyPI route.

Without a graph: the message <-> YAML conversion on test_msgs' array, nested and byte types, the
echo layout against ros2cli's documented one, `--help` of every verb, one-line errors.
With a graph (harness): the README's quick-start flight exactly as written; every verb against
quad_sim_node + altitude_controller; echo's QoS choice against best-effort and latched publishers
and `action send_goal --feedback` against a Fibonacci server in the probe.
"""

from __future__ import annotations

import re
import shlex
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from ros2_lite import message_yaml
from ros2_lite.__main__ import COMMANDS, main as ros2_main

ROOT = Path(__file__).resolve().parents[1]
ROS2 = str(ROOT / 'ros2')


def ros2(env: dict, *args: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
    return subprocess.run([ROS2, *args], env=env, capture_output=True, text=True, timeout=timeout)


# ----------------------------------------------------------------------------- no graph


def test_echo_layout_is_ros2clis_block_yaml():
    from geometry_msgs.msg import Twist

    msg = message_yaml.message_from_yaml(Twist, '{linear: {x: 1, z: -0.5}, angular: {z: 0.25}}')
    assert message_yaml.message_to_yaml(msg) == (
        'linear:\n  x: 1.0\n  y: 0.0\n  z: -0.5\nangular:\n  x: 0.0\n  y: 0.0\n  z: 0.25\n'
    )


def test_arrays_bytes_strings_and_nested_messages_round_trip():
    from test_msgs.msg import Arrays, UnboundedSequences

    msg = message_yaml.message_from_yaml(
        Arrays,
        "{float64_values: [1, 2.5, -3], uint8_values: [1, 2, 255], byte_values: [0, 65, 255],"
        " string_values: [a, 'b c', ''], basic_types_values: [{int32_value: 7}, {}, {bool_value: true}]}",
    )
    data = message_yaml.message_to_dict(msg)
    assert data['float64_values'] == [1.0, 2.5, -3.0]
    assert data['uint8_values'] == [1, 2, 255]
    assert data['byte_values'] == ['\x00', 'A', '\xff']  # bytes as one-character strings
    assert data['string_values'] == ['a', 'b c', '']
    assert data['basic_types_values'][0]['int32_value'] == 7
    assert data['basic_types_values'][2]['bool_value'] is True
    text = message_yaml.message_to_yaml(msg)
    assert 'uint8_values:\n- 1\n- 2\n- 255\n' in text  # block lists, as echo prints them
    assert "basic_types_values:\n- bool_value: false\n" in text
    seq = message_yaml.message_from_yaml(UnboundedSequences, '{int32_values: [' + ','.join(['1'] * 200) + ']}')
    truncated = message_yaml.message_to_dict(seq, truncate_length=128)['int32_values']
    assert len(truncated) == 129 and truncated[-1] == '...'
    assert message_yaml.message_to_yaml(UnboundedSequences()).count(': []') == 17
    assert message_yaml.value_to_text(float('nan')) == 'nan\n'


@pytest.mark.parametrize(
    'text, error',
    [
        ('{dat: 1.5}', "std_msgs/msg/Float64 has no field 'dat'"),
        ('{data: [1, 2}', 'malformed YAML'),
        ('{data: abc}', "data: expected a number for double, got 'abc'"),
        ('[1, 2]', 'needs to be a dictionary'),
    ],
)
def test_bad_message_yaml_is_one_clear_error(text, error):
    from std_msgs.msg import Float64

    with pytest.raises(message_yaml.MessageYamlError, match=re.escape(error)):
        message_yaml.message_from_yaml(Float64, text)


def test_unknown_types_are_one_clear_error():
    for name in ('std_msgs/msg/Nope', 'no_such_pkg/msg/X', 'std_msgs/srv/Float64/x'):
        with pytest.raises(message_yaml.MessageYamlError, match='is invalid'):
            message_yaml.get_interface(name, 'msg')


def test_every_verb_has_help_without_a_graph(capsys):
    for command, (_summary, verbs) in COMMANDS.items():
        for verb in verbs or [None]:
            argv = [command, verb, '--help'] if verb else [command, '--help']
            with pytest.raises(SystemExit) as exit_info:
                ros2_main(argv)
            assert exit_info.value.code == 0, argv
            assert 'usage: ros2 ' + command in capsys.readouterr().out


def test_usage_errors_exit_2_with_one_line(capsys):
    with pytest.raises(SystemExit) as exit_info:
        ros2_main(['topic', 'pub', '/x'])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith('ros2 topic pub: error: the following arguments are required')


def test_interface_show_msg_srv_action():
    show = subprocess.run(
        [ROS2, 'interface', 'show', 'geometry_msgs/msg/Twist'], capture_output=True, text=True, timeout=60
    )
    assert show.returncode == 0
    assert 'Vector3  linear\n\tfloat64 x\n\tfloat64 y\n\tfloat64 z\nVector3  angular\n' in show.stdout
    srv = subprocess.run(
        [ROS2, 'interface', 'show', 'std_srvs/srv/Trigger'], capture_output=True, text=True, timeout=60
    )
    assert srv.stdout.splitlines()[0] == '---' and 'bool success' in srv.stdout
    action = subprocess.run(
        [ROS2, 'interface', 'show', 'test_msgs/action/Fibonacci'], capture_output=True, text=True, timeout=60
    )
    assert [line for line in action.stdout.splitlines() if not line.startswith('#')] == [
        'int32 order',
        '---',
        'int32[] sequence',
        '---',
        'int32[] sequence',
    ]
    missing = subprocess.run(
        [ROS2, 'interface', 'show', 'std_msgs/msg/Nope'], capture_output=True, text=True, timeout=60
    )
    assert missing.returncode == 1
    assert missing.stderr.strip() == "ros2 interface show: Unknown interface 'std_msgs/msg/Nope'"


def test_run_and_bag_hand_over_to_run_and_mcap_bag():
    for ros2_args, run_args in [
        (['bag', 'info', '--help'], ['mcap_bag', 'info', '--help']),
        (['run', 'mcap_bag', 'record', '--help'], ['mcap_bag', 'record', '--help']),
    ]:
        ours = subprocess.run([ROS2, *ros2_args], capture_output=True, text=True, timeout=60)
        theirs = subprocess.run([str(ROOT / 'run'), *run_args], capture_output=True, text=True, timeout=60)
        assert ours.returncode == theirs.returncode == 0
        assert ours.stdout == theirs.stdout and 'usage:' in ours.stdout
    bad = subprocess.run([ROS2, 'bag', 'convert'], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and bad.stderr.startswith("ros2 bag: error: unknown or missing verb 'convert'")


# ----------------------------------------------------------------------------- graph


def readme_flight() -> tuple[list[list[str]], list[list[str]]]:
    """The `./launch` and `./ros2` command lines of README's "The flight with ./ros2" subsection."""
    readme = (ROOT / 'README.md').read_text(encoding='utf-8')
    section = readme.split('### The flight with `./ros2`', 1)[1].split('\n## ', 1)[0]
    blocks = re.findall(r'```bash\n(.*?)```', section, re.S)
    lines = [shlex.split(line) for block in blocks for line in block.splitlines() if line.strip()]
    return [c for c in lines if c[0] == './launch'], [c for c in lines if c[0] == './ros2']


@pytest.mark.ros
@pytest.mark.timeout(180)
def test_readme_flight_with_ros2_commands_as_written(launcher, probe, ros_env):
    from sensor_msgs.msg import Range

    starts, commands = readme_flight()
    assert [c[1:] for c in starts] == [['adaptive_nav_bringup', 'drone_sim.launch.yaml']]
    assert [c[1:3] for c in commands] == [
        ['topic', 'pub'],
        ['topic', 'pub'],
        ['topic', 'echo'],
        ['param', 'set'],
        ['param', 'get'],
        ['topic', 'pub'],
    ]
    for start in starts:
        launcher.spawn([str(ROOT / 'launch'), *start[1:]], label='launch')
    heights = probe.subscribe(Range, '/ardrone/sonar_height')
    heights.wait(1, timeout=30)
    probe.wait_until(
        lambda: '/ardrone/altitude_controller' in ros2(ros_env, 'node', 'list').stdout,
        60,
        'altitude_controller discovered',
    )

    def run(command):
        result = ros2(ros_env, *command[1:])
        assert result.returncode == 0, f'{shlex.join(command)}: {result.stderr}'
        return result.stdout

    takeoff, setpoint, echo, param_set, param_get, land = commands
    out = run(takeoff)  # the simulator subscribed already; --once waits for it all the same
    assert 'publishing #1: std_msgs.msg.Empty()' in out
    heights.wait(1, timeout=30, predicate=lambda m: m.range > 0.9)
    run(setpoint)
    heights.wait(1, timeout=60, predicate=lambda m: abs(m.range - 1.5) < 0.05)
    printed = run(echo).splitlines()
    assert printed[1] == '---' and abs(float(printed[0]) - 1.5) < 0.1, printed
    assert run(param_set).strip() == 'Set parameter successful'
    assert run(param_get).strip() == 'String value is: pv_mrac'
    run(land)
    heights.clear()
    heights.wait(1, timeout=60, predicate=lambda m: m.range < 0.1)


@pytest.mark.ros
@pytest.mark.timeout(200)
def test_verbs_against_the_simulator_and_controller(launcher, probe, ros_env):
    import yaml
    from sensor_msgs.msg import Range

    launcher.launch('adaptive_nav_bringup', 'drone_sim.launch.yaml')  # the drone under /ardrone
    probe.wait_for_topic(Range, '/ardrone/sonar_height', timeout=30)
    probe.wait_until(lambda: '/ardrone/altitude_setpoint' in probe.topic_names(), 30, 'controller up')
    probe.wait_until(
        lambda: [e.node_name for e in probe.node.get_subscriptions_info_by_topic('/ardrone/cmd_vel')] == ['quad_sim'],
        30,
        'the simulator subscribing cmd_vel',
    )

    # A fresh ./ros2 participant sees the whole graph at once (the harness's discovery profile):
    # no settle time beyond the verbs' default and no re-runs.
    topics = ros2(ros_env, 'topic', 'list', '-t').stdout.splitlines()
    assert '/ardrone/sonar_height [sensor_msgs/msg/Range]' in topics
    assert '/ardrone/cmd_vel [geometry_msgs/msg/Twist]' in topics
    assert topics == sorted(topics)

    info = ros2(ros_env, 'topic', 'info', '/ardrone/cmd_vel', '-v').stdout
    assert info.startswith(
        'Type: geometry_msgs/msg/Twist\n\nPublisher count: 1\n\nNode name: altitude_controller\n'
        'Node namespace: /ardrone\nTopic type: geometry_msgs/msg/Twist\n'
    )
    assert 'Endpoint type: SUBSCRIPTION' in info and '  Reliability: BEST_EFFORT' in info  # the simulator's
    expected_info = 'Type: geometry_msgs/msg/Twist\nPublisher count: 1\nSubscription count: 1\n'
    assert ros2(ros_env, 'topic', 'info', '/ardrone/cmd_vel').stdout == expected_info

    node_info = ros2(ros_env, 'node', 'info', '/ardrone/altitude_controller').stdout
    assert node_info.startswith(
        '/ardrone/altitude_controller\n  Subscribers:\n    /ardrone/altitude_setpoint: std_msgs/msg/Float64\n'
    )
    assert '  Publishers:\n' in node_info and '    /ardrone/cmd_vel: geometry_msgs/msg/Twist\n' in node_info
    assert '    /ardrone/altitude_controller/set_parameters: rcl_interfaces/srv/SetParameters\n' in node_info

    names = ros2(ros_env, 'param', 'list', '/ardrone/altitude_controller').stdout.splitlines()
    assert '  pv.kp' in names and '  controller' in names and names == sorted(names)
    describe = ros2(ros_env, 'param', 'describe', '/ardrone/altitude_controller', 'pv.kp').stdout.splitlines()
    assert describe[:2] == ['Parameter name: pv.kp', '  Type: double']
    assert '  Constraints:' in describe and '    Min value: 0.0' in describe

    # param set changes the running controller: a gain outside its range is refused by the node.
    assert (
        ros2(ros_env, 'param', 'set', '/ardrone/altitude_controller', 'pv.kp', '2.5').stdout.strip()
        == 'Set parameter successful'
    )
    got = ros2(ros_env, 'param', 'get', '/ardrone/altitude_controller', 'pv.kp')
    assert got.stdout.strip() == 'Double value is: 2.5'
    refused = ros2(ros_env, 'param', 'set', '/ardrone/altitude_controller', 'controller', 'bogus')
    assert refused.returncode == 1 and refused.stderr.startswith('ros2 param set: Set parameter failed: ')
    dump = ros2(ros_env, 'param', 'dump', '/ardrone/altitude_controller').stdout
    dumped = yaml.safe_load(dump)['/ardrone/altitude_controller']['ros__parameters']
    assert dumped['pv']['kp'] == 2.5 and dumped['controller'] == 'pv'

    service = '/ardrone/altitude_controller/get_parameters'
    services = ros2(ros_env, 'service', 'list', '-t').stdout.splitlines()
    assert services == sorted(services) and not [s for s in services if '/_' in s]
    assert f'{service} [rcl_interfaces/srv/GetParameters]' in services
    call = ros2(ros_env, 'service', 'call', service, 'rcl_interfaces/srv/GetParameters', '{names: [controller]}')
    assert call.returncode == 0, call.stderr
    assert (
        "requester: making request: rcl_interfaces.srv.GetParameters_Request(names=['controller'])\n\nresponse:\n"
    ) in call.stdout
    assert "string_value='pv'" in call.stdout
    # the project's services (ardrone_autonomy's names and fields) answer ./ros2 service call
    led = ros2(
        ros_env,
        'service',
        'call',
        '/ardrone/setledanimation',
        'adaptive_nav_interfaces/srv/LedAnim',
        '{type: 1, freq: 2.0, duration: 3}',
    )
    assert led.returncode == 0 and 'adaptive_nav_interfaces.srv.LedAnim_Response(result=True)' in led.stdout, led
    bad_led = ros2(
        ros_env, 'service', 'call', '/ardrone/setledanimation', 'adaptive_nav_interfaces/srv/LedAnim', '{type: 42}'
    )
    assert 'LedAnim_Response(result=False)' in bad_led.stdout, bad_led
    trim = ros2(ros_env, 'service', 'call', '/ardrone/flattrim', 'std_srvs/srv/Empty')
    assert trim.returncode == 0 and 'std_srvs.srv.Empty_Response()' in trim.stdout, trim

    # topic pub --times N: the simulator takes off (one Empty); echo --once then sees it hovering.
    pub = ros2(ros_env, 'topic', 'pub', '--times', '2', '--rate', '5', '/ardrone/takeoff', 'std_msgs/msg/Empty')
    assert pub.stdout.count('publishing #') == 2, pub.stdout
    probe.wait_for_topic(Range, '/ardrone/sonar_height', timeout=30, predicate=lambda m: m.range > 0.9)

    hz = launcher.spawn([ROS2, 'topic', 'hz', '/ardrone/sonar_height'], label='ros2 topic hz')
    match = hz.wait_for_output(r'average rate: (\d+\.\d+)', timeout=30)
    hz.wait_for_output(r'^\tmin: \d+\.\d{3}s max: \d+\.\d{3}s std dev: \d+\.\d{5}s window: \d+$', timeout=10)
    hz.send_signal(signal.SIGINT)
    assert hz.wait_for_exit(10) == 0
    assert 5.0 < float(match.group(1)) < 100.0

    # Bad input: one line starting with the verb, exit 1.
    for args, message in [
        (
            ('topic', 'echo', '/nope', '--timeout', '1'),
            "ros2 topic echo: topic '/nope' does not appear to be published yet",
        ),
        (('topic', 'info', '/nope'), "ros2 topic info: Unknown topic '/nope'"),
        (('node', 'info', '/nope'), "ros2 node info: Unable to find node '/nope'"),
        (('topic', 'echo', '/ardrone/sonar_height', '--field', 'rng'), "ros2 topic echo: Invalid field 'rng'"),
        (('topic', 'pub', '/x', 'std_msgs/msg/Float64', '{data: [}'), 'ros2 topic pub: malformed YAML'),
        (('topic', 'pub', '/x', 'std_msgs/msg/Flaot64', '{}'), "ros2 topic pub: the passed msg type"),
        (
            ('service', 'call', service, 'rcl_interfaces/srv/GetParameters', '{nams: [a]}'),
            "ros2 service call: rcl_interfaces/srv/GetParameters_Request has no field 'nams'",
        ),
    ]:
        result = ros2(ros_env, *args)
        assert (
            result.returncode == 1
            and result.stderr.startswith(message)
            and len(result.stderr.strip().splitlines()) == 1
        ), (args, result.stderr)


#: An action server in its own process: test_msgs' Fibonacci, one feedback per new term.
FIBONACCI_SERVER = """
import time
import rclpy
from rclpy.action import ActionServer
from rclpy.executors import ExternalShutdownException
from test_msgs.action import Fibonacci

def execute(goal_handle):
    sequence = [0, 1]
    for _ in range(goal_handle.request.order - 1):
        sequence.append(sequence[-1] + sequence[-2])
        goal_handle.publish_feedback(Fibonacci.Feedback(sequence=sequence))
        time.sleep(0.3)  # a server that takes time per term, as the tutorial's does
    goal_handle.succeed()
    return Fibonacci.Result(sequence=sequence)

rclpy.init()
node = rclpy.create_node('fibonacci_server')
server = ActionServer(node, Fibonacci, '/fibonacci', execute)
print('fibonacci server ready', flush=True)
try:
    rclpy.spin(node)
except (KeyboardInterrupt, ExternalShutdownException):
    pass
"""


@pytest.mark.ros
@pytest.mark.timeout(120)
def test_echo_matches_best_effort_and_latched_publishers_and_send_goal_feedback(launcher, probe, ros_env):
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String
    from test_msgs.msg import Arrays

    latched = probe.publisher(
        String,
        '/latched',
        QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL),
    )
    latched.publish(String(data='published before anyone listened'))
    best_effort = probe.publisher(
        Arrays, '/best_effort', QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT)
    )
    probe.node.create_timer(0.1, lambda: best_effort.publish(Arrays(uint8_values=[1, 2, 3])))

    server = launcher.spawn([sys.executable, '-c', FIBONACCI_SERVER], label='fibonacci_server')
    server.wait_for_output('fibonacci server ready', timeout=30)

    echoed = ros2(ros_env, 'topic', 'echo', '/latched', '--once', '--timeout', '20')
    assert echoed.returncode == 0 and echoed.stdout == 'data: published before anyone listened\n---\n', echoed
    arrays = ros2(ros_env, 'topic', 'echo', '/best_effort', '--once', '--field', 'uint8_values', '--timeout', '20')
    assert arrays.returncode == 0 and arrays.stdout == '- 1\n- 2\n- 3\n---\n', arrays
    # A reliable subscription would never match the best-effort publisher: nothing arrives.
    forced = ros2(ros_env, 'topic', 'echo', '/best_effort', '--once', '--qos-reliability', 'reliable', '--timeout', '2')
    assert forced.returncode == 1 and 'no message' in forced.stderr

    listed = ros2(ros_env, 'action', 'list', '-t').stdout.splitlines()
    assert listed == ['/fibonacci [test_msgs/action/Fibonacci]']
    goal = ros2(ros_env, 'action', 'send_goal', '/fibonacci', 'test_msgs/action/Fibonacci', '{order: 5}', '--feedback')
    assert goal.returncode == 0, goal.stderr
    out = goal.stdout
    assert 'Sending goal:\n     order: 5\n' in out
    assert re.search(r'Goal accepted with ID: [0-9a-f]{32}\n', out)
    # Feedback is a volatile topic: one sent before the client's subscription matched is lost,
    # as with ros2cli; the later ones (0.3 s apart) arrive, the last one with every term.
    feedback = re.findall(r'Feedback:\n    sequence:\n((?:- \d+\n)+)', out)
    assert len(feedback) >= 2, out
    assert feedback[-1] == '- 0\n- 1\n- 1\n- 2\n- 3\n- 5\n'
    assert 'Result:\n    sequence:\n- 0\n- 1\n- 1\n- 2\n- 3\n- 5\n' in out
    assert out.rstrip().endswith('Goal finished with status: SUCCEEDED')
