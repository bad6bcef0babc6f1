"""robot_common.x80sv_interface: the X80SV pair's table, its message contents and the world markers."""

import math

import pytest

from robot_common import x80sv_interface as x80sv
from robot_common.qos import profile
from robot_common.robot_config import load_robot_config
from robot_common.tf_publishing import DESCRIPTION_QOS, TF_QOS, TF_STATIC_QOS


def shoelace(points):
    return sum(points[i - 1][0] * points[i][1] - points[i][0] * points[i - 1][1] for i in range(len(points))) / 2


def triangle_area(a, b, c):
    return abs((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])) / 2


@pytest.mark.parametrize(
    'polygon',
    [
        [(0, 0), (1, 0), (1, 1), (0, 1)],  # square, counter-clockwise
        [(0, 0), (0, 1), (1, 1), (1, 0)],  # the same, clockwise
        [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)],  # L shape (one reflex corner)
        [(0, 0), (4, 0), (4, 3), (3, 1), (2, 3), (1, 1), (0, 3)],  # comb: two reflex corners
    ],
)
def test_triangulation_covers_the_polygon_exactly(polygon):
    triangles = x80sv.triangulate(polygon)
    assert len(triangles) == len(polygon) - 2
    assert sum(triangle_area(*(polygon[i] for i in t)) for t in triangles) == pytest.approx(abs(shoelace(polygon)))
    # every triangle lies inside: its centroid is inside the polygon (even-odd ray test)
    for t in triangles:
        cx = sum(polygon[i][0] for i in t) / 3
        cy = sum(polygon[i][1] for i in t) / 3
        crossings = sum(
            1
            for k in range(len(polygon))
            if (polygon[k - 1][1] > cy) != (polygon[k][1] > cy)
            and cx
            < polygon[k - 1][0]
            + (cy - polygon[k - 1][1]) * (polygon[k][0] - polygon[k - 1][0]) / (polygon[k][1] - polygon[k - 1][1])
        )
        assert crossings % 2 == 1, (t, cx, cy)


def test_triangulation_refuses_what_is_not_a_polygon():
    with pytest.raises(ValueError, match='three vertices'):
        x80sv.triangulate([(0, 0), (1, 1)])
    with pytest.raises(ValueError, match='no ear'):
        x80sv.triangulate([(0, 0), (1, 0), (2, 0), (3, 0)])  # all collinear


def test_world_markers_of_bounds_and_obstacles():
    from visualization_msgs.msg import Marker

    array = x80sv.world_markers(
        'r/odom', (0.0, 0.0, 4.0, 3.0), [[[1, 1], [2, 1], [2, 2]], [[0, 0], [1, 0], [2, 0]]]
    )  # the second is degenerate
    kinds = {(m.ns, m.id): m.type for m in array.markers}
    assert kinds == {
        ('bounds', 0): Marker.LINE_STRIP,
        ('obstacles', 0): Marker.LINE_STRIP,
        ('obstacle_fill', 0): Marker.TRIANGLE_LIST,
        ('obstacles', 1): Marker.LINE_STRIP,
    }
    assert all(m.header.frame_id == 'r/odom' and m.pose.orientation.w == 1.0 for m in array.markers)
    assert len(x80sv.world_markers('odom', None, []).markers) == 0


def test_the_table_names_tf2s_profiles_and_every_sensor_topic():
    topics = {t.name: t for t in x80sv.shared_topics()}
    assert profile(topics['/tf'].qos_name) == TF_QOS
    assert profile(topics['/tf_static'].qos_name) == TF_STATIC_QOS
    assert profile(topics['robot_description'].qos_name) == DESCRIPTION_QOS
    config = load_robot_config()
    assert (
        {x80sv.range_topic(s.frame_id) for s in config.sensors}
        == {f'ir_{i}' for i in range(7)} | {f'sonar_{i}' for i in range(3)}
        <= set(topics)
    )
    assert topics['cmd_vel'].direction == 'sub' and topics['cmd_vel'].qos_name == 'command'
    with pytest.raises(KeyError, match='not a topic'):
        x80sv.topic_qos('cmd_vell')


def test_message_contents():
    from sensor_msgs.msg import BatteryState, Range

    odom = x80sv.odometry_message(None, 'odom', 'base_link', 1.0, 2.0, math.pi / 2, 0.3, -0.1)
    assert (odom.pose.pose.orientation.z, odom.pose.pose.orientation.w) == pytest.approx((math.sqrt(0.5),) * 2)
    assert [odom.pose.covariance[i * 7] for i in range(6)] == list(x80sv.ODOM_POSE_VARIANCES)
    assert min(x80sv.ODOM_POSE_VARIANCES + x80sv.ODOM_TWIST_VARIANCES) > 0
    sonar = load_robot_config().sensor('sonar_1_link')
    r = x80sv.range_message(None, 'p/sonar_1_link', sonar, math.inf, variance=1e-4)
    assert (r.radiation_type, r.field_of_view, r.range, r.variance) == (
        Range.ULTRASOUND,
        pytest.approx(sonar.field_of_view),
        math.inf,
        pytest.approx(1e-4),
    )
    battery = x80sv.battery_message(None, 12.0, -1.2)
    assert battery.power_supply_status == BatteryState.POWER_SUPPLY_STATUS_DISCHARGING
    assert math.isnan(battery.percentage) and battery.current == pytest.approx(-1.2)
