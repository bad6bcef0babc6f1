"""The declarative parameter mechanism: one table → descriptors, start-up and run-time checks, --help;
the table as data (a node_specs YAML file), strictly validated."""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import pytest
import rclpy
from rclpy.parameter import Parameter

from robot_common.node_runtime import run_node
from robot_common.parameters import (
    NodeSpec,
    ParameterSpecError,
    ParamSpec,
    TopicSpec,
    load_spec_table,
    node_spec_from_yaml,
    spec_path,
    spec_table_from_yaml,
    type_of,
    wants_help,
)

SPEC = NodeSpec(
    executable='demo_node',
    node_name='demo',
    description='A node for the tests of the mechanism.',
    parameters=(
        ParamSpec('actuator_delay', 0.0, 'added transport delay', low=0.0, high=2.0, unit='s'),
        ParamSpec('controller', 'pv', 'control law', choices=('pv', 'pv_mrac')),
        ParamSpec('robot_port', 10001, 'UDP port', low=1, high=65535, read_only=True),
        ParamSpec('gains', [1.0, 0.5], 'controller gains', low=0.0),
        ParamSpec('enabled', True, 'switch'),
    ),
    topics=(
        TopicSpec('cmd_vel', 'geometry_msgs/msg/Twist', 'sub', 'command', 'velocity command'),
        TopicSpec('state', 'adaptive_nav_interfaces/msg/FlightState', 'pub', 'state', 'flight state'),
    ),
)


def test_types_come_from_the_defaults():
    assert [type_of(s.default) for s in SPEC.parameters] == ['double', 'string', 'int', 'double[]', 'bool']
    assert type_of([1, 2.5]) == 'double[]'
    with pytest.raises(TypeError):
        type_of([])
    with pytest.raises(TypeError):
        ParamSpec('name', 'x', 'a string has no range', low=0)
    with pytest.raises(ValueError, match='not allowed'):
        ParamSpec('rate', 0.0, 'a default outside its own range', low=1.0)
    with pytest.raises(ValueError, match='twice'):
        NodeSpec('x', 'x', 'dup', parameters=(ParamSpec('a', 1, 'a'), ParamSpec('a', 2, 'a')))
    with pytest.raises(KeyError, match='unknown QoS profile'):
        TopicSpec('odom', 'nav_msgs/msg/Odometry', 'pub', 'fast')


def test_problems_are_named():
    delay = SPEC['actuator_delay']
    assert delay.problem(0.5) is None
    assert 'above the maximum 2' in delay.problem(3.0)
    assert 'finite' in delay.problem(math.nan)
    assert "'lqr' is not one of pv, pv_mrac" in SPEC['controller'].problem('lqr')
    assert 'below the minimum 0' in SPEC['gains'].problem([1.0, -1.0])
    assert delay.coerce(1) == 1.0 and type(delay.coerce(1)) is float
    assert SPEC['gains'].coerce([1, 2]) == [1.0, 2.0]
    assert SPEC['robot_port'].coerce(5) == 5


def test_help_lists_every_parameter_and_endpoint():
    text = SPEC.help_text('demo_node')
    for needle in (
        'usage: demo_node',
        'actuator_delay  (double, default 0, [0, 2], s)',
        'one of pv, pv_mrac',
        "default 'pv'",
        'robot_port  (int, default 10001, [1, 65535], read-only)',
        'default [1, 0.5]',
        'default true',
        'subscribes:',
        'cmd_vel  geometry_msgs/msg/Twist  [best effort, volatile, depth 10]',
        'state  adaptive_nav_interfaces/msg/FlightState  [reliable, transient local, depth 1]',
        'exit status',
    ):
        assert needle in text, needle
    assert wants_help(['prog', '--help']) and wants_help(['prog', '-h', '--ros-args', '-p', 'a:=1'])
    assert not wants_help(['prog', '--ros-args', '-p', 'a:=1']) and not wants_help(['prog'])


def test_help_exits_0_without_creating_a_node(capsys):
    created = []
    code = run_node(lambda: created.append(1), args=['demo_node', '--help', '--ros-args', '-p', 'x:=1'], spec=SPEC)
    assert code == 0 and created == [] and not rclpy.ok()
    assert 'actuator_delay' in capsys.readouterr().out


@pytest.fixture
def make_node(ros_domain):
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain)
    created = []

    def make(overrides=(), on_change=None):
        node = rclpy.create_node(f'spec_test_{len(created)}', context=context, parameter_overrides=list(overrides))
        created.append(node)
        return node, SPEC.declare(node, on_change=on_change)

    yield make
    for node in created:
        node.destroy_node()
    rclpy.try_shutdown(context=context)


def test_declare_gives_descriptors_and_accepts_integer_literals_for_doubles(make_node):
    node, values = make_node([Parameter('actuator_delay', value=1), Parameter('gains', value=[2, 3])])
    assert values == {
        'actuator_delay': 1.0,
        'controller': 'pv',
        'robot_port': 10001,
        'gains': [2.0, 3.0],
        'enabled': True,
    }
    assert type(values['actuator_delay']) is float
    descriptor = node.describe_parameter('actuator_delay')
    assert descriptor.description == 'added transport delay [s]'
    assert descriptor.floating_point_range[0].to_value == 2.0
    assert node.describe_parameter('controller').additional_constraints == 'one of pv, pv_mrac'
    assert node.describe_parameter('robot_port').read_only
    # at run time, as `ros2 param set demo actuator_delay 1` sends it
    result = node.set_parameters([Parameter('actuator_delay', value=1)])[0]
    assert result.successful, result.reason
    assert node.get_parameter('actuator_delay').value == 1.0


def test_start_up_values_are_checked(make_node):
    with pytest.raises(ParameterSpecError, match="parameter controller: 'lqr' is not one of pv, pv_mrac"):
        make_node([Parameter('controller', value='lqr')])
    with pytest.raises(ParameterSpecError, match='parameter gains: -1 is below the minimum 0'):
        make_node([Parameter('gains', value=[1.0, -1.0])])


def test_run_time_changes_are_checked_then_handed_to_the_node(make_node):
    seen = []

    def on_change(parameters):
        seen.append([(p.name, p.value) for p in parameters])
        return 'gains are locked while flying' if any(p.name == 'gains' for p in parameters) else None

    node, _ = make_node(on_change=on_change)
    refused = node.set_parameters([Parameter('controller', value='lqr')])[0]
    assert not refused.successful and 'not one of pv, pv_mrac' in refused.reason
    assert not node.set_parameters([Parameter('actuator_delay', value=math.nan)])[0].successful
    assert not node.set_parameters([Parameter('robot_port', value=2)])[0].successful
    assert seen == []  # refused by the declarations before the node saw them
    assert node.set_parameters([Parameter('controller', value='pv_mrac')])[0].successful
    locked = node.set_parameters([Parameter('gains', value=[1.0, 1.0])])[0]
    assert not locked.successful and locked.reason == 'gains are locked while flying'
    assert seen == [[('controller', 'pv_mrac')], [('gains', [1.0, 1.0])]]
    assert node.get_parameter('controller').value == 'pv_mrac'


# ---------------------------------------------------------------------------- the table as data

GOOD = """\
executable: demo_node
node_name: demo
description: A node for the tests of the mechanism.
notes: Stop it with Ctrl-C.
parameters:
  actuator_delay:
    type: double
    default_value: 0            # an integer literal for a double, as -p actuator_delay:=0
    description: added transport delay
    validation:
      bounds<>: [0.0, 2.0]
    unit: s
  controller:
    type: string
    default_value: pv
    description: control law
    validation:
      one_of<>: [[pv, pv_mrac]]
  robot_port:
    type: int
    default_value: 10001
    description: UDP port
    validation:
      bounds<>: [1, 65535]
    read_only: true
  gains:
    type: double[]
    default_value: [1, 0.5]
    description: controller gains
    validation:
      lower_element_bounds<>: [0.0]
  enabled: {type: bool, default_value: true, description: switch}
  lqr.design_model: {type: string, default_value: double_integrator, description: a dotted name stays dotted}
  seed:
    type: int
    default_value: 0
    description: noise seed
    validation:
      gt_eq<>: [0]
  offset: {type: double, default_value: .nan, description: may be unknown, finite: false}
topics:
  - {name: cmd_vel, type: geometry_msgs/msg/Twist, direction: sub, qos: command, description: velocity command}
  - {name: state, type: adaptive_nav_interfaces/msg/FlightState, direction: pub, qos: state, description: flight state}
  - {name: flattrim, type: std_srvs/srv/Empty, direction: service}
"""
#: GOOD is SPEC (above) as data, with a dotted name, a lower bound, a non-finite double and a service.
FROM_DATA = SPEC.extended(
    (
        ParamSpec('lqr.design_model', 'double_integrator', 'a dotted name stays dotted'),
        ParamSpec('seed', 0, 'noise seed', low=0),
        ParamSpec('offset', math.nan, 'may be unknown', finite=False),
    ),
    (TopicSpec('flattrim', 'std_srvs/srv/Empty', 'service'),),
    notes='Stop it with Ctrl-C.',
)


def write(tmp_path: Path, text: str, name: str = 'demo_node.yaml') -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def test_a_spec_file_gives_the_node_spec(tmp_path):
    spec = NodeSpec.from_yaml(write(tmp_path, GOOD))
    assert spec.help_text() == FROM_DATA.help_text()
    assert [repr(p) for p in spec.parameters[:-1]] == [repr(p) for p in FROM_DATA.parameters[:-1]]
    assert math.isnan(spec['offset'].default) and not spec['offset'].finite  # (nan != nan in the repr compare)
    assert type(spec['actuator_delay'].default) is float and spec['gains'].default == [1.0, 0.5]
    assert spec.topics == FROM_DATA.topics
    assert str(spec['robot_port'].descriptor()) == str(FROM_DATA['robot_port'].descriptor())


def _replace(old: str, new: str) -> str:
    assert old in GOOD, old
    return GOOD.replace(old, new, 1)


BAD = {
    'unknown top-level key': (_replace('notes:', 'note:'), 'note: unknown key'),
    'unknown parameter key': (
        _replace('    unit: s\n', '    units: s\n'),
        'parameters.actuator_delay.units: unknown key',
    ),
    'unknown validation': (
        _replace('bounds<>: [0.0, 2.0]', 'range<>: [0.0, 2.0]'),
        'parameters.actuator_delay.validation.range<>: unknown key',
    ),
    'type does not match the default': (
        _replace('default_value: 10001', "default_value: '10001'"),
        "parameters.robot_port.default_value: '10001' is a string, not a int",
    ),
    'float default for an int': (
        _replace('default_value: 10001', 'default_value: 10001.5'),
        'parameters.robot_port.default_value: 10001.5 is a double, not a int',
    ),
    'unknown type': (
        _replace('type: int\n    default_value: 10001', 'type: integer\n    default_value: 10001'),
        "parameters.robot_port.type: 'integer' is not one of",
    ),
    'bounds the wrong way round': (
        _replace('bounds<>: [1, 65535]', 'bounds<>: [65535, 1]'),
        'parameters.robot_port.validation.bounds<>: low 65535 is above high 1',
    ),
    'bounds of one number': (
        _replace('bounds<>: [1, 65535]', 'bounds<>: [1]'),
        'parameters.robot_port.validation.bounds<>: expected a list [low, high] of numbers, got [1]',
    ),
    'bounds that are not numbers': (
        _replace('bounds<>: [1, 65535]', 'bounds<>: [one, 65535]'),
        'parameters.robot_port.validation.bounds<>: expected a list [low, high] of numbers',
    ),
    'scalar bounds on an array': (
        _replace('lower_element_bounds<>: [0.0]', 'gt_eq<>: [0.0]'),
        'parameters.gains.validation.gt_eq<>: a double[] parameter takes element_bounds<>',
    ),
    'default outside its bounds': (
        _replace('default_value: 10001', 'default_value: 70000'),
        'parameters.robot_port: the default 70000 is not allowed: 70000 is above the maximum 65535',
    ),
    'default not among the choices': (
        _replace('default_value: pv\n', 'default_value: lqr\n'),
        "parameters.controller: the default 'lqr' is not allowed: 'lqr' is not one of pv, pv_mrac",
    ),
    'choices not a list of a list': (
        _replace('one_of<>: [[pv, pv_mrac]]', 'one_of<>: [pv, pv_mrac]'),
        'parameters.controller.validation.one_of<>: expected [[choice, ...]]',
    ),
    'bounds on a string': (
        _replace('one_of<>: [[pv, pv_mrac]]', 'bounds<>: [0, 1]'),
        'parameters.controller: a string parameter has no range',
    ),
    'missing description': (
        _replace('    description: UDP port\n', ''),
        'parameters.robot_port.description: missing',
    ),
    'read_only not a bool': (
        _replace('read_only: true', 'read_only: yes please'),
        "parameters.robot_port.read_only: expected true or false, got 'yes please'",
    ),
    'empty array default': (
        _replace('default_value: [1, 0.5]', 'default_value: []'),
        'parameters.gains.default_value: an array parameter needs a non-empty default',
    ),
    'unknown direction': (_replace('direction: sub', 'direction: subscribe'), 'topics[0] (cmd_vel): direction'),
    'unknown QoS profile': (_replace('qos: command', 'qos: fast'), 'topics[0] (cmd_vel):'),
    'unknown topic key': (_replace('direction: service}', 'direction: service, rate: 1}'), 'topics[2].rate: unknown'),
    'missing executable': (_replace('executable: demo_node\n', ''), 'executable: missing'),
    'parameters not a mapping': (
        GOOD.split('parameters:')[0] + 'parameters: [a, b]\n',
        'parameters: expected a mapping',
    ),
    'not YAML': ('executable: [demo\n', 'not valid YAML'),
}


@pytest.mark.parametrize('case', sorted(BAD))
def test_a_bad_spec_file_is_one_line_naming_the_file_and_the_key(tmp_path, case):
    text, expected = BAD[case]
    path = write(tmp_path, text)
    with pytest.raises(ParameterSpecError) as caught:
        node_spec_from_yaml(path)
    message = str(caught.value)
    assert '\n' not in message
    assert message.startswith(f'{path}: '), message
    assert expected in message, message


def test_a_missing_spec_file_is_one_line(tmp_path):
    with pytest.raises(ParameterSpecError, match=r'nothing\.yaml: cannot read the spec file') as caught:
        node_spec_from_yaml(tmp_path / 'nothing.yaml')
    assert '\n' not in str(caught.value)


def test_a_table_file_has_no_node_keys_and_its_frames_name_its_topics(tmp_path):
    table = """\
    description: a pair
    parameters:
      cmd_vel_timeout: {type: double, default_value: 0.5, description: watchdog, validation: {bounds<>: [0.05, 10]}}
    topics:
      - {name: odom, type: nav_msgs/msg/Odometry, direction: pub}
    frames: {odom: odom}
    """
    loaded = spec_table_from_yaml(write(tmp_path, table, 'pair.yaml'))
    assert loaded['cmd_vel_timeout'].high == 10 and loaded.frames == {'odom': 'odom'}
    assert [t.name for t in loaded.topics] == ['odom']
    with pytest.raises(ParameterSpecError, match=r'frames\.imu: unknown key'):
        spec_table_from_yaml(write(tmp_path, table.replace('{odom: odom}', '{imu: base_link}'), 'pair.yaml'))
    with pytest.raises(ParameterSpecError, match=r'pair\.yaml: executable: unknown key'):
        spec_table_from_yaml(write(tmp_path, 'executable: x\n' + textwrap.dedent(table), 'pair.yaml'))


def test_extended_puts_tables_before_and_after_and_refuses_a_name_twice():
    own = NodeSpec(
        'n', 'n', 'd', parameters=(ParamSpec('b', 1, 'b'),), topics=(TopicSpec('t', 'std_msgs/msg/Empty', 'pub'),)
    )
    first, last = ParamSpec('a', 1, 'a'), ParamSpec('c', 1, 'c')
    spec = own.extended((last,), before=(first,), topics_before=(TopicSpec('s', 'std_msgs/msg/Empty', 'sub'),))
    assert spec.names == ['a', 'b', 'c'] and [t.name for t in spec.topics] == ['s', 't']
    assert own.names == ['b'] and own.extended().names == ['b']
    with pytest.raises(ValueError, match='declared twice'):
        own.extended(before=(ParamSpec('b', 2, 'again'),))


def test_the_pair_tables_are_found_installed_or_in_the_source_tree():
    path = spec_path('robot_common', 'ardrone_pair')
    assert path.is_file() and path.parent.name == 'node_specs'
    ardrone = load_spec_table('robot_common', 'ardrone_pair')
    assert set(ardrone.frames) <= {t.name for t in ardrone.topics}
    with pytest.raises(ParameterSpecError, match='cannot read the spec file'):
        load_spec_table('robot_common', 'no_such_table')


def test_without_an_installed_share_the_source_tree_is_used(monkeypatch):
    import ament_index_python.packages as index

    def not_installed(package):
        raise index.PackageNotFoundError(package)

    monkeypatch.setattr(index, 'get_package_share_directory', not_installed)
    path = spec_path('robot_common', 'x80sv_pair')
    assert path == Path(__file__).resolve().parents[1] / 'node_specs' / 'x80sv_pair.yaml'
    assert spec_table_from_yaml(path)['cmd_vel_timeout'].default == 0.5
