"""The X80SV's ROS interface, once for the pair ``x80sv_driver_node`` ⇄ ``unicycle_sim_node``.

Both nodes are built from this table, so the simulator stays a drop-in replacement for the driver
(issue #11 §2): every topic (name, type, direction, QoS profile of :mod:`robot_common.qos`), the
frame ids, the parameters both nodes have (names, defaults, ranges, descriptions), and the message
contents both publish (odometry covariance, ``Range`` fields, joint names, battery fields). The
simulator adds what only it can know (``collision``, ``world_markers``, ``/clock``).

Why ``cmd_vel`` is subscribed best effort (profile ``command``): the publishers a ROS user drives
the robot with — teleop_twist_keyboard, teleop_twist_joy, Nav2's controller_server and
velocity_smoother, ``ros2 topic pub`` — offer RELIABLE, and a few (joystick bridges, Foxglove's
teleop over a bridge) offer BEST_EFFORT. A best-effort subscription matches both; a reliable one
silently never receives from a best-effort publisher (incompatible QoS), which is how a teleop could
drive the simulator and not the robot. Redelivery buys nothing for a periodic command stream whose
staleness the watchdog (``cmd_vel_timeout``) handles anyway. Every published topic is RELIABLE
VOLATILE depth 10 (rclpy's default, what ``ros2 topic echo``, rviz and Nav2 subscribe with); the
latched ones (``robot_description``, ``world_markers``, ``/tf_static``) are TRANSIENT_LOCAL depth 1,
so a late subscriber (rviz, Foxglove) still gets them.

Frames (REP 105, each prefixed verbatim with ``frame_prefix``): ``odom`` → ``base_link`` →
``ir_N_link`` / ``sonar_N_link`` (the ``frame_id`` of each sensor in ``config/x80sv.yaml``). The
``Range`` messages carry the sensor frame, the description's field of view and range limits.

The shared parameters and fixed endpoints are data, ``node_specs/x80sv_pair.yaml`` of this package
(schema in the README); the range topics and the hardware constants follow from ``config/x80sv.yaml``.
"""

from __future__ import annotations

import importlib
import math
from typing import Any, Iterable, Sequence

from robot_common.parameters import NodeSpec, ParamSpec, TopicSpec, load_spec_table
from robot_common.qos import profile
from robot_common.robot_config import (
    RangeSensorSpec,
    RobotConfig,
    load_robot_config,
    robot_config_from_parameters,
    robot_parameters,
)
from robot_common.robot_description import LEFT_WHEEL_JOINT, RIGHT_WHEEL_JOINT

# Odometry covariance (row-major 6×6 diagonals: x, y, z, roll, pitch, yaw). Planar wheel odometry
# observes x, y, yaw and v, ω; z, roll and pitch are not measured, so their variance is the
# large "unknown" value robot_localization and diff_drive_controller users expect, never zero.
UNKNOWN_VARIANCE = 1e6
ODOM_POSE_VARIANCES = (1e-3, 1e-3, UNKNOWN_VARIANCE, UNKNOWN_VARIANCE, UNKNOWN_VARIANCE, 1e-2)
ODOM_TWIST_VARIANCES = (1e-3, UNKNOWN_VARIANCE, UNKNOWN_VARIANCE, UNKNOWN_VARIANCE, UNKNOWN_VARIANCE, 1e-2)
WHEEL_JOINTS = (LEFT_WHEEL_JOINT, RIGHT_WHEEL_JOINT)

_HARDWARE = 'hardware constant (robot_common config/x80sv.yaml)'

PAIR = load_spec_table('robot_common', 'x80sv_pair')
"""The pair's one table (``node_specs/x80sv_pair.yaml``)."""
SHARED_PARAMETERS: tuple[ParamSpec, ...] = PAIR.parameters
"""Parameters both nodes declare, with the same name, default, range and description."""


def robot_parameter_specs(config: RobotConfig | None = None) -> tuple[ParamSpec, ...]:
    """The read-only ``robot.*`` / ``sensors.*`` hardware constants, defaults from ``x80sv.yaml``.

    Returns one :class:`ParamSpec` per dotted name of :func:`robot_common.robot_config.robot_parameters`.
    """
    flat = robot_parameters(config if config is not None else load_robot_config())
    return tuple(ParamSpec(name, value, _HARDWARE, read_only=True) for name, value in flat.items())


def range_topic(frame_id: str) -> str:
    """The topic of the sensor with frame ``frame_id``: ``ir_0_link`` → ``ir_0``."""
    return frame_id[: -len('_link')] if frame_id.endswith('_link') else frame_id


def _range_topics(config: RobotConfig) -> tuple[TopicSpec, ...]:
    return tuple(
        TopicSpec(
            range_topic(s.frame_id),
            'sensor_msgs/msg/Range',
            'pub',
            'reliable',
            f'{s.radiation_type} range, frame {s.frame_id}, REP 117 (+inf: no return)',
        )
        for s in config.sensors
    )


def shared_topics(config: RobotConfig | None = None) -> tuple[TopicSpec, ...]:
    """Every endpoint of the driver, which the simulator offers identically: the table's, with one
    range topic per sensor of ``config`` (default: x80sv.yaml) after ``joint_states``."""
    config = config if config is not None else load_robot_config()
    fixed = PAIR.topics
    at = [t.name for t in fixed].index('joint_states') + 1
    return fixed[:at] + _range_topics(config) + fixed[at:]


def node_spec(own: NodeSpec) -> NodeSpec:
    """The NodeSpec of one node of the pair: ``own``'s parameters, then :data:`SHARED_PARAMETERS`
    and the hardware constants; the shared endpoints, then ``own``'s."""
    return own.extended((*SHARED_PARAMETERS, *robot_parameter_specs()), topics_before=shared_topics(), notes=PAIR.notes)


def robot_config_of(values: dict[str, Any]) -> RobotConfig:
    """The :class:`RobotConfig` from a node's declared values (its ``robot.*`` / ``sensors.*``).

    Raises ValueError (one line) for a params file that lists sensor frames it does not describe.
    """
    return robot_config_from_parameters({k: v for k, v in values.items() if k.startswith(('robot.', 'sensors.'))})


def topic_qos(name: str, topics: Iterable[TopicSpec] | None = None):
    """The QoSProfile of the table's topic ``name``; raises KeyError for a topic not in the table."""
    for topic in tuple(topics) if topics is not None else shared_topics():
        if topic.name == name:
            return profile(topic.qos_name)
    raise KeyError(f'{name!r} is not a topic of the X80SV interface table')


def message_type(type_name: str) -> Any:
    """The Python class of ``pkg/msg/Name``; raises ImportError or AttributeError for an unknown type."""
    package, _, name = type_name.split('/')
    return getattr(importlib.import_module(f'{package}.msg'), name)


# ---------------------------------------------------------------------------- message contents


def _diagonal(values: Sequence[float]) -> list[float]:
    cov = [0.0] * 36
    for i, v in enumerate(values):
        cov[i * 7] = float(v)
    return cov


def odometry_message(
    stamp: Any, odom_frame: str, base_frame: str, x: float, y: float, yaw: float, v: float, omega: float
) -> Any:
    """nav_msgs/Odometry of a planar pose (x, y, yaw) and unicycle twist (v, ω), eq. (3.1)–(3.2).

    Returns the message with the interface's covariances (:data:`ODOM_POSE_VARIANCES`,
    :data:`ODOM_TWIST_VARIANCES`); the quaternion is the pure yaw rotation (0, 0, sin ψ/2, cos ψ/2).
    """
    from nav_msgs.msg import Odometry

    msg = Odometry()
    msg.header.stamp = stamp
    msg.header.frame_id = odom_frame
    msg.child_frame_id = base_frame
    msg.pose.pose.position.x = float(x)
    msg.pose.pose.position.y = float(y)
    msg.pose.pose.orientation.z = math.sin(yaw / 2.0)
    msg.pose.pose.orientation.w = math.cos(yaw / 2.0)
    msg.pose.covariance = _diagonal(ODOM_POSE_VARIANCES)
    msg.twist.twist.linear.x = float(v)
    msg.twist.twist.angular.z = float(omega)
    msg.twist.covariance = _diagonal(ODOM_TWIST_VARIANCES)
    return msg


def joint_state_message(stamp: Any, angles: Sequence[float], speeds: Sequence[float]) -> Any:
    """sensor_msgs/JointState of the two wheels (angle [rad], speed [rad/s]), URDF joint names."""
    from sensor_msgs.msg import JointState

    msg = JointState()
    msg.header.stamp = stamp
    msg.name = list(WHEEL_JOINTS)
    msg.position = [float(a) for a in angles]
    msg.velocity = [float(s) for s in speeds]
    return msg


def range_message(stamp: Any, frame_id: str, spec: RangeSensorSpec, distance: float, variance: float = 0.0) -> Any:
    """sensor_msgs/Range of one reading of sensor ``spec`` (REP 117 ±inf kept as they are).

    ``frame_id`` is the sensor frame as published (with the prefix); the radiation type, field of
    view and limits come from the description. ``variance`` 0 means unknown (the driver's case).
    """
    from sensor_msgs.msg import Range

    msg = Range()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.radiation_type = Range.INFRARED if spec.radiation_type == 'infrared' else Range.ULTRASOUND
    msg.field_of_view = float(spec.field_of_view)
    msg.min_range = float(spec.min_range)
    msg.max_range = float(spec.max_range)
    msg.range = float(distance)
    msg.variance = float(variance)
    return msg


def battery_message(
    stamp: Any,
    voltage: float,
    current: float,
    *,
    temperature: float = math.nan,
    capacity: float = math.nan,
    charge: float = math.nan,
    percentage: float = math.nan,
    health_good: bool = False,
    location: str = 'motor supply',
) -> Any:
    """sensor_msgs/BatteryState, discharging; ``current`` negative while discharging (REP 145).

    Unknown quantities are NaN, as the message definition asks.
    """
    from sensor_msgs.msg import BatteryState

    msg = BatteryState()
    msg.header.stamp = stamp
    msg.voltage = float(voltage)
    msg.current = float(current)
    msg.temperature = float(temperature)
    msg.capacity = msg.design_capacity = float(capacity)
    msg.charge = float(charge)
    msg.percentage = float(percentage)
    msg.power_supply_status = BatteryState.POWER_SUPPLY_STATUS_DISCHARGING
    msg.power_supply_health = (
        BatteryState.POWER_SUPPLY_HEALTH_GOOD if health_good else BatteryState.POWER_SUPPLY_HEALTH_UNKNOWN
    )
    msg.power_supply_technology = BatteryState.POWER_SUPPLY_TECHNOLOGY_UNKNOWN
    msg.present = True
    msg.location = location
    return msg


def diagnostics_message(
    stamp: Any, level: int, name: str, message: str, hardware_id: str, values: dict[str, Any]
) -> Any:
    """A diagnostic_msgs/DiagnosticArray holding one status; values are stringified."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    status = DiagnosticStatus(level=level, name=name, message=message, hardware_id=hardware_id)
    status.values = [KeyValue(key=str(k), value=str(v)) for k, v in values.items()]
    array = DiagnosticArray(status=[status])
    array.header.stamp = stamp
    return array


# ---------------------------------------------------------------------------- the world, drawn


def triangulate(polygon: Sequence[Sequence[float]]) -> list[tuple[int, int, int]]:
    """Ear-clipping triangulation of a simple polygon (either orientation, no self-intersection).

    Returns n − 2 index triples into ``polygon`` covering its interior; raises ValueError for
    fewer than three vertices or a polygon that has no ear (self-intersecting or degenerate).
    """
    points = [(float(p[0]), float(p[1])) for p in polygon]
    if len(points) < 3:
        raise ValueError(f'a polygon needs three vertices, got {len(points)}')
    area2 = sum(points[i][0] * points[i - 1][1] - points[i - 1][0] * points[i][1] for i in range(len(points)))
    if abs(area2) < 1e-12:
        raise ValueError('polygon has no ear: its area is zero (degenerate)')
    order = list(range(len(points)))
    if area2 > 0:  # clockwise (the sum above is minus twice the signed area): make it counter-clockwise
        order.reverse()

    def cross(o: int, a: int, b: int) -> float:
        (ox, oy), (ax, ay), (bx, by) = points[o], points[a], points[b]
        return (ax - ox) * (by - oy) - (ay - oy) * (bx - ox)

    triangles = []
    while len(order) > 3:
        for k in range(len(order)):
            prev, cur, nxt = order[k - 1], order[k], order[(k + 1) % len(order)]
            if cross(prev, cur, nxt) <= 0:  # reflex or collinear corner: not an ear
                continue
            corners = (points[prev], points[cur], points[nxt])
            if any(
                cross(prev, cur, p) >= 0 and cross(cur, nxt, p) >= 0 and cross(nxt, prev, p) >= 0
                for p in order
                if points[p] not in corners
            ):  # another vertex inside: not an ear
                continue
            triangles.append((prev, cur, nxt))
            del order[k]
            break
        else:
            raise ValueError('polygon has no ear: self-intersecting or degenerate')
    triangles.append((order[0], order[1], order[2]))
    return triangles


def world_markers(frame_id: str, bounds: Sequence[float] | None, obstacles: Iterable[Any], stamp: Any = None) -> Any:
    """visualization_msgs/MarkerArray of a 2-D world, for rviz and Foxglove.

    ``bounds`` ([xmin, ymin, xmax, ymax] or None) becomes a closed LINE_STRIP (namespace
    ``bounds``); each obstacle polygon a closed LINE_STRIP outline (``obstacles``, id = its index)
    and a TRIANGLE_LIST fill (``obstacle_fill``, same id). All in ``frame_id`` at z = 0. Each obstacle
    is a sequence of (x, y) vertices (tuples or numpy rows).
    Returns the array; a polygon that cannot be triangulated gets its outline only.
    """
    from geometry_msgs.msg import Point
    from std_msgs.msg import ColorRGBA
    from visualization_msgs.msg import Marker, MarkerArray

    def marker(ns: str, index: int, kind: int, points: list, rgba: tuple) -> Marker:
        m = Marker()
        m.header.frame_id = frame_id
        if stamp is not None:
            m.header.stamp = stamp
        m.ns, m.id, m.type, m.action = ns, index, kind, Marker.ADD
        m.pose.orientation.w = 1.0
        m.scale.x = m.scale.y = m.scale.z = 0.02 if kind == Marker.LINE_STRIP else 1.0
        m.color = ColorRGBA(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])
        m.points = [Point(x=float(x), y=float(y), z=0.0) for x, y in points]
        return m

    array = MarkerArray()
    if bounds is not None:
        xmin, ymin, xmax, ymax = (float(v) for v in bounds)
        corners = [(xmin, ymin), (xmax, ymin), (xmax, ymax), (xmin, ymax), (xmin, ymin)]
        array.markers.append(marker('bounds', 0, Marker.LINE_STRIP, corners, (0.2, 0.2, 0.2, 1.0)))
    for index, polygon in enumerate(obstacles):
        vertices = [(float(p[0]), float(p[1])) for p in polygon]
        array.markers.append(
            marker('obstacles', index, Marker.LINE_STRIP, vertices + vertices[:1], (0.6, 0.1, 0.1, 1.0))
        )
        try:
            triangles = triangulate(vertices)
        except ValueError:
            continue
        array.markers.append(
            marker(
                'obstacle_fill',
                index,
                Marker.TRIANGLE_LIST,
                [vertices[i] for tri in triangles for i in tri],
                (0.8, 0.3, 0.3, 0.6),
            )
        )
    return array
