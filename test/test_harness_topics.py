"""ros_harness's interface-table lookups (Probe.collectors / Probe.publishers) without a graph."""

import pytest
from adaptive_nav_interfaces.msg import ControllerState, FlightState
from geometry_msgs.msg import Twist

from altitude_control.nodes.altitude_controller import SPEC
from robot_common.ardrone_interface import TOPICS
from robot_common.parameters import TopicSpec
from ros_harness import _in_namespace, _topic_types


def test_types_come_from_the_pair_table_and_the_node_spec():
    types = _topic_types(TOPICS + SPEC.topics, ['state', 'altitude_controller/state', 'cmd_vel'])
    assert types == {'state': FlightState, 'altitude_controller/state': ControllerState, 'cmd_vel': Twist}


def test_an_unknown_topic_and_a_type_conflict_are_refused():
    with pytest.raises(KeyError, match="'altitude_setpoint'"):
        _topic_types(TOPICS, ['altitude_setpoint'])  # the controller's, not the drone's
    with pytest.raises(KeyError, match="'altitude_mission'"):
        _topic_types(SPEC.topics, ['altitude_mission'])  # an action, not a topic
    clash = (TopicSpec('odom', 'nav_msgs/msg/Odometry', 'pub'), TopicSpec('odom', 'std_msgs/msg/String', 'sub'))
    with pytest.raises(ValueError, match='different types'):
        _topic_types(clash, ['odom'])


def test_relative_topics_go_under_the_namespace_absolute_ones_do_not():
    assert _in_namespace('/ardrone', 'state') == '/ardrone/state'
    assert _in_namespace('/ardrone/', 'state') == '/ardrone/state'
    assert _in_namespace('/ardrone', '/diagnostics') == '/diagnostics'
    assert _in_namespace('', 'state') == 'state'
