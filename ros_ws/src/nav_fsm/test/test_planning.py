"""Point-mass planning vectors (§3.1.2.2.1–3.1.2.2.4) and their tracking (§3.1.2.2.6)."""

import math

import numpy as np
import pytest

from nav_fsm.geometry import rotation, wrap_angle
from nav_fsm.planning import (
    avoid_obstacle_gain,
    avoid_obstacles,
    blend,
    blending_weight,
    clear_shot,
    enough_progress,
    follow_wall,
    follow_wall_direction,
    go_to_goal,
    go_to_goal_gain,
    integrate_point_mass,
    nearest_boundary,
    path_clear,
    wall_following_vector,
)
from nav_fsm.tracking import HeadingPidTracker, LookAheadTracker, approach_speed_limit, limit_twist, make_tracker


def test_go_to_goal_gain_never_faster_far_from_the_goal():
    """Figure 3.9a: K falls with ‖e‖, ‖u‖ = K‖e‖ rises monotonically but never beyond a."""
    a, b = 0.3, 4.0
    distance = np.linspace(0.0, 50.0, 2001)
    gain = go_to_goal_gain(distance, a, b)
    speed = gain * distance
    assert gain[0] == pytest.approx(a * b)
    assert np.all(np.diff(gain) < 0)
    assert np.all(np.diff(speed) >= -1e-15) and speed.max() <= a + 1e-15
    assert speed[-1] == pytest.approx(a, rel=1e-6)
    u = go_to_goal((1.0, 1.0), (4.0, 5.0), a, b)
    assert np.linalg.norm(u) == pytest.approx(a * (1 - math.exp(-b * 5.0)))
    assert u / np.linalg.norm(u) == pytest.approx(np.array([0.6, 0.8]))
    # ė = −K(‖e‖)e is asymptotically stable: the error of the point mass (3.22) decays
    x = np.zeros(2)
    for _ in range(2000):
        x = integrate_point_mass(x, go_to_goal(x, (2.0, -1.0), a, b), 0.01)  # (3.22)
    assert x == pytest.approx(np.array([2.0, -1.0]), abs=1e-6)


def test_avoid_obstacle_gain_and_vector():
    """Figure 3.9b: ‖u_AO‖ = c/(‖e‖² + ε), away from the obstacle (ė = K e unstable)."""
    c, eps = 0.02, 0.05
    assert avoid_obstacle_gain(0.5, c, eps) * 0.5 == pytest.approx(c / (0.25 + eps))
    u, clearance = avoid_obstacles((0.0, 0.0), [[1.0, 0.0]], c, eps, body_radius=0.19)
    assert clearance == pytest.approx(0.81)
    assert u == pytest.approx(np.array([-c / (0.81**2 + eps), 0.0]))
    # the nearest of several points dominates; far points outside the influence do not count
    u, clearance = avoid_obstacles((0.0, 0.0), [[0.3, 0.0], [0.0, 0.9], [-5.0, 0.0]], c, eps, 0.19, 0.6)
    assert clearance == pytest.approx(0.11)
    assert u[0] < 0 and abs(u[1]) < 0.05 * abs(u[0])
    assert avoid_obstacles((0, 0), np.zeros((0, 2)), c, eps) == (pytest.approx(np.zeros(2)), math.inf)


def test_blending_3_23_3_24():
    assert blending_weight(0.0, 10.0) == 0.0
    assert blending_weight(0.1, 10.0) == pytest.approx(1 - math.exp(-1.0))
    u = blend([1.0, 0.0], [0.0, 1.0], 0.1, 10.0)
    alpha = 1 - math.exp(-1.0)
    assert u == pytest.approx(np.array([alpha, 1 - alpha]))


def test_follow_wall_rotations_3_25_to_3_27():
    u_ao = np.array([-1.0, 0.2])
    assert rotation(math.pi / 2) == pytest.approx(np.array([[0, -1], [1, 0]]))
    assert follow_wall(u_ao, 'ccw', 2.0) == pytest.approx(2.0 * np.array([[0, -1], [1, 0]]) @ u_ao)
    assert follow_wall(u_ao, 'cw', 2.0) == pytest.approx(2.0 * np.array([[0, 1], [-1, 0]]) @ u_ao)
    with pytest.raises(ValueError):
        follow_wall(u_ao, 'left')


def test_follow_wall_direction_3_28_3_29():
    # obstacle straight ahead (+x): u_AO points back (−x); goal ahead and to the left → clockwise
    # (u_FW^c = R(−π/2) u_AO points to +y), goal ahead and to the right → counter-clockwise
    u_ao = np.array([-1.0, 0.0])
    assert follow_wall(u_ao, 'cw') == pytest.approx(np.array([0.0, 1.0]))
    assert follow_wall_direction(np.array([1.0, 0.3]), u_ao) == 'cw'
    assert follow_wall_direction(np.array([1.0, -0.3]), u_ao) == 'ccw'


def test_leaving_follow_wall_3_30_to_3_32():
    assert enough_progress((1.0, 0.0), (3.0, 0.0), distance_at_switch=2.5)
    assert not enough_progress((1.0, 0.0), (3.0, 0.0), distance_at_switch=2.0)
    assert not enough_progress((1.0, 0.0), (3.0, 0.0), distance_at_switch=2.04, margin=0.05)
    assert clear_shot([-1.0, 0.0], [-0.5, 1.0])
    assert not clear_shot([-1.0, 0.0], [1.0, 1.0])
    # the line of sight to the goal, footprint-wide: a point 0.2 m off the line blocks a 0.27 m strip
    assert not path_clear((0, 0), (3, 0), [[0.4, 0.2]], half_width=0.27, look=0.6)
    assert path_clear((0, 0), (3, 0), [[0.4, 0.3]], half_width=0.27, look=0.6)
    assert path_clear((0, 0), (3, 0), [[0.8, 0.0]], half_width=0.27, look=0.6)  # beyond the look
    assert path_clear((0, 0), (3, 0), [[-0.3, 0.0]], half_width=0.27, look=0.6)  # behind


def test_wall_following_vector_holds_the_distance():
    normal = np.array([0.0, 1.0])  # wall below the robot, u_AO points up
    tangent = wall_following_vector(normal, 0.2, 'ccw', 0.2, 0.2, 5.0)
    assert tangent == pytest.approx(np.array([-0.2, 0.0]))  # R(π/2)(0, 1) = (−1, 0)
    too_far = wall_following_vector(normal, 0.4, 'ccw', 0.2, 0.2, 5.0)
    too_near = wall_following_vector(normal, 0.05, 'ccw', 0.2, 0.2, 5.0)
    assert too_far[1] < 0 < too_near[1]  # towards / away from the wall
    assert np.linalg.norm(too_far) == pytest.approx(0.2)


def test_nearest_boundary_ignores_a_second_boundary():
    # a wall 0.3 m below (points along y = −0.49) and an arena wall 0.55 m to the right
    wall = np.column_stack((np.linspace(-0.3, 0.3, 7), np.full(7, -0.49)))
    other = np.column_stack((np.full(5, 0.74), np.linspace(-0.2, 0.2, 5)))
    normal, clearance = nearest_boundary((0.0, 0.0), np.vstack((wall, other)), 0.19, 0.1)
    assert clearance == pytest.approx(0.3)
    assert normal == pytest.approx(np.array([0.0, 1.0]), abs=1e-9)
    u_all, _ = avoid_obstacles((0.0, 0.0), np.vstack((wall, other)), 0.02, 0.05, 0.19)
    assert abs(math.atan2(u_all[1], u_all[0]) - math.pi / 2) > 0.05  # the all-points mean is tilted


def test_heading_pid_tracking_3_33_to_3_35():
    tracker = HeadingPidTracker(kp=5.0, ki=0.0, kd=0.0, slow_when_turning=False)
    v, omega = tracker.track((0.0, 0.1), (0.0, 0.0, 0.0), 0.05)
    assert v == pytest.approx(0.1)  # (3.35)
    assert omega == pytest.approx(5.0 * math.pi / 2)  # (3.33)–(3.34)
    tracker = HeadingPidTracker(kp=5.0, ki=0.01, kd=0.1)
    v, omega = tracker.track((-0.1, 0.0), (0.0, 0.0, 0.1), 0.05)
    assert v == 0.0  # more than 90° off: turn first
    assert omega == pytest.approx(5.0 * wrap_angle(math.pi - 0.1) + 0.01 * wrap_angle(math.pi - 0.1) * 0.05)


def test_look_ahead_point_moves_exactly_with_u_3_36_to_3_38():
    tracker = LookAheadTracker(look_ahead=0.1)
    pose = (0.3, -0.2, 0.7)
    u = np.array([0.05, 0.12])
    v, omega = tracker.track(u, pose, 0.0)
    phi = pose[2]
    assert np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]]) @ [
        v,
        0.1 * omega,
    ] == pytest.approx(u)
    # (3.37): ẋ_n = ẋ − kφ̇ sin φ, ẏ_n = ẏ + kφ̇ cos φ, checked by a finite difference
    h = 1e-6
    moved = (pose[0] + v * math.cos(phi) * h, pose[1] + v * math.sin(phi) * h, phi + omega * h)
    velocity = (np.array(tracker.control_point(moved)) - np.array(tracker.control_point(pose))) / h
    assert velocity == pytest.approx(u, rel=1e-4)
    with pytest.raises(ValueError):
        make_tracker('pure_pursuit')


def test_speed_limits_keep_the_turn():
    assert limit_twist(1.0, 0.0, 0.5, 2.5) == (0.5, 0.0)
    v, omega = limit_twist(0.5, 5.0, 0.5, 2.5, max_wheel_speed=0.6, wheel_separation=0.283)
    assert omega == 2.5
    assert v == pytest.approx(0.6 - 2.5 * 0.283 / 2)
    v, omega = limit_twist(-0.5, -2.5, 0.5, 2.5, 1.0, 0.283)
    assert (v, omega) == (-0.5, -2.5)


def test_approach_speed_limit():
    points = np.array([[0.5, 0.0]])
    # 0.31 m from the footprint, stop at 0.02: at most 2·0.29 = 0.58 m/s head-on
    assert approach_speed_limit((0, 0, 0), 0.8, points, 0.19, 0.02, 2.0) == pytest.approx(0.58)
    # driving away or side-on is not limited; a point at the stop distance stops the approach
    assert approach_speed_limit((0, 0, math.pi), 0.8, points, 0.19, 0.02, 2.0) == 0.8
    assert approach_speed_limit((0, 0, math.pi / 2), 0.3, points, 0.19, 0.02, 2.0) == 0.3
    assert approach_speed_limit((0.29, 0, 0), 0.3, points, 0.19, 0.02, 2.0) == pytest.approx(0.0, abs=1e-12)
    assert approach_speed_limit((0.29, 0, 0), -0.3, points, 0.19, 0.02, 2.0) == -0.3
