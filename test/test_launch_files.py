"""The launch files of adaptive_nav_bringup and ``./launch`` (tools/yaml_launch).

* Every shipped file passes the strict reader of Jazzy's YAML launch schema, so it loads unchanged
  in stock ``ros2 launch``; the reader itself refuses what launch_yaml refuses.
* Parameter values are typed as launch_ros types them (the frontends' gotchas).
* ``--show-args`` lists a file's arguments as ``ros2 launch -s`` does; bad input is one line, exit 2.
* Each file runs with ``./launch``: every node comes up with its namespace, parameters (read back
  through the parameter services) and remaps, and SIGINT stops them all with exit 0. The real-robot
  files run only against an emulator on 127.0.0.1 started by the test.
"""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from ros_harness import free_port

from tools.yaml_launch import document, schema
from tools.yaml_launch.cli import show_args
from tools.yaml_launch.interpreter import param_value

ROOT = Path(__file__).resolve().parents[1]

LAUNCH = str(ROOT / 'launch')
SOURCE_DIR = ROOT / 'ros_ws' / 'src' / 'adaptive_nav_bringup' / 'launch'
SHIPPED = sorted(SOURCE_DIR.glob('*.launch.yaml'))
EXPECTED_FILES = {
    'drone_sim',
    'drone_emulated',
    'drone_real',
    'x80sv_sim',
    'x80sv_emulated',
    'x80sv_real',
    'mission_demo',
}
PRIVATE = re.compile(r'\b(10|192\.168|172\.(1[6-9]|2\d|3[01]))\.\d+\.\d+')


# --- the strict reader --------------------------------------------------------------------------


def test_every_expected_launch_file_is_shipped_and_installed():
    assert {p.name[: -len('.launch.yaml')] for p in SHIPPED} == EXPECTED_FILES
    installed = ROOT / 'ros_ws' / 'install' / 'share' / 'adaptive_nav_bringup' / 'launch'
    assert {p.name for p in installed.glob('*.launch.yaml')} == {p.name for p in SHIPPED}


def _walk(entities):
    for entity in entities:
        yield entity
        for subs in entity.subs.values():
            yield from _walk(subs)
        yield from _walk(entity.children)


@pytest.mark.parametrize('path', SHIPPED, ids=lambda p: p.name)
def test_shipped_file_passes_the_strict_jazzy_schema(path):
    entities = document.read_file(path)
    tags = {e.tag for e in _walk(entities)}
    assert tags <= set(schema.ACTIONS) | {'param', 'remap', 'env', 'arg', 'choice', 'keep'}
    for entity in _walk(entities):
        if entity.tag == 'param' and 'value' in entity.attrs:
            value = entity.attrs['value']
            # a quoted literal stays a string in stock launch: only names/addresses may be one here
            if isinstance(value, str) and '$(' not in value:
                assert not re.fullmatch(r'[-+.\d]+', value) or value.count('.') == 3, (path, entity.line, value)


def _reject(tmp_path, body: str) -> str:
    path = tmp_path / 'bad.launch.yaml'
    path.write_text(body)
    with pytest.raises(document.LaunchError) as info:
        document.read_file(path)
    return str(info.value)


@pytest.mark.parametrize(
    'body, line, words',
    [
        ('launch:\n- node: {pkg: a, exec: b}\n- nodes: {pkg: a}\n', 3, "unknown tag 'nodes'"),
        ('launch:\n- node:\n    pkg: a\n    exec: b\n    namespce: x\n', 5, "unknown attribute 'namespce'"),
        ('launch:\n- arg: {name: n, default: 5}\n', 2, "expects 'str', got int"),  # gotcha 1: no coercion
        ('launch:\n- arg: {name: n, if: "1", unless: "0"}\n', 2, "'if' and 'unless'"),
        ('launch:\n- node:\n    exec: b\n    param: [{name: x, from: f}]\n', 4, "either 'from'"),
        (
            'launch:\n- node:\n    exec: b\n    param: [{name: x, value: 1, type: double}]\n',
            4,
            "unknown parameter type",
        ),
        ('launch:\n- remap: {from: a, to: b}\n', 2, "unknown tag 'remap'"),
        ('launch:\n- node: {exec: b, remap: [{from: a}]}\n', 2, "needs the attribute(s) to"),
        ('launch:\n- timer: {period: 2}\n', 2, "expects 'float', got int"),
        ('node: {exec: b}\n', 1, "root key 'launch'"),
    ],
)
def test_strict_reader_refuses_what_launch_yaml_refuses(tmp_path, body, line, words):
    message = _reject(tmp_path, body)
    assert message.startswith(f'{tmp_path / "bad.launch.yaml"}:{line}: '), message
    assert words in message


# --- typing of parameter values -------------------------------------------------------------------


def _typed(value, value_type=None, configuration='10'):
    return param_value(value, value_type, lambda text: text.replace('$(var x)', configuration))


def test_parameter_values_are_typed_as_stock_launch_types_them():
    assert _typed('0.37') == '0.37'  # quoted literal: a string
    assert _typed(0.37) == 0.37 and _typed(5) == 5 and _typed(True) is True
    assert _typed('$(var x)', configuration='10') == 10  # substituted: re-read as YAML
    assert isinstance(_typed('$(var x)', configuration='10.0'), float)
    assert _typed('$(var x)', configuration='on') is True
    assert _typed('$(var x)', configuration='1e3') == '1e3'  # PyYAML 1.1: a string
    assert _typed('$(var x)', configuration='127.0.0.1') == '127.0.0.1'
    assert _typed('$(var x)', configuration='') == ''
    assert _typed('[0.0, $(var x)]', configuration='0.1') == [0.0, 0.1]
    for refused in ('1',):
        with pytest.raises(ValueError, match='one type'):
            _typed('[0.0, $(var x)]', configuration=refused)
    for refused in ('{a: 1}', 'null', '[1, [2]]'):
        with pytest.raises(ValueError):
            _typed('$(var x)', configuration=refused)
    with pytest.raises(ValueError, match='one type'):
        _typed([1, 2.5])


def test_a_parameter_type_coerces_substitutions_but_not_literals():
    assert _typed('$(var x)', 'float', configuration='0') == 0.0
    assert isinstance(_typed('$(var x)', 'float', configuration='0'), float)
    assert _typed('$(var x)', 'str', configuration='10') == '10'
    assert _typed('$(var x)', 'int', configuration='5556') == 5556
    assert _typed('$(var x)', 'bool', configuration='1') is True
    assert _typed('$(var x)', 'bool', configuration='yes') is True
    assert _typed('$(var x)', 'yaml', configuration='2') == 2
    assert _typed('[0.0, $(var x)]', 'list_of_float', configuration='0.1') == [0.0, 0.1]
    for value, value_type, configuration in (
        ('$(var x)', 'int', '0.5'),
        ('$(var x)', 'bool', 'maybe'),
        ('[0.0, $(var x)]', 'list_of_float', '1'),
        ('0.37', 'float', ''),
        (5, 'float', ''),
        ([1, 2], 'float', ''),
    ):
        with pytest.raises(ValueError):
            _typed(value, value_type, configuration)


# --- command line ---------------------------------------------------------------------------------


def _launch(*args, cwd=None, timeout=60) -> subprocess.CompletedProcess:
    return subprocess.run([LAUNCH, *args], capture_output=True, text=True, timeout=timeout, cwd=cwd)


def test_show_args_lists_the_arguments_as_ros2_launch_does():
    result = _launch('--show-args', 'adaptive_nav_bringup', 'drone_sim.launch.yaml')
    assert result.returncode == 0, result.stderr
    text = result.stdout
    assert text.startswith("Arguments (pass arguments as '<name>:=<value>'):\n\n    'namespace':\n")
    assert (
        "    'controller':\n        altitude control law: p, pd, pv, lqr, mrac, pd_mrac, pv_mrac, piv, l1\n"
        "        (default: 'pv')\n" in text
    )
    assert "        (default: AnonName('rosbag2_drone_sim'))" in text
    names = re.findall(r"^    '(\w+)':$", text, re.M)
    assert names == [
        'namespace',
        'controller',
        'model',
        'use_sim_time',
        'delay',
        'payload',
        'noise',
        'seed',
        'control_vz_max',
        'frame_prefix',
        'record',
        'bag',
    ]
    assert _launch('-s', str(SOURCE_DIR / 'drone_sim.launch.yaml')).stdout == text
    # substitutions in a default are shown, not evaluated
    assert "(default: FindPackageShare(pkg='x80sv_driver') + '/worlds/box_arena.yaml')" in show_args(
        SOURCE_DIR / 'x80sv_emulated.launch.yaml'
    )


def test_show_args_of_a_file_without_arguments(tmp_path):
    path = tmp_path / 'plain.launch.yaml'
    path.write_text('launch:\n- log: {message: hi}\n')
    assert show_args(path) == "Arguments (pass arguments as '<name>:=<value>'):\n\n  No arguments.\n"


@pytest.mark.parametrize(
    'body, args, line, words',
    [
        (
            'launch:\n- arg: {name: a, default: "1"}\n- let: {name: b, value: "$(vra a)"}\n',
            [],
            3,
            "unknown substitution '$(vra)'",
        ),
        ('launch:\n- arg: {name: a, default: "1"}\n', ['b:=2'], None, "unknown argument(s) 'b'"),
        ('launch:\n- arg: {name: a}\n', [], 2, "required argument 'a' not given"),
        ('launch:\n- let: {name: b, value: "$(var a)"}\n', [], 2, "launch configuration 'a' is not set"),
        ('launch:\n- log: {message: hi, if: maybe}\n', [], 2, "condition 'if' must be true/false/1/0"),
        ('launch:\n- node: {pkg: no_such_pkg, exec: x}\n', [], 2, "package 'no_such_pkg' not found"),
        ('launch:\n- timer: {period: 1.0, children: []}\n', [], 2, 'not supported by ./launch'),
        ('launch:\n- let: {name: b, value: "$(eval 1)"}\n', [], 2, "'$(eval)' is not supported by ./launch"),
        ('launch:\n- node: {pkg: quad_sim, exec: quad_sim_node, nam: x}\n', [], 2, "unknown attribute 'nam'"),
    ],
)
def test_bad_input_is_one_line_naming_file_and_line_exit_2(tmp_path, body, args, line, words):
    path = tmp_path / 'bad.launch.yaml'
    path.write_text(body)
    result = _launch(str(path), *args)
    assert result.returncode == 2
    assert result.stdout == ''
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith(f'error: {path}:' + (f'{line}: ' if line else ' ')), lines[0]
    assert words in lines[0]


def test_unknown_launch_file_names_the_shipped_ones():
    result = _launch('adaptive_nav_bringup', 'drone.launch.yaml')
    assert result.returncode == 2 and 'drone_sim.launch.yaml' in result.stderr
    assert len(result.stderr.splitlines()) == 1


def test_a_failing_process_makes_launch_exit_non_zero(tmp_path):
    path = tmp_path / 'fail.launch.yaml'
    path.write_text('launch:\n- node: {exec: "false"}\n- node: {exec: "true"}\n')
    result = _launch(str(path))
    assert result.returncode == 1
    assert '[ERROR] [false-1]: process has died' in result.stdout
    assert '[INFO] [true-1]: process has finished cleanly' in result.stdout


# --- the graphs -----------------------------------------------------------------------------------

DOUBLE, INTEGER, STRING, DOUBLE_ARRAY = 3, 2, 4, 8
STARTUP_S: dict[str, float] = {}


def run_launch_file(
    launcher,
    probe,
    tmp_path,
    file_name: str,
    args: list[str],
    nodes: dict,
    outputs: tuple = (),
    subscribers: dict | None = None,
    peer_later=None,
):
    """Start ``./launch adaptive_nav_bringup file_name args``, wait until exactly ``nodes``
    ({'/ns/name': {param: (type, value)}}) are in the graph with those parameters, the emulator
    ``outputs`` (regexes) have been printed and ``subscribers`` ({topic: node name}) subscribe;
    then SIGINT it and require exit 0 with every process finished cleanly. ``peer_later()`` runs
    once the nodes are up (an emulator started after its driver). Returns the launch output."""
    for arg in args:
        assert not PRIVATE.search(arg), f'a test never sends to a private-range address: {arg}'
    start = time.monotonic()
    proc = launcher.spawn(
        [LAUNCH, 'adaptive_nav_bringup', file_name, *args],
        label=file_name,
        env={'ROS_LOG_DIR': str(tmp_path / 'log')},
        cwd=str(tmp_path),
    )

    def graph():
        return {f"{ns.rstrip('/')}/{name}" for name, ns in probe.node.get_node_names_and_namespaces()} - {
            '/harness_probe'
        }

    probe.wait_until(
        lambda: set(nodes) <= graph() or proc.returncode is not None,
        90,
        f'nodes {sorted(nodes)} (graph: {sorted(graph())})',
    )
    assert proc.returncode is None, f'./launch exited early:\n{proc.output}'
    for node, expected in nodes.items():
        assert probe.get_parameters(node, list(expected), timeout=30.0) == expected, node
    if peer_later is not None:
        peer_later()
    for pattern in outputs:
        proc.wait_for_output(pattern, timeout=60)
    for topic, node_name in (subscribers or {}).items():
        probe.wait_for_subscriber_node(topic, node_name, timeout=30)
    STARTUP_S[file_name] = time.monotonic() - start
    print(f'\nstart-up {file_name}: {STARTUP_S[file_name]:.1f} s to all nodes ready')
    assert graph() == set(nodes), f'unexpected nodes: {sorted(graph() - set(nodes))}'
    proc.send_signal(signal.SIGINT)
    assert proc.wait_for_exit(timeout=40) == 0, proc.output
    labels = re.findall(r'^\[INFO\] \[([\w.-]+)\]: process started', proc.output, re.M)
    finished = re.findall(r'^\[INFO\] \[([\w.-]+)\]: process has finished cleanly', proc.output, re.M)
    assert labels and sorted(labels) == sorted(finished), proc.output
    return proc.output


CONTROLLER = '/ardrone/altitude_controller'


@pytest.mark.ros
@pytest.mark.slow
def test_drone_sim(launcher, probe, tmp_path):
    bag = tmp_path / 'flight_bag'
    out = run_launch_file(
        launcher,
        probe,
        tmp_path,
        'drone_sim.launch.yaml',
        ['namespace:=drone1', 'controller:=pv_mrac', 'delay:=0.37', 'payload:=0.1', 'record:=true', f'bag:={bag}'],
        {
            '/drone1/quad_sim': {
                'actuator_delay': (DOUBLE, 0.37),
                'noise_std': (DOUBLE, 0.0),
                'payload_schedule': (DOUBLE_ARRAY, [0.0, 0.1]),
            },
            '/drone1/altitude_controller': {'controller': (STRING, 'pv_mrac'), 'sample_time': (DOUBLE, 0.065)},
            '/mcap_bag_recorder': {},
        },
        subscribers={'/drone1/altitude_setpoint': 'altitude_controller'},
    )
    assert '[quad_sim_node-1] ' in out and '[altitude_controller-1] ' in out and '[record-1] ' in out
    assert (bag / 'metadata.yaml').is_file()


@pytest.mark.ros
@pytest.mark.slow
def test_drone_emulated(launcher, probe, tmp_path):
    ports = {name: free_port() for name in ('at_port', 'navdata_port', 'video_port', 'control_port')}
    run_launch_file(
        launcher,
        probe,
        tmp_path,
        'drone_emulated.launch.yaml',
        [f'{k}:={v}' for k, v in ports.items()] + ['controller:=pd'],
        {
            '/ardrone/ardrone_driver': {
                'drone_ip': (STRING, '127.0.0.1'),
                'at_port': (INTEGER, ports['at_port']),
                'navdata_port': (INTEGER, ports['navdata_port']),
                'control_vz_max': (DOUBLE, 1.0),
            },
            CONTROLLER: {'controller': (STRING, 'pd'), 'control_vz_max': (DOUBLE, 1.0)},
        },
        outputs=(
            rf'ardrone_emulator-1\] ardrone_emulator ready on 127\.0\.0\.1: at={ports["at_port"]} '
            rf'navdata={ports["navdata_port"]}',
            r'ardrone_driver_node-1\] .*navdata link up',
        ),
    )


@pytest.mark.ros
@pytest.mark.slow
def test_drone_real_against_an_emulator_started_after_it(launcher, probe, tmp_path):
    """drone_real on loopback ports, and the emulator behind them only once the driver is up: the
    driver copes with a drone that appears later (stock launch starts everything at once)."""
    ports = {name: free_port() for name in ('at', 'navdata', 'video', 'control')}

    def start_emulator():
        launcher.run(
            'ardrone_driver',
            'ardrone_emulator',
            *[a for name, port in ports.items() for a in (f'--{name}-port', str(port))],
            '--quiet',
            label='ardrone_emulator',
        ).wait_for_output('ready on 127.0.0.1', timeout=30)

    run_launch_file(
        launcher,
        probe,
        tmp_path,
        'drone_real.launch.yaml',
        ['drone_ip:=127.0.0.1', f'at_port:={ports["at"]}', f'navdata_port:={ports["navdata"]}'],
        {
            '/ardrone/ardrone_driver': {
                'drone_ip': (STRING, '127.0.0.1'),
                'at_port': (INTEGER, ports['at']),
                'navdata_port': (INTEGER, ports['navdata']),
                'control_vz_max': (DOUBLE, 0.7),
            },
            CONTROLLER: {'controller': (STRING, 'pv')},
        },
        outputs=(r'ardrone_driver_node-1\] .*navdata link up',),
        peer_later=start_emulator,
    )


GOAL_REMAP = {'/goal_pose': 'nav_fsm'}


@pytest.mark.ros
@pytest.mark.slow
def test_x80sv_sim(launcher, probe, tmp_path):
    run_launch_file(
        launcher,
        probe,
        tmp_path,
        'x80sv_sim.launch.yaml',
        ['world:=office_room', 'delay:=0.1', 'goal_topic:=/goal_pose'],
        {
            '/x80sv/unicycle_sim': {
                'world': (STRING, 'office_room'),
                'actuator_delay': (DOUBLE, 0.1),
                'robot.wheel_radius': (DOUBLE, 0.085),
            },
            '/x80sv/nav_fsm': {'robot.wheel_separation': (DOUBLE, 0.283)},
        },
        subscribers=GOAL_REMAP,
    )


@pytest.mark.ros
@pytest.mark.slow
def test_x80sv_emulated(launcher, probe, tmp_path):
    port = free_port()
    run_launch_file(
        launcher,
        probe,
        tmp_path,
        'x80sv_emulated.launch.yaml',
        [f'robot_port:={port}', 'namespace:=robot2'],
        {
            '/robot2/x80sv_driver': {
                'robot_ip': (STRING, '127.0.0.1'),
                'robot_port': (INTEGER, port),
                'cmd_vel_timeout': (DOUBLE, 0.5),
            },
            '/robot2/nav_fsm': {'robot.wheel_radius': (DOUBLE, 0.085)},
        },
        outputs=(
            rf'x80sv_emulator-1\] x80sv_emulator ready on 127\.0\.0\.1:{port}',
            r'x80sv_driver_node-1\] .*link to the robot is up',
        ),
        subscribers={'/robot2/goal_pose': 'nav_fsm'},
    )


@pytest.mark.ros
@pytest.mark.slow
def test_x80sv_real_against_an_emulator_started_after_it(launcher, probe, tmp_path):
    """x80sv_real on a loopback port, the emulator behind it started once the driver is up."""
    port = free_port()

    def start_emulator():
        launcher.run('x80sv_driver', 'x80sv_emulator', '--port', str(port), label='x80sv_emulator').wait_for_output(
            r'ready on 127\.0\.0\.1', timeout=30
        )

    run_launch_file(
        launcher,
        probe,
        tmp_path,
        'x80sv_real.launch.yaml',
        ['robot_ip:=127.0.0.1', f'robot_port:={port}', 'goal_topic:=/goal_pose'],
        {
            '/x80sv/x80sv_driver': {'robot_ip': (STRING, '127.0.0.1'), 'robot_port': (INTEGER, port)},
            '/x80sv/nav_fsm': {'robot.wheel_radius': (DOUBLE, 0.085)},
        },
        outputs=(r'x80sv_driver_node-1\] .*link to the robot is up',),
        subscribers=GOAL_REMAP,
        peer_later=start_emulator,
    )


@pytest.mark.ros
@pytest.mark.slow
def test_mission_demo(launcher, probe, tmp_path):
    nodes = {}
    for name in ('pv', 'pv_mrac'):
        nodes[f'/{name}/quad_sim'] = {
            'actuator_delay': (DOUBLE, 0.37),
            'noise_std': (DOUBLE, 0.002),
            'frame_prefix': (STRING, f'{name}/'),
        }
        nodes[f'/{name}/altitude_controller'] = {'controller': (STRING, name)}
    out = run_launch_file(launcher, probe, tmp_path, 'mission_demo.launch.yaml', [], nodes)
    assert '[quad_sim_node-2] ' in out and '[altitude_controller-2] ' in out


def test_ctrl_c_escalates_sigint_sigterm_sigkill_on_launch_timeouts(tmp_path):
    """A process that ignores SIGINT gets SIGTERM after its sigterm_timeout; one that also ignores
    SIGTERM gets SIGKILL after its sigkill_timeout; ./launch then exits 1 (processes failed)."""
    stubborn = tmp_path / 'stubborn.py'
    stubborn.write_text(
        'import signal, sys, time\n'
        'for name in sys.argv[1:]:\n'
        '    signal.signal(getattr(signal, name), signal.SIG_IGN)\n'
        'print("ignoring", *sys.argv[1:], flush=True)\n'
        'time.sleep(60)\n'
    )
    path = tmp_path / 'stubborn.launch.yaml'
    path.write_text(
        f'launch:\n'
        f'- executable: {{cmd: "{sys.executable} {stubborn} SIGINT", name: term, output: screen,'
        f' sigterm_timeout: "0.5"}}\n'
        f'- executable: {{cmd: "{sys.executable} {stubborn} SIGINT SIGTERM", name: kill,'
        f' output: screen, sigterm_timeout: "0.5", sigkill_timeout: 0.5}}\n'
    )
    proc = subprocess.Popen([LAUNCH, str(path)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    seen = []
    for line in proc.stdout:
        seen.append(line)
        if sum('ignoring' in s for s in seen) == 2:
            break
    start = time.monotonic()
    proc.send_signal(signal.SIGINT)
    out = ''.join(seen) + proc.communicate(timeout=30)[0]
    assert proc.returncode == 1, out
    assert time.monotonic() - start < 20
    for label, signals in (('term-1', ('SIGINT', 'SIGTERM')), ('kill-1', ('SIGINT', 'SIGTERM', 'SIGKILL'))):
        sent = re.findall(rf"\[INFO\] \[{label}\]: sending signal '(\w+)'", out)
        assert tuple(sent) == signals, out
    assert "[ERROR] [term-1]: process has died" in out and 'exit code -15' in out and 'exit code -9' in out
