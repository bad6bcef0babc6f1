"""range_sensors: ray-cast IR/sonar readings with REP 117 special values."""

import math

import numpy as np
import pytest

from quad_sim.range_sensors import RangeSensorArray, rays_for
from robot_common.robot_config import RangeSensorSpec, load_robot_config
from quad_sim.world import World


def spec(frame='s', x=0.0, y=0.0, yaw=0.0, fov=0.0, lo=0.1, hi=2.0, noise=0.0, kind='infrared'):
    return RangeSensorSpec(frame, x, y, yaw, fov, lo, hi, noise, kind)


def test_wall_at_one_metre_reads_one():
    world = World(obstacles=[[[1.0, -5.0], [1.2, -5.0], [1.2, 5.0], [1.0, 5.0]]])
    sensors = RangeSensorArray([spec()], world)
    assert sensors.read((0.0, 0.0, 0.0)) == [pytest.approx(1.0, abs=1e-12)]


def test_sensor_pose_offsets_in_base_link():
    world = World(bounds=[-3.0, -3.0, 3.0, 3.0])
    # mounted 0.2 m forward and 0.1 m left, looking left; robot at (1, 0) facing +y
    s = spec(x=0.2, y=0.1, yaw=math.pi / 2, hi=5.0)
    sensors = RangeSensorArray([s], world)
    # sensor origin in the world: (1 - 0.1, 0 + 0.2) = (0.9, 0.2), looking along -x → wall x=-3
    assert sensors.read((1.0, 0.0, math.pi / 2))[0] == pytest.approx(3.9, abs=1e-12)


def test_oblique_wall_and_fov_minimum():
    world = World(bounds=[-1.0, -10.0, 1.0, 10.0])  # walls at x = ±1
    narrow = RangeSensorArray([spec(hi=5.0)], world)
    angle = math.radians(60)
    assert narrow.read((0.0, 0.0, angle))[0] == pytest.approx(1 / math.cos(angle), abs=1e-12)
    # a 30° cone looking 60° off the wall normal: the nearest ray is the one at 45°
    cone = RangeSensorArray([spec(fov=math.radians(30), hi=5.0, kind='ultrasound')], world)
    assert cone.read((0.0, 0.0, angle))[0] == pytest.approx(1 / math.cos(math.radians(45)), abs=1e-12)
    assert rays_for(math.radians(30)) == 11 and rays_for(math.radians(5)) == 3 and rays_for(0.0) == 1


def test_polygon_target():
    world = World(obstacles=[[[0.5, 0.5], [1.0, 0.0], [0.5, -0.5], [1.5, 0.0]]])  # concave dart
    sensors = RangeSensorArray([spec()], world)
    assert sensors.read((0.0, 0.0, 0.0))[0] == pytest.approx(1.0)
    assert sensors.read((0.0, 0.0, math.pi))[0] == math.inf


def test_rep117_no_return_and_too_close():
    world = World(bounds=[-1.0, -1.0, 1.0, 1.0])
    sensors = RangeSensorArray([spec(hi=0.8), spec('near', hi=2.0, lo=0.1)], world)
    readings = sensors.read((0.95, 0.0, 0.0))
    assert readings[0] == -math.inf  # 0.05 m < min_range
    assert readings[1] == -math.inf
    far = sensors.read((-0.5, 0.0, 0.0))  # wall 1.5 m away: beyond 0.8, within 2.0
    assert far[0] == math.inf and far[1] == pytest.approx(1.5)
    assert all(math.isnan(r) for r in sensors.read((math.nan, 0.0, 0.0)))
    inside = RangeSensorArray([spec()], World(obstacles=[[[-1, -1], [1, -1], [1, 1], [-1, 1]]]))
    assert inside.read((0.0, 0.0, 0.0)) == [-math.inf]
    # a mount 0.2 m forward, pressed through the wall at x = 1 (footprint touching it)
    through = RangeSensorArray([spec(x=0.2)], World(bounds=[-1.0, -1.0, 1.0, 1.0]))
    assert through.read((0.85, 0.0, 0.0)) == [-math.inf]


def test_noise_is_seeded_and_sized():
    world = World(bounds=[-1.0, -1.0, 1.0, 1.0])

    def make():
        return RangeSensorArray([spec(noise=0.01)], world, rng=np.random.default_rng(7))

    a, b = make(), make()
    first = [a.read((0.0, 0.0, 0.0))[0] for _ in range(2000)]
    assert first == [b.read((0.0, 0.0, 0.0))[0] for _ in range(2000)]
    assert np.mean(first) == pytest.approx(1.0, abs=0.002)
    assert np.std(first) == pytest.approx(0.01, rel=0.1)


def test_x80sv_sensors_in_a_box():
    config = load_robot_config()
    world = World(bounds=[-0.5, -0.5, 0.5, 0.5])
    sensors = RangeSensorArray(config.sensors, world)
    readings = sensors.read_dict((0.0, 0.0, 0.0))
    assert list(readings) == [s.frame_id for s in config.sensors]
    assert readings['sonar_1_link'] == pytest.approx(0.5 - 0.1915, abs=1e-9)
    assert readings['ir_5_link'] == pytest.approx(0.5 - 0.17, abs=1e-6)  # looking back
    assert readings['ir_6_link'] == pytest.approx(0.35, abs=1e-6)  # looking left
    # sonar_0 at 45°: the cone's nearest ray is the 30° one towards the x = 0.5 wall
    expected = (0.5 - 0.1372) / math.cos(math.radians(30))
    assert readings['sonar_0_link'] == pytest.approx(expected, abs=1e-3)
