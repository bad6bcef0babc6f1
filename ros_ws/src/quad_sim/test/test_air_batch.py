"""Vectorised batch simulation of altitude loops (sweeps, Monte Carlo)."""

import control
import numpy as np
import pytest

from quad_sim.altitude_plants import NOMINAL_KG, NOMINAL_TAU
from quad_sim.batch import PLANTS, proportional_velocity_controller, simulate_altitude_batch
from quad_sim.drone_sim import DroneSimulator


def p_controller(kp):
    return lambda t, y, r: kp * (r - y)


def test_table_7_9_delay_sweep_first_order_p_control():
    """Table 7.9: first-order plant (K = 1), P control K_p = 1.31 with the ±1 m/s vertical-speed
    saturation, 1 m step, T_d = K·T_s swept. Dissertation: M_o / t_p per row below."""
    rows = [  # (Td, Mo %, tp s) from Table 7.9
        (0.325, 0.419, 2.340),
        (0.364, 2.067, 2.080),
        (0.368, 2.298, 2.080),
        (0.371, 2.429, 2.080),
    ]
    td = np.array([r[0] for r in rows])
    res = simulate_altitude_batch(
        p_controller(1.31), 1.0, 6.0, plant='first_order', Kg=1.0, actuator_delay=td, control_period=0.001
    )
    assert res.altitude.shape == (4, 6000)
    for i, (_, mo, tp) in enumerate(rows):
        info = control.step_info(res.altitude[i], T=res.time, yfinal=1.0)
        assert info['Overshoot'] == pytest.approx(mo, abs=0.05)
        assert info['PeakTime'] == pytest.approx(tp, abs=0.03)
    # and Td = 4 Ts = 0.26 s gives no overshoot (Table 7.9, first row)
    res = simulate_altitude_batch(
        p_controller(1.31), 1.0, 6.0, plant='first_order', Kg=1.0, actuator_delay=0.26, control_period=0.001
    )
    assert control.step_info(res.altitude[0], T=res.time, yfinal=1.0)['Overshoot'] < 0.01


@pytest.mark.parametrize('plant', PLANTS)
def test_batch_equals_separate_runs(plant):
    delays = np.array([0.0, 0.1, 0.37])
    payloads = np.array([0.0, 0.05, 0.1])
    limit = (-50.0, 50.0) if plant == 'double_integrator' else (-1.0, 1.0)
    kw = dict(plant=plant, payload_time=1.0, u_limit=limit, z0=0.5)
    ctrl = (lambda t, y, r: 20.0 * (r - y)) if plant == 'double_integrator' else p_controller(1.31)
    together = simulate_altitude_batch(ctrl, 1.0, 2.0, actuator_delay=delays, payload=payloads, **kw)
    for i in range(3):
        alone = simulate_altitude_batch(ctrl, 1.0, 2.0, actuator_delay=delays[i], payload=payloads[i], **kw)
        assert np.allclose(together.altitude[i], alone.altitude[0], rtol=0, atol=1e-12)


def test_nonlinear_vertical_batch_agrees_with_the_drone_simulator():
    """Same P loop at T_s = 0.065 s, 1 m → 2 m: the vectorised vertical model vs the full 12-state
    DroneSimulator (onboard loop at 200 Hz)."""
    kp = 1.31
    sim = DroneSimulator()
    sim.takeoff()
    sim.advance(5.0)
    zs = []
    for _ in range(int(6.0 / 0.065)):
        z = sim.observation().position[2]
        zs.append(z)
        sim.set_command(0, 0, max(-1.0, min(1.0, kp * (2.0 - z))), 0)
        sim.advance(0.065)
    res = simulate_altitude_batch(p_controller(kp), 2.0, 6.0, plant='nonlinear', z0=zs[0])
    assert np.max(np.abs(res.altitude[0, : len(zs)] - np.array(zs))) < 0.01
    assert res.altitude[0, -1] == pytest.approx(2.0, abs=0.01)


def test_payload_gives_the_predicted_steady_state_error():
    """A payload Δm makes the vertical-speed loop sink at τ g Δm / m; under P control that leaves
    e = τ g Δm / (m Kg K_p)."""
    kp = 1.31
    payload = np.array([0.0, 0.05, 0.1, 0.2])
    res = simulate_altitude_batch(p_controller(kp), 1.0, 8.0, plant='reduced2', payload=payload, payload_time=0.0)
    expected = NOMINAL_TAU * 9.81 * payload / (0.453 * NOMINAL_KG * kp)
    assert np.allclose(1.0 - res.altitude[:, -1], expected, atol=1e-3)
    nonlinear = simulate_altitude_batch(p_controller(kp), 1.0, 8.0, plant='nonlinear', payload=payload)
    assert np.all(np.diff(1.0 - nonlinear.altitude[:, -1]) > 0)  # heavier → larger sag


def test_sensor_delay_shifts_the_measurement_exactly():
    res = simulate_altitude_batch(
        proportional_velocity_controller(2.0, 0.3), 1.0, 5.0, plant='reduced2', sensor_delay=np.array([0.0, 0.13])
    )
    assert np.allclose(res.measured[0], res.altitude[0])
    assert np.allclose(res.measured[1, 2:], res.altitude[1, :-2], atol=1e-12)  # 0.13 s = 2 T_s


def test_setpoint_callable_noise_and_determinism():
    def setpoint(t):
        return np.full(5, 1.0 if t < 2.0 else 2.0)

    a = simulate_altitude_batch(p_controller(1.0), setpoint, 3.0, n=5, noise_std=0.01, seed=4)
    b = simulate_altitude_batch(p_controller(1.0), setpoint, 3.0, n=5, noise_std=0.01, seed=4)
    c = simulate_altitude_batch(p_controller(1.0), setpoint, 3.0, n=5, noise_std=0.01, seed=5)
    assert np.array_equal(a.altitude, b.altitude) and not np.array_equal(a.altitude, c.altitude)
    assert np.all(a.setpoint[:, -1] == 2.0)
    assert np.all(np.abs(a.command) <= 1.0)
    assert np.std(a.measured[:, 10] - a.altitude[:, 10]) > 0.002


def test_bad_input_raises():
    with pytest.raises(ValueError):
        simulate_altitude_batch(p_controller(1.0), 1.0, 1.0, plant='magic')
    with pytest.raises(ValueError):
        simulate_altitude_batch(p_controller(1.0), 1.0, 1.0, actuator_delay=[0.1, 0.2], payload=[0, 0, 0])
    with pytest.raises(ValueError):
        simulate_altitude_batch(p_controller(1.0), 1.0, 1.0, tau=-1.0)
