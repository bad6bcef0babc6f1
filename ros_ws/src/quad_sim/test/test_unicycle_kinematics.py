"""unicycle: (3.1)-(3.3), exact arcs, limits, encoder quantisation."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quad_sim.unicycle import (
    encoder_count,
    integrate_differential_drive,
    integrate_unicycle,
    saturate_wheel_speeds,
    slew_limit,
    twist_from_wheel_speeds,
    wheel_speeds_from_twist,
    wrap_angle,
    wrap_encoder,
)

R, L = 0.085, 0.283


def test_wheel_mapping_3_3_values():
    # pure forward: both wheels v/R; pure turn: ±ωL/2R
    assert wheel_speeds_from_twist(0.17, 0.0, R, L) == pytest.approx((2.0, 2.0))
    left, right = wheel_speeds_from_twist(0.0, 1.0, R, L)
    assert right == pytest.approx(L / (2 * R)) and left == pytest.approx(-L / (2 * R))


@settings(max_examples=200, deadline=None)
@given(st.floats(-2, 2), st.floats(-5, 5))
def test_wheel_mapping_round_trip(v, omega):
    left, right = wheel_speeds_from_twist(v, omega, R, L)
    assert twist_from_wheel_speeds(left, right, R, L) == pytest.approx((v, omega), abs=1e-12)


def test_constant_twist_gives_exact_circle_arc():
    v, omega, T = 0.3, 0.8, 2.5
    x0, y0, yaw0 = 1.0, -2.0, 0.4
    radius = v / omega
    cx, cy = x0 - radius * math.sin(yaw0), y0 + radius * math.cos(yaw0)  # centre to the left
    x, y, yaw = integrate_unicycle((x0, y0, yaw0), v, omega, T)
    assert yaw == pytest.approx(yaw0 + omega * T, abs=1e-15)
    assert x == pytest.approx(cx + radius * math.sin(yaw), abs=1e-12)
    assert y == pytest.approx(cy - radius * math.cos(yaw), abs=1e-12)
    # many small steps land on the same point (the arc is exact, not Euler)
    pose = (x0, y0, yaw0)
    for _ in range(2500):
        pose = integrate_unicycle(pose, v, omega, T / 2500)
    assert pose == pytest.approx((x, y, yaw), abs=1e-10)


def test_straight_line_and_tiny_turn_limits():
    assert integrate_unicycle((0, 0, math.pi / 2), 0.5, 0.0, 2.0) == pytest.approx((0.0, 1.0, math.pi / 2))
    exact = integrate_unicycle((0, 0, 0), 1.0, 1e-3, 1.0)
    tiny = integrate_unicycle((0, 0, 0), 1.0, 1e-7, 1.0)
    assert exact[0] == pytest.approx(2 * math.sin(5e-4) / 1e-3 * math.cos(5e-4), abs=1e-14)
    assert tiny == pytest.approx((1.0, 5e-8, 1e-7), abs=1e-14)


def test_differential_drive_3_1_matches_unicycle():
    left, right = 3.0, 5.0
    v, omega = R * (right + left) / 2, R * (right - left) / L
    assert integrate_differential_drive((0, 0, 0), left, right, R, L, 1.3) == pytest.approx(
        integrate_unicycle((0, 0, 0), v, omega, 1.3)
    )


def test_limits():
    assert saturate_wheel_speeds(20.0, 10.0, 10.0) == (10.0, 5.0)  # curvature kept
    assert saturate_wheel_speeds(-3.0, 2.0, 10.0) == (-3.0, 2.0)
    assert slew_limit(0.0, 5.0, 2.0, 0.5) == 1.0
    assert slew_limit(0.0, -5.0, 2.0, 0.5) == -1.0
    assert slew_limit(0.9, 1.0, 2.0, 0.5) == 1.0


def test_encoder_quantisation():
    n = 756
    assert encoder_count(2 * math.pi, n) == 756
    assert encoder_count(2 * math.pi * 10 / n, n) == 10  # exactly on an edge
    assert encoder_count(2 * math.pi * 10.6 / n, n) == 10  # floor between edges
    assert encoder_count(-2 * math.pi * 0.5 / n, n) == -1
    angles = np.linspace(-20, 20, 101)
    counts = np.array([encoder_count(a, n) for a in angles])
    assert np.all(np.abs(counts - angles * n / (2 * math.pi)) < 1.0)
    assert wrap_encoder(32768 + 5, 32768) == 5 and wrap_encoder(-1, 32768) == 32767


def test_wrap_angle():
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert wrap_angle(-math.pi) == pytest.approx(-math.pi)
