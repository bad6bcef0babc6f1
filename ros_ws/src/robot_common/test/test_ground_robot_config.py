"""robot_config: the X80SV parameter file → RobotConfig, dotted ROS names both ways."""

import math

import pytest
import yaml

from robot_common.robot_config import (
    RangeSensorSpec,
    RobotConfig,
    default_config_path,
    load_robot_config,
    load_robot_parameters,
    robot_config_from_parameters,
    robot_parameters,
)


def test_default_file_is_the_x80sv_config():
    path = default_config_path()
    assert path.name == 'x80sv.yaml' and path.parent.parent.name == 'robot_common'
    config = load_robot_config()
    assert config.wheel_radius == 0.085
    assert config.wheel_separation == 0.283
    assert config.encoder_counts_per_rev == 756
    assert config.encoder_wrap == 32768
    assert config.footprint_radius == 0.195
    assert (config.left_motor_sign, config.right_motor_sign) == (1, -1)
    assert [s.frame_id for s in config.ir_sensors] == [f'ir_{i}_link' for i in range(7)]
    assert [s.frame_id for s in config.sonar_sensors] == [f'sonar_{i}_link' for i in range(3)]
    sonar = config.sensor('sonar_1_link')
    assert (sonar.x, sonar.y, sonar.yaw) == (0.1915, 0.0, 0.0)
    assert sonar.radiation_type == 'ultrasound' and sonar.max_range == 2.55
    assert config.sensor('ir_5_link').yaw == pytest.approx(math.pi, abs=1e-4)
    assert config.max_wheel_angular_speed == pytest.approx(1.0 / 0.085)


def test_parameters_round_trip_through_dotted_names():
    config = load_robot_config()
    flat = robot_parameters(config)
    assert flat['robot.wheel_radius'] == 0.085
    assert flat['sensors.ir_0_link.pose'] == [0.1497, 0.1, 0.589]
    assert flat == {k: v for k, v in load_robot_parameters().items()}
    assert robot_config_from_parameters(flat) == config


def test_missing_and_bad_parameters_are_clear_errors(tmp_path):
    flat = robot_parameters(load_robot_config())
    del flat['robot.wheel_radius']
    with pytest.raises(ValueError, match='robot.wheel_radius'):
        robot_config_from_parameters(flat)
    flat = robot_parameters(load_robot_config())
    flat['sensors.ir_2_link.radiation_type'] = 'laser'
    with pytest.raises(ValueError, match='radiation_type'):
        robot_config_from_parameters(flat)
    flat = robot_parameters(load_robot_config())
    flat['robot.wheel_separation'] = -0.1
    with pytest.raises(ValueError, match='wheel_separation'):
        robot_config_from_parameters(flat)
    with pytest.raises(FileNotFoundError):
        load_robot_config(tmp_path / 'missing.yaml')


def test_other_parameter_file_roots(tmp_path):
    flat = robot_parameters(load_robot_config())
    tree = {}
    for key, value in flat.items():
        node = tree
        *parents, leaf = key.split('.')
        for p in parents:
            node = node.setdefault(p, {})
        node[leaf] = value
    tree['robot']['wheel_radius'] = 0.1
    path = tmp_path / 'robot.yaml'
    path.write_text(yaml.safe_dump({'unicycle_sim': {'ros__parameters': tree}}))
    assert load_robot_config(path).wheel_radius == 0.1


def test_spec_validation():
    with pytest.raises(ValueError, match='min_range'):
        RangeSensorSpec('s', 0, 0, 0, 0.1, 1.0, 0.5, 0.0, 'infrared')
    spec = RangeSensorSpec('s', 0, 0, 0, 0.1, 0.1, 0.5, 0.0, 'infrared')
    with pytest.raises(ValueError, match='duplicate'):
        RobotConfig(0.1, 0.3, 100, 1000, 0.2, 1.0, 1.0, 0.5, 1.0, 0, 1, 1, -1, sensors=(spec, spec))
