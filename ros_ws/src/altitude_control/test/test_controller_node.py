"""altitude_controller over ROS: flies quad_sim_node through a shortened waypoint mission with
PV and PV-MRAC, with and without the 0.37 s delay; stale altitude; run-time controller switch."""

import math
import time

import pytest
from diagnostic_msgs.msg import DiagnosticStatus
from sensor_msgs.msg import Range
from adaptive_nav_interfaces.msg import ControllerState
from std_msgs.msg import Empty, Float64

from altitude_control.nodes.altitude_controller import SPEC
from robot_common.ardrone_interface import TOPICS as DRONE_TOPICS
from ros_harness import wait_ready

pytestmark = [pytest.mark.ros]

#: The topics of the drone (driver or simulator) and of the controller, with their types.
GRAPH = DRONE_TOPICS + SPEC.topics

#: Shortened §5.6.1 mission: 1.5 m then 0.8 m, 1.5 s dwell each (3 s on the nonlinear model,
#: which settles more slowly, see OVERSHOOT), then land.
MISSION = {'arx2': [1.5, 1.5, 0.8, 1.5], 'nonlinear': [1.5, 3.0, 0.8, 3.0]}
#: Tracking tolerance while dwelling at a waypoint [m], and the allowed overshoot [m] per plant:
#: the nonlinear model has the motor/vertical-speed lag of (3.116) (τ ≈ 0.13 s) on top of the
#: delay, where K_p = 2, K_v = 0.3 (designed on K/s) overshoot a 0.5 m step by 25–40 %.
DWELL_TOLERANCE = 0.08
OVERSHOOT = {'arx2': 0.15, 'nonlinear': 0.25}
#: Real time: DDS latency (wall clock) adds real_time_factor × latency of simulated loop delay;
#: at 4x on a loaded machine that pushed the delayed loops past their overshoot bounds.
REAL_TIME_FACTOR = 1.0
#: The dissertation's ±1 m/s in SI on both ends (controller output_units = simulator cmd_vel_units).
SI_DRONE = {'cmd_vel_units': 'si', 'control_vz_max': 1.0}
SI_CONTROLLER = {'output_units': 'si', 'control_vz_max': 1.0}


def _field(msg: ControllerState, name: str) -> float:
    """A field of the controller's state; ``time`` is the header stamp [s]."""
    if name == 'time':
        return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
    return getattr(msg, name)


@pytest.mark.slow
@pytest.mark.parametrize(
    'controller,delay,source,model',
    [
        ('pv', 0.0, 'sonar_height', 'arx2'),
        ('pv', 0.37, 'sonar_height', 'arx2'),
        ('pv_mrac', 0.0, 'sonar_height', 'arx2'),
        ('pv_mrac', 0.37, 'sonar_height', 'arx2'),
        ('pv', 0.37, 'odom', 'arx2'),
        ('pv_mrac', 0.37, 'sonar_height', 'nonlinear'),
    ],
)
def test_waypoint_mission_on_the_simulated_drone(launcher, probe, controller, delay, source, model):
    sim = launcher.run(
        'quad_sim',
        'quad_sim_node',
        params={
            'use_sim_time': True,  # publishes /clock at real time too: the deadlines below are in simulated time
            'model': model,
            'actuator_delay': delay,
            'real_time_factor': REAL_TIME_FACTOR,
            **SI_DRONE,
        },
    )
    ctl = launcher.run(
        'altitude_control',
        'altitude_controller',
        params={
            'use_sim_time': True,
            'controller': controller,
            'mission': MISSION[model],
            'mission_tolerance': 0.05,
            'land_at_end': True,
            'altitude_source': source,
            'velocity_source': 'odom' if source == 'odom' else 'hpf',
            **SI_CONTROLLER,
        },
    )
    wait_ready(sim, ctl)
    states, signals, progress, commands = probe.collectors(
        GRAPH, 'state', 'altitude_controller/state', 'altitude_controller/mission', 'cmd_vel'
    )
    (takeoff,) = probe.publishers(GRAPH, 'takeoff', matched=1)
    takeoff.publish(Empty())
    # deadlines in simulated time (/clock), whatever the machine's load
    states.wait(1, predicate=lambda m: m.label == 'hovering', sim_timeout=30.0)

    start = probe.publisher(Empty, 'start_mission')
    probe.wait_for_subscribers(start)
    start.publish(Empty())
    progress.wait(1, predicate=lambda m: m.data.startswith('done'), sim_timeout=60.0)
    states.wait(1, predicate=lambda m: m.label == 'landing', sim_timeout=20.0)

    msgs = signals.snapshot()
    assert len(msgs) > 50
    # never the all-zero auto-hover while controlling; within the ±1 m/s saturation
    for cmd in commands.snapshot():
        assert cmd.angular.x == pytest.approx(0.01) and abs(cmd.linear.z) <= 1.0 + 1e-9
    t = [_field(m, 'time') for m in msgs]
    sp = [_field(m, 'setpoint') for m in msgs]
    z = [_field(m, 'altitude') for m in msgs]
    assert max(z) < 1.5 + OVERSHOOT[model]
    for target in (1.5, 0.8):
        idx = [i for i, s in enumerate(sp) if s == target]
        assert idx, target
        t_end = t[idx[-1]]
        dwell = [abs(z[i] - target) for i in idx if t[i] >= t_end - 1.0]  # the last second at the waypoint
        assert dwell and max(dwell) <= DWELL_TOLERANCE, (target, max(dwell))
        print(
            f'{controller} Td={delay} {source} {model}: waypoint {target} m, max |error| over the last dwell second '
            f'{max(dwell):.4f} m, peak altitude {max(z):.3f} m'
        )
        if controller == 'pv_mrac':
            assert all(math.isfinite(_field(msgs[i], 'theta1')) for i in idx)
    assert sum(1 for m in progress.snapshot() if m.data.startswith('dwelling')) == 2


def _set_parameter(probe, node, name, value: str):
    return probe.set_parameter(node, name, str(value))


@pytest.mark.slow
def test_stale_altitude_commands_zero_vertical_speed_and_switching_is_bumpless(launcher, probe):
    ctl = launcher.run('altitude_control', 'altitude_controller', params={'controller': 'pv', 'stale_timeout': 0.3})
    ctl.wait_for_output('ready', timeout=20)
    commands, signals, diagnostics = probe.collectors(GRAPH, 'cmd_vel', 'altitude_controller/state', '/diagnostics')
    sonar, setpoint = probe.publishers(GRAPH, 'sonar_height', 'altitude_setpoint', matched=1)

    def send(z, n=10):
        for _ in range(n):
            sonar.publish(Range(range=z, radiation_type=Range.ULTRASOUND, min_range=0.0, max_range=6.0))
            time.sleep(0.05)

    send(0.5, 4)
    setpoint.publish(Float64(data=1.0))
    send(0.5)
    climbing = commands.wait(3, 5.0, lambda m: m.linear.z > 0.5)[-1]
    assert climbing.angular.x == pytest.approx(0.01)
    # defaults: ardrone_autonomy's normalized cmd_vel, control_vz_max 0.7 m/s. K_p · 0.5 m = 1.0 m/s
    # is beyond the drone's 0.7 m/s: the controller saturates there itself (fraction 1.0), says so
    # in its state, and the drone has nothing left to clip.
    assert climbing.linear.z == pytest.approx(1.0)
    state = signals.wait(1, 5.0, lambda m: m.saturated)[-1]
    assert state.output_units == ControllerState.UNITS_NORMALIZED and state.controller_name == 'pv'
    assert state.control == pytest.approx(1.0) and state.control_unsaturated == pytest.approx(1.0 / 0.7)
    assert state.header.frame_id == 'base_link' and state.waypoint_index == 0

    send(math.inf, 2)  # REP 117 "no return": dropped, counted
    commands.clear()
    time.sleep(0.6)  # no valid altitude for longer than stale_timeout
    stale = commands.wait(3, 5.0, lambda m: m.linear.z == 0.0)[-1]
    assert stale.angular.x == pytest.approx(0.01)  # zero vertical speed, still not the auto-hover
    diag = diagnostics.wait(1, 5.0, lambda m: any(s.level == DiagnosticStatus.WARN for s in m.status))[-1]
    values = {kv.key: kv.value for kv in diag.status[0].values}
    assert values['stale'] == 'True' and int(values['dropped']) >= 2

    send(0.9, 4)  # back: controlling again
    assert commands.wait(1, 5.0, lambda m: m.linear.z > 0.1)
    result = _set_parameter(probe, 'altitude_controller', 'controller', 'pv_mrac')
    assert result.successful, result.reason
    signals.clear()
    send(0.9, 6)
    after = signals.wait(3, 5.0)
    assert all(math.isfinite(_field(m, 'theta1')) for m in after[-2:])  # the MRAC is running
    # bumpless: the first MRAC command equals the PV law at that instant (θ = 0, no kick)
    assert abs(_field(after[-1], 'control') - 2.0 * 0.1 / 0.7) < 0.1 / 0.7  # as a fraction of 0.7 m/s
    bad = _set_parameter(probe, 'altitude_controller', 'controller', 'pid')
    assert not bad.successful and "'pid' is not one of p, pd, pv" in bad.reason
