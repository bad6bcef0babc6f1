"""ground_sim: fixed-step robot simulation — arcs, limits, encoders, delays, collisions, seeds."""

import dataclasses
import math

import numpy as np
import pytest

from quad_sim.ground_sim import GroundRobotSim
from robot_common.robot_config import load_robot_config
from quad_sim.unicycle import integrate_unicycle, wrap_angle
from quad_sim.world import World

CONFIG = load_robot_config()
STIFF = dataclasses.replace(CONFIG, max_wheel_acceleration=1e9)  # no acceleration limit


def test_constant_command_traces_the_exact_arc():
    sim = GroundRobotSim(World(), STIFF, start=(0.5, -1.0, 0.3))
    sim.set_command(0.4, 0.9)
    sim.advance(3.0)
    x, y, yaw = integrate_unicycle((0.5, -1.0, 0.3), 0.4, 0.9, 3.0)
    assert sim.pose == pytest.approx((x, y, wrap_angle(yaw)), abs=1e-9)
    assert sim.velocity == pytest.approx((0.4, 0.9))
    assert sim.time == pytest.approx(3.0)
    left, right = sim.wheel_speeds
    assert right == pytest.approx((2 * 0.4 + 0.9 * CONFIG.wheel_separation) / (2 * CONFIG.wheel_radius))
    assert left == pytest.approx((2 * 0.4 - 0.9 * CONFIG.wheel_separation) / (2 * CONFIG.wheel_radius))


def test_acceleration_and_speed_limits():
    sim = GroundRobotSim(World(), CONFIG)
    sim.set_command(5.0, 0.0)  # clipped to max_linear_speed 0.5
    speeds, h = [], sim.step
    for _ in range(600):
        sim.advance(h)
        speeds.append(sim.wheel_speeds[0])
    rate = np.diff(np.r_[0.0, speeds]) / h * CONFIG.wheel_radius
    assert rate.max() <= CONFIG.max_wheel_acceleration + 1e-9
    assert speeds[99] * CONFIG.wheel_radius == pytest.approx(0.2, abs=1e-9)  # 2 m/s² × 0.1 s
    assert sim.velocity[0] == pytest.approx(CONFIG.max_linear_speed)
    # ramp 0.25 s (0.0625 m) then 0.35 s at 0.5 m/s
    assert sim.pose[0] == pytest.approx(0.0625 + 0.35 * 0.5, abs=1e-3)
    sim.set_command(0.0, 10.0)
    sim.advance(2.0)
    assert sim.velocity[1] == pytest.approx(CONFIG.max_angular_speed)
    sim.set_wheel_speed_targets(40.0, 20.0)  # over the 11.76 rad/s wheel limit
    sim.advance(2.0)
    limit = CONFIG.max_wheel_speed / CONFIG.wheel_radius
    assert sim.wheel_speeds == pytest.approx((limit, limit / 2))


def test_encoder_counts_follow_wheel_angle():
    sim = GroundRobotSim(World(), STIFF)
    sim.set_command(0.2, 0.0)
    sim.advance(1.5)
    angle = 0.3 / CONFIG.wheel_radius
    assert sim.wheel_angles == pytest.approx((angle, angle))
    expected = math.floor(angle * 756 / (2 * math.pi))
    assert sim.encoder_counts == (expected, expected)
    sim.set_command(-0.2, 0.0)
    sim.advance(3.0)
    assert sim.encoder_counts[0] in (-expected - 1, -expected)
    assert sim.encoder_positions[0] == sim.encoder_counts[0] % 32768


def test_actuator_delay_shifts_the_response():
    delay = 0.25
    sim = GroundRobotSim(World(), CONFIG, actuator_delay=delay)
    sim.set_command(0.3, 0.0)
    times, v = [], []
    for _ in range(500):
        sim.advance(sim.step)
        times.append(sim.time)
        v.append(sim.velocity[0])
    onset = times[int(np.argmax(np.array(v) > 0))]
    assert delay <= onset <= delay + 2 * sim.step
    sim.set_delays(actuator=0.0)
    sim.set_command(0.0, 0.0)
    sim.advance(0.2)
    assert sim.velocity[0] == pytest.approx(0.0)


def test_sensor_delay_reports_the_past():
    delay = 0.1
    sim = GroundRobotSim(World(), STIFF, sensor_delay=delay)
    sim.set_command(0.5, 0.0)
    sim.advance(0.05)
    assert sim.sensed_state().pose == (0.0, 0.0, 0.0)  # nothing happened 0.1 s ago
    sim.advance(0.95)
    seen = sim.sensed_state()
    assert seen.time == pytest.approx(0.9)
    assert seen.pose[0] == pytest.approx(0.5 * 0.9, abs=1e-9)
    assert sim.pose[0] == pytest.approx(0.5, abs=1e-9)
    assert seen.velocity == pytest.approx((0.5, 0.0))


def test_range_readings_frames_and_delay():
    world = World(bounds=[-1.0, -1.0, 1.0, 1.0])
    sim = GroundRobotSim(world, STIFF, sensor_noise=False, sensor_delay=0.2)
    readings = sim.range_readings()
    assert list(readings) == [s.frame_id for s in CONFIG.sensors]
    assert readings['sonar_1_link'] == pytest.approx(1.0 - 0.1915, abs=1e-9)
    assert readings['ir_5_link'] == math.inf  # 0.83 m behind, beyond 0.80 m
    sim.set_command(0.4, 0.0)
    sim.advance(1.0)  # now at x = 0.4; 0.2 s ago at 0.32
    assert sim.range_readings()['sonar_1_link'] == pytest.approx(1.0 - 0.32 - 0.1915, abs=1e-9)
    sim.set_delays(sensor=0.0)
    # ir_1 looks 11.25° left; its 5° beam's nearest ray is the one 2.5° closer to the wall normal
    expected = (1.0 - 0.4 - 0.1863) / math.cos(0.1963 - 0.0873 / 2)
    assert sim.range_readings()['ir_1_link'] == pytest.approx(expected, abs=1e-9)


def test_collision_stops_at_contact_and_is_counted():
    world = World(bounds=[-1.0, -1.0, 2.0, 1.0])
    sim = GroundRobotSim(world, CONFIG)
    sim.set_command(0.5, 0.0)
    sim.advance(5.0)
    assert sim.collided and sim.collision_count == 1
    assert sim.pose[0] == pytest.approx(2.0 - CONFIG.footprint_radius, abs=1e-6)
    assert sim.velocity == (0.0, 0.0)
    assert sim.clearance == pytest.approx(0.0, abs=1e-6)
    sim.set_command(-0.3, 0.0)  # backing off leaves the contact
    sim.advance(1.0)
    assert not sim.collided and sim.collision_count == 1
    assert sim.pose[0] < 2.0 - CONFIG.footprint_radius - 0.2
    sim.set_command(0.5, 0.0)  # a second impact is a second collision
    sim.advance(2.0)
    assert sim.collided and sim.collision_count == 2
    sim.set_command(0.0, 2.0)  # turning in place at the wall is possible
    sim.advance(0.5)
    # after a 0.14 s ramp
    assert sim.velocity[1] == pytest.approx(2.0) and sim.pose[2] == pytest.approx(1.0 - 0.1415, abs=0.005)


def test_collision_with_polygon_and_start_inside():
    box = [[1.0, -0.3], [1.4, -0.3], [1.4, 0.3], [1.0, 0.3]]
    sim = GroundRobotSim(World(obstacles=[box]), CONFIG)
    sim.set_command(0.5, 0.0)
    sim.advance(4.0)
    assert sim.collided and sim.pose[0] == pytest.approx(1.0 - CONFIG.footprint_radius, abs=1e-6)
    stuck = GroundRobotSim(World(obstacles=[box]), CONFIG, start=(1.2, 0.0, math.pi))
    assert stuck.collided and stuck.collision_count == 1
    stuck.set_command(0.5, 0.0)  # driving out is allowed
    stuck.advance(2.0)
    assert not stuck.collided and stuck.pose[0] < 1.0 - CONFIG.footprint_radius


def test_slip_and_seeded_noise_are_deterministic():
    slipping = GroundRobotSim(World(), STIFF, slip=0.1)
    slipping.set_command(0.2, 0.0)
    slipping.advance(1.0)
    assert slipping.pose[0] == pytest.approx(0.18)  # the ground sees 90 %
    assert slipping.wheel_angles[0] == pytest.approx(0.2 / CONFIG.wheel_radius)  # encoders see 100 %

    def run(seed):
        sim = GroundRobotSim(World(bounds=[-5, -5, 5, 5]), CONFIG, noise_std=0.05, seed=seed)
        sim.set_command(0.3, 0.4)
        sim.advance(5.0)
        return sim.pose, sim.range_readings()

    assert run(3) == run(3)
    assert run(3)[0] != run(4)[0]
    ideal = GroundRobotSim(World(), CONFIG)
    ideal.set_command(0.3, 0.4)
    ideal.advance(5.0)
    assert np.hypot(*np.subtract(run(3)[0][:2], ideal.pose[:2])) < 0.2


def test_bad_inputs():
    sim = GroundRobotSim(World(), CONFIG)
    with pytest.raises(ValueError, match='non-finite'):
        sim.set_command(math.nan, 0.0)
    assert sim.refused_commands == 1
    with pytest.raises(ValueError):
        sim.advance(-1.0)
    with pytest.raises(ValueError):
        GroundRobotSim(World(), CONFIG, step=0.0)
    with pytest.raises(ValueError):
        GroundRobotSim(World(), CONFIG, actuator_delay=-0.1)
    with pytest.raises(ValueError):
        sim.set_delays(sensor=math.inf)


def test_odd_advance_lengths_keep_time_exact():
    sim = GroundRobotSim(World(), STIFF)
    sim.set_command(0.1, 0.0)
    sim.advance(0.0105)
    assert sim.time == pytest.approx(0.0105, abs=1e-12)
    assert sim.pose[0] == pytest.approx(0.00105, abs=1e-12)
