"""The declarative parameter mechanism: one table → descriptors, start-up and run-time checks, --help."""

from __future__ import annotations

import math

import pytest
import rclpy
from rclpy.parameter import Parameter

from robot_common.node_runtime import run_node
from robot_common.parameters import NodeSpec, ParameterSpecError, ParamSpec, TopicSpec, type_of, wants_help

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
