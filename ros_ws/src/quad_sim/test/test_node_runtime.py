"""quad_sim.node_runtime: parameter descriptors and the simulator-owned clock."""
import math
import time

import pytest
import rclpy
from rclpy.exceptions import InvalidParameterValueException
from rclpy.parameter import Parameter

from quad_sim.node_runtime import SimClock, declare, from_time_msg, to_time_msg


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
    executor.shutdown()
    simulated = clock.time - 100.0
    # 0.5 s of wall time at 4x: about 2 s of sim time (scheduling jitter on a loaded machine).
    assert 1.4 <= simulated <= 2.1
    assert ticks == pytest.approx([100.0 + 0.01 * (i + 1) for i in range(len(ticks))])


def test_sim_clock_rejects_bad_arguments(node):
    n = node()
    with pytest.raises(ValueError):
        SimClock(n, tick=0.0, real_time_factor=1.0, on_tick=lambda t: None)
    with pytest.raises(ValueError):
        SimClock(n, tick=0.01, real_time_factor=float('nan'), on_tick=lambda t: None)
