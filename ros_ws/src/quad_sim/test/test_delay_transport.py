"""TransportDelay: Simulink Transport Delay semantics (time-stamped buffer, linear interpolation)."""

import numpy as np
import pytest

from quad_sim.transport_delay import TransportDelay


def _run_step(delay, step=0.001, t_step=0.2, duration=1.0):
    d = TransportDelay(delay)
    out = []
    for k in range(int(round(duration / step)) + 1):
        t = k * step
        d.push(t, 1.0 if t >= t_step else 0.0)
        out.append((t, d.sample(t)))
    return np.array(out)


@pytest.mark.parametrize('delay', [0.05, 0.37, 0.1234])
def test_step_appears_delay_later_within_one_step(delay):
    step = 0.001
    out = _run_step(delay, step)
    onset = out[np.argmax(out[:, 1] > 0.0), 0]
    full = out[np.argmax(out[:, 1] >= 1.0), 0]
    assert 0.2 + delay - step <= onset <= 0.2 + delay + step
    assert full - onset <= step + 1e-12
    assert full == pytest.approx(0.2 + delay, abs=step)


def test_zero_delay_is_exact_pass_through():
    d = TransportDelay(0.0)
    rng = np.random.default_rng(3)
    for k, v in enumerate(rng.normal(size=200)):
        d.push(k * 0.01, v)
        assert d.sample(k * 0.01) == v


def test_linear_interpolation_and_initial_value():
    d = TransportDelay(0.25, initial_value=-1.0)
    d.push(0.0, 0.0)
    d.push(1.0, 10.0)
    assert d.sample(0.1) == -1.0  # before the first sample + delay
    assert d.sample(0.75) == pytest.approx(5.0)
    assert d.sample(2.0) == 10.0  # past the last sample: hold


def test_delay_changes_at_run_time_and_arrays():
    d = TransportDelay(0.1, initial_value=np.zeros(2), max_delay=1.0)
    for k in range(1001):
        t = k * 0.001
        d.push(t, np.array([t, -t]))
    assert np.allclose(d.sample(1.0), [0.9, -0.9])
    d.delay = 0.5
    assert np.allclose(d.sample(1.0), [0.5, -0.5])
    d.delay = 0.0
    assert np.allclose(d.sample(1.0), [1.0, -1.0])
    with pytest.raises(ValueError):
        d.delay = 2.0
    with pytest.raises(ValueError):
        d.delay = float('nan')


def test_history_is_pruned_to_max_delay():
    d = TransportDelay(0.05, max_delay=0.1)
    for k in range(100000):
        d.push(k * 0.001, float(k))
    assert len(d) <= 102 + 4096
    assert d.sample(99.999) == pytest.approx(99999 - 50)


def test_time_must_not_decrease():
    d = TransportDelay(0.1)
    d.push(1.0, 1.0)
    d.push(1.0, 2.0)  # same time replaces
    assert d.sample(1.0 + 0.1) == 2.0
    with pytest.raises(ValueError):
        d.push(0.5, 0.0)


def test_a_refused_delay_names_its_line():
    with pytest.raises(ValueError, match=r'^sensor_delay must be a finite number of seconds in \[0, 2\], got 3.0$'):
        TransportDelay(3.0, max_delay=2.0, name='sensor_delay')
    with pytest.raises(ValueError, match='max_delay'):
        TransportDelay(0.0, max_delay=float('nan'))


@pytest.mark.parametrize('make_sim', ['ground', 'drone'])
def test_both_simulators_share_the_run_time_delay_controls(make_sim):
    """GroundRobotSim and DroneSimulator change their delays the same way; a refused value
    (negative, non-finite, beyond max_delay) changes neither delay."""
    from quad_sim.drone_sim import DroneSimulator
    from quad_sim.ground_sim import GroundRobotSim

    sim = GroundRobotSim(max_delay=1.0) if make_sim == 'ground' else DroneSimulator(max_delay=1.0)
    sim.set_delays(actuator=0.2, sensor=0.3)
    assert (sim.actuator_delay, sim.sensor_delay) == (0.2, 0.3)
    sim.set_delays(sensor=0.1)
    assert (sim.actuator_delay, sim.sensor_delay) == (0.2, 0.1)
    for bad in ({'actuator': 0.5, 'sensor': -1.0}, {'actuator': float('nan')}, {'sensor': 0.5, 'actuator': 2.0}):
        with pytest.raises(ValueError, match='actuator_delay|sensor_delay'):
            sim.set_delays(**bad)
        assert (sim.actuator_delay, sim.sensor_delay) == (0.2, 0.1)
