"""robot_common.tf_buffer: chain lookups with tf2's conventions (no ROS graph needed)."""

import math

import pytest

from robot_common.angles import yaw_from_quaternion, yaw_to_quaternion
from robot_common.tf_buffer import Transform, TransformBuffer, TransformError, add_message


def planar(x: float, y: float, yaw: float) -> Transform:
    return Transform((x, y, 0.0), yaw_to_quaternion(yaw))


def close(a, b, tol=1e-9):
    return all(abs(p - q) <= tol for p, q in zip(a, b))


def test_chain_through_a_common_ancestor_and_its_inverse():
    tf = TransformBuffer()
    # map -> odom (static for the test), odom -> base_link (dynamic), base_link -> ir_0 (static)
    assert tf.set_transform('map', 'odom', planar(1.0, 2.0, math.pi / 2), 0.0, static=True)
    assert tf.set_transform('odom', 'base_link', planar(0.5, 0.0, 0.0), 10.0, static=False)
    assert tf.set_transform('base_link', 'ir_0', planar(0.1, 0.0, math.pi), 0.0, static=True)
    # a point 1 m ahead of the robot, in map: odom's x axis is map's y axis
    map_from_base = tf.lookup('map', 'base_link')
    assert close(map_from_base.apply((1.0, 0.0, 0.0)), (1.0, 3.5, 0.0))
    # goal given in map -> odom coordinates, the inverse chain
    odom_from_map = tf.lookup('odom', 'map')
    assert close(odom_from_map.apply((1.0, 3.5, 0.0)), (1.5, 0.0, 0.0))
    # sibling lookup through base_link: ir_0 looks backwards
    ir_from_odom = tf.lookup('ir_0', 'odom')
    assert close(ir_from_odom.apply((0.0, 0.0, 0.0)), (0.6, 0.0, 0.0))
    position, orientation = tf.lookup('odom', 'map').apply_pose((1.0, 2.0, 0.0), yaw_to_quaternion(math.pi / 2))
    assert close(position, (0.0, 0.0, 0.0)) and abs(yaw_from_quaternion(*orientation)) < 1e-9
    assert tf.lookup('odom', 'odom') == Transform()


def test_latest_common_time_interpolates_and_never_extrapolates():
    tf = TransformBuffer(cache_time=5.0)
    tf.set_transform('map', 'odom', planar(0.0, 0.0, 0.0), 1.0, static=False)
    tf.set_transform('map', 'odom', planar(2.0, 0.0, math.pi / 2), 3.0, static=False)
    tf.set_transform('odom', 'base_link', planar(0.0, 1.0, 0.0), 2.0, static=False)
    # latest common time is 2.0 (base_link's newest); map->odom is halfway between its samples
    half = tf.lookup("map", "odom", 2.0)
    assert close(half.translation, (1.0, 0.0, 0.0))
    assert abs(yaw_from_quaternion(*half.rotation) - math.pi / 4) < 1e-9
    assert close(tf.lookup('map', 'base_link').apply((0.0, 0.0, 0.0)), half.apply((0.0, 1.0, 0.0)))
    with pytest.raises(TransformError, match='extrapolation'):
        tf.lookup('map', 'base_link', 2.5)  # base_link has no data after 2.0
    with pytest.raises(TransformError, match='extrapolation'):
        tf.lookup('map', 'odom', 0.5)
    # the cache drops samples older than cache_time behind the newest
    tf.set_transform('map', 'odom', planar(3.0, 0.0, 0.0), 9.0, static=False)
    with pytest.raises(TransformError):
        tf.lookup('map', 'odom', 2.0)
    assert close(tf.lookup('map', 'odom', 9.0).translation, (3.0, 0.0, 0.0))


def test_static_transforms_hold_for_all_time_and_are_replaced_whole():
    tf = TransformBuffer()
    tf.set_transform('base_link', 'sonar_0', planar(0.2, 0.0, 0.0), 100.0, static=True)
    assert close(tf.lookup('base_link', 'sonar_0', 0.0).translation, (0.2, 0.0, 0.0))
    assert close(tf.lookup('base_link', 'sonar_0', 1e9).translation, (0.2, 0.0, 0.0))
    tf.set_transform('base_link', 'sonar_0', planar(0.3, 0.0, 0.0), 0.0, static=True)
    assert close(tf.lookup('base_link', 'sonar_0').translation, (0.3, 0.0, 0.0))


@pytest.mark.parametrize(
    'parent, child, reason',
    [
        ('/odom', 'base_link', "starts with '/'"),
        ('odom', '', 'empty frame id'),
        ('odom', 'odom', 'to itself'),
    ],
)
def test_bad_frame_ids_are_refused_and_counted(parent, child, reason):
    tf = TransformBuffer()
    assert not tf.set_transform(parent, child, Transform(), 0.0, static=True)
    assert tf.rejected == 1 and reason in tf.last_rejection
    assert tf.frames == set()


def test_non_finite_and_non_unit_transforms_are_refused():
    tf = TransformBuffer()
    assert not tf.set_transform('odom', 'base_link', Transform((math.nan, 0.0, 0.0)), 0.0, static=False)
    assert not tf.set_transform('odom', 'base_link', Transform(rotation=(0.0, 0.0, 0.0, 2.0)), 0.0, static=False)
    assert tf.rejected == 2 and 'unit quaternion' in tf.last_rejection


def test_lookup_errors_name_the_problem():
    tf = TransformBuffer()
    tf.set_transform('odom', 'base_link', Transform(), 0.0, static=True)
    tf.set_transform('world', 'marker', Transform(), 0.0, static=True)
    with pytest.raises(TransformError, match="frame 'map' does not exist"):
        tf.lookup('odom', 'map')
    with pytest.raises(TransformError, match='not part of the same tree'):
        tf.lookup('odom', 'marker')
    with pytest.raises(TransformError, match="starts with '/'"):
        tf.lookup('/odom', 'base_link')
    assert not tf.can_transform('odom', 'marker') and tf.can_transform('base_link', 'odom')


def test_a_second_parent_replaces_the_edge_as_tf2_does():
    tf = TransformBuffer()
    tf.set_transform('odom', 'base_link', planar(1.0, 0.0, 0.0), 0.0, static=True)
    tf.set_transform('map', 'base_link', planar(2.0, 0.0, 0.0), 0.0, static=True)
    assert tf.parent('base_link') == 'map'
    assert close(tf.lookup('map', 'base_link').translation, (2.0, 0.0, 0.0))


def test_tf_messages_fill_the_buffer():
    from geometry_msgs.msg import TransformStamped
    from tf2_msgs.msg import TFMessage

    good, bad = TransformStamped(), TransformStamped()
    good.header.frame_id, good.child_frame_id = 'map', 'x80sv/odom'
    good.header.stamp.sec, good.header.stamp.nanosec = 5, 500_000_000
    good.transform.translation.x = 1.5
    good.transform.rotation.w = 1.0
    bad.header.frame_id, bad.child_frame_id = '/map', 'x80sv/base_link'
    bad.transform.rotation.w = 1.0
    tf = TransformBuffer()
    assert add_message(tf, TFMessage(transforms=[good, bad]), static=False) == 1
    assert tf.rejected == 1
    assert close(tf.lookup('map', 'x80sv/odom', 5.5).translation, (1.5, 0.0, 0.0))
