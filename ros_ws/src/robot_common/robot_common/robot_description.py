"""Frame trees and URDF descriptions of the X80SV and the AR.Drone 2.0, from one source of truth.

ROS-free: every node (drivers and simulators) builds its ``/tf_static`` transforms and its
``robot_description`` string from here, so a driver and its simulator cannot disagree.

* X80SV: wheel radius / separation, footprint and every IR and sonar pose come from the robot
  parameters (``robot_common/config/x80sv.yaml`` through :mod:`robot_common.robot_config`). The
  sensor frames are exactly the ``frame_id`` values the ``Range`` messages carry.
* AR.Drone 2.0: the camera transforms are ardrone_autonomy's (front camera 0.21 m ahead, RPY
  (−90°, 0, −90°); bottom camera 0.02 m to the right, RPY (180°, 0, 90°)), under this project's
  REP-105 frame names. The sonar looks down from the body origin.

Frame names (REP 105): ``odom`` → ``base_link`` → sensor frames. A ``frame_prefix`` (as
robot_state_publisher's) is prepended verbatim by the node, never here.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

from robot_common.robot_config import RobotConfig
from robot_common.angles import quaternion_from_euler as quaternion_from_rpy

ODOM_FRAME = 'odom'
BASE_FRAME = 'base_link'
LEFT_WHEEL_JOINT = 'left_wheel_joint'  # the names x80sv_driver / unicycle_sim put in joint_states
RIGHT_WHEEL_JOINT = 'right_wheel_joint'

# X80SV overall height: 28 cm (dissertation §4.2.2, "38 cm x 35 cm x 28 cm"). Ground clearance
# and sensor mounting heights are not in any source we have: the body is drawn from the ground to
# 28 cm, and the range sensors sit in the base_link plane (the plane the simulator ray-casts in).
X80SV_HEIGHT = 0.28
# Tyre width is not in the description data either: drawn this wide for display only (visual,
# no collision element, used in no computation).
X80SV_DISPLAY_TYRE_WIDTH = 0.02

# AR.Drone 2.0 with the indoor hull: 51.5 cm x 51.5 cm x 12 cm (dissertation §5.2.2).
ARDRONE_HULL = (0.515, 0.515, 0.12)
ARDRONE_SONAR_FRAME = 'sonar_link'
ARDRONE_FRONT_CAMERA_FRAME = 'front_camera_optical_frame'
ARDRONE_BOTTOM_CAMERA_FRAME = 'bottom_camera_optical_frame'


@dataclass(frozen=True)
class FixedTransform:
    """A fixed transform ``parent`` → ``child``: translation [m] and unit quaternion (x, y, z, w)."""

    parent: str
    child: str
    translation: tuple[float, float, float]
    rotation: tuple[float, float, float, float]
    rpy: tuple[float, float, float]  # the same rotation as URDF roll, pitch, yaw [rad]


def _fixed(parent: str, child: str, xyz, rpy) -> FixedTransform:
    xyz = tuple(float(v) for v in xyz)
    rpy = tuple(float(v) for v in rpy)
    if not all(math.isfinite(v) for v in (*xyz, *rpy)):
        raise ValueError(f'transform {parent} -> {child}: non-finite pose {xyz} {rpy}')
    return FixedTransform(parent, child, xyz, quaternion_from_rpy(*rpy), rpy)


def x80sv_static_transforms(config: RobotConfig) -> list[FixedTransform]:
    """``base_link`` → every IR and sonar frame of ``config``, at (x, y, 0) with yaw (x80sv.yaml poses)."""
    return [_fixed(BASE_FRAME, s.frame_id, (s.x, s.y, 0.0), (0.0, 0.0, s.yaw)) for s in config.sensors]


def ardrone_static_transforms() -> list[FixedTransform]:
    """``base_link`` → sonar, front camera and bottom camera frames of the AR.Drone 2.0.

    The sonar's +x axis (a ``Range`` message's axis) points down: pitch +90°. Its offset from the
    body origin is not documented; the driver and simulator report altitude at the body origin,
    so it is placed there.
    """
    return [
        _fixed(BASE_FRAME, ARDRONE_SONAR_FRAME, (0.0, 0.0, 0.0), (0.0, math.pi / 2, 0.0)),
        _fixed(BASE_FRAME, ARDRONE_FRONT_CAMERA_FRAME, (0.21, 0.0, 0.0), (-math.pi / 2, 0.0, -math.pi / 2)),
        _fixed(BASE_FRAME, ARDRONE_BOTTOM_CAMERA_FRAME, (0.0, -0.02, 0.0), (math.pi, 0.0, math.pi / 2)),
    ]


def _fmt(values) -> str:
    return ' '.join(f'{v:.9g}' for v in values)


def _link(
    robot: ET.Element,
    name: str,
    geometry: tuple[str, dict] | None = None,
    origin: tuple | None = None,
    colour: str | None = None,
) -> ET.Element:
    link = ET.SubElement(robot, 'link', name=name)
    if geometry is not None:
        visual = ET.SubElement(link, 'visual')
        if origin is not None:
            ET.SubElement(visual, 'origin', xyz=_fmt(origin[0]), rpy=_fmt(origin[1]))
        shape, attributes = geometry
        ET.SubElement(ET.SubElement(visual, 'geometry'), shape, **attributes)
        if colour is not None:
            ET.SubElement(visual, 'material', name=colour)
    return link


def _joint(robot: ET.Element, name: str, kind: str, parent: str, child: str, xyz, rpy, axis=None):
    joint = ET.SubElement(robot, 'joint', name=name, type=kind)
    ET.SubElement(joint, 'parent', link=parent)
    ET.SubElement(joint, 'child', link=child)
    ET.SubElement(joint, 'origin', xyz=_fmt(xyz), rpy=_fmt(rpy))
    if axis is not None:
        ET.SubElement(joint, 'axis', xyz=_fmt(axis))


def _materials(robot: ET.Element, colours: dict[str, tuple]):
    for name, rgba in colours.items():
        ET.SubElement(ET.SubElement(robot, 'material', name=name), 'color', rgba=_fmt(rgba))


def _sensor_links(robot: ET.Element, transforms: list[FixedTransform]):
    for t in transforms:
        _link(robot, t.child)
        joint = t.child[: -len('_link')] if t.child.endswith('_link') else t.child
        _joint(robot, f'{joint}_joint', 'fixed', t.parent, t.child, t.translation, t.rpy)


def _serialise(robot: ET.Element) -> str:
    ET.indent(robot)
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding='unicode') + '\n'


def x80sv_urdf(config: RobotConfig) -> str:
    """A xacro-free URDF of the X80SV: body, two continuous wheel joints, every range sensor.

    ``base_link`` is the midpoint of the wheel axle; the wheels (radius R) touch the ground at
    z = −R. Joints ``left_wheel_joint`` / ``right_wheel_joint`` at y = ±L/2 rotate about +y.
    """
    r, half = config.wheel_radius, config.wheel_separation / 2
    robot = ET.Element('robot', name='x80sv')
    _materials(robot, {'body': (0.15, 0.15, 0.15, 1.0), 'tyre': (0.05, 0.05, 0.05, 1.0)})
    _link(
        robot,
        BASE_FRAME,
        ('cylinder', {'radius': f'{config.footprint_radius:.6g}', 'length': f'{X80SV_HEIGHT:.6g}'}),
        origin=((0.0, 0.0, X80SV_HEIGHT / 2 - r), (0.0, 0.0, 0.0)),
        colour='body',
    )
    for side, joint, y in (('left', LEFT_WHEEL_JOINT, half), ('right', RIGHT_WHEEL_JOINT, -half)):
        _link(
            robot,
            f'{side}_wheel_link',
            ('cylinder', {'radius': f'{r:.6g}', 'length': f'{X80SV_DISPLAY_TYRE_WIDTH:.6g}'}),
            origin=((0.0, 0.0, 0.0), (math.pi / 2, 0.0, 0.0)),
            colour='tyre',
        )
        _joint(
            robot,
            joint,
            'continuous',
            BASE_FRAME,
            f'{side}_wheel_link',
            (0.0, y, 0.0),
            (0.0, 0.0, 0.0),
            axis=(0.0, 1.0, 0.0),
        )
    _sensor_links(robot, x80sv_static_transforms(config))
    return _serialise(robot)


def ardrone_urdf() -> str:
    """A xacro-free URDF of the AR.Drone 2.0: the indoor hull as a box, sonar and camera frames."""
    robot = ET.Element('robot', name='ardrone2')
    _materials(robot, {'hull': (0.9, 0.9, 0.9, 0.8)})
    _link(robot, BASE_FRAME, ('box', {'size': _fmt(ARDRONE_HULL)}), colour='hull')
    _sensor_links(robot, ardrone_static_transforms())
    return _serialise(robot)
