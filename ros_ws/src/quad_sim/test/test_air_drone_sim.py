"""DroneSimulator: the AR.Drone emulator core (flight states, command semantics, delays, payload)."""

import math

import control
import numpy as np
import pytest
import scipy.optimize

from quad_sim.altitude_plants import NOMINAL_KG, NOMINAL_TAU, reduced_second_order
from quad_sim.drone_sim import MODELS, DroneSimulator
from robot_common.ardrone_interface import FlightState


def _hovering(model='nonlinear', **kw):
    sim = DroneSimulator(model=model, **kw)
    sim.takeoff()
    sim.advance(5.0)
    assert sim.flight_state == FlightState.HOVERING
    return sim


@pytest.mark.parametrize('model', MODELS)
def test_takeoff_climbs_to_one_metre_and_land_lands(model):
    sim = DroneSimulator(model=model)
    assert sim.flight_state == FlightState.LANDED
    sim.set_command(0, 0, 1.0, 0)  # ignored on the ground
    sim.advance(1.0)
    assert sim.observation().position[2] == 0.0
    sim.takeoff()
    sim.advance(0.3)
    assert sim.flight_state == FlightState.TAKING_OFF and sim.observation().position[2] > 0.0
    sim.hover()
    sim.advance(5.0)
    obs = sim.observation()
    assert sim.flight_state == FlightState.HOVERING
    assert obs.position[2] == pytest.approx(1.0, abs=0.05)
    assert abs(obs.velocity[2]) < 0.05
    assert obs.linear_acceleration[2] == pytest.approx(9.81, abs=0.1)
    sim.land()
    sim.advance(0.2)
    assert sim.flight_state == FlightState.LANDING and sim.observation().velocity[2] < 0
    sim.advance(5.0)
    obs = sim.observation()
    assert sim.flight_state == FlightState.LANDED and obs.position[2] == 0.0 and obs.rotor_speeds == (0.0,) * 4
    assert obs.linear_acceleration[2] == pytest.approx(9.81)
    assert obs.battery_percent < 100.0


@pytest.mark.parametrize('model', ['nonlinear', 'double_integrator', 'reduced2'])
def test_vertical_speed_command_to_altitude_fits_kg_over_tau_s2_plus_s(model):
    """Identify Kg/(τs²+s) (3.116) from the simulated vz-command → altitude response, as §3.2.6.2
    did on flight data; the onboard vertical-speed loop is tuned to give Kg = 0.9451, τ = 0.1304."""
    sim = _hovering(model)
    z0, t0 = sim.observation().position[2], sim.time
    ts, zs, us = [], [], []
    for u in (0.5, -0.3, 0.8, 0.0, -0.6, 0.4, -0.2, 0.0):
        sim.set_command(0, 0, u, 0)
        for _ in range(100):
            ts.append(sim.time - t0)
            zs.append(sim.observation().position[2] - z0)
            us.append(u)
            sim.advance(0.005)
    ts, zs, us = map(np.array, (ts, zs, us))

    def residual(p):
        return control.forced_response(reduced_second_order(*p), ts, us).outputs - zs

    fit = scipy.optimize.least_squares(residual, [1.0, 0.2], bounds=([0.1, 0.01], [3.0, 2.0]))
    kg, tau = fit.x
    assert kg == pytest.approx(NOMINAL_KG, rel=0.02)
    assert tau == pytest.approx(NOMINAL_TAU, rel=0.04)
    assert np.sqrt(np.mean(fit.fun**2)) < 0.005


def _vz_step_onset(actuator_delay=0.0, sensor_delay=0.0, field='position'):
    sim = _hovering(actuator_delay=actuator_delay, sensor_delay=sensor_delay)
    z0 = sim.observation().position[2]
    t_cmd = sim.time
    sim.set_command(0, 0, 0.5, 0)
    while sim.time < t_cmd + 2.0:
        sim.advance(0.001)
        obs = sim.observation()
        z = obs.position[2] if field == 'position' else obs.sonar_altitude
        if z > z0 + 0.002:
            return sim.time - t_cmd
    raise AssertionError('no response')


@pytest.mark.parametrize('delay', [0.1, 0.37])
def test_actuator_delay_shifts_the_response(delay):
    base = _vz_step_onset()
    delayed = _vz_step_onset(actuator_delay=delay)
    assert delayed - base == pytest.approx(delay, abs=0.006)  # within one control period


def test_sensor_delay_shifts_what_the_drone_reports():
    base = _vz_step_onset(field='sonar')
    delayed = _vz_step_onset(sensor_delay=0.2, field='sonar')
    assert delayed - base == pytest.approx(0.2, abs=0.006)


def test_delays_change_at_run_time():
    sim = _hovering()
    sim.set_delays(actuator=0.25)
    assert sim.actuator_delay == 0.25
    z0 = sim.observation().position[2]
    sim.set_command(0, 0, 0.5, 0)
    sim.advance(0.2)
    assert sim.observation().position[2] == pytest.approx(z0, abs=1e-3)
    sim.advance(0.3)
    assert sim.observation().position[2] > z0 + 0.05
    with pytest.raises(ValueError):
        sim.set_delays(sensor=-1.0)


def test_tilt_fractions_yaw_rate_and_hover_hold_rep103():
    sim = _hovering()
    x0, y0, _ = sim.observation().position
    sim.set_command(0.5, 0.0, 0.0, 0.0)  # half of euler_angle_max, nose down → +x
    sim.advance(1.0)
    obs = sim.observation()
    assert obs.euler[1] == pytest.approx(0.5 * 0.21, abs=0.01)
    assert obs.velocity[0] > 0.5 and obs.position[0] > x0 + 0.2
    assert obs.position[2] == pytest.approx(1.0, abs=0.05)
    sim.set_command(0.0, 0.5, 0.0, 0.0)  # tilt left → +y, roll right-side-up (negative)
    sim.advance(1.0)
    obs = sim.observation()
    assert obs.euler[0] == pytest.approx(-0.5 * 0.21, abs=0.01) and obs.velocity[1] > 0.5
    sim.hover()  # all-zero: stop and hold position
    sim.advance(6.0)
    held = sim.observation()
    assert sim.flight_state == FlightState.HOVERING
    assert np.hypot(*held.velocity[:2]) < 0.05
    sim.advance(2.0)
    assert (
        np.hypot(held.position[0] - sim.observation().position[0], held.position[1] - sim.observation().position[1])
        < 0.05
    )
    yaw0 = sim.observation().euler[2]
    sim.set_command(0, 0, 0, 0.5)  # counter-clockwise yaw rate (torque-limited build-up)
    sim.advance(2.0)
    obs = sim.observation()
    assert sim.flight_state == FlightState.FLYING
    assert obs.angular_velocity[2] == pytest.approx(0.5, abs=0.02)
    assert 0.8 < obs.euler[2] - yaw0 < 1.0


def test_commands_are_clamped_and_nan_rejected():
    sim = _hovering()
    sim.set_command(0, 0, 5.0, 0)  # beyond control_vz_max = 1 m/s
    sim.advance(1.5)
    assert sim.observation().velocity[2] == pytest.approx(NOMINAL_KG * 1.0, abs=0.02)
    with pytest.raises(ValueError):
        sim.set_command(float('nan'), 0, 0, 0)
    with pytest.raises(ValueError):
        DroneSimulator(model='quantum')


def test_emergency_toggles_motors_off_and_back_to_landed():
    sim = _hovering()
    sim.toggle_emergency()
    sim.advance(1.0)
    obs = sim.observation()
    assert sim.flight_state == FlightState.EMERGENCY and obs.rotor_speeds == (0.0,) * 4 and obs.position[2] == 0.0
    sim.toggle_emergency()
    assert sim.flight_state == FlightState.LANDED
    sim.takeoff()
    sim.advance(5.0)
    assert sim.flight_state == FlightState.HOVERING


@pytest.mark.parametrize('model', MODELS)
def test_payload_step_makes_the_hovering_drone_sink(model):
    """Case 3 of §5.6.2: an instantaneous payload step at 1 m; the firmware's loop does not know
    the mass, so the drone sags (the outer altitude controller has to compensate)."""
    sim = _hovering(model)
    sim.set_command(0, 0, 0, 0)  # zero vertical speed, not the position-holding hover
    sim.advance(0.5)
    z_before = sim.observation().position[2]
    sim.add_payload(0.1)
    sim.advance(1.0)
    obs = sim.observation()
    assert obs.payload_mass == pytest.approx(0.1)
    sink_rate = NOMINAL_TAU * 9.81 * 0.1 / 0.453
    if model == 'arx2':
        assert obs.position[2] < z_before - 0.1
    else:
        assert -obs.velocity[2] == pytest.approx(sink_rate, rel=0.15)


def test_payload_schedule_applies_steps_at_their_times():
    sim = DroneSimulator()
    sim.schedule_payload([(1.0, 0.05), (2.0, 0.0)])
    sim.advance(0.99)
    assert sim.payload_mass == 0.0
    sim.advance(0.02)
    assert sim.payload_mass == pytest.approx(0.05)
    assert sim.body.params.mass == pytest.approx(0.503)
    sim.advance(1.0)
    assert sim.payload_mass == 0.0 and sim.body.params.mass == pytest.approx(0.453)


def test_hanging_payload_swings_and_disturbs_the_vehicle():
    """Case 2 of §5.6.2: 100 g on a 0.45 m rope; a swinging pendulum (period 2π√(L/g) ≈ 1.35 s)
    pushes the hovering vehicle back and forth and its weight loads the hover."""
    sim = _hovering()
    pendulum = sim.attach_hanging_payload(mass=0.1, length=0.45)
    pendulum.deflect(angle_x=0.3)
    xs, angles = [], []
    for _ in range(400):
        sim.advance(0.01)
        xs.append(sim.observation().position[0])
        angles.append(pendulum.r[0])
    xs, angles = np.array(xs), np.array(angles)
    # the rope stays taut at its length
    assert math.sqrt(sum(c * c for c in pendulum.r)) == pytest.approx(0.45, rel=1e-3)
    # the swing oscillates near the pendulum period (coupling shortens it slightly)
    crossings = np.where(np.diff(np.sign(angles - angles.mean())) != 0)[0]
    period = 2 * np.mean(np.diff(crossings)) * 0.01
    assert 1.0 < period < 1.45
    # the vehicle is dragged back and forth (reaction), unlike an unloaded hover
    assert np.ptp(xs[100:]) > 0.01
    assert sim.observation().payload_mass == pytest.approx(0.1)


def test_noise_is_seeded_and_deterministic():
    def run(seed):
        sim = DroneSimulator(noise_std=0.01, seed=seed)
        sim.takeoff()
        out = []
        for _ in range(200):
            sim.advance(0.01)
            out.append(sim.observation().sonar_altitude)
        return np.array(out)

    a, b, c = run(1), run(1), run(2)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    assert 0.003 < np.std(a[-50:] - np.mean(a[-50:])) < 0.03


def test_advance_chunking_does_not_change_the_result():
    a, b = DroneSimulator(), DroneSimulator()
    for s in (a, b):
        s.takeoff()
        s.set_command(0.2, -0.1, 0.3, 0.2)
    a.advance(2.0)
    for _ in range(200):
        b.advance(0.01)
    assert a.time == b.time
    assert a.observation() == b.observation()


@pytest.mark.parametrize('model', ['double_integrator', 'reduced2', 'arx2', 'first_order'])
def test_emergency_in_the_air_falls_ballistically_for_linear_models(model):
    sim = _hovering(model)
    sim.toggle_emergency()
    sim.advance(0.3)
    obs = sim.observation()
    assert obs.position[2] == pytest.approx(1.0 - 0.5 * 9.81 * 0.3**2, abs=0.03)
    assert obs.velocity[2] == pytest.approx(-9.81 * 0.3, abs=0.1)
    sim.advance(1.0)
    assert sim.observation().position[2] == 0.0 and sim.observation().velocity[2] == 0.0
