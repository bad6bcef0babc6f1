"""robot_common.robot_description: the frame trees and URDFs agree with the robots' description data."""

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from elementary_rotations import rx, ry, rz

from robot_common.robot_config import load_robot_config
from robot_common.robot_description import (
    ARDRONE_HULL,
    BASE_FRAME,
    LEFT_WHEEL_JOINT,
    RIGHT_WHEEL_JOINT,
    ardrone_static_transforms,
    ardrone_urdf,
    quaternion_from_rpy,
    x80sv_static_transforms,
    x80sv_urdf,
)


def rotation_matrix(q):
    x, y, z, w = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def numbers(text):
    return [float(v) for v in text.split()]


@pytest.fixture(scope='module')
def config():
    return load_robot_config()


def test_every_x80sv_range_sensor_has_its_frame_at_its_pose(config):
    transforms = {t.child: t for t in x80sv_static_transforms(config)}
    assert set(transforms) == {s.frame_id for s in config.sensors}
    assert len(transforms) == 10  # 7 IR + 3 sonar in x80sv.yaml
    for spec in config.sensors:
        t = transforms[spec.frame_id]
        assert t.parent == BASE_FRAME
        assert t.translation == pytest.approx((spec.x, spec.y, 0.0))
        # the sensor's +x axis (the Range axis) points along its yaw in base_link
        axis = rotation_matrix(t.rotation) @ [1.0, 0.0, 0.0]
        assert axis == pytest.approx([math.cos(spec.yaw), math.sin(spec.yaw), 0.0], abs=1e-12)
        assert sum(v * v for v in t.rotation) == pytest.approx(1.0)


def test_ardrone_frames_are_ardrone_autonomys_camera_transforms():
    transforms = {t.child: t for t in ardrone_static_transforms()}
    front, bottom, sonar = (
        transforms['front_camera_optical_frame'],
        transforms['bottom_camera_optical_frame'],
        transforms['sonar_link'],
    )
    assert front.translation == (0.21, 0.0, 0.0) and bottom.translation == (0.0, -0.02, 0.0)
    # ardrone_autonomy's RPY (-90, 0, -90) deg: an optical frame, z forward, x right, y down
    r = rotation_matrix(front.rotation)
    assert r @ [0, 0, 1] == pytest.approx([1, 0, 0], abs=1e-12)
    assert r @ [1, 0, 0] == pytest.approx([0, -1, 0], abs=1e-12)
    assert r @ [0, 1, 0] == pytest.approx([0, 0, -1], abs=1e-12)
    # RPY (180, 0, 90) deg: the bottom camera looks down
    assert rotation_matrix(bottom.rotation) @ [0, 0, 1] == pytest.approx([0, 0, -1], abs=1e-12)
    assert rotation_matrix(bottom.rotation) @ [1, 0, 0] == pytest.approx([0, 1, 0], abs=1e-12)
    # the sonar's Range axis points down
    assert rotation_matrix(sonar.rotation) @ [1, 0, 0] == pytest.approx([0, 0, -1], abs=1e-12)
    assert {t.parent for t in transforms.values()} == {BASE_FRAME}


def test_quaternion_from_rpy_is_the_urdf_fixed_axis_convention():
    roll, pitch, yaw = 0.3, -0.7, 1.9
    assert rotation_matrix(quaternion_from_rpy(roll, pitch, yaw)) == pytest.approx(rz(yaw) @ ry(pitch) @ rx(roll))


def joints_by_name(root):
    return {j.get('name'): j for j in root.findall('joint')}


def test_x80sv_urdf_parses_with_the_wheel_joints_and_every_sensor(config):
    root = ET.fromstring(x80sv_urdf(config))
    assert root.tag == 'robot'
    links = {link.get('name') for link in root.findall('link')}
    assert links == {BASE_FRAME, 'left_wheel_link', 'right_wheel_link', *(s.frame_id for s in config.sensors)}
    joints = joints_by_name(root)
    for name, y in ((LEFT_WHEEL_JOINT, config.wheel_separation / 2), (RIGHT_WHEEL_JOINT, -config.wheel_separation / 2)):
        joint = joints[name]
        assert joint.get('type') == 'continuous' and joint.find('parent').get('link') == BASE_FRAME
        assert numbers(joint.find('origin').get('xyz')) == pytest.approx([0.0, y, 0.0])
        assert numbers(joint.find('axis').get('xyz')) == [0.0, 1.0, 0.0]
    wheel = root.find("link[@name='left_wheel_link']/visual/geometry/cylinder")
    assert float(wheel.get('radius')) == pytest.approx(config.wheel_radius)
    body = root.find(f"link[@name='{BASE_FRAME}']/visual/geometry/cylinder")
    assert float(body.get('radius')) == pytest.approx(config.footprint_radius)
    for transform in x80sv_static_transforms(config):
        joint = next(j for j in joints.values() if j.find('child').get('link') == transform.child)
        assert joint.get('type') == 'fixed' and joint.find('parent').get('link') == BASE_FRAME
        assert numbers(joint.find('origin').get('xyz')) == pytest.approx(transform.translation, abs=1e-6)
        assert numbers(joint.find('origin').get('rpy')) == pytest.approx(transform.rpy, abs=1e-5)
    # every joint's links exist: a tree rooted at base_link
    children = [j.find('child').get('link') for j in joints.values()]
    assert sorted(children) == sorted(links - {BASE_FRAME})


def test_x80sv_urdf_follows_the_parameters_not_constants(config):
    from dataclasses import replace

    wider = replace(config, wheel_separation=0.4, wheel_radius=0.1)
    root = ET.fromstring(x80sv_urdf(wider))
    assert numbers(joints_by_name(root)[LEFT_WHEEL_JOINT].find('origin').get('xyz'))[1] == pytest.approx(0.2)
    assert float(root.find("link[@name='right_wheel_link']/visual/geometry/cylinder").get('radius')) == 0.1


def test_ardrone_urdf_parses_with_the_hull_and_every_frame():
    root = ET.fromstring(ardrone_urdf())
    links = {link.get('name') for link in root.findall('link')}
    assert links == {BASE_FRAME, *(t.child for t in ardrone_static_transforms())}
    assert numbers(root.find(f"link[@name='{BASE_FRAME}']/visual/geometry/box").get('size')) == list(ARDRONE_HULL)
    for transform in ardrone_static_transforms():
        joint = next(j for j in root.findall('joint') if j.find('child').get('link') == transform.child)
        assert joint.get('type') == 'fixed'
        rpy = numbers(joint.find('origin').get('rpy'))
        expected = rotation_matrix(transform.rotation)
        assert rotation_matrix(quaternion_from_rpy(*rpy)) == pytest.approx(expected, abs=1e-5)


def test_a_non_finite_sensor_pose_is_refused_with_its_frame_name():
    from robot_common.robot_description import _fixed

    with pytest.raises(ValueError, match='base_link -> ir_9_link'):
        _fixed('base_link', 'ir_9_link', (0.0, math.nan, 0.0), (0.0, 0.0, 0.0))
