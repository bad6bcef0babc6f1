"""Onboard flight controller: attitude PD (3.60)-(3.62), position PD (3.71)-(3.74), gravity
feed-forward (3.64), on the 12-state model with sample-and-hold at 200 Hz."""

import math

import pytest

from quad_sim.flight_controller import Command, OnboardFlightController, attitude_pd_torque, altitude_pd_thrust
from quad_sim.quadrotor import PRESETS, QuadrotorModel, hover_state, rotor_speeds_for_wrench, wrench_from_rotor_speeds


def _fly(controller, state, command, seconds, params=PRESETS['ardrone2'], period=0.005, step=0.001):
    model = QuadrotorModel(params)
    hold = int(round(period / step))
    thrust, torque = 0.0, (0.0, 0.0, 0.0)
    for k in range(int(round(seconds / step))):
        if k % hold == 0:
            T, tq = controller.update(state, command, period)
            thrust, *tq = wrench_from_rotor_speeds(params, rotor_speeds_for_wrench(params, T, tq))
            torque = tuple(tq)
        state = model.step_rk4(state, thrust, torque, step)
    return state


def test_pd_laws_and_feed_forward():
    assert attitude_pd_torque(2.0, 0.5, 0.1, 0.0, 0.2) == pytest.approx(2.0 * 0.1 - 0.5 * 0.2)
    p = PRESETS['dissertation_sim']
    assert altitude_pd_thrust(10.0, 5.0, 1.0, 1.0, 0.0, p.mass) == pytest.approx(
        4 * p.thrust_coefficient * (math.sqrt(p.mass * 9.81 / (4 * p.thrust_coefficient))) ** 2
    )  # (3.64) at the set point


def test_attitude_pd_tracks_a_tilt_reference():
    c = OnboardFlightController(PRESETS['ardrone2'])
    s = _fly(c, hover_state(2.0), Command(tilt_forward=1.0, hover=False), 0.4)
    assert s[4] == pytest.approx(0.21, abs=0.01) and abs(s[3]) < 1e-6  # pitch at euler_angle_max
    s = _fly(c, hover_state(2.0), Command(tilt_left=-0.5, hover=False), 0.4)
    assert s[3] == pytest.approx(0.105, abs=0.01)  # tilt right → +roll


def test_position_pd_brings_the_vehicle_to_the_hold_point():
    """(3.73): desired tilt from the yaw-rotated position error; yawed by 1 rad to exercise (3.74)."""
    c = OnboardFlightController(PRESETS['ardrone2'])
    s = hover_state(1.0, yaw=1.0)
    c.hold = (1.0, -0.5, 2.0)
    s = _fly(c, s, Command(hover=True), 15.0)
    assert (s[0], s[1], s[2]) == pytest.approx((1.0, -0.5, 2.0), abs=0.05)
    assert s[5] == pytest.approx(1.0, abs=0.01)


def test_yaw_rate_reference_via_3_62():
    c = OnboardFlightController(PRESETS['dissertation_sim'])
    """The yaw torque b(ω2²+ω4²-ω1²-ω3²) is weak (b = 5.97e-8): the rate takes ~2-3 s to build."""
    s = _fly(c, hover_state(1.0), Command(yaw_rate=0.8, hover=False), 6.0, params=PRESETS['dissertation_sim'])
    assert s[11] == pytest.approx(0.8, abs=0.03)
    assert s[2] == pytest.approx(1.0, abs=0.02)
    s = _fly(c, s, Command(yaw_rate=0.0, hover=False), 6.0, params=PRESETS['dissertation_sim'])
    assert abs(s[11]) < 0.03
