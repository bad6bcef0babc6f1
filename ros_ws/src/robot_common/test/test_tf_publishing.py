"""robot_common.tf_publishing: tf2's QoS and the frame_prefix rule (no ROS graph needed)."""

import pytest
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

from robot_common.tf_publishing import TF_QOS, TF_STATIC_QOS, check_frame_prefix


def test_the_profiles_are_tf2_ros_broadcasters():
    assert (TF_QOS.depth, TF_QOS.reliability, TF_QOS.durability) == (
        100,
        ReliabilityPolicy.RELIABLE,
        DurabilityPolicy.VOLATILE,
    )
    assert (TF_STATIC_QOS.depth, TF_STATIC_QOS.reliability, TF_STATIC_QOS.durability) == (
        1,
        ReliabilityPolicy.RELIABLE,
        DurabilityPolicy.TRANSIENT_LOCAL,
    )


@pytest.mark.parametrize('prefix', ['', 'ardrone_a/', 'x80sv_'])
def test_a_prefix_is_used_verbatim(prefix):
    assert check_frame_prefix(prefix) == prefix


def test_a_leading_slash_is_refused_with_the_fix():
    with pytest.raises(ValueError, match="must not start with '/'.*'ardrone_a/'"):
        check_frame_prefix('/ardrone_a/')
    with pytest.raises(ValueError, match='white space'):
        check_frame_prefix('robot a/')
