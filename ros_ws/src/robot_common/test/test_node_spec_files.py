"""Node declarations as data: a node_specs YAML file gives the NodeSpec, strictly validated."""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import pytest

from robot_common.parameters import (
    NodeSpec,
    ParameterSpecError,
    ParamSpec,
    TopicSpec,
    load_spec_table,
    node_spec_from_yaml,
    spec_path,
    spec_table_from_yaml,
)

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
  lqr.design_model:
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
  seed:
    type: int
    default_value: 0
    description: noise seed
    validation:
      gt_eq<>: [0]
  offset:
    type: double
    default_value: .nan
    description: may be unknown
    finite: false
topics:
  - {name: cmd_vel, type: geometry_msgs/msg/Twist, direction: sub, qos: command, description: velocity command}
  - {name: flattrim, type: std_srvs/srv/Empty, direction: service}
"""

EXPECTED = NodeSpec(
    executable='demo_node',
    node_name='demo',
    description='A node for the tests of the mechanism.',
    notes='Stop it with Ctrl-C.',
    parameters=(
        ParamSpec('actuator_delay', 0.0, 'added transport delay', low=0.0, high=2.0, unit='s'),
        ParamSpec('lqr.design_model', 'pv', 'control law', choices=('pv', 'pv_mrac')),
        ParamSpec('robot_port', 10001, 'UDP port', low=1, high=65535, read_only=True),
        ParamSpec('gains', [1.0, 0.5], 'controller gains', low=0.0),
        ParamSpec('seed', 0, 'noise seed', low=0),
        ParamSpec('offset', math.nan, 'may be unknown', finite=False),
    ),
    topics=(
        TopicSpec('cmd_vel', 'geometry_msgs/msg/Twist', 'sub', 'command', 'velocity command'),
        TopicSpec('flattrim', 'std_srvs/srv/Empty', 'service'),
    ),
)


def write(tmp_path: Path, text: str, name: str = 'demo_node.yaml') -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def test_a_spec_file_gives_the_node_spec(tmp_path):
    spec = NodeSpec.from_yaml(write(tmp_path, GOOD))
    assert spec.help_text() == EXPECTED.help_text()
    assert [repr(p) for p in spec.parameters[:-1]] == [repr(p) for p in EXPECTED.parameters[:-1]]
    assert math.isnan(spec['offset'].default) and not spec['offset'].finite  # (nan != nan in the repr compare)
    assert type(spec['actuator_delay'].default) is float and spec['gains'].default == [1.0, 0.5]
    assert spec.topics == EXPECTED.topics
    assert str(spec['robot_port'].descriptor()) == str(EXPECTED['robot_port'].descriptor())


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
        "parameters.lqr.design_model: the default 'lqr' is not allowed: 'lqr' is not one of pv, pv_mrac",
    ),
    'choices not a list of a list': (
        _replace('one_of<>: [[pv, pv_mrac]]', 'one_of<>: [pv, pv_mrac]'),
        'parameters.lqr.design_model.validation.one_of<>: expected [[choice, ...]]',
    ),
    'bounds on a string': (
        _replace('one_of<>: [[pv, pv_mrac]]', 'bounds<>: [0, 1]'),
        'parameters.lqr.design_model: a string parameter has no range',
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
    'unknown topic key': (_replace('direction: service}', 'direction: service, rate: 1}'), 'topics[1].rate: unknown'),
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
