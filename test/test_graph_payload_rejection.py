"""Payload rejection under the AR.Drone's 0.37 s loop delay, over ROS: quad_sim_node (AR.Drone
preset, nonlinear model, actuator_delay 0.37 s) flown by altitude_controller at 1.0 m; a 100 g
payload step on ``payload``; L1 and PIV hold the altitude (mean error 8–10 s after the step
< 3 cm, its standard deviation < 2 cm) and sag less than PV, flown in the same test.

Time: both nodes run on the simulator's /clock (``use_sim_time``, real-time factor 1); every
figure is computed from the controller's state messages, stamped in simulated time, and every
wait is on a simulated-time stamp with a generous wall deadline, so a slow machine only makes
the test take longer. The three flights run one after another (one /clock per domain).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import ros_harness
from adaptive_nav_interfaces.msg import ControllerState, FlightState
from std_msgs.msg import Empty, Float64

pytestmark = [pytest.mark.ros, pytest.mark.slow]

PAYLOAD_KG = 0.1
SETPOINT = 1.0
SETTLE_S = 6.0  # simulated seconds at 1.0 m before the step
WINDOW = (8.0, 10.0)  # simulated seconds after the step
WALL_TIMEOUT = 120.0  # per wait; simulated time normally needs a fraction of it
#: The node-level test: the dissertation's ±1 m/s command in SI (the flights use the launch file,
#: which gives the simulator and the controller the same control_vz_max, 1 m/s).
SI_CONTROLLER = {'output_units': 'si', 'control_vz_max': 1.0}


def _field(msg: ControllerState, name: str) -> float:
    """A field of the controller's state; ``time`` is the header stamp [s]."""
    if name == 'time':
        return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
    return getattr(msg, name)


def _fly(launcher, probe, controller: str) -> dict:
    """One flight; returns the sag and the error statistics after the payload step [m]."""
    ns = f'/{controller}'
    # the shipped launch file: the AR.Drone 2.0 preset, nonlinear model, real time, on /clock
    graph = launcher.launch(
        'adaptive_nav_bringup',
        'drone_sim.launch.yaml',
        f'namespace:={controller}',
        f'controller:={controller}',
        'model:=nonlinear',
        'delay:=0.37',
        'use_sim_time:=true',
        label=f'drone_sim {controller}',
    )
    for label in ('quad_sim_node-1', 'altitude_controller-1'):
        graph.wait_for_output(ros_harness.ready_line(label), timeout=60)
    states = probe.subscribe(FlightState, f'{ns}/state')
    signals = probe.subscribe(ControllerState, f'{ns}/altitude_controller/state')
    takeoff = probe.publisher(Empty, f'{ns}/takeoff')
    setpoint = probe.publisher(Float64, f'{ns}/altitude_setpoint')
    payload = probe.publisher(Float64, f'{ns}/payload')
    probe.wait_for_subscriber_node(f'{ns}/takeoff', 'quad_sim')
    probe.wait_for_subscriber_node(f'{ns}/payload', 'quad_sim')
    probe.wait_for_subscriber_node(f'{ns}/altitude_setpoint', 'altitude_controller')
    takeoff.publish(Empty())
    states.wait(1, WALL_TIMEOUT, lambda m: m.label == 'hovering')
    setpoint.publish(Float64(data=SETPOINT))
    first = signals.wait(1, WALL_TIMEOUT)[0]
    t_start = _field(first, 'time')
    signals.wait(1, WALL_TIMEOUT, lambda m: _field(m, 'time') >= t_start + SETTLE_S)
    t_step = _field(signals.snapshot()[-1], 'time')
    payload.publish(Float64(data=PAYLOAD_KG))
    signals.wait(1, WALL_TIMEOUT, lambda m: _field(m, 'time') >= t_step + WINDOW[1] + 0.2)
    msgs = signals.snapshot()
    graph.shutdown()  # SIGINT to ./launch stops both nodes (its exit code is checked after the test)
    t = np.array([_field(m, 'time') for m in msgs])
    error = SETPOINT - np.array([_field(m, 'altitude') for m in msgs])
    before = (t >= t_step - 2.0) & (t < t_step)
    after = t >= t_step
    window = (t >= t_step + WINDOW[0]) & (t <= t_step + WINDOW[1])
    assert window.sum() >= 20, f'{controller}: only {window.sum()} samples in the window'
    internal = {name: _field(msgs[-1], name) for name in ('integrator', 'sigma_hat', 'omega_hat')}
    return {
        'sag': float(error[after].max()),
        'mean': float(error[window].mean()),
        'std': float(error[window].std()),
        'before': float(np.abs(error[before]).max()),
        **internal,
    }


def test_l1_and_piv_reject_a_payload_step_that_pv_does_not(launcher, probe):
    results = {name: _fly(launcher, probe, name) for name in ('pv', 'piv', 'l1')}
    for name, r in results.items():
        print(
            f'{name}: 100 g step at 1.0 m, 0.37 s delay: largest sag {r["sag"]:.3f} m, error 8-10 s after '
            f'mean {r["mean"]:.4f} m std {r["std"]:.4f} m (settled before: {r["before"]:.4f} m); '
            f'integrator {r["integrator"]:.3f}, sigma_hat {r["sigma_hat"]:.3f}, omega_hat {r["omega_hat"]:.3f}'
        )
    for name in ('piv', 'l1'):
        r = results[name]
        assert abs(r['mean']) < 0.03 and r['std'] < 0.02, (name, r)
        assert r['sag'] < results['pv']['sag'], (name, r['sag'], results['pv']['sag'])
    assert results['pv']['mean'] > 0.1  # PV's standing offset: what the other two remove
    # the internal signals are on the state message: PIV's integrator and L1's estimates moved
    assert results['piv']['integrator'] > 0.1 and math.isnan(results['pv']['integrator'])
    assert results['l1']['sigma_hat'] < -0.1 and math.isfinite(results['l1']['omega_hat'])


def _set_controller(probe, value: str):
    return probe.set_parameter('altitude_controller', 'controller', value)


def test_piv_and_l1_in_the_node_bumpless_stale_and_saturated(launcher, probe):
    """Run-time switch pv → piv → l1 (each starts at the PV-like law: no kick), their internal
    signals on altitude_controller/state, zero command on stale altitude, the ±1 m/s limit."""
    import time

    from geometry_msgs.msg import Twist
    from sensor_msgs.msg import Range

    ctl = launcher.run(
        'altitude_control', 'altitude_controller', params={'controller': 'pv', 'stale_timeout': 0.3, **SI_CONTROLLER}
    )
    ctl.wait_for_output('ready', timeout=30)
    sonar = probe.publisher(Range, 'sonar_height')
    setpoint = probe.publisher(Float64, 'altitude_setpoint')
    commands = probe.subscribe(Twist, 'cmd_vel')
    signals = probe.subscribe(ControllerState, 'altitude_controller/state')
    probe.wait_for_subscriber_node('sonar_height', 'altitude_controller')
    probe.wait_for_subscriber_node('altitude_setpoint', 'altitude_controller')

    def send(z, n):
        for _ in range(n):
            sonar.publish(Range(range=z, radiation_type=Range.ULTRASOUND, min_range=0.0, max_range=6.0))
            time.sleep(0.05)

    send(0.9, 4)
    setpoint.publish(Float64(data=1.0))
    send(0.9, 6)
    commands.wait(3, WALL_TIMEOUT)
    for kind, law, internal in (('piv', 2.0 * 0.1, 'integrator'), ('l1', 1.5 * 0.1, 'sigma_hat')):
        result = _set_controller(probe, kind)
        assert result.successful, result.reason
        signals.clear()
        send(0.9, 6)
        after = signals.wait(3, WALL_TIMEOUT, lambda m, internal=internal: math.isfinite(_field(m, internal)))
        assert abs(_field(after[0], 'control') - law) < 0.1, (kind, _field(after[0], 'control'))
        if kind == 'l1':
            assert _field(after[-1], 'omega_hat') == pytest.approx(0.9451, abs=0.05)
            assert math.isfinite(_field(after[-1], 'prediction_error'))
            assert math.isnan(_field(after[-1], 'integrator'))
    signals.clear()
    time.sleep(0.6)  # no altitude for longer than stale_timeout: zero vertical speed
    stale = signals.wait(2, WALL_TIMEOUT, lambda m: m.stale)[-1]
    assert _field(stale, 'control') == 0.0
    signals.clear()
    send(0.0, 8)  # back, 1 m below the setpoint: K_p · 1 m = 1.5 m/s, held at the limit
    saturated = signals.wait(1, WALL_TIMEOUT, lambda m: m.saturated)[-1]
    assert _field(saturated, 'control') == pytest.approx(1.0)
    assert saturated.control_unsaturated > 1.0 and saturated.output_units == ControllerState.UNITS_SI
    assert saturated.controller_name == 'l1'
    assert all(abs(m.linear.z) <= 1.0 + 1e-9 for m in commands.snapshot())
