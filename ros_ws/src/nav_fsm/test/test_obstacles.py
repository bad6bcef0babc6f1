"""Range readings → world-frame obstacle points, REP 117 special values (X80SV sensor poses)."""

import math

import numpy as np
import pytest
from quad_sim.range_sensors import RangeSensorArray
from robot_common.robot_config import load_robot_config
from quad_sim.world import World

from nav_fsm.obstacles import ObstacleMemory, RangeGeometry

CONFIG = load_robot_config()


def test_a_reading_becomes_a_point_from_the_sensor_pose_and_odometry():
    geometry = RangeGeometry(CONFIG.sensors)
    i = geometry.index['ir_0_link']
    spec = CONFIG.sensor('ir_0_link')
    readings = {'ir_0_link': 0.5}
    pose = (1.0, 2.0, math.pi / 2)
    points, index, counts = geometry.world_points(pose, readings)
    assert list(index) == [i]
    bx = spec.x + 0.5 * math.cos(spec.yaw)
    by = spec.y + 0.5 * math.sin(spec.yaw)
    assert points[0] == pytest.approx(np.array([1.0 - by, 2.0 + bx]))  # rotated by +90°
    assert counts.returns == 1 and counts.invalid == len(CONFIG.sensors) - 1  # the others are missing


def test_rep117_values():
    geometry = RangeGeometry(CONFIG.sensors)
    n = len(CONFIG.sensors)
    readings = np.full(n, math.inf)
    readings[0] = -math.inf  # too close: a point at min_range
    readings[1] = math.nan  # invalid: dropped, counted
    readings[2] = 0.05  # finite below min_range (0.10): invalid
    readings[3] = 0.95  # finite beyond max_range (0.80): invalid
    readings[4] = 0.40
    points, index, counts = geometry.body_points(readings)
    assert list(index) == [0, 4]
    spec = CONFIG.sensors[0]
    assert points[0] == pytest.approx(
        np.array([spec.x + spec.min_range * math.cos(spec.yaw), spec.y + spec.min_range * math.sin(spec.yaw)])
    )
    assert (counts.returns, counts.no_return, counts.too_close, counts.invalid) == (1, n - 5, 1, 3)
    with pytest.raises(ValueError):
        geometry.body_points(np.zeros(3))


def test_points_lie_on_the_obstacles_of_a_simulated_world():
    """quad_sim's ray-cast IR readings, turned back into points, lie on the wall they hit."""
    world = World(bounds=[-2.0, -2.0, 2.0, 2.0], obstacles=[[[0.5, -1.0], [0.8, -1.0], [0.8, 1.0], [0.5, 1.0]]])
    ir = [s for s in CONFIG.sensors if s.radiation_type == 'infrared']
    geometry = RangeGeometry(ir)
    array = RangeSensorArray(ir, world)
    for pose in ((0.0, 0.0, 0.0), (0.1, 0.2, 0.3), (-0.1, -0.3, -0.2)):
        points, index, _ = geometry.world_points(pose, array.read(pose))
        assert len(points) >= 2
        for p in points:
            assert world.clearance(*p) < 0.02  # on an edge (narrow beam: within its width)


def test_sonar_echoes_beyond_the_trust_range_are_not_used():
    geometry = RangeGeometry(CONFIG.sensors, sonar_trust_range=1.0)
    readings = {s.frame_id: 1.5 for s in CONFIG.sonar_sensors}
    points, _, counts = geometry.body_points(readings)
    assert len(points) == 0 and counts.returns == 3


def test_memory_forgets_old_points():
    geometry = RangeGeometry(CONFIG.sensors)
    memory = ObstacleMemory(geometry, memory_time=1.0)
    memory.update(0.0, (0, 0, 0), {'ir_1_link': 0.3})
    memory.update(0.5, (0, 0, 0), {'ir_2_link': 0.3})
    assert len(memory.points) == 2
    memory.update(1.2, (0, 0, 0), {})
    assert len(memory.points) == 1
    assert memory.totals.returns == 2 and memory.totals.invalid == 3 * len(CONFIG.sensors) - 2
    current_only = ObstacleMemory(geometry, memory_time=0.0)
    current_only.update(0.0, (0, 0, 0), {'ir_1_link': 0.3})
    current_only.update(0.05, (0, 0, 0), {'ir_2_link': 0.3})
    assert len(current_only.points) == 1
