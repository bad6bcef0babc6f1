"""Individual behaviours (§3.1.2.1) with the dissertation's settings of §6.1, on quad_sim's unicycle.

The dissertation's Figures 6.1–6.4 came from a Simulink toolbox that drives a *bicycle* model
(steering-angle and speed limits); here the plant is the unicycle (3.2) the behaviours were derived
for, so the final values differ. Each test asserts this implementation's value, and where it
departs from the dissertation's number says why.
"""

import math

import numpy as np
import pytest

from nav_fsm.behaviour_sim import simulate_behaviour
from nav_fsm.behaviours import (
    FollowCircle,
    FollowLine,
    MoveToPoint,
    MoveToPose,
    PursuePoint,
    check_pose_gains,
    polar_coordinates,
)
from nav_fsm.geometry import wrap_angle


def test_wrapped_heading_error_takes_the_short_way_round():
    # from φ = π to the goal straight "down" (φ_g = −π/2): e = −3π/2, e' = +π/2 (3.7)
    behaviour = MoveToPoint((0.0, -1.0), k_v=0.5, k_h=4.0)
    v, omega = behaviour.command((0.0, 0.0, math.pi))
    assert omega == pytest.approx(4.0 * math.pi / 2)
    assert v == pytest.approx(0.5)
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)


def test_move_to_point_dissertation_case():
    """(5, 9, π) → (5, 5), K_v = 0.5, K_h = 4, 10 s (Figure 6.1; dissertation: (4.9920, 5.0036)).

    Once the heading is aligned, (3.9) on the unicycle gives ρ̇ = −K_v ρ, so ρ(10 s) ≈ 4·e^{−5}
    = 0.027 m plus the time lost turning: the unicycle stops 0.029 m short, along the approach line.
    The dissertation's 3.6 mm residual comes from the bicycle toolbox, whose speed law differs.
    """
    trajectory = simulate_behaviour(MoveToPoint((5.0, 5.0), k_v=0.5, k_h=4.0), (5.0, 9.0, math.pi), 10.0)
    x, y, phi = trajectory.final_pose
    assert x == pytest.approx(4.9946, abs=1e-3)
    assert y == pytest.approx(5.0282, abs=1e-3)
    rho = math.hypot(x - 5.0, y - 5.0)
    assert 4.0 * math.exp(-5.0) < rho < 4.0 * math.exp(-5.0 * 0.95)
    assert wrap_angle(phi + math.pi / 2) == pytest.approx(0.0, abs=0.2)  # arrived heading "down"
    # the dissertation's point lies within 3 cm of ours: same law, different plant
    assert math.hypot(x - 4.9920, y - 5.0036) < 0.03
    # the distance never grows: v ≥ 0 and the heading loop turns it round first
    rho_t = np.hypot(trajectory.pose[:, 0] - 5.0, trajectory.pose[:, 1] - 5.0)
    assert np.all(np.diff(rho_t) <= 1e-12)


def test_move_to_pose_stability_conditions_are_checked():
    check_pose_gains(3.0, 8.0, -3.0)
    for gains in ((0.0, 8.0, -3.0), (3.0, 8.0, 0.5), (3.0, 2.0, -3.0)):
        with pytest.raises(ValueError, match='stability'):
            MoveToPose((0, 0, 0), *gains)


def test_move_to_pose_dissertation_case():
    """(5, 9, π) → (5, 5, π), K_ρ = 3, K_α = 8, K_β = −3 (Figure 6.2; dissertation (4.9451, 5.0004, 2.7693)).

    The goal is exactly abeam (α = π/2), the edge of the forward case (3.12). On the unicycle the
    closed loop (3.14) is exponentially stable (linearised poles −3 and the roots of λ² + 5λ + 9),
    so in 10 s it converges to the pose to within a micrometre and 1e-4 rad; the bicycle toolbox's
    steering limit left the dissertation's robot 0.37 rad short of the goal heading.
    """
    trajectory = simulate_behaviour(MoveToPose((5.0, 5.0, math.pi), 3.0, 8.0, -3.0), (5.0, 9.0, math.pi), 10.0)
    x, y, phi = trajectory.final_pose
    assert (x, y) == pytest.approx((5.0, 5.0), abs=1e-5)
    assert wrap_angle(phi - math.pi) == pytest.approx(0.0, abs=1e-4)
    assert trajectory.command[0, 0] > 0  # drove forwards: goal abeam counts as in front
    rho, alpha, beta = polar_coordinates(trajectory.pose[100], (5.0, 5.0, math.pi))
    assert rho < 0.4 and abs(beta) < 1.0


def test_move_to_pose_reverses_when_the_goal_is_behind():
    # goal 3 m behind, same heading: α = π ∉ (−π/2, π/2] → drive backwards with v < 0 throughout
    trajectory = simulate_behaviour(MoveToPose((5.0, 5.0, 0.0)), (8.0, 5.0, 0.0), 10.0)
    moving = np.abs(trajectory.command[:, 0]) > 1e-9
    assert np.all(trajectory.command[moving, 0] < 0)
    assert trajectory.final_pose[:2] == pytest.approx((5.0, 5.0), abs=1e-5)
    assert wrap_angle(trajectory.final_pose[2]) == pytest.approx(0.0, abs=1e-4)
    # behind and off to the side, facing away: still reverses and reaches the pose
    trajectory = simulate_behaviour(MoveToPose((0.0, 0.0, math.pi / 2)), (1.0, -2.0, -math.pi / 2), 15.0)
    assert trajectory.command[0, 0] < 0
    assert trajectory.final_pose[:2] == pytest.approx((0.0, 0.0), abs=1e-3)
    assert wrap_angle(trajectory.final_pose[2] - math.pi / 2) == pytest.approx(0.0, abs=1e-3)


def test_follow_line_dissertation_gains():
    """Line x − 2y + 4 = 0 from (8, 5, π/2), K_d = 0.5, K_h = 1, v = 1 m/s, 10 s (Figure 6.3)."""
    line = FollowLine((1.0, -2.0, 4.0), speed=1.0, k_d=0.5, k_h=1.0)
    start = (8.0, 5.0, math.pi / 2)
    trajectory = simulate_behaviour(line, start, 10.0)
    d0 = abs(line.distance(start))
    d = np.abs([line.distance(p) for p in trajectory.pose])
    assert d0 == pytest.approx(2.0 / math.sqrt(5.0))
    assert d[-1] < 0.02 * d0 + 0.01  # on the line after 10 s
    assert wrap_angle(trajectory.final_pose[2] - line.heading) == pytest.approx(0.0, abs=0.02)
    assert np.all(trajectory.command[:, 0] == 1.0)  # constant speed
    # a lightly damped approach: it crosses the line once (overshoot 0.55 m at 2.5 s), then settles
    assert d[200:300].max() == pytest.approx(0.549, abs=0.01)
    assert d[800:].max() < 0.025


def test_follow_circle_pursuit_with_pi_speed_loop():
    """Pursuit point on the unit circle at 0.2 Hz, K_h = 5, PI (K_P, K_I) = (1.0, 0.5) (Figure 6.4).

    The following distance d_l is not given in the dissertation; 0.5 m is used. The integral term
    supplies the steady speed (≈ 2π·0.2·r) at zero following error (3.21).
    """
    behaviour = FollowCircle(radius=1.0, frequency=0.2, distance=0.5, k_h=5.0, k_p=1.0, k_i=0.5)
    trajectory = simulate_behaviour(behaviour, (0.0, 0.0, 0.0), 20.0)
    errors = np.array([behaviour.following_error(p, t) for p, t in zip(trajectory.pose, trajectory.time)])
    last_cycle = trajectory.time >= 15.0
    assert np.abs(errors[last_cycle]).max() < 0.01
    radius = np.hypot(trajectory.pose[last_cycle, 0], trajectory.pose[last_cycle, 1])
    assert radius.mean() == pytest.approx(1.0, abs=0.01)  # robot ends up on the circle itself
    speed = trajectory.command[last_cycle, 0]
    assert speed.mean() == pytest.approx(2 * math.pi * 0.2 * radius.mean(), rel=0.02)
    assert behaviour.speed_loop.integral > 0  # the I term carries the speed


def test_pursuit_of_a_fixed_point_stops_at_the_distance():
    behaviour = PursuePoint(lambda t: (2.0, 0.0), distance=0.5, k_h=5.0, k_p=1.0, k_i=0.5)
    trajectory = simulate_behaviour(behaviour, (0.0, 0.0, 0.0), 30.0)
    assert behaviour.following_error(trajectory.pose[-1], 30.0) == pytest.approx(0.0, abs=0.02)


def test_bad_behaviour_parameters_are_rejected():
    with pytest.raises(ValueError):
        MoveToPoint((0, 0), k_v=-1.0)
    with pytest.raises(ValueError):
        FollowLine((0.0, 0.0, 1.0))
    with pytest.raises(ValueError):
        PursuePoint(lambda t: (0, 0), distance=-1.0)
    with pytest.raises(ValueError):
        simulate_behaviour(MoveToPoint((0, 0)), (1, 1, 0), duration=-1.0)
