"""delay_estimator over ROS: quad_sim's first-order drone with a known actuator delay, closed by
altitude_controller's P loop (K_P = 1.31, T_s = 65 ms), setpoint steps from the test; the published
estimate must be the injected delay plus the loop's inherent sample delay, and follow a change of
the delay at run time."""

import math

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from sensor_msgs.msg import Range
from std_msgs.msg import Empty, Float64

from robot_common.node_runtime import from_time_msg
from altitude_control.nodes.altitude_controller import SPEC as CONTROLLER_SPEC
from altitude_control.nodes.delay_estimator import SPEC as ESTIMATOR_SPEC
from robot_common.ardrone_interface import TOPICS as DRONE_TOPICS
from ros_harness import wait_ready

pytestmark = [pytest.mark.ros]

#: The topics of the drone, the controller and the estimator, with their types.
GRAPH = DRONE_TOPICS + CONTROLLER_SPEC.topics + ESTIMATOR_SPEC.topics

ACTUATOR_DELAY = 0.3
TS = 0.065
REAL_TIME_FACTOR = 2.0
#: the estimate may exceed the injected delay by the loop's inherent sample delay: the age of the
#: sonar sample at the controller's (unsynchronised) tick, < T_s, the hold, and message latency
#: (a few ms of wall time, ×2 in simulated time); measured 0.33–0.36 s at 0.3 s, 0.55–0.56 s at 0.5 s.
LOW, HIGH = ACTUATOR_DELAY - 0.02, ACTUATOR_DELAY + TS + 0.04
CHANGED_DELAY = 0.5


def _status_values(status: DiagnosticStatus) -> dict:
    return {kv.key: kv.value for kv in status.values}


def _values(msg: DiagnosticArray) -> dict:
    return _status_values(msg.status[0])


def _set_double(probe, name, value, node='delay_estimator'):
    return probe.set_parameter(node, name, float(value))


@pytest.mark.slow
def test_published_estimate_matches_the_injected_delay(launcher, probe):
    sim = launcher.run(
        'quad_sim',
        'quad_sim_node',
        params={
            'model': 'first_order',
            'actuator_delay': ACTUATOR_DELAY,
            'real_time_factor': REAL_TIME_FACTOR,
            'control_vz_max': 1.0,
        },
    )
    # ardrone_autonomy's normalized cmd_vel (the default) with the dissertation's ±1 m/s on all three
    ctl = launcher.run(
        'altitude_control',
        'altitude_controller',
        params={'use_sim_time': True, 'controller': 'p', 'p.kp': 1.31, 'sample_time': TS, 'control_vz_max': 1.0},
    )
    est = launcher.run(
        'altitude_control',
        'delay_estimator',
        params={
            'use_sim_time': True,
            'kp': 1.31,
            'sample_time': TS,
            'window_length': 4.0,
            'max_windows': 3,
            'control_vz_max': 1.0,
        },
    )
    wait_ready(sim, ctl, est)
    sonar, states, estimates, delays, diagnostics = probe.collectors(
        GRAPH, 'sonar_height', 'state', 'delay_estimator/estimate', 'delay_estimator/delay', '/diagnostics'
    )
    (takeoff,) = probe.publishers(GRAPH, 'takeoff', matched=1)
    # the controller and the estimator both listen
    setpoint, bad_range = probe.publishers(GRAPH, 'altitude_setpoint', 'sonar_height', matched=2)

    def sim_time():
        msgs = sonar.snapshot()
        return from_time_msg(msgs[-1].header.stamp) if msgs else -math.inf

    def hold(seconds):
        target = sim_time() + seconds
        probe.wait_until(lambda: sim_time() >= target, 10.0 + seconds, f'{seconds} s of simulated time')

    # the estimator hears the simulator (DDS discovery can take a while on a loaded machine)
    diagnostics.wait(
        1,
        15.0,
        lambda m: any(
            'delay_estimator: ' in s.name and int(_status_values(s).get('received_altitude', 0)) > 5 for s in m.status
        ),
    )
    takeoff.publish(Empty())
    states.wait(1, 15.0, lambda m: m.label == 'hovering')
    bad_range.publish(Range(range=math.inf, radiation_type=Range.ULTRASOUND, max_range=6.0))  # REP 117
    setpoint.publish(Float64(data=math.nan))
    setpoint.publish(Float64(data=1.0))  # the controller takes over at the take-off altitude
    hold(1.0)
    # a step is only fitted from a settled loop (settle_tolerance 0.1 m over 0.5 s): make sure it is
    probe.wait_until(
        lambda: all(abs(m.range - 1.0) < 0.05 for m in sonar.snapshot()[-8:]), 10.0, 'the loop settled at 1.0 m'
    )
    for level in (1.8, 1.0, 1.8):
        setpoint.publish(Float64(data=level))
        hold(4.5)

    final = estimates.wait(1, 15.0, lambda m: _values(m).get('windows_used') == '3')[-1]
    v = _values(final)
    status = final.status[0]
    delay = float(v['delay'])
    low, high = float(v['delay_ci95_low']), float(v['delay_ci95_high'])
    print(
        f'injected actuator delay {ACTUATOR_DELAY} s: estimate {delay:.4f} s, 95 % [{low:.4f}, {high:.4f}], '
        f'K_g {float(v["gain"]):.3f}, observed K_P {v.get("observed_kp")}, windows {v["windows_used"]}, '
        f'latency {v.get("altitude_latency")}'
    )
    assert status.level == DiagnosticStatus.OK
    assert LOW <= delay <= HIGH
    assert low < delay < high and high - low < 0.15  # t(0.975, 2) = 4.3 × the windows' scatter (load jitter)
    assert float(v['gain']) == pytest.approx(1.0, abs=0.15)  # (3.122): K = 1
    assert float(v['observed_kp']) == pytest.approx(1.31, abs=0.15)  # from cmd_vel, paired on receipt times
    assert v['rejected_unsettled'] == '0' and v['steps_detected'] == '3'
    assert int(v['dropped_altitude']) >= 1 and v['dropped_setpoint'] == '1'
    assert delays.wait(3, 5.0)[-1].data == pytest.approx(delay, abs=1e-6)
    diagnostics.wait(
        1, 5.0, lambda m: any('delay_estimator: ' in s.name and s.level == DiagnosticStatus.OK for s in m.status)
    )

    # online: the simulated delay grows to 0.5 s; three more steps replace the three windows
    assert _set_double(probe, 'actuator_delay', CHANGED_DELAY, node='quad_sim').successful
    for level in (1.0, 1.8, 1.0):
        setpoint.publish(Float64(data=level))
        hold(4.5)
    changed = _values(estimates.wait(1, 15.0, lambda m: _values(m).get('windows_fitted') == '6')[-1])
    print(
        f'after the change to {CHANGED_DELAY} s: estimate {float(changed["delay"]):.4f} s, 95 % '
        f'[{float(changed["delay_ci95_low"]):.4f}, {float(changed["delay_ci95_high"]):.4f}], '
        f'windows {changed["windows_used"]}'
    )
    assert changed['windows_used'] == '3' and changed['rejected_unsettled'] == '0'
    assert CHANGED_DELAY + LOW - ACTUATOR_DELAY <= float(changed['delay']) <= CHANGED_DELAY + HIGH - ACTUATOR_DELAY

    # settings: an inconsistent window is refused; a new loop gain restarts the estimate
    refused = _set_double(probe, 'window_length', 1.0)  # < min_window_length (2 s)
    assert not refused.successful and 'min_window_length' in refused.reason
    assert _set_double(probe, 'kp', 2.0).successful
    diagnostics.clear()
    restarted = diagnostics.wait(1, 5.0, lambda m: any('delay_estimator: ' in s.name for s in m.status))[-1]
    values = {kv.key: kv.value for kv in restarted.status[0].values}
    assert restarted.status[0].level == DiagnosticStatus.WARN and 'delay' not in values
    assert float(values['kp']) == 2.0 and values['windows_fitted'] == '6'
