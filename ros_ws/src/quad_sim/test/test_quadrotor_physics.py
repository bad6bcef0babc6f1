"""Physics of the 12-state quadrotor model, (3.39)-(3.58), and its linearisation (3.84)-(3.90)."""

import math

import control
import numpy as np
import pytest
from elementary_rotations import rx, ry, rz

from quad_sim.altitude_plants import double_integrator, double_integrator_gain
from quad_sim.quadrotor import (
    PRESETS,
    QuadrotorModel,
    QuadrotorParams,
    euler_rate_matrix,
    hover_rotor_speed,
    hover_state,
    inverse_mixer_matrix,
    mixer_matrix,
    rotation_matrix,
    rotor_speeds_for_wrench,
    wrench_from_rotor_speeds,
)


@pytest.mark.parametrize('name', sorted(PRESETS))
def test_hover_equilibrium_4a_w0_squared_equals_mg(name):
    p = PRESETS[name]
    w0 = hover_rotor_speed(p)
    assert 4 * p.thrust_coefficient * w0**2 == pytest.approx(p.mass * p.gravity, rel=1e-12)  # (3.64)
    d = QuadrotorModel(p).derivatives(hover_state(2.0, yaw=0.7), [w0] * 4)
    assert np.allclose(d, 0.0, atol=1e-12)


def test_hover_rotor_speeds_of_presets():
    assert hover_rotor_speed(PRESETS['dissertation_sim']) == pytest.approx(291.66, abs=0.01)
    w0 = hover_rotor_speed(PRESETS['ardrone2'])
    assert w0 == pytest.approx(160.28, abs=0.01)
    assert w0 < PRESETS['ardrone2'].rotor_speed_max == 250.0


def test_free_fall_with_motors_off():
    p = PRESETS['ardrone2']
    m = QuadrotorModel(p)
    s = hover_state(10.0)
    for _ in range(1000):  # 1 s at 1 ms
        s = m.step_rk4(s, 0.0, (0.0, 0.0, 0.0), 0.001)
    assert s[2] == pytest.approx(10.0 - 0.5 * 9.81, abs=1e-9)
    assert m.world_velocity(s)[2] == pytest.approx(-9.81, abs=1e-9)
    assert np.allclose([s[0], s[1], s[3], s[4], s[5]], 0.0)


def test_mixer_matrix_is_3_55_and_inverse_is_3_54():
    p = PRESETS['dissertation_sim']
    a, b, d = p.thrust_coefficient, p.drag_coefficient, p.arm_length
    C = mixer_matrix(p)
    assert np.array_equal(C, [[a, a, a, a], [0, -a * d, 0, a * d], [a * d, 0, -a * d, 0], [-b, b, -b, b]])
    assert np.allclose(C @ inverse_mixer_matrix(p), np.eye(4), atol=1e-12)
    assert np.allclose(inverse_mixer_matrix(p), np.linalg.inv(C), rtol=1e-12)
    assert np.linalg.matrix_rank(C) == 4


def _frd_wrench(p, speeds):
    """(T, τ) in the dissertation's z-down body frame straight from (3.39)-(3.53)."""
    return mixer_matrix(p) @ np.square(speeds)


def test_torque_signs_of_each_rotor_pair():
    p = PRESETS['dissertation_sim']
    w0 = hover_rotor_speed(p)
    a, b, d = p.thrust_coefficient, p.drag_coefficient, p.arm_length
    dw = 10.0
    # (3.49)/(3.50): roll torque d(T4 - T2); (3.51): pitch d(T1 - T3); (3.53): b(w2²+w4²-w1²-w3²)
    cases = {
        (0, 0, 0, 1): (d * a * ((w0 + dw) ** 2 - w0**2), 0.0, b * ((w0 + dw) ** 2 - w0**2)),
        (0, 1, 0, 0): (-d * a * ((w0 + dw) ** 2 - w0**2), 0.0, b * ((w0 + dw) ** 2 - w0**2)),
        (1, 0, 0, 0): (0.0, d * a * ((w0 + dw) ** 2 - w0**2), -b * ((w0 + dw) ** 2 - w0**2)),
        (0, 0, 1, 0): (0.0, -d * a * ((w0 + dw) ** 2 - w0**2), -b * ((w0 + dw) ** 2 - w0**2)),
    }
    for bump, (tx, ty, tz) in cases.items():
        speeds = [w0 + dw * k for k in bump]
        T, fx, fy, fz = _frd_wrench(p, speeds)
        assert (fx, fy, fz) == pytest.approx((tx, ty, tz), rel=1e-12, abs=1e-15)
        # the model's FLU torques are the same vector in the z-up body frame: (τx, -τy, -τz)
        T2, gx, gy, gz = wrench_from_rotor_speeds(p, speeds)
        assert (T2, gx, gy, gz) == pytest.approx((T, fx, -fy, -fz), rel=1e-12, abs=1e-15)
    # physical meaning in FLU: rotor 4 (left) faster → left side up → +roll rate
    m = QuadrotorModel(p)
    dstate = m.derivatives(hover_state(1.0), [w0, w0, w0, w0 + dw])
    assert dstate[9] > 0 and abs(dstate[10]) < 1e-12
    # rotor 1 (front) faster → nose up → negative FLU pitch (positive pitch is nose down)
    assert m.derivatives(hover_state(1.0), [w0 + dw, w0, w0, w0])[10] < 0
    # pair 2+4 faster, 1+3 slower (same total thrust) → yaw torque of (3.53) → clockwise seen from
    # above in the z-down frame, i.e. negative yaw acceleration in FLU
    dz = m.derivatives(hover_state(1.0), [w0 - dw, w0 + dw, w0 - dw, w0 + dw])
    assert dz[11] < 0 and abs(dz[9]) < 1e-12 and abs(dz[10]) < 1e-12


def test_rotor_speeds_for_wrench_inverts_and_saturates():
    p = PRESETS['ardrone2']
    wrench = (p.weight * 1.1, 0.01, -0.02, 0.001)
    speeds = rotor_speeds_for_wrench(p, wrench[0], wrench[1:])
    assert wrench_from_rotor_speeds(p, speeds) == pytest.approx(wrench, rel=1e-9)
    speeds = rotor_speeds_for_wrench(p, 100.0, (0, 0, 0))
    assert speeds == (250.0,) * 4
    assert wrench_from_rotor_speeds(p, (400.0, -5.0, 250.0, 250.0))[0] == pytest.approx(
        3 * p.thrust_coefficient * 250.0**2
    )


def test_rotation_and_euler_rate_matrices():
    R = rotation_matrix(0.1, -0.2, 0.3)
    assert np.allclose(R @ R.T, np.eye(3)) and np.linalg.det(R) == pytest.approx(1.0)

    # ZYX: R = Rz(yaw) Ry(pitch) Rx(roll)
    assert np.allclose(R, rz(0.3) @ ry(-0.2) @ rx(0.1))
    assert np.allclose(euler_rate_matrix(0.0, 0.0), np.eye(3))
    # the model's kinematics use exactly (3.57)/(3.58)
    s = [0, 0, 1, 0.1, -0.2, 0.3, 0.5, -0.4, 0.3, 0.2, -0.1, 0.05]
    d = QuadrotorModel(PRESETS['ardrone2']).derivatives_wrench(s, 0.0, (0, 0, 0))
    assert np.allclose(d[0:3], R @ s[6:9])
    assert np.allclose(d[3:6], euler_rate_matrix(0.1, -0.2) @ s[9:12])


def test_gyroscopic_coupling_of_euler_equation():
    p = QuadrotorParams(mass=1.0, inertia=(0.01, 0.02, 0.03))
    s = hover_state(1.0)
    s[9], s[10] = 1.0, 2.0  # p, q
    d = QuadrotorModel(p).derivatives_wrench(s, p.weight, (0.0, 0.0, 0.0))
    assert d[11] == pytest.approx(-(0.02 - 0.01) * 1.0 * 2.0 / 0.03)


def _altitude_dynamics(p, z, vz, dw):
    """(z, ż) derivative of the full model at level attitude with all rotors at ω0 + Δω."""
    m = QuadrotorModel(p)
    s = hover_state(z)
    s[8] = vz
    w = hover_rotor_speed(p) + dw
    d = m.derivatives(s, [w] * 4)
    return np.array([d[2], d[8]])


@pytest.mark.parametrize('name,expected_b', [('ardrone2', 0.1224), ('dissertation_sim', None)])
def test_linearisation_about_hover_matches_3_87_to_3_90(name, expected_b):
    p = PRESETS[name]
    h = 1e-4
    x0 = (1.0, 0.0, 0.0)
    A = np.column_stack(
        [
            (_altitude_dynamics(p, 1.0 + h, 0.0, 0.0) - _altitude_dynamics(p, 1.0 - h, 0.0, 0.0)) / (2 * h),
            (_altitude_dynamics(p, 1.0, h, 0.0) - _altitude_dynamics(p, 1.0, -h, 0.0)) / (2 * h),
        ]
    )
    B = (_altitude_dynamics(p, *x0[:2], h) - _altitude_dynamics(p, *x0[:2], -h)) / (2 * h)
    lin = double_integrator(p)
    assert np.allclose(A, lin.A, atol=1e-8)
    assert np.allclose(B, np.asarray(lin.B).ravel(), rtol=1e-6)
    b = 4 * math.sqrt(p.gravity * p.thrust_coefficient / p.mass)
    assert B[1] == pytest.approx(b, rel=1e-6) == pytest.approx(double_integrator_gain(p))
    if expected_b is not None:
        assert round(B[1], 4) == expected_b
    # (3.90): G_p(s) = 4 sqrt(ga/m) / s²
    tf = control.ss2tf(lin)
    assert np.allclose(np.asarray(tf.num[0][0]).ravel()[-1], b)
    assert np.allclose(np.asarray(tf.den[0][0]).ravel(), [1.0, 0.0, 0.0])


def test_table_7_3_gains_follow_from_b():
    """acker on (3.89) with B = 0.1224 reproduces Table 7.3's K = [30.14 24.51] for -1.5 ± 1.2i."""
    lin = double_integrator(PRESETS['ardrone2'])
    K = control.acker(lin.A, lin.B, [-1.5 + 1.2j, -1.5 - 1.2j])
    assert np.allclose(K, [[30.14, 24.51]], atol=0.01)
    K = control.acker(lin.A, lin.B, [-3.0 + 1.2j, -3.0 - 1.2j])
    assert np.allclose(K, [[85.28, 49.01]], atol=0.01)


def test_payload_updates_mass_and_inertia_consistently():
    p = PRESETS['ardrone2']
    q = p.with_payload(0.1)
    assert q.mass == pytest.approx(0.553)
    assert np.allclose(np.array(q.inertia) / np.array(p.inertia), 0.553 / 0.453)
    assert hover_rotor_speed(q) > hover_rotor_speed(p)
    with pytest.raises(ValueError):
        p.with_payload(-1.0)
    with pytest.raises(ValueError):
        QuadrotorParams(mass=float('nan'))


def test_mixer_desaturation_keeps_thrust_over_yaw():
    p = PRESETS['dissertation_sim']
    T = p.weight * 1.6
    speeds = rotor_speeds_for_wrench(p, T, (0.0, 0.0, 0.5))  # far beyond the yaw authority
    thrust, tx, ty, tz = wrench_from_rotor_speeds(p, speeds)
    assert thrust == pytest.approx(T, rel=1e-9) and tz > 0 and abs(tx) < 1e-12 and abs(ty) < 1e-12
    clipped = wrench_from_rotor_speeds(p, rotor_speeds_for_wrench(p, T, (0.0, 0.0, 0.5), desaturate=False))
    assert clipped[0] != pytest.approx(T, rel=0.05)  # plain clipping loses the thrust
    # within the limits desaturation changes nothing
    small = rotor_speeds_for_wrench(p, T, (0.01, -0.02, 0.001))
    assert small == pytest.approx(rotor_speeds_for_wrench(p, T, (0.01, -0.02, 0.001), desaturate=False))
